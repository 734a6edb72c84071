"""The ladder's rungs between the MLP and the HNN (issue 31): the second-order net and the Newtonian
net have q̇ = p built in, learn the acceleration only, train through the MLP's NumPy kernel with
the gradient of the protocol's loss, and are parameter-matched to each system's MLP."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from hnnbook import config as C
from hnnbook import models, systems
from hnnbook.models import npkernels


def _gen(seed=0):
    return torch.Generator().manual_seed(seed)


def _big(model):
    with torch.no_grad():  # weights large enough that tanh bends
        for p in model.parameters():
            p.mul_(3.0)
    return model


@pytest.mark.parametrize("kind", ["second_order", "newtonian"])
@pytest.mark.parametrize("d", [1, 2, 3])
def test_the_position_rate_is_the_momentum_and_the_newtonian_force_ignores_it(kind, d):
    m = _big(models.build(C.ModelConfig(kind=kind, hidden=(7, 5)), d, generator=_gen()))
    x = torch.randn(11, 2 * d, dtype=torch.float64, generator=_gen(1))
    with torch.no_grad():
        f = m.vector_field(x)
        assert torch.equal(f[:, :d], x[:, d:]) and f.shape == x.shape
        moved = x.clone()
        moved[:, d:] += 0.7
        changed = (m.vector_field(moved)[:, d:] - f[:, d:]).abs().max()
    assert (changed == 0) if kind == "newtonian" else (changed > 1e-3)
    assert m.separable == (kind == "newtonian")


@pytest.mark.parametrize("kind", ["second_order", "newtonian"])
def test_both_kernels_give_the_loss_and_gradient_of_autograd_on_the_full_state_loss(kind):
    """The protocol's loss (1/B) Σ ‖field − y‖² over all 2d components, its gradient by autograd,
    equals the NumPy kernel's and the torch kernel's."""
    d = 2
    m = _big(models.build(C.ModelConfig(kind=kind, hidden=(6, 5)), d, generator=_gen()))
    x = torch.randn(9, 2 * d, dtype=torch.float64, generator=_gen(2))
    y = torch.randn(9, 2 * d, dtype=torch.float64, generator=_gen(3))
    params = list(m.parameters())
    loss = ((m.vector_field(x) - y) ** 2).sum() / x.shape[0]
    want = torch.autograd.grad(loss, params)
    P = [p.detach().numpy().copy() for p in params]
    G = [np.zeros_like(p) for p in P]
    lg, fwd = m.numpy_kernel()
    got = lg(P, G, x.numpy(), y.numpy())
    assert got == pytest.approx(loss.item(), rel=1e-12)
    for g, w in zip(G, want, strict=True):
        np.testing.assert_allclose(g, w.numpy(), rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(fwd(P, x.numpy()), m.vector_field(x).detach().numpy(), rtol=1e-12, atol=1e-14)
    tl, _ = m.kernel()
    Gt = [torch.zeros_like(p) for p in params]
    assert tl([p.detach() for p in params], Gt, x, y).item() == pytest.approx(loss.item(), rel=1e-12)
    for g, w in zip(Gt, want, strict=True):
        torch.testing.assert_close(g, w, rtol=1e-10, atol=1e-13)


def test_the_fixed_component_adds_a_constant_and_no_gradient():
    """Training on the ṗ components only (the alternative loss) takes the same steps: the gradient
    is the MLP kernel's on ṗ alone, and the loss differs by (1/B) Σ ‖p − q̇‖², which holds no parameter."""
    d = 1
    m = _big(models.build(C.ModelConfig(kind="second_order", hidden=(5,)), d, generator=_gen()))
    x, y = np.random.default_rng(0).normal(size=(2, 13, 2 * d))
    P = [p.detach().numpy().copy() for p in m.parameters()]
    G, G_acc = [np.zeros_like(p) for p in P], [np.zeros_like(p) for p in P]
    full = m.numpy_kernel()[0](P, G, x, y)
    acc = npkernels.mlp_loss_and_grad(P, G_acc, x, np.ascontiguousarray(y[:, d:]), npkernels.Workspace((2, 5, 1)))
    assert full - acc == pytest.approx(((x[:, d:] - y[:, :d]) ** 2).sum() / 13, rel=1e-12)
    for a, b in zip(G, G_acc, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("system", list(C.LADDER_WIDTHS))
def test_every_ladder_rung_is_matched_to_the_systems_mlp_within_one_percent(system):
    cfg = C.ladder(system)
    dim = systems.get(cfg.data.system).dim
    count = {m.kind: models.count_parameters(models.build(m, dim, dt=cfg.data.dt)) for m in cfg.models}
    assert [m.kind for m in cfg.models] == ["mlp", "second_order", "newtonian", "separable_hnn", "hnn"]
    for k in ("second_order", "newtonian"):
        assert abs(count[k] / count["mlp"] - 1) < 0.01, (system, k, count)
    with pytest.raises(ValueError, match="system='double_pendulum' is invalid: allowed one of"):
        C.ladder("double_pendulum")


def test_the_ladder_shares_the_committed_models_of_its_systems_experiments():
    """Only the two new rungs are new trainings: the MLP, separable HNN and HNN of each ladder are
    the models its system's own experiment committed (same keys)."""
    from hnnbook.experiments import registry

    for system, other in (("pendulum", "baselines_pendulum"), ("henon_heiles", "henon_heiles"),
                          ("kepler", "baselines_kepler")):
        ladder = {j.location()[1] for j in registry.get(f"ladder_{system}").jobs(C.ladder(system))}
        theirs = {j.location()[1] for j in registry.get(other).jobs(registry.get(other).preset())}
        new = {j.model.kind for j in registry.get(f"ladder_{system}").jobs(C.ladder(system))
               if j.location()[1] not in theirs}
        assert new == {"second_order", "newtonian"} and len(ladder - theirs) == 10


@pytest.mark.parametrize("kind", ["second_order", "newtonian"])
def test_the_field_equals_the_plain_reference(kind):
    """The model's field through the book's kernels equals the plain ``nn.Sequential`` way
    (``hnnbook.reference``, what the speed benchmarks price it against)."""
    from hnnbook import reference

    m = _big(models.build(C.ModelConfig(kind=kind, hidden=(6, 4)), 3, generator=_gen()))
    x = torch.randn(8, 6, dtype=torch.float64, generator=_gen(5))
    with torch.no_grad():
        torch.testing.assert_close(m.vector_field(x), reference.plain_field(kind, m.net, x, create_graph=False),
                                   rtol=1e-13, atol=1e-14)
