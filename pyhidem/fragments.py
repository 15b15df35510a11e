"""Fragment statistics of a run (SPEC.md section 5; the study's Figure 3).

Everything takes plain arrays (positions in m, atom ids, bond id pairs), so it
runs without LAMMPS and without a run folder; :func:`pyhidem.runstats.run_statistics`
reads a run folder and calls these.

What is measured, and the choices made
--------------------------------------
Fragment sizes, n(s)
    Fragments are the connected components of the particle graph through
    *intact* beams (:func:`fragment_labels`, scipy's ``connected_components``);
    a fragment's size s is its particle count. :func:`fragment_area` turns a
    count into a horizontal area, ``s * V_p / H`` with the FCC volume per
    particle ``V_p = d0**3/sqrt(2)`` and the ice thickness H (m^2): the area
    of a full-thickness floe of the same volume. The area scale is a constant
    factor, so it does not change the exponent. n(s) is a probability density
    (1/particle or 1/m^2), :func:`log_binned_pdf`; its tail is fitted by
    maximum likelihood (:func:`fit_power_law`, the ``powerlaw`` package,
    Clauset et al. 2009): exponent alpha in n(s) ~ s^-alpha, its standard
    error, x_min by the Kolmogorov-Smirnov distance, and the log-likelihood
    ratio R against a lognormal with its p-value (R > 0 favours the power law;
    p < 0.1 makes the sign meaningful).
Ridge keels, n(h)
    On a horizontal grid, each cell's draft is the depth below the waterline
    (z = 0) of its deepest particle bottom, ``waterline - min(z - r)``
    (:func:`ice_draft_map`). The keel depth h is the draft minus the level-ice
    draft (default: the median cell draft). ``method='cells'`` takes every
    cell above a threshold; ``method='peaks'`` takes keels along profiles
    (grid rows along x, or columns along y) as local maxima that stand out by
    at least half their depth on both sides (Rayleigh criterion, as in
    sonar keel statistics). n(h) ~ exp(-h/h0) is fitted by maximum likelihood
    for an exponential above the threshold: ``h0 = mean(h - threshold)``,
    standard error ``h0/sqrt(n)`` (:func:`fit_exponential`).
Local strain change, n(de)
    Between two snapshots (~30 s apart), particles are binned by their
    position in the first one; in each cell the horizontal displacement
    gradient ``H = du/dX`` (2x2) is the least-squares fit of ``u = a + H (X -
    Xc)`` over the cell's particles (:func:`cell_strain`). The strain change
    is the Green-Lagrange tensor ``E = (F^T F - I)/2``, ``F = I + H``
    (default; blind to the rigid rotation of floes) or the small-strain
    tensor ``(H + H^T)/2``. The scalar de is the largest shear strain,
    ``sqrt(((Exx - Eyy)/2)^2 + Exy^2)`` (tensor, not engineering, shear);
    dilatation ``Exx + Eyy`` is available too. Its tail gets the same power-law
    fit as n(s).
Fracture-pattern spectrum, P(k)
    Broken beams (break-log x, y) are binned into a density (1/m^2,
    :func:`density_map`); P(k) is the angular average of the 2-D periodogram
    ``|FFT(f - mean f)|^2 dx dy/(Nx Ny)`` over rings of |k| (k in rad/m,
    ``k = 2 pi / wavelength``; P in (1/m^2)^2 m^2 = 1/m^2)
    (:func:`radial_power_spectrum`). With this convention a field of straight
    cracks gives P ~ 1/k, the paper's value. The slope of log P against log k
    is a least-squares line over a stated range (default: 4 fundamental
    wavenumbers ``2 pi/L`` up to half the Nyquist wavenumber ``pi/dx``:
    clear of the domain scale and of the grid) (:func:`fit_spectrum_slope`).
Damage map
    :func:`damage_map`: fraction of the initial beams still intact per cell,
    beams placed at their midpoints (the fraction d of SPEC.md section 1).

Grids are :class:`Grid2D`; maps are (ny, nx) arrays (row = y), NaN where a
cell holds nothing.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import connected_components

__all__ = [
    "Grid2D",
    "bonds_to_index",
    "fragment_labels",
    "fragment_sizes",
    "fragment_area",
    "BinnedPDF",
    "log_binned_pdf",
    "binned_pdf",
    "PowerLawFit",
    "fit_power_law",
    "ExponentialFit",
    "fit_exponential",
    "ice_draft_map",
    "keel_depths",
    "StrainField",
    "cell_strain",
    "common_positions",
    "strain_changes",
    "density_map",
    "radial_power_spectrum",
    "SlopeFit",
    "fit_spectrum_slope",
    "bond_midpoints",
    "damage_map",
    "OBSERVED",
]

#: observed values the study compares with (SPEC.md section 5)
OBSERVED = {
    "size_exponent": 2.2,  # n(s) ~ s^-2.2
    "keel_h0_m": 2.25,  # n(h) ~ exp(-h / 2.25 m)
    "strain_exponent": 2.4,  # n(de) ~ de^-2.4
    "spectrum_slope": -1.0,  # P(k) ~ 1/k
}


# --------------------------------------------------------------------------- helpers
def _finite_scalar(name: str, value, positive: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or (positive and v <= 0):
        raise ValueError(f"{name} must be {'positive and ' if positive else ''}finite, got {value!r}")
    return v


def _points(a, name: str, min_dim: int = 2) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] < min_dim or arr.shape[1] > 3:
        raise ValueError(f"{name} must be an (N, 2) or (N, 3) array of positions in m, got shape {arr.shape}")
    return arr


def _values_1d(a, name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    return arr


# --------------------------------------------------------------------------- grid
@dataclass(frozen=True)
class Grid2D:
    """A regular horizontal grid of cells.

    Cell ``(iy, ix)`` covers ``[x0 + ix*dx, x0 + (ix+1)*dx) x [y0 + iy*dy, ...)``.
    Maps on the grid are ``(ny, nx)`` arrays (row index = y).

    Attributes
    ----------
    x0, y0 : float
        Lower-left corner, m.
    dx, dy : float
        Cell size, m.
    nx, ny : int
        Cell counts.
    """

    x0: float
    y0: float
    dx: float
    dy: float
    nx: int
    ny: int

    def __post_init__(self):
        for n in ("x0", "y0"):
            _finite_scalar(n, getattr(self, n))
        for n in ("dx", "dy"):
            _finite_scalar(n, getattr(self, n), positive=True)
        for n in ("nx", "ny"):
            v = getattr(self, n)
            if int(v) != v or v < 1:
                raise ValueError(f"{n} must be a positive integer, got {v!r}")

    @classmethod
    def from_bounds(
        cls, xmin: float, xmax: float, ymin: float, ymax: float, cell: float, cell_y: float | None = None
    ) -> "Grid2D":
        """Cells of ``cell`` x ``cell_y`` m from ``(xmin, ymin)`` covering up to ``(xmax, ymax)``."""
        dx = _finite_scalar("cell", cell, positive=True)
        dy = dx if cell_y is None else _finite_scalar("cell_y", cell_y, positive=True)
        xmin, xmax = _finite_scalar("xmin", xmin), _finite_scalar("xmax", xmax)
        ymin, ymax = _finite_scalar("ymin", ymin), _finite_scalar("ymax", ymax)
        if xmax < xmin or ymax < ymin:
            raise ValueError(f"bounds: need xmin <= xmax and ymin <= ymax, got x [{xmin}, {xmax}], y [{ymin}, {ymax}]")
        nx = max(1, int(math.ceil((xmax - xmin) / dx - 1e-9)))
        ny = max(1, int(math.ceil((ymax - ymin) / dy - 1e-9)))
        return cls(xmin, ymin, dx, dy, nx, ny)

    @classmethod
    def covering(cls, xy, cell: float, cell_y: float | None = None, pad: float = 0.0) -> "Grid2D":
        """The grid of ``cell``-sized cells over the horizontal extent of points ``xy`` (m).

        The last row/column is widened by a hair so that the extreme points
        fall inside.
        """
        p = _points(xy, "xy")
        if len(p) == 0:
            raise ValueError("xy: no points to cover")
        pad = _finite_scalar("pad", pad)
        lo = p[:, :2].min(axis=0) - pad
        hi = p[:, :2].max(axis=0) + pad
        dx = _finite_scalar("cell", cell, positive=True)
        dy = dx if cell_y is None else _finite_scalar("cell_y", cell_y, positive=True)
        nx = max(1, int(math.floor((hi[0] - lo[0]) / dx)) + 1)
        ny = max(1, int(math.floor((hi[1] - lo[1]) / dy)) + 1)
        return cls(float(lo[0]), float(lo[1]), dx, dy, nx, ny)

    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return (self.ny, self.nx)

    @property
    def size(self) -> int:
        return self.nx * self.ny

    @property
    def cell_area(self) -> float:
        """Area of one cell, m^2."""
        return self.dx * self.dy

    @property
    def x_centres(self) -> np.ndarray:
        """(nx,) cell-centre x, m."""
        return self.x0 + (np.arange(self.nx) + 0.5) * self.dx

    @property
    def y_centres(self) -> np.ndarray:
        """(ny,) cell-centre y, m."""
        return self.y0 + (np.arange(self.ny) + 0.5) * self.dy

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` for ``imshow(..., origin='lower')``, m."""
        return (self.x0, self.x0 + self.nx * self.dx, self.y0, self.y0 + self.ny * self.dy)

    def cell_index(self, xy) -> np.ndarray:
        """Flat cell index ``iy*nx + ix`` of each point; -1 outside the grid or not finite."""
        p = _points(xy, "xy")
        with np.errstate(invalid="ignore"):
            fx = np.floor((p[:, 0] - self.x0) / self.dx)
            fy = np.floor((p[:, 1] - self.y0) / self.dy)
        ok = (fx >= 0) & (fx < self.nx) & (fy >= 0) & (fy < self.ny)
        out = np.full(len(p), -1, dtype=np.int64)
        out[ok] = fy[ok].astype(np.int64) * self.nx + fx[ok].astype(np.int64)
        return out

    def accumulate(self, xy, weights=None) -> np.ndarray:
        """Sum of ``weights`` (default 1) of the points in each cell, (ny, nx)."""
        idx = self.cell_index(xy)
        ok = idx >= 0
        w = None
        if weights is not None:
            w = np.broadcast_to(np.asarray(weights, dtype=np.float64), idx.shape)[ok]
        return np.bincount(idx[ok], weights=w, minlength=self.size).reshape(self.shape).astype(np.float64)


# --------------------------------------------------------------------------- fragments
def _ids_array(ids) -> np.ndarray:
    if np.ndim(ids) == 0:
        n = int(ids)
        if n != ids or n < 0:
            raise ValueError(f"ids must be an atom count or an array of atom ids, got {ids!r}")
        return np.arange(1, n + 1, dtype=np.int64)
    a = np.asarray(ids)
    if a.ndim != 1:
        raise ValueError(f"ids must be one-dimensional, got shape {a.shape}")
    if a.size and not np.issubdtype(a.dtype, np.integer):
        if not np.all(a == np.rint(a)):
            raise ValueError("ids must be integer atom ids")
    a = a.astype(np.int64)
    if np.unique(a).size != a.size:
        raise ValueError("ids: atom ids must be unique")
    return a


def bonds_to_index(bonds, ids) -> np.ndarray:
    """Atom-id pairs to row indices into ``ids``.

    Parameters
    ----------
    bonds : (M, 2) array_like of int
        Atom-id pairs.
    ids : int or (N,) array_like of int
        Atom ids (an int N means ids 1..N).

    Returns
    -------
    (M, 2) ndarray of int64

    Raises
    ------
    ValueError
        If a bond names an id not in ``ids``.
    """
    idarr = _ids_array(ids)
    b = np.asarray(bonds)
    if b.ndim != 2 or b.shape[1] != 2:
        raise ValueError(f"bonds must be an (M, 2) array of atom ids, got shape {b.shape}")
    b = b.astype(np.int64)
    order = np.argsort(idarr, kind="stable")
    sid = idarr[order]
    pos = np.searchsorted(sid, b)
    pos_c = np.minimum(pos, max(len(sid) - 1, 0))
    if len(sid) == 0:
        if b.size:
            raise ValueError("bonds: there are bonds but no atoms (ids is empty)")
        return b.reshape(0, 2)
    bad = sid[pos_c] != b
    if bad.any():
        raise ValueError(f"bonds: atom id {int(b[bad][0])} is not in ids ({int(bad.any(axis=1).sum())} bonds affected)")
    return order[pos_c]


def fragment_labels(bonds, ids) -> tuple[np.ndarray, int]:
    """Label the fragments: connected components through the given (intact) bonds.

    Parameters
    ----------
    bonds : (M, 2) array_like of int
        Intact beams as atom-id pairs (:func:`pyhidem.dumps.intact_bonds`).
    ids : int or (N,) array_like of int
        The atoms (an int N means ids 1..N); an atom without bonds is a
        fragment of one.

    Returns
    -------
    labels : (N,) ndarray of int
        Fragment index of each atom, in the order of ``ids``.
    n_fragments : int
    """
    idarr = _ids_array(ids)
    idx = bonds_to_index(bonds, idarr)
    n = len(idarr)
    g = sparse.coo_matrix((np.ones(len(idx), np.int8), (idx[:, 0], idx[:, 1])), shape=(n, n))
    nc, labels = connected_components(g.tocsr(), directed=False)
    return labels, int(nc)


def fragment_sizes(bonds, ids) -> np.ndarray:
    """Fragment sizes (particle counts), largest first.

    See :func:`fragment_labels` for the arguments. The largest entry is often
    the unbroken remainder of the ice; drop it (``sizes[1:]``) when fitting
    the grinding tail if it is not part of the population.

    Returns
    -------
    (n_fragments,) ndarray of int64
    """
    labels, nc = fragment_labels(bonds, ids)
    return np.sort(np.bincount(labels, minlength=nc).astype(np.int64))[::-1]


def fragment_area(sizes, d0: float, thickness: float) -> np.ndarray:
    """Horizontal area of fragments of ``sizes`` particles, m^2.

    ``area = sizes * (d0**3/sqrt(2)) / thickness``: the FCC volume each
    particle stands for, spread over the full ice thickness.

    Parameters
    ----------
    sizes : array_like
        Particle counts.
    d0 : float
        Particle diameter, m.
    thickness : float
        Ice thickness, m.
    """
    d0 = _finite_scalar("d0", d0, positive=True)
    thickness = _finite_scalar("thickness", thickness, positive=True)
    s = np.asarray(sizes, dtype=np.float64)
    if np.any(s < 0):
        raise ValueError("sizes must be >= 0")
    return s * (d0**3 / math.sqrt(2.0)) / thickness


# --------------------------------------------------------------------------- histograms
@dataclass
class BinnedPDF:
    """A histogram normalised as a probability density.

    Attributes
    ----------
    centres : ndarray
        Bin centres (geometric for log bins), in the unit of the data.
    pdf : ndarray
        ``counts / (n_total * width)``, in 1/(unit of the data).
    counts : ndarray of int
    edges : ndarray
    n_total : int
        Number of values counted (all bins).
    """

    centres: np.ndarray
    pdf: np.ndarray
    counts: np.ndarray
    edges: np.ndarray
    n_total: int


def log_binned_pdf(
    values, n_bins: int = 20, discrete: bool = False, xmin: float | None = None, xmax: float | None = None
) -> BinnedPDF:
    """Log-binned probability density n(x) of positive values.

    Parameters
    ----------
    values : array_like
        Data (values <= 0 or not finite are dropped).
    n_bins : int
        Number of logarithmic bins between xmin and xmax.
    discrete : bool
        Integer data: bin edges rounded to integers, and each bin's width is
        the number of integers it holds.
    xmin, xmax : float, optional
        Range; default the data's.

    Returns
    -------
    BinnedPDF
    """
    v = _values_1d(values, "values")
    v = v[np.isfinite(v) & (v > 0)]
    if int(n_bins) != n_bins or n_bins < 1:
        raise ValueError(f"n_bins must be a positive integer, got {n_bins!r}")
    if v.size == 0:
        e = np.array([1.0, 10.0])
        return BinnedPDF(np.sqrt(e[:-1] * e[1:]), np.zeros(1), np.zeros(1, np.int64), e, 0)
    lo = v.min() if xmin is None else _finite_scalar("xmin", xmin, positive=True)
    hi = v.max() if xmax is None else _finite_scalar("xmax", xmax, positive=True)
    if hi < lo:
        raise ValueError(f"xmax ({hi}) < xmin ({lo})")
    if discrete:
        lo_i, hi_i = int(math.floor(lo)), int(math.floor(hi))
        e = np.unique(np.floor(np.logspace(math.log10(lo_i), math.log10(hi_i + 1), n_bins + 1)))
        e[-1] = hi_i + 1
        e = np.unique(e)
        if e.size < 2:
            e = np.array([lo_i, lo_i + 1.0])
        counts = np.histogram(np.floor(v), bins=e - 0.5)[0]
        width = np.diff(e)
        centres = np.sqrt(e[:-1] * (e[1:] - 1))
    else:
        if hi == lo:
            e = np.array([lo / 1.01, hi * 1.01])
        else:
            e = np.logspace(math.log10(lo), math.log10(hi), n_bins + 1)
            e[0], e[-1] = lo, hi
        counts = np.histogram(v, bins=e)[0]
        width = np.diff(e)
        centres = np.sqrt(e[:-1] * e[1:])
    n = int(v.size)
    return BinnedPDF(centres, counts / (n * width), counts.astype(np.int64), e, n)


def binned_pdf(values, bins=20, range: tuple[float, float] | None = None) -> BinnedPDF:
    """Linear-bin probability density (for n(h)); arguments as ``numpy.histogram``."""
    v = _values_1d(values, "values")
    v = v[np.isfinite(v)]
    counts, e = np.histogram(v, bins=bins, range=range)
    n = max(int(v.size), 1)
    return BinnedPDF(0.5 * (e[:-1] + e[1:]), counts / (n * np.diff(e)), counts.astype(np.int64), e, int(v.size))


# --------------------------------------------------------------------------- fits
@dataclass
class PowerLawFit:
    """Maximum-likelihood power-law tail n(x) ~ x^-alpha for x >= xmin.

    Attributes
    ----------
    alpha : float
        Exponent (positive; n(x) ~ x^-alpha).
    sigma : float
        Standard error of alpha.
    xmin : float
        Start of the tail, in the unit of the data.
    xmax : float or None
        Upper cut, if one was given.
    n_tail, n : int
        Values in the tail, values fitted in all (positive, finite).
    discrete : bool
    D : float
        Kolmogorov-Smirnov distance of the tail fit.
    R_lognormal, p_lognormal : float
        Log-likelihood ratio of power law over lognormal on the tail (> 0:
        power law favoured) and its significance.
    unit : str
        Unit of x, for tables and labels.
    notes : list of str
        Warnings raised while fitting.
    """

    alpha: float
    sigma: float
    xmin: float
    xmax: float | None
    n_tail: int
    n: int
    discrete: bool
    D: float
    R_lognormal: float = float("nan")
    p_lognormal: float = float("nan")
    unit: str = ""
    notes: list = field(default_factory=list)

    def pdf(self, x) -> np.ndarray:
        """The fitted density at ``x``, normalised over all ``n`` values
        (so it overlays :func:`log_binned_pdf` of the same data); 0 below xmin.
        """
        x = np.asarray(x, dtype=np.float64)
        frac = self.n_tail / self.n if self.n else 0.0
        a, xm = self.alpha, self.xmin
        with np.errstate(divide="ignore", invalid="ignore"):
            if self.discrete:
                from scipy.special import zeta

                y = frac * np.power(x, -a) / zeta(a, xm)
            else:
                y = frac * (a - 1.0) / xm * np.power(x / xm, -a)
        y = np.where(x >= xm, y, 0.0)
        if self.xmax is not None:
            y = np.where(x <= self.xmax, y, 0.0)
        return y

    def to_dict(self) -> dict:
        return asdict(self)

    def describe(self) -> str:
        u = f" {self.unit}" if self.unit else ""
        return (
            f"alpha = {self.alpha:.3f} +- {self.sigma:.3f} (n(x) ~ x^-alpha), "
            f"x_min = {self.xmin:.4g}{u}, {self.n_tail} of {self.n} in the tail, "
            f"R(power law / lognormal) = {self.R_lognormal:.3g}, p = {self.p_lognormal:.3g}"
        )


def _ks_scan_continuous(x: np.ndarray, candidates: np.ndarray, min_tail: int) -> float:
    """xmin minimising the KS distance of the continuous MLE fit (Clauset et al.)."""
    xs = np.sort(x)
    n = xs.size
    logx = np.log(xs)
    csum = np.concatenate([np.cumsum(logx[::-1])[::-1], [0.0]])  # sum of log x from index i
    best, best_d = float(candidates[0]), math.inf
    for c in candidates:
        i = int(np.searchsorted(xs, c, side="left"))
        m = n - i
        if m < min_tail:
            break
        s = csum[i] - m * math.log(c)
        if s <= 0:
            continue
        a = 1.0 + m / s
        tail = xs[i:]
        model = 1.0 - (tail / c) ** (1.0 - a)
        emp_hi = np.arange(1, m + 1) / m
        emp_lo = np.arange(0, m) / m
        d = max(np.max(np.abs(emp_hi - model)), np.max(np.abs(model - emp_lo)))
        if d < best_d:
            best, best_d = float(c), d
    return best


def fit_power_law(
    data,
    *,
    discrete: bool = False,
    xmin: float | None = None,
    xmax: float | None = None,
    compare: bool = True,
    unit: str = "",
    max_candidates: int = 400,
    min_tail: int = 10,
    alpha_range: tuple[float, float] = (1.0, 10.0),
) -> PowerLawFit:
    """Maximum-likelihood power-law fit of a distribution's tail (``powerlaw`` package).

    Parameters
    ----------
    data : array_like
        Samples (fragment sizes, strain changes ...); values <= 0 and
        non-finite values are dropped.
    discrete : bool
        Integer-valued data (particle counts).
    xmin : float, optional
        Fixed start of the tail; default: chosen by the smallest
        Kolmogorov-Smirnov distance. For continuous data with more than
        ``max_candidates`` distinct values, the scan is over that many
        quantiles (fast, same criterion) instead of every value.
    xmax : float, optional
        Upper cut.
    compare : bool
        Also compute the log-likelihood ratio against a lognormal.
    unit : str
        Unit of the data, carried into the result for tables.
    max_candidates : int
        See ``xmin``.
    min_tail : int
        Fewest values kept in the tail when scanning for xmin.
    alpha_range : (float, float)
        Bounds of the exponent in the likelihood maximisation. (powerlaw 2.0
        bounds alpha to [0, 3] by default, which silently caps steep tails at
        3; we pass these bounds instead.)

    Returns
    -------
    PowerLawFit

    Raises
    ------
    ValueError
        If fewer than ``min_tail`` usable values remain.
    """
    import powerlaw

    x = _values_1d(data, "data")
    x = x[np.isfinite(x) & (x > 0)]
    if xmax is not None:
        xmax = _finite_scalar("xmax", xmax, positive=True)
        x_in = x[x <= xmax]
    else:
        x_in = x
    if x_in.size < max(min_tail, 2):
        raise ValueError(
            f"data: {x_in.size} positive finite values, need at least {max(min_tail, 2)} for a power-law fit"
        )
    if discrete and not np.all(x == np.rint(x)):
        raise ValueError("data: discrete=True needs integer values")
    lo_a, hi_a = (float(v) for v in alpha_range)
    if not (1.0 <= lo_a < hi_a):
        raise ValueError(f"alpha_range must be (lo, hi) with 1 <= lo < hi, got {alpha_range!r}")
    pr = {"alpha": [lo_a, hi_a]}
    notes: list = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if xmin is None:
            uniq = np.unique(x_in)
            if not discrete and uniq.size > max_candidates:
                q = np.quantile(x_in, np.linspace(0.0, 1.0 - min_tail / x_in.size, max_candidates))
                cand = np.unique(q)
                xmin_use = _ks_scan_continuous(x_in, cand, min_tail)
            else:
                if uniq.size < 3:
                    raise ValueError(f"data: {uniq.size} distinct values, too few to choose x_min (give xmin)")
                # keep at least min_tail values in the tail
                top = float(np.sort(x_in)[-min_tail])
                rng = (float(uniq[0]), top if top > uniq[0] else float(uniq[1]))
                fit0 = powerlaw.Fit(x, discrete=discrete, xmin=rng, xmax=xmax, verbose=0, parameter_ranges=pr)
                xmin_use = float(fit0.xmin)
                if not math.isfinite(xmin_use):
                    raise ValueError("data: powerlaw found no usable x_min")
        else:
            xmin_use = _finite_scalar("xmin", xmin, positive=True)
        fit = powerlaw.Fit(x, discrete=discrete, xmin=xmin_use, xmax=xmax, verbose=0, parameter_ranges=pr)
        pl = fit.power_law
        alpha, D = float(pl.alpha), float(pl.D)
        sigma = float(getattr(pl, "standard_err", None) if hasattr(pl, "standard_err") else pl.sigma)
        R = p = float("nan")
        if compare:
            try:
                R, p = fit.distribution_compare("power_law", "lognormal")
                R, p = float(R), float(p)
            except Exception as exc:  # a failed lognormal fit should not kill the power law
                notes.append(f"lognormal comparison failed: {exc}")
    notes += sorted({str(w.message) for w in caught if "standard_err" not in str(w.message)})
    n_tail = int(np.sum((x_in >= xmin_use)))
    return PowerLawFit(
        alpha=alpha,
        sigma=sigma,
        xmin=float(xmin_use),
        xmax=xmax,
        n_tail=n_tail,
        n=int(x_in.size),
        discrete=bool(discrete),
        D=D,
        R_lognormal=R,
        p_lognormal=p,
        unit=unit,
        notes=notes,
    )


@dataclass
class ExponentialFit:
    """Maximum-likelihood exponential tail n(h) ~ exp(-h/h0) for h >= threshold.

    Attributes
    ----------
    h0 : float
        Decay length, in the unit of the data (m for keel depths).
    sigma : float
        Standard error of h0 (``h0/sqrt(n)``).
    threshold : float
    n : int
        Values at or above the threshold.
    n_total : int
        All finite values given.
    unit : str
    """

    h0: float
    sigma: float
    threshold: float
    n: int
    n_total: int
    unit: str = "m"

    def pdf(self, h) -> np.ndarray:
        """Fitted density at ``h``, normalised over all ``n_total`` values; 0 below the threshold."""
        h = np.asarray(h, dtype=np.float64)
        frac = self.n / self.n_total if self.n_total else 0.0
        y = frac / self.h0 * np.exp(-(h - self.threshold) / self.h0)
        return np.where(h >= self.threshold, y, 0.0)

    def to_dict(self) -> dict:
        return asdict(self)

    def describe(self) -> str:
        u = f" {self.unit}" if self.unit else ""
        return (
            f"h0 = {self.h0:.4g} +- {self.sigma:.2g}{u} (n(h) ~ exp(-h/h0)), "
            f"threshold {self.threshold:.4g}{u}, {self.n} of {self.n_total} values"
        )


def fit_exponential(values, threshold: float = 0.0, unit: str = "m") -> ExponentialFit:
    """Maximum-likelihood decay length of an exponential tail.

    For ``h >= threshold``, ``p(h) = exp(-(h - threshold)/h0)/h0`` has the
    MLE ``h0 = mean(h - threshold)`` and standard error ``h0/sqrt(n)``.

    Parameters
    ----------
    values : array_like
        Samples (keel depths, m).
    threshold : float
        Lower cut (same unit).
    unit : str

    Returns
    -------
    ExponentialFit

    Raises
    ------
    ValueError
        If fewer than 2 values reach the threshold.
    """
    v = _values_1d(values, "values")
    v = v[np.isfinite(v)]
    t = _finite_scalar("threshold", threshold)
    tail = v[v >= t] - t
    if tail.size < 2:
        raise ValueError(f"values: {tail.size} values >= threshold {t}, need at least 2")
    h0 = float(tail.mean())
    if h0 <= 0:
        raise ValueError("values: all values equal the threshold; h0 would be 0")
    return ExponentialFit(
        h0=h0, sigma=h0 / math.sqrt(tail.size), threshold=t, n=int(tail.size), n_total=int(v.size), unit=unit
    )


# --------------------------------------------------------------------------- keels
def ice_draft_map(positions, radius, grid: Grid2D, waterline: float = 0.0) -> np.ndarray:
    """Deepest ice bottom below the waterline per grid cell, m.

    Parameters
    ----------
    positions : (N, 3) array_like
        Particle centres, m (z up).
    radius : float or (N,) array_like
        Particle radii, m (``d0/2``).
    grid : Grid2D
    waterline : float
        Water level z, m.

    Returns
    -------
    (ny, nx) ndarray
        ``max(waterline - (z - r))`` over the cell's particles (positive below
        the water); NaN for an empty cell.
    """
    p = np.asarray(positions, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"positions must be an (N, 3) array in m, got shape {p.shape}")
    r = np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(p),))
    if np.any(~np.isfinite(r)) or np.any(r < 0):
        raise ValueError("radius must be finite and >= 0 (m)")
    if not isinstance(grid, Grid2D):
        raise ValueError(f"grid must be a Grid2D, got {type(grid).__name__}")
    wl = _finite_scalar("waterline", waterline)
    idx = grid.cell_index(p[:, :2])
    ok = (idx >= 0) & np.isfinite(p[:, 2])
    depth = wl - (p[ok, 2] - r[ok])
    out = np.full(grid.size, -np.inf)
    np.maximum.at(out, idx[ok], depth)
    out[~np.isfinite(out)] = np.nan
    return out.reshape(grid.shape)


def keel_depths(
    draft, level_draft: float | None = None, threshold: float = 0.0, method: str = "cells", axis: str = "x"
) -> np.ndarray:
    """Keel depths below the level ice from a draft map, m.

    Parameters
    ----------
    draft : (ny, nx) array_like
        From :func:`ice_draft_map` (m; NaN = no ice).
    level_draft : float, optional
        Draft of level ice, m; default the median of the finite cell drafts.
    threshold : float
        Keep keels deeper than this below the level ice, m.
    method : {'cells', 'peaks'}
        ``'cells'``: every cell's excess draft above ``threshold``.
        ``'peaks'``: along each profile, local maxima of the excess draft
        above ``threshold`` whose prominence is at least half their depth
        (the profile drops to half the keel depth on both sides).
    axis : {'x', 'y'}
        Profile direction for ``'peaks'`` (grid rows along x, or columns).

    Returns
    -------
    ndarray
        Keel depths h = draft - level_draft, m (> threshold).
    """
    d = np.asarray(draft, dtype=np.float64)
    if d.ndim != 2:
        raise ValueError(f"draft must be a 2-D (ny, nx) map, got shape {d.shape}")
    fin = np.isfinite(d)
    if not fin.any():
        return np.zeros(0)
    lev = float(np.median(d[fin])) if level_draft is None else _finite_scalar("level_draft", level_draft)
    thr = _finite_scalar("threshold", threshold)
    h = d - lev
    if method == "cells":
        v = h[fin]
        return v[v > thr]
    if method != "peaks":
        raise ValueError(f"method must be 'cells' or 'peaks', got {method!r}")
    if axis not in ("x", "y"):
        raise ValueError(f"axis must be 'x' or 'y', got {axis!r}")
    from scipy.signal import find_peaks, peak_prominences

    prof = np.where(fin, h, 0.0)
    if axis == "y":
        prof = prof.T
    out = []
    for row in prof:
        # pad so a keel at the end of a profile is bounded by level ice
        r = np.concatenate([[0.0], np.maximum(row, 0.0), [0.0]])
        pk, _ = find_peaks(r, height=thr if thr > 0 else None)
        if pk.size == 0:
            continue
        prom = peak_prominences(r, pk)[0]
        sel = (prom >= 0.5 * r[pk]) & (r[pk] > thr)
        out.append(r[pk[sel]])
    return np.concatenate(out) if out else np.zeros(0)


# --------------------------------------------------------------------------- strain
@dataclass
class StrainField:
    """Horizontal strain change per grid cell between two snapshots.

    Attributes
    ----------
    grid : Grid2D
    exx, eyy, exy : (ny, nx) ndarray
        Strain tensor components (dimensionless; ``exy`` is the tensor
        component, half the engineering shear). NaN where a cell has too few
        particles or they are collinear.
    rotation : (ny, nx) ndarray
        Rigid rotation about z, rad (counter-clockwise positive).
    grad : (ny, nx, 2, 2) ndarray
        Displacement gradient ``du_i/dX_j``.
    count : (ny, nx) ndarray of int
        Particles per cell.
    measure : str
        ``'green'`` (Green-Lagrange) or ``'small'``.
    """

    grid: Grid2D
    exx: np.ndarray
    eyy: np.ndarray
    exy: np.ndarray
    rotation: np.ndarray
    grad: np.ndarray
    count: np.ndarray
    measure: str

    @property
    def dilatation(self) -> np.ndarray:
        """Areal strain ``exx + eyy`` (dimensionless)."""
        return self.exx + self.eyy

    @property
    def shear(self) -> np.ndarray:
        """Largest shear strain ``sqrt(((exx - eyy)/2)^2 + exy^2)`` (dimensionless)."""
        return np.hypot(0.5 * (self.exx - self.eyy), self.exy)

    @property
    def principal(self) -> tuple[np.ndarray, np.ndarray]:
        """Principal strains (e1 >= e2)."""
        m, s = 0.5 * (self.exx + self.eyy), self.shear
        return m + s, m - s


def common_positions(ids0, pos0, ids1, pos1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions of the atoms present in both snapshots, matched by id.

    Parameters
    ----------
    ids0, ids1 : (N0,), (N1,) array_like of int
    pos0, pos1 : (N0, d), (N1, d) array_like
        Positions, m.

    Returns
    -------
    ids : (K,) ndarray
        Common ids, sorted.
    p0, p1 : (K, d) ndarray
    """
    i0, i1 = _ids_array(ids0), _ids_array(ids1)
    p0, p1 = np.asarray(pos0, dtype=np.float64), np.asarray(pos1, dtype=np.float64)
    if p0.shape[0] != i0.size:
        raise ValueError(f"pos0 has {p0.shape[0]} rows, ids0 {i0.size}")
    if p1.shape[0] != i1.size:
        raise ValueError(f"pos1 has {p1.shape[0]} rows, ids1 {i1.size}")
    common, a, b = np.intersect1d(i0, i1, assume_unique=True, return_indices=True)
    return common, p0[a], p1[b]


def cell_strain(x0, x1, grid: Grid2D | float, *, measure: str = "green", min_particles: int = 3) -> StrainField:
    """Strain change per cell from the displacements between two snapshots.

    Parameters
    ----------
    x0, x1 : (N, 2) or (N, 3) array_like
        Positions of the same particles (same row order) at the start and end
        of the window, m. Only x, y are used.
    grid : Grid2D or float
        The grid, or a cell size in m (grid over ``x0``).
    measure : {'green', 'small'}
        Green-Lagrange ``(F^T F - I)/2`` or small strain ``(H + H^T)/2``.
    min_particles : int
        Fewest particles for a cell's fit (>= 3).

    Returns
    -------
    StrainField
    """
    a = _points(x0, "x0")
    b = _points(x1, "x1")
    if a.shape != b.shape:
        raise ValueError(f"x0 and x1 must have the same shape, got {a.shape} and {b.shape}")
    if measure not in ("green", "small"):
        raise ValueError(f"measure must be 'green' or 'small', got {measure!r}")
    if int(min_particles) != min_particles or min_particles < 3:
        raise ValueError(f"min_particles must be an integer >= 3, got {min_particles!r}")
    if not isinstance(grid, Grid2D):
        grid = Grid2D.covering(a, grid)
    X = a[:, :2]
    U = b[:, :2] - X
    idx = grid.cell_index(X)
    ok = (idx >= 0) & np.all(np.isfinite(U), axis=1)
    idx, X, U = idx[ok], X[ok], U[ok]
    nc = grid.size
    n = np.bincount(idx, minlength=nc).astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        mX = np.column_stack([np.bincount(idx, X[:, k], nc) for k in range(2)]) / n[:, None]
        mU = np.column_stack([np.bincount(idx, U[:, k], nc) for k in range(2)]) / n[:, None]
    dX = X - mX[idx]
    dU = U - mU[idx]
    A = np.empty((nc, 2, 2))
    B = np.empty((nc, 2, 2))
    for i in range(2):
        for j in range(2):
            A[:, i, j] = np.bincount(idx, dX[:, i] * dX[:, j], nc)
            B[:, i, j] = np.bincount(idx, dU[:, i] * dX[:, j], nc)
    det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
    tr = A[:, 0, 0] + A[:, 1, 1]
    good = (n >= min_particles) & (det > 1e-8 * tr**2) & (tr > 0)
    inv = np.full_like(A, np.nan)
    dg = det[good]
    inv[good, 0, 0] = A[good, 1, 1] / dg
    inv[good, 1, 1] = A[good, 0, 0] / dg
    inv[good, 0, 1] = -A[good, 0, 1] / dg
    inv[good, 1, 0] = -A[good, 1, 0] / dg
    H = np.einsum("cik,ckj->cij", B, inv)
    H[~good] = np.nan
    hxx, hxy, hyx, hyy = H[:, 0, 0], H[:, 0, 1], H[:, 1, 0], H[:, 1, 1]
    if measure == "small":
        exx, eyy, exy = hxx, hyy, 0.5 * (hxy + hyx)
        rot = 0.5 * (hyx - hxy)
    else:
        exx = hxx + 0.5 * (hxx**2 + hyx**2)
        eyy = hyy + 0.5 * (hxy**2 + hyy**2)
        exy = 0.5 * (hxy + hyx) + 0.5 * (hxx * hxy + hyx * hyy)
        rot = np.arctan2(hyx - hxy, 2.0 + hxx + hyy)
    sh = grid.shape
    return StrainField(
        grid=grid,
        exx=exx.reshape(sh),
        eyy=eyy.reshape(sh),
        exy=exy.reshape(sh),
        rotation=rot.reshape(sh),
        grad=H.reshape(sh + (2, 2)),
        count=n.astype(np.int64).reshape(sh),
        measure=measure,
    )


def strain_changes(field: StrainField, quantity: str = "shear") -> np.ndarray:
    """Finite per-cell strain changes as a 1-D array (for n(de)).

    Parameters
    ----------
    field : StrainField
    quantity : {'shear', 'dilatation', 'e1'}
        Largest shear strain, ``|exx + eyy|``, or ``|e1|`` (largest principal
        strain magnitude). Dimensionless.
    """
    if not isinstance(field, StrainField):
        raise ValueError(f"field must be a StrainField, got {type(field).__name__}")
    if quantity == "shear":
        v = field.shear
    elif quantity == "dilatation":
        v = np.abs(field.dilatation)
    elif quantity == "e1":
        e1, e2 = field.principal
        v = np.maximum(np.abs(e1), np.abs(e2))
    else:
        raise ValueError(f"quantity must be 'shear', 'dilatation' or 'e1', got {quantity!r}")
    v = v.ravel()
    return v[np.isfinite(v)]


# --------------------------------------------------------------------------- spectrum
def density_map(x, y, grid: Grid2D, weights=None) -> np.ndarray:
    """Number (or weight) density of points per cell, 1/m^2 (e.g. broken beams)."""
    xa, ya = _values_1d(x, "x"), _values_1d(y, "y")
    if xa.shape != ya.shape:
        raise ValueError(f"x and y must have the same length, got {xa.size} and {ya.size}")
    if not isinstance(grid, Grid2D):
        raise ValueError(f"grid must be a Grid2D, got {type(grid).__name__}")
    return grid.accumulate(np.column_stack([xa, ya]), weights) / grid.cell_area


def radial_power_spectrum(
    field, dx: float, dy: float | None = None, *, window: str | None = None, bins: str = "log", n_bins: int = 30
) -> tuple[np.ndarray, np.ndarray]:
    """Angularly averaged 2-D power spectrum P(k) of a gridded field.

    Parameters
    ----------
    field : (ny, nx) array_like
        The field (e.g. broken-beam density, 1/m^2); NaN counts as 0.
    dx, dy : float
        Cell size, m (``dy`` defaults to ``dx``).
    window : {None, 'hann'}
        Taper applied before the FFT (for a non-periodic domain); the
        spectrum is rescaled by the window's mean square.
    bins : {'log', 'linear'}
        Ring edges: ``n_bins`` logarithmic from the fundamental ``dk`` to the
        Nyquist wavenumber, or rings of width ``dk`` (``n_bins`` ignored).
    n_bins : int

    Returns
    -------
    k : ndarray
        Mean |k| of each non-empty ring, rad/m (``k = 2 pi/wavelength``).
    P : ndarray
        Mean of ``|FFT(f - mean)|^2 dx dy/(nx ny)`` over the ring, in
        [field]^2 m^2 (1/m^2 for a density in 1/m^2). Sum over all
        wavevectors of P dkx dky/(2 pi)^2 is the variance of the field.
    """
    f = np.array(field, dtype=np.float64)
    if f.ndim != 2 or min(f.shape) < 4:
        raise ValueError(f"field must be a 2-D array of at least 4 x 4 cells, got shape {f.shape}")
    dx = _finite_scalar("dx", dx, positive=True)
    dy = dx if dy is None else _finite_scalar("dy", dy, positive=True)
    ny, nx = f.shape
    f[~np.isfinite(f)] = 0.0
    f -= f.mean()
    if window is not None:
        if window != "hann":
            raise ValueError(f"window must be None or 'hann', got {window!r}")
        w = np.outer(np.hanning(ny), np.hanning(nx))
        f = f * w / math.sqrt(np.mean(w**2))
    F = np.fft.fft2(f)
    P2 = (np.abs(F) ** 2) * dx * dy / (nx * ny)
    kx = 2 * np.pi * np.fft.fftfreq(nx, d=dx)
    ky = 2 * np.pi * np.fft.fftfreq(ny, d=dy)
    K = np.hypot(ky[:, None], kx[None, :]).ravel()
    P2 = P2.ravel()
    dk = max(2 * np.pi / (nx * dx), 2 * np.pi / (ny * dy))
    knyq = min(np.pi / dx, np.pi / dy)
    if bins == "linear":
        edges = (np.arange(0, int(knyq / dk) + 1) + 0.5) * dk
    elif bins == "log":
        if int(n_bins) != n_bins or n_bins < 2:
            raise ValueError(f"n_bins must be an integer >= 2, got {n_bins!r}")
        edges = np.logspace(math.log10(0.5 * dk), math.log10(knyq), int(n_bins) + 1)
    else:
        raise ValueError(f"bins must be 'log' or 'linear', got {bins!r}")
    sel = (K > 0) & (K >= edges[0]) & (K < edges[-1])
    which = np.searchsorted(edges, K[sel], side="right") - 1
    nb = len(edges) - 1
    cnt = np.bincount(which, minlength=nb)
    ksum = np.bincount(which, K[sel], nb)
    psum = np.bincount(which, P2[sel], nb)
    ne = cnt > 0
    return ksum[ne] / cnt[ne], psum[ne] / cnt[ne]


@dataclass
class SlopeFit:
    """Least-squares line through log10 P against log10 k.

    Attributes
    ----------
    slope : float
        d log P / d log k (the paper's 1/k is -1).
    stderr : float
        Standard error of the slope (from the regression residuals).
    intercept : float
        log10 P at k = 1 rad/m.
    kmin, kmax : float
        Wavenumber range fitted, rad/m.
    n : int
        Spectrum points in the range.
    """

    slope: float
    stderr: float
    intercept: float
    kmin: float
    kmax: float
    n: int

    def __call__(self, k) -> np.ndarray:
        """The fitted P at ``k`` (rad/m)."""
        return 10.0 ** (self.intercept + self.slope * np.log10(np.asarray(k, dtype=np.float64)))

    def to_dict(self) -> dict:
        return asdict(self)

    def describe(self) -> str:
        return (
            f"slope d log P/d log k = {self.slope:.3f} +- {self.stderr:.3f} over "
            f"k = {self.kmin:.3g} .. {self.kmax:.3g} rad/m ({self.n} points)"
        )


def fit_spectrum_slope(
    k,
    P,
    kmin: float | None = None,
    kmax: float | None = None,
    *,
    dk: float | None = None,
    k_nyquist: float | None = None,
) -> SlopeFit:
    """Slope of log P(k) against log k over a wavenumber range.

    Parameters
    ----------
    k, P : array_like
        From :func:`radial_power_spectrum` (rad/m; any unit for P).
    kmin, kmax : float, optional
        Range, rad/m. Defaults: ``4 * dk`` and ``0.5 * k_nyquist``, where
        ``dk`` (fundamental) and ``k_nyquist`` default to ``min(k)`` and
        ``max(k)``.
    dk, k_nyquist : float, optional
        See above.

    Returns
    -------
    SlopeFit
    """
    from scipy import stats

    ka, Pa = _values_1d(k, "k"), _values_1d(P, "P")
    if ka.shape != Pa.shape:
        raise ValueError(f"k and P must have the same length, got {ka.size} and {Pa.size}")
    ok = np.isfinite(ka) & np.isfinite(Pa) & (ka > 0) & (Pa > 0)
    if ok.sum() < 3:
        raise ValueError("k, P: fewer than 3 positive points")
    dk = float(ka[ok].min()) if dk is None else _finite_scalar("dk", dk, positive=True)
    kn = float(ka[ok].max()) if k_nyquist is None else _finite_scalar("k_nyquist", k_nyquist, positive=True)
    lo = 4.0 * dk if kmin is None else _finite_scalar("kmin", kmin, positive=True)
    hi = 0.5 * kn if kmax is None else _finite_scalar("kmax", kmax, positive=True)
    if hi <= lo:
        raise ValueError(f"kmax ({hi:.4g} rad/m) must exceed kmin ({lo:.4g} rad/m)")
    sel = ok & (ka >= lo) & (ka <= hi)
    if sel.sum() < 3:
        raise ValueError(f"k: fewer than 3 spectrum points in [{lo:.4g}, {hi:.4g}] rad/m")
    r = stats.linregress(np.log10(ka[sel]), np.log10(Pa[sel]))
    return SlopeFit(
        slope=float(r.slope), stderr=float(r.stderr), intercept=float(r.intercept), kmin=lo, kmax=hi, n=int(sel.sum())
    )


# --------------------------------------------------------------------------- damage
def bond_midpoints(positions, ids, bonds) -> np.ndarray:
    """Midpoints of bonds, m.

    Parameters
    ----------
    positions : (N, d) array_like
        Positions of the atoms ``ids``, m.
    ids : int or (N,) array_like of int
    bonds : (M, 2) array_like of int
        Atom-id pairs.

    Returns
    -------
    (M, d) ndarray
    """
    p = np.asarray(positions, dtype=np.float64)
    idarr = _ids_array(ids)
    if p.ndim != 2 or p.shape[0] != idarr.size:
        raise ValueError(f"positions must be (N, d) with N = len(ids) = {idarr.size}, got shape {p.shape}")
    ix = bonds_to_index(bonds, idarr)
    return 0.5 * (p[ix[:, 0]] + p[ix[:, 1]])


def damage_map(positions, ids, bonds, intact, grid: Grid2D) -> np.ndarray:
    """Fraction of beams intact per cell (damage d of SPEC.md: 1 intact, 0 broken).

    Beams left out of the data file from the start (porosity) are not in
    ``bonds`` and so not counted here; with porosity p the map reads about
    ``d / (1 - p)`` of the deck's ``v_damage``.

    Parameters
    ----------
    positions : (N, 2|3) array_like
        Atom positions, m (where the beams are placed: their midpoints).
    ids : int or (N,) array_like of int
    bonds : (M, 2) array_like of int
        All beams of the initial lattice (atom-id pairs).
    intact : (M,) array_like of bool
        Which are still intact (:func:`pyhidem.dumps.intact_mask`).
    grid : Grid2D

    Returns
    -------
    (ny, nx) ndarray
        Intact / all beams with a midpoint in the cell; NaN for a cell with
        no beam.
    """
    if not isinstance(grid, Grid2D):
        raise ValueError(f"grid must be a Grid2D, got {type(grid).__name__}")
    ok = np.asarray(intact)
    b = np.asarray(bonds)
    if ok.shape != (len(b),):
        raise ValueError(f"intact must be a boolean array of one entry per bond ({len(b)}), got shape {ok.shape}")
    mid = bond_midpoints(positions, ids, b)[:, :2]
    total = grid.accumulate(mid)
    kept = grid.accumulate(mid, ok.astype(np.float64))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, kept / total, np.nan)
