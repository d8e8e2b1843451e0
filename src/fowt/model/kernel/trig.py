"""sin and cos together, in arithmetic only: no library call, so the lane loops that use them vectorize.

x = n π/2 + r with n = round(2x/π) and |r| ≤ π/4. π/2 is split into three parts, the first two of
33 bits, so that n·P1 and n·P2 are exact for |n| < 2²⁰ (|x| < 1.6·10⁶ rad) and r keeps full
precision; sin r and cos r are their Taylor series to r¹⁷ and r¹⁸ (truncation below 10⁻¹⁹ on
|r| ≤ π/4); the quadrant n mod 4 then swaps and negates them. The result is within about one unit
in the last place of :func:`math.sin` and :func:`math.cos` (tested).
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext

from fowt.model.kernel.jit import inline

_PI_DIGITS = "3.14159265358979323846264338327950288419716939937510582097494459230781640628620899863"


def _leading_bits(value: Decimal, bits: int) -> float:
    """``value`` rounded to ``bits`` significant bits (exactly representable as a float)."""
    _, exponent = math.frexp(float(value))
    scale = Decimal(2) ** (bits - exponent)
    return float(int((value * scale).to_integral_value()) / (2 ** (bits - exponent)))


def _half_pi_parts() -> tuple[float, float, float]:
    with localcontext() as context:
        context.prec = 80
        half_pi = Decimal(_PI_DIGITS) / 2
        first = _leading_bits(half_pi, 33)
        second = _leading_bits(half_pi - Decimal(first), 33)
        third = float(half_pi - Decimal(first) - Decimal(second))
    return first, second, third


_P1, _P2, _P3 = _half_pi_parts()
_TWO_OVER_PI = 2.0 / math.pi
# (−1)^k/(2k+1)! for k = 1 … 8 and (−1)^k/(2k)! for k = 2 … 9
_S1, _S2, _S3, _S4, _S5, _S6, _S7, _S8 = ((-1) ** k / math.factorial(2 * k + 1) for k in range(1, 9))
_C2, _C3, _C4, _C5, _C6, _C7, _C8, _C9 = ((-1) ** k / math.factorial(2 * k) for k in range(2, 10))


@inline
def sin_cos(x: float) -> tuple[float, float]:
    """(sin x, cos x) for |x| < 1.6·10⁶ rad, without a library call (module docstring)."""
    n = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - n * _P1) - n * _P2) - n * _P3
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * (_S6 + z * (_S7 + z * _S8)))))))
    c = 1.0 - 0.5 * z + z * z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * (_C6 + z * (_C7 + z * (_C8 + z * _C9)))))))
    quadrant = int(n) & 3
    odd = (quadrant & 1) != 0
    sine = c if odd else s
    cosine = -s if odd else c
    sign = 1.0 - float(quadrant & 2)
    return sign * sine, sign * cosine
