"""A training's time against the product floor timed during that training, not before or after it.

Usage: ``python benchmarks/speed/floor_probe.py [--kinds mlp,hnn,separable_hnn] [--epochs 300] [--out benchmarks/speed/results/<cpu>_<date>]``

``floor.py`` times one product and compares it with sidecars recorded at other moments. On a
shared machine that is not steady: on the Intel Xeon of 2026-12-15 the same 512 x 64 x 64 product,
timed alone by ``floor.py``'s own code, took 81-85 µs in one minute and 172-183 µs ten minutes
before, so a floor timed once can move a ratio by a factor of two. Here each model of the
pendulum protocol (seed 42, the full protocol unless ``--epochs`` says otherwise) is trained by
``hnnbook.training.train`` while a probe times ``--probe`` of the floor's products after every
epoch, in the same process and on the same core (the probe's time is subtracted from the
training's). The training's seconds over the floor at the median probe is a ratio whose two sides
saw the same machine; the probes' spread over the epochs says how much the machine moved. Writes
``<out>/floor_probe.json`` and a table on stdout.
"""

from __future__ import annotations

import json
import statistics
import time

import _common  # benchmarks/_common.py (the script's own folder is on sys.path)
import floor  # benchmarks/speed/floor.py: the products a step cannot avoid
import numpy as np

import hnnbook as hb
from hnnbook import config as C
from hnnbook import host, training


def probed(kind: str, data, epochs: int, probe: int) -> dict:
    cfg = _common.pendulum_model(kind)
    tm = training.train(data, cfg, C.TrainConfig(epochs=1))  # warm-up: Numba's cached code, the data's pairs
    (count, shape), = floor.step_products(*floor.of(tm.meta), tm.meta["dim"])
    rng = np.random.default_rng(0)
    m, k, n = shape
    a, w, out = rng.standard_normal((m, k)), rng.standard_normal((n, k)), np.empty((m, n))
    per, spent = [], []

    def after_epoch(*_):
        t = time.perf_counter()
        for _ in range(probe):
            t1 = time.perf_counter()
            np.dot(a, w.T, out=out)
            per.append(time.perf_counter() - t1)
        spent.append(time.perf_counter() - t)

    t0 = time.perf_counter()
    tm = training.train(data, cfg, C.TrainConfig(epochs=epochs), progress=after_epoch)
    seconds = time.perf_counter() - t0 - sum(spent)
    steps = epochs * -(-tm.meta["n_train_pairs"] // 512)
    by_epoch = [statistics.median(per[i:i + probe]) for i in range(0, len(per), probe)]
    product = statistics.median(per)
    return {"kind": kind, "widths": tm.meta["widths"], "epochs": epochs, "steps": steps,
            "products_per_step": count, "shape": list(shape), "train_s": seconds,
            "product_us_median": product * 1e6, "product_us_epoch_range": [min(by_epoch) * 1e6, max(by_epoch) * 1e6],
            "floor_s": steps * count * product, "ratio": seconds / (steps * count * product),
            "ratio_at_fastest_epoch": seconds / (steps * count * min(by_epoch)),
            "ratio_at_slowest_epoch": seconds / (steps * count * max(by_epoch))}


def main() -> None:
    ap = _common.parser(__doc__, 1)
    ap.add_argument("--kinds", default="mlp,hnn,separable_hnn")
    ap.add_argument("--epochs", type=int, default=300)
    ap.add_argument("--probe", type=int, default=20, help="products timed after each epoch")
    args = ap.parse_args()
    _common.one_thread()
    data = hb.data.generate(C.DataConfig())
    rows = [probed(k, data, args.epochs, args.probe) for k in args.kinds.split(",")]
    out = {"cpu": host.describe()["cpu"], "date": time.strftime("%Y-%m-%d %H:%M"), "rows": rows}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "floor_probe.json").write_text(json.dumps(out, indent=1) + "\n")
    print(out["cpu"])
    for r in rows:
        lo, hi = r["product_us_epoch_range"]
        print(f"{r['kind']:14s} {r['train_s']:6.1f} s against a floor of {r['floor_s']:5.1f} s: {r['ratio']:.2f}× "
              f"(product {r['product_us_median']:.0f} µs, per-epoch medians {lo:.0f}-{hi:.0f} µs: "
              f"{r['ratio_at_slowest_epoch']:.2f}×-{r['ratio_at_fastest_epoch']:.2f}×)")


if __name__ == "__main__":
    main()
