"""A kernel revision against the one before it, in one process: what the rewrite bought.

Usage: ``python benchmarks/speed/revisions.py [--repeats 9] [--before 823e951~1] [--out benchmarks/speed/results/<cpu>_<date>]``

For the SympNets, the LNN and the MLP-shaped kinds at the book's widths (pendulum, Kepler, double
pendulum; the second-order and Newtonian nets at the pendulum ladder's), the training step
(one loss-and-gradient evaluation on 512 float64 states, one thread) of the current kernel and of
its previous revision, interleaved round by round, with their largest gradient difference (the
revisions change only round-off). The G-SympNet's revision 1 is ``hnnbook/models/npsympnet.py`` at
git revision ``--before``, and the LA-SympNet's revision 2 the same file at ``--la-before`` (now
``hnnbook/models/nplasympnet.py``), and the LNN's revision 1 ``hnnbook/models/nplnn.py`` at
``--lnn-before`` (its Euler–Lagrange solve by torch's autograd, or at d = 1 its own compiled one
where that module has it: revision 5), each written to a temporary module (Numba compiles it there). The MLP-shaped
kinds keep their kernel's revisions runnable (:data:`hnnbook.models.npkernels.KERNEL`), so their
revision 1 runs in this code, inside ``KERNEL.at(1)``.
Output: ``<out>/revisions.jsonl`` and a table on stdout.
"""

from __future__ import annotations

import json

import _common
import numpy as np

import hnnbook as hb
from hnnbook import config as C
from hnnbook import host, models
from hnnbook.models import npkernels

#: The kinds whose kernel keeps its revisions runnable (``KERNEL``).
RUNNABLE = ("mlp", "hnn", "separable_hnn", "second_order", "newtonian")


def _sides(kind, model, old):
    new, _ = model.numpy_kernel()
    if kind in RUNNABLE:
        with model.kernel_revisions.at(BEFORE_REVISION[kind]):
            before, _ = model.numpy_kernel()
    elif kind == "la_sympnet":
        before = old["la"].LAKernel(model.dim, model.sizes, model.dt).loss_and_grad
    elif kind == "lnn":
        from hnnbook.models import autodiff, lnn

        derivatives = old["lnn"].LagrangianDerivatives
        # revision 4 on takes a workspace (its second argument); revisions 1 to 3 did not
        ws = (old["lnn"].Workspace(),) if hasattr(old["lnn"], "Workspace") else ()
        before, _ = autodiff.numpy_kernel(lambda params, x: lnn.euler_lagrange(
            *derivatives.apply(x, model.dim, *ws, *params), x, model.dim, model.guard))
        if model.dim == 1 and hasattr(old["lnn"], "el1_loss_and_grad"):  # revision 5: its d = 1 solve compiled
            before = lambda P, G, x, y: old["lnn"].el1_loss_and_grad(P, G, x, y, model.guard, ws[0])  # noqa: E731
    else:
        ws, dim, dt = old["g"].GWorkspace(model.dim, model.sizes), model.dim, model.dt
        before = lambda P, G, x, y: old["g"].g_loss_and_grad(P, G, x, y, dim, dt, ws)  # noqa: E731
    return {"before": before, "now": new}


#: The revision each kind's ``--...-before`` module holds by default (``--g-before-revision`` and
#: ``--lnn-before-revision`` name another).
BEFORE_REVISION = {"g_sympnet": 1, "la_sympnet": 2, "lnn": 1, **{k: 1 for k in RUNNABLE}}


def measure(label, cfg, kind, old, repeats, calls=10, before: dict | None = None) -> dict:
    m_cfg = next(m for m in cfg.models if m.kind == kind)
    model, shapes, theta, P, x, y = _common.kernel_inputs(m_cfg, hb.systems.get(cfg.data.system).dim, cfg.data.dt)
    grads = {k: np.zeros_like(theta) for k in ("before", "now")}
    views = {k: npkernels.views(g, shapes) for k, g in grads.items()}
    fns = {k: (lambda f=f, G=views[k]: f(P, G, x, y)) for k, f in _sides(kind, model, old).items()}
    per = _common.interleaved(fns, repeats, calls)  # its warm-up call fills both gradients
    diff = float(np.max(np.abs(grads["now"] - grads["before"])) / np.max(np.abs(grads["before"])))
    return {"name": f"revision_{label}_{kind}", "kind": kind, "widths": list(m_cfg.sizes),
            "revision": models.kernel_revision(model), "before_revision": {**BEFORE_REVISION, **(before or {})}[kind],
            **_common.speedup(per),
            "max_rel_gradient_difference": diff, "cpu": host.describe()["cpu"]}


def main() -> None:
    ap = _common.parser(__doc__, 9)
    ap.add_argument("--before", default="823e951~1", help="git revision holding the G-SympNet's revision 1")
    ap.add_argument("--g-before-revision", type=int, default=1,
                    help="the G-SympNet kernel revision that --before holds (default 1; c4251b7 holds 2)")
    ap.add_argument("--la-before", default="4418cb4", help="git revision holding the LA-SympNet's revision 2")
    ap.add_argument("--la-before-revision", type=int, default=2, choices=[2, 3],
                    help="the LA-SympNet kernel revision that --la-before holds (default 2, in npsympnet.py; "
                         "3 is in nplasympnet.py, 7017ea6 holds it)")
    ap.add_argument("--lnn-before", default="daa2379", help="git revision holding the LNN's revision 1")
    ap.add_argument("--lnn-before-revision", type=int, default=1,
                    help="the LNN kernel revision that --lnn-before holds (default 1; 7017ea6 holds 2)")
    kinds = ["g_sympnet", "la_sympnet", "lnn", *RUNNABLE]
    ap.add_argument("--kinds", nargs="+", default=kinds, choices=kinds, help="the kinds to measure")
    args = ap.parse_args()
    _common.one_thread()
    old = {"g": _common.module_at(args.before, "hnnbook/models/npsympnet.py", "npsympnet_before"),
           "la": _common.module_at(args.la_before, "hnnbook/models/" + ("npsympnet.py" if args.la_before_revision == 2
                                                                         else "nplasympnet.py"), "npsympnet_la_before"),
           "lnn": _common.module_at(args.lnn_before, "hnnbook/models/nplnn.py", "nplnn_before")}
    rows = []
    for label, cfg in (("pendulum", C.baselines_pendulum()), ("kepler", C.baselines_kepler()),
                       ("double_pendulum", C.baselines_double_pendulum("regular")), ("ladder_pendulum", C.ladder("pendulum"))):
        done = {"mlp", "hnn", "separable_hnn"} if label == "ladder_pendulum" else set()
        for kind in [k for k in args.kinds if any(m.kind == k for m in cfg.models) and k not in done]:
            r = measure(label, cfg, kind, old, args.repeats,
                        before={"g_sympnet": args.g_before_revision, "lnn": args.lnn_before_revision,
                                "la_sympnet": args.la_before_revision})
            rows.append(r)
            print(f"{r['name']:36s} r{r['before_revision']} {r['before_s'] * 1e3:8.2f} ms  r{r['revision']} "
                  f"{r['now_s'] * 1e3:8.2f} ms  {r['speedup']:5.2f}× [{r['speedup_iqr'][0]:.2f}, "
                  f"{r['speedup_iqr'][1]:.2f}]  max gradient difference {r['max_rel_gradient_difference']:.1e}",
                  flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "revisions.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))


if __name__ == "__main__":
    main()
