"""How far the book's trainings are from the floor set by their matrix products.

Usage: ``python benchmarks/floor.py [--repeats 7] [--out benchmarks/results]``

For every committed model (``data/models/**.json``) it counts the steps of its training
(300 epochs x ceil(pairs / 512)) and the large products each step cannot avoid (12 of
512 x h x h for an HNN, 6 for an MLP, 2 x 12 for the separable HNN's two networks), times one
such product with NumPy's OpenBLAS on one thread (the products the NumPy engine calls), and
compares their sum with the CPU seconds the sidecars record. The ratio says how much a faster
implementation of the same arithmetic could still gain; the floor over two cores bounds the
wall time of a cold ``reproduce`` from below.

Output: ``<out>/floor.json`` and a summary on stdout.
"""

from __future__ import annotations

import json
import statistics
import time
from collections import defaultdict
from pathlib import Path

import _common  # benchmarks/_common.py (the script's own folder is on sys.path)
import numpy as np

PRODUCTS = {"mlp": 6, "hnn": 12, "separable_hnn": 24}


def product_seconds(h: int, repeats: int, calls: int = 500) -> float:
    """Median seconds of one ``(512, h) @ (h, h)`` float64 product into a preallocated output."""
    rng = np.random.default_rng(0)
    a, w, out = rng.standard_normal((512, h)), rng.standard_normal((h, h)), np.empty((512, h))
    for _ in range(50):
        np.dot(a, w.T, out=out)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(calls):
            np.dot(a, w.T, out=out)
        times.append((time.perf_counter() - t) / calls)
    return statistics.median(times)


def main() -> None:
    ap = _common.parser(__doc__, 7)
    ap.add_argument("--store", type=Path, default=Path(__file__).parents[1] / "data")
    args = ap.parse_args()
    _common.one_thread()
    metas = [json.loads(p.read_text()) for p in sorted((args.store / "models").rglob("*.json"))]
    width = {id(m): (m["widths"]["kinetic"][1] if m["kind"] == "separable_hnn" else m["widths"][1]) for m in metas}
    per_product = {h: product_seconds(h, args.repeats) for h in sorted(set(width.values()))}
    groups = defaultdict(lambda: {"models": 0, "floor_s": 0.0, "actual_s": 0.0})
    for m in metas:
        steps = m["config"]["train"]["epochs"] * -(-m["n_train_pairs"] // 512)
        g = groups[f"{m['system']}/{m['kind']}"]
        g["models"] += 1
        g["floor_s"] += steps * PRODUCTS[m["kind"]] * per_product[width[id(m)]]
        g["actual_s"] += m["train_seconds"]
    floor, actual = sum(g["floor_s"] for g in groups.values()), sum(g["actual_s"] for g in groups.values())
    out = {"product_us": {str(h): s * 1e6 for h, s in per_product.items()}, "groups": dict(groups),
           "models": len(metas), "floor_cpu_min": floor / 60, "actual_cpu_min": actual / 60,
           "actual_over_floor": actual / floor, "floor_wall_min_2_cores": floor / 120}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "floor.json").write_text(json.dumps(out, indent=1) + "\n")
    print("one 512 x h x h product: " + ", ".join(f"h={h}: {s * 1e6:.0f} µs" for h, s in per_product.items()))
    print(f"{'models':26s} {'n':>3s} {'floor':>9s} {'actual':>9s} {'ratio':>6s}")
    for k, g in sorted(groups.items()):
        print(f"{k:26s} {g['models']:3d} {g['floor_s'] / 60:7.1f}min {g['actual_s'] / 60:7.1f}min "
              f"{g['actual_s'] / g['floor_s']:5.2f}×")
    print(f"{'all':26s} {len(metas):3d} {floor / 60:7.1f}min {actual / 60:7.1f}min {actual / floor:5.2f}×  "
          f"(floor on 2 cores: {floor / 120:.1f} min wall)")


if __name__ == "__main__":
    main()
