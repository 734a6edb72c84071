"""A rewrite of the MLP and HNN kernels that keeps every bit, against the version before it.

Usage: ``python benchmarks/speed/rewrite.py [--repeats 15] [--before HEAD~1] [--out benchmarks/speed/results/<cpu>_<date>]``

For the MLP, the HNN and the separable HNN at the book's widths (pendulum, Kepler, Hénon–Heiles,
each model its experiment trains),
the training step (one loss-and-gradient evaluation on 512 float64 states, one thread) of the
current ``hnnbook/models/npkernels.py`` and of the same file at git revision ``--before``, written
to a temporary module, interleaved round by round. A rewrite that keeps the numerics must give
the same loss and the same gradient to the last bit: each row records whether it does
(``bit_equal``), and the script exits non-zero if any row does not. Output:
``<out>/rewrite.jsonl`` and a table on stdout.
"""

from __future__ import annotations

import json
import sys

import _common  # benchmarks/_common.py (the script's own folder is on sys.path)
import numpy as np

import hnnbook as hb
from hnnbook import config as C
from hnnbook import host
from hnnbook.models import npkernels

#: The experiments whose models are timed, at their configured widths.
SYSTEMS = (("pendulum", C.pendulum), ("pendulum", C.separable), ("kepler", C.kepler), ("henon_heiles", C.henon_heiles))
KINDS = ("mlp", "hnn", "separable_hnn")


def _step(K, kind, model, P, G, x, y):
    """``() -> loss`` of module ``K``'s kernel for ``model`` (its own workspaces)."""
    d = model.dim
    if kind == "mlp":
        ws = K.Workspace(model.widths()["net"])
        return lambda: K.mlp_loss_and_grad(P, G, x, y, ws)
    if kind == "hnn":
        ws = K.Workspace(model.widths()["net"])
        return lambda: K.hnn_loss_and_grad(P, G, x, y, d, ws)
    w = model.widths()
    ws_t, ws_v = K.Workspace(w["kinetic"]), K.Workspace(w["potential"])
    k = len(list(model.kinetic.parameters()))  # the kinetic network's tensors come first
    return lambda: K.separable_loss_and_grad(P[:k], G[:k], P[k:], G[k:], x, y, d, ws_t, ws_v)


def measure(label, cfg, kind, old, repeats, calls=50) -> dict:
    m_cfg = next(m for m in cfg.models if m.kind == kind)
    model, shapes, theta, P, x, y = _common.kernel_inputs(m_cfg, hb.systems.get(cfg.data.system).dim, cfg.data.dt)
    grads = {k: np.zeros_like(theta) for k in ("before", "now")}
    fns = {k: _step(K, kind, model, P, npkernels.views(grads[k], shapes), x, y)
           for k, K in (("before", old), ("now", npkernels))}
    losses = {k: f() for k, f in fns.items()}
    per = _common.interleaved(fns, repeats, calls)
    return {"name": f"rewrite_{label}_{kind}", "kind": kind, "widths": model.widths(), **_common.speedup(per),
            "bit_equal": bool(losses["before"] == losses["now"] and np.array_equal(grads["before"], grads["now"])),
            "cpu": host.describe()["cpu"]}


def main() -> None:
    ap = _common.parser(__doc__, 15)
    ap.add_argument("--before", default="HEAD~1", help="git revision of hnnbook/models/npkernels.py to compare with")
    args = ap.parse_args()
    _common.one_thread()
    old = _common.module_at(args.before, "hnnbook/models/npkernels.py", "npkernels_before")
    rows = []
    for label, preset in SYSTEMS:
        cfg = preset()
        for kind in (m.kind for m in cfg.models if m.kind in KINDS):
            r = measure(label, cfg, kind, old, args.repeats)
            rows.append(r)
            print(f"{r['name']:32s} before {r['before_s'] * 1e3:7.3f} ms  now {r['now_s'] * 1e3:7.3f} ms  "
                  f"{r['speedup']:5.3f}× [{r['speedup_iqr'][0]:.3f}, {r['speedup_iqr'][1]:.3f}]  "
                  f"{'bit-equal' if r['bit_equal'] else 'BITS DIFFER'}", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "rewrite.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    if not all(r["bit_equal"] for r in rows):
        sys.exit("a kernel's loss or gradient changed: this is not a bit-keeping rewrite")


if __name__ == "__main__":
    main()
