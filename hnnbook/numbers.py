"""Numbers as the book writes them: significant digits, powers of ten, a value with its spread.

Contract: pure string formatting, nothing computed. :func:`pm` sets the digits of our values by
their uncertainty (the Particle Data Group's rule, through the ``uncertainties`` library);
:func:`reported` writes a paper's value with the paper's own digits.
"""

from __future__ import annotations

import math

_SUP = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def _exp(x: float) -> int:
    return int(math.floor(math.log10(abs(x)))) if x != 0 and math.isfinite(x) else 0


def paper_e(x: float, digits: int = 3) -> str:
    """``5.61 × 10⁻⁴``: a paper value in a claim's statement, ``digits`` significant digits, in
    the book's one number format (:func:`sci`; the paper typesets ``$5.61 \\times 10^{-4}$``)."""
    return sci(x, digits)


def paper_pm(mean: float, std: float, digits: int = 3) -> str:
    """``(2.16 ± 0.90) × 10⁻⁴``: a paper mean ± std in a claim's statement, both on the mean's
    exponent, as the paper typesets it (:func:`reported`)."""
    return reported(mean, std, digits)


def sci(x: float, digits: int = 3) -> str:
    """``2.75 × 10⁻⁴`` with ``digits`` significant digits."""
    if not math.isfinite(x):
        return str(x)
    e = _exp(x)
    if -2 <= e <= 3:
        return f"{x:.{max(digits - 1 - e, 0)}f}"
    return f"{x / 10 ** e:.{digits - 1}f} × 10{str(e).translate(_SUP)}"


def reported(mean: float, std: float, digits: int = 3) -> str:
    """``(2.75 ± 1.20) × 10⁻⁴``: a value as the paper prints it, ``digits`` significant digits on
    the mean's exponent (the paper's digits are its own, whatever its spread)."""
    if not (math.isfinite(mean) and math.isfinite(std)):
        return f"{mean} ± {std}"
    e = _exp(mean)
    if -2 <= e <= 3:
        d = max(digits - 1 - e, 0)
        return f"{mean:.{d}f} ± {std:.{d}f}"
    s = 10.0 ** e
    return f"({mean / s:.{digits - 1}f} ± {std / s:.{digits - 1}f}) × 10{str(e).translate(_SUP)}"


def pm(mean: float, std: float) -> str:
    """``(4.7 ± 0.7) × 10⁻⁴``: our mean ± std with the digits set by the uncertainty.

    The std keeps one or two significant digits by the Particle Data Group's rule (two where its
    leading digits are 100–354, else one) and the mean is rounded to the same decimal place,
    by the ``uncertainties`` library. A std of zero (one seed) or one below 10⁻⁶ of the mean
    (a deterministic quantity) leaves the mean at 4 significant digits.
    """
    if not (math.isfinite(mean) and math.isfinite(std)):
        return f"{mean} ± {std}"
    std = abs(std)
    if std == 0 or (mean != 0 and std < 1e-6 * abs(mean)):
        return sci(mean, 4) + (f" ± {sci(std, 1)}" if std else "")
    from uncertainties import ufloat

    e = _exp(mean if abs(mean) >= std else std)
    text = format(ufloat(mean, std), "P" if -2 <= e <= 3 else "eP")
    return text.replace("±", " ± ").replace("×10", " × 10")


def times(x: float) -> str:
    """A ratio: ``15.8×``."""
    return f"{x:.3g}×" if math.isfinite(x) else str(x)
