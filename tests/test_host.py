"""hnnbook.host: MKL's branch is pinned on import, the platform is described, promises compare it."""

import os
import subprocess
import sys

from hnnbook import host


def test_mkl_branch_is_pinned_to_compatible_on_import():
    """Importing hnnbook fixes MKL's CBWR branch (where torch carries MKL) and exports MKL_CBWR."""
    import os

    if host._mkl() is None:  # a torch without MKL (not x86-64): nothing to pin, and the record says so
        assert host.describe()["mkl_branch"] is None
        return
    assert host.mkl_branch() == "COMPATIBLE" and os.environ["MKL_CBWR"] == "COMPATIBLE"


def test_pin_overrides_a_users_branch_and_cannot_after_mkl_ran():
    """A user's MKL_CBWR is overridden; once MKL has run in a process the branch is left as it was
    and the platform record shows it (so the bit promise is withdrawn, not broken silently)."""
    code = ("import os, torch; torch.sin(torch.ones(8, dtype=torch.float64)); "
            "import hnnbook; print(hnnbook.host.describe()['mkl_branch'])")
    env = {k: v for k, v in os.environ.items() if k != "MKL_CBWR"}  # as in a fresh shell
    late = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          env=env).stdout.split()[-1]
    code = "import hnnbook; print(hnnbook.host.describe()['mkl_branch'])"
    early = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                           env=dict(env, MKL_CBWR="AVX2")).stdout.split()[-1]
    if host._mkl() is None:
        return
    assert early == "COMPATIBLE"
    assert late != "COMPATIBLE"


def test_describe_records_every_field_that_decides_bits():
    d = host.describe()
    for k in host.DECIDES_BITS + ("cpu", "cpu_flags"):
        assert k in d, k
    assert set(d["versions"]) == {"python", "torch", "numpy", "scipy", "numba"}


def test_bit_promise_names_each_differing_field():
    d = host.describe()
    assert host.bit_promise(d, dict(d)) == (True, [])
    other = dict(d, openblas=["openblas 0.3.31 (Haswell)"], cpu="another CPU")
    promised, why = host.bit_promise(d, other)
    assert not promised and len(why) == 1 and why[0].startswith("openblas:")  # the CPU name alone decides nothing
    assert host.bit_promise(None, d) == (False, ["no platform recorded for the committed artifact"])


def test_bit_promise_says_when_openblas_coretype_chose_the_kernel():
    """A machine that sets OPENBLAS_CORETYPE (some do, for old OpenBLAS builds) runs the kernel it
    names: the difference says so, since unsetting it is what would restore the promise."""
    d = dict(host.describe(), openblas=["openblas 0.3.31 (SkylakeX)"], openblas_coretype_env=None)
    forced = dict(d, openblas=["openblas 0.3.31 (Haswell)"], openblas_coretype_env="Haswell")
    promised, (why,) = host.bit_promise(d, forced)
    assert not promised and why.startswith("openblas:") and why.endswith("(OPENBLAS_CORETYPE=Haswell is set here and chose that kernel)")
    assert host.bit_promise(forced, dict(forced)) == (True, [])  # the same setting on both sides decides nothing
    assert host.bit_promise(d, dict(d, openblas=forced["openblas"]))[1][0].endswith("(Haswell)']")  # unset: no hint


def test_platforms_may_agree_where_they_differ_only_in_simd_no_float64_loop_uses():
    """``may_agree`` reads NumPy's dispatch table (compiled targets, the same on every CPU for one
    build): an Intel Xeon's ``AVX512_SPR`` (float16 loops alone) leaves an AMD EPYC's float64 bits
    free to agree, while ``X86_V4`` (the AVX-512 ``tanh`` and ``exp``) or any other field does not."""
    import pytest
    from numpy.lib.introspect import opt_func_info

    tanh = opt_func_info(func_name="tanh")["tanh"]["dd"]["available"].split()
    if "X86_V4" not in tanh:  # a NumPy built without AVX-512 loops: nothing to tell apart
        pytest.skip(f"this NumPy's float64 tanh has no AVX-512 loop ({tanh})")
    zen5 = dict(host.describe(), numpy_simd=["X86_V3", "X86_V4", "AVX512_ICL"], openblas=["openblas 0.3.31 (SkylakeX)"])
    xeon = dict(zen5, numpy_simd=["X86_V3", "X86_V4", "AVX512_ICL", "AVX512_SPR"], cpu="Intel(R) Xeon(R) Processor")
    assert not host.bit_promise(xeon, zen5)[0]
    assert host.may_agree(xeon, zen5) and host.may_agree(zen5, xeon) and host.may_agree(zen5, dict(zen5))
    assert "AVX512_SPR" not in host._float64_targets() and "X86_V4" in host._float64_targets()
    avx2 = dict(zen5, numpy_simd=["X86_V3"])
    assert not host.may_agree(xeon, avx2) and not host.may_agree(avx2, zen5)
    assert not host.may_agree(xeon, dict(zen5, openblas=["openblas 0.3.31 (Haswell)"]))
    assert not host.may_agree(xeon, dict(zen5, aten_capability="AVX2"))
    assert not host.may_agree(None, zen5)
