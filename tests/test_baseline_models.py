"""The baselines the paper names (issue 18): SympNets are symplectic maps module by module, the
Lagrangian network's Euler–Lagrange field is the true field on the true Lagrangian."""

import numpy as np
import pytest
import torch

from hnnbook import config as C
from hnnbook import integrators as I
from hnnbook import models, systems
from hnnbook.models import lnn, npkernels, sympnet


def _gen(seed=0):
    return torch.Generator().manual_seed(seed)


def _omega(d):
    o = torch.zeros(2 * d, 2 * d, dtype=torch.float64)
    o[:d, d:], o[d:, :d] = torch.eye(d), -torch.eye(d)
    return o


def _symplectic_defect(fmap, x, d):
    """max over states of |JᵀΩJ − Ω| for the Jacobian J of ``fmap`` at each state."""
    om = _omega(d)
    worst = 0.0
    for xi in x:
        J = torch.autograd.functional.jacobian(lambda z: fmap(z.unsqueeze(0)).squeeze(0), xi)
        worst = max(worst, float((J.T @ om @ J - om).abs().max()))
    return worst


def _big(model):
    """The model with its weights scaled up from the near-identity initialisation, so every module
    is strongly nonlinear (a defect that only shows far from the identity cannot hide)."""
    with torch.no_grad():
        for p in model.parameters():
            p.normal_(0.0, 0.7, generator=_gen(5))
    return model


@pytest.mark.parametrize("d", [1, 2, 3])
def test_every_gradient_module_is_symplectic(d):
    """Each G-SympNet module alone, with large weights, has JᵀΩJ = Ω to round-off."""
    m = _big(models.build(C.ModelConfig(kind="g_sympnet", module_widths=(7, 5, 6)), d, generator=_gen(), dt=0.01))
    P = list(m.parameters())
    x = torch.randn(6, 2 * d, dtype=torch.float64, generator=_gen(1))
    noop = [torch.zeros(1, d, dtype=torch.float64), torch.zeros(1, dtype=torch.float64),
            torch.zeros(1, dtype=torch.float64)]  # an "up" module with a = 0, so the next one is "low"
    for i in range(0, len(P), 3):
        for params in (P[i:i + 3], noop + P[i:i + 3]):
            assert _symplectic_defect(lambda z, ps=params: sympnet.g_sympnet_map(ps, z, d), x, d) < 1e-12
    assert _symplectic_defect(m.flow_map, x, d) < 1e-11


@pytest.mark.parametrize("d", [1, 3])
def test_la_sympnet_modules_and_whole_map_are_symplectic(d):
    """Every linear sublayer, every activation module and the whole LA-SympNet are symplectic."""
    m = _big(models.build(C.ModelConfig(kind="la_sympnet", sublayer_counts=(3, 2)), d, generator=_gen(), dt=0.01))
    x = torch.randn(6, 2 * d, dtype=torch.float64, generator=_gen(2))
    A = torch.randn(d, d, dtype=torch.float64, generator=_gen(3))
    a = torch.randn(d, dtype=torch.float64, generator=_gen(4))
    for up in (True, False):
        lin = lambda z, up=up: torch.cat(sympnet.shear(z[:, :d], z[:, d:], up, lambda w: w @ (A + A.T)), 1)  # noqa: E731
        act = lambda z, up=up: torch.cat(sympnet.shear(z[:, :d], z[:, d:], up, lambda w: torch.tanh(w) * a), 1)  # noqa: E731
        assert _symplectic_defect(lin, x, d) < 1e-12
        assert _symplectic_defect(act, x, d) < 1e-12
    assert _symplectic_defect(m.flow_map, x, d) < 1e-11


@pytest.mark.parametrize("kind", ["g_sympnet", "la_sympnet"])
def test_sympnet_map_preserves_phase_space_area(kind):
    """A quantity that is not a Jacobian identity: the area of a small triangle of states is kept by
    the map to round-off, which a non-symplectic map of the same size does not do."""
    m = _big(models.build(C.ModelConfig.of(kind, (4, 4, 4)), 1, generator=_gen(), dt=0.01))
    tri = torch.tensor([[0.3, -0.2], [0.3 + 1e-4, -0.2], [0.3, -0.2 + 1e-4]], dtype=torch.float64)

    def area(t):
        u, v = t[1] - t[0], t[2] - t[0]
        return float(u[0] * v[1] - u[1] * v[0])

    with torch.no_grad():
        assert area(m.flow_map(tri)) == pytest.approx(area(tri), rel=1e-3)
        assert area(tri * torch.tensor([1.5, 1.0], dtype=torch.float64)) != pytest.approx(area(tri), rel=1e-3)


@pytest.mark.parametrize("kind, dim, hidden, count", [
    ("g_sympnet", 1, (360,) * 8, 8_640),          # the MLP's 8,642: 2 fewer
    ("g_sympnet", 3, (867,) * 8, 34_680),         # the Kepler MLP's 34,694: 14 fewer
    ("la_sympnet", 1, (4,) * 16, 118),
    ("la_sympnet", 3, (4,) * 16, 762),
    ("g_sympnet", 2, (278,) * 8, 8_896),          # the double pendulum MLP's 8,900: 4 fewer
    ("la_sympnet", 2, (4,) * 16, 372),
    ("separable_hnn", 3, (90, 90, 90), 33_662),   # the Kepler HNN's 34,049: 1.1 % fewer
    ("lnn", 1, (64, 64, 64), 8_577),              # the HNN's architecture
    ("lnn", 3, (128, 128, 128), 34_049),
])
def test_baseline_parameter_counts(kind, dim, hidden, count):
    m = models.build(C.ModelConfig.of(kind, hidden), dim, dt=0.01)
    assert models.count_parameters(m) == count
    presets = {1: C.baselines_pendulum, 2: lambda: C.baselines_double_pendulum("regular"),
               3: lambda: C.baselines_kepler(lnn=True)}[dim]().models
    assert C.ModelConfig.of(kind, hidden) in presets
    if kind == "g_sympnet":
        assert sympnet.g_count(dim, hidden) == count
    if kind == "la_sympnet":
        assert sympnet.la_count(dim, hidden) == count


def test_g_matched_width_is_closest():
    n = sympnet.g_matched_width(8_642, 1, 8)
    assert n == 360 and sympnet.g_matched_width(8_900, 2, 8) == 278
    assert all(abs(sympnet.g_count(1, (n,) * 8) - 8_642) <= abs(sympnet.g_count(1, (k,) * 8) - 8_642)
               for k in range(300, 420))


def test_sympnet_needs_the_step_it_learns():
    with pytest.raises(ValueError, match="dt=None"):
        models.build(C.ModelConfig(kind="g_sympnet", module_widths=(4,)), 1)


def test_sympnet_rolls_out_only_as_a_map():
    """A SympNet has no vector field for a solver; LEARNED_MAP iterates it at its own step only."""
    m = models.build(C.ModelConfig(kind="g_sympnet", module_widths=(4, 4)), 1, dt=0.01)
    x0 = torch.zeros(2, 2, dtype=torch.float64)
    with pytest.raises(ValueError, match="LEARNED_MAP"):
        I.integrate(m, x0, dt=0.01, n_steps=3, method=I.RK4_METHOD)
    with pytest.raises(ValueError, match="allowed 0.01"):
        I.integrate(m, x0, dt=0.02, n_steps=3, method=I.LEARNED_MAP)
    with pytest.raises(ValueError, match="not one"):
        I.integrate(systems.get("pendulum"), x0, dt=0.01, n_steps=3, method=I.LEARNED_MAP)
    sol = I.integrate(m, x0 + 0.1, dt=0.01, n_steps=3, method=I.LEARNED_MAP)
    with torch.no_grad():
        assert torch.equal(sol.states[3], m.flow_map(m.flow_map(m.flow_map(x0 + 0.1))))
    assert sol.evals_per_step == 1


def _true_lagrangian(name):
    if name == "pendulum":
        return lambda z: 0.5 * z[1] ** 2 + torch.cos(z[0]) - 1.0
    return lambda z: 0.5 * (z[3:] ** 2).sum() + 1.0 / z[:3].norm()


@pytest.mark.parametrize("name", ["pendulum", "kepler"])
def test_euler_lagrange_field_of_the_true_lagrangian_is_the_true_field(name):
    """On L = T − V with unit mass (q̇ = p), the LNN's Euler–Lagrange solve gives the system's field."""
    system = systems.get(name)
    x = torch.from_numpy(system.sample_initial_conditions(20, np.random.default_rng(0), C.DataConfig(system=name).ic))
    field = lnn.lagrangian_field(_true_lagrangian(name), x, system.dim, C.LNN_GUARD)
    assert torch.allclose(field, system.vector_field(x), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("dim", [1, 3])
def test_lnn_closed_form_field_equals_autograd_euler_lagrange(dim):
    """The forward-propagated gradient and Hessian of L̂ give the field torch.func gives."""
    m = models.build(C.ModelConfig(kind="lnn", hidden=(16, 12, 8)), dim, generator=_gen())
    x = torch.randn(10, 2 * dim, dtype=torch.float64, generator=_gen(1))
    assert torch.allclose(m.vector_field(x), m.vector_field_autograd(x), rtol=1e-9, atol=1e-10)


@pytest.mark.parametrize("g", [C.LNN_GUARD, 0.1])
def test_lnn_guard_keeps_a_near_singular_hessian_bounded_and_is_exact_elsewhere(g):
    """L = ε q̇²/2 − V(q): M = ε. Below the guard g the acceleration is M r / g², finite and
    bounded by |r| / g (continuous at |M| = g); above it, the exact −V'(q)/ε."""
    x = torch.tensor([[0.3, 0.5], [1.0, -2.0], [-0.8, 0.1]], dtype=torch.float64)
    force = -torch.sin(x[:, 0])
    for eps in (0.0, 1e-9, 0.5 * g, g, 2.0, 50.0):
        f = lnn.lagrangian_field(lambda z, e=eps: 0.5 * e * z[1] ** 2 + torch.cos(z[0]), x, 1, g)
        want = force / eps if eps >= g else eps * force / g ** 2
        assert torch.isfinite(f).all()
        assert torch.allclose(f[:, 1], want, rtol=1e-12, atol=1e-15)
        assert float(f[:, 1].abs().max()) <= float(force.abs().max()) / g * (1 + 1e-12)


def test_lnn_guard_in_several_dimensions_solves_exactly_only_a_well_conditioned_hessian():
    """d = 2, M = diag(m1, m2): exact M⁻¹r when both |m_i| >= g; otherwise each direction is
    divided by m_i where |m_i| >= g and multiplied by m_i / g² where it is not."""
    x = torch.tensor([[0.3, -0.4, 0.5, 0.2]], dtype=torch.float64)
    g = C.LNN_GUARD
    for m1, m2 in ((1.0, 3.0), (1.0, 0.001)):
        L = lambda z, a=m1, b=m2: 0.5 * (a * z[2] ** 2 + b * z[3] ** 2) + torch.cos(z[0]) + torch.cos(z[1])  # noqa: E731
        f = lnn.lagrangian_field(L, x, 2, g)[0, 2:]
        r = -torch.sin(x[0, :2])
        M = torch.tensor([m1, m2], dtype=torch.float64)
        want = M * r / torch.clamp(M * M, min=g ** 2)
        assert torch.allclose(f, want, rtol=1e-12)
        assert float(f.abs().max()) <= float(r.abs().max()) / g * (1 + 1e-12)


def test_lnn_guard_is_part_of_the_config_and_the_key():
    """An LNN's guard defaults to LNN_GUARD and changes its key; no other kind takes one, and
    the other kinds' keys are those they had before the field existed."""
    from hnnbook import store

    assert C.ModelConfig(kind="lnn").guard == C.LNN_GUARD
    assert C.ModelConfig(kind="lnn", guard=1) == C.ModelConfig(kind="lnn", guard=1.0)
    assert C.ModelConfig(kind="lnn").guard == models.build(C.ModelConfig(kind="lnn"), 1, generator=_gen()).guard
    keys = {g: store.make_key("model", C.to_json(C.ModelConfig(kind="lnn", guard=g))) for g in (0.01, 0.1)}
    assert keys[0.01] != keys[0.1]
    assert "guard" not in C.to_json(C.ModelConfig(kind="hnn"))
    with pytest.raises(ValueError, match="guard"):
        C.ModelConfig(kind="hnn", guard=0.1)
    with pytest.raises(ValueError, match="guard"):
        C.ModelConfig(kind="lnn", guard=-1.0)


@pytest.mark.parametrize("kind, hidden, d", [("g_sympnet", (6, 5), 1), ("g_sympnet", (7, 5, 4), 3),
                                             ("la_sympnet", (2, 3), 1), ("la_sympnet", (3, 2, 2), 2),
                                             ("la_sympnet", (1, 4), 3), ("lnn", (8, 8), 1), ("lnn", (8, 7, 6), 2),
                                             ("lnn", (6, 5), 3)])
def test_numpy_kernel_gradient_equals_torch_autograd(kind, hidden, d):
    """The training gradient on NumPy views (the book's engine: the G-SympNet's and the LNN's
    closed forms, autograd for the LA-SympNet) equals plain autograd on the torch model's loss, with
    weights large enough that tanh bends."""
    m = models.build(C.ModelConfig.of(kind, hidden), d, generator=_gen(), dt=0.01)
    if kind != "lnn":
        m = _big(m)
    x = torch.randn(32, 2 * d, dtype=torch.float64, generator=_gen(1))
    y = torch.randn(32, 2 * d, dtype=torch.float64, generator=_gen(2))
    shapes = [tuple(p.shape) for p in m.parameters()]
    theta = torch.cat([p.detach().reshape(-1) for p in m.parameters()]).numpy().copy()
    grad = np.zeros_like(theta)
    lg, fw = m.numpy_kernel()
    loss = lg(npkernels.views(theta, shapes), npkernels.views(grad, shapes), x.numpy(), y.numpy())
    pred = m.flow_map(x) if kind != "lnn" else m.vector_field(x)
    if kind != "lnn":
        pred = (pred - x) / 0.01
    ref = ((pred - y) ** 2).sum() / 32
    ref_grads = torch.autograd.grad(ref, list(m.parameters()), allow_unused=True)
    ref_flat = torch.cat([(g if g is not None else torch.zeros_like(p)).reshape(-1)
                          for g, p in zip(ref_grads, m.parameters(), strict=True)])
    assert loss == pytest.approx(float(ref.detach()), rel=1e-12)
    np.testing.assert_allclose(grad, ref_flat.numpy(), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(fw(npkernels.views(theta, shapes), x.numpy()), pred.detach().numpy(), rtol=1e-12)


def test_g_sympnet_kernel_over_several_row_blocks_equals_autograd():
    """A batch longer than the kernel's row block (two whole blocks and a partial one) gives
    autograd's loss, gradient and map: the sums over blocks are the whole batch's."""
    from hnnbook.models import npsympnet

    B = 2 * npsympnet.ROW_BLOCK + 37
    m = _big(models.build(C.ModelConfig(kind="g_sympnet", module_widths=(7, 5, 4)), 2, generator=_gen(), dt=0.01))
    x = torch.randn(B, 4, dtype=torch.float64, generator=_gen(1))
    y = torch.randn(B, 4, dtype=torch.float64, generator=_gen(2))
    shapes = [tuple(p.shape) for p in m.parameters()]
    theta = torch.cat([p.detach().reshape(-1) for p in m.parameters()]).numpy().copy()
    grad = np.zeros_like(theta)
    lg, fw = m.numpy_kernel()
    loss = lg(npkernels.views(theta, shapes), npkernels.views(grad, shapes), x.numpy(), y.numpy())
    pred = (m.flow_map(x) - x) / 0.01
    ref = ((pred - y) ** 2).sum() / B
    ref_flat = torch.cat([g.reshape(-1) for g in torch.autograd.grad(ref, list(m.parameters()))])
    assert loss == pytest.approx(float(ref.detach()), rel=1e-12)
    np.testing.assert_allclose(grad, ref_flat.numpy(), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(fw(npkernels.views(theta, shapes), x.numpy()), pred.detach().numpy(), rtol=1e-12)


def test_la_kernel_on_separate_arrays_equals_it_on_views_of_one_vector():
    """The LA-SympNet kernel reads the engine's flat vector behind its views; handed separate arrays
    (no common vector) it copies them in and its gradient out, with the same result."""
    m = _big(models.build(C.ModelConfig(kind="la_sympnet", sublayer_counts=(2, 3)), 2, generator=_gen(), dt=0.01))
    x, y = (torch.randn(16, 4, dtype=torch.float64, generator=_gen(i)).numpy() for i in (1, 2))
    shapes = [tuple(p.shape) for p in m.parameters()]
    theta = torch.cat([p.detach().reshape(-1) for p in m.parameters()]).numpy().copy()
    lg, fw = m.numpy_kernel()
    grad = np.zeros_like(theta)
    loss = lg(npkernels.views(theta, shapes), npkernels.views(grad, shapes), x, y)
    P = [v.copy() for v in npkernels.views(theta, shapes)]
    G = [np.full(s, np.nan) for s in shapes]
    assert lg(P, G, x, y) == loss
    np.testing.assert_array_equal(np.concatenate([g.ravel() for g in G]), grad)
    np.testing.assert_array_equal(fw(P, x), fw(npkernels.views(theta, shapes), x))


def test_step_targets_are_forward_differences_at_the_same_states(small_data):
    x_d, _ = small_data.pairs("train")
    x_s, y_s = small_data.pairs("train", target="step")
    assert torch.equal(x_d, x_s)
    traj = small_data.trajectories[small_data.split["train"][0]]
    np.testing.assert_allclose(y_s[0].numpy(), (traj[2] - traj[1]) / small_data.config.dt)
    with pytest.raises(ValueError, match="target='flow'"):
        small_data.pairs("train", target="flow")


@pytest.mark.parametrize("kind, hidden, d", [("g_sympnet", (5, 4, 3), 2), ("la_sympnet", (3, 2, 2), 2)])
def test_sympnet_map_equals_the_plain_reference(kind, hidden, d):
    """The map through NumPy's tanh and BLAS equals plain torch operations (``hnnbook.reference``)."""
    from hnnbook import reference

    m = _big(models.build(C.ModelConfig.of(kind, hidden), d, generator=_gen(), dt=0.01))
    x = torch.randn(9, 2 * d, dtype=torch.float64, generator=_gen(1))
    with torch.no_grad():
        assert torch.allclose(m.flow_map(x), reference.plain_sympnet_map(kind, list(m.parameters()), x, hidden),
                              rtol=1e-13, atol=1e-14)


def test_lnn_field_equals_the_plain_pseudo_inverse_reference():
    """With the guard out of the way, the closed-form Euler–Lagrange field equals the plain
    pseudo-inverse recipe of Cranmer et al. (``hnnbook.reference``)."""
    from hnnbook import reference

    m = models.build(C.ModelConfig(kind="lnn", hidden=(16, 16), guard=1e-12), 2, generator=_gen())
    x = torch.randn(20, 4, dtype=torch.float64, generator=_gen(1))
    with torch.no_grad():
        assert torch.allclose(m.vector_field(x), reference.plain_lnn_field(m.net, x), rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("hidden, d", [((9,), 1), ((8, 7, 6), 2), ((6, 5), 3)])
def test_lnn_derivatives_and_their_gradient_equal_the_torch_twin_far_from_linear(hidden, d):
    """The NumPy kernel's ∂L̂/∂x and ∂²L̂/∂q̇∂x (forward over reverse) and their parameter gradient
    against any cotangent equal autograd through the torch twin (forward propagation of every
    unit's derivatives), with weights large enough that tanh's second and third derivatives count."""
    from hnnbook.models import lnn, nplnn

    m = _big(models.build(C.ModelConfig(kind="lnn", hidden=hidden), d, generator=_gen()))
    params = list(m.net.parameters())
    x = torch.randn(40, 2 * d, dtype=torch.float64, generator=_gen(1))
    g, h = lnn.tanh_lagrangian_derivatives(params, x, d)
    cg, ch = torch.randn(g.shape, dtype=torch.float64, generator=_gen(2)), torch.randn(h.shape, dtype=torch.float64, generator=_gen(3))
    ref = torch.autograd.grad((g * cg).sum() + (h * ch).sum(), params[:-1])  # the output bias is unused
    P = [p.detach().numpy() for p in params]
    grad, hess, tape = nplnn.derivatives(P, x.numpy(), d)
    np.testing.assert_allclose(grad, g.detach().numpy(), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(hess, h.detach().numpy(), rtol=1e-12, atol=1e-13)
    out = nplnn.backward(P, tape, cg.numpy(), ch.numpy(), d)
    assert [o.shape for o in out] == [tuple(p.shape) for p in params] and not out[-1].any()
    for o, r in zip(out[:-1], ref, strict=True):
        np.testing.assert_allclose(o, r.numpy(), rtol=1e-10, atol=1e-12)


def test_lnn_kernel_at_one_degree_of_freedom_equals_autograd_on_both_sides_of_the_guard():
    """At d = 1 the kernel solves Euler–Lagrange, forms the loss and differentiates both in one
    compiled pass (revision 5); with the guard at the median |∂²L̂/∂q̇²| of a strongly nonlinear
    network, half the rows take the exact solve and half the clamped one, and the loss and its
    gradient equal autograd through the torch field on every row, the field's values to the bit."""
    from hnnbook.models import lnn, npeuler, nplnn

    m = _big(models.build(C.ModelConfig(kind="lnn", hidden=(9, 8)), 1, generator=_gen()))
    x = torch.randn(64, 2, dtype=torch.float64, generator=_gen(1))
    y = torch.randn(64, 2, dtype=torch.float64, generator=_gen(2))
    params = list(m.net.parameters())
    _, h = lnn.tanh_lagrangian_derivatives(params, x, 1)
    mid = h[:, 0, 1].detach().abs().sort().values[31:33]
    m.guard = float(mid.mean())  # between two rows' |m|: no row sits on the switch, where round-off decides
    live = (h[:, 0, 1].detach() ** 2 >= m.guard ** 2).numpy()
    assert live.sum() == 32  # both branches taken, half each
    shapes = [tuple(p.shape) for p in m.parameters()]
    theta = torch.cat([p.detach().reshape(-1) for p in m.parameters()]).numpy().copy()
    grad = np.zeros_like(theta)
    lg, fw = m.numpy_kernel()
    loss = lg(npkernels.views(theta, shapes), npkernels.views(grad, shapes), x.numpy(), y.numpy())
    pred = m.vector_field(x)
    ref = ((pred - y) ** 2).sum() / 64
    ref_flat = torch.cat([(g if g is not None else torch.zeros_like(p)).reshape(-1) for g, p in
                          zip(torch.autograd.grad(ref, params, allow_unused=True), params, strict=True)])
    assert loss == pytest.approx(float(ref.detach()), rel=1e-13)
    np.testing.assert_allclose(grad, ref_flat.numpy(), rtol=1e-10, atol=1e-13)
    # the field inside the pass is euler_lagrange's to the bit: scored against that field as its
    # target, every row's error is exactly zero
    P = [p.detach().numpy() for p in params]
    g_, h_, _ = nplnn.derivatives(P, x.numpy(), 1)
    field = lnn.euler_lagrange(torch.from_numpy(g_), torch.from_numpy(h_), x, 1, m.guard).numpy()
    assert npeuler.el1_loss(g_, h_, x.numpy(), field, m.guard, 1.0, np.empty((64, 2)), np.empty((64, 1, 2))) == 0.0


@pytest.mark.parametrize("d", [2, 3])
def test_lnn_kernel_in_several_dimensions_equals_autograd_where_the_guard_acts_and_where_not(d):
    """At d > 1 the kernel solves Euler–Lagrange and differentiates it in closed form (revision
    6): exactly where every |eigenvalue| of ∂²L̂/∂q̇² is above the guard, through its Jacobi
    eigendecomposition elsewhere; with the guard at the median of the rows' smallest |eigenvalue|
    half the rows go each way, and the loss and its gradient equal autograd through the torch
    field (LAPACK's eigh and solve), as they do with every row solved exactly (guard 0) and with
    none (a guard above every eigenvalue)."""
    from hnnbook.models import lnn

    m = _big(models.build(C.ModelConfig(kind="lnn", hidden=(9, 8)), d, generator=_gen()))
    x = torch.randn(64, 2 * d, dtype=torch.float64, generator=_gen(1))
    y = torch.randn(64, 2 * d, dtype=torch.float64, generator=_gen(2))
    params = list(m.net.parameters())
    _, h = lnn.tanh_lagrangian_derivatives(params, x, d)
    low = torch.linalg.eigvalsh(h[:, :, d:].detach()).abs().min(1).values.sort().values
    shapes = [tuple(p.shape) for p in m.parameters()]
    theta = torch.cat([p.detach().reshape(-1) for p in m.parameters()]).numpy().copy()
    for guard, n_solved in ((0.0, 64), (float(low[31:33].mean()), 32), (2.0 * float(low[-1]), 0)):
        m.guard = guard
        assert int((low >= guard).sum()) == n_solved
        grad = np.zeros_like(theta)
        lg, _ = m.numpy_kernel()
        loss = lg(npkernels.views(theta, shapes), npkernels.views(grad, shapes), x.numpy(), y.numpy())
        ref = ((m.vector_field(x) - y) ** 2).sum() / 64
        ref_flat = torch.cat([(g if g is not None else torch.zeros_like(p)).reshape(-1) for g, p in
                              zip(torch.autograd.grad(ref, params, allow_unused=True), params, strict=True)])
        assert loss == pytest.approx(float(ref.detach()), rel=1e-12)
        np.testing.assert_allclose(grad, ref_flat.numpy(), rtol=1e-9, atol=1e-12)


def test_lnn_euler_lagrange_cotangents_equal_finite_differences_at_repeated_eigenvalues():
    """Where autograd through ``eigh`` is undefined (repeated eigenvalues of ∂²L̂/∂q̇²), the closed
    form's cotangents are the derivatives of its own loss: central differences of the summed
    error over every entry of both derivative arrays agree with them, on rows with a repeated
    eigenvalue beside a guarded one, two of equal size and opposite sign, all three equal (the
    exact solve) and none repeated. A row's M is rotated by one orthogonal matrix, so the Jacobi
    rotations have work to do."""
    from hnnbook.models import npeuler

    rng = np.random.default_rng(3)
    d, guard = 3, 0.01
    Q, _ = np.linalg.qr(rng.standard_normal((d, d)))
    lams = [(0.02, 0.02, 0.005), (0.03, -0.03, 0.001), (0.02, 0.02, 0.02), (0.5, 0.2, -0.3)]
    B = len(lams)
    hess = rng.standard_normal((B, d, 2 * d)) * 0.01
    for i, lam in enumerate(lams):
        hess[i, :, d:] = Q @ np.diag(lam) @ Q.T
    grad, x, y = (rng.standard_normal((B, 2 * d)) for _ in range(3))

    def total(gr, he, g_grad=None, g_hess=None):  # scale 2: the cotangents of the sum itself
        g_grad = np.empty((B, 2 * d)) if g_grad is None else g_grad
        g_hess = np.empty((B, d, 2 * d)) if g_hess is None else g_hess
        return npeuler.eln_loss(gr, he, x, y, guard, 2.0, g_grad, g_hess)

    g_grad, g_hess = np.empty((B, 2 * d)), np.empty((B, d, 2 * d))
    total(grad, hess, g_grad, g_hess)
    h = 1e-9
    for arr, cot, f in ((hess, g_hess, lambda a: total(grad, a)), (grad, g_grad, lambda a: total(a, hess))):
        fd = np.empty_like(arr)
        for idx in np.ndindex(arr.shape):
            up, down = arr.copy(), arr.copy()
            up[idx] += h
            down[idx] -= h
            fd[idx] = (f(up) - f(down)) / (2 * h)
        np.testing.assert_allclose(cot, fd, rtol=0, atol=1e-5 * np.abs(cot).max())


def test_lnn_kernel_on_its_workspace_is_the_kernel_on_new_arrays_and_refuses_an_overwritten_tape():
    """The workspace only keeps the arrays: derivatives and gradient equal those on new arrays to
    the bit, step after step; a backward whose tape a later forward overwrote raises."""
    from hnnbook.models import nplnn

    m = _big(models.build(C.ModelConfig(kind="lnn", hidden=(7, 6)), 2, generator=_gen()))
    P = [p.detach().numpy() for p in m.net.parameters()]
    ws = nplnn.Workspace()
    for seed in (1, 2):
        x = torch.randn(30, 4, dtype=torch.float64, generator=_gen(seed)).numpy()
        cg, ch = np.random.default_rng(seed).standard_normal((30, 4)), np.random.default_rng(seed).standard_normal((30, 2, 4))
        fresh, kept = nplnn.derivatives(P, x, 2), nplnn.derivatives(P, x, 2, ws)
        assert fresh[0].tobytes() == kept[0].tobytes() and fresh[1].tobytes() == kept[1].tobytes()
        for a, b in zip(nplnn.backward(P, fresh[2], cg, ch, 2), nplnn.backward(P, kept[2], cg, ch, 2), strict=True):
            assert a.tobytes() == b.tobytes()
    _, _, tape = nplnn.derivatives(P, x, 2, ws)
    nplnn.derivatives(P, x, 2, ws)
    with pytest.raises(RuntimeError, match="tape was overwritten"):
        nplnn.backward(P, tape, cg, ch, 2)
