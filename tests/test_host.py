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
