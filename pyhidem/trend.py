"""The finite-size trend of a study's measurements, and its extrapolation.

A size series (``pyhidem study sea-ice-size``) measures d_frac, the drop of
eta and l/L at a few widths L of the same scene. The trend fitted here is the
simplest that the data can test, a line in log10(L)::

    y(L) = a + b log10(L / 1 m)

fitted by least squares. Its extrapolation to the paper's L = 10 km carries
the standard error of the line (the residuals' scatter, n - 2 degrees of
freedom): it needs three sizes or more. Two sizes give a direction (the line
through them) but no uncertainty, and that is what the result says. A
quantity measured as a bound at any size (the drop of eta, where eta before
the transition is a lower bound) is not extrapolated: a trend of bounds is not
a trend of values. An extrapolation from 50-200 m to 10 km spans a factor of
50 or more in L: its uncertainty is that of the line, not of the choice of the
line, which the result states.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["SizeTrend", "fit_size_trend", "PAPER_L_M"]

#: the paper's domain width, m
PAPER_L_M = 10000.0


@dataclass
class SizeTrend:
    """The trend of one quantity with L (units: those of the quantity).

    ``status``: ``fitted`` (three sizes or more: slope and extrapolation with
    standard errors), ``two sizes`` (the line through them, no uncertainty),
    ``bounds`` (a bound at some size: not extrapolated), ``too few`` (fewer
    than two sizes). ``toward_paper``: whether the value at the largest size
    lies nearer the paper's than the value at the smallest (None without a
    paper value)."""

    quantity: str
    status: str
    reason: str
    L_m: list
    values: list
    slope_per_decade: float = float("nan")
    slope_err: float = float("nan")
    at_paper_L: float = float("nan")
    at_paper_L_err: float = float("nan")
    paper: float | None = None
    toward_paper: bool | None = None
    dof: int = 0

    def to_dict(self) -> dict:
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in asdict(self).items()}


def _toward(values: np.ndarray, paper: float | None) -> bool | None:
    if paper is None or len(values) < 2:
        return None
    return bool(abs(values[-1] - paper) < abs(values[0] - paper))


def fit_size_trend(
    quantity: str,
    L_m,
    values,
    bounds=None,
    paper: float | None = None,
    limits: tuple[float, float] | None = None,
) -> SizeTrend:
    """The trend of ``values`` with ``L_m`` (m), a line in log10(L).

    Parameters
    ----------
    quantity : str
        What the values are, for the result's text.
    L_m, values : array_like
        Widths (m, > 0) and the quantity measured at each; non-finite values
        are left out.
    bounds : array_like of bool, optional
        True where the value is a bound, not a value: no extrapolation then.
    paper : float, optional
        The paper's value, for ``toward_paper``.
    limits : (lo, hi), optional
        The range the quantity can take (d_frac: 0 to 1); an extrapolation
        outside it is reported as such (the line cannot hold that far).

    Returns
    -------
    SizeTrend
    """
    L = np.asarray(L_m, dtype=float)
    y = np.asarray(values, dtype=float)
    b = np.zeros(len(L), bool) if bounds is None else np.asarray(bounds, bool)
    if not (len(L) == len(y) == len(b)):
        raise ValueError("fit_size_trend: L_m, values and bounds must have the same length")
    if np.any(~np.isfinite(L)) or np.any(L <= 0):
        raise ValueError(f"fit_size_trend: every L must be a finite width > 0 m, got {L.tolist()}")
    keep = np.isfinite(y)
    L, y, b = L[keep], y[keep], b[keep]
    order = np.argsort(L)
    L, y, b = L[order], y[order], b[order]
    if len(np.unique(L)) < len(L):
        raise ValueError(f"fit_size_trend: each L once, got {L.tolist()}")
    out = SizeTrend(quantity, "too few", "", L.tolist(), y.tolist(), paper=paper, toward_paper=_toward(y, paper))
    if len(L) < 2:
        out.reason = f"{len(L)} size(s) with a value: no trend (needs two sizes or more)"
        return out
    x = np.log10(L)
    X = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    out.slope_per_decade = float(coef[1])
    xp = math.log10(PAPER_L_M)
    out.at_paper_L = float(coef[0] + coef[1] * xp)
    if b.any():
        out.status = "bounds"
        out.reason = (
            f"a bound at L = {', '.join(f'{v:g}' for v in L[b])} m: the line through bounds is not a trend of "
            "values, so it is not extrapolated"
        )
        out.at_paper_L = out.slope_per_decade = float("nan")
        return out
    if len(L) == 2:
        out.status = "two sizes"
        out.reason = (
            "the line through two sizes: a direction, no uncertainty (three sizes or more give one); "
            f"at {PAPER_L_M:g} m it would read {out.at_paper_L:.3g}"
        )
        return out
    out.dof = len(L) - 2
    resid = y - X @ coef
    s2 = float(resid @ resid) / out.dof
    cov = s2 * np.linalg.inv(X.T @ X)
    out.slope_err = float(math.sqrt(cov[1, 1]))
    g = np.array([1.0, xp])
    out.at_paper_L_err = float(math.sqrt(g @ cov @ g))
    out.status = "fitted"
    out.reason = (
        f"least squares in log10(L) over {len(L)} sizes ({out.dof} degree(s) of freedom), standard errors; "
        f"an extrapolation by {PAPER_L_M / L[-1]:.0f}x in L beyond the largest size"
    )
    if limits is not None and not (limits[0] <= out.at_paper_L <= limits[1]):
        out.reason += f"; it leaves the quantity's range [{limits[0]:g}, {limits[1]:g}]: the line cannot hold that far"
    return out
