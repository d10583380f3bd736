"""Summary statistics over seeds: mean with a 95% Student-t CI, median with its IQR.

Examples:
    >>> mean_ci([0.0, 2.0])
    (1.0, 12.706)
    >>> median_iqr([1.0, 2.0, 3.0, 4.0, 5.0])
    (3.0, 2.0, 4.0)
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence

_T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262,
         10: 2.228, 15: 2.131, 20: 2.086, 30: 2.042}
"""Student-t 97.5% quantiles by degrees of freedom (the two-sided 95% CI of a mean)."""


def t975(dof: int) -> float:
    """The 97.5% Student-t quantile for ``dof`` degrees of freedom.

    The nearest tabulated value at or below ``dof`` (a slightly wider interval), 1.96 above 30,
    NaN below 1.

    Examples:
        >>> t975(4), t975(12), t975(100)
        (2.776, 2.228, 1.96)
    """
    if dof < 1:
        return float("nan")
    if dof > 30:
        return 1.96
    return _T975[max(k for k in _T975 if k <= dof)]


def mean_ci(values: Sequence[float]) -> tuple[float, float]:
    """Mean and the half-width of its 95% CI (Student t); NaN half-width for one value, NaNs for none.

    Examples:
        >>> mean_ci([1.0, 1.0, 1.0])
        (1.0, 0.0)
    """
    if not values:
        return float("nan"), float("nan")
    m = statistics.fmean(values)
    if len(values) < 2:
        return m, float("nan")
    return m, t975(len(values) - 1) * statistics.stdev(values) / math.sqrt(len(values))


def median_iqr(values: Sequence[float]) -> tuple[float, float, float] | None:
    """Median and the 25th and 75th percentiles (linear interpolation), or None for no values.

    Examples:
        >>> median_iqr([7.0])
        (7.0, 7.0, 7.0)
        >>> median_iqr([]) is None
        True
    """
    if not values:
        return None
    if len(values) == 1:
        return float(values[0]), float(values[0]), float(values[0])
    q1, q2, q3 = statistics.quantiles(values, n=4, method="inclusive")
    return float(q2), float(q1), float(q3)
