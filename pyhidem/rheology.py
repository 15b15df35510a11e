"""Effective rheology from the probes: G(d), eta(d) and the relaxation time.

From every checkpoint of a compression run (a restart file written when the
damage d first fell below a level) two probes continue the run
(``decks/probe.lammps``):

* **G** -- the boundary holds still (the stress carried by the loading rate
  relaxes), moves back by a small strain (unloading: the damaged ice answers
  elastically and breaks no more beams), and holds again, each hold a few elastic
  transit times under damping; ``G = delta(sigma_y - sigma_x) /
  delta(eps_y - eps_x)`` between the ends of the two holds (means of their last
  fifths);
* **eta** -- two probes move the boundary on by the same strain at two slow
  rates; ``eta = delta(sigma_y - sigma_x) / delta((d/dt)(eps_y - eps_x))``
  between them over their second halves (mean stresses, fitted rates): the
  elastic stress, the same at equal strain, cancels.

``analyze(folder)`` writes ``rheology.csv`` (columns ``d``, ``G_Pa``,
``eta_Pa_s``, ``tau_s``, one row per probed damage level) and ``rheology.json``
(the same with units, the probes' settings and the theory fit).
"""
from __future__ import annotations

import csv
import glob
import json
import re
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .run import run_deck

__all__ = ["ProbeResult", "probe_G", "probe_eta", "run_probes", "analyze", "figures", "read_rheology"]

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

    @property
    def tau_s(self) -> float:
        return self.eta_Pa_s / self.G_Pa if self.G_Pa else float("nan")


def probe_G(log_path, hold_s: float | None = None) -> tuple[float, float, float]:
    """(G in Pa, d at start, d at end) from a G-probe log: the states at the
    ends of its two holds (means over the last fifth of each), before and after
    the unloading step. ``hold_s`` is the hold time (s, from run.json); without
    it the first state is the probe's start."""
    t = _probe_table(log_path)
    sig = t["v_sigy"] - t["v_sigx"]
    eps = t["v_epsy"] - t["v_epsx"]
    time = t["v_simt"] - t["v_simt"][0]
    n = len(sig)
    tail = slice(max(1, n - max(1, n // 5)), n)
    if hold_s:
        first = (time > 0.8 * hold_s) & (time <= hold_s * (1 + 1e-9))
        if not first.any():
            raise ValueError(f"{log_path}: no thermo rows at the end of the first hold")
        s0, e0 = sig[first].mean(), eps[first].mean()
    else:
        s0, e0 = sig[0], eps[0]
    dsig = sig[tail].mean() - s0
    deps = eps[tail].mean() - e0
    if deps == 0:
        raise ValueError(f"{log_path}: the strain did not change during the G probe")
    return float(dsig / deps), float(t["v_damage"][0]), float(t["v_damage"][-1])


def _slow_state(log_path) -> tuple[float, float, float, float]:
    """(mean sigma_y - sigma_x in Pa, fitted rate of eps_y - eps_x in 1/s, d at
    start, d at end) over the second half of a slow probe."""
    t = _probe_table(log_path)
    sig = t["v_sigy"] - t["v_sigx"]
    eps = t["v_epsy"] - t["v_epsx"]
    time = t["v_simt"]
    half = slice(len(time) // 2, len(time))
    if len(time[half]) < 3:
        raise ValueError(f"{log_path}: too few thermo rows for the eta probe")
    rate = np.polyfit(time[half] - time[half][0], eps[half], 1)[0]
    return float(sig[half].mean()), float(rate), float(t["v_damage"][0]), float(t["v_damage"][-1])


def probe_eta(log_path, log_path2=None) -> tuple[float, float, float]:
    """(eta in Pa s, d at start, d at end) from the slow probes: with two logs
    (same strain, two rates) eta = delta(stress)/delta(rate) between them; with
    one, the apparent sigma/rate (which counts the elastic stress as viscous)."""
    s1, r1, d0, d1 = _slow_state(log_path)
    if log_path2 is None:
        if r1 <= 0:
            raise ValueError(f"{log_path}: the strain rate during the eta probe is {r1:g} 1/s (<= 0)")
        return s1 / r1, d0, d1
    s2, r2, _, d2 = _slow_state(log_path2)
    if r1 == r2:
        raise ValueError(f"{log_path}, {log_path2}: the two eta probes ran at the same rate")
    return (s1 - s2) / (r1 - r2), d0, min(d1, d2)


def _checkpoints(folder: Path) -> list[tuple[str, Path]]:
    run = json.loads((folder / "run.json").read_text())
    out = []
    for path in glob.glob(str(folder / run.get("checkpoint_glob", "checkpoints/ckpt.d*.restart"))):
        m = re.search(r"ckpt\.(d[0-9.]+?)\.restart$", path)
        if m:
            out.append((m.group(1), Path(path)))
    return sorted(out, key=lambda x: -float(x[0][1:]))


def run_probes(folder, np: int = 1, levels=None, progress=print) -> list[Path]:
    """Run the G and eta probes from every checkpoint of the run in ``folder``
    (or the checkpoints named in ``levels``, e.g. ``["d0.9"]``); return the logs."""
    folder = Path(folder)
    logs = []
    (folder / "probes").mkdir(exist_ok=True)
    for tag, ckpt in _checkpoints(folder):
        if levels is not None and tag not in levels:
            continue
        for kind in ("G", "eta", "eta2"):
            log = f"probes/{kind}.{tag}.log"
            if progress:
                progress(f"probe {kind} from {ckpt.name}")
            run_deck(None, folder, np=np, name=f"probe_{kind}.lammps", log=log,
                     variables={"ckpt": ckpt.relative_to(folder), "tag": tag})
            logs.append(folder / log)
    return logs


def analyze(folder, fit: bool = True) -> list[ProbeResult]:
    """Measure G, eta and tau at every probed checkpoint of ``folder``; write
    ``rheology.csv`` and ``rheology.json`` there; return the rows (d descending)."""
    folder = Path(folder)
    hold_s = json.loads((folder / "run.json").read_text()).get("probes", {}).get("G", {}).get("hold_s")
    results = []
    for tag, _ in _checkpoints(folder):
        gl, el = folder / "probes" / f"G.{tag}.log", folder / "probes" / f"eta.{tag}.log"
        el2 = folder / "probes" / f"eta2.{tag}.log"
        if not (gl.exists() and el.exists()):
            continue
        G, d0, d1 = probe_G(gl, hold_s)
        eta, _, d2 = probe_eta(el, el2 if el2.exists() else None)
        results.append(ProbeResult(level=tag, d=d0, d_end=min(d1, d2), G_Pa=G, eta_Pa_s=eta))
    if not results:
        raise FileNotFoundError(f"{folder}: no probe logs (run `pyhidem probe {folder}` first)")
    with open(folder / "rheology.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["d", "G_Pa", "eta_Pa_s", "tau_s"])
        for r in results:
            w.writerow([f"{r.d:.6g}", f"{r.G_Pa:.6g}", f"{r.eta_Pa_s:.6g}", f"{r.tau_s:.6g}"])
    doc = {
        "units": {"d": "1 (fraction of intact beams)", "G_Pa": "Pa", "eta_Pa_s": "Pa s", "tau_s": "s"},
        "rows": [{**asdict(r), "tau_s": r.tau_s} for r in results],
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
    G = np.array([r.G_Pa for r in results])
    eta = np.array([r.eta_Pa_s for r in results])
    ok = (G > 0) & (eta > 0) & np.isfinite(G) & np.isfinite(eta)
    if ok.sum() < 2:
        return {"status": f"not fitted: {int(ok.sum())} usable points"}
    try:
        res = theory.fit_run(d[ok], G[ok], eta[ok])
    except Exception as exc:            # too few or degenerate points: say so, don't fail
        return {"status": f"not fitted: {exc}"}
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
    G = np.array([r.G_Pa for r in results])
    eta = np.array([r.eta_Pa_s for r in results])
    ok = (G > 0) & (eta > 0) & np.isfinite(G) & np.isfinite(eta)
    if ok.any():
        made.append(Path(theory.figure4(d[ok], G[ok], eta[ok], None, folder / "figure4.png",
                                        title=f"{folder.name}: G(d), eta(d), tau(d)")))
    if ok.sum() < len(ok) and log:
        log(f"figure4: {int((~ok).sum())} probed level(s) with G or eta <= 0 left out")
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
