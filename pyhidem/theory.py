"""Theory of the fragmentation transition and its fit to a run's G(d), eta(d).

Everything is in SI units: stiffness G (Pa), viscosity eta (Pa s), relaxation
time eta/G (s); damage d is dimensionless with **1 = intact, 0 = fully
fragmented** (fraction of unbroken beams).

The model (SPEC section 2, paper eqs. 1-3)
------------------------------------------
A block of size L holds diffuse damage ``d_d`` everywhere except a band of
width l with damage ``d_b``. Series coupling across the band gives, for a
modulus S (E, G or K) and the same way for the viscosity eta,

.. math::

    S = \\frac{S_b}{l/L + (S_b/S_d)(1 - l/L)}                         (1, 2)

    d = d_d (1 - l/L) + d_b\\, l/L                                     (3)

with the mean field ``S_d = S0 d_d``, ``S_b = S0 d_b`` (``eta0`` for eta).
Eq. (1) is the harmonic mean ``1/S = (l/L)/S_b + (1 - l/L)/S_d``; it is
evaluated here as ``S_b S_d / [(l/L) S_d + (1 - l/L) S_b]``, which needs no
division by a vanishing ``S_b`` (:func:`effective_modulus`,
:func:`series_coupling`, :func:`mean_damage`).

The sequence (:func:`sequence_curve`): ``d_d = d`` falls (``S = S0 d``) until
the instability at ``d_d = d_frac``; a band of relative width ``l/L`` forms,
``d_d`` stays at ``d_frac`` and ``d_b`` collapses from ``d_frac`` towards
``d_b_min``; by eq. (3) ``d`` only moves from ``d_frac`` to
``d_end = d_frac (1 - l/L) + d_b_min l/L``, so for small ``l/L`` the drop of S is
almost vertical. After the band has collapsed, grinding lowers S further: the
ansatz ``S ∝ exp(c d)`` with ``c > 0`` (:func:`exponential_law`).

Near the transition the critical law ``eta = A (d_frac - d)^(-gamma)`` is
expected (:func:`critical_power_law`). **Reading:** ``(d_frac - d)`` raised to a
real power needs ``d < d_frac``, so the law describes the *fragmented* side: as
d falls below ``d_frac`` eta falls from (formally) infinity as a power of the
distance ``d_frac - d`` (gamma > 0; the paper reports gamma ≈ 3). It is not a
statement about the intact side, where ``eta = eta0 d``.

The Maxwell elasto-brittle model (Dansereau et al. 2016) takes ``E = E0 d``,
``eta = eta0 d^alpha`` (1 < alpha < 7); :func:`fit_maxwell` finds the alpha that
matches a measured eta(d), :func:`alpha_from_sequence` the alpha implied by a
sequence curve of given ``l/L``.

Fits (:func:`fit_sequence`, :func:`fit_critical`, :func:`fit_decay`,
:func:`fit_intact`, :func:`fit_maxwell`, all bundled by :func:`fit_run`) work on
``ln S`` because eta spans orders of magnitude; uncertainties ``sigma`` of S
enter as ``sigma / S`` in log space. Without ``sigma`` the covariance is scaled
by the residual variance (``curve_fit(absolute_sigma=False)``). Results are
small frozen dataclasses of :class:`Estimate` (value, stderr, units) with
``to_dict()`` for JSON. :func:`pyhidem.figures.figure4` draws the study's Figure 4
(this module needs no plotting library).
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, ClassVar, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import OptimizeWarning, curve_fit

__all__ = [
    # errors
    "TheoryError",
    "DomainError",
    "InsufficientDataError",
    "FitError",
    # eqs 1-3
    "effective_modulus",
    "series_coupling",
    "mean_damage",
    "band_damage",
    "drop_orders",
    "band_damage_for_drop",
    # sequence and laws
    "BRANCH_INTACT",
    "BRANCH_BAND",
    "BRANCH_POST",
    "sequence_end",
    "sequence_state",
    "sequence_curve",
    "critical_power_law",
    "exponential_law",
    "maxwell_viscosity",
    # fits
    "Estimate",
    "SequenceFit",
    "CriticalFit",
    "DecayFit",
    "IntactFit",
    "MaxwellFit",
    "RunFit",
    "fit_sequence",
    "fit_critical",
    "fit_decay",
    "fit_intact",
    "fit_maxwell",
    "alpha_from_sequence",
    "fit_run",
]

FloatArray = NDArray[np.float64]

UNITS_G = "Pa"
UNITS_ETA = "Pa s"
UNITS_TIME = "s"
UNITS_NONE = "1"

BRANCH_INTACT = 0  #: d >= d_frac: no band, S = S0 d
BRANCH_BAND = 1  #: d_end <= d < d_frac: band collapsing, d_d = d_frac
BRANCH_POST = 2  #: d < d_end: after the band has collapsed


# --------------------------------------------------------------------------- errors
class TheoryError(Exception):
    """Base class of the errors raised by :mod:`pyhidem.theory`."""


class DomainError(TheoryError, ValueError):
    """An argument lies outside its domain (damage or l/L outside [0, 1], a
    negative modulus, NaN where a number is needed)."""


class InsufficientDataError(TheoryError, ValueError):
    """Too few usable points for a fit (after windowing and dropping
    non-finite or non-positive values)."""


class FitError(TheoryError, RuntimeError):
    """The least-squares fit did not converge."""


# --------------------------------------------------------------------------- helpers
def _as_float(name: str, x: ArrayLike) -> FloatArray:
    a = np.asarray(x, dtype=float)
    if np.isnan(a).any():
        raise DomainError(f"{name} contains NaN")
    return a


def _check_unit_interval(name: str, a: FloatArray) -> None:
    if a.size and (np.min(a) < 0.0 or np.max(a) > 1.0):
        raise DomainError(f"{name} must lie in [0, 1]; got values in [{np.min(a):.6g}, {np.max(a):.6g}]")


def _check_nonneg(name: str, a: FloatArray) -> None:
    if a.size and np.min(a) < 0.0:
        raise DomainError(f"{name} must be >= 0; got min {np.min(a):.6g}")


def _scalar_out(a: FloatArray) -> FloatArray | float:
    return float(a) if a.ndim == 0 else a


# --------------------------------------------------------------------------- eqs 1-3
def effective_modulus(S_d: ArrayLike, S_b: ArrayLike, l_over_L: ArrayLike) -> FloatArray | float:
    """Eq. (1)/(2): series coupling of the diffuse region and the band.

    ``S = S_b / [l/L + (S_b/S_d)(1 - l/L)] = S_b S_d / [(l/L) S_d + (1 - l/L) S_b]``.

    Parameters
    ----------
    S_d, S_b : array_like
        Modulus (Pa) or viscosity (Pa s) of the diffuse region and of the band,
        >= 0; broadcast together with ``l_over_L``.
    l_over_L : array_like
        Relative band width l/L in [0, 1].

    Returns
    -------
    ndarray or float
        The effective S, same units as ``S_d``. Limits, evaluated without
        division warnings: ``l/L = 0`` gives ``S_d``; ``l/L = 1`` gives ``S_b``;
        ``S_b = 0`` with ``l/L > 0`` gives 0 (a fully broken band carries
        nothing); ``S_d = 0`` with ``l/L < 1`` gives 0.

    Raises
    ------
    DomainError
        Negative or NaN moduli, ``l/L`` outside [0, 1].
    """
    Sd = _as_float("S_d", S_d)
    Sb = _as_float("S_b", S_b)
    x = _as_float("l_over_L", l_over_L)
    _check_nonneg("S_d", Sd)
    _check_nonneg("S_b", Sb)
    _check_unit_interval("l_over_L", x)
    Sd, Sb, x = np.broadcast_arrays(Sd, Sb, x)
    num = Sb * Sd
    den = x * Sd + (1.0 - x) * Sb
    out = np.zeros(num.shape)
    ok = den > 0.0
    np.divide(num, den, out=out, where=ok)
    # den = 0 only when (x = 0 and S_b = 0), (x = 1 and S_d = 0) or both zero
    out = np.where(x == 0.0, Sd, out)
    out = np.where(x == 1.0, Sb, out)
    return _scalar_out(out)


def series_coupling(d_d: ArrayLike, d_b: ArrayLike, l_over_L: ArrayLike, S0: ArrayLike = 1.0) -> FloatArray | float:
    """Eq. (1)/(2) with the mean field ``S_d = S0 d_d``, ``S_b = S0 d_b``.

    Parameters
    ----------
    d_d, d_b : array_like
        Diffuse and band damage in [0, 1] (1 = intact).
    l_over_L : array_like
        Relative band width in [0, 1].
    S0 : array_like
        Intact modulus G0 (Pa) or viscosity eta0 (Pa s), >= 0.

    Returns
    -------
    ndarray or float
        ``S0 / [(l/L)/d_b + (1 - l/L)/d_d]`` with the limits of
        :func:`effective_modulus` (``d_b = d_d`` gives ``S0 d_d``).

    Notes
    -----
    A spanning tensile crack is ``l/L → 0+`` with ``d_b = 0``: S = 0 for any
    ``l/L > 0``. At exactly ``l/L = 0`` there is no band and ``S = S_d``.
    """
    dd = _as_float("d_d", d_d)
    db = _as_float("d_b", d_b)
    s0 = _as_float("S0", S0)
    _check_unit_interval("d_d", dd)
    _check_unit_interval("d_b", db)
    _check_nonneg("S0", s0)
    return effective_modulus(s0 * dd, s0 * db, l_over_L)


def mean_damage(d_d: ArrayLike, d_b: ArrayLike, l_over_L: ArrayLike) -> FloatArray | float:
    """Eq. (3): ``d = d_d (1 - l/L) + d_b l/L``.

    Parameters
    ----------
    d_d, d_b : array_like
        Diffuse and band damage in [0, 1].
    l_over_L : array_like
        Relative band width in [0, 1].

    Returns
    -------
    ndarray or float
        The block's damage, in [min(d_d, d_b), max(d_d, d_b)].
    """
    dd = _as_float("d_d", d_d)
    db = _as_float("d_b", d_b)
    x = _as_float("l_over_L", l_over_L)
    _check_unit_interval("d_d", dd)
    _check_unit_interval("d_b", db)
    _check_unit_interval("l_over_L", x)
    return _scalar_out(np.asarray(dd * (1.0 - x) + db * x, dtype=float))


def band_damage(d: ArrayLike, d_d: ArrayLike, l_over_L: ArrayLike) -> FloatArray | float:
    """Eq. (3) solved for the band: ``d_b = (d - d_d (1 - l/L)) / (l/L)``.

    Raises
    ------
    DomainError
        ``l/L = 0`` (no band), or a result outside [0, 1] (that ``d`` cannot be
        reached with this ``d_d`` and ``l/L``).
    """
    dd = _as_float("d", d)
    ddd = _as_float("d_d", d_d)
    x = _as_float("l_over_L", l_over_L)
    _check_unit_interval("d", dd)
    _check_unit_interval("d_d", ddd)
    _check_unit_interval("l_over_L", x)
    if np.any(x == 0.0):
        raise DomainError("band_damage needs l_over_L > 0")
    db = (dd - ddd * (1.0 - x)) / x
    tol = 1e-12
    if db.size and (np.min(db) < -tol or np.max(db) > 1.0 + tol):
        raise DomainError("d is not reachable: the band damage would leave [0, 1]")
    return _scalar_out(np.clip(db, 0.0, 1.0))


def drop_orders(d_b: ArrayLike, d_frac: ArrayLike, l_over_L: ArrayLike) -> FloatArray | float:
    """Orders of magnitude (log10) that S falls by across the transition.

    The ratio of ``S0 d_frac`` (just before the band forms) to eq. (1) with
    ``d_d = d_frac`` and band damage ``d_b``:
    ``log10[(l/L) d_frac/d_b + 1 - l/L]``; independent of S0. ``d_b = 0`` with
    ``l/L > 0`` gives ``inf``.
    """
    db = _as_float("d_b", d_b)
    df = _as_float("d_frac", d_frac)
    x = _as_float("l_over_L", l_over_L)
    _check_unit_interval("d_b", db)
    _check_unit_interval("d_frac", df)
    _check_unit_interval("l_over_L", x)
    if np.any(db > df):
        raise DomainError("d_b must not exceed d_frac")
    S = np.asarray(series_coupling(df, db, x, 1.0), dtype=float)
    with np.errstate(divide="ignore"):
        out = np.where(S > 0.0, np.log10(df / np.where(S > 0.0, S, 1.0)), np.inf)
    out = np.where(df == 0.0, 0.0, out)
    return _scalar_out(np.asarray(out, dtype=float))


def band_damage_for_drop(orders: ArrayLike, d_frac: ArrayLike, l_over_L: ArrayLike) -> FloatArray | float:
    """Band damage that makes S fall by ``orders`` decades across the transition.

    Inverse of :func:`drop_orders`: ``d_b = (l/L) d_frac / (10**orders - 1 + l/L)``.

    Raises
    ------
    DomainError
        ``orders < 0``, or ``orders > 0`` with ``l/L = 0`` (no band, no drop).
    """
    o = _as_float("orders", orders)
    df = _as_float("d_frac", d_frac)
    x = _as_float("l_over_L", l_over_L)
    _check_nonneg("orders", o)
    _check_unit_interval("d_frac", df)
    _check_unit_interval("l_over_L", x)
    if np.any((x == 0.0) & (o > 0.0)):
        raise DomainError("a drop needs a band: l_over_L must be > 0")
    den = np.power(10.0, o) - 1.0 + x
    out = np.divide(x * df, den, out=np.array(df * np.ones_like(den), dtype=float), where=den > 0.0)
    return _scalar_out(np.asarray(out, dtype=float))


# --------------------------------------------------------------------------- sequence
def _check_sequence_args(d_frac: float, l_over_L: float, d_b_min: float) -> tuple[float, float, float]:
    df, x, dbm = float(d_frac), float(l_over_L), float(d_b_min)
    for name, v in (("d_frac", df), ("l_over_L", x), ("d_b_min", dbm)):
        if not (0.0 <= v <= 1.0):
            raise DomainError(f"{name} must lie in [0, 1]; got {v!r}")
    return df, x, min(dbm, df)


def sequence_end(d_frac: float, l_over_L: float, d_b_min: float = 0.0) -> float:
    """Damage at which the band collapse ends: ``d_frac (1 - l/L) + min(d_b_min, d_frac) l/L``."""
    df, x, dbm = _check_sequence_args(d_frac, l_over_L, d_b_min)
    return df * (1.0 - x) + dbm * x


def sequence_state(
    d: ArrayLike,
    d_frac: float,
    l_over_L: float,
    d_b_min: float = 0.0,
) -> tuple[FloatArray, FloatArray, NDArray[np.int_]]:
    """Diffuse and band damage along the sequence, and the branch used.

    Parameters
    ----------
    d : array_like
        Block damage in [0, 1].
    d_frac : float
        Diffuse damage at the instability, in [0, 1].
    l_over_L : float
        Relative band width in [0, 1].
    d_b_min : float
        Band damage at the end of the collapse (clipped to ``d_frac``); 0 is a
        completely broken band.

    Returns
    -------
    d_d, d_b : ndarray
        The state (eq. 3 holds: ``mean_damage(d_d, d_b, l_over_L) == d``).
    branch : ndarray of int
        :data:`BRANCH_INTACT` for ``d >= d_frac`` (``d_d = d_b = d``);
        :data:`BRANCH_BAND` for ``d_end <= d < d_frac`` (``d_d = d_frac``,
        ``d_b = d_frac - (d_frac - d)/(l/L)``);
        :data:`BRANCH_POST` for ``d < d_end`` (the band stays at ``d_b_min``
        and ``d_d = (d - d_b_min l/L)/(1 - l/L)`` falls again -- the eqs. 1-3
        continuation; below ``d = d_b_min l/L``, ``d_d = 0`` and ``d_b = d/(l/L)``;
        with ``l/L = 1`` the block is all band and ``d_b = d``).
    """
    df, x, dbm = _check_sequence_args(d_frac, l_over_L, d_b_min)
    dd = _as_float("d", d)
    _check_unit_interval("d", dd)
    d_end = df * (1.0 - x) + dbm * x
    intact = dd >= df
    band = (~intact) & (dd >= d_end)
    post = ~(intact | band)
    branch = np.where(intact, BRANCH_INTACT, np.where(band, BRANCH_BAND, BRANCH_POST))
    d_d = np.array(dd, dtype=float, copy=True)
    d_b = np.array(dd, dtype=float, copy=True)
    if x > 0.0:
        d_d = np.where(band, df, d_d)
        d_b = np.where(band, np.clip(df - (df - dd) / x, 0.0, 1.0), d_b)
        if x < 1.0:
            dd_post = np.clip((dd - dbm * x) / (1.0 - x), 0.0, 1.0)
            d_d = np.where(post, dd_post, d_d)
            # below d = d_b_min l/L the diffuse part is gone and the band breaks on
            d_b = np.where(post, np.where(dd_post > 0.0, dbm, np.clip(dd / x, 0.0, 1.0)), d_b)
    return d_d, d_b, branch.astype(int)


def sequence_curve(
    d: ArrayLike, S0: float, d_frac: float, l_over_L: float, d_b_min: float = 0.0, c: float | None = None
) -> FloatArray | float:
    """S(d) along the fragmentation sequence of SPEC section 2.

    Parameters
    ----------
    d : array_like
        Block damage in [0, 1].
    S0 : float
        Intact modulus G0 (Pa) or viscosity eta0 (Pa s).
    d_frac : float
        Damage at the instability (the transition).
    l_over_L : float
        Relative band width.
    d_b_min : float
        Band damage at the end of the collapse; the drop across the transition
        is :func:`drop_orders` ``(d_b_min, d_frac, l_over_L)`` decades.
    c : float or None
        Post-fragmentation branch (``d < d_end``, see :func:`sequence_end`).
        ``None``: the eqs. 1-3 continuation of :func:`sequence_state` (band
        held at ``d_b_min``, diffuse damage falls again: S nearly flat at about
        ``S0 d_b_min/(l/L)``; 0 if ``d_b_min = 0``). A number: the grinding
        ansatz ``S = S(d_end) exp(c (d - d_end))``, continuous at ``d_end``.

    Returns
    -------
    ndarray or float
        ``S0 d`` for ``d >= d_frac``; eq. (1) with ``d_d = d_frac`` and
        ``d_b`` from eq. (3) for ``d_end <= d < d_frac``; the post branch below.
        For small ``l/L`` the band branch is an almost vertical drop.
    """
    s0 = float(S0)
    if not s0 >= 0.0:
        raise DomainError(f"S0 must be >= 0; got {S0!r}")
    d_d, d_b, branch = sequence_state(d, d_frac, l_over_L, d_b_min)
    x = float(l_over_L)
    S = np.asarray(series_coupling(d_d, d_b, x, s0), dtype=float)
    if c is not None:
        d_end = sequence_end(d_frac, l_over_L, d_b_min)
        S_end = float(series_coupling(float(d_frac), min(float(d_b_min), float(d_frac)), x, s0))
        post = branch == BRANCH_POST
        S = np.where(post, S_end * np.exp(float(c) * (np.asarray(d, dtype=float) - d_end)), S)
    return _scalar_out(np.asarray(S, dtype=float))


def critical_power_law(d: ArrayLike, A: float, d_frac: float, gamma: float) -> FloatArray | float:
    """``A (d_frac - d)^(-gamma)`` on the fragmented side ``d < d_frac``; NaN elsewhere.

    ``A`` has the units of S (its value at ``d_frac - d = 1``).
    """
    dd = np.asarray(d, dtype=float)
    delta = float(d_frac) - dd
    out = np.full(dd.shape, np.nan)
    ok = delta > 0.0
    out[ok] = float(A) * np.power(delta[ok], -float(gamma))
    return _scalar_out(out)


def exponential_law(d: ArrayLike, A: float, c: float) -> FloatArray | float:
    """Post-fragmentation grinding ansatz ``A exp(c d)`` (c > 0: S falls as d falls)."""
    return _scalar_out(np.asarray(float(A) * np.exp(float(c) * np.asarray(d, dtype=float))))


def maxwell_viscosity(d: ArrayLike, eta0: float, alpha: float) -> FloatArray | float:
    """Maxwell elasto-brittle viscosity ``eta0 d^alpha`` (Dansereau et al. 2016)."""
    dd = _as_float("d", d)
    _check_unit_interval("d", dd)
    return _scalar_out(np.asarray(float(eta0) * np.power(dd, float(alpha))))


# --------------------------------------------------------------------------- results
def _jsonable(v: Any) -> Any:
    if isinstance(v, Estimate):
        return v.to_dict()
    if hasattr(v, "to_dict"):
        return v.to_dict()
    if isinstance(v, dict):
        return {k: _jsonable(w) for k, w in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(w) for w in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, np.integer):
        return int(v)
    return v


@dataclass(frozen=True)
class Estimate:
    """A fitted number: ``value`` ± ``stderr`` (one standard error) in ``units``.

    ``stderr`` is ``inf`` where the data do not constrain the parameter (a
    singular covariance) and 0 for a parameter held fixed.
    """

    value: float
    stderr: float
    units: str = UNITS_NONE

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", float(self.value))
        object.__setattr__(self, "stderr", float(self.stderr))

    def to_dict(self) -> dict[str, Any]:
        """``{"value", "stderr", "units"}`` with non-finite numbers as ``None``."""
        return {"value": _jsonable(self.value), "stderr": _jsonable(self.stderr), "units": self.units}

    def __float__(self) -> float:
        return float(self.value)

    def __format__(self, spec: str) -> str:
        spec = spec or ".4g"
        return f"{self.value:{spec}} ± {self.stderr:{spec}} {self.units}".rstrip()


class _Result:
    """Mixin: ``to_dict()`` / ``to_json()`` over the dataclass fields.

    ``to_dict()["kind"]`` is the class name unless the class sets
    ``_KIND``: the name written into files (rheology.json's ``"fit"``), kept
    when a class is renamed so that files stay comparable.
    """

    _KIND: ClassVar[str | None] = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"kind": self._KIND or type(self).__name__}
        for name in self.__dataclass_fields__:  # type: ignore[attr-defined]
            if name.startswith("_"):
                continue
            out[name] = _jsonable(getattr(self, name))
        return out

    def to_json(self, path: str | Path | None = None, indent: int = 2) -> str:
        """The :meth:`to_dict` as JSON text; written to ``path`` if given."""
        text = json.dumps(self.to_dict(), indent=indent, allow_nan=False)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text


@dataclass(frozen=True)
class SequenceFit(_Result):
    """Fit of the sequence model (eqs. 1/2 + 3, mean field, exponential after).

    Attributes
    ----------
    S0, d_frac, l_over_L, d_b_min, c : Estimate
        Parameters of :func:`sequence_curve` (``c`` of the exponential branch).
    d_end : Estimate
        Damage at the end of the band collapse (derived).
    drop_orders : Estimate
        Decades that S falls by across the transition (derived).
    quantity : str
        ``"eta"`` or ``"G"`` (or what the caller named it).
    n_points, n_excluded : int
        Points used; points dropped (non-finite, non-positive, out of window).
    rms_log10 : float
        RMS residual, decades.
    cov : list
        Covariance of the fitted parameters (ln S0, d_end, l/L, log10 d_b_min,
        c); ``d_frac`` and ``drop_orders`` are derived from them (delta method).
    stderr_method : str
        ``"covariance"`` or ``"bootstrap(N)"``.
    l_over_L_interval : (float, float)
        Profile-likelihood range of l/L: where the cost, the other four
        parameters refitted, stays within one residual variance of the best
        (crossings interpolated in ln l/L on the scan grid; widened to at
        least ``l_over_L ± stderr`` when ``n_in_drop >= 2``). An end at a
        bound (1e-4 or 0.999) means unconstrained on that side; NaN when the
        scan was skipped. Prefer it to ``l_over_L.stderr`` when
        ``n_in_drop < 2``: the covariance is local and can be far too small
        when the drop falls between two samples.
    d_frac_interval : (float, float)
        Range of ``d_frac`` over the acceptable refits (same threshold) of
        the l/L scan and of a second scan of ``d_end`` across the gap between
        the samples around it (widened to ``d_frac ± stderr`` when
        ``n_in_drop >= 2``). Prefer it to ``d_frac.stderr`` likewise.
    n_in_drop : int
        Points of the fitted band branch that lie visibly inside the drop
        (> 10 % below ``S0 d`` and > 10 % above the bottom). With fewer than
        2 the data do not resolve the drop's width.
    """

    S0: Estimate
    d_frac: Estimate
    l_over_L: Estimate
    d_b_min: Estimate
    c: Estimate
    d_end: Estimate
    drop_orders: Estimate
    quantity: str
    n_points: int
    n_excluded: int
    rms_log10: float
    cov: list = field(repr=False)
    stderr_method: str = "covariance"
    l_over_L_interval: tuple = (math.nan, math.nan)
    d_frac_interval: tuple = (math.nan, math.nan)
    n_in_drop: int = 0

    def curve(self, d: ArrayLike) -> FloatArray | float:
        """The fitted :func:`sequence_curve` at ``d``."""
        return sequence_curve(
            d, self.S0.value, self.d_frac.value, self.l_over_L.value, self.d_b_min.value, self.c.value
        )


@dataclass(frozen=True)
class CriticalFit(_Result):
    """Fit of the critical law ``S = A (d_frac - d)^(-gamma)`` (usually eta) over
    ``window[0] < d_frac - d <= window[1]``, by :func:`fit_critical`.

    Serialized with ``"kind": "PowerLawFit"``, its name before the rename (not
    to be confused with :class:`pyhidem.fragments.PowerLawFit`, a size
    distribution fit).
    """

    _KIND: ClassVar[str | None] = "PowerLawFit"

    gamma: Estimate
    A: Estimate
    d_frac: Estimate
    window: tuple
    n_points: int
    n_excluded: int
    rms_log10: float

    def curve(self, d: ArrayLike) -> FloatArray | float:
        """The fitted law (NaN for ``d >= d_frac``)."""
        return critical_power_law(d, self.A.value, self.d_frac.value, self.gamma.value)


@dataclass(frozen=True)
class DecayFit(_Result):
    """Fit of the post-fragmentation decay ``S = A exp(c d)`` of G or eta over
    ``d_range[0] <= d < d_range[1]``, by :func:`fit_decay`.

    Serialized with ``"kind": "ExponentialFit"``, its name before the rename
    (not to be confused with :class:`pyhidem.fragments.ExponentialFit`, a
    keel-depth distribution fit).
    """

    _KIND: ClassVar[str | None] = "ExponentialFit"

    c: Estimate
    A: Estimate
    d_range: tuple
    n_points: int
    n_excluded: int
    rms_log10: float

    def curve(self, d: ArrayLike) -> FloatArray | float:
        return exponential_law(d, self.A.value, self.c.value)


@dataclass(frozen=True)
class IntactFit(_Result):
    """Fit of the intact mean field ``S = S0 d`` over ``d >= d_min``."""

    S0: Estimate
    d_min: float
    n_points: int
    n_excluded: int
    rms_log10: float

    def curve(self, d: ArrayLike) -> FloatArray | float:
        return _scalar_out(np.asarray(self.S0.value * np.asarray(d, dtype=float)))


@dataclass(frozen=True)
class MaxwellFit(_Result):
    """Fit of ``eta = eta0 d^alpha`` (Maxwell elasto-brittle) over ``d_range``."""

    alpha: Estimate
    eta0: Estimate
    d_range: tuple
    n_points: int
    n_excluded: int
    rms_log10: float

    def curve(self, d: ArrayLike) -> FloatArray | float:
        return maxwell_viscosity(d, self.eta0.value, self.alpha.value)


@dataclass(frozen=True)
class RunFit(_Result):
    """Everything :func:`fit_run` fits to one run; a part that could not be
    fitted is ``None`` and its reason is in ``notes``."""

    eta_sequence: SequenceFit
    G_sequence: SequenceFit | None
    eta_critical: CriticalFit | None
    eta_exponential: DecayFit | None
    G_exponential: DecayFit | None
    eta_intact: IntactFit | None
    G_intact: IntactFit | None
    alpha: MaxwellFit | None
    alpha_implied: Estimate | None
    tau_intact: Estimate | None
    tau_post: Estimate | None
    notes: dict


# --------------------------------------------------------------------------- fitting core
def _prepare(
    d: ArrayLike,
    S: ArrayLike,
    sigma: ArrayLike | None,
    name: str,
    d_lo: float = -np.inf,
    d_hi: float = np.inf,
    hi_inclusive: bool = True,
) -> tuple[FloatArray, FloatArray, FloatArray | None, int]:
    """Window and clean the data; returns (d, ln S, sigma of ln S or None, n_excluded)."""
    dd = np.asarray(d, dtype=float).ravel()
    SS = np.asarray(S, dtype=float).ravel()
    if dd.shape != SS.shape:
        raise DomainError(f"d and {name} must have the same length; got {dd.size} and {SS.size}")
    fin = np.isfinite(dd)
    if fin.any() and (dd[fin].min() < 0.0 or dd[fin].max() > 1.0):
        raise DomainError(f"damage d must lie in [0, 1]; got [{dd[fin].min():.6g}, {dd[fin].max():.6g}]")
    keep = fin & np.isfinite(SS) & (SS > 0.0)
    sig = None
    if sigma is not None:
        sig = np.broadcast_to(np.asarray(sigma, dtype=float), SS.shape).ravel()
        keep &= np.isfinite(sig) & (sig > 0.0)
    inwin = (dd >= d_lo) & ((dd <= d_hi) if hi_inclusive else (dd < d_hi))
    keep &= inwin
    n_excl = int(dd.size - keep.sum())
    sig_ln = None if sig is None else sig[keep] / SS[keep]
    return dd[keep], np.log(SS[keep]), sig_ln, n_excl


def _need(n: int, n_min: int, what: str) -> None:
    if n < n_min:
        raise InsufficientDataError(f"{what}: {n} usable point(s), need at least {n_min}")


def _curve_fit(
    f: Callable,
    x: FloatArray,
    y: FloatArray,
    p0: Sequence[float],
    sigma: FloatArray | None,
    bounds=(-np.inf, np.inf),
    max_nfev: int = 20000,
) -> tuple[FloatArray, FloatArray, float]:
    """curve_fit in log space; returns (popt, pcov, sum of squared weighted residuals)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OptimizeWarning)
        try:
            unbounded = bool(np.all(np.isinf(np.asarray(bounds, dtype=float))))
            budget = {"maxfev": max_nfev} if unbounded else {"max_nfev": max_nfev}
            popt, pcov = curve_fit(
                f, x, y, p0=list(p0), sigma=sigma, absolute_sigma=sigma is not None, bounds=bounds, **budget
            )
        except (RuntimeError, ValueError) as exc:
            raise FitError(f"least-squares fit failed: {exc}") from exc
    r = (f(x, *popt) - y) / (1.0 if sigma is None else sigma)
    return np.asarray(popt, float), np.asarray(pcov, float), float(np.sum(r * r))


def _stderr(pcov: FloatArray) -> FloatArray:
    diag = np.diag(pcov).copy()
    diag[~np.isfinite(diag) | (diag < 0)] = np.inf
    return np.sqrt(diag)


def _propagate(g: Callable[[FloatArray], float], p: FloatArray, cov: FloatArray, steps: FloatArray) -> float:
    """Delta-method standard error of g(p)."""
    if not np.all(np.isfinite(cov)):
        return math.inf
    grad = np.zeros(p.size)
    for i in range(p.size):
        h = steps[i]
        e = np.zeros(p.size)
        e[i] = h
        grad[i] = (g(p + e) - g(p - e)) / (2.0 * h)
    var = float(grad @ cov @ grad)
    return math.sqrt(var) if var >= 0 and math.isfinite(var) else math.inf


def _rms_log10(f: Callable, x: FloatArray, y: FloatArray, p: FloatArray) -> float:
    r = (f(x, *p) - y) / math.log(10.0)
    return float(np.sqrt(np.mean(r * r)))


# --------------------------------------------------------------------------- sequence fit
_LN_TINY = math.log(1e-300)


def _seq_basis(
    d: FloatArray,
    d_frac: float,
    x: float,
    dbm: float,
) -> tuple[FloatArray, FloatArray]:
    """``ln S = ln S0 + g(d) + c h(d)``: returns (g, h) for the sequence model."""
    d_frac = min(max(d_frac, 1e-300), 1.0)
    x = min(max(x, 0.0), 1.0)
    dbm = min(max(dbm, 1e-300), d_frac)
    d_end = d_frac * (1.0 - x) + dbm * x
    g = np.empty_like(d)
    h = np.zeros_like(d)
    intact = d >= d_frac
    band = (~intact) & (d >= d_end)
    post = ~(intact | band)
    g[intact] = np.log(np.maximum(d[intact], 1e-300))
    if x > 0.0:
        db = np.clip(d_frac - (d_frac - d[band]) / x, 1e-300, 1.0)
        # ln S - ln S0 = -ln[x/d_b + (1-x)/d_frac]
        g[band] = -np.log(x / db + (1.0 - x) / d_frac)
        g_end = -math.log(x / dbm + (1.0 - x) / d_frac)
    else:
        g_end = math.log(d_frac)
    g[post] = g_end
    h[post] = d[post] - d_end
    return np.maximum(g, _LN_TINY), h


def _dfrac_from_end(d_end: float, x: float, dbm: float) -> float:
    """Invert ``d_end = d_frac (1 - x) + min(dbm, d_frac) x`` for d_frac (<= 1)."""
    dbm = min(dbm, d_end)
    return min((d_end - x * dbm) / (1.0 - x), 1.0)


def _ln_sequence(d: FloatArray, lnS0: float, d_end: float, x: float, log10_dbm: float, c: float) -> FloatArray:
    """Fit form of :func:`sequence_curve`, parametrised by the end of the band
    collapse ``d_end`` (the sharp feature) instead of ``d_frac``."""
    dbm = min(10.0**log10_dbm, d_end)
    g, h = _seq_basis(d, _dfrac_from_end(d_end, x, dbm), x, dbm)
    return lnS0 + g + c * h


def _sequence_starts(
    d: FloatArray, y: FloatArray, w: FloatArray, n_keep: int, x_grid: Sequence[float]
) -> list[tuple[float, list[float]]]:
    """Coarse grid over (d_end, l/L, d_b_min); ln S0 and c by weighted linear
    least squares at each node (variable projection). ``d_end`` is tried
    inside the three gaps between neighbouring d values with the largest
    rise of ln S (the bottom of the drop), at fractions 1e-6..0.9 of the gap
    below its upper point. Returns the best nodes as (cost, p0)."""
    order = np.argsort(d, kind="stable")
    ds, ys = d[order], y[order]
    rise = ys[1:] - ys[:-1]
    gap = ds[1:] - ds[:-1]
    rise = np.where(gap > 0, rise, -np.inf)
    gaps = [int(j) for j in np.argsort(-rise)[:3] if np.isfinite(rise[j])]
    ends = sorted({float(ds[j + 1] - f * gap[j]) for j in gaps for f in np.geomspace(1e-6, 0.9, 7)})
    ldb_grid = np.linspace(-14.0, -0.5, 10)
    nodes: list[tuple[float, list[float]]] = []
    sw = w.sum()
    for d_end in ends:
        if not (1e-3 <= d_end <= 1.0):
            continue
        for x in x_grid:
            for ldb in ldb_grid:
                dbm = min(10.0**ldb, d_end)
                g, h = _seq_basis(d, _dfrac_from_end(d_end, float(x), dbm), float(x), dbm)
                r = y - g
                swh, swhh = (w * h).sum(), (w * h * h).sum()
                swr, swhr = (w * r).sum(), (w * h * r).sum()
                det = sw * swhh - swh * swh
                if swhh > 0 and det > 1e-12 * sw * swhh:
                    c = min(max((sw * swhr - swh * swr) / det, 0.0), 200.0)
                else:
                    c = 3.0
                lnS0 = (swr - c * swh) / sw
                res = r - lnS0 - c * h
                nodes.append((float((w * res * res).sum()), [lnS0, d_end, float(x), math.log10(dbm), c]))
    nodes.sort(key=lambda t: t[0])
    return nodes[:n_keep]


def _profile_interval(
    lx: FloatArray,
    costs: FloatArray,
    threshold: float,
    lx_best: float,
) -> tuple[float, float]:
    """Range of x = exp(lx) where the profile cost stays under ``threshold``,
    walking out from the best point and interpolating the crossings linearly
    in ln x; a side that never crosses ends at the grid end."""
    if not np.any(costs <= threshold):
        return (math.nan, math.nan)
    k = int(np.argmin(np.abs(lx - lx_best)))
    ends = []
    for step in (-1, 1):
        j = k
        while 0 <= j + step < lx.size and costs[j + step] <= threshold:
            j += step
        if 0 <= j + step < lx.size and np.isfinite(costs[j + step]) and costs[j + step] > costs[j]:
            t = (threshold - costs[j]) / (costs[j + step] - costs[j])
            ends.append(lx[j] + max(0.0, min(1.0, t)) * (lx[j + step] - lx[j]))
        else:
            ends.append(lx[j])
    return (float(math.exp(ends[0])), float(math.exp(ends[1])))


_SEQ_NPAR = 5  # ln S0, d_end, l/L, log10 d_b_min, c: the parameters of _ln_sequence


class _SequenceProblem:
    """One :func:`fit_sequence` call's cleaned data (``dd``, ``y = ln S``,
    ``sig`` of ln S or None, weights ``w``), the bounds ``lo``/``hi`` of the
    five parameters, and :meth:`refine`, the least-squares step every stage
    of the fit uses; ``errors`` collects the messages of failed refinements."""

    def __init__(self, dd: FloatArray, y: FloatArray, sig: FloatArray | None, max_nfev: int):
        self.dd, self.y, self.sig, self.max_nfev = dd, y, sig, max_nfev
        ymax = float(np.max(y))
        self.lo = [ymax - 25.0, 1e-3, 1e-4, -15.0, 0.0]
        self.hi = [ymax + 25.0, 1.0, 0.999, 0.0, 200.0]
        self.w = np.ones_like(y) if sig is None else 1.0 / sig**2
        self.lo_a, self.hi_a = np.array(self.lo), np.array(self.hi)
        self.errors: list[str] = []

    def refine(
        self, p0: Sequence[float], fixed: tuple[int, float] | None = None, nfev: int | None = None
    ) -> tuple[FloatArray, FloatArray, float] | None:
        """curve_fit from p0, optionally with parameter fixed[0] held at fixed[1]
        (its covariance is then NaN); None if the fit fails. ``nfev``: the
        evaluation budget, default ``max_nfev``."""
        nfev = self.max_nfev if nfev is None else nfev
        lo, hi, lo_a, hi_a = self.lo, self.hi, self.lo_a, self.hi_a
        p0 = np.clip(np.asarray(p0, dtype=float), lo_a + 1e-9, hi_a - 1e-9)
        try:
            if fixed is None:
                return _curve_fit(_ln_sequence, self.dd, self.y, p0, self.sig, bounds=(lo, hi), max_nfev=nfev)
            i_fix, v_fix = fixed
            keep = [i for i in range(_SEQ_NPAR) if i != i_fix]

            def f4(dv: FloatArray, *q: float) -> FloatArray:
                return _ln_sequence(dv, *np.insert(np.asarray(q), i_fix, v_fix))

            p4, _, cost = _curve_fit(
                f4, self.dd, self.y, p0[keep], self.sig, bounds=(lo_a[keep], hi_a[keep]), max_nfev=nfev
            )
            return np.insert(p4, i_fix, v_fix), np.full((_SEQ_NPAR, _SEQ_NPAR), np.nan), cost
        except FitError as exc:
            self.errors.append(str(exc))
            return None


def _fit_from_starts(
    prob: _SequenceProblem, n_starts: int, l_over_L_grid: Sequence[float], quantity: str
) -> tuple[FloatArray, FloatArray, float]:
    """Refine the best ``n_starts`` nodes of :func:`_sequence_starts`; the
    lowest-cost fit as (popt, pcov, cost). Raises FitError if none converged."""
    best: tuple[FloatArray, FloatArray, float] | None = None
    for _, p0 in _sequence_starts(prob.dd, prob.y, prob.w, n_starts, l_over_L_grid):
        res = prob.refine(p0)
        if res is not None and (best is None or res[2] < best[2]):
            best = res
    if best is None:
        raise FitError(f"fit_sequence({quantity}): no start converged ({'; '.join(prob.errors[:2])})")
    return best


def _profile_l_over_L(
    prob: _SequenceProblem, best: tuple[FloatArray, FloatArray, float], n_profile: int
) -> tuple[tuple, FloatArray, FloatArray, list]:
    """Profile of the cost over l/L (the other four parameters refitted at each
    of ``n_profile`` log-spaced values plus the best one), from the best fit
    and from the best grid node at that l/L. A profile point cheaper than the
    best fit restarts the fit there and the scan is repeated once.

    Returns (best, xs, costs, refits): the possibly improved best fit, the
    scanned l/L, the lowest cost at each, and every refit at each (lists of
    (popt, pcov, cost))."""
    for _attempt in range(2):
        xs = np.unique(np.append(np.geomspace(prob.lo[2], prob.hi[2], n_profile), best[0][2]))
        prof: list = []
        extra: list = []
        for xf in xs:
            cands = [best[0].copy()] + [p for _, p in _sequence_starts(prob.dd, prob.y, prob.w, 1, [xf])]
            cands[0][2] = xf
            r = [q for q in (prob.refine(p, (2, float(xf)), 300) for p in cands) if q is not None]
            prof.append(min(r, key=lambda q: q[2]) if r else None)
            extra.append(r)
        costs = np.array([np.inf if q is None else q[2] for q in prof])
        k = int(np.argmin(costs))
        if costs[k] < best[2] * (1.0 - 1e-6) - 1e-12:
            res = prob.refine(prof[k][0])  # a better basin: refit everything there
            ok_res = res is not None and res[2] <= costs[k] * (1.0 + 1e-6) + 1e-12
            best = res if ok_res else (prof[k][0], np.full((_SEQ_NPAR, _SEQ_NPAR), np.inf), costs[k])
            continue
        break
    return best, xs, costs, extra


def _scan_d_end(
    prob: _SequenceProblem, popt: FloatArray, interval: tuple[float, float], threshold: float
) -> list[FloatArray]:
    """Second scan, over d_end inside the gap between the data around it: at
    fixed l/L the bottom of the drop can still slide between two samples.
    Refits with d_end held at fractions of the gap, l/L started at the best
    value and at the finite ends of ``interval``; returns the parameters of
    every refit with cost <= ``threshold``."""
    dd = prob.dd
    e_best = float(popt[1])
    below, above = dd[dd < e_best], dd[dd >= e_best]
    e_lo = float(below.max()) if below.size else prob.lo[1]
    e_hi = float(above.min()) if above.size else prob.hi[1]
    xs_ok = [x_ for x_ in interval if np.isfinite(x_)]
    accepted: list[FloatArray] = []
    for fr in (1e-3, 0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 0.999):
        ef = e_lo + fr * (e_hi - e_lo)
        cands = []
        for x_ in [popt[2]] + xs_ok:
            p = popt.copy()
            p[1], p[2] = ef, x_
            cands.append(p)
        # every acceptable refit counts: in a flat direction the minimum is arbitrary
        accepted += [q[0] for q in (prob.refine(p, (1, ef), 300) for p in cands) if q is not None and q[2] <= threshold]
    return accepted


def _sequence_intervals(
    prob: _SequenceProblem, best: tuple[FloatArray, FloatArray, float], n_profile: int
) -> tuple[tuple, tuple[float, float], tuple[float, float]]:
    """The profile scans of :func:`fit_sequence`: an interval of l/L that stays
    honest when the data do not resolve the width of the drop, and the range
    of d_frac over all acceptable refits (cost within one residual variance,
    or 1 with sigma, of the best). Returns (best, l_over_L_interval,
    d_frac_interval); ``best`` may have improved during the scan."""
    best, xs, costs, extra = _profile_l_over_L(prob, best, n_profile)
    dof = max(prob.dd.size - _SEQ_NPAR, 1)
    delta = 1.0 if prob.sig is not None else best[2] / dof
    threshold = best[2] + delta
    interval = _profile_interval(np.log(xs), costs, threshold, math.log(best[0][2]))
    accepted = [q[0] for r in extra for q in r if q[2] <= threshold]
    accepted += _scan_d_end(prob, best[0], interval, threshold)
    dfs = [_d_frac_of(q) for q in accepted]
    df_interval = (float(min(dfs)), float(max(dfs))) if dfs else (math.nan, math.nan)
    return best, interval, df_interval


def _bootstrap_cov(
    prob: _SequenceProblem, popt: FloatArray, pcov: FloatArray, n_boot: int, seed: int | None
) -> tuple[FloatArray, str]:
    """Covariance from ``n_boot`` bootstrap resamples (points with replacement,
    refit from ``popt``) and its label ``"bootstrap(N)"``; ``(pcov,
    "covariance")`` unchanged if fewer than 2 resamples could be fitted."""
    dd, y, sig = prob.dd, prob.y, prob.sig
    rng = np.random.default_rng(seed)
    samples = []
    for _ in range(int(n_boot)):
        idx = rng.integers(0, dd.size, dd.size)
        if np.unique(dd[idx]).size < _SEQ_NPAR + 1:
            continue
        try:
            pb, _, _ = _curve_fit(
                _ln_sequence,
                dd[idx],
                y[idx],
                popt,
                None if sig is None else sig[idx],
                bounds=(prob.lo, prob.hi),
                max_nfev=prob.max_nfev,
            )
        except FitError:
            continue
        samples.append(pb)
    if len(samples) >= 2:
        return np.cov(np.asarray(samples).T), f"bootstrap({len(samples)})"
    return pcov, "covariance"


def _d_frac_of(p: FloatArray) -> float:
    """d_frac of the fit parameters (ln S0, d_end, l/L, log10 d_b_min, c)."""
    return _dfrac_from_end(p[1], p[2], min(10.0 ** p[3], p[1]))


def _drop_orders_of(p: FloatArray) -> float:
    """Decades of the drop (:func:`drop_orders`) of the fit parameters."""
    df_ = _d_frac_of(p)
    return math.log10(p[2] * df_ / min(10.0 ** p[3], df_) + 1.0 - p[2])


def _n_in_drop(dd: FloatArray, popt: FloatArray, d_frac: float) -> int:
    """Points on the visible drop: inside the band branch, 10 % below the
    intact line and 10 % above the bottom."""
    lnS0, d_end = popt[0], popt[1]
    band = (dd < d_frac) & (dd >= d_end)
    ln_model = _ln_sequence(dd, *popt)
    ln_bottom = _ln_sequence(np.array([d_end]), *popt)[0]
    return int(np.sum(band & (ln_model < lnS0 + np.log(np.maximum(dd, 1e-300)) - 0.1) & (ln_model > ln_bottom + 0.1)))


def _sequence_result(
    prob: _SequenceProblem,
    popt: FloatArray,
    pcov: FloatArray,
    method: str,
    interval: tuple[float, float],
    df_interval: tuple[float, float],
    *,
    quantity: str,
    units: str,
    n_excluded: int,
) -> SequenceFit:
    """The :class:`SequenceFit` of the best parameters: the derived d_frac,
    d_end, d_b_min and drop with delta-method errors; a resolved drop (2 or
    more points inside it) widens the scan intervals to at least ± stderr."""
    err = _stderr(pcov)
    lnS0, d_end, x, ldb, c = popt
    S0 = math.exp(lnS0)
    dbm = min(10.0**ldb, d_end)
    steps = 1e-7 * np.maximum(np.abs(popt), 1e-3)
    df = _d_frac_of(popt)
    n_in = _n_in_drop(prob.dd, popt, df)
    lo, hi = prob.lo, prob.hi
    if n_in >= 2 and np.isfinite(interval[0]) and math.isfinite(err[2]):
        # a resolved drop: the scan grid is coarse, the interval is at least ± stderr
        interval = (max(min(interval[0], x - err[2]), lo[2]), min(max(interval[1], x + err[2]), hi[2]))
    sdf = _propagate(_d_frac_of, popt, pcov, steps)
    if n_in >= 2 and np.isfinite(df_interval[0]) and math.isfinite(sdf):
        df_interval = (min(df_interval[0], df - sdf), max(df_interval[1], df + sdf))
    df_interval = (min(df_interval[0], df), max(df_interval[1], df)) if np.isfinite(df_interval[0]) else df_interval
    return SequenceFit(
        S0=Estimate(S0, S0 * err[0], units),
        d_frac=Estimate(df, sdf, UNITS_NONE),
        l_over_L=Estimate(x, err[2], UNITS_NONE),
        d_b_min=Estimate(dbm, dbm * math.log(10.0) * err[3], UNITS_NONE),
        c=Estimate(c, err[4], UNITS_NONE),
        d_end=Estimate(d_end, err[1], UNITS_NONE),
        drop_orders=Estimate(_drop_orders_of(popt), _propagate(_drop_orders_of, popt, pcov, steps), UNITS_NONE),
        quantity=quantity,
        n_points=int(prob.dd.size),
        n_excluded=n_excluded,
        rms_log10=_rms_log10(_ln_sequence, prob.dd, prob.y, popt),
        cov=pcov.tolist(),
        stderr_method=method,
        l_over_L_interval=interval,
        d_frac_interval=df_interval,
        n_in_drop=n_in,
    )


def fit_sequence(
    d: ArrayLike,
    S: ArrayLike,
    sigma: ArrayLike | None = None,
    *,
    quantity: str = "eta",
    units: str | None = None,
    d_range: tuple[float, float] = (0.0, 1.0),
    l_over_L_grid: Sequence[float] = tuple(float(v) for v in np.geomspace(1e-3, 0.6, 12)),
    n_starts: int = 6,
    n_profile: int = 16,
    n_boot: int = 0,
    seed: int | None = 0,
    max_nfev: int = 2000,
) -> SequenceFit:
    """Fit eqs. (1)/(2) + (3) (mean field) with an exponential tail, in log space.

    The model is :func:`sequence_curve` ``(d, S0, d_frac, l_over_L, d_b_min, c)``:
    five parameters, fitted as (ln S0, d_end, l/L, log10 d_b_min, c) by
    ``curve_fit`` (trf; bounds ``d_end`` in [1e-3, 1], ``l/L`` in [1e-4, 0.999],
    ``d_b_min`` in [1e-15, 1], ``c`` in [0, 200]), where
    ``d_end = d_frac (1 - l/L) + d_b_min l/L`` is the sharp bottom of the drop
    (with it as a parameter, changing l/L does not move the feature the data
    pin down). Starts: a coarse grid over ``d_end`` (inside the three gaps
    between neighbouring d values with the largest rise of ln S), ``l/L``
    (``l_over_L_grid``) and ``log10 d_b_min`` (-14..-0.5), with ``ln S0`` and
    ``c`` solved exactly at each node (they enter linearly); the best
    ``n_starts`` nodes are refined and the best fit is kept.

    Parameters
    ----------
    d : array_like
        Damage of each point, in [0, 1].
    S : array_like
        eta (Pa s) or G (Pa) at each point; non-finite and non-positive values
        are dropped (counted in ``n_excluded``).
    sigma : array_like, optional
        One-sigma uncertainties of S (same units); used as ``sigma/S`` in log
        space with ``absolute_sigma=True``.
    quantity : str
        Label stored in the result (``"eta"`` or ``"G"``).
    units : str, optional
        Units of S; default ``"Pa s"`` for eta, ``"Pa"`` otherwise.
    d_range : (float, float)
        Only points with ``d_range[0] <= d <= d_range[1]`` are used.
    l_over_L_grid : sequence of float
        Values of l/L in the start grid.
    n_starts : int
        Number of grid nodes refined by ``curve_fit``.
    n_profile : int
        Number of l/L values (log-spaced over the bounds) of the profile scan
        that gives ``l_over_L_interval``; 0 skips it. A profile point with a
        lower cost than the best fit restarts the fit there.
    n_boot : int
        If > 0, standard errors from this many bootstrap resamples (points with
        replacement, refit from the best parameters) instead of the covariance.
    seed : int or None
        Seed of the bootstrap.
    max_nfev : int
        Evaluation budget of each start (a start that runs out is dropped).

    Returns
    -------
    SequenceFit

    Raises
    ------
    InsufficientDataError
        Fewer than 7 usable points (5 parameters + 2).
    FitError
        No start converged.

    Notes
    -----
    ``l/L`` is identified by the width in d of the drop (``d_frac - d_end``),
    ``d_b_min`` by its depth; if the drop falls between two samples, ``l/L``
    is only bounded and its stderr is large (or ``inf``).
    """
    # (long only by its docstring; the steps are the helpers above, in order)
    units = units or (UNITS_ETA if quantity.lower().startswith("eta") else UNITS_G)
    dd, y, sig, n_excl = _prepare(d, S, sigma, quantity, d_range[0], d_range[1])
    _need(dd.size, _SEQ_NPAR + 2, f"fit_sequence({quantity})")
    prob = _SequenceProblem(dd, y, sig, max_nfev)
    best = _fit_from_starts(prob, n_starts, l_over_L_grid, quantity)
    interval: tuple[float, float] = (math.nan, math.nan)
    df_interval: tuple[float, float] = (math.nan, math.nan)
    if n_profile > 0:
        best, interval, df_interval = _sequence_intervals(prob, best, n_profile)
    popt, pcov, _ = best
    method = "covariance"
    if n_boot > 0:
        pcov, method = _bootstrap_cov(prob, popt, pcov, n_boot, seed)
    return _sequence_result(
        prob, popt, pcov, method, interval, df_interval, quantity=quantity, units=units, n_excluded=n_excl
    )


# --------------------------------------------------------------------------- simple fits
def _ln_power(d: FloatArray, lnA: float, gamma: float, d_frac: float) -> FloatArray:
    return lnA - gamma * np.log(np.maximum(d_frac - d, 1e-300))


def fit_critical(
    d: ArrayLike,
    eta: ArrayLike,
    d_frac: float,
    sigma: ArrayLike | None = None,
    *,
    window: tuple[float, float] = (0.0, 0.15),
    fit_d_frac: bool = False,
    units: str = UNITS_ETA,
) -> CriticalFit:
    """Fit the critical law ``eta = A (d_frac - d)^(-gamma)`` on the fragmented side.

    Parameters
    ----------
    d, eta : array_like
        Damage and viscosity (Pa s) of the points.
    d_frac : float
        Transition damage (e.g. from :func:`fit_sequence`); held fixed unless
        ``fit_d_frac``.
    sigma : array_like, optional
        Uncertainties of eta.
    window : (float, float)
        Points with ``window[0] < d_frac - d <= window[1]`` are used (so only
        ``d < d_frac``), with the given ``d_frac``.
    fit_d_frac : bool
        Also fit ``d_frac`` (bounded above the largest d in the window, at most
        1). Ill-conditioned unless the window reaches close to the transition.

    Returns
    -------
    CriticalFit

    Raises
    ------
    InsufficientDataError
        Fewer than (number of parameters + 1) points in the window.
    """
    df = float(d_frac)
    if not (0.0 < df <= 1.0):
        raise DomainError(f"d_frac must lie in (0, 1]; got {d_frac!r}")
    w0, w1 = float(window[0]), float(window[1])
    if not (0.0 <= w0 < w1):
        raise DomainError(f"window must satisfy 0 <= window[0] < window[1]; got {window!r}")
    dd, y, sig, n_excl = _prepare(d, eta, sigma, "eta", df - w1, df - w0, hi_inclusive=False)
    n_par = 3 if fit_d_frac else 2
    _need(dd.size, n_par + 1, "fit_critical")
    if np.ptp(dd) == 0:
        raise InsufficientDataError("fit_critical: all points at the same d")
    X = np.log(df - dd)
    slope, icpt = np.polyfit(X, y, 1)
    if fit_d_frac:
        dmax = float(dd.max())
        lo, hi = [-np.inf, -100.0, dmax + 1e-9], [np.inf, 100.0, 1.0]
        p0 = [icpt, -slope, float(np.clip(df, dmax + 2e-9, 1.0))]
        popt, pcov, _ = _curve_fit(_ln_power, dd, y, p0, sig, bounds=(lo, hi))
        f = _ln_power
    else:

        def f(dv: FloatArray, lnA: float, gamma: float) -> FloatArray:
            return _ln_power(dv, lnA, gamma, df)

        popt, pcov, _ = _curve_fit(f, dd, y, [icpt, -slope], sig)
    err = _stderr(pcov)
    A = math.exp(popt[0])
    return CriticalFit(
        gamma=Estimate(float(popt[1]), float(err[1])),
        A=Estimate(A, A * float(err[0]), units),
        d_frac=Estimate(float(popt[2]) if fit_d_frac else df, float(err[2]) if fit_d_frac else 0.0),
        window=(w0, w1),
        n_points=int(dd.size),
        n_excluded=n_excl,
        rms_log10=_rms_log10(f, dd, y, popt),
    )


def _ln_exp(d: FloatArray, lnA: float, c: float) -> FloatArray:
    return lnA + c * d


def fit_decay(
    d: ArrayLike,
    S: ArrayLike,
    sigma: ArrayLike | None = None,
    *,
    d_max: float,
    d_min: float = 0.0,
    units: str = UNITS_G,
) -> DecayFit:
    """Fit the post-fragmentation ansatz ``S = A exp(c d)`` to points with ``d_min <= d < d_max``.

    Parameters
    ----------
    d, S : array_like
        Damage and G (Pa) or eta (Pa s).
    sigma : array_like, optional
        Uncertainties of S.
    d_max : float
        Upper end of the window, exclusive: typically the end of the band
        collapse (:attr:`SequenceFit.d_end`).
    d_min : float
        Lower end, inclusive.
    units : str
        Units of S (for ``A``).

    Returns
    -------
    DecayFit
        ``c`` is dimensionless (per unit damage); c > 0 means S falls as d falls.

    Raises
    ------
    InsufficientDataError
        Fewer than 3 points, or all at one d.
    """
    dd, y, sig, n_excl = _prepare(d, S, sigma, "S", float(d_min), float(d_max), hi_inclusive=False)
    _need(dd.size, 3, "fit_decay")
    if np.ptp(dd) == 0:
        raise InsufficientDataError("fit_decay: all points at the same d")
    c0, a0 = np.polyfit(dd, y, 1)
    popt, pcov, _ = _curve_fit(_ln_exp, dd, y, [a0, c0], sig)
    err = _stderr(pcov)
    A = math.exp(popt[0])
    return DecayFit(
        c=Estimate(float(popt[1]), float(err[1])),
        A=Estimate(A, A * float(err[0]), units),
        d_range=(float(d_min), float(d_max)),
        n_points=int(dd.size),
        n_excluded=n_excl,
        rms_log10=_rms_log10(_ln_exp, dd, y, popt),
    )


def fit_intact(
    d: ArrayLike, S: ArrayLike, sigma: ArrayLike | None = None, *, d_min: float, units: str = UNITS_G
) -> IntactFit:
    """Fit the intact mean field ``S = S0 d`` to points with ``d >= d_min`` (log space).

    Raises
    ------
    InsufficientDataError
        Fewer than 2 points.
    """
    dd, y, sig, n_excl = _prepare(d, S, sigma, "S", float(d_min), 1.0)
    dd_pos = dd > 0
    dd, y = dd[dd_pos], y[dd_pos]
    sig = None if sig is None else sig[dd_pos]
    _need(dd.size, 2, "fit_intact")

    def f(dv: FloatArray, lnS0: float) -> FloatArray:
        return lnS0 + np.log(dv)

    popt, pcov, _ = _curve_fit(f, dd, y, [float(np.median(y - np.log(dd)))], sig)
    S0 = math.exp(popt[0])
    return IntactFit(
        S0=Estimate(S0, S0 * float(_stderr(pcov)[0]), units),
        d_min=float(d_min),
        n_points=int(dd.size),
        n_excluded=n_excl,
        rms_log10=_rms_log10(f, dd, y, popt),
    )


def _ln_maxwell(d: FloatArray, lneta0: float, alpha: float) -> FloatArray:
    return lneta0 + alpha * np.log(d)


def fit_maxwell(
    d: ArrayLike,
    eta: ArrayLike,
    sigma: ArrayLike | None = None,
    *,
    d_range: tuple[float, float] = (0.0, 1.0),
    units: str = UNITS_ETA,
) -> MaxwellFit:
    """The Maxwell elasto-brittle exponent: fit ``ln eta = ln eta0 + alpha ln d``.

    Parameters
    ----------
    d, eta : array_like
        Damage (> 0 used) and viscosity (Pa s).
    sigma : array_like, optional
        Uncertainties of eta.
    d_range : (float, float)
        Points with ``d_range[0] <= d <= d_range[1]`` (and d > 0) are used.

    Returns
    -------
    MaxwellFit
        ``alpha`` (Dansereau et al. 2016 use 1 < alpha < 7) and ``eta0``.

    Raises
    ------
    InsufficientDataError
        Fewer than 3 points, or all at one d.
    """
    dd, y, sig, n_excl = _prepare(d, eta, sigma, "eta", d_range[0], d_range[1])
    pos = dd > 0
    n_excl += int((~pos).sum())
    dd, y, sig = dd[pos], y[pos], None if sig is None else sig[pos]
    _need(dd.size, 3, "fit_maxwell")
    if np.ptp(dd) == 0:
        raise InsufficientDataError("fit_maxwell: all points at the same d")
    a, b = np.polyfit(np.log(dd), y, 1)
    popt, pcov, _ = _curve_fit(_ln_maxwell, dd, y, [b, a], sig)
    err = _stderr(pcov)
    eta0 = math.exp(popt[0])
    return MaxwellFit(
        alpha=Estimate(float(popt[1]), float(err[1])),
        eta0=Estimate(eta0, eta0 * float(err[0]), units),
        d_range=(float(d_range[0]), float(d_range[1])),
        n_points=int(dd.size),
        n_excluded=n_excl,
        rms_log10=_rms_log10(_ln_maxwell, dd, y, popt),
    )


def alpha_from_sequence(
    l_over_L: ArrayLike,
    d_frac: float = 0.74,
    d_b_min: float = 1e-4,
    *,
    d_min: float = 0.5,
    c: float | None = None,
    n: int = 400,
) -> FloatArray | float:
    """The Maxwell elasto-brittle alpha implied by a sequence curve.

    The least-squares slope of ``ln eta`` vs ``ln d`` of :func:`sequence_curve`
    (``eta0 = 1``; alpha does not depend on it) sampled at ``n`` points uniform
    in d on ``[d_min, 1]``: the ``eta0 d^alpha`` a continuum model would need to
    follow the sequence over that damage range.

    Parameters
    ----------
    l_over_L : array_like
        Relative band width(s) in (0, 1]; vectorised over this argument.
    d_frac : float
        Transition damage.
    d_b_min : float
        Band damage at the end of the collapse (> 0, so ln eta is finite); held
        fixed while l/L varies.
    d_min : float
        Lower end of the damage range, ``0 < d_min < d_frac``.
    c : float or None
        Post-fragmentation branch of :func:`sequence_curve` (``None``: the
        eqs. 1-3 continuation).
    n : int
        Number of sample points.

    Returns
    -------
    ndarray or float
        alpha for each l/L.

    Notes
    -----
    At fixed ``d_b_min`` the drop, ``log10[(l/L) d_frac/d_b_min + 1 - l/L]``,
    deepens as the band widens, so over a fixed damage range alpha grows with
    l/L (the paper's suggestion) as long as the band collapse ends inside the
    range (``d_end > d_min``). At fixed *drop depth* the opposite holds: a wider
    band spreads the same drop over more damage and alpha falls.
    """
    if not (0.0 < d_min < d_frac <= 1.0):
        raise DomainError(f"need 0 < d_min < d_frac <= 1; got d_min={d_min!r}, d_frac={d_frac!r}")
    if not (0.0 < d_b_min <= 1.0):
        raise DomainError(f"d_b_min must lie in (0, 1]; got {d_b_min!r}")
    if n < 3:
        raise InsufficientDataError(f"alpha_from_sequence: n={n}, need at least 3")
    xs = _as_float("l_over_L", l_over_L)
    _check_unit_interval("l_over_L", xs)
    dgrid = np.linspace(d_min, 1.0, int(n))
    lnd = np.log(dgrid)
    out = np.empty(xs.shape)
    for i, x in np.ndenumerate(xs):
        eta = np.asarray(sequence_curve(dgrid, 1.0, d_frac, float(x), d_b_min, c))
        out[i] = np.polyfit(lnd, np.log(np.maximum(eta, 1e-300)), 1)[0]
    return _scalar_out(out)


# --------------------------------------------------------------------------- whole run
def _geo_mean(v: FloatArray, units: str) -> Estimate | None:
    v = v[np.isfinite(v) & (v > 0)]
    if v.size < 2:
        return None
    lv = np.log(v)
    m = math.exp(float(lv.mean()))
    return Estimate(m, m * float(lv.std(ddof=1)) / math.sqrt(v.size), units)


def _implied_alpha(dd: FloatArray, seq: SequenceFit, notes: dict[str, str]) -> Estimate | None:
    """:func:`alpha_from_sequence` at the eta sequence fit over the run's damage
    range (no stderr); None, with a note, unless ``0 < min(d) < d_frac``."""
    df = seq.d_frac.value
    fin = np.isfinite(dd)
    dmin = float(np.min(dd[fin])) if fin.any() else 0.0
    if 0.0 < dmin < df:
        a_val = float(alpha_from_sequence(seq.l_over_L.value, df, seq.d_b_min.value, d_min=dmin, c=seq.c.value))
        return Estimate(a_val, math.nan, UNITS_NONE)
    notes["alpha_implied"] = "needs 0 < min(d) < d_frac"
    return None


def _relaxation_times(
    dd: FloatArray, GG: FloatArray, ee: FloatArray, d_frac: float, d_end: float, notes: dict[str, str]
) -> tuple[Estimate | None, Estimate | None]:
    """Geometric means of eta/G (s) over the intact points (``d >= d_frac``)
    and after the band collapse (``d < d_end``); None, with a note, where
    fewer than 2 points have both."""
    fin = np.isfinite(dd)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = ee / GG
    tau_int = _geo_mean(tau[fin & (dd >= d_frac)], UNITS_TIME)
    tau_post = _geo_mean(tau[fin & (dd < d_end)], UNITS_TIME)
    if tau_int is None:
        notes["tau_intact"] = "fewer than 2 intact points with G and eta"
    if tau_post is None:
        notes["tau_post"] = "fewer than 2 post-fragmentation points with G and eta"
    return tau_int, tau_post


def fit_run(
    d: ArrayLike,
    G: ArrayLike,
    eta: ArrayLike,
    G_err: ArrayLike | None = None,
    eta_err: ArrayLike | None = None,
    *,
    critical_window: tuple[float, float] = (0.0, 0.15),
    fit_G_sequence: bool = True,
    n_boot: int = 0,
) -> RunFit:
    """Fit the theory to one run's G(d) (Pa) and eta(d) (Pa s).

    Steps: :func:`fit_sequence` on eta (required; gives ``d_frac`` and
    ``d_end``); optionally on G; :func:`fit_critical` on eta over
    ``critical_window`` below the fitted ``d_frac``; :func:`fit_decay`
    on G and on eta for ``d < d_end``; :func:`fit_intact` on both for
    ``d >= d_frac``; :func:`fit_maxwell` on all of eta, and
    :func:`alpha_from_sequence` at the fitted parameters over the run's damage
    range; the relaxation time eta/G (s) as a geometric mean over the intact
    points and over ``d < d_end``.

    Parameters
    ----------
    d, G, eta : array_like
        One value each per probe; NaN for a missing measurement.
    G_err, eta_err : array_like, optional
        One-sigma uncertainties.
    critical_window : (float, float)
        Window in ``d_frac - d`` for the critical law.
    fit_G_sequence : bool
        Also fit the sequence model to G (it has no large drop, so l/L and
        d_b_min of G are usually poorly constrained).
    n_boot : int
        Bootstrap resamples for the sequence fits (0: covariance).

    Returns
    -------
    RunFit
        Parts that could not be fitted are ``None``; ``notes`` says why.

    Raises
    ------
    InsufficientDataError, FitError
        From the eta sequence fit, which everything else depends on.
    """
    dd = np.asarray(d, dtype=float).ravel()
    GG = np.asarray(G, dtype=float).ravel()
    ee = np.asarray(eta, dtype=float).ravel()
    if not (dd.shape == GG.shape == ee.shape):
        raise DomainError(f"d, G, eta must have the same length; got {dd.size}, {GG.size}, {ee.size}")
    notes: dict[str, str] = {}
    seq = fit_sequence(dd, ee, eta_err, quantity="eta", units=UNITS_ETA, n_boot=n_boot)
    df, d_end = seq.d_frac.value, seq.d_end.value
    if seq.n_in_drop < 2:
        notes["eta_sequence"] = (
            f"drop not resolved ({seq.n_in_drop} point(s) inside it): l/L and "
            "d_frac are only bounded, see l_over_L_interval and d_frac_interval"
        )

    def attempt(name: str, fn: Callable[[], Any]) -> Any:
        try:
            return fn()
        except TheoryError as exc:
            notes[name] = f"{type(exc).__name__}: {exc}"
            return None

    G_seq = (
        attempt("G_sequence", lambda: fit_sequence(dd, GG, G_err, quantity="G", units=UNITS_G, n_boot=n_boot))
        if fit_G_sequence
        else None
    )
    crit = attempt("eta_critical", lambda: fit_critical(dd, ee, df, eta_err, window=critical_window))
    e_exp = attempt("eta_exponential", lambda: fit_decay(dd, ee, eta_err, d_max=d_end, units=UNITS_ETA))
    g_exp = attempt("G_exponential", lambda: fit_decay(dd, GG, G_err, d_max=d_end, units=UNITS_G))
    e_int = attempt("eta_intact", lambda: fit_intact(dd, ee, eta_err, d_min=df, units=UNITS_ETA))
    g_int = attempt("G_intact", lambda: fit_intact(dd, GG, G_err, d_min=df, units=UNITS_G))
    alpha = attempt("alpha", lambda: fit_maxwell(dd, ee, eta_err))
    a_imp = _implied_alpha(dd, seq, notes)
    tau_int, tau_post = _relaxation_times(dd, GG, ee, df, d_end, notes)
    return RunFit(
        eta_sequence=seq,
        G_sequence=G_seq,
        eta_critical=crit,
        eta_exponential=e_exp,
        G_exponential=g_exp,
        eta_intact=e_int,
        G_intact=g_int,
        alpha=alpha,
        alpha_implied=a_imp,
        tau_intact=tau_int,
        tau_post=tau_post,
        notes=notes,
    )
