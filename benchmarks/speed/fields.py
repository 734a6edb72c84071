"""The rollout step of every kind with a NumPy inference field, through that field (at its current
revision, at the one before and at revision 1) and through the model's own torch field,
interleaved: what ``models.fast`` buys a rollout, and what the field's revisions bought.

Usage: ``python benchmarks/speed/fields.py [--repeats 7] [--batch 1000] [--out DIR]``

Each row is one RK4 step (four field evaluations, what an evaluation's rollouts repeat) of a batch
of ``--batch`` states (the fresh sets' 1,000 orbits by default), for the pendulum ladder's models
at their configured widths (``hnnbook.config.ladder("pendulum")``, initialised from seed 0), one
torch thread and one BLAS thread. Four sides per round, in turn: the torch field, the NumPy
field at revision 1 (``np.tanh``), at the revision before the current one and at
:data:`hnnbook.models.inference.REVISION` (:mod:`hnnbook.models.inference` says how each evaluates
``tanh``). ``torch / numpy``, ``rev 1 / now`` and ``before / now`` are medians of the rounds'
ratios, above 1 where the current field is faster. The steps' largest difference from the
torch field's is printed beside (round-off: the fields are the same closed form). A last row times
one hidden layer's ``tanh`` (batch × the first model's width) by torch, by NumPy and by the
compiled pass of :mod:`hnnbook.models.nptanh`. Writes
``<out>/fields.jsonl`` and ``<out>/machine.json`` (``hnnbook.host.describe()``: the ratios follow
the CPU's SIMD, NumPy's float64 ``tanh`` being vectorised only with AVX-512).
"""

from __future__ import annotations

import json
import statistics

import _common
import numpy as np
import torch

from hnnbook import config as C
from hnnbook import host, integrators, models
from hnnbook.models import inference, nptanh


def main() -> None:
    ap = _common.parser(__doc__, 7)
    ap.add_argument("--batch", type=int, default=1000)
    args = ap.parse_args()
    _common.one_thread()
    cfg = C.ladder("pendulum")
    x = torch.from_numpy(np.random.default_rng(1).standard_normal((args.batch, 2)) * 0.5)
    rows = []
    before = inference.REVISION - 1
    print(f"{'model':<18} {'torch field':>12} {'revision 1':>12} {f'revision {before}':>12} {'NumPy field':>12} "
          f"{'torch / numpy [IQR]':>22} {'rev 1 / now [IQR]':>20} {'before / now [IQR]':>20} {'difference':>11}")
    for m in cfg.models:
        model = models.build(m, 1, generator=torch.Generator().manual_seed(0), dt=cfg.data.dt)
        fast = models.fast(model)
        if fast is model:
            continue
        first = inference.FastField(model, revision=1)
        step = lambda f: (lambda: integrators.RK4_METHOD.step(f.vector_field, x, 0.05))  # noqa: E731
        sides = {"torch": step(model), "revision_1": step(first),
                 "previous": step(inference.FastField(model, revision=before)), "now": step(fast)}
        with torch.no_grad():
            per = _common.interleaved(sides, args.repeats, 20)
            diff = float((sides["torch"]()[0] - sides["now"]()[0]).abs().max())
        vs_torch = _common.speedup({"before": per["torch"], "now": per["now"]})
        vs_first = _common.speedup({"before": per["revision_1"], "now": per["now"]})
        vs_prev = _common.speedup({"before": per["previous"], "now": per["now"]})
        rows.append({"name": m.kind, "batch": args.batch, "torch_s": vs_torch["before_s"],
                     "revision_1_s": vs_first["before_s"], "numpy_s": vs_torch["now_s"],
                     "revision": fast.revision, "ratio": vs_torch["speedup"], "ratio_iqr": vs_torch["speedup_iqr"],
                     "revision_ratio": vs_first["speedup"], "revision_ratio_iqr": vs_first["speedup_iqr"],
                     "previous_revision": before, "previous_s": vs_prev["before_s"],
                     "previous_ratio": vs_prev["speedup"], "previous_ratio_iqr": vs_prev["speedup_iqr"],
                     "max_difference": diff})
        print(f"{m.kind:<18} {vs_torch['before_s'] * 1e3:>9.2f} ms {vs_first['before_s'] * 1e3:>9.2f} ms "
              f"{vs_prev['before_s'] * 1e3:>9.2f} ms {vs_torch['now_s'] * 1e3:>9.2f} ms {_ratio(vs_torch):>22} "
              f"{_ratio(vs_first):>20} {_ratio(vs_prev):>20} {diff:>11.1e}")
    h = np.random.default_rng(2).standard_normal((args.batch, cfg.models[0].hidden[0]))
    out = np.empty_like(h)
    ht, outt = torch.from_numpy(h), torch.from_numpy(out)
    inplace, zero = h.copy(), np.zeros(h.shape[1])
    per = _common.interleaved({"before": lambda: torch.tanh(ht, out=outt), "now": lambda: np.tanh(h, out=out),
                               "compiled": lambda: nptanh.add_row_tanh(inplace, zero)}, args.repeats, 200)
    s = _common.speedup({"before": per["before"], "now": per["now"]})
    c = _common.speedup({"before": per["before"], "now": per["compiled"]})
    rows.append({"name": "tanh", "batch": args.batch, "shape": list(h.shape), "torch_s": s["before_s"],
                 "numpy_s": s["now_s"], "ratio": s["speedup"], "ratio_iqr": s["speedup_iqr"],
                 "compiled_s": c["now_s"], "compiled_ratio": c["speedup"], "compiled_ratio_iqr": c["speedup_iqr"]})
    print(f"{'tanh ' + 'x'.join(map(str, h.shape)):<18} torch {s['before_s'] * 1e6:.0f} µs, np.tanh "
          f"{s['now_s'] * 1e6:.0f} µs, compiled {c['now_s'] * 1e6:.0f} µs (torch / compiled {_ratio(c)})")
    args.out.mkdir(parents=True, exist_ok=True)
    _common.write_rows(args.out / "fields.jsonl", rows, partial=False)
    (args.out / "machine.json").write_text(json.dumps(host.describe(), indent=1) + "\n")
    print(f"wrote {args.out / 'fields.jsonl'} (median of {args.repeats} rounds; the fields' median ratios: "
          f"torch / numpy {statistics.median(r['ratio'] for r in rows[:-1]):.2f}×, "
          f"revision 1 / now {statistics.median(r['revision_ratio'] for r in rows[:-1]):.2f}×, "
          f"revision {before} / now {statistics.median(r['previous_ratio'] for r in rows[:-1]):.2f}×)")


def _ratio(s: dict) -> str:
    return f"{s['speedup']:.2f}× [{s['speedup_iqr'][0]:.2f}, {s['speedup_iqr'][1]:.2f}]"


if __name__ == "__main__":
    main()
