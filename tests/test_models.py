"""hnnbook.models: parameter counts, J∇Ĥ, closed-form gradients equal autograd's."""

import numpy as np
import pytest
import torch

from hnnbook import integrators as I
from hnnbook import models, reference
from hnnbook.config import ModelConfig
from hnnbook.models import kernels, npkernels


def _build(kind, dim=1, seed=0):
    return models.build(ModelConfig(kind=kind), dim, generator=torch.Generator().manual_seed(seed))


@pytest.mark.parametrize("kind, dim, hidden, count", [
    ("mlp", 1, (64, 64, 64), 8_642), ("hnn", 1, (64, 64, 64), 8_577),      # paper §3.2
    ("mlp", 3, (128, 128, 128), 34_694), ("hnn", 3, (128, 128, 128), 34_049),  # paper §6
    ("separable_hnn", 1, (45, 45, 45), 8_552),  # within 0.3 % of the HNN's 8,577
])
def test_parameter_counts(kind, dim, hidden, count):
    """Exact trainable-parameter counts of the paper's architectures."""
    m = models.build(ModelConfig.of(kind, hidden), dim)
    assert models.count_parameters(m) == count


def test_hnn_field_equals_j_grad_h():
    """The HNN's field equals (∂Ĥ/∂p, -∂Ĥ/∂q) computed by autograd on Ĥ."""
    m = _build("hnn")
    x = torch.randn(200, 2, dtype=torch.float64, requires_grad=True)
    (g,) = torch.autograd.grad(m.hamiltonian(x).sum(), x)
    assert torch.allclose(m.vector_field(x.detach()), torch.stack([g[:, 1], -g[:, 0]], 1), atol=1e-14)


def _divergence(field, x):
    """∂f_q/∂q + ∂f_p/∂p per sample, by autograd (samples are independent)."""
    x = x.clone().requires_grad_(True)
    f = field(x)
    return sum(torch.autograd.grad(f[:, i].sum(), x, retain_graph=True)[0][:, i] for i in range(x.shape[1]))


def test_hnn_field_is_divergence_free():
    """A Hamiltonian field has zero divergence: ∂(∂Ĥ/∂p)/∂q - ∂(∂Ĥ/∂q)/∂p = 0."""
    m = _build("hnn")

    def field(z):
        (g,) = torch.autograd.grad(m.hamiltonian(z).sum(), z, create_graph=True)
        return torch.stack([g[:, 1], -g[:, 0]], 1)

    div = _divergence(field, torch.randn(50, 2, dtype=torch.float64))
    assert float(div.abs().max()) < 1e-13


def test_mlp_field_is_not_divergence_free():
    """The MLP has no such structure (so the previous test can fail)."""
    m = _build("mlp")
    div = _divergence(m.net, torch.randn(50, 2, dtype=torch.float64))
    assert float(div.abs().max()) > 1e-3


def test_state_dict_loads_into_plain_sequential():
    """A stored model loads into a plain nn.Sequential(Linear, Tanh, ...) without hnnbook."""
    m = _build("hnn")
    plain = torch.nn.Sequential(*[torch.nn.Linear(a, b, dtype=torch.float64) if i % 2 == 0 else torch.nn.Tanh()
                                  for i, (a, b) in enumerate([(2, 64), (0, 0), (64, 64), (0, 0), (64, 64), (0, 0), (64, 1)])])
    plain.load_state_dict({k.removeprefix("net."): v for k, v in m.state_dict().items()})
    x = torch.randn(30, 2, dtype=torch.float64)
    assert torch.allclose(plain(x).squeeze(-1), m.hamiltonian(x), atol=1e-14)


def test_tanh_kernel_matches_torch_tanh():
    """tanh = 2σ(2z) - 1 agrees with torch.tanh to 4e-16 absolute."""
    z = torch.linspace(-40, 40, 100_001, dtype=torch.float64)
    assert float((kernels.tanh(z) - torch.tanh(z)).abs().max()) < 4e-16


def test_numpy_tanh_matches_numpy_tanh():
    """The NumPy kernels' tanh, 1 - 2 / (exp(2z) + 1), agrees with np.tanh to 4e-16 absolute,
    saturating to ±1 (exp overflow to inf gives exactly 1)."""
    z = np.linspace(-800, 800, 200_001).reshape(-1, 1)
    h = z.copy()
    with np.errstate(over="ignore"):
        npkernels._add_row_double(h, np.zeros(1))
        np.exp(h, out=h)
    npkernels._tanh_from_exp(h)
    assert np.abs(h - np.tanh(z)).max() < 4e-16 and h.max() == 1.0 and h.min() == -1.0


@pytest.mark.parametrize("kind, dim", [("mlp", 1), ("hnn", 1), ("mlp", 3), ("hnn", 3), ("separable_hnn", 1),
                                       ("separable_hnn", 2)])
def test_closed_form_gradient_equals_autograd(kind, dim):
    """Loss and parameter gradient of the kernels equal the plain autograd path (double
    backward for the HNN) to round-off."""
    m = _build(kind, dim, seed=5)
    x = torch.randn(257, 2 * dim, dtype=torch.float64)
    y = torch.randn(257, 2 * dim, dtype=torch.float64)
    params = [p.detach() for p in m.parameters()]
    flat = torch.zeros(sum(p.numel() for p in params), dtype=torch.float64)
    grads = kernels.views(flat, [tuple(p.shape) for p in params])
    loss = m.kernel()[0](params, grads, x, y)
    if kind == "separable_hnn":
        field = m.vector_field_autograd(x, create_graph=True)
    else:
        field = reference.plain_field(kind, m.net, x, create_graph=True)
    ref = ((field - y) ** 2).sum(-1).mean()
    ref.backward()
    ref_g = torch.cat([(p.grad if p.grad is not None else torch.zeros_like(p)).reshape(-1)
                       for p in m.parameters()])
    assert loss == pytest.approx(float(ref.detach()), rel=1e-13)
    assert float((flat - ref_g).abs().max()) <= 1e-13 * float(ref_g.abs().max())
    # the NumPy kernels (the CPU training path): the same loss, gradient and field
    theta = torch.cat([p.reshape(-1) for p in params]).numpy().copy()
    np_flat = np.full_like(theta, np.nan)  # every entry must be written
    shapes = [tuple(p.shape) for p in params]
    loss_and_grad, forward = m.numpy_kernel()
    np_loss = loss_and_grad(npkernels.views(theta, shapes), npkernels.views(np_flat, shapes), x.numpy(), y.numpy())
    assert np_loss == pytest.approx(float(ref.detach()), rel=1e-13)
    assert np.abs(np_flat - ref_g.numpy()).max() <= 1e-13 * float(ref_g.abs().max())
    f = forward(npkernels.views(theta, shapes), x.numpy())
    np.testing.assert_allclose(f, m.vector_field(x).detach().numpy(), rtol=0, atol=1e-14)


def test_separable_width_is_matched_to_the_hnn():
    """The separable HNN's width is the largest whose parameter count stays at or below the HNN's,
    within 1 % of it."""
    for dim, target in ((1, 8_577), (2, 8_705)):
        h = models.matched_width(target, dim)
        n = models.count_parameters(models.build(ModelConfig(kind="separable_hnn", hidden=(h, h, h)), dim))
        n_up = models.count_parameters(models.build(ModelConfig(kind="separable_hnn", hidden=(h + 1,) * 3), dim))
        assert n <= target < n_up and (target - n) / target < 0.01


def test_separable_hnn_has_zero_mixed_derivative():
    """∂²Ĥ/∂q∂p of the separable HNN is zero to round-off (and its field is J∇Ĥ); the generic HNN's is not."""
    for kind, zero in (("separable_hnn", True), ("hnn", False)):
        m = _build(kind)
        x = torch.randn(100, 2, dtype=torch.float64, requires_grad=True)
        (g,) = torch.autograd.grad(m.hamiltonian(x).sum(), x, create_graph=True)
        mixed = torch.autograd.grad(g[:, 0].sum(), x)[0][:, 1]
        assert (float(mixed.abs().max()) < 1e-14) == zero
        assert torch.allclose(m.vector_field(x.detach()), torch.stack([g[:, 1], -g[:, 0]], 1).detach(), atol=1e-14)


def test_verlet_accepts_the_separable_model():
    """Velocity Verlet (symplectic) runs on the separable HNN without the diagnostic flag."""
    m = _build("separable_hnn")
    x0 = torch.randn(4, 2, dtype=torch.float64)
    assert m.separable
    assert I.integrate(m, x0, dt=0.01, n_steps=3, method=I.VERLET).states.shape == (4, 4, 2)


@pytest.mark.parametrize("kind, dim", [("mlp", 1), ("hnn", 1), ("separable_hnn", 1), ("hnn", 3), ("mlp", 2),
                                       ("second_order", 1), ("newtonian", 1), ("second_order", 3), ("newtonian", 2)])
def test_numpy_inference_field_equals_model_field(kind, dim):
    """The NumPy inference field (used in rollouts) equals the model's torch field to round-off;
    a second-order or Newtonian net's q-part is p itself, bit for bit."""
    m = _build(kind, dim, seed=2)
    x = torch.randn(40, 2 * dim, dtype=torch.float64)
    f = models.fast(m)
    assert isinstance(f, models.FastField) and f.separable == m.separable
    if kind in ("second_order", "newtonian"):
        assert torch.equal(f.vector_field(x)[:, :dim], x[:, dim:])
    with torch.no_grad():
        assert float((f.vector_field(x) - m.vector_field(x)).abs().max()) < 1e-14


@pytest.mark.parametrize("kind", ["mlp", "hnn", "separable_hnn", "newtonian"])
def test_inference_revisions_differ_by_round_off_and_are_chosen_by_context(kind):
    """The inference field's revisions (1: ``np.tanh``; 2: ``tanh`` from NumPy's ``exp``; 3: from
    the compiled ``exp``) agree to round-off without being the same arithmetic; a field is built at
    :data:`REVISION` unless ``at_revision`` says otherwise, and a revision that does not exist is
    refused by name."""
    from hnnbook.models import inference

    m = _build(kind, 1, seed=4)
    x = torch.randn(64, 2, dtype=torch.float64)
    fields = {r: inference.FastField(m, revision=r).field_numpy(x.numpy()) for r in (1, 2, 3, 4)}
    for a, b in ((1, 2), (2, 3), (1, 3)):
        assert np.abs(fields[a] - fields[b]).max() < 1e-14 and not np.array_equal(fields[a], fields[b])
    assert np.array_equal(fields[3], fields[4])  # revision 4 changed the SympNets' maps alone
    assert models.fast(m).revision == inference.REVISION == 4
    assert np.array_equal(models.fast(m).field_numpy(x.numpy()), fields[4])
    with inference.at_revision(1):
        assert models.fast(m).revision == 1 and np.array_equal(models.fast(m).field_numpy(x.numpy()), fields[1])
    assert inference.current_revision() == 4
    for bad in (0, 5, "2", True):
        with pytest.raises(ValueError, match=r"inference_revision=.* is invalid: allowed one of \[1, 2, 3, 4\]"):
            inference.FastField(m, revision=bad)


@pytest.mark.parametrize("revision", [1, 2, 3])
@pytest.mark.parametrize("kind, dim", [("mlp", 1), ("hnn", 1), ("separable_hnn", 1), ("hnn", 3),
                                       ("second_order", 1), ("newtonian", 2)])
def test_stacked_field_gives_each_model_the_bits_of_its_own_field(kind, dim, revision):
    """Several models' small batches evaluated as one (:class:`~hnnbook.models.inference.StackedField`,
    what the test-orbit rollouts use): each model's rows equal its own :class:`FastField`'s bit for
    bit, at every revision and batch size, so stacking never moves a stored result."""
    from hnnbook.models import inference

    ms = [_build(kind, dim, seed=s) for s in (3, 5, 8)]
    for N in (1, 2, 15, 64):
        x = torch.randn(3 * N, 2 * dim, dtype=torch.float64, generator=torch.Generator().manual_seed(N)).numpy()
        with inference.at_revision(revision):
            st = inference.stack(ms)
            one = [inference.FastField(m).field_numpy(x[s * N:(s + 1) * N]) for s, m in enumerate(ms)]
        assert isinstance(st, inference.StackedField) and (st.n, st.revision, st.separable) == (3, revision, ms[0].separable)
        got = st.field_numpy(x)
        assert got.shape == x.shape
        for s in range(3):
            assert np.array_equal(got[s * N:(s + 1) * N], one[s]), (kind, revision, N, s)


def test_stack_only_models_of_one_kind_and_shape_with_a_numpy_field():
    from hnnbook.models import inference

    a, b = _build("hnn", seed=1), _build("hnn", seed=2)
    assert inference.stack([a, b]) is not None
    wide = models.build(ModelConfig.of("hnn", (32, 32)), 1, generator=torch.Generator().manual_seed(0))
    maps = [models.build(ModelConfig(kind="la_sympnet"), 1, dt=0.1) for _ in range(2)]
    for refused in ([a], [a, _build("mlp")], [a, wide], maps,
                    [inference.FastField(a), inference.FastField(b)]):
        assert inference.stack(refused) is None


@pytest.mark.parametrize("kind, dim", [("g_sympnet", 1), ("la_sympnet", 1), ("g_sympnet", 2), ("la_sympnet", 2)])
def test_sympnet_maps_roll_out_through_numpy_from_revision_4(kind, dim):
    """From inference revision 4 a SympNet's map is rolled out by its NumPy kernel's map
    (:class:`~hnnbook.models.inference.FastMap`), equal to the model's own to round-off, step by
    step and over a rollout; at an earlier revision ``fast`` leaves the model as it is (torch), so a
    result of revisions 1-3 is still evaluated as it was computed."""
    from hnnbook.models import inference

    m = models.build(ModelConfig.of(kind, (6, 5, 4)), dim, generator=torch.Generator().manual_seed(3), dt=0.1)
    x = torch.randn(15, 2 * dim, dtype=torch.float64, generator=torch.Generator().manual_seed(4))
    f = models.fast(m)
    assert isinstance(f, inference.FastMap) and f.is_map and f.dt == m.dt and inference.MAPS_IN_NUMPY == 4
    with torch.no_grad():
        assert float((f.flow_map(x) - m.flow_map(x)).abs().max()) < 1e-14
        roll = [I.integrate(g, x, dt=0.1, n_steps=20, method=I.LEARNED_MAP).states for g in (f, m)]
    assert float((roll[0] - roll[1]).abs().max()) < 1e-12
    with inference.at_revision(3):
        assert models.fast(m) is m


def test_revisions_name_the_field_and_the_runnable_revisions():
    from hnnbook.models.revisions import Revisions

    r = Revisions("kernel_revision", {1: "exp", 2: "compiled"}, 2)
    assert r.current() == 2 and r.way() == "compiled" and r.way(1) == "exp" and r.stored({}) == 1
    with r.at(1):
        assert r.current() == 1 and r.way() == "exp"
    assert r.current() == 2
    for bad in (0, 3, "1", True, 1.0):
        with pytest.raises(ValueError, match=r"kernel_revision=.* is invalid: allowed one of \[1, 2\]"):
            r.check(bad)
    with pytest.raises(ValueError, match=r"current=3 is invalid: allowed one of \[1, 2\]"):
        Revisions("x", {1: "exp", 2: "compiled"}, 3)


@pytest.mark.parametrize("kind, dim", [("mlp", 1), ("hnn", 1), ("hnn", 3), ("mlp", 2)])
def test_compiled_rk4_step_equals_rk4_on_the_model_field(kind, dim):
    """The compiled field + RK4 step (the compute-cost chapter's path) is RK4 on the model's own
    field, to round-off, at batch 1 and at a rollout batch."""
    from hnnbook.integrators import FusedRK4
    from hnnbook.models.compiled import compiled

    m = _build(kind, dim, seed=3)
    c = compiled(m)
    for batch in (1, 15):
        x = 0.5 * torch.randn(batch, 2 * dim, dtype=torch.float64)
        with torch.no_grad():
            want, _ = I.RK4_METHOD.step(m.vector_field, x, 0.01)
            assert float((torch.from_numpy(c.field_numpy(x.numpy())) - m.vector_field(x)).abs().max()) < 1e-14
        got, _ = FusedRK4.step(c, x, 0.01)
        assert got.shape == (batch, 2 * dim) and float(np.abs(got - want.numpy()).max()) < 1e-14


def test_compiled_field_refuses_the_separable_model():
    from hnnbook.models.compiled import compiled

    with pytest.raises(ValueError, match="model.kind='separable_hnn'"):
        compiled(_build("separable_hnn", 1, seed=0))


def test_calling_a_model_gives_its_vector_field_for_every_kind():
    """``model(x)`` has one meaning: dx/dt (the HNNs' Ĥ is ``hamiltonian(x)``)."""
    x = torch.randn(5, 2, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    for kind, hidden in (("mlp", (64, 64, 64)), ("hnn", (64, 64, 64)), ("separable_hnn", (45, 45, 45))):
        m = models.build(ModelConfig.of(kind, hidden), 1)
        with torch.no_grad():
            assert torch.equal(m(x), m.vector_field(x)), kind
