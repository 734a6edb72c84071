"""hnnbook.systems: the pendulum's Hamiltonian, field and separable split."""

import numpy as np
import pytest
import torch

from hnnbook import config as C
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
    a = P.sample_initial_conditions(500, np.random.default_rng(1), systems.PendulumIC(box=1.0, max_energy=0.5))
    b = P.sample_initial_conditions(500, np.random.default_rng(1), systems.PendulumIC(box=1.0, max_energy=0.5))
    h = 0.5 * a[:, 1] ** 2 + 1 - np.cos(a[:, 0])
    assert a.shape == (500, 2) and np.all(np.abs(a) <= 1) and np.all(h < 0.5)
    np.testing.assert_array_equal(a, b)


def test_registry_rejects_unknown_system():
    """An unknown system name raises a ValueError that lists the allowed ones."""
    import pytest
    with pytest.raises(ValueError, match="pendulum"):
        systems.get("triple_pendulum")


K = systems.Kepler()


def test_kepler_field_is_symplectic_gradient_of_h():
    """The Kepler field equals J∇H computed by autograd."""
    x = torch.tensor(K.sample_initial_conditions(20, np.random.default_rng(0)), requires_grad=True)
    (g,) = torch.autograd.grad(K.hamiltonian(x).sum(), x)
    assert torch.allclose(K.vector_field(x.detach()), torch.cat([g[:, 3:], -g[:, :3]], 1), atol=1e-13)


def test_kepler_true_flow_conserves_angular_momentum_and_energy():
    """RK4 on the true field keeps L = q x p and H to < 1e-7 over T = 10 (RK4 conserves neither
    exactly; the error is largest on the most eccentric sampled orbits, perihelion near r = 0.35)."""
    from hnnbook import integrators as I
    x0 = torch.from_numpy(K.sample_initial_conditions(10, np.random.default_rng(1)))
    traj = I.integrate(K, x0, dt=1e-2, n_steps=1000, method=I.RK4_METHOD).states
    L = K.angular_momentum(traj)
    h = K.hamiltonian(traj)
    assert float((L - L[0]).norm(dim=-1).max()) < 1e-7
    assert float((h - h[0]).abs().max()) < 1e-7


def test_kepler_initial_conditions_bound_and_perpendicular():
    """Sampled orbits have r0 in range, p0 ⟂ q0, speed within ±25 % of circular, and H < 0 (bound)."""
    x = K.sample_initial_conditions(2000, np.random.default_rng(2),
                                  systems.KeplerIC(r_min=0.9, r_max=1.4, speed_perturbation=0.25))
    q, p = x[:, :3], x[:, 3:]
    r, v = np.linalg.norm(q, axis=1), np.linalg.norm(p, axis=1)
    assert np.all((r >= 0.9) & (r <= 1.4))
    assert np.abs((q * p).sum(1)).max() < 1e-12
    assert np.all(np.abs(v / np.sqrt(1 / r) - 1) <= 0.25 + 1e-12)
    assert np.all(0.5 * v ** 2 - 1 / r < 0)


@pytest.mark.parametrize("kw, match", [
    (dict(r_min=0.0), "r_min"), (dict(r_min=1.5, r_max=1.0), "r_max"),
    (dict(speed_perturbation=0.5), "speed_perturbation"), (dict(speed_perturbation=-0.1), "speed_perturbation"),
])
def test_kepler_settings_refuse_bad_values(kw, match):
    """A non-positive radius, an empty range or a perturbation that can reach escape is refused
    by the settings (once, naming the settings' field), before any sampling."""
    with pytest.raises(ValueError, match=f"KeplerIC.{match}"):
        systems.KeplerIC(**kw)
    with pytest.raises(ValueError, match=f"KeplerIC.{match}"):
        C.DataConfig(system="kepler", ic=kw)


HH = systems.HenonHeiles()


def test_henon_heiles_field_and_bound_initial_conditions():
    """The Hénon-Heiles field is J∇H; sampled ICs have the requested energies inside the basin."""
    x = torch.tensor(HH.sample_initial_conditions(200, np.random.default_rng(4), systems.HenonHeilesIC(e_min=0.05, e_max=0.16)),
                     requires_grad=True)
    (g,) = torch.autograd.grad(HH.hamiltonian(x).sum(), x)
    assert torch.allclose(HH.vector_field(x.detach()), torch.cat([g[:, 2:], -g[:, :2]], 1), atol=1e-14)
    h = HH.hamiltonian(x.detach()).numpy()
    assert np.all((h >= 0.05 - 1e-12) & (h <= 0.16 + 1e-12))
    assert np.all(np.linalg.norm(x.detach().numpy()[:, :2], axis=1) < 1)
    with pytest.raises(ValueError, match="1/6"):
        systems.HenonHeilesIC(e_max=0.2)


DP = systems.DoublePendulum()


def test_double_pendulum_field_is_j_grad_h_and_h_is_not_separable():
    """The closed-form field equals J∇H by autograd; ∂²H/∂q∂p is not zero (the kinetic term
    depends on q1 − q2), so no T(p) + V(q) split exists."""
    x = torch.from_numpy(np.random.default_rng(3).normal(size=(64, 4))).requires_grad_(True)
    (g,) = torch.autograd.grad(DP.hamiltonian(x).sum(), x, create_graph=True)
    expected = torch.cat([g[:, 2:], -g[:, :2]], dim=1)
    assert torch.allclose(DP.vector_field(x.detach()), expected.detach(), atol=1e-13)
    (mixed,) = torch.autograd.grad(g[:, 2].sum(), x)  # ∂/∂x of ∂H/∂p1
    assert mixed[:, :2].abs().max() > 0.1 and not DP.separable
    rest = torch.zeros(1, 4, dtype=torch.float64)
    assert DP.hamiltonian(rest).item() == -3.0 and DP.vector_field(rest).abs().max() == 0


def test_double_pendulum_initial_conditions_have_their_band_energy_and_rk4_conserves_it():
    from hnnbook.integrators import RK4_METHOD, integrate

    ic = systems.DoublePendulumIC(e_min=-1.0, e_max=-0.5)
    x0 = DP.sample_initial_conditions(40, np.random.default_rng(0), ic)
    h0 = DP.hamiltonian(torch.from_numpy(x0)).numpy()
    assert h0.min() >= -1.0 - 1e-12 and h0.max() <= -0.5 + 1e-12 and np.abs(x0[:, :2]).max() <= np.pi
    traj = integrate(DP, torch.from_numpy(x0[:8]), dt=1e-2, n_steps=1000, method=RK4_METHOD).states
    drift = (DP.hamiltonian(traj) - DP.hamiltonian(traj[:1])).abs().max().item()
    assert drift < 1e-6  # RK4 at dt = 0.01 over T = 10 on the true field


@pytest.mark.parametrize("kw, match", [
    ({"e_min": -3.0}, "DoublePendulumIC.e_min"), ({"e_max": float("inf")}, "DoublePendulumIC.e_max"),
    ({"e_min": -1.0, "e_max": -2.0}, "DoublePendulumIC.e_max"),
])
def test_double_pendulum_settings_refuse_bad_values(kw, match):
    with pytest.raises(ValueError, match=match):
        C.DataConfig(system="double_pendulum", ic=kw)
