"""The compiled ``tanh`` of :mod:`hnnbook.models.nptanh`: its bits are the specified IEEE sequence
(so the same on every CPU), and its values those of ``exp`` and ``tanh``."""

from __future__ import annotations

import math
import struct
from fractions import Fraction

import numpy as np
import pytest

from hnnbook.models import nptanh


def _fma(a: float, b: float, c: float) -> float:
    """``a · b + c`` rounded once (exact rational arithmetic; ``float(Fraction)`` rounds to nearest even)."""
    return float(Fraction(a) * Fraction(b) + Fraction(c))


def _bits(x: float) -> int:
    return struct.unpack("<q", struct.pack("<d", x))[0]


def _from_bits(i: int) -> float:
    return struct.unpack("<d", struct.pack("<q", i))[0]


def _exp_replay(y: float) -> float:
    """The module docstring's sequence, operation by operation, in Python."""
    t = _fma(y, nptanh._LOG2E, nptanh._SHIFT)
    kf = t - nptanh._SHIFT
    r = _fma(-kf, nptanh._LN2_HI, y)
    r = _fma(-kf, nptanh._LN2_LO, r)
    p = nptanh._C[0]
    for c in nptanh._C[1:]:
        p = _fma(p, r, c)
    return p * _from_bits((_bits(t) - nptanh._SHIFT_BITS + 1023) << 52)


def _tanh_replay(z: float) -> float:
    y = min(max(2.0 * z, -nptanh.CLAMP), nptanh.CLAMP)
    return 1.0 - 2.0 / (_exp_replay(y) + 1.0)


def _inputs(n: int, scale: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.concatenate([rng.standard_normal(n) * scale, rng.uniform(-scale, scale, n)])


def test_shift_constant_is_its_bits():
    assert _bits(nptanh._SHIFT) == nptanh._SHIFT_BITS
    assert nptanh._SHIFT == 1.5 * 2.0**52


def test_exp_bits_are_the_specified_sequence():
    y = np.concatenate([_inputs(600, 20.0, 0), [0.0, -0.0, 1e-300, -1e-300, 0.5 * math.log(2), -0.5 * math.log(2),
                                                 40.0, -40.0, 700.0, -700.0]])
    out = np.empty_like(y)
    nptanh.exp_1d(y, out)
    replay = np.array([_exp_replay(float(v)) for v in y])
    assert out.tobytes() == replay.tobytes()


def test_tanh_bits_are_the_specified_sequence_in_every_pass():
    z = _inputs(300, 6.0, 1).reshape(20, 30)
    b = np.random.default_rng(2).standard_normal(30)
    replay = np.array([[_tanh_replay(float(v)) for v in row] for row in z])
    a = z.copy()
    nptanh.tanh_(a)
    assert a.tobytes() == replay.tobytes()
    a = z.copy()
    nptanh.add_row_tanh(a, b)
    assert a.tobytes() == np.array([[_tanh_replay(float(v)) for v in row] for row in z + b]).tobytes()
    out = np.empty_like(z)
    nptanh.tanh_into(z, out)
    assert out.tobytes() == replay.tobytes()


def test_exp_within_one_ulp_of_libm():
    y = np.concatenate([np.linspace(-40.0, 40.0, 400_001), _inputs(50_000, 300.0, 3)])
    y = y[np.abs(y) <= 700.0]
    out = np.empty_like(y)
    nptanh.exp_1d(y, out)
    ref = np.array([math.exp(v) for v in y[::7]])
    assert np.max(np.abs(out[::7] - ref) / np.spacing(ref)) <= 1.0


@pytest.mark.parametrize("scale", [1e-6, 0.3, 3.0, 30.0])
def test_tanh_values(scale):
    z = _inputs(100_000, scale, 4).reshape(-1, 100)
    a = z.copy()
    nptanh.tanh_(a)
    assert np.max(np.abs(a - np.tanh(z))) <= 4.5e-16
    assert np.all(np.abs(a) <= 1.0)


def test_tanh_edges():
    z = np.array([[0.0, 20.0, -20.0, 1e3, -1e3, np.inf, -np.inf, np.nan, 1e-20, -1e-20]])
    nptanh.tanh_(z)
    assert z[0, :7].tolist() == [0.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0]
    assert np.isnan(z[0, 7])
    assert abs(z[0, 8]) <= 2.3e-16 and abs(z[0, 9]) <= 2.3e-16


def test_tanh_matches_the_exp_way_to_roundoff():
    """The third way agrees with the kernels' second (NumPy's ``exp``) within the formula's error."""
    from hnnbook.models import npkernels
    z = _inputs(20_000, 4.0, 5).reshape(-1, 40)
    b = np.zeros(40)
    e = z.copy()
    npkernels._add_row_double(e, b)
    np.exp(e, out=e)
    npkernels._tanh_from_exp(e)
    a = z.copy()
    nptanh.add_row_tanh(a, b)
    assert np.max(np.abs(a - e)) <= 4.5e-16
