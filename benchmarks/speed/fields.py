"""The rollout step of every kind with a NumPy inference field, through that field and through the
model's own torch field, interleaved: what ``models.fast`` buys a rollout.

Usage: ``python benchmarks/speed/fields.py [--repeats 7] [--batch 1000] [--out DIR]``

Each row is one RK4 step (four field evaluations, what an evaluation's rollouts repeat) of a batch
of ``--batch`` states (the fresh sets' 1,000 orbits by default), for the pendulum ladder's models
at their configured widths (``hnnbook.config.ladder("pendulum")``, initialised from seed 0), one
torch thread and one BLAS thread. ``torch / numpy`` above 1: the NumPy field is faster. The two
steps' largest difference is printed beside (round-off: the fields are the same closed form). A last
row times one hidden layer's ``tanh`` (batch × the first model's width) by torch and by NumPy.
Writes ``<out>/fields.jsonl`` and ``<out>/machine.json`` (``hnnbook.host.describe()``: the
ratio follows the CPU's SIMD, NumPy's float64 ``tanh`` being vectorised only with AVX-512).
"""

from __future__ import annotations

import json
import statistics

import _common
import numpy as np
import torch

from hnnbook import config as C
from hnnbook import host, integrators, models


def main() -> None:
    ap = _common.parser(__doc__, 7)
    ap.add_argument("--batch", type=int, default=1000)
    args = ap.parse_args()
    _common.one_thread()
    cfg = C.ladder("pendulum")
    x = torch.from_numpy(np.random.default_rng(1).standard_normal((args.batch, 2)) * 0.5)
    rows = []
    print(f"{'model':<18} {'torch field':>12} {'NumPy field':>12} {'torch / numpy [IQR]':>22} {'difference':>11}")
    for m in cfg.models:
        model = models.build(m, 1, generator=torch.Generator().manual_seed(0), dt=cfg.data.dt)
        fast = models.fast(model)
        if fast is model:
            continue
        sides = {"before": lambda f=model.vector_field: integrators.RK4_METHOD.step(f, x, 0.05),
                 "now": lambda f=fast.vector_field: integrators.RK4_METHOD.step(f, x, 0.05)}
        with torch.no_grad():
            per = _common.interleaved(sides, args.repeats, 20)
            diff = float((sides["before"]()[0] - sides["now"]()[0]).abs().max())
        s = _common.speedup(per)
        rows.append({"name": m.kind, "batch": args.batch, "torch_s": s["before_s"], "numpy_s": s["now_s"],
                     "ratio": s["speedup"], "ratio_iqr": s["speedup_iqr"], "max_difference": diff})
        print(f"{m.kind:<18} {s['before_s'] * 1e3:>9.2f} ms {s['now_s'] * 1e3:>9.2f} ms "
              f"{s['speedup']:>8.2f}× [{s['speedup_iqr'][0]:.2f}, {s['speedup_iqr'][1]:.2f}] {diff:>11.1e}")
    h = np.random.default_rng(2).standard_normal((args.batch, cfg.models[0].hidden[0]))
    out = np.empty_like(h)
    ht, outt = torch.from_numpy(h), torch.from_numpy(out)
    per = _common.interleaved({"before": lambda: torch.tanh(ht, out=outt),
                               "now": lambda: np.tanh(h, out=out)}, args.repeats, 200)
    s = _common.speedup(per)
    rows.append({"name": "tanh", "batch": args.batch, "shape": list(h.shape), "torch_s": s["before_s"],
                 "numpy_s": s["now_s"], "ratio": s["speedup"], "ratio_iqr": s["speedup_iqr"]})
    print(f"{'tanh ' + 'x'.join(map(str, h.shape)):<18} {s['before_s'] * 1e6:>9.0f} µs {s['now_s'] * 1e6:>9.0f} µs "
          f"{s['speedup']:>8.2f}× [{s['speedup_iqr'][0]:.2f}, {s['speedup_iqr'][1]:.2f}]")
    args.out.mkdir(parents=True, exist_ok=True)
    _common.write_rows(args.out / "fields.jsonl", rows, partial=False)
    (args.out / "machine.json").write_text(json.dumps(host.describe(), indent=1) + "\n")
    print(f"wrote {args.out / 'fields.jsonl'} (median of {args.repeats} rounds; "
          f"{statistics.median(r['ratio'] for r in rows[:-1]):.2f}× the fields' median ratio)")


if __name__ == "__main__":
    main()
