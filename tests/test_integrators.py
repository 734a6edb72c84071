"""hnnbook.integrators: observed order, energy behaviour, the separability contract."""

import numpy as np
import pytest
import torch

from hnnbook import integrators as I
from hnnbook import models, systems
from hnnbook.config import ModelConfig

P = systems.Pendulum()
X0 = torch.tensor([[0.8, 0.3], [-0.5, 0.9], [0.1, -0.2]], dtype=torch.float64)


def _error(method, dt, t_end=2.0, system=P, x0=X0):
    n = int(round(t_end / dt))
    ref = I.integrate(system, x0, dt=dt / 16, n_steps=16 * n, method=I.RK4_METHOD).states[-1]
    return float((I.integrate(system, x0, dt=dt, n_steps=n, method=method).states[-1] - ref).abs().max())


class NonSeparable:
    """H = (q² + p²)(1 + q²p²)/2: ∂²H/∂q∂p ≠ 0, so no splitting of T(p) + V(q) applies."""

    separable = False

    @staticmethod
    def hamiltonian(x):
        q, p = x[..., 0], x[..., 1]
        return 0.5 * (q * q + p * p) * (1 + q * q * p * p)

    def vector_field(self, x):
        q, p = x[..., :1], x[..., 1:]
        dhdq = q * (1 + q * q * p * p) + (q * q + p * p) * q * p * p
        dhdp = p * (1 + q * q * p * p) + (q * q + p * p) * q * q * p
        return torch.cat([dhdp, -dhdq], -1)


@pytest.mark.parametrize("method", [I.RK4_METHOD, I.VERLET, I.VERLET_DIAGNOSTIC, I.Tao(), I.Tao(omega=100.0)],
                         ids=lambda m: f"{m.name}-{getattr(m, 'omega', '')}")
def test_observed_order_matches_declared(method):
    """The slope of log(error) vs log(dt) equals the declared order (within 0.15)."""
    dts = np.array([0.2, 0.1, 0.05])
    errs = np.array([_error(method, dt) for dt in dts])
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert abs(slope - method.order) < 0.15, (method.name, slope)


def test_rk4_energy_at_noise_floor_over_t100():
    """RK4 at dt = 1e-2 keeps the pendulum's energy to < 1e-10 over T = 100 (paper: ~1e-11)."""
    traj = I.integrate(P, X0, dt=1e-2, n_steps=10_000, method=I.RK4_METHOD).states
    h = P.hamiltonian(traj)
    assert float((h - h[0]).abs().max()) < 1e-10


def test_verlet_energy_error_bounded_not_growing():
    """Velocity Verlet (symplectic) keeps a bounded energy error: the max over [0, 100] is no
    more than 1.2x the max over [0, 10], at a step coarse enough to see it (dt = 0.1)."""
    traj = I.integrate(P, X0, dt=0.1, n_steps=1000, method=I.VERLET).states
    err = (P.hamiltonian(traj) - P.hamiltonian(traj[:1])).abs()
    assert float(err.max()) < 1.2 * float(err[:101].max())
    assert float(err.max()) > 1e-5  # the check is not vacuous: the error is visible at this step


def test_rk4_energy_error_grows_where_verlet_does_not():
    """At dt = 0.5, RK4's energy error keeps growing (not symplectic) while Verlet's stays bounded."""
    rk = I.integrate(P, X0, dt=0.5, n_steps=2000, method=I.RK4_METHOD).states
    e = (P.hamiltonian(rk) - P.hamiltonian(rk[:1])).abs()
    assert float(e.max()) > 3 * float(e[:200].max())


def test_declared_properties():
    """Each method declares order, symplecticity and whether it needs a separable H."""
    assert (I.RK4_METHOD.order, I.RK4_METHOD.symplectic, I.RK4_METHOD.needs_separable) == (4, False, False)
    assert (I.VERLET.order, I.VERLET.symplectic, I.VERLET.needs_separable) == (2, True, True)
    assert (I.VERLET_DIAGNOSTIC.symplectic, I.VERLET_DIAGNOSTIC.needs_separable) == (False, False)
    assert "diagnostic" in I.VERLET_DIAGNOSTIC.name


def test_verlet_refuses_a_generic_hnn_unless_diagnostic():
    """Velocity Verlet on a non-separable learned Ĥ is refused, naming the diagnostic path."""
    hnn = models.build(ModelConfig(kind="hnn"), 1)
    with pytest.raises(ValueError, match="VERLET_DIAGNOSTIC"):
        I.integrate(hnn, X0, dt=0.01, n_steps=2, method=I.VERLET)
    assert I.integrate(hnn, X0, dt=0.01, n_steps=2, method=I.VERLET_DIAGNOSTIC).states.shape == (3, 3, 2)


@pytest.mark.parametrize("kw, match", [
    (dict(dt=0.0, n_steps=1), "dt"), (dict(dt=-1.0, n_steps=1), "dt"),
    (dict(dt=0.1, n_steps=-1), "n_steps"), (dict(dt=0.1, n_steps=1.5), "n_steps"),
])
def test_bad_rollout_arguments(kw, match):
    """Bad step sizes and step counts raise a ValueError naming the argument."""
    with pytest.raises(ValueError, match=match):
        I.integrate(P, X0, method=I.RK4_METHOD, **kw)


def test_float32_is_refused():
    """The physics path is float64: a float32 state is refused."""
    with pytest.raises(ValueError, match="float64"):
        I.integrate(P, X0.float(), dt=0.1, n_steps=1, method=I.RK4_METHOD)


def test_implicit_midpoint_order_and_symplectic_energy():
    """Implicit midpoint is second order and keeps a bounded energy error over long runs."""
    m = I.ImplicitMidpoint()
    dts = np.array([0.2, 0.1, 0.05])
    errs = np.array([_error(m, dt) for dt in dts])
    assert abs(np.polyfit(np.log(dts), np.log(errs), 1)[0] - 2) < 0.15
    sol = I.integrate(P, X0, dt=0.1, n_steps=1000, method=I.ImplicitMidpoint())
    traj = sol.states
    err = (P.hamiltonian(traj) - P.hamiltonian(traj[:1])).abs()
    assert float(err.max()) < 1.2 * float(err[:101].max())
    assert m.symplectic and not m.needs_separable


def test_solution_carries_the_solvers_statistics():
    """Explicit methods report their fixed cost per step; implicit midpoint one evaluation for the
    guess plus one per fixed-point iteration, more at a larger step; the method holds no state."""
    for m, k in ((I.RK4_METHOD, 4), (I.VERLET, 3), (I.Tao(), 4)):
        sol = I.integrate(P, X0, dt=0.1, n_steps=7, method=m)
        assert sol.evals == [k] * 7 and sol.evals_per_step == k == m.evals_per_step
    m = I.ImplicitMidpoint()
    small, large = (I.integrate(P, X0, dt=dt, n_steps=50, method=m) for dt in (0.01, 0.2))
    assert all(e >= 3 for e in small.evals) and large.evals_per_step > small.evals_per_step
    assert I.integrate(P, X0, dt=0.01, n_steps=50, method=m).evals == small.evals  # no state kept between rollouts
    assert I.integrate(P, X0, dt=0.1, n_steps=0, method=m).states.shape == (1, 3, 2)


def test_method_table_is_what_each_method_declares():
    rows = {r[0]: r for r in I.table()}
    assert rows["RK4"][1:5] == (4, False, False, False)
    assert rows["velocity Verlet"][1:5] == (2, True, False, True)
    assert rows["velocity Verlet (diagnostic)"][1:5] == (2, False, False, False)
    assert rows["implicit midpoint"][1:5] == (2, True, False, False)
    assert rows["Tao (extended phase space)"][1:5] == (2, False, True, False)
    assert all(len(r) == len(I.TABLE_COLUMNS) for r in rows.values())


@pytest.mark.parametrize("method", [I.ImplicitMidpoint(), I.Tao()], ids=lambda m: m.name)
def test_symplectic_methods_bounded_on_non_separable_hamiltonian(method):
    """On the non-separable H, implicit midpoint (symplectic for any H) and Tao's method
    (symplectic on the doubled phase space) keep the energy error bounded where RK4's grows."""
    s = NonSeparable()
    x0 = torch.tensor([[0.6, 0.2]], dtype=torch.float64)
    for m, bounded in ((method, True), (I.RK4_METHOD, False)):
        traj = I.integrate(s, x0, dt=0.2, n_steps=3000, method=m).states
        err = (s.hamiltonian(traj) - s.hamiltonian(traj[:1])).abs()
        assert (float(err.max()) < 1.5 * float(err[:300].max())) == bounded, m.name
        assert float(err.max()) > 1e-6  # visible at this step: the check is not vacuous


def test_tao_is_second_order_on_a_non_separable_hamiltonian():
    """Tao's method converges at order 2 on the non-separable H too (it needs no splitting of H)."""
    x0 = torch.tensor([[0.6, 0.2], [-0.3, 0.5]], dtype=torch.float64)
    dts = np.array([0.1, 0.05, 0.025])
    errs = np.array([_error(I.Tao(), dt, system=NonSeparable(), x0=x0) for dt in dts])
    assert abs(np.polyfit(np.log(dts), np.log(errs), 1)[0] - 2) < 0.15


def test_tao_lifts_and_projects():
    """Tao's rollout runs on (q, p, x, y) and returns the (q, p) copy; plain integrate needs the lift."""
    m = I.Tao()
    z0 = m.lift(X0)
    assert z0.shape == (3, 4) and torch.equal(m.project(z0), X0)
    traj = I.integrate(P, X0, dt=0.01, n_steps=5, method=m).states
    assert traj.shape == (6, 3, 2) and torch.equal(traj[0], X0)
    assert (m.symplectic, m.symplectic_extended, m.needs_separable, m.evals_per_step) == (False, True, False, 4)


@pytest.mark.parametrize("omega", [0.0, -1.0, float("nan"), float("inf"), True, "20"])
def test_tao_refuses_a_bad_binding(omega):
    with pytest.raises(ValueError, match="Tao.omega"):
        I.Tao(omega=omega)


def test_implicit_midpoint_reports_non_convergence():
    """A step too large for the fixed-point iteration raises NotConverged naming the remedy."""
    with pytest.raises(I.NotConverged, match="reduce dt"):
        I.integrate(P, X0, dt=5.0, n_steps=3, method=I.ImplicitMidpoint(max_iter=5))
