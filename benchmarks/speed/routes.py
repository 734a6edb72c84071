"""Candidate routes to a faster training step, measured (issue 6: "to be measured, not assumed").

Usage: ``python benchmarks/speed/routes.py [--repeats 7] [--out benchmarks/speed/results/<cpu>_<date>]``

The book's training path is ``ours_numpy`` with ``val_blocked`` (adopted after this measured
them; adopting a route changes every trained model's key). This script measures each route alone,
in one process, one torch thread and one BLAS thread, alternating the variants so machine-load
drifts hit them alike:

- ``plain``: the reference step (``nn.Sequential``, double backward, ``torch.optim.Adam``);
- ``ours``: the book's step (closed-form gradient, flat Adam), eager PyTorch;
- ``ours_compiled``: the same closed-form gradient under ``torch.compile`` (Inductor, CPU C++);
- ``ours_numpy``: the same closed-form gradient in NumPy on OpenBLAS with Numba-fused passes and
  a Numba Adam (:mod:`hnnbook.models.npkernels`, ``TrainConfig.engine="numpy"``);
- the per-epoch validation pass on the 14,985 validation pairs, in one product (``val_full``)
  and in blocks of 1,024 rows that stay in cache (``val_blocked``);
- the same pass in NumPy, in blocks (``val_blocked_numpy``, the book's);
- ``matmul_floor``: the 512 x 64 x 64 products a step cannot avoid (12 for the HNN, 6 for the
  MLP), timed alone through torch (MKL), and ``matmul_floor_numpy`` through NumPy (OpenBLAS, the
  products the NumPy engine calls): no implementation of the same arithmetic with that library on
  this core beats it.

Output: ``<out>/routes.jsonl`` (``name``, ``seconds``, ``vs_plain`` = plain / this) and a table.
"""

from __future__ import annotations

import json
import statistics
import time

import _common  # benchmarks/_common.py (the script's own folder is on sys.path)
import numpy as np
import torch

import hnnbook as hb
from hnnbook import config as C
from hnnbook import models, reference
from hnnbook.models import kernels, npkernels

BIG_MATMULS = {"mlp": 6, "hnn": 12}


def variants(kind: str):
    """``{name: callable}`` each doing one training step (or one validation pass) of ``kind``."""
    data = hb.data.generate(C.DataConfig())
    x_tr, y_tr = data.pairs("train")
    x_val, y_val = data.pairs("val")
    x, y = x_tr[:512].contiguous(), y_tr[:512].contiguous()
    model = models.build(C.ModelConfig(kind=kind), 1, generator=torch.Generator().manual_seed(42))
    shapes = [tuple(p.shape) for p in model.parameters()]
    theta = torch.cat([p.detach().reshape(-1) for p in model.parameters()])
    grad, m, v = torch.zeros_like(theta), torch.zeros_like(theta), torch.zeros_like(theta)
    params, grads = kernels.views(theta, shapes), kernels.views(grad, shapes)
    loss_and_grad, forward = model.kernel()

    def ours():
        loss_and_grad(params, grads, x, y)
        kernels.adam_(theta, grad, m, v, 1, 1e-3, 0.9, 0.999, 1e-8)

    # the library's compiled step (training.gradient_step), checked against the eager kernel
    compiled = hb.training.gradient_step(loss_and_grad, shapes, compiled=True)
    loss_and_grad(params, grads, x, y)
    if not torch.allclose(compiled(theta, x, y)[1], grad, rtol=1e-12, atol=1e-16):
        raise AssertionError(f"{kind}: the compiled gradient differs from the book's kernel")

    def ours_compiled():
        grad.copy_(compiled(theta, x, y)[1])
        kernels.adam_(theta, grad, m, v, 1, 1e-3, 0.9, 0.999, 1e-8)

    th_np = theta.numpy().copy()
    g_np, m_np, v_np = np.zeros_like(th_np), np.zeros_like(th_np), np.zeros_like(th_np)
    P_np, G_np = npkernels.views(th_np, shapes), npkernels.views(g_np, shapes)
    np_step = model.numpy_kernel()[0]
    x_np, y_np = x.numpy(), y.numpy()

    def ours_numpy():
        np_step(P_np, G_np, x_np, y_np)
        npkernels.adam(th_np, g_np, m_np, v_np, 1, 1e-3, 0.9, 0.999, 1e-8)

    np_step(P_np, G_np, x_np, y_np)
    if not np.allclose(g_np, grad.numpy(), rtol=1e-12, atol=1e-16):
        raise AssertionError(f"{kind}: the NumPy kernel's gradient differs from the torch kernel's")

    net = reference.plain_network((2, 64, 64, 64, 2 if kind == "mlp" else 1), torch.Generator().manual_seed(42))
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)

    def plain():
        reference.plain_train_step(kind, net, opt, x, y)

    def val_full():
        with torch.no_grad():
            hb.training.mse(forward(params, x_val), y_val)

    def val_blocked():
        hb.training.blocked_mse(forward, params, x_val, y_val, block=1024)

    a, w = torch.randn(512, 64, dtype=torch.float64), torch.randn(64, 64, dtype=torch.float64)
    a_np, w_np, out_np = a.numpy(), w.numpy(), np.empty((512, 64))

    def matmul_floor():
        for _ in range(BIG_MATMULS[kind]):
            a @ w.T

    def matmul_floor_numpy():
        for _ in range(BIG_MATMULS[kind]):
            np.dot(a_np, w_np.T, out=out_np)

    np_forward = model.numpy_kernel()[1]
    xv_np, yv_np = x_val.numpy(), y_val.numpy()

    def val_blocked_numpy():
        for i in range(0, xv_np.shape[0], 1024):
            npkernels.squared_error(np_forward(P_np, xv_np[i:i + 1024]), yv_np[i:i + 1024])

    return {"plain": plain, "ours": ours, "ours_compiled": ours_compiled, "ours_numpy": ours_numpy,
            "val_full": val_full, "val_blocked": val_blocked, "val_blocked_numpy": val_blocked_numpy,
            "matmul_floor": matmul_floor, "matmul_floor_numpy": matmul_floor_numpy}


def main() -> None:
    args = _common.parser(__doc__, 7).parse_args()
    _common.one_thread()
    rows = []
    for kind in ("mlp", "hnn"):
        fns = variants(kind)
        t0 = time.perf_counter()
        fns["ours_compiled"]()  # compile once (Inductor caches it on disk for later processes)
        compile_s = time.perf_counter() - t0
        calls = {"val_full": 3, "val_blocked": 3, "val_blocked_numpy": 3}
        times = {k: [] for k in fns}
        for _ in range(args.repeats):
            for k, fn in fns.items():
                n = calls.get(k, 50)
                fn()
                t = time.perf_counter()
                for _ in range(n):
                    fn()
                times[k].append((time.perf_counter() - t) / n)
        plain = statistics.median(times["plain"])
        for k, v in times.items():
            med = statistics.median(v)
            rows.append({"name": f"{kind}_{k}", "seconds": med, "vs_plain": plain / med})
        rows.append({"name": f"{kind}_compile_once", "seconds": compile_s, "vs_plain": None})
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "routes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    print(f"{'route':24s} {'time':>12s} {'plain / this':>13s}")
    for r in rows:
        ratio = "" if r["vs_plain"] is None else f"{r['vs_plain']:.2f}×"
        print(f"{r['name']:24s} {r['seconds'] * 1e6:10.0f}µs {ratio:>13s}")


if __name__ == "__main__":
    main()
