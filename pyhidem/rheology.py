"""Effective rheology from the probes: G(d), eta(d) and the relaxation time.

From every checkpoint of a compression run (a restart file written when the
damage d first fell below a level) two probes continue the run
(``decks/probe.lammps``):

* **G** -- the boundary holds still (the stress carried by the loading rate
  relaxes), moves back by a small strain (unloading: the damaged ice answers
  elastically and breaks no more beams), and holds again, each hold a few elastic
  transit times under damping; ``G = delta(sigma_y - sigma_x) /
  delta(eps_y - eps_x)`` between the ends of the two holds (means of their last
  fifths). Before it, **G_inf**, the instantaneous stiffness: the whole ice
  is compressed along y by +-``probe_instant_strain`` in one affine step
  each (no time passes, no wave has to cross the domain) and ``G_inf =
  delta(sigma_y - sigma_x) / (2 strain)`` from the internal (virial) stress of
  all particles. It is the unrelaxed (infinite-frequency) modulus of the
  Maxwell reading below, defined for rubble as for a solid; for intact ice
  it is within a few per cent of the relaxed G (measured: -3 % on a perfect
  lattice, -1 % on the tiny preset, +7 % on the demo's porous one), for
  rubble it is the stiffness of the fragments and their contacts before they
  slide, which relaxes within about eta / G_inf;
* **eta** (creep, the slow load) -- the boundary holds the checkpoint's stress
  for tens of elastic transit times; ``eta = (sigma_y - sigma_x) /
  (d/dt)(eps_y - eps_x)`` over the second half (mean stress, fitted rate). Ice
  that is still a solid stops straining: its creep is below what the window
  resolves and eta is reported as a lower bound (``eta_resolved`` False in
  rheology.json); ice that has turned granular flows at sigma/eta. This is
  the Maxwell elasto-brittle reading of eta (SPEC.md section 2): under a held
  stress the elastic strain stays put and the viscous strain grows at
  sigma/eta.

``analyze(folder)`` writes ``rheology.csv`` (columns ``d``, ``G_Pa``,
``eta_Pa_s``, ``tau_s``, one row per probed damage level; ``nan`` for a G that
is not a stiffness, see :attr:`ProbeResult.G_reliable`; then ``G_inf_Pa`` and
``tau_inf_s`` = eta / G_inf) and ``rheology.json``
(every measured value with its flags, units, the probes' settings and the
theory fit).
"""
from __future__ import annotations

import csv
import glob
import json
import re
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .run import run_deck

__all__ = ["ProbeResult", "probe_G", "probe_G_inf", "probe_eta", "run_probes", "analyze", "figures", "read_rheology",
           "format_table", "transition_summary"]

_COLS = ("v_simt", "v_sigx", "v_sigy", "v_epsx", "v_epsy", "v_damage")


def _probe_table(log_path) -> dict[str, np.ndarray]:
    """Thermo rows of a probe log, columns ``Step`` and _COLS, runs joined."""
    from .dumps import merge_thermo, parse_thermo
    blocks = [b for b in parse_thermo(Path(log_path).read_text()) if all(c in b for c in _COLS)]
    if not blocks:
        raise ValueError(f"{log_path}: no probe thermo rows with columns {_COLS}")
    t = merge_thermo(blocks, _COLS)
    return {c: np.asarray(t[c], dtype=float) for c in ("Step",) + _COLS}


@dataclass
class ProbeResult:
    """One probed damage level (SI units)."""

    level: str          # the checkpoint's level, e.g. "d0.9"
    d: float            # damage at the checkpoint (fraction of intact beams)
    d_end: float        # damage at the end of the probes (the lower of the two)
    G_Pa: float
    eta_Pa_s: float
    eta_resolved: bool = True   # False: the creep was below resolution, eta is a lower bound
    d_G_end: float = float("nan")   # damage at the end of the G probe
    lateral_ratio: float = 0.0      # |delta eps_x / delta eps_y| of the G probe's step
    G_inf_Pa: float = float("nan")  # instantaneous (affine) stiffness, see probe_G_inf

    @property
    def G_reliable(self) -> bool:
        """False when the G probe's step was not an elastic response: beams
        kept breaking during it (d fell by more than 0.5 % of d: a checkpoint
        inside an avalanche), G <= 0, or the ice moved sideways more than it
        was unloaded (|delta eps_x| > |delta eps_y|; an elastic solid gives
        its Poisson ratio, about 0.25: loose rubble rearranging under the
        confinement gives more)."""
        return (not (self.d - self.d_G_end > 0.005 * self.d) and self.G_Pa > 0
                and self.lateral_ratio <= 1.0)

    @property
    def tau_s(self) -> float:
        return self.eta_Pa_s / self.G_Pa if self.G_Pa else float("nan")

    @property
    def tau_inf_s(self) -> float:
        """eta / G_inf (s): the Maxwell relaxation time with the instantaneous stiffness."""
        return self.eta_Pa_s / self.G_inf_Pa if self.G_inf_Pa > 0 else float("nan")


_INSTANT = re.compile(r"^PROBE G inst strain (\S+) splus (\S+) sminus (\S+)", re.M)


def probe_G_inf(log_path) -> float:
    """G_inf (Pa) from a G-probe log: the internal stress difference
    sigma_y - sigma_x (virial of all particles over the footprint volume) of
    the ice compressed affinely along y by +strain and by -strain, at one
    instant: ``(s_plus - s_minus) / (2 strain)``. ``nan`` when the log has no
    such line (a probe deck from before G_inf)."""
    m = _INSTANT.findall(Path(log_path).read_text())
    if not m:
        return float("nan")
    strain, sp, sm = (float(x) for x in m[-1])
    if not strain > 0:
        raise ValueError(f"{log_path}: instantaneous step of strain {strain} (must be > 0)")
    return (sp - sm) / (2.0 * strain)


def probe_G(log_path, hold_s: float | None = None) -> tuple[float, float, float]:
    """(G in Pa, d at start, d at end) from a G-probe log: the states at the
    ends of its two holds (means over the last fifth of each), before and after
    the unloading step. ``hold_s`` is the hold time (s, from run.json); without
    it the first state is the probe's start.

    Ice that flows (fragmented ice under its confinement) goes on creeping
    through the probe: the drift of stress and strain over the end of the first
    hold (fitted lines) is extrapolated to the second state and taken off, so
    that only the step's own response counts. A solid does not drift and is
    unaffected."""
    g = _G_step(log_path, hold_s)
    return g["G"], g["d0"], g["d1"]


def _G_step(log_path, hold_s: float | None) -> dict:
    """The G probe's step (see :func:`probe_G`): ``G`` (Pa), ``d0``, ``d1``,
    and the step's own changes ``dsig`` (Pa), ``deps_y``, ``deps_x``."""
    t = _probe_table(log_path)
    time = t["v_simt"] - t["v_simt"][0]
    n = len(time)
    tail = slice(max(1, n - max(1, n // 5)), n)
    t1 = float(time[tail].mean())
    first = None
    if hold_s:
        first = (time > 0.8 * hold_s) & (time <= hold_s * (1 + 1e-9))
        if not first.any():
            raise ValueError(f"{log_path}: no thermo rows at the end of the first hold")
    trend = first is not None and first.sum() >= 3 and np.ptp(time[first]) > 0

    def change(v):
        """Tail mean minus the first state (its creep trend extrapolated to the tail)."""
        if first is None:
            v0 = v[0]
        elif trend:
            v0 = np.polyval(np.polyfit(time[first], v[first], 1), t1)
        else:
            v0 = v[first].mean()
        return float(v[tail].mean() - v0)

    dsig = change(t["v_sigy"] - t["v_sigx"])
    deps_y, deps_x = change(t["v_epsy"]), change(t["v_epsx"])
    deps = deps_y - deps_x
    if deps == 0:
        raise ValueError(f"{log_path}: the strain did not change during the G probe")
    return {"G": dsig / deps, "d0": float(t["v_damage"][0]), "d1": float(t["v_damage"][-1]),
            "dsig": dsig, "deps_y": deps_y, "deps_x": deps_x}


def _creep_rate(t: np.ndarray, eps: np.ndarray) -> tuple[float, float]:
    """(rate, uncertainty) of ``eps(t)``, 1/s: a least-squares fit of a line
    plus the elastic ringing (a sinusoid at the dominant frequency of the
    detrended signal, its amplitude allowed to drift linearly in time). The
    uncertainty is the fit's standard error, inflated for the correlation of
    neighbouring residuals (AR(1): sqrt((1 + r1)/(1 - r1)))."""
    t = t - t[0]
    n = len(t)

    def fit(omega):
        cols = [np.ones(n), t]
        if omega:
            s_, c_ = np.sin(omega * t), np.cos(omega * t)
            cols += [s_, c_, t * s_, t * c_]
        A = np.vstack(cols).T
        coef, *_ = np.linalg.lstsq(A, eps, rcond=None)
        resid = eps - A @ coef
        return float(resid @ resid), coef, A, resid

    omega = 0.0
    if n >= 16 and t[-1] > 0:
        lin = eps - np.polyval(np.polyfit(t, eps, 1), t)
        spec = np.abs(np.fft.rfft(lin * np.hanning(n)))
        freqs = np.fft.rfftfreq(n, d=t[-1] / (n - 1))
        k = int(np.argmax(spec[1:])) + 1
        if freqs[k] * t[-1] >= 1.0:                 # at least one period in the window
            grid = 2 * np.pi * np.linspace(max(freqs[k - 1], 0.5 / t[-1]), freqs[min(k + 1, len(freqs) - 1)], 41)
            omega = min(grid, key=lambda w: fit(w)[0])
            if fit(omega)[0] > 0.9 * fit(0.0)[0]:   # no ringing worth fitting
                omega = 0.0
    ssr, coef, A, resid = fit(omega)
    dof = max(1, n - A.shape[1])
    cov = np.linalg.pinv(A.T @ A) * (ssr / dof)
    se = float(np.sqrt(max(cov[1, 1], 0.0)))
    r1 = float(np.corrcoef(resid[:-1], resid[1:])[0, 1]) if n > 3 and np.std(resid) > 0 else 0.0
    r1 = min(max(r1, 0.0), 0.99)
    return float(coef[1]), se * float(np.sqrt((1 + r1) / (1 - r1)))


def probe_eta(log_path, k_sigma: float = 3.0) -> tuple[float, float, float, bool]:
    """(eta in Pa s, d at start, d at end, resolved) from a creep log.

    Over the second half of the creep, ``eta = mean(sigma_y - sigma_x) /
    rate`` with ``rate`` the slope of ``eps_y - eps_x`` fitted through the
    elastic ringing (:func:`_creep_rate`). When the rate is not above
    ``k_sigma`` times its uncertainty (a solid that stopped straining), the
    creep is not resolved and the value returned is the lower bound ``sigma /
    (k_sigma uncertainty)``, with ``resolved`` False."""
    t = _probe_table(log_path)
    sig = t["v_sigy"] - t["v_sigx"]
    eps = t["v_epsy"] - t["v_epsx"]
    time = t["v_simt"]
    n = len(time)
    if n < 3:
        raise ValueError(f"{log_path}: too few thermo rows ({n}) for the creep probe")
    ran_away = n < 32
    if not ran_away:
        half = slice(n // 2, n)
        rate, unc = _creep_rate(time[half], eps[half])
    else:
        # the ice ran away under the held stress (the probe stopped early at its
        # strain limit): the mean rate over the whole creep
        half = slice(0, n)
        if not time[-1] > time[0]:
            raise ValueError(f"{log_path}: the creep probe has no time span ({n} rows)")
        rate, unc = (eps[-1] - eps[0]) / (time[-1] - time[0]), 0.0
        if not rate > 0:
            raise ValueError(f"{log_path}: the creep probe stopped early ({n} thermo rows) but the "
                             f"strain did not grow (rate {rate:g} 1/s)")
    stress = float(sig[half].mean())
    d0, d1 = float(t["v_damage"][0]), float(t["v_damage"][-1])
    if stress <= 0:
        raise ValueError(f"{log_path}: the held stress sigma_y - sigma_x = {stress:g} Pa is not compressive")
    if rate > k_sigma * unc:
        return stress / rate, d0, d1, True
    return stress / (k_sigma * unc), d0, d1, False


def _checkpoints(folder: Path) -> list[tuple[str, Path]]:
    run = json.loads((folder / "run.json").read_text())
    out = []
    for path in glob.glob(str(folder / run.get("checkpoint_glob", "checkpoints/ckpt.d*.restart"))):
        m = re.search(r"ckpt\.(d[0-9.]+?)\.restart$", path)
        if m:
            out.append((m.group(1), Path(path)))
    return sorted(out, key=lambda x: -float(x[0][1:]))


def run_probes(folder, np: int = 1, levels=None, progress=print, jobs: int = 1) -> list[Path]:
    """Run the G and eta probes from every checkpoint of the run in ``folder``
    (or the checkpoints named in ``levels``, e.g. ``["d0.9"]``); return the logs.

    ``jobs`` probes run at the same time, each on ``np`` MPI ranks (for small
    scenes ``jobs = cores, np = 1`` uses the cores better than one probe on all
    of them). A failed probe raises :class:`~pyhidem.run.LammpsError` after the
    others have finished."""
    from concurrent.futures import ThreadPoolExecutor

    folder = Path(folder)
    if int(jobs) < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    (folder / "probes").mkdir(exist_ok=True)
    tasks = []
    for tag, ckpt in _checkpoints(folder):
        if levels is not None and tag not in levels:
            continue
        for kind in ("G", "eta"):
            tasks.append((kind, tag, ckpt))

    def one(task):
        kind, tag, ckpt = task
        log = f"probes/{kind}.{tag}.log"
        if progress:
            progress(f"probe {kind} from {ckpt.name}")
        run_deck(None, folder, np=np, name=f"probe_{kind}.lammps", log=log,
                 variables={"ckpt": ckpt.relative_to(folder), "tag": tag})
        return folder / log

    if int(jobs) == 1:
        return [one(t) for t in tasks]
    with ThreadPoolExecutor(max_workers=int(jobs)) as pool:
        futures = [pool.submit(one, t) for t in tasks]
        errors = [f.exception() for f in futures if f.exception() is not None]
    if errors:
        raise errors[0]
    return [f.result() for f in futures]


def analyze(folder, fit: bool = True) -> list[ProbeResult]:
    """Measure G, eta and tau at every probed checkpoint of ``folder``; write
    ``rheology.csv`` and ``rheology.json`` there; return the rows (d descending)."""
    folder = Path(folder)
    hold_s = json.loads((folder / "run.json").read_text()).get("probes", {}).get("G", {}).get("hold_s")
    results, skipped = [], []
    for tag, _ in _checkpoints(folder):
        gl, el = folder / "probes" / f"G.{tag}.log", folder / "probes" / f"eta.{tag}.log"
        if not (gl.exists() and el.exists()):
            continue
        try:
            g = _G_step(gl, hold_s)
            eta, _, d2, resolved = probe_eta(el)
        except ValueError as exc:       # one unusable probe: say so, keep the other levels
            skipped.append({"level": tag, "reason": str(exc)})
            warnings.warn(f"pyhidem analyze: level {tag} left out: {exc}", stacklevel=2)
            continue
        lateral = abs(g["deps_x"] / g["deps_y"]) if g["deps_y"] else float("inf")
        results.append(ProbeResult(level=tag, d=g["d0"], d_end=min(g["d1"], d2), G_Pa=g["G"],
                                   eta_Pa_s=eta, eta_resolved=resolved, d_G_end=g["d1"],
                                   lateral_ratio=lateral, G_inf_Pa=probe_G_inf(gl)))
    if not results:
        raise FileNotFoundError(f"{folder}: no probe logs (run `pyhidem probe {folder}` first)")
    with open(folder / "rheology.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["d", "G_Pa", "eta_Pa_s", "tau_s", "G_inf_Pa", "tau_inf_s"])
        for r in results:
            # a G probe that did not measure a stiffness (inside an avalanche,
            # rubble rearranging) is written as nan, and so is its tau; the
            # measured value stays in rheology.json
            G = r.G_Pa if r.G_reliable else float("nan")
            w.writerow([f"{r.d:.6g}", f"{G:.6g}", f"{r.eta_Pa_s:.6g}", f"{r.eta_Pa_s / G:.6g}",
                        f"{r.G_inf_Pa:.6g}", f"{r.tau_inf_s:.6g}"])
    doc = {
        "units": {"d": "1 (fraction of intact beams)", "G_Pa": "Pa", "eta_Pa_s": "Pa s", "tau_s": "s",
                  "G_inf_Pa": "Pa", "tau_inf_s": "s"},
        "rows": [{**asdict(r), "tau_s": r.tau_s, "tau_inf_s": r.tau_inf_s, "G_reliable": r.G_reliable}
                 for r in results],
        "skipped": skipped,
        "notes": {"eta_resolved": "False: the creep was below the window's resolution; eta_Pa_s is "
                                  "then a lower bound",
                  "G_reliable": "False: the G probe's step was not elastic: beams kept breaking "
                                "(d fell by more than 0.5 %: inside an avalanche), G <= 0, or "
                                "|delta eps_x| > |delta eps_y| (rubble rearranging under the "
                                "confinement)",
                  "G_inf_Pa": "instantaneous stiffness: delta(sigma_y - sigma_x) / delta eps_y of an "
                              "affine compression along y at one instant (virial stress; no relaxation)"},
        "run": json.loads((folder / "run.json").read_text()),
        "method": __doc__.strip().split("\n\n")[1],
    }
    if fit:
        doc["fit"] = _fit(results)
    (folder / "rheology.json").write_text(json.dumps(doc, indent=1, default=float) + "\n")
    return results


def _fit(results) -> dict:
    """The theory fit (pyhidem.theory) when there are enough points; else why not."""
    try:
        from . import theory
    except ImportError as exc:          # pragma: no cover
        return {"status": f"theory module not available: {exc}"}
    d = np.array([r.d for r in results])
    # G measured inside an avalanche is failure, not stiffness: left out (NaN)
    G = np.array([r.G_Pa if r.G_reliable else np.nan for r in results])
    eta = np.array([r.eta_Pa_s for r in results])
    ok = (eta > 0) & np.isfinite(eta) & ~(G <= 0)
    if ok.sum() < 2:
        return {"status": f"not fitted: {int(ok.sum())} usable points"}
    try:
        res = theory.fit_run(d[ok], G[ok], eta[ok])
    except Exception as exc:            # too few or degenerate points: say so, don't fail
        return {"status": f"not fitted: {exc}"}
    n_lb = sum(1 for r, k in zip(results, ok) if k and not r.eta_resolved)
    if n_lb:
        return {"status": "fitted", "note": f"{n_lb} eta value(s) are lower bounds (no measurable creep) "
                "used as values: the fitted drop of eta is a lower bound", **res.to_dict()}
    return {"status": "fitted", **res.to_dict()}


def figures(folder, results=None, log=print) -> list[Path]:
    """The figures of a run folder (PNG, SI units): Figure 4 (G, eta, tau against
    d with the theory) from the probes and, when the run wrote per-atom dumps,
    Figure 3 (fragment sizes, keel depths, strain changes, spectrum) and the
    damage and strain maps of its last dump. A part that cannot be made is said
    through ``log`` and skipped."""
    from . import theory

    folder = Path(folder)
    made = []
    if results is None:
        results = analyze(folder, fit=False)
    d = np.array([r.d for r in results])
    # G that is not a stiffness (inside an avalanche, rubble rearranging) is not drawn
    G = np.array([r.G_Pa if r.G_reliable else np.nan for r in results])
    eta = np.array([r.eta_Pa_s for r in results])
    lower = np.array([not r.eta_resolved for r in results])
    ok = (eta > 0) & np.isfinite(eta)
    if ok.any():
        G_inf = np.array([r.G_inf_Pa for r in results])
        made.append(Path(theory.figure4(d[ok], G[ok], eta[ok], None, folder / "figure4.png",
                                        eta_lower=lower[ok], G_inf=G_inf[ok],
                                        title=f"{folder.name}: G(d), eta(d), tau(d)")))
    n_bad = int(np.sum(~np.isfinite(G)))
    if n_bad and log:
        log(f"figure4: {n_bad} probed level(s) without a clean G probe (G not drawn there)")
    if list((folder / "dumps").glob("atoms.*.txt")):
        from .figures import damage_map_figure, figure3, strain_map_figure
        from .fragments import run_statistics
        try:
            st = run_statistics(folder)
        except Exception as exc:             # a statistic that cannot be computed here
            if log:
                log(f"figure3: not made ({exc})")
            return made
        figure3(folder / "figure3.png", sizes=st.sizes, keels=st.keels, dstrain=st.dstrain,
                spectrum=(st.k, st.P), window_s=st.time - st.time0,
                title=f"{folder.name}: step {st.step}, d = {st.damage:.3f}")
        damage_map_figure(st.damage_map, st.grid, folder / "damage_map.png",
                          title=f"intact beams per cell, t = {st.time:.3g} s")
        strain_map_figure(st.strain, folder / "strain_map.png", window_s=st.time - st.time0)
        made += [folder / "figure3.png", folder / "damage_map.png", folder / "strain_map.png"]
    elif log:
        log("figure3: the run wrote no per-atom dumps (deck option dump_every)")
    return made


def read_rheology(folder) -> dict[str, np.ndarray]:
    """Columns of ``folder/rheology.csv`` as arrays."""
    data = np.genfromtxt(Path(folder) / "rheology.csv", delimiter=",", names=True)
    return {k: np.atleast_1d(data[k]) for k in data.dtype.names}


def format_table(rows) -> str:
    """The rheology table as text (SI units). A lower bound on eta (creep below
    the probe's resolution) is marked ">=", a G measured while beams kept
    breaking "*"."""
    lines = [f"{'d':>8s} {'G (Pa)':>12s} {'eta (Pa s)':>13s} {'tau (s)':>12s} {'G_inf (Pa)':>11s} "
             f"{'eta/G_inf (s)':>14s}"]
    for r in rows:
        b = ">=" if not r.eta_resolved else "  "
        star = "*" if not r.G_reliable else " "
        tau = f"{b}{r.tau_s:10.4g}" if r.G_reliable else f"{'n/a':>12s}"
        lines.append(f"{r.d:8.4f} {r.G_Pa:11.4g}{star} {b}{r.eta_Pa_s:11.4g} {tau} {r.G_inf_Pa:11.4g} "
                     f"{b}{r.tau_inf_s:12.4g}")
    if any(not r.eta_resolved for r in rows):
        lines.append(">= : the ice did not creep measurably under the held stress (a solid): eta is a lower bound")
    if any(not r.G_reliable for r in rows):
        lines.append("*  : the G probe's step was not elastic (beams kept breaking inside an avalanche, "
                     "or rubble moved sideways more than it was unloaded): not a stiffness")
    return "\n".join(lines)


def transition_summary(rows) -> str:
    """The largest fall of eta between neighbouring probed levels (the
    fragmentation transition), and G on either side of it: at the level above
    and at the first level below whose G probe was clean (no beams breaking)."""
    import math
    if len(rows) < 2:
        return "transition: fewer than two probed levels"
    best = None
    for i, (a, b) in enumerate(zip(rows[:-1], rows[1:])):
        if a.eta_Pa_s > 0 and b.eta_Pa_s > 0:
            drop = math.log10(a.eta_Pa_s / b.eta_Pa_s)
            if best is None or drop > best[0]:
                best = (drop, i)
    if best is None:
        return "transition: no two levels with eta > 0"
    drop, i = best
    a, b = rows[i], rows[i + 1]
    bound = " at least" if not a.eta_resolved else ""
    text = (f"transition: eta falls{bound} {drop:.2f} orders of magnitude between d = {a.d:.4f} and "
            f"d = {b.d:.4f} (delta d = {a.d - b.d:.4f})")
    above = a if a.G_reliable and a.G_Pa > 0 else None
    below = next((r for r in rows[i + 1:] if r.G_reliable and r.G_Pa > 0), None)
    if above and below:
        text += (f"; G = {above.G_Pa:.3g} Pa at d = {above.d:.4f} and {below.G_Pa:.3g} Pa at d = "
                 f"{below.d:.4f} (first clean G probe below), a fall of "
                 f"{math.log10(above.G_Pa / below.G_Pa):.2f} orders")
    if a.G_inf_Pa > 0 and b.G_inf_Pa > 0:
        last = rows[-1]
        text += (f"; the instantaneous stiffness G_inf goes from {a.G_inf_Pa:.3g} to {b.G_inf_Pa:.3g} Pa "
                 f"there ({math.log10(a.G_inf_Pa / b.G_inf_Pa):+.2f} orders)")
        if last is not b and last.G_inf_Pa > 0 and last.eta_Pa_s > 0:
            text += (f" and to {last.G_inf_Pa:.3g} Pa at d = {last.d:.4f} "
                     f"({math.log10(a.G_inf_Pa / last.G_inf_Pa):+.2f} orders, while eta falls "
                     f"{math.log10(a.eta_Pa_s / last.eta_Pa_s):.2f})")
    return text
