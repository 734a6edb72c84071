"""Whether a fresh store's trainings reproduce the committed ones, per (system, kind).

Usage: ``python tools/fresh_vs_committed.py --store DIR [--out tools/results]``

For each model of the store at ``DIR`` (a cold ``HNNBOOK_STORE=DIR python -m hnnbook reproduce ...``)
whose file name, and so whose key, a committed model shares: whether every weight is bit-equal, the
largest relative difference of the first :data:`hnnbook.reproduction.ROUNDOFF_EPOCHS` training losses,
and whether its best validation MSE lies in the 99 % prediction band of the committed seeds
(:func:`hnnbook.reproduction.prediction_band`), beside the kernel revision and CPU of both. The
promise of ``verify --retrain`` (bits on the same platform and kernel revision, round-off elsewhere),
checked here on every kind a run trained, not only the pendulum's MLP and HNN. For each result
(``results/*.npz``) with a committed twin, the arrays that are not bit-equal (timings and CPU names
always differ between runs). Writes
``<out>/fresh_vs_committed.json`` and a table on stdout.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import _common
import numpy as np
import torch

from hnnbook import reproduction


def main() -> None:
    ap = _common.parser(__doc__, _common.RESULTS)
    ap.add_argument("--store", type=Path, required=True)
    ap.add_argument("--committed", type=Path, default=Path(__file__).parents[1] / "data")
    args = ap.parse_args()
    k = reproduction.ROUNDOFF_EPOCHS
    by = defaultdict(list)
    for side in sorted((args.store / "models").rglob("*.json")):
        twin = args.committed / side.relative_to(args.store)
        if not twin.exists():
            continue
        fresh, old = json.loads(side.read_text()), json.loads(twin.read_text())
        wf = torch.load(side.with_suffix(".pt"), weights_only=True)
        wc = torch.load(twin.with_suffix(".pt"), weights_only=True)
        same = all(torch.equal(wf[n], wc[n]) for n in wc) and wf.keys() == wc.keys()
        hf, hc = np.array(fresh["history"]["train"][:k]), np.array(old["history"]["train"][:k])
        by[f"{fresh['system']}/{fresh['kind']}"].append({
            "file": side.name, "weights_equal": same, "first_losses_max_rel": float(np.max(np.abs(hf - hc) / np.abs(hc))),
            "best_val": fresh["best_val"], "committed_best_val": old["best_val"],
            "kernel_revision": [old.get("kernel_revision", 1), fresh.get("kernel_revision", 1)],
            "cpu": [old.get("platform", {}).get("cpu"), fresh.get("platform", {}).get("cpu")]})
    out = {}
    print(f"{'group':28s} {'n':>2s} {'bit-equal':>9s} {'epochs 1-5':>10s} {'in band':>7s}  revision  CPU (committed -> fresh)")
    for g, rows in sorted(by.items()):
        lo, hi = reproduction.prediction_band([r["committed_best_val"] for r in rows])
        inside = sum(lo <= r["best_val"] <= hi for r in rows)
        out[g] = {"models": len(rows), "weights_equal": sum(r["weights_equal"] for r in rows),
                  "first_losses_max_rel": max(r["first_losses_max_rel"] for r in rows),
                  "roundoff_rtol": reproduction.ROUNDOFF_RTOL, "band": [lo, hi], "best_val_in_band": inside,
                  "rows": rows}
        r0 = rows[0]
        print(f"{g:28s} {len(rows):2d} {out[g]['weights_equal']:>5d}/{len(rows)} {out[g]['first_losses_max_rel']:10.1e} "
              f"{inside:>5d}/{len(rows)}  {r0['kernel_revision'][0]} -> {r0['kernel_revision'][1]}  "
              f"{r0['cpu'][0]} -> {r0['cpu'][1]}")
    results = {}
    for npz in sorted((args.store / "results").glob("*.npz")):
        twin = args.committed / "results" / npz.name
        if twin.exists():
            with np.load(npz, allow_pickle=False) as a, np.load(twin, allow_pickle=False) as b:
                differ = [k for k in b.files if k not in a.files or not np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f")]
                results[npz.name] = {"arrays": len(b.files), "not_bit_equal": differ}
            shown = [k for k in differ if not k.startswith(("train_seconds_", "cpu_"))]
            print(f"{npz.name}: {len(b.files)} arrays, {len(differ)} not bit-equal"
                  + (f" (beyond timings and CPU names: {', '.join(shown)})" if shown else ""))
    out = {"models": out, "results": results}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "fresh_vs_committed.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
