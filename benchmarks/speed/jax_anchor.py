"""The book's training step beside the same step in JAX, for every model kind the book trains.

Usage: ``python benchmarks/speed/jax_anchor.py [--repeats 7] [--steps 16] [--kinds hnn,lnn] [--out DIR]``
(needs the optional ``bench`` extra: ``pip install -e '.[bench]' -c constraints.txt``; JAX is never
a dependency of the book).

For each (system, model) of ``price.py``'s experiments, at the book's widths and a batch of 512
float64 states: ``--steps`` training steps (loss, gradient and an Adam update, lr 10⁻³) on as
many batches, by

- the book's engine: the model's NumPy/Numba kernel (``model.numpy_kernel()``) and the engine's
  Adam (``npkernels.adam``), one call per step, as the training loop makes them;
- JAX: the fastest form JAX offers a user, the loss written once per kind (the plain reference's
  mathematics, :mod:`hnnbook.reference`: J∇Ĥ by ``jax.grad``, the LNN's Hessians by
  ``jax.hessian`` and the guarded Euler–Lagrange solve, the SympNets' maps) with Adam inside one
  ``jax.jit``-compiled ``lax.scan`` over the steps, float64, XLA on one thread;

interleaved round by round (``_common.interleaved``), after a compile-and-warm-up call. The two
start from the same parameters (the model's seed-0 initialisation) and the same batches. Writes
``<out>/jax_anchor.jsonl`` (with ``--kinds``, only those kinds' rows are replaced; the CPU in
``machine.json`` beside it) and a table on stdout: per step, ours, JAX's, and JAX/ours with its interquartile range over the rounds (above 1: the book is
ahead), and how closely the two sides' first gradients agree (relative to the largest: the two
compute the same step). Beside them, the floor of the book's arithmetic (``floor.py``'s count of
the products and tanh evaluations a step cannot avoid, timed as a third side in the same rounds)
and JAX over it, per round: the most any implementation of that arithmetic could lead JAX by.
Measurements, not tests.
"""

from __future__ import annotations

import os

# one thread for XLA, as for torch and BLAS (set before JAX is imported)
os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
os.environ.setdefault("JAX_ENABLE_X64", "1")

import json  # noqa: E402
import statistics  # noqa: E402

import _common  # noqa: E402
import floor  # noqa: E402
import numpy as np  # noqa: E402
import price  # noqa: E402
import torch  # noqa: E402

import hnnbook as hb  # noqa: E402
from hnnbook import host, models  # noqa: E402
from hnnbook.models import npkernels  # noqa: E402

LR, BETA1, BETA2, EPS = 1e-3, 0.9, 0.999, 1e-8


def _net(params, z):
    """A tanh network on ``z`` (one state or a batch): torch's ``Linear`` layout, ``W`` (out, in)."""
    import jax.numpy as jnp

    for i in range(0, len(params) - 2, 2):
        z = jnp.tanh(z @ params[i].T + params[i + 1])
    return z @ params[-2].T + params[-1]


def field_fn(kind: str, model, dim: int):
    """``field(params, x)`` of ``kind`` in JAX, the plain reference's mathematics."""
    import jax
    import jax.numpy as jnp

    d = dim
    if kind == "mlp":
        return _net
    if kind in ("second_order", "newtonian"):
        return lambda P, x: jnp.concatenate([x[:, d:], _net(P, x if kind == "second_order" else x[:, :d])], 1)
    if kind == "hnn":
        def hnn(P, x):
            g = jax.grad(lambda z: _net(P, z).sum())(x)
            return jnp.concatenate([g[:, d:], -g[:, :d]], 1)
        return hnn
    if kind == "separable_hnn":
        n = model._n_kinetic

        def separable(P, x):
            gt = jax.grad(lambda p: _net(P[:n], p).sum())(x[:, d:])
            gv = jax.grad(lambda q: _net(P[n:], q).sum())(x[:, :d])
            return jnp.concatenate([gt, -gv], 1)
        return separable
    if kind == "lnn":
        g2 = model.guard ** 2

        def lnn(P, x):
            lag = lambda z: _net(P, z)[0]  # noqa: E731
            g, h = jax.vmap(jax.grad(lag))(x), jax.vmap(jax.hessian(lag))(x)
            v = x[:, d:]
            M, C = h[:, d:, d:], h[:, d:, :d]
            rhs = g[:, :d] - jnp.einsum("bjk,bk->bj", C, v)
            if d == 1:
                m = M[:, 0, 0]
                acc = (m * rhs[:, 0] / jnp.maximum(m * m, g2))[:, None]
            else:  # the guarded solve per eigen-direction (the book solves where the guard is silent)
                lam, V = jnp.linalg.eigh(M)
                acc = jnp.einsum("bjk,bk->bj", V, lam / jnp.maximum(lam * lam, g2) * jnp.einsum("bkj,bk->bj", V, rhs))
            return jnp.concatenate([v, acc], 1)
        return lnn
    sizes, dt = model.sizes, model.dt

    def sympnet(P, x):
        q, p = x[:, :d], x[:, d:]
        if kind == "g_sympnet":
            for i in range(len(sizes)):
                K, a, b = P[3 * i:3 * i + 3]
                if i % 2 == 0:
                    p = p + (jnp.tanh(q @ K.T + b) * a) @ K
                else:
                    q = q + (jnp.tanh(p @ K.T + b) * a) @ K
        else:
            i = 0
            for layer, m in enumerate((*sizes, sizes[-1])):
                for j in range(m):
                    S = P[i + j] + P[i + j].T
                    if j % 2 == 0:
                        p = p + q @ S
                    else:
                        q = q + p @ S
                q, p = q + P[i + m], p + P[i + m + 1]
                i += m + 2
                if layer < len(sizes):
                    if layer % 2 == 0:
                        p = p + jnp.tanh(q) * P[i]
                    else:
                        q = q + jnp.tanh(p) * P[i]
                    i += 1
        return (jnp.concatenate([q, p], 1) - x) / dt
    return sympnet


def jax_epoch(field):
    """``steps(params, m, v, t, xs, ys)``: one Adam step per batch of ``xs``, in one ``lax.scan``."""
    import jax
    import jax.numpy as jnp

    def loss(P, x, y):
        return ((field(P, x) - y) ** 2).sum(-1).mean()

    grad = jax.grad(loss)

    def step(carry, batch):
        P, m, v, t = carry
        t = t + 1
        g = grad(P, *batch)
        m = [mi + (1 - BETA1) * (gi - mi) for mi, gi in zip(m, g, strict=True)]
        v = [vi * BETA2 + (1 - BETA2) * gi * gi for vi, gi in zip(v, g, strict=True)]
        bc1, bc2 = 1 - BETA1 ** t, jnp.sqrt(1 - BETA2 ** t)
        P = [pi - LR / bc1 * mi / (jnp.sqrt(vi) / bc2 + EPS) for pi, mi, vi in zip(P, m, v, strict=True)]
        return (P, m, v, t), None

    @jax.jit
    def steps(P, m, v, t, xs, ys):
        return jax.lax.scan(step, (P, m, v, t), (xs, ys))[0]
    return steps


def anchor(label: str, cfg, kind: str, repeats: int, n_steps: int) -> dict:
    import jax
    import jax.numpy as jnp

    m_cfg = next(m for m in cfg.models if m.kind == kind)
    dim = hb.systems.get(cfg.data.system).dim
    model = models.build(m_cfg, dim, generator=torch.Generator().manual_seed(0), dt=cfg.data.dt)
    rng = np.random.default_rng(1)
    xs = rng.standard_normal((n_steps, 512, 2 * dim)) * 0.5
    if cfg.data.system == "kepler":
        xs[:, :, :3] += np.array([1.0, 0.0, 0.0])  # away from the singularity at r = 0
    ys = rng.standard_normal((n_steps, 512, 2 * dim))
    shapes = [tuple(p.shape) for p in model.parameters()]
    theta0 = torch.cat([p.detach().reshape(-1) for p in model.parameters()]).numpy().copy()
    lg, _ = model.numpy_kernel()

    # the engine's buffers and their views, made once per training (``training``'s NumPy engine)
    theta, grad, m, v = (np.empty_like(theta0) for _ in range(4))
    P, G = npkernels.views(theta, shapes), npkernels.views(grad, shapes)

    def ours():
        theta[:], m[:], v[:] = theta0, 0.0, 0.0
        for t in range(n_steps):
            grad[:] = 0.0
            lg(P, G, xs[t], ys[t])
            npkernels.adam(theta, grad, m, v, t + 1, LR, BETA1, BETA2, EPS)

    field = field_fn(kind, model, dim)
    steps = jax_epoch(field)
    P0 = [jnp.asarray(p.detach().numpy()) for p in model.parameters()]
    assert all(p.dtype == jnp.float64 for p in P0), "JAX is not in float64 (JAX_ENABLE_X64)"
    # the two sides compute the same step: the gradients at the start agree to round-off
    grad0 = np.zeros_like(theta0)
    lg(npkernels.views(theta0.copy(), shapes), npkernels.views(grad0, shapes), xs[0], ys[0])
    jgrad = jax.grad(lambda P: ((field(P, jnp.asarray(xs[0])) - jnp.asarray(ys[0])) ** 2).sum(-1).mean())(P0)
    jflat = np.concatenate([np.asarray(g).reshape(-1) for g in jgrad])
    agreement = float(np.abs(jflat - grad0).max() / np.abs(grad0).max())
    zeros = [jnp.zeros_like(p) for p in P0]
    jxs, jys = jnp.asarray(xs), jnp.asarray(ys)

    def theirs():
        jax.block_until_ready(steps(P0, zeros, zeros, jnp.float64(0.0), jxs, jys))

    sides = {"ours": ours, "jax": theirs}
    bound = step_floor(kind, model.widths(), dim, n_steps)
    if bound is not None:
        sides["floor"] = bound
    per = _common.interleaved(sides, repeats, 1)
    ratios = [j / o for o, j in zip(per["ours"], per["jax"], strict=True)]
    jax_s = statistics.median(per["jax"]) / n_steps
    floor_s = None if bound is None else statistics.median(per["floor"]) / n_steps
    # JAX / floor per round (the two timed in the same round, so the machine's drift cancels)
    over_floor = None if bound is None else statistics.median(
        j / f for j, f in zip(per["jax"], per["floor"], strict=True))
    return {"name": f"jax_{label}_{kind}", "system": label, "kind": kind, "widths": list(m_cfg.sizes),
            "n_parameters": models.count_parameters(model), "steps": n_steps,
            "ours_s": statistics.median(per["ours"]) / n_steps, "jax_s": jax_s,
            "jax_over_ours": statistics.median(ratios),
            "jax_over_ours_iqr": [float(q) for q in np.quantile(ratios, [0.25, 0.75])],
            "floor_s": floor_s, "jax_over_floor": over_floor, "floor_interleaved": True,
            "gradient_agreement": agreement, "jax": jax.__version__}


def step_floor(kind: str, widths: dict, dim: int, n_steps: int):
    """A function of no arguments doing ``n_steps`` times the products and tanh evaluations one
    training step of the book's arithmetic cannot avoid (``floor.py``'s count, with NumPy on one
    thread, into preallocated outputs; each tanh by the cheaper way here, ``floor.tanh_way``), timed as a third side beside ours and JAX's; None for the
    LA-SympNet, whose arrays are too small for a product floor. JAX's time over it is the most
    any implementation of that arithmetic could lead JAX by."""
    products = floor.step_products(kind, widths, dim)
    if not products:
        return None
    work = [f for c, shape in products for f in [floor.product_call(*shape)] * c]
    work += [floor.tanh_call(n, floor.tanh_way(n, 3, 50)[0]) for n in floor.step_tanh_widths(kind, widths)]

    def run():
        for _ in range(n_steps):
            for f in work:
                f()
    return run


def main() -> None:
    ap = _common.parser(__doc__, 7)
    ap.add_argument("--steps", type=int, default=16, help="training steps per timed call (default 16)")
    ap.add_argument("--kinds", default=None, help="comma-separated model kinds (default: all)")
    args = ap.parse_args()
    kinds = None if args.kinds is None else set(args.kinds.split(","))
    _common.one_thread()
    rows, seen = [], set()
    for label, cfg in price._experiments():
        for m in cfg.models:
            if (label, m.kind) in seen or (kinds is not None and m.kind not in kinds):
                continue
            seen.add((label, m.kind))
            r = anchor(label, cfg, m.kind, args.repeats, args.steps)
            rows.append(r)
            bound = "" if r["floor_s"] is None else f"  floor {r['floor_s'] * 1e3:6.2f} ms (JAX/floor {r['jax_over_floor']:4.2f})"
            print(f"{r['name']:34s} {r['n_parameters']:7d} ours {r['ours_s'] * 1e3:8.2f} ms  JAX {r['jax_s'] * 1e3:8.2f} ms"
                  f"  JAX/ours {r['jax_over_ours']:5.2f} [{r['jax_over_ours_iqr'][0]:.2f}, "
                  f"{r['jax_over_ours_iqr'][1]:.2f}]{bound}  gradients agree to {r['gradient_agreement']:.0e}", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    _common.write_rows(args.out / "jax_anchor.jsonl", rows, partial=kinds is not None)
    (args.out / "machine.json").write_text(json.dumps(host.describe() | {"jax": rows[0]["jax"] if rows else None},
                                                      indent=1) + "\n")


if __name__ == "__main__":
    main()
