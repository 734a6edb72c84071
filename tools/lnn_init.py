"""Whether a larger initialisation lets the Kepler LNN train as an Euler–Lagrange model.

Usage: ``python tools/lnn_init.py [--epochs 15] [--scales 1:1,3:2] [--guards 1e-3,1e-2] [--out data/studies]``

Cranmer et al. train their LNN from an initialisation tuned so that the first accelerations are of
order one; the book's LNN starts from PyTorch's default. The Euler–Lagrange accelerations do not
change when L̂ is multiplied by a constant, so the output layer's scale only moves M = ∂²L̂/∂q̇²
against the guard; what changes the dynamics is the scale of the first layer's weights (``a``) and
of the hidden layers' (``h``). For each ``a:h`` of ``--scales`` this script reports, at
initialisation on the validation states, the fraction where M is definite, the median |q̈| and its
99th percentile (the targets' median is under one), and after ``--epochs`` of training (seed 42, the
book's protocol otherwise) under each guard, the validation losses and where the guard acts.
Validation data only. Writes ``<out>/lnn_init.json``. A measurement, not a test: the scaled
initialisation is not a book setting.
"""

from __future__ import annotations

import dataclasses
import json

import _common  # tools/_common.py
import torch
from lnn_guard import scan_run  # tools/lnn_guard.py

from hnnbook import config as C
from hnnbook import host
from hnnbook.data import generate
from hnnbook.models import lnn


def scaled(a: float, h: float):
    """``tanh_mlp`` with the first layer's weights times ``a`` and the hidden layers' times ``h``."""
    plain = lnn.tanh_mlp

    def build(ws, generator):
        net = plain(ws, generator)
        weights = [p for n, p in net.named_parameters() if n.endswith("weight")]
        with torch.no_grad():
            weights[0].mul_(a)
            for w in weights[1:-1]:
                w.mul_(h)
        return net
    return build


def at_init(model, x: torch.Tensor) -> dict:
    """M's definiteness and the accelerations' size at the states ``x``, exact solve."""
    with torch.no_grad():
        g, hess = lnn.tanh_lagrangian_derivatives(list(model.net.parameters()), x, model.dim)
        ev = torch.linalg.eigvalsh(hess[:, :, model.dim:])
        acc = lnn.euler_lagrange(g, hess, x, model.dim, 0.0)[:, model.dim:].norm(dim=1)
    return {"definite": float(((ev > 0).all(1) | (ev < 0).all(1)).double().mean()),
            "median_acc": float(acc.median()), "acc_99": float(acc.quantile(0.99)),
            "median_min_eig": float(ev.abs().min(1).values.median())}


def main() -> None:
    ap = _common.parser(__doc__, _common.STUDIES)
    ap.add_argument("--epochs", type=int, default=15)
    ap.add_argument("--scales", default="1:1,3:2", help="comma-separated a:h pairs")
    ap.add_argument("--guards", default="1e-3,1e-2", help="comma-separated guards")
    args = ap.parse_args()
    host.one_thread()
    cfg = C.baselines_kepler()
    model_cfg = next(m for m in cfg.models if m.kind == "lnn")
    data = generate(cfg.data)
    x_val = data.pairs("val")[0]
    plain, rows = lnn.tanh_mlp, []
    try:
        for a, h in (tuple(map(float, s.split(":"))) for s in args.scales.split(",")):
            lnn.tanh_mlp = scaled(a, h)
            start = at_init(lnn.LNN(3, hidden=model_cfg.hidden, generator=torch.Generator().manual_seed(42),
                                    guard=model_cfg.guard), x_val)
            for g in (float(s) for s in args.guards.split(",")):
                rows.append({"a": a, "h": h, "guard": g, "init": start} | scan_run(
                    data, dataclasses.replace(model_cfg, guard=g),
                    dataclasses.replace(cfg.train, epochs=args.epochs, seed=42), x_val))
                r = rows[-1]
                print(f"a = {a:g}, h = {h:g}: at init M definite at {start['definite']:.0%}, median |q̈| "
                      f"{start['median_acc']:.3g} (99 %: {start['acc_99']:.3g}); guard {g:g}: validation loss "
                      f"first {r['val_first']:.3g}, best {r['val_min']:.3g}, last {r['val_last']:.3g}; guard "
                      f"active at {r['guard_active']:.0%}", flush=True)
    finally:
        lnn.tanh_mlp = plain
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "lnn_init.json").write_text(json.dumps({"system": "kepler", "epochs": args.epochs,
                                                        "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
