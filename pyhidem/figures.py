"""Figures of the fragment statistics: the study's Figure 3 and damage/strain maps.

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas
(no pyplot state, no display needed) and saved as PNG. Axes carry SI units.

* :func:`figure3` -- four panels n(s), n(h), n(de), P(k), each with its
  maximum-likelihood (or least-squares) fit and the observed law of SPEC.md
  section 5 (:data:`pyhidem.fragments.OBSERVED`) drawn through the fit for
  comparison. n(s), n(de), P(k) on log-log axes; n(h) on a log density axis
  against linear depth, where an exponential is a straight line.
* :func:`damage_map_figure` -- fraction of intact beams per cell (Fig. 2c).
* :func:`strain_map_figure` -- a strain-change map (Fig. 2d): tension cracks
  show as narrow lines, shear bands as broad diagonal bands.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from .fragments import (
    OBSERVED,
    ExponentialFit,
    Grid2D,
    PowerLawFit,
    SlopeFit,
    StrainField,
    binned_pdf,
    fit_exponential,
    fit_power_law,
    fit_spectrum_slope,
    log_binned_pdf,
)
from .theory import RunFit, TheoryError, fit_run

__all__ = ["statistics_figures", "figure3", "figure4", "NoFit", "damage_map_figure", "strain_map_figure"]

_FIT_STYLE = dict(color="C3", lw=2.0)
_OBS_STYLE = dict(color="k", lw=1.5, ls="--")


def _new_figure(figsize) -> Figure:
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path, dpi: int) -> None:
    if path is not None:
        p = Path(path)
        if p.parent and not p.parent.exists():
            raise ValueError(f"path: folder {str(p.parent)!r} does not exist")
        fig.savefig(p, dpi=dpi)


def _no_data(ax, what: str) -> None:
    ax.text(0.5, 0.5, f"no {what}", transform=ax.transAxes, ha="center", va="center", color="0.4")


def _note(ax, text: str) -> None:
    ax.text(
        0.03,
        0.03,
        text,
        transform=ax.transAxes,
        ha="left",
        va="bottom",
        fontsize=7.5,
        color="0.2",
        bbox=dict(fc="white", ec="0.8", alpha=0.85, pad=2.0),
    )


def _power_panel(
    ax,
    data,
    fit,
    discrete: bool,
    unit_label: str,
    var: str,
    what: str,
    obs_alpha: float,
    n_bins: int,
    compare: bool,
    fit_unit: str,
):
    v = np.asarray(data, dtype=np.float64) if data is not None else np.zeros(0)
    v = v[np.isfinite(v) & (v > 0)]
    if v.size == 0:
        _no_data(ax, what)
        return None
    h = log_binned_pdf(v, n_bins=n_bins, discrete=discrete)
    nz = h.pdf > 0
    ax.loglog(h.centres[nz], h.pdf[nz], "o", ms=4, color="C0", label="model")
    if fit is None:
        try:
            fit = fit_power_law(v, discrete=discrete, compare=compare, unit=fit_unit)
        except ValueError as exc:
            _note(ax, f"no fit: {exc}")
            fit = None
    if fit is not None and math.isfinite(fit.alpha):
        hi = v.max() if fit.xmax is None else fit.xmax
        xs = np.logspace(math.log10(fit.xmin), math.log10(max(hi, fit.xmin * 1.01)), 100)
        xs[0], xs[-1] = fit.xmin, max(hi, fit.xmin * 1.01)
        ys = fit.pdf(xs)
        ax.loglog(xs, ys, **_FIT_STYLE, label=f"fit ${var}^{{-{fit.alpha:.2f}\\pm{fit.sigma:.2f}}}$")
        # observed law through the fit at the geometric middle of the tail
        xm = math.sqrt(fit.xmin * max(hi, fit.xmin))
        ym = float(fit.pdf(np.array([xm]))[0])
        if ym > 0:
            ax.loglog(xs, ym * (xs / xm) ** (-obs_alpha), **_OBS_STYLE, label=f"observed ${var}^{{-{obs_alpha:g}}}$")
        txt = f"$x_{{min}}$ = {fit.xmin:.3g} {fit_unit}".rstrip()
        if math.isfinite(fit.R_lognormal):
            txt += f"\nvs lognormal: R = {fit.R_lognormal:.2g}, p = {fit.p_lognormal:.2g}"
        _note(ax, txt)
    ax.set_xlabel(unit_label)
    ax.legend(fontsize=8, loc="upper right")
    return fit


def figure3(
    path=None,
    *,
    sizes=None,
    keels=None,
    dstrain=None,
    spectrum=None,
    size_fit: PowerLawFit | None = None,
    keel_fit: ExponentialFit | None = None,
    strain_fit: PowerLawFit | None = None,
    spectrum_fit: SlopeFit | None = None,
    size_unit: str = "particles",
    discrete_sizes: bool | None = None,
    keel_threshold: float = 0.0,
    window_s: float | None = None,
    observed: dict | None = None,
    compare: bool = True,
    n_bins: int = 20,
    title: str | None = None,
    dpi: int = 150,
) -> Figure:
    """The study's Figure 3: n(s), n(h), n(de), P(k) with fits and observations.

    Parameters
    ----------
    path : str or Path, optional
        PNG to write.
    sizes : array_like, optional
        Fragment sizes (particles, or areas in m^2 with ``size_unit='m2'``).
    keels : array_like, optional
        Keel depths below level ice, m.
    dstrain : array_like, optional
        Local strain changes over the window (dimensionless).
    spectrum : (k, P) tuple of array_like, optional
        From :func:`pyhidem.fragments.radial_power_spectrum` (rad/m, 1/m^2).
    size_fit, keel_fit, strain_fit, spectrum_fit : optional
        Precomputed fits; computed here when not given (default ranges).
    size_unit : {'particles', 'm2'}
    discrete_sizes : bool, optional
        Fit sizes as integers; default True for ``size_unit='particles'``.
    keel_threshold : float
        Threshold of the exponential keel fit, m.
    window_s : float, optional
        Strain window, s (shown in the label).
    observed : dict, optional
        Observed values; default :data:`pyhidem.fragments.OBSERVED`
        (``size_exponent``, ``keel_h0_m``, ``strain_exponent``,
        ``spectrum_slope``).
    compare : bool
        Run the power-law/lognormal comparison for fits made here.
    n_bins : int
        Log bins per histogram.
    title : str, optional
    dpi : int

    Returns
    -------
    matplotlib.figure.Figure
        ``fig.fits`` holds the four fits (None where missing).
    """
    obs, discrete_sizes = _figure3_options(size_unit, observed, discrete_sizes, dpi)
    fig = _new_figure((10.0, 8.4))
    axs = fig.subplots(2, 2)
    fits: dict = {}
    fits["size"] = _size_panel(
        axs[0, 0], sizes, size_fit, size_unit, discrete_sizes, obs["size_exponent"], n_bins, compare
    )
    fits["keel"] = _keel_panel(axs[0, 1], keels, keel_fit, keel_threshold, obs["keel_h0_m"], n_bins)
    fits["strain"] = _strain_panel(axs[1, 0], dstrain, strain_fit, window_s, obs["strain_exponent"], n_bins, compare)
    fits["spectrum"] = _spectrum_panel(axs[1, 1], spectrum, spectrum_fit, obs["spectrum_slope"])
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.fits = fits
    _save(fig, path, dpi)
    return fig


def _figure3_options(size_unit: str, observed: dict | None, discrete_sizes: bool | None, dpi):
    """Check figure3's options; return (observed values, discrete_sizes)."""
    if size_unit not in ("particles", "m2"):
        raise ValueError(f"size_unit must be 'particles' or 'm2', got {size_unit!r}")
    obs = dict(OBSERVED)
    if observed:
        unknown = set(observed) - set(OBSERVED)
        if unknown:
            raise ValueError(f"observed: unknown keys {sorted(unknown)}; known {sorted(OBSERVED)}")
        obs.update(observed)
    if discrete_sizes is None:
        discrete_sizes = size_unit == "particles"
    if int(dpi) != dpi or dpi < 10:
        raise ValueError(f"dpi must be an integer >= 10, got {dpi!r}")
    return obs, discrete_sizes


def _size_panel(ax, sizes, size_fit, size_unit: str, discrete: bool, obs_alpha: float, n_bins: int, compare: bool):
    """Figure 3 (a): n(s) of the fragment sizes with its power-law fit; returns the fit."""
    if size_unit == "particles":
        xl, yl, fu = "fragment size $s$ (particles)", "$n(s)$ (1/particle)", "particles"
    else:
        xl, yl, fu = "fragment area $s$ (m$^2$)", "$n(s)$ (1/m$^2$)", "m2"
    fit = _power_panel(ax, sizes, size_fit, discrete, xl, "s", "fragments", obs_alpha, n_bins, compare, fu)
    ax.set_ylabel(yl)
    ax.set_title("(a) fragment sizes", fontsize=10)
    return fit


def _keel_panel(ax, keels, keel_fit, keel_threshold: float, h0o: float, n_bins: int):
    """Figure 3 (b): n(h) of the keel depths with its exponential fit; returns the fit."""
    hv = np.asarray(keels, dtype=np.float64) if keels is not None else np.zeros(0)
    hv = hv[np.isfinite(hv)]
    kf = keel_fit
    if hv.size == 0:
        _no_data(ax, "keels")
    else:
        nb = max(5, min(n_bins, int(np.sqrt(hv.size)) + 1))
        hb = binned_pdf(hv, bins=nb)
        nz = hb.pdf > 0
        ax.semilogy(hb.centres[nz], hb.pdf[nz], "o", ms=4, color="C0", label="model")
        if kf is None:
            try:
                kf = fit_exponential(hv, threshold=keel_threshold)
            except ValueError as exc:
                _note(ax, f"no fit: {exc}")
        if kf is not None:
            hs = np.linspace(kf.threshold, max(hv.max(), kf.threshold + 1e-9), 100)
            ax.semilogy(hs, kf.pdf(hs), **_FIT_STYLE, label=f"fit exp($-h$/{kf.h0:.2f} m), $\\pm${kf.sigma:.2f} m")
            y0 = float(kf.pdf(np.array([kf.threshold]))[0])
            ax.semilogy(
                hs, y0 * np.exp(-(hs - kf.threshold) / h0o), **_OBS_STYLE, label=f"observed exp($-h$/{h0o:g} m)"
            )
            _note(ax, f"{kf.n} keels, threshold {kf.threshold:.3g} m")
        ax.legend(fontsize=8, loc="upper right")
    ax.set_xlabel("keel depth $h$ below level ice (m)")
    ax.set_ylabel("$n(h)$ (1/m)")
    ax.set_title("(b) ridge keel depths", fontsize=10)
    return kf


def _strain_panel(ax, dstrain, strain_fit, window_s: float | None, obs_alpha: float, n_bins: int, compare: bool):
    """Figure 3 (c): n(de) of the local strain changes with its power-law fit; returns the fit."""
    win = f" over {window_s:.3g} s" if window_s is not None else ""
    fit = _power_panel(
        ax,
        dstrain,
        strain_fit,
        False,
        f"local strain change $\\Delta\\varepsilon${win} (1)",
        "\\Delta\\varepsilon",
        "strain data",
        obs_alpha,
        n_bins,
        compare,
        "",
    )
    ax.set_ylabel("$n(\\Delta\\varepsilon)$ (1)")
    ax.set_title("(c) local strain change", fontsize=10)
    return fit


def _spectrum_panel(ax, spectrum, spectrum_fit, so: float):
    """Figure 3 (d): P(k) of the broken-beam density with its slope fit; returns the fit."""
    sf = spectrum_fit
    if spectrum is None:
        _no_data(ax, "spectrum")
    else:
        k, P = (np.asarray(a, dtype=np.float64) for a in spectrum)
        if k.shape != P.shape:
            raise ValueError(f"spectrum: k and P differ in length ({k.size}, {P.size})")
        ok = np.isfinite(k) & np.isfinite(P) & (k > 0) & (P > 0)
        if not ok.any():
            _no_data(ax, "spectrum")
        else:
            ax.loglog(k[ok], P[ok], "o", ms=4, color="C0", label="model")
            if sf is None:
                try:
                    sf = fit_spectrum_slope(k, P)
                except ValueError as exc:
                    _note(ax, f"no fit: {exc}")
            if sf is not None:
                ks = np.logspace(math.log10(sf.kmin), math.log10(sf.kmax), 50)
                ax.loglog(ks, sf(ks), **_FIT_STYLE, label=f"fit $k^{{{sf.slope:.2f}\\pm{sf.stderr:.2f}}}$")
                km = math.sqrt(sf.kmin * sf.kmax)
                ax.loglog(ks, float(sf(km)) * (ks / km) ** so, **_OBS_STYLE, label=f"observed $k^{{{so:g}}}$")
                _note(ax, f"fit range {sf.kmin:.3g} - {sf.kmax:.3g} rad/m")
            ax.legend(fontsize=8, loc="upper right")
    ax.set_xlabel("wavenumber $k$ (rad/m)")
    ax.set_ylabel("$P(k)$ of broken-beam density (1/m$^2$)")
    ax.set_title("(d) fracture-pattern power spectrum", fontsize=10)
    return sf


def _map_axes(
    fig, grid: Grid2D, data: np.ndarray, cmap: str, label: str, vmin=None, vmax=None, title: str | None = None
):
    ax = fig.add_subplot(1, 1, 1)
    im = ax.imshow(
        np.ma.masked_invalid(data),
        origin="lower",
        extent=grid.extent,
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        interpolation="nearest",
        aspect="equal",
    )
    cb = fig.colorbar(im, ax=ax)
    cb.set_label(label)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def statistics_figures(st, out, title: str | None = None) -> Figure:
    """Figure 3, the damage map and the strain map of a run's statistics
    (:func:`pyhidem.runstats.run_statistics`) as ``figure3.png``,
    ``damage_map.png`` and ``strain_map.png`` in folder ``out``; returns
    Figure 3 (its ``fits``)."""
    out = Path(out)
    window = st.time - st.time0
    fig = figure3(
        out / "figure3.png",
        sizes=st.sizes,
        keels=st.keels,
        dstrain=st.dstrain,
        spectrum=(st.k, st.P),
        window_s=window,
        title=title or f"step {st.step}, d = {st.damage:.3f}",
    )
    damage_map_figure(
        st.damage_map, st.grid, out / "damage_map.png", title=f"intact beams per cell, t = {st.time:.3g} s"
    )
    strain_map_figure(st.strain, out / "strain_map.png", window_s=window)
    return fig


def damage_map_figure(
    dmap, grid: Grid2D, path=None, *, title: str | None = None, dpi: int = 150, figsize: Sequence[float] = (6.4, 5.2)
) -> Figure:
    """Map of the intact-beam fraction per cell (Fig. 2c).

    Parameters
    ----------
    dmap : (ny, nx) array_like
        From :func:`pyhidem.fragments.damage_map` (1 intact, 0 broken; NaN empty).
    grid : Grid2D
    path : str or Path, optional
        PNG to write.
    """
    d = np.asarray(dmap, dtype=np.float64)
    if not isinstance(grid, Grid2D):
        raise ValueError(f"grid must be a Grid2D, got {type(grid).__name__}")
    if d.shape != grid.shape:
        raise ValueError(f"dmap has shape {d.shape}, grid {grid.shape}")
    fig = _new_figure(tuple(figsize))
    _map_axes(
        fig, grid, d, "magma", "intact beam fraction d (1)", 0.0, 1.0, title or "damage: fraction of intact beams"
    )
    fig.tight_layout()
    _save(fig, path, dpi)
    return fig


def strain_map_figure(
    field: StrainField,
    path=None,
    *,
    quantity: str = "shear",
    window_s: float | None = None,
    title: str | None = None,
    log: bool = True,
    dpi: int = 150,
    figsize: Sequence[float] = (6.4, 5.2),
) -> Figure:
    """Map of a strain change per cell (Fig. 2d).

    Parameters
    ----------
    field : StrainField
        From :func:`pyhidem.fragments.cell_strain`.
    path : str or Path, optional
        PNG to write.
    quantity : {'shear', 'dilatation', 'exx', 'eyy', 'exy'}
        Largest shear strain, dilatation, or a component (dimensionless).
    window_s : float, optional
        Window length for the label, s.
    log : bool
        Colour by log10 of the magnitude (shear only).
    """
    if not isinstance(field, StrainField):
        raise ValueError(f"field must be a StrainField, got {type(field).__name__}")
    options = {
        "shear": field.shear,
        "dilatation": field.dilatation,
        "exx": field.exx,
        "eyy": field.eyy,
        "exy": field.exy,
    }
    if quantity not in options:
        raise ValueError(f"quantity must be one of {sorted(options)}, got {quantity!r}")
    v = np.asarray(options[quantity], dtype=np.float64)
    win = f" over {window_s:.3g} s" if window_s is not None else ""
    names = {
        "shear": "largest shear strain",
        "dilatation": "dilatation",
        "exx": "$\\varepsilon_{xx}$",
        "eyy": "$\\varepsilon_{yy}$",
        "exy": "$\\varepsilon_{xy}$",
    }
    fig = _new_figure(tuple(figsize))
    if quantity == "shear" and log:
        with np.errstate(divide="ignore", invalid="ignore"):
            lv = np.where(v > 0, np.log10(v), np.nan)
        _map_axes(
            fig,
            field.grid,
            lv,
            "viridis",
            f"log$_{{10}}$ {names[quantity]} change{win} (1)",
            title=title or "strain change",
        )
    else:
        fin = v[np.isfinite(v)]
        lim = float(np.max(np.abs(fin))) if fin.size else 1.0
        cmap = "viridis" if quantity == "shear" else "RdBu_r"
        vmin = 0.0 if quantity == "shear" else -lim
        _map_axes(
            fig,
            field.grid,
            v,
            cmap,
            f"{names[quantity]} change{win} (1)",
            vmin,
            lim or 1.0,
            title=title or "strain change",
        )
    fig.tight_layout()
    _save(fig, path, dpi)
    return fig


# --------------------------------------------------------------------------- figure 4
class NoFit:
    """Stands in for a RunFit when there are too few points to fit: no curves."""

    G_sequence = G_intact = G_exponential = eta_sequence = None
    eta_critical = eta_exponential = tau_post = None


def figure4(
    d: ArrayLike,
    G: ArrayLike,
    eta: ArrayLike,
    fit: RunFit | None = None,
    path: str | Path = "figure4.png",
    *,
    title: str | None = None,
    relaxation_panel: bool = True,
    eta_lower: ArrayLike | None = None,
    G_inf: ArrayLike | None = None,
    dpi: int = 150,
) -> Path:
    """The study's Figure 4: G(d) and eta(d) on log axes with the theory over them.

    Panels: G (Pa) and eta (Pa s) against d on a logarithmic y axis, and
    optionally the relaxation time eta/G (s). Drawn over the points: the fitted
    sequence model (eqs. 1/2 + 3), the critical law
    ``A (d_frac - d)^(-gamma)`` over its window, the post-fragmentation
    exponentials, and ``d_frac`` as a dashed line. Uses matplotlib's Agg
    canvas directly (no global backend switch).

    Parameters
    ----------
    d, G, eta : array_like
        The run's points.
    fit : RunFit, optional
        From :func:`fit_run`; computed if omitted.
    path : str or Path
        PNG to write.
    title : str, optional
        Figure title.
    relaxation_panel : bool
        Add the eta/G panel.
    eta_lower : array_like of bool, optional
        True where eta is only a lower bound (no measurable creep): drawn as
        upward triangles, and so are the eta/G points there.
    G_inf : array_like, optional
        G_affine, the affine (Voigt) upper bound of the stiffness at the same
        points: drawn as grey squares in the G panel (an upper bound, not G),
        and eta/G_affine in the relaxation panel.
    dpi : int
        Resolution.

    Returns
    -------
    Path
        The written file.
    """
    dd = np.asarray(d, dtype=float).ravel()
    GG = np.asarray(G, dtype=float).ravel()
    ee = np.asarray(eta, dtype=float).ravel()
    if fit is None:
        try:
            fit = fit_run(dd, GG, ee)
        except TheoryError:  # too few points for the theory: draw the points alone
            fit = None
    seq = fit.eta_sequence if fit is not None else None
    df, d_end = (seq.d_frac.value, seq.d_end.value) if seq is not None else (float("nan"), float("nan"))
    dense = _figure4_dense(dd, seq, df, d_end)
    npan = 3 if relaxation_panel else 2
    fig = _new_figure((6.4, 2.6 * npan + 0.4))
    axes = fig.subplots(npan, 1, sharex=True)
    low = np.zeros(dd.shape, bool) if eta_lower is None else np.asarray(eta_lower, dtype=bool).ravel()
    pts = _Fig4Points(dd, low)
    Gi = None if G_inf is None else np.asarray(G_inf, dtype=float).ravel()
    if fit is None:
        fit = NoFit()
    _figure4_G_panel(axes[0], pts, GG, Gi, fit, dense, df, d_end)
    _figure4_eta_panel(axes[1], pts, ee, seq, fit, dense, df, d_end)
    if relaxation_panel:
        _figure4_tau_panel(axes[2], pts, GG, ee, Gi, seq, fit, dense)
    _figure4_finish_axes(axes, df)
    axes[-1].set_xlabel("damage d (1 = intact)")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, format="png")
    return path


def _figure4_dense(dd: np.ndarray, seq, df: float, d_end: float) -> np.ndarray:
    """The damage grid figure4's curves are drawn on: finer over the sequence's drop."""
    fin = np.isfinite(dd)
    lo = max(0.0, float(np.min(dd[fin])) - 0.02) if fin.any() else 0.0
    parts = [np.linspace(lo, 1.0, 600)]
    if seq is not None:
        parts.append(np.linspace(max(lo, d_end), df, 300))
    return np.unique(np.concatenate(parts))


class _Fig4Points:
    """figure4's damage values (and lower-bound flags) and how to draw points and curves at them."""

    def __init__(self, dd: np.ndarray, low: np.ndarray):
        self.dd, self.fin, self.low = dd, np.isfinite(dd), low

    def points(self, ax, v, label, bounds=False, grey=False):
        """Plot ``v`` against d: circles, triangles at lower bounds, grey squares for a bound."""
        dd = self.dd
        ok = self.fin & np.isfinite(v) & (v > 0)
        if grey:  # an upper bound of the same quantity (G_affine)
            if ok.any():
                ax.plot(dd[ok], v[ok], "s", ms=3.5, color="0.55", label=label)
        else:
            lower = self.low if bounds else np.zeros_like(ok)
            for sel, mark, ms, text in (
                (ok & ~lower, "o", 4, f"{label} (resolved)"),
                (ok & lower, "^", 5, f"{label} ≥ (lower bound)"),
            ):
                if sel.any():  # no legend entry for an empty series
                    ax.plot(dd[sel], v[sel], mark, ms=ms, mfc="none", color="k", label=text)

    def draw(self, ax, f, dsel, style, label, data=None):
        """Plot the curve ``f`` over ``dsel`` where positive (and near ``data``'s decades)."""
        if f is None or dsel.size == 0:
            return
        y = np.asarray(f(dsel), dtype=float)
        ok = np.isfinite(y) & (y > 0)
        if data is not None:  # keep a diverging law inside the data's decades
            v = data[self.fin & np.isfinite(data) & (data > 0)]
            if v.size:
                ok &= (y <= 3.0 * v.max()) & (y >= v.min() / 3.0)
        if ok.any():
            ax.plot(dsel[ok], y[ok], style, lw=1.5, label=label)


def _figure4_G_panel(axG, pts: _Fig4Points, GG, Gi, fit, dense, df: float, d_end: float) -> None:
    """Figure 4's G panel: the points, G_affine, the sequence, intact and exponential fits."""
    pts.points(axG, GG, "G")
    if Gi is not None:
        pts.points(axG, Gi, "G_affine (Voigt upper bound)", grey=True)
    if fit.G_sequence is not None:
        gs = fit.G_sequence
        pts.draw(axG, gs.curve, dense, "C0-", f"eqs. 1+3: l/L={gs.l_over_L.value:.3g}")
    if fit.G_intact is not None:
        pts.draw(axG, fit.G_intact.curve, dense[dense >= df], "C2:", f"G0 d, G0={fit.G_intact.S0.value:.3g} Pa")
    if fit.G_exponential is not None:
        pts.draw(
            axG, fit.G_exponential.curve, dense[dense < d_end], "C3--", f"exp(c d), c={fit.G_exponential.c.value:.3g}"
        )
    axG.set_ylabel("G (Pa)")


def _figure4_eta_panel(axE, pts: _Fig4Points, ee, seq, fit, dense, df: float, d_end: float) -> None:
    """Figure 4's eta panel: the points, the sequence, critical-law and exponential fits."""
    pts.points(axE, ee, "η", bounds=True)
    if seq is not None:
        pts.draw(axE, seq.curve, dense, "C0-", f"eqs. 2+3: l/L={seq.l_over_L.value:.3g}, d_frac={df:.3g}")
    if fit.eta_critical is not None:
        cr = fit.eta_critical
        w0, w1 = cr.window
        sel = dense[(cr.d_frac.value - dense > max(w0, 1e-4)) & (cr.d_frac.value - dense <= w1)]
        pts.draw(axE, cr.curve, sel, "C1-.", f"A (d_frac−d)^−γ, γ={cr.gamma.value:.3g}", data=ee)
    if fit.eta_exponential is not None:
        pts.draw(
            axE,
            fit.eta_exponential.curve,
            dense[dense < d_end],
            "C3--",
            f"exp(c d), c={fit.eta_exponential.c.value:.3g}",
        )
    axE.set_ylabel("η (Pa·s)")


def _figure4_tau_panel(axT, pts: _Fig4Points, GG, ee, Gi, seq, fit, dense) -> None:
    """Figure 4's relaxation panel: eta/G, eta/G_affine, the model ratio and tau_post."""
    with np.errstate(divide="ignore", invalid="ignore"):
        pts.points(axT, ee / GG, "η/G", bounds=True)
        if Gi is not None:
            pts.points(axT, ee / Gi, "η/G_affine (lower bound of τ)", grey=True)
    if fit.G_sequence is not None and seq is not None:
        pts.draw(
            axT, lambda x: np.asarray(seq.curve(x)) / np.asarray(fit.G_sequence.curve(x)), dense, "C0-", "model ratio"
        )
    if fit.tau_post is not None:
        axT.axhline(fit.tau_post.value, color="C3", ls="--", lw=1, label=f"post: {fit.tau_post.value:.3g} s")
    axT.set_ylabel("η/G (s)")


def _figure4_finish_axes(axes, df: float) -> None:
    """Log y where there are positive values, the d_frac line, legends and grids on every panel."""
    for ax in axes:
        ys = [y for line in ax.get_lines() for y in np.asarray(line.get_ydata(), dtype=float)]
        if any(np.isfinite(y) and y > 0 for y in ys):
            ax.set_yscale("log")
        else:  # e.g. no clean G probe in the run
            ax.text(0.5, 0.5, "no measured points", transform=ax.transAxes, ha="center", va="center", color="0.4")
        if np.isfinite(df):
            ax.axvline(df, color="0.5", ls="--", lw=0.8)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="best")
        ax.grid(True, which="major", alpha=0.3)
