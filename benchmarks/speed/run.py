"""Speed benchmarks: the book's fast paths against the plain reference, in the same process.

Usage: ``python benchmarks/speed/run.py [--repeats 5] [--out benchmarks/speed/results/<cpu>_<date>]``

Each benchmark times ours and the plain reference (``hnnbook.reference``: ``nn.Sequential``,
``autograd.grad(create_graph=True)``, ``torch.optim.Adam``) alternately, ``--repeats`` times, on
one torch thread, and reports medians. Output: JSON lines (``name``, ``ours_s``,
``reference_s``, ``ratio`` = reference / ours) in ``<out>/run.jsonl``, the machine and versions
in ``<out>/machine.json``, and a table on stdout. These are measurements, not tests.
"""

from __future__ import annotations

import json
import platform
import statistics
import time
from pathlib import Path

import _common  # benchmarks/_common.py (the script's own folder is on sys.path)
import numpy as np
import torch

import hnnbook as hb
from hnnbook import config as C
from hnnbook import integrators, models, reference, timing, training


def _median_time(fn, repeats: int) -> float:
    fn()  # warm-up
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return statistics.median(out)


def training_step(kind: str, repeats: int, steps: int = 137) -> dict:
    """Seconds per training step (batch 512, float64): our loop vs the plain loop, same data and init.

    The marginal cost of a step: ``(t(3 epochs) - t(1 epoch)) / (2 x steps per epoch)``, so what a
    training pays once (building the model, ``torch.compile``'s trace and its disk-cached code)
    cancels, as it does over the 300 epochs of a real training. Both run the protocol: each
    epoch ends with the validation MSE on the 14,985 validation pairs and the best-validation
    checkpoint; ``steps`` = 137 is the pendulum's full epoch, so the validation pass weighs on a
    step as much as it does in the book's trainings.

    The two sides are interleaved round by round (ours, then the reference, ``repeats`` rounds),
    so a change in the machine's load hits both alike; each round gives a ratio, and the row
    reports the median ratio with the interquartile range of the rounds' ratios beside it, and a
    min-of-k ratio (``ratio_min``: each side's fastest 3-epoch and 1-epoch runs over the rounds,
    differenced once): another process's load only lengthens a run, so these minima approach the
    unloaded times from above, and the ratio of two minima is steadier than a median of differences.
    """
    data = hb.data.generate(C.DataConfig())
    n = steps * 512
    sub = hb.data.Dataset(config=data.config, t=data.t, trajectories=data.trajectories,
                          split={**data.split, "train": data.split["train"][:max(1, n // 999 + 1)]})
    sizes = (2, 64, 64, 64, 2 if kind == "mlp" else 1)
    xs, ys = sub.pairs("train")
    n_steps = -(-xs.shape[0] // 512)
    val = sub.pairs("val")
    sides = {"ours": lambda e: training.train(sub, C.ModelConfig(kind=kind), C.TrainConfig(epochs=e, batch_size=512)),
             "reference": lambda e: reference.plain_train(kind, sizes, xs, ys, epochs=e, batch_size=512, seed=42,
                                                          val=val)}

    def timed(fn):
        t = time.perf_counter()
        fn()
        return time.perf_counter() - t

    for run in sides.values():  # warm-up: compile, caches
        run(1)
    raw = {k: {3: [], 1: []} for k in sides}   # each round's t(3 epochs) and t(1 epoch), per side
    for _ in range(repeats):
        for k, run in sides.items():
            for e in (3, 1):
                raw[k][e].append(timed(lambda r=run, e=e: r(e)))
    per = {k: [(t3 - t1) / (2 * n_steps) for t3, t1 in zip(raw[k][3], raw[k][1], strict=True)] for k in sides}
    # min of k: another process's load only ever adds time, so each side's least-disturbed run of
    # 3 and of 1 epochs, over the rounds, is its best estimate; differenced once, not per round
    best = {k: (min(raw[k][3]) - min(raw[k][1])) / (2 * n_steps) for k in sides}
    ratios = [r / o for o, r in zip(per["ours"], per["reference"], strict=True)]
    q1, q3 = np.quantile(ratios, [0.25, 0.75])
    return {"name": f"train_step_{kind}", "ours_s": statistics.median(per["ours"]),
            "reference_s": statistics.median(per["reference"]), "ratio": statistics.median(ratios),
            "ratio_iqr": [float(q1), float(q3)], "rounds": repeats,
            "ours_min_s": best["ours"], "reference_min_s": best["reference"],
            "ratio_min": best["reference"] / best["ours"]}


def inference_step(kind: str, batch: int, repeats: int, calls: int = 2000) -> list[dict]:
    """Seconds per RK4 rollout step against the plain field (MLP forward / HNN autograd) under
    torch RK4: our NumPy closed-form field (the book's rollouts) and our field + RK4 compiled
    together (the compute-cost chapter's path)."""
    from hnnbook.integrators import FusedRK4
    from hnnbook.models.compiled import compiled

    m = models.build(C.ModelConfig(kind=kind), 1)
    x0 = hb.data.generate(C.DataConfig()).initial_conditions("test")[:batch]
    rk4 = integrators.RK4_METHOD
    plain = (m.net if kind == "mlp" else
             (lambda x: reference.plain_field("hnn", m.net, x, create_graph=False)))
    paths = {"": timing.InferencePath("numpy", rk4, models.fast(m).vector_field, 4),
             "_compiled": timing.InferencePath("compiled", FusedRK4(), compiled(m), 4),
             "reference": timing.InferencePath("plain", rk4, plain, 4)}
    times = {k: [] for k in paths}
    for _ in range(repeats):  # alternate, so drifts in machine load hit every path alike
        for k, p in paths.items():
            times[k].append(np.median(timing.per_step(p, x0, calls=calls, warmup=calls // 10)))
    r = statistics.median(times["reference"])
    return [{"name": f"rk4_step_{kind}{k}_batch{batch}", "ours_s": statistics.median(times[k]), "reference_s": r,
             "ratio": r / statistics.median(times[k])} for k in ("", "_compiled")]


def machine() -> dict:
    cpu = "unknown"
    try:
        cpu = next(l.split(":", 1)[1].strip() for l in Path("/proc/cpuinfo").read_text().splitlines()
                   if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    import os

    import numba
    from threadpoolctl import threadpool_info
    blas = [f"{i['internal_api']} {i['version']} ({i.get('architecture', '?')})" for i in threadpool_info()
            if i["user_api"] == "blas"]
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(), "torch": torch.__version__,
            "numpy": np.__version__, "numba": numba.__version__, "numpy_blas": blas, "threads": 1,
            "date": time.strftime("%Y-%m-%d %H:%M:%S %Z")}


def main() -> None:
    args = _common.parser(__doc__, 5).parse_args()
    _common.one_thread()
    rows = [training_step("mlp", args.repeats), training_step("hnn", args.repeats)]
    rows += [r for k in ("mlp", "hnn") for b in (1, 15) for r in inference_step(k, b, args.repeats)]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "run.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    (args.out / "machine.json").write_text(json.dumps(machine(), indent=1) + "\n")
    print(f"{'benchmark':28s} {'ours':>12s} {'reference':>12s} {'ratio':>7s}  ratio IQR over rounds  min of k")
    for r in rows:
        iqr = "[{:.2f}, {:.2f}]".format(*r["ratio_iqr"]) if "ratio_iqr" in r else ""
        mink = f"{r['ratio_min']:6.2f}×" if "ratio_min" in r else ""
        print(f"{r['name']:28s} {r['ours_s'] * 1e6:10.1f}µs {r['reference_s'] * 1e6:10.1f}µs {r['ratio']:6.2f}×  "
              f"{iqr:21s}  {mink}")


if __name__ == "__main__":
    main()
