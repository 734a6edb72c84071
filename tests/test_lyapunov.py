"""hnnbook.lyapunov: the exponent of a regular orbit goes to zero like ln(T)/T, a chaotic orbit's
settles at a positive value, and the classification tells them apart."""

import numpy as np
import pytest
import torch

from hnnbook import systems
from hnnbook.lyapunov import max_lyapunov


def test_a_harmonic_orbit_has_a_vanishing_exponent_and_is_regular():
    """The pendulum is integrable: nearby orbits separate at most linearly, so λ(T) is near zero."""
    x0 = torch.tensor([[0.3, 0.0], [0.0, 0.2], [2.5, 0.0]], dtype=torch.float64)
    lyap = max_lyapunov(systems.Pendulum(), x0, t_max=200.0)
    assert np.all(np.abs(lyap.exponent) < 0.05)
    assert not lyap.chaotic().any()


@pytest.mark.slow
def test_a_chaotic_double_pendulum_orbit_has_a_converged_positive_exponent():
    """Both arms released horizontal (H = 0): a textbook chaotic orbit."""
    x0 = torch.tensor([[np.pi / 2, np.pi / 2, 0.0, 0.0]], dtype=torch.float64)
    lyap = max_lyapunov(systems.DoublePendulum(), x0, t_max=300.0)
    assert lyap.exponent[0] > 0.1 and lyap.chaotic()[0]


def test_a_bad_renormalisation_interval_is_refused():
    with pytest.raises(ValueError, match="renorm"):
        max_lyapunov(systems.Pendulum(), torch.zeros(1, 2, dtype=torch.float64), t_max=1.0, renorm=0.7)
