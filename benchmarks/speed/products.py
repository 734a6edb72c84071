"""The training steps' matrix products by OpenBLAS (what the book's engine calls) and by XLA (what
JAX compiles them to), shape by shape: why JAX can come out below the engine's product floor.

Usage: ``python benchmarks/speed/products.py [--repeats 7] [--out DIR]`` (needs the optional
``bench`` extra, as ``jax_anchor.py`` does).

For every product shape in ``floor.py``'s count of a training step of the models ``jax_anchor.py``
compares (``(512, k) @ (k, n)``, the forward orientation), and its weight-gradient orientation
``(k, 512) @ (512, n)``, one float64 product on one thread: OpenBLAS through ``np.dot`` into a
preallocated output (``floor.product_call``), and XLA as a jitted ``lax.scan`` of 50 products,
each made to depend on the one before (``(a + 0 · c[0, 0]) @ b``, so none is hoisted; the added
elementwise pass counts against XLA), per product. Interleaved round by round
(``_common.interleaved``). ``openblas / xla`` above 1: XLA's product is the faster. Writes
``<out>/products.jsonl`` and a table on stdout. Measurements, not tests.
"""

from __future__ import annotations

import os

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

CHAIN = 50


def shapes() -> list[tuple[int, int, int]]:
    """The distinct products of the anchor's models' training steps that go to OpenBLAS, both
    orientations."""
    out = set()
    for _, cfg in price._experiments():
        dim = hb.systems.get(cfg.data.system).dim
        for m in cfg.models:
            model = models.build(m, dim, generator=torch.Generator().manual_seed(0), dt=cfg.data.dt)
            for _, (b, k, n) in floor.step_products(m.kind, model.widths(), dim):
                if min(b, k, n) > floor.THIN:  # the thin ones are the G-SympNet's own loops
                    out |= {(b, k, n), (k, b, n)}
    return sorted(out)


def xla_call(m: int, k: int, n: int):
    """A function of no arguments: :data:`CHAIN` dependent ``(m, k) @ (k, n)`` products by XLA."""
    import jax
    import jax.numpy as jnp

    rng = np.random.default_rng(0)
    a, b = jnp.asarray(rng.standard_normal((m, k))), jnp.asarray(rng.standard_normal((k, n)))

    @jax.jit
    def chain(a, b):
        def body(c, _):
            return c + (a + 0.0 * c[0, 0]) @ b, None
        return jax.lax.scan(body, jnp.zeros((m, n)), None, length=CHAIN)[0]

    return lambda: chain(a, b).block_until_ready()


def main() -> None:
    ap = _common.parser(__doc__, 7)
    args = ap.parse_args()
    _common.one_thread()
    import jax

    rows = []
    print(f"{'product':>16s} {'OpenBLAS':>10s} {'XLA':>10s} {'GF/s':>13s}  openblas / xla [IQR]")
    for m, k, n in shapes():
        blas, xla = floor._blas_call(m, k, n), xla_call(m, k, n)
        per = _common.interleaved({"blas": lambda f=blas: [f() for _ in range(CHAIN)], "xla": xla}, args.repeats, 5)
        ratios = [b / x for b, x in zip(per["blas"], per["xla"], strict=True)]
        tb, tx = (statistics.median(per[s]) / CHAIN for s in ("blas", "xla"))
        flops = 2 * m * k * n
        r = {"shape": [m, k, n], "openblas_s": tb, "xla_s": tx, "openblas_gflops": flops / tb / 1e9,
             "xla_gflops": flops / tx / 1e9, "openblas_over_xla": statistics.median(ratios),
             "openblas_over_xla_iqr": [float(q) for q in np.quantile(ratios, [0.25, 0.75])], "jax": jax.__version__}
        rows.append(r)
        print(f"{m:>5d}x{k:<4d}x{n:<5d} {tb * 1e6:8.1f}µs {tx * 1e6:8.1f}µs {r['openblas_gflops']:6.1f} {r['xla_gflops']:6.1f}  "
              f"{r['openblas_over_xla']:.2f} [{r['openblas_over_xla_iqr'][0]:.2f}, {r['openblas_over_xla_iqr'][1]:.2f}]",
              flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "products.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    (args.out / "machine.json").write_text(json.dumps(host.describe() | {"jax": jax.__version__}, indent=1) + "\n")


if __name__ == "__main__":
    main()
