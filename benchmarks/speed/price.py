"""The price of a training step for every model kind the book trains, at its configured widths.

Usage: ``python benchmarks/speed/price.py [--repeats 7] [--kinds lnn,g_sympnet] [--out benchmarks/speed/results/<cpu>_<date>]``

For each (system, model) of the book's experiments: seconds of one loss-and-gradient evaluation on
a batch of 512 float64 states, by the training engine's kernel (``model.numpy_kernel()``: the NumPy
engine's closed forms; the compiled row-by-row map and reverse pass for the LA-SympNet) and by
the plain reference (``hnnbook.reference``: autograd through ``nn.Sequential``; ``torch.func``
Hessians and a pseudo-inverse for the LNN; ``torch.tanh`` and ``@`` for the SympNets), interleaved
round by round on one thread. With the steps per epoch of each experiment, it prices a training
(300 epochs) before it is run. Writes ``<out>/price.jsonl`` (with ``--kinds``, only those kinds'
rows are replaced) and a table on stdout. Measurements, not tests.
"""

from __future__ import annotations

import statistics

import _common  # benchmarks/_common.py
import numpy as np
import torch

import hnnbook as hb
from hnnbook import config as C
from hnnbook import models, reference
from hnnbook.models import npkernels


def _experiments():
    """(label, experiment config) of every experiment that trains a model kind at its widths."""
    return [("pendulum", C.pendulum()), ("pendulum", C.baselines_pendulum()), ("kepler", C.kepler()),
            ("kepler", C.baselines_kepler(lnn=True)),
            ("henon_heiles", C.henon_heiles()), ("double_pendulum", C.baselines_double_pendulum("regular")),
            *((system, C.ladder(system)) for system in C.LADDER_WIDTHS)]


def _plain_loss(kind, model, x, y):
    """The plain reference's loss for ``model``'s parameters (a fresh autograd graph each call)."""
    if kind in ("mlp", "hnn", "second_order", "newtonian"):
        return ((reference.plain_field(kind, model.net, x, create_graph=True) - y) ** 2).sum(-1).mean()
    if kind == "separable_hnn":
        f = model.vector_field_autograd(x, create_graph=True)
        return ((f - y) ** 2).sum(-1).mean()
    if kind == "lnn":
        return ((reference.plain_lnn_field(model.net, x) - y) ** 2).sum(-1).mean()
    pred = (reference.plain_sympnet_map(kind, list(model.parameters()), x, model.sizes) - x) / model.dt
    return ((pred - y) ** 2).sum(-1).mean()


def price(label: str, cfg, kind: str, repeats: int, calls: int = 5) -> dict:
    m_cfg = next(m for m in cfg.models if m.kind == kind)
    dim = hb.systems.get(cfg.data.system).dim
    model = models.build(m_cfg, dim, generator=torch.Generator().manual_seed(0), dt=cfg.data.dt)
    gen = torch.Generator().manual_seed(1)
    x = torch.randn(512, 2 * dim, dtype=torch.float64, generator=gen) * 0.5
    if cfg.data.system == "kepler":
        x[:, :3] += torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64)  # away from the singularity at r = 0
    y = torch.randn(512, 2 * dim, dtype=torch.float64, generator=gen)
    shapes = [tuple(p.shape) for p in model.parameters()]
    theta = torch.cat([p.detach().reshape(-1) for p in model.parameters()]).numpy().copy()
    P, G = npkernels.views(theta, shapes), npkernels.views(np.zeros_like(theta), shapes)
    lg, _ = model.numpy_kernel()
    xn, yn = x.numpy(), y.numpy()

    def ours():
        lg(P, G, xn, yn)

    def plain():
        model.zero_grad(set_to_none=True)
        _plain_loss(kind, model, x, y).backward()

    per = _common.interleaved({"ours": ours, "reference": plain}, repeats, calls)
    ratios = [r / o for o, r in zip(per["ours"], per["reference"], strict=True)]
    n_train = cfg.data.split_counts[0] * (cfg.data.n_steps - 1)
    steps = -(-n_train // cfg.train.batch_size) * cfg.train.epochs
    ours_s = statistics.median(per["ours"])
    return {"name": f"step_{label}_{kind}", "system": label, "kind": kind, "widths": list(m_cfg.sizes),
            "n_parameters": models.count_parameters(model), "ours_s": ours_s,
            "reference_s": statistics.median(per["reference"]), "ratio": statistics.median(ratios),
            "ratio_iqr": [float(q) for q in np.quantile(ratios, [0.25, 0.75])], "steps": steps,
            "training_minutes": ours_s * steps / 60}


def main() -> None:
    ap = _common.parser(__doc__, 7)
    ap.add_argument("--kinds", default=None, help="comma-separated model kinds to price (default: all)")
    args = ap.parse_args()
    kinds = None if args.kinds is None else set(args.kinds.split(","))
    _common.one_thread()
    rows, seen = [], set()
    for label, cfg in _experiments():
        for m in cfg.models:
            if (label, m.kind) not in seen and (kinds is None or m.kind in kinds):
                seen.add((label, m.kind))
                rows.append(price(label, cfg, m.kind, args.repeats))
                r = rows[-1]
                print(f"{r['name']:32s} {r['n_parameters']:7d} {r['ours_s'] * 1e3:9.2f} ms {r['reference_s'] * 1e3:9.2f} ms"
                      f" {r['ratio']:6.2f}× [{r['ratio_iqr'][0]:.2f}, {r['ratio_iqr'][1]:.2f}]"
                      f"  {r['training_minutes']:6.1f} min / training", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    _common.write_rows(args.out / "price.jsonl", rows, partial=kinds is not None)


if __name__ == "__main__":
    main()
