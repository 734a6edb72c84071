"""hnnbook.systems: the pendulum's Hamiltonian, field and separable split."""

import numpy as np
import torch

from hnnbook import systems

P = systems.Pendulum()


def test_field_is_symplectic_gradient_of_h():
    """The pendulum field equals J∇H computed by autograd."""
    x = torch.randn(50, 2, dtype=torch.float64, requires_grad=True)
    (g,) = torch.autograd.grad(P.hamiltonian(x).sum(), x)
    expected = torch.stack([g[:, 1], -g[:, 0]], dim=1)
    assert torch.allclose(P.vector_field(x.detach()), expected, atol=1e-14)


def test_split_into_kinetic_and_potential():
    """H = T(p) + V(q), and the field is (∂T/∂p, -∂V/∂q)."""
    x = torch.randn(50, 2, dtype=torch.float64)
    q, p = x[:, :1], x[:, 1:]
    assert torch.allclose(P.hamiltonian(x), P.kinetic(p) + P.potential(q))
    assert torch.allclose(P.vector_field(x), torch.cat([P.grad_kinetic(p), -P.grad_potential(q)], 1))
    assert P.separable


def test_initial_conditions_are_librational_and_in_box():
    """Sampled ICs lie in the box and below the energy threshold; same seed, same ICs."""
    a = P.sample_initial_conditions(500, np.random.default_rng(1), box=1.0, max_energy=0.5)
    b = P.sample_initial_conditions(500, np.random.default_rng(1), box=1.0, max_energy=0.5)
    h = 0.5 * a[:, 1] ** 2 + 1 - np.cos(a[:, 0])
    assert a.shape == (500, 2) and np.all(np.abs(a) <= 1) and np.all(h < 0.5)
    np.testing.assert_array_equal(a, b)


def test_registry_rejects_unknown_system():
    """An unknown system name raises a ValueError that lists the allowed ones."""
    import pytest
    with pytest.raises(ValueError, match="pendulum"):
        systems.get("double_pendulum")
