"""The machine the arithmetic runs on: one fixed vector-maths path, and a record of the rest.

Contract:
- :func:`pin` (run when ``hnnbook`` is imported, before any torch maths) fixes MKL's
  conditional numerical reproducibility branch to ``COMPATIBLE``. torch hands ``sin`` / ``cos``
  of float64 tensors (the pendulum's field and energy) to MKL's vector maths, which otherwise picks
  its code path by CPU: an Intel Xeon and an AMD EPYC then generate pendulum data that differ in
  the last bits, and after 300 epochs models that differ like two seeds. ``COMPATIBLE`` is MKL's
  path on every x86-64 CPU (it is what MKL already runs on AMD, where the book's artifacts were
  trained), so pinning it changes no committed result. A user's ``MKL_CBWR`` is overridden.
- :func:`describe` records what else decides the bits and cannot be fixed without giving up the
  vendor libraries' speed: NumPy's SIMD dispatch (``exp`` in the training engine and ``tanh`` in the
  rollouts differ between its AVX-512 and AVX2 loops), OpenBLAS's kernel for the products (its
  ``SkylakeX`` and ``Haswell`` kernels sum in other orders), torch's ATen capability (its
  initialisation differs between ``DEFAULT`` and ``AVX2``), the architecture and library versions.
  ``tools/host_dependence.py`` measures each of these.
- :func:`bit_promise` says whether two descriptions promise identical bits: when every field of
  :data:`DECIDES_BITS` agrees. Elsewhere only round-off agreement is promised.
"""

from __future__ import annotations

import ctypes
import os
import platform as _platform
import sys
from pathlib import Path

#: ``MKL_CBWR_COMPATIBLE`` in ``mkl_cbwr.h``; ``MKL_CBWR_BRANCH`` asks for the current branch.
_MKL_COMPATIBLE, _MKL_BRANCH = 3, 1
_MKL_BRANCHES = {1: "OFF", 2: "AUTO", 3: "COMPATIBLE", 4: "SSE2", 6: "SSSE3", 7: "SSE4_1", 8: "SSE4_2",
                 9: "AVX", 10: "AVX2", 12: "AVX512", 14: "AVX512_E1"}

#: The fields of :func:`describe` that must agree for a training to be promised identical bits.
DECIDES_BITS = ("machine", "numpy_simd", "openblas", "aten_capability", "mkl_branch", "versions")


def _mkl():
    """MKL's CBWR entry points inside torch's CPU library, or None where torch has no MKL."""
    import torch

    lib_dir = Path(torch.__file__).parent / "lib"
    for name in ("libtorch_cpu.so", "libtorch_cpu.dylib", "torch_cpu.dll"):
        if (lib_dir / name).exists():
            try:
                lib = ctypes.CDLL(str(lib_dir / name))
                get, set_ = lib.mkl_serv_cbwr_get, lib.mkl_serv_cbwr_set
            except (OSError, AttributeError):
                return None
            get.restype = set_.restype = ctypes.c_int
            get.argtypes = set_.argtypes = [ctypes.c_int]
            return get, set_
    return None


def mkl_branch() -> str | None:
    """MKL's current CBWR branch (``"COMPATIBLE"`` once pinned); None where torch has no MKL."""
    fns = _mkl()
    if fns is None:
        return None
    code = fns[0](_MKL_BRANCH)
    return _MKL_BRANCHES.get(code, str(code))


def pin() -> str | None:
    """Fix MKL's branch to ``COMPATIBLE`` (also for child processes, through ``MKL_CBWR``).

    Returns the branch in force afterwards. MKL accepts the change only before its first call in
    the process; where something used MKL earlier, the branch stays as it was, :func:`describe`
    records it and :func:`bit_promise` then promises round-off agreement only.
    """
    os.environ["MKL_CBWR"] = "COMPATIBLE"
    fns = _mkl()
    if fns is None:
        return None
    if fns[0](_MKL_BRANCH) != _MKL_COMPATIBLE:
        fns[1](_MKL_COMPATIBLE)
    return mkl_branch()


def one_thread() -> None:
    """Pin torch and NumPy's BLAS to one thread for the rest of the process: the thread counts every
    training and evaluation of the book runs with (for scripts that time or scan them)."""
    import torch
    from threadpoolctl import threadpool_limits

    torch.set_num_threads(1)
    threadpool_limits(1, user_api="blas")


def _cpuinfo() -> dict:
    """The first processor's fields in ``/proc/cpuinfo`` (empty where there is none)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return {}
    pairs = (line.split(":", 1) for line in text.split("\n\n")[0].splitlines() if ":" in line)
    return {k.strip(): v.strip() for k, v in pairs}


#: The ISA flags recorded with a platform (for the reader; :data:`DECIDES_BITS` has what decides).
_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512vl")


def _openblas() -> list[str]:
    from threadpoolctl import threadpool_info

    return sorted(f"{i.get('internal_api')} {i.get('version')} ({i.get('architecture')})"
                  for i in threadpool_info() if i.get("user_api") == "blas" and "numpy" in i.get("filepath", ""))


def describe() -> dict:
    """The platform a computation runs on: what decides its bits (:data:`DECIDES_BITS`) and the CPU.

    ``numpy_simd`` lists NumPy's dispatch targets in use, ``openblas`` NumPy's BLAS with the
    kernel it chose, ``cpu`` and ``cpu_flags`` the processor (for the record: two CPUs with the same
    dispatch, kernel and branch compute the same bits).
    """
    import numba
    import numpy as np
    import scipy
    import torch
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    cpu = _cpuinfo()
    return {
        "machine": _platform.machine(),
        "cpu": cpu.get("model name") or _platform.processor() or "unknown",
        "cpu_flags": [f for f in _FLAGS if f in cpu.get("flags", "").split()],
        "numpy_simd": [f for f in __cpu_dispatch__ if __cpu_features__.get(f)],
        "openblas": _openblas(),
        "openblas_coretype_env": os.environ.get("OPENBLAS_CORETYPE"),
        "aten_capability": torch.backends.cpu.get_cpu_capability(),
        "mkl_branch": mkl_branch(),
        "versions": {"python": _platform.python_version(), "torch": torch.__version__, "numpy": np.__version__,
                     "scipy": scipy.__version__, "numba": numba.__version__},
        "os": sys.platform,
    }


#: What :func:`bit_promise` appends to an ``openblas`` difference where this environment's
#: ``OPENBLAS_CORETYPE`` chose the kernel (:func:`forced_kernel` finds it in a line).
FORCED_KERNEL = "(OPENBLAS_CORETYPE={} is set here and chose that kernel)"


def forced_kernel(line: str) -> bool:
    """Whether a line quotes a difference that ``OPENBLAS_CORETYPE`` made (:data:`FORCED_KERNEL`)."""
    head, tail = FORCED_KERNEL.split("{}")
    return head in line and tail in line


def _differing(there: dict, here: dict) -> list[str]:
    """The fields of :data:`DECIDES_BITS` on which two platform records differ."""
    return [k for k in DECIDES_BITS if there.get(k) != here.get(k)]


def bit_promise(trained_on: dict | None, here: dict) -> tuple[bool, list[str]]:
    """Whether a computation on ``here`` is promised the bits it gave on ``trained_on``.

    Returns ``(promised, differences)``: promised when every field of :data:`DECIDES_BITS` agrees;
    ``differences`` names each field that does not (``"field: there -> here"``), and says so where
    this process's ``OPENBLAS_CORETYPE`` chose OpenBLAS's kernel rather than the CPU.
    """
    if not trained_on:
        return False, ["no platform recorded for the committed artifact"]
    diffs = [f"{k}: {trained_on.get(k)!r} -> {here.get(k)!r}" for k in _differing(trained_on, here)]
    forced = here.get("openblas_coretype_env")
    if forced and trained_on.get("openblas") != here.get("openblas") and forced != trained_on.get("openblas_coretype_env"):
        # some machines set it for old OpenBLAS builds; it, not the CPU, then chose the kernel
        i = next(i for i, d in enumerate(diffs) if d.startswith("openblas:"))
        diffs[i] += " " + FORCED_KERNEL.format(forced)
    return not diffs, diffs


def _float64_targets() -> frozenset[str] | None:
    """The SIMD targets to which one of this NumPy's ufunc loops on float64, integer or boolean
    types can dispatch (``numpy.lib.introspect.opt_func_info``): the targets that can decide the
    book's bits. None where this NumPy cannot say (before 2.0)."""
    try:
        from numpy.lib.introspect import opt_func_info
    except ImportError:
        return None
    narrow = set("eEfF")  # float16 and float32 (real and complex) loops
    return frozenset(t.removeprefix("baseline(").removesuffix(")")
                     for sigs in opt_func_info().values() for sig, v in sigs.items()
                     if not narrow & set(sig) for t in v["available"].split())


def may_agree(there: dict | None, here: dict) -> bool:
    """Whether a computation on ``here`` can still give the bits it gave on ``there`` where
    :func:`bit_promise` does not promise them: every field of :data:`DECIDES_BITS` agrees but
    ``numpy_simd``, and that differs only in targets that no float64, integer or boolean loop of
    this NumPy dispatches to (``AVX512_SPR``, which NumPy 2.4 uses for float16 alone, between an
    Intel Xeon and an AMD EPYC with AVX-512). Not a promise, since NumPy's dispatch table is read,
    not measured: ``verify --reevaluate`` uses it to keep a bit comparison where one can still
    come out identical, and reports a difference as not promised."""
    if not there or set(_differing(there, here)) - {"numpy_simd"}:
        return False
    wide = _float64_targets()
    if wide is None:
        return False
    return {t for t in there.get("numpy_simd") or () if t in wide} == {t for t in here.get("numpy_simd") or () if t in wide}


def source_files() -> dict[str, str]:
    """The SHA-256 of every source file of the ``hnnbook`` package this process runs, by path
    relative to the package (``training.py``, ``models/npkernels.py``, ...)."""
    import hashlib
    from pathlib import Path

    pkg = Path(__file__).resolve().parent
    return {p.relative_to(pkg).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(pkg.rglob("*.py")) if "__pycache__" not in p.parts}


def source_digest(files: dict[str, str] | None = None) -> str:
    """One digest of :func:`source_files` (or of ``files``): which code a computation ran. Not part
    of any store key (a refactor keeps the artifacts); it proves a Dask worker runs this code."""
    import hashlib

    files = source_files() if files is None else files
    return hashlib.sha256("".join(f"{k}\0{v}\n" for k, v in sorted(files.items())).encode()).hexdigest()
