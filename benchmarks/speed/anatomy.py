"""Where one epoch of an MLP or HNN training spends its time, set against the product floor.

Usage: ``python benchmarks/speed/anatomy.py [--repeats 5] [--kinds mlp,hnn,separable_hnn] [--out benchmarks/speed/results/<cpu>_<date>]``

``floor.py`` says that the book's trainings take 2-3x the time of their unavoidable matrix
products; this says what the rest is. It runs the pendulum's full epoch (137 steps of 512 plus the
validation pass over 14,985 pairs) of ``hnnbook.training.train`` with the NumPy engine, one thread,
and times every call the step makes into a library: each ``np.dot`` (by its shape: the 512 x h x h
products the floor counts, the h x 512 x h weight-gradient products (also counted by the floor,
transposed operand), and the thin first and last layers it does not count), ``np.exp`` and the
fused passes of ``hnnbook.models.npkernels`` and the compiled ``tanh`` of ``hnnbook.models.nptanh``
(by name), Adam, and the validation pass as a whole.
What no call accounts for (the batch gather, Python between the calls, the wrappers' own cost)
is the remainder; less the instrumented epoch's excess over a plain one it estimates the remainder
of an uninstrumented epoch (``remainder_less_timers_s``: a timer costs more in place than the
calibration of an empty wrapped call says). The Python of the step's kernel alone is timed too,
with every product, ``exp`` and fused pass replaced by a no-op (``python_only_step_s``).

Timing every call perturbs the epoch a little: the instrumented epoch and a plain one (median of
``--repeats`` marginal epochs, ``(t(3 epochs) - t(1 epoch)) / 2``) are both reported. The floor is
``floor.py``'s: the step's 512 x h x h products (12 for an HNN, 6 for an MLP) timed alone, and with
one tanh per hidden unit and row added (the cheaper way here, ``floor.tanh_way``). Nothing is trained to completion; the numbers hold for
the machine at hand (its CPU is recorded). Writes ``<out>/anatomy.json`` and a table on stdout.
"""

from __future__ import annotations

import collections
import contextlib
import json
import statistics
import time

import _common  # benchmarks/_common.py (the script's own folder is on sys.path)
import floor  # benchmarks/speed/floor.py: the floor's product and tanh timings
import numpy as np

import hnnbook as hb
from hnnbook import config as C
from hnnbook import host, training
from hnnbook.models import npkernels, nptanh

#: The categories a call falls into, in the order of the table.
CATEGORIES = ("products counted by the floor", "thin products (first and last layer)", "tanh (bias, exp, division)",
              "other fused passes", "adam", "validation (all of it)", "remainder (gather, python, wrappers)")
TANH_PASSES = {"_add_row_double", "_tanh_from_exp", "add_row_tanh"}  # the last: nptanh, kernel revision 2


class _Clock:
    """Seconds and calls per key, and whether the calls are inside the validation pass."""

    def __init__(self):
        self.s, self.n, self.in_validation = collections.defaultdict(float), collections.Counter(), False

    def wrap(self, key, f):
        def timed(*a, **k):
            t = time.perf_counter()
            r = f(*a, **k)
            if not self.in_validation:
                self.s[key] += time.perf_counter() - t
                self.n[key] += 1
            return r
        return timed


class _NumpyProxy:
    """``np`` for :mod:`npkernels`' Python code, with ``dot`` and ``exp`` timed."""

    def __init__(self, clock: _Clock, h: int):
        def dot(a, b, out=None):
            t = time.perf_counter()
            r = np.dot(a, b, out=out)
            if not clock.in_validation:
                k = ("products counted by the floor" if min(a.shape[0], a.shape[1], b.shape[1]) >= h
                     else "thin products (first and last layer)")
                clock.s[k] += time.perf_counter() - t
                clock.n[k] += 1
            return r
        self.dot, self.exp = dot, clock.wrap("exp", np.exp)

    def __getattr__(self, name):
        return getattr(np, name)


class _ModuleProxy:
    """A module whose Numba-compiled functions ``f`` are ``passes(name, f)``."""

    def __init__(self, module, passes):
        self._module, self._passes = module, passes

    def __getattr__(self, name):
        f = getattr(self._module, name)
        return self._passes(name, f) if hasattr(f, "py_func") else f


@contextlib.contextmanager
def _patched_kernels(np_proxy, passes):
    """:mod:`npkernels`' Python code with ``np_proxy`` for ``np`` and each Numba-compiled pass ``f``
    (called from that code) replaced by ``passes(name, f)``, then restored."""
    saved = dict(vars(npkernels))
    try:
        npkernels.np = np_proxy
        for name, f in saved.items():
            if hasattr(f, "py_func"):
                setattr(npkernels, name, passes(name, f))
        npkernels.nptanh = _ModuleProxy(nptanh, passes)  # the compiled tanh the kernels call there
        yield
    finally:
        vars(npkernels).update(saved)


@contextlib.contextmanager
def instrumented(clock: _Clock, h: int):
    """Every library call of the NumPy engine's MLP/HNN step timed into ``clock``, then restored."""
    engine = training._NumpyEngine
    validate, step = engine.validate, engine.step

    def timed_validate(self):
        clock.in_validation = True
        t = time.perf_counter()
        try:
            return validate(self)
        finally:
            clock.in_validation = False
            clock.s["validation (all of it)"] += time.perf_counter() - t
            clock.n["validation (all of it)"] += 1

    try:
        with _patched_kernels(_NumpyProxy(clock, h), clock.wrap):
            engine.validate = timed_validate
            engine.step = clock.wrap("step", step)
            yield
    finally:
        engine.validate, engine.step = validate, step


def category(key: str) -> str:
    if key in CATEGORIES:
        return key
    if key == "exp" or key in TANH_PASSES:
        return "tanh (bias, exp, division)"
    return "adam" if key == "adam" else "other fused passes"


def wrapper_cost(calls: int = 200_000) -> float:
    """Seconds one timed wrapper adds to a call (an empty function, wrapped against bare)."""
    clock, f = _Clock(), (lambda: None)
    g = clock.wrap("x", f)
    per = _common.interleaved({"bare": f, "wrapped": g}, 5, calls)
    return statistics.median(per["wrapped"]) - statistics.median(per["bare"])


class _NoOpNumpy:
    """``np`` for :mod:`npkernels`' Python code with ``dot`` and ``exp`` doing nothing."""

    dot = exp = staticmethod(lambda *a, out=None: out)

    def __getattr__(self, name):
        return getattr(np, name)


def python_only_seconds(kind: str, calls: int = 2000) -> float:
    """Seconds of one training step's kernel call with every product, ``exp`` and fused pass
    replaced by a no-op: the Python between the calls, and the calls' own dispatch to a no-op."""
    model, shapes, theta, P, x, y = _common.kernel_inputs(_common.pendulum_model(kind), 1)
    loss_and_grad, _ = model.numpy_kernel()
    G = npkernels.views(np.zeros_like(theta), shapes)
    loss_and_grad(P, G, x, y)  # compiled passes loaded, workspaces made
    with _patched_kernels(_NoOpNumpy(), lambda name, f: (lambda *a: 0.0)):
        t = time.perf_counter()
        for _ in range(calls):
            loss_and_grad(P, G, x, y)
        return (time.perf_counter() - t) / calls


def anatomy(kind: str, data, repeats: int) -> dict:
    model_cfg = _common.pendulum_model(kind)

    def epochs(e):
        t = time.perf_counter()
        tm = training.train(data, model_cfg, C.TrainConfig(epochs=e))
        return time.perf_counter() - t, tm.meta

    _, meta = epochs(1)  # warm-up: Numba's cached code loaded, buffers made
    h = meta["widths"]["kinetic" if kind == "separable_hnn" else "net"][1]  # the first hidden width
    plain, runs = [], []
    for _ in range(repeats):  # plain and instrumented epochs in turn, so the load falls on both alike
        plain.append((epochs(3)[0] - epochs(1)[0]) / 2)
        per_e = {}
        for e in (3, 1):
            clock = _Clock()
            with instrumented(clock, h):
                t, _ = epochs(e)
            per_e[e] = (t, clock)
        (t3, c3), (t1, c1) = per_e[3], per_e[1]
        runs.append({"epoch_s": (t3 - t1) / 2,
                     "s": {k: (c3.s[k] - c1.s.get(k, 0.0)) / 2 for k in c3.s},
                     "n": {k: (c3.n[k] - c1.n.get(k, 0)) // 2 for k in c3.n}})
    plain_iqr = [float(q) for q in np.quantile(plain, [0.25, 0.75])]
    plain = statistics.median(plain)
    med = {k: statistics.median(r["s"].get(k, 0.0) for r in runs) for k in runs[0]["s"]}
    calls = runs[0]["n"]
    epoch_s = statistics.median(r["epoch_s"] for r in runs)
    wrapped_calls = sum(n for k, n in calls.items() if k not in ("step", "validation (all of it)"))
    by = dict.fromkeys(CATEGORIES, 0.0)
    for k, s in med.items():
        if k != "step":
            by[category(k)] += s
    by["remainder (gather, python, wrappers)"] = epoch_s - sum(by.values())
    steps = calls["step"]
    products = floor.step_products(*floor.of(meta), meta["dim"])
    floor_s = steps * sum(n * floor.product_seconds(*shape, repeats) for n, shape in products)
    tanh_s = steps * sum(floor.tanh_seconds(n, repeats) for n in floor.step_tanh_widths(*floor.of(meta)))
    return {"kind": kind, "widths": meta["widths"], "steps_per_epoch": steps, "plain_epoch_s": plain, "plain_epoch_iqr_s": plain_iqr,
            "instrumented_epoch_s": epoch_s, "seconds": by, "calls": calls, "seconds_by_call": med,
            "wrapped_calls": wrapped_calls, "floor_s": floor_s,
            "remainder_less_timers_s": by[CATEGORIES[-1]] - (epoch_s - plain),
            "python_only_step_s": python_only_seconds(kind), "floor_with_tanh_s": floor_s + tanh_s,
            "plain_over_floor": plain / floor_s, "plain_over_floor_with_tanh": plain / (floor_s + tanh_s)}


def main() -> None:
    ap = _common.parser(__doc__, 5)
    ap.add_argument("--kinds", default="mlp,hnn,separable_hnn")
    args = ap.parse_args()
    _common.one_thread()
    data = hb.data.generate(C.DataConfig())
    per_wrap = wrapper_cost()
    rows = [anatomy(k, data, args.repeats) for k in args.kinds.split(",")]
    out = {"cpu": host.describe()["cpu"], "date": time.strftime("%Y-%m-%d"), "repeats": args.repeats,
           "wrapper_us": per_wrap * 1e6, "rows": rows}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "anatomy.json").write_text(json.dumps(out, indent=1) + "\n")
    print(f"{out['cpu']}; one timed wrapper adds {per_wrap * 1e6:.2f} µs a call")
    for r in rows:
        f = r["floor_s"]
        print(f"\n{r['kind']} {r['widths']}: plain epoch {r['plain_epoch_s'] * 1e3:.0f} ms "
              f"({r['plain_over_floor']:.2f}× the product floor of {f * 1e3:.0f} ms, "
              f"{r['plain_over_floor_with_tanh']:.2f}× with tanh); instrumented {r['instrumented_epoch_s'] * 1e3:.0f} ms, "
              f"{r['wrapped_calls']} timed calls (~{r['wrapped_calls'] * per_wrap * 1e3:.1f} ms of wrappers)")
        for c in CATEGORIES:
            s = r["seconds"][c]
            print(f"  {c:40s} {s * 1e3:7.1f} ms  {s / f:5.2f}× floor")
        s = r["remainder_less_timers_s"]
        print(f"  {'remainder less the timers (- instr. + plain)':40s} {s * 1e3:7.1f} ms  {s / f:5.2f}× floor")
        print(f"  the kernel's Python alone (every call a no-op): {r['python_only_step_s'] * 1e6:.1f} µs a step")


if __name__ == "__main__":
    main()
