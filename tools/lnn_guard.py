"""How the Lagrangian network's singular-Hessian guard was chosen (``C.LNN_GUARD``).

Usage: ``python tools/lnn_guard.py [--system pendulum|kepler] [--epochs 15] [--guards 1e-3,1e-2] [--lrs 1e-3] [--out data/studies]``

Trains the system's LNN (seed 42, the book's protocol and widths otherwise) for a few epochs under several
values of ``ModelConfig.guard`` and reports each one's validation losses: a network at
PyTorch's default initialisation has ∂²L̂/∂q̇² of order 1e-2, so a small guard lets the first
accelerations blow up and the training does not recover; a large one trains, but through its
fallback (the fraction of validation states where the guard, not the Euler–Lagrange solve, sets
the field is reported beside each loss). The book's guard is the largest that trains and leaves
the field to the Euler–Lagrange solve; chapter 15 checks the same along the trained networks'
rollouts. Validation data only, never the test set. Writes ``<out>/lnn_guard.json``. A
measurement, not a test.
"""

from __future__ import annotations

import dataclasses
import json
import time

import _common  # tools/_common.py
import numpy as np

from hnnbook import config as C
from hnnbook import host, training
from hnnbook.data import generate
from hnnbook.models import lnn

GUARDS = (1e-6, 1e-3, 1e-2, 3e-2, 1e-1)


#: The experiment whose data, protocol and LNN widths each system's scan uses.
SYSTEMS = {"pendulum": C.baselines_pendulum, "kepler": lambda: C.baselines_kepler(lnn=True)}


def scan_run(data, model_cfg: C.ModelConfig, train_cfg: C.TrainConfig, x_val) -> dict:
    """Train one LNN and measure it: its validation losses (first epoch, best, last), where its
    guard sets the field at the validation states ``x_val``, the median smallest |eigenvalue| of
    ∂²L̂/∂q̇² there, and the seconds it took (``lnn_init.py`` scans with it too)."""
    t = time.perf_counter()
    r = training.train(data, model_cfg, train_cfg, progress=None)
    v = r.history[:, 1]
    active, low = lnn.guarded(r.model, x_val)
    return {"val_first": float(v[0]), "val_min": float(v.min()), "val_last": float(v[-1]),
            "guard_active": float(active.double().mean()), "median_min_eig": float(low.median()),
            "seconds": time.perf_counter() - t}


def main() -> None:
    ap = _common.parser(__doc__, _common.STUDIES)
    ap.add_argument("--epochs", type=int, default=15)
    ap.add_argument("--system", choices=sorted(SYSTEMS), default="pendulum")
    ap.add_argument("--guards", default=",".join(f"{g:g}" for g in GUARDS), help="comma-separated guards")
    ap.add_argument("--lrs", default=None, help="comma-separated Adam learning rates (default: the protocol's)")
    args = ap.parse_args()
    host.one_thread()
    cfg = SYSTEMS[args.system]()
    model = next(m for m in cfg.models if m.kind == "lnn")
    guards = [float(g) for g in args.guards.split(",")]
    lrs = [cfg.train.lr] if args.lrs is None else [float(x) for x in args.lrs.split(",")]
    data, default, rows = generate(cfg.data), C.LNN_GUARD, []
    x_val = data.pairs("val")[0]
    for lr, g in ((lr, g) for lr in lrs for g in guards):
        rows.append({"guard": g, "lr": lr} | scan_run(
            data, dataclasses.replace(model, guard=g),
            dataclasses.replace(cfg.train, epochs=args.epochs, seed=42, lr=lr), x_val))
        r = rows[-1]
        print(f"lr = {lr:g}, guard = {g:g}: validation loss first {r['val_first']:.3g}, best {r['val_min']:.3g}, "
              f"last {r['val_last']:.3g}; "
              f"guard active at {rows[-1]['guard_active']:.0%} of the validation states "
              f"(median smallest |eigenvalue| {rows[-1]['median_min_eig']:.2g})", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    name = "lnn_guard" + ("" if args.system == "pendulum" else f"_{args.system}")
    name += ("" if args.lrs is None else "_lr") + ".json"
    (args.out / name).write_text(json.dumps({"system": args.system, "epochs": args.epochs, "book_guard": default,
                                             "book_lr": cfg.train.lr,
                                             "rows": rows}, indent=1) + "\n")
    print(f"the book uses guard = {default:g}; lowest validation loss: "
          f"{rows[int(np.argmin([r['val_min'] for r in rows]))]}")


if __name__ == "__main__":
    main()
