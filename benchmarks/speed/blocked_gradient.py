"""A weight gradient ``dzᵀ h`` over a batch of 512 rows by one OpenBLAS product, against the same sum
over row blocks (one product per block into a buffer, added): the tried-and-not-taken kernel
change of 2026-12-24 (``benchmarks/speed/README.md``, the Zen 5 section).

Usage: ``python benchmarks/speed/blocked_gradient.py`` (one thread; run it once as the machine
sets ``OPENBLAS_CORETYPE`` and once with it unset, ``env -u OPENBLAS_CORETYPE -u
OPENBLAS_L2_SIZE``, to compare OpenBLAS's kernels). Prints the kernel and, per width, the median
µs of the whole product and of 256-, 128- and 64-row blocks. Measurements, not tests.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import threadpoolctl


def _median(f, calls: int = 300, repeats: int = 7) -> float:
    f()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(calls):
            f()
        times.append((time.perf_counter() - t) / calls)
    return statistics.median(times)


def blocked(dz, h, G, T, c: int):
    """A function of no arguments: ``G = dzᵀ h`` summed over blocks of ``c`` rows (``T`` a buffer)."""
    def f():
        np.dot(dz[:c].T, h[:c], out=G)
        for r in range(c, dz.shape[0], c):
            np.dot(dz[r:r + c].T, h[r:r + c], out=T)
            G.__iadd__(T)
    return f


def main() -> None:
    threadpoolctl.threadpool_limits(1)
    print(threadpoolctl.threadpool_info()[0]["architecture"])
    rng = np.random.default_rng(0)
    for w in (45, 64, 90, 128):
        dz, h = rng.standard_normal((512, w)), rng.standard_normal((512, w))
        G, T = np.empty((w, w)), np.empty((w, w))
        whole = _median(lambda dz=dz, h=h, G=G: np.dot(dz.T, h, out=G))
        splits = " ".join(f"split{c} {_median(blocked(dz, h, G, T, c)) * 1e6:.1f}" for c in (256, 128, 64))
        print(w, f"dz.T@h {whole * 1e6:.1f}us", splits)


if __name__ == "__main__":
    main()
