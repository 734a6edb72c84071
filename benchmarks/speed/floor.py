"""How far the book's trainings are from the floor set by their matrix products.

Usage: ``python benchmarks/speed/floor.py [--repeats 7] [--out benchmarks/speed/results/<cpu>_<date>]``

For every committed model (``data/models/**.json``) it counts the steps of its training
(300 epochs x ceil(pairs / 512)) and the products each step cannot avoid, in units of one
512 x h x h product: 12 for an HNN, 6 for an MLP, 2 x 12 for the separable HNN's two networks,
and for an LNN 6 (1 + d) per hidden-to-hidden layer (its kernel's revision 4 goes forward over
reverse: the values and d tangents forward, the adjoints and their d tangents back, each product
once more for the weight gradient and once for the input's; revisions 1-3 propagated the first
and second derivatives forward, 3 (1 + 2d + 2d²)). A G-SympNet's products are thin (one side is the d
state columns): per module two each of 512 x d x n, 512 x n x d and d x 512 x n, each timed
as the cheaper of OpenBLAS and a plain compiled loop (:data:`THIN`; before 2026-12-24 all six
were timed as 512 x n x d by OpenBLAS, which put the floor above the kernel's own step). The LA-SympNet's arrays are
too small for a product floor to mean anything, so it is counted apart (``no_floor``). A second
floor adds the tanh evaluations a step cannot avoid either (one per hidden unit and row at that
width, by the cheapest on this machine of :data:`TANH_WAYS`: NumPy's ``tanh``, the ``tanh`` built
from NumPy's ``exp`` and the compiled one of :mod:`hnnbook.models.nptanh`; NumPy's are scalar
without AVX-512, and the cheapest way is recorded in ``tanh_way``): for the G-SympNet, whose thin products are one multiply-add per tanh, they are
most of its floor (``floor_with_tanh_s``, ``actual_over_floor_with_tanh``). Each
product shape is timed with NumPy's OpenBLAS on one thread (the products the NumPy engine
calls), and the floor is compared with the CPU seconds the sidecars record (a model trained by
another engine is its own group). Where one kind was trained at several pair counts (the
sample-efficiency sweep), a line fitted through its times splits off what a training costs
whatever its size: per-epoch validation, data, start-up. The ratio says how much a faster
implementation of the same arithmetic could still gain; the floor over two cores bounds the
wall time of a cold ``reproduce`` from below. The products are timed on the machine at hand and
the sidecars were recorded wherever each model trained, so the ratio is also given per CPU the
sidecars name (``by_cpu``); only the row of this machine's CPU compares like with like.

With ``--store`` pointed at the store of a cold ``reproduce`` run here (``HNNBOOK_STORE=DIR python -m
hnnbook reproduce ...``) and ``--wall-seconds`` its wall time, the ratio is that of a fresh run on
one machine, and its wall time is set beside the floor on 2 cores. The product is timed once, here and
now; where the machine's speed moves between that moment and the trainings (a shared host),
``floor_probe.py`` times the floor during a training instead.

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


def _median_call(f, repeats: int, calls: int) -> float:
    """Median over ``repeats`` rounds of the seconds per call of ``f`` (after 20 warm-up calls)."""
    for _ in range(20):
        f()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(calls):
            f()
        times.append((time.perf_counter() - t) / calls)
    return statistics.median(times)


#: A product with a side this thin (the G-SympNet's d state columns) is timed both ways, by
#: OpenBLAS and by a plain compiled loop, and the cheaper counts: at such shapes OpenBLAS's
#: packing and call cost dominate its arithmetic, and the G-SympNet's kernel does four of its six
#: thin products in loops of its own, so OpenBLAS's time alone overstated its floor (ours / floor
#: came out below 1 on two CPUs).
THIN = 3


def _blas_call(m: int, k: int, n: int):
    rng = np.random.default_rng(0)
    a, w, out = rng.standard_normal((m, k)), rng.standard_normal((n, k)), np.empty((m, n))
    return lambda: np.dot(a, w.T, out=out)


def _loop_call(m: int, k: int, n: int):
    """A function of no arguments: ``(m, k) @ (k, n)`` as the G-SympNet kernel's own plain loop
    (``npsympnet._pre`` with a zero bias: row by row, the inner loop along the output's row)."""
    from hnnbook.models import npsympnet

    rng = np.random.default_rng(0)
    a, b, out, zero = rng.standard_normal((m, k)), rng.standard_normal((k, n)), np.empty((m, n)), np.zeros(n)
    return lambda: npsympnet._pre(a, b, zero, out)


def product_call(m: int, k: int, n: int):
    """A function of no arguments: one ``(m, k) @ (k, n)`` float64 product into a preallocated
    output, by OpenBLAS; where a side is at most :data:`THIN`, by the cheaper (timed here) of
    OpenBLAS and a plain compiled loop."""
    blas = _blas_call(m, k, n)
    if min(m, k, n) > THIN:
        return blas
    loop = _loop_call(m, k, n)
    return min((blas, loop), key=lambda f: _median_call(f, 5, 50))


#: The ways a step can evaluate tanh: NumPy's ``np.tanh``; ``1 - 2 / (exp(2z) + 1)`` with NumPy's
#: ``exp`` and the kernels' fused division (``npkernels._tanh_from_exp``); the same formula in one
#: compiled pass with its own ``exp`` (``nptanh``, the training kernels' way since their revisions
#: of 2026-12-22).
TANH_WAYS = ("numpy", "exp", "compiled")


def tanh_call(n: int, way: str = "exp"):
    """A function of no arguments: tanh over a (512, n) float64 array into a preallocated output,
    one of :data:`TANH_WAYS` (the ``exp`` way's doubling of the argument is fused into the bias
    addition in the kernels, so it is left out here; the ``compiled`` way,
    :mod:`hnnbook.models.nptanh`, is timed with its bias addition, which it fuses)."""
    from hnnbook.models import npkernels, nptanh

    if way not in TANH_WAYS:
        raise ValueError(f"way={way!r} is invalid: allowed one of {TANH_WAYS}")
    a = np.random.default_rng(0).standard_normal((512, n))
    out = np.empty_like(a)
    if way == "numpy":
        return lambda: np.tanh(a, out=out)
    if way == "compiled":  # in place on its own output (its cost does not depend on the values)
        b = np.zeros(n)
        out[:] = a
        return lambda: nptanh.add_row_tanh(out, b)

    def from_exp():
        np.exp(a, out=out)
        npkernels._tanh_from_exp(out)
    return from_exp


def product_seconds(m: int, k: int, n: int, repeats: int, calls: int = 200) -> float:
    """Median seconds of one :func:`product_call`."""
    return _median_call(product_call(m, k, n), repeats, calls)


def tanh_way(n: int, repeats: int, calls: int = 200) -> tuple[str, float]:
    """The cheaper of :data:`TANH_WAYS` at width ``n`` on this machine, and its median seconds."""
    return min(((w, _median_call(tanh_call(n, w), repeats, calls)) for w in TANH_WAYS), key=lambda t: t[1])


def tanh_seconds(n: int, repeats: int, calls: int = 200) -> float:
    """Median seconds of one tanh over a (512, n) array by the cheaper way (:func:`tanh_way`)."""
    return tanh_way(n, repeats, calls)[1]


#: Products per pair of adjacent hidden layers (a, b), in units of one 512 x a x b product: the
#: forward pass and twice backward (the weight gradient and the input gradient); the HNN's input
#: gradient doubles it (its loss differentiates a backward pass); an LNN's forward and reverse
#: passes carry 1 + d columns a row each (forward over reverse, its kernel's revision 4), and each is
#: run backwards once. The MLP's kernel trains the ladder's rungs.
PER_PAIR = {"mlp": lambda d: 3, "second_order": lambda d: 3, "newtonian": lambda d: 3, "hnn": lambda d: 6,
            "separable_hnn": lambda d: 6, "lnn": lambda d: 6 * (1 + d)}


def _nets(kind: str, widths: dict) -> list[list[int]]:
    """The layered networks of a model (``widths`` in the form ``model.widths()`` has)."""
    return [widths["kinetic"], widths["potential"]] if kind == "separable_hnn" else [widths["net"]]


def step_tanh_widths(kind: str, widths: dict) -> list[int]:
    """The hidden widths whose units each take one tanh per row in a training step."""
    if kind == "g_sympnet":
        return list(widths["module_widths"])
    if kind in PER_PAIR:
        return [n for net in _nets(kind, widths) for n in net[1:-1]]
    return []


def step_products(kind: str, widths: dict, dim: int) -> list[tuple[int, tuple[int, int, int]]]:
    """``[(count, (m, k, n))]``: the products one training step of this model cannot avoid
    (``widths`` in the form ``model.widths()`` has; empty for the LA-SympNet)."""
    counts: dict[tuple[int, int, int], int] = {}  # equal shapes merged, in order
    if kind in PER_PAIR:
        for net in _nets(kind, widths):
            for a, b in zip(net[1:-2], net[2:-1], strict=True):
                counts[512, a, b] = counts.get((512, a, b), 0) + PER_PAIR[kind](dim)
    elif kind == "g_sympnet":  # per module: u = z Kᵀ and h = ḡ_w Kᵀ (d inside), s (aK) and g K (over
        # the width), ∂K's gᵀ z and sᵀ ḡ_w (over the batch)
        for n in widths["module_widths"]:
            for shape in ((512, dim, n), (512, n, dim), (dim, 512, n)):
                counts[shape] = counts.get(shape, 0) + 2
    return [(c, shape) for shape, c in counts.items()]


def of(meta: dict) -> tuple[str, dict]:
    """A sidecar's kind and widths, the widths read as today's (older sidecars' forms included)."""
    from hnnbook.experiments import trained

    return meta["kind"], trained.recorded_widths(meta["widths"], meta["kind"])


def fixed_cost(metas: list[dict]) -> dict:
    """Per (system, kind) of the NumPy engine trained on a subset of its trajectories at several
    pair counts (the sample-efficiency sweep, trained side by side in one session, so under the
    same load; the full-data models were trained in many sessions, under varying load, and would
    bend the line): the least-squares line ``train_seconds = fixed + per_pair · pairs`` over its models. The
    intercept is what a training costs whatever its size (per-epoch validation on the full
    validation split, data, start-up), and ``fixed_share`` its share at the largest pair count."""
    by = defaultdict(list)
    for m in metas:
        tr = m["config"]["train"]
        if tr.get("engine", "numpy") == "numpy" and tr.get("n_train_trajectories") is not None:
            by[f"{m['system']}/{m['kind']}"].append((m["n_train_pairs"], m["train_seconds"]))
    out = {}
    for k, pts in sorted(by.items()):
        n, t = np.array(pts, dtype=float).T
        if len(set(n)) < 2:
            continue
        per_pair, fixed = np.polyfit(n, t, 1)
        big = t[n == n.max()].mean()
        out[k] = {"fixed_s": float(fixed), "per_pair_ms": float(per_pair * 1e3), "largest_pairs": int(n.max()),
                  "fixed_share": float(fixed / big), "models": len(pts)}
    return out


def main() -> None:
    ap = _common.parser(__doc__, 7)
    ap.add_argument("--store", type=Path, default=Path(__file__).parents[2] / "data")
    ap.add_argument("--wall-seconds", type=float, default=None,
                    help="wall time of the cold reproduce that trained the store's models (with its evaluations), "
                         "to set beside the floor on 2 cores")
    args = ap.parse_args()
    _common.one_thread()
    from hnnbook import host

    here = host.describe()["cpu"]  # the products are timed here; a sidecar of another CPU compares across machines
    metas = [json.loads(p.read_text()) for p in sorted((args.store / "models").rglob("*.json"))]
    shapes = {shape for m in metas for _, shape in step_products(*of(m), m["dim"])}
    per_product = {shape: product_seconds(*shape, args.repeats) for shape in sorted(shapes)}
    ways = {n: tanh_way(n, args.repeats) for n in sorted({n for m in metas for n in step_tanh_widths(*of(m))})}
    per_tanh = {n: s for n, (_, s) in ways.items()}
    groups = defaultdict(lambda: {"models": 0, "floor_s": 0.0, "floor_with_tanh_s": 0.0, "actual_s": 0.0})
    no_floor = defaultdict(lambda: {"models": 0, "actual_s": 0.0})
    by_cpu = defaultdict(lambda: {"models": 0, "floor_s": 0.0, "floor_with_tanh_s": 0.0, "actual_s": 0.0})
    for m in metas:
        steps = m["config"]["train"]["epochs"] * -(-m["n_train_pairs"] // 512)
        products = step_products(*of(m), m["dim"])
        engine = m["config"]["train"].get("engine", "numpy")
        key = f"{m['system']}/{m['kind']}" + ("" if engine == "numpy" else f"/{engine}")
        floor_s = steps * sum(n * per_product[shape] for n, shape in products)
        tanh_s = steps * sum(per_tanh[n] for n in step_tanh_widths(*of(m)))
        for acc in ((groups[key], by_cpu[m.get("platform", {}).get("cpu", "unknown")]) if products
                    else (no_floor[key],)):
            acc["models"] += 1
            acc["actual_s"] += m["train_seconds"]
            if products:
                acc["floor_s"] += floor_s
                acc["floor_with_tanh_s"] += floor_s + tanh_s
    floor, actual = sum(g["floor_s"] for g in groups.values()), sum(g["actual_s"] for g in groups.values())
    floor_tanh = sum(g["floor_with_tanh_s"] for g in groups.values())
    out = {"product_us": {"x".join(map(str, k)): s * 1e6 for k, s in per_product.items()}, "groups": dict(groups),
           "no_floor": dict(no_floor), "models": sum(g["models"] for g in groups.values()),
           "floor_cpu_min": floor / 60, "actual_cpu_min": actual / 60,
           "actual_over_floor": actual / floor, "floor_wall_min_2_cores": floor / 120,
           "tanh_us": {str(n): s * 1e6 for n, s in per_tanh.items()},
           "tanh_way": {str(n): w for n, (w, _) in ways.items()}, "floor_with_tanh_cpu_min": floor_tanh / 60,
           "actual_over_floor_with_tanh": actual / floor_tanh,
           "fixed_cost": fixed_cost(metas), "here": here, "by_cpu": dict(by_cpu), "store": str(args.store)}
    if args.wall_seconds is not None:
        out |= {"wall_min": args.wall_seconds / 60, "wall_over_floor_2_cores": args.wall_seconds / (floor / 2)}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "floor.json").write_text(json.dumps(out, indent=1) + "\n")
    print("one product: " + ", ".join(f"{'x'.join(map(str, k))}: {s * 1e6:.0f} µs" for k, s in per_product.items()))
    print(f"{'models':26s} {'n':>3s} {'floor':>9s} {'actual':>9s} {'ratio':>6s}  (with tanh)")
    for k, g in sorted(groups.items()):
        print(f"{k:26s} {g['models']:3d} {g['floor_s'] / 60:7.1f}min {g['actual_s'] / 60:7.1f}min "
              f"{g['actual_s'] / g['floor_s']:5.2f}×  {g['actual_s'] / g['floor_with_tanh_s']:5.2f}×")
    print(f"{'all':26s} {out['models']:3d} {floor / 60:7.1f}min {actual / 60:7.1f}min {actual / floor:5.2f}×  "
          f"{actual / floor_tanh:5.2f}×  (floor on 2 cores: {floor / 120:.1f} min wall)")
    if args.wall_seconds is not None:
        print(f"the cold run took {args.wall_seconds / 60:.1f} min wall: {out['wall_over_floor_2_cores']:.2f}× the floor on 2 cores")
    for cpu, g in sorted(by_cpu.items()):
        print(f"  trained on {cpu}{' (this CPU)' if cpu == here else ''}: {g['models']} models, "
              f"{g['actual_s'] / g['floor_s']:.2f}× the floor timed here")
    for k, g in sorted(no_floor.items()):
        print(f"{k:26s} {g['models']:3d} {'(no floor)':>9s} {g['actual_s'] / 60:7.1f}min")
    for k, f in out["fixed_cost"].items():
        print(f"{k}: {f['fixed_s']:.1f} s per training whatever its size (fit over {f['models']} models), "
              f"{f['fixed_share']:.0%} of one at {f['largest_pairs']:,} pairs")


if __name__ == "__main__":
    main()
