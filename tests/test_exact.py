"""hnnbook.exact: the exact pendulum and Kepler solutions."""

import numpy as np
import pytest
import torch

from hnnbook import exact, systems
from hnnbook import integrators as I

T = np.arange(0, 1001) * 0.01


def _fine_rk4(system, x0):
    traj = I.integrate(system, torch.from_numpy(x0), dt=1e-3, n_steps=10_000, method=I.RK4_METHOD).states
    return traj.numpy()[::10]


def test_pendulum_exact_matches_fine_rk4():
    """The elliptic-function solution agrees with RK4 at dt = 1e-3 to 1e-12 over T = 10, in all
    four quadrants of the initial phase."""
    x0 = np.array([[0.8, 0.3], [-0.5, -0.9], [0.1, -0.2], [0.0, 0.5], [-0.9, 0.4]])
    assert np.abs(exact.pendulum(x0, T) - _fine_rk4(systems.Pendulum(), x0)).max() < 1e-12


def test_pendulum_exact_conserves_energy_and_starts_at_x0():
    """The exact solution starts at x0 and keeps H to round-off."""
    x0 = np.array([[0.7, -0.6], [0.2, 0.9]])
    ex = exact.pendulum(x0, T)
    np.testing.assert_allclose(ex[0], x0, atol=1e-14)
    h = 0.5 * ex[..., 1] ** 2 + 1 - np.cos(ex[..., 0])
    assert np.abs(h - h[0]).max() < 1e-14


def test_kepler_exact_matches_fine_rk4():
    """Kepler's equation with f and g functions agrees with RK4 at dt = 1e-3 to 1e-9 over T = 10 (what
    remains is RK4's own error on the most eccentric orbit)."""
    x0 = systems.Kepler().sample_initial_conditions(6, np.random.default_rng(3))
    assert np.abs(exact.kepler(x0, T) - _fine_rk4(systems.Kepler(), x0)).max() < 1e-9


def test_exact_refuses_out_of_domain_states():
    """Rotating pendulum states and unbound Kepler states are refused."""
    with pytest.raises(ValueError, match="librating"):
        exact.pendulum(np.array([[0.0, 2.5]]), T)
    with pytest.raises(ValueError, match="bound"):
        exact.kepler(np.array([[1.0, 0, 0, 0, 2.0, 0]]), T)
