"""The median and a percentile of a small array of integers, the doubles numpy gives, without numpy's overhead.

``np.median`` and ``np.percentile`` (default ``method="linear"``) cost 17 and 58 us on a bench
rollout's 210 step times, most of it argument handling; these sort once and do numpy's own
arithmetic on Python floats (IEEE doubles alike), so they return the same double bit for bit
(tests/test_order_stats.py checks them against numpy on many arrays; docs/decisions.md#rollout-overhead).
"""

from __future__ import annotations

import math

__all__ = ["median_of_ints", "percentile_of_ints"]


def median_of_ints(values) -> float:
    """``float(np.median(values))`` of a non-empty 1-D integer array (or sequence of ints).

    numpy takes the mean of the middle element, or of the two middle ones: their float64 sum over 2."""
    s = sorted(values.tolist() if hasattr(values, "tolist") else values)
    n = len(s)
    h = n // 2
    if n % 2:
        return float(s[h])
    return (float(s[h - 1]) + float(s[h])) / 2


def percentile_of_ints(values, q: float) -> float:
    """``float(np.percentile(values, q))`` (``method="linear"``) of a non-empty 1-D integer array, 0 <= q <= 100,
    whose neighbouring values' differences fit in int64.

    numpy's arithmetic: virtual index v = (n - 1) * (q / 100), neighbours a = s[floor v], b = s[floor v + 1]
    (both s[-1] when v >= n - 1), t = v - floor v, and the difference b - a as an integer; then
    a + (b - a) t, or b - (b - a)(1 - t) when t >= 0.5."""
    s = sorted(values.tolist() if hasattr(values, "tolist") else values)
    n = len(s)
    v = (n - 1) * (q / 100)
    if v >= n - 1:  # numpy's previous index is then -1: t = v + 1 >= 0.5 and b - a = 0
        i = -1
        a = b = s[-1]
    else:
        i = math.floor(v)
        a, b = s[i], s[i + 1]
    t = v - i
    d = float(b - a)
    if t >= 0.5:
        return float(b) - d * (1 - t)
    return float(a) + d * t
