"""Wall-clock cost of the inference paths (paper §4.7, Table 6).

Contract: measurements, not results: nothing here is cached, and the numbers vary from run to
run and machine to machine. Each path is timed per call with ``time.perf_counter`` after a
warm-up, on one torch thread, float64, the paper's way (mean ± std over the calls).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import torch

from hnnbook import integrators, paper, reference


@dataclass(frozen=True)
class InferencePath:
    """One inference path: a stepper, a field, and what it costs in field evaluations."""

    name: str
    method: object
    field: object
    evals_per_step: int
    paper_us: float | None = None


#: Path names, in table order: the paper's four (plain PyTorch), then the book's inference fields.
PATHS = ("analytic_rk4", "mlp_rk4", "hnn_autograd_rk4", "hnn_autograd_verlet", "mlp_fast_rk4", "hnn_fast_rk4",
         "hnn_fast_verlet", "mlp_compiled_rk4", "hnn_compiled_rk4")


def paths(system, mlp, hnn) -> dict[str, InferencePath]:
    """The paper's four paths, plus the book's NumPy closed-form inference fields
    (:func:`hnnbook.models.fast`) and the compiled field + RK4 step
    (:mod:`hnnbook.models.compiled`), keyed by :data:`PATHS`."""
    from hnnbook.models import fast
    from hnnbook.models.compiled import compiled

    rk4, vv, FusedRK4 = integrators.RK4_METHOD, integrators.VERLET_DIAGNOSTIC, integrators.FusedRK4
    plain = lambda x: reference.plain_field("hnn", hnn.net, x, create_graph=False)  # noqa: E731
    fm, fh = fast(mlp), fast(hnn)
    return {
        "analytic_rk4": InferencePath("RK4 with analytic ∇H", rk4, system.vector_field, rk4.evals_per_step, paper.COMPUTE_US["analytic_rk4"]),
        "mlp_rk4": InferencePath("Model A forward + RK4", rk4, mlp.net, rk4.evals_per_step, paper.COMPUTE_US["mlp_rk4"]),
        "hnn_autograd_rk4": InferencePath("Model B (HNN) + autograd + RK4", rk4, plain, rk4.evals_per_step, paper.COMPUTE_US["hnn_autograd_rk4"]),
        "hnn_autograd_verlet": InferencePath("Model B (HNN) + autograd + Verlet", vv, plain, vv.evals_per_step, paper.COMPUTE_US["hnn_autograd_verlet"]),
        "mlp_fast_rk4": InferencePath("Model A, NumPy field + RK4 (ours)", rk4, fm.vector_field, rk4.evals_per_step),
        "hnn_fast_rk4": InferencePath("Model B, closed-form NumPy J∇Ĥ + RK4 (ours)", rk4, fh.vector_field, rk4.evals_per_step),
        "hnn_fast_verlet": InferencePath("Model B, closed-form NumPy J∇Ĥ + Verlet (ours)", vv, fh.vector_field,
                                vv.evals_per_step),
        "mlp_compiled_rk4": InferencePath("Model A, field + RK4 compiled together (ours)", FusedRK4(), compiled(mlp),
                                 rk4.evals_per_step),
        "hnn_compiled_rk4": InferencePath("Model B, closed-form J∇Ĥ + RK4 compiled together (ours)", FusedRK4(), compiled(hnn),
                                 rk4.evals_per_step),
    }


def per_step(path: InferencePath, x0: torch.Tensor, *, dt: float = 1e-2, calls: int = 10_000, warmup: int = 1_000) -> np.ndarray:
    """Seconds per step for ``calls`` timed steps after ``warmup`` untimed ones, rolling forward."""
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        x = x0
        step, f = path.method.step, path.field
        with torch.no_grad():
            for _ in range(warmup):
                x, _ = step(f, x, dt)
            x = x0
            out = np.empty(calls)
            for i in range(calls):
                t = time.perf_counter()
                x, _ = step(f, x, dt)
                out[i] = time.perf_counter() - t
    finally:
        torch.set_num_threads(old)
    return out
