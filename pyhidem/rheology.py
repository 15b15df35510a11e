"""Effective rheology from the probes: G(d), eta(d), the relaxation time, the transition.

The probes (:mod:`pyhidem.probes`) continue every checkpoint of a compression
run; :func:`analyze` reads their logs and writes

* ``rheology.csv``: one row per probed damage level, d descending: ``d``,
  ``G_Pa``, ``G_err_Pa``, ``G_status``, ``eta_Pa_s``, ``eta_err_Pa_s``,
  ``eta_status``, ``tau_s``, ``tau_err_s``, ``tau_status``, ``G_affine_Pa``
  (the Voigt upper bound), ``eta_rate_exponent``, ``eta_rate_exponent_err``
  (``*_err``: one sigma, where resolved). A value is written where it was
  resolved or is a bound (``lower_bound``: eta of a solid, set by the probe's
  window); ``nan`` where it is ``unresolved``;
* ``rheology.json``: every measurement with its status, the reason for it,
  its uncertainty and the probe's own numbers; the levels expected and those
  missing or incomplete; the ``transition`` (or ``null`` with the reason); the
  theory fit on resolved values (or why it was left out).

Statuses (SI units throughout):

* G ``resolved``: the unloading ramp was linear and elastic (see
  :func:`pyhidem.probes.measure_G`); ``unresolved`` otherwise, with the reason;
* eta ``resolved``: steady flow under the slow loading; ``lower_bound``: the
  stress rose elastically through the window (a solid); ``unresolved``: the
  ice broke on during the probe, the strain ran away, or a transient;
* tau = eta/G: ``resolved`` when both are, ``lower_bound`` when eta is a lower
  bound and G resolved, else ``unresolved``.
"""

from __future__ import annotations

import csv
import json
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .probes import (
    LATERAL_STRAIN_MAX,
    LOWER_BOUND,
    RESOLVED,
    UNRESOLVED,
    UPPER_BOUND,
    Measurement,
    better_G,
    checkpoint_lateral_strain,
    checkpoints,
    equal_strain_pair,
    is_complete,
    log_path,
    measure_eta_creep,
    measure_eta_rate,
    measure_G,
    measure_G_affine,
    measure_G_tail,
    run_probes,
    unconfined,
    unresolved,
    within_voigt,
)

__all__ = [
    "ProbeResult",
    "analyze",
    "figures",
    "read_rheology",
    "format_table",
    "transition",
    "transition_summary",
    "run_probes",
    "MIN_FIT_POINTS",
]

MIN_FIT_POINTS = 4


@dataclass
class ProbeResult:
    """One probed damage level: its measurements (:class:`~pyhidem.probes.Measurement`)."""

    level: str  # the checkpoint's level, e.g. "d0.9"
    d: float  # damage at the checkpoint (fraction of intact beams)
    G: Measurement
    G_affine: Measurement
    eta: Measurement
    eta2: Measurement | None = None  # the second rate (rate probes)
    #: eta and eta2 judged over the same added strain (:func:`~pyhidem.probes.equal_strain_pair`),
    #: which the rate exponent compares; None where no strain has both resolved
    rate_pair: tuple[Measurement, Measurement] | None = None

    @property
    def G_Pa(self) -> float:
        return self.G.value if self.G.resolved else float("nan")

    @property
    def eta_Pa_s(self) -> float:
        return self.eta.value if self.eta.status in (RESOLVED, LOWER_BOUND) else float("nan")

    @property
    def G_affine_Pa(self) -> float:
        return self.G_affine.value

    @property
    def G_upper_bound(self) -> tuple[float, str]:
        """(Pa, what it is): the tightest upper bound of G where G is not
        resolved: G's own (an unloading that changed the stress less than its
        fluctuations) or G_affine (the Voigt bound); (nan, "") with neither."""
        cands = []
        if self.G.status == UPPER_BOUND and self.G.value > 0:
            cands.append((self.G.value, "G's upper bound"))
        if self.G_affine is not None and self.G_affine.status == UPPER_BOUND and self.G_affine.value > 0:
            cands.append((self.G_affine.value, "G_affine"))
        return min(cands) if cands else (float("nan"), "")

    @property
    def eta_resolved(self) -> bool:
        return self.eta.resolved

    @property
    def d_end(self) -> float:
        """The lowest damage any probe of this level reached."""
        ch = [m.info.get("d_change", 0.0) for m in (self.G, self.eta, self.eta2) if m is not None]
        return self.d * (1.0 - max(ch))

    @property
    def tau(self) -> Measurement:
        """eta / G (s). Where G is unresolved but eta is resolved or a lower
        bound, G_affine (an upper bound of G) makes eta / G_affine a lower
        bound of tau."""
        if not self.G.resolved:
            bound, name = self.G_upper_bound
            if self.eta.status in (RESOLVED, LOWER_BOUND) and bound > 0:
                return Measurement(
                    self.eta.value / bound,
                    LOWER_BOUND,
                    float("nan"),
                    f"G {self.G.status}; G <= {name} = {bound:.3g} Pa, so tau >= eta / {name}",
                )
            return unresolved(f"G {self.G.status}")
        if self.eta.status == RESOLVED:
            v = self.eta.value / self.G.value
            rel = math.hypot(self.eta.uncertainty / self.eta.value, self.G.uncertainty / self.G.value)
            return Measurement(v, RESOLVED, v * rel, "eta / G")
        if self.eta.status == LOWER_BOUND:
            return Measurement(
                self.eta.value / self.G.value, LOWER_BOUND, float("nan"), "eta is a lower bound: so is eta / G"
            )
        return unresolved(f"eta {self.eta.status}")

    @property
    def rate_exponent(self) -> float:
        """n of sigma ~ eps_dot^n from the two rates judged over the same added
        strain (:attr:`rate_pair`), else nan; nan too when its uncertainty (from
        the two stresses') exceeds 0.5. 1: a Newtonian viscosity; 0: a
        rate-independent flow stress (eta ~ 1/eps_dot)."""
        return self._rate_exponent()[0]

    @property
    def rate_exponent_uncertainty(self) -> float:
        """One sigma of :attr:`rate_exponent` (the two stresses' relative
        uncertainties in quadrature over the log of the rates' ratio); nan
        where the exponent is."""
        return self._rate_exponent()[1]

    def _rate_exponent(self) -> tuple[float, float]:
        nan = float("nan")
        if self.rate_pair is None:
            return nan, nan
        a, b = self.rate_pair
        r1, r2 = a.info["strain_rate_1_per_s"], b.info["strain_rate_1_per_s"]
        s1, s2 = a.info["stress_Pa"], b.info["stress_Pa"]
        if not (r1 > 0 and r2 > 0 and s1 > 0 and s2 > 0) or r1 == r2:
            return nan, nan
        span = abs(math.log(r2 / r1))
        unc = math.hypot(a.uncertainty / a.value, b.uncertainty / b.value) / span
        if not unc <= 0.5:
            return nan, nan
        return math.log(s2 / s1) / math.log(r2 / r1), unc

    def to_dict(self) -> dict:
        out = {
            "level": self.level,
            "d": self.d,
            "d_end": self.d_end,
            "G": self.G.to_dict(),
            "G_affine": self.G_affine.to_dict(),
            "eta": self.eta.to_dict(),
            "tau": self.tau.to_dict(),
            "eta_rate_exponent": self.rate_exponent,
            "eta_rate_exponent_err": self.rate_exponent_uncertainty,
        }
        if self.eta2 is not None:
            out["eta2"] = self.eta2.to_dict()
        if self.rate_pair is not None:  # what the exponent compares: both rates over one added strain
            out["eta_rate_pair"] = [m.to_dict() for m in self.rate_pair]
        if self.eta2 is not None and not math.isfinite(self.rate_exponent):
            out["eta_rate_exponent_reason"] = self.rate_exponent_reason
        return out

    @property
    def rate_exponent_reason(self) -> str:
        """Why :attr:`rate_exponent` is nan ("" where it is not)."""
        if math.isfinite(self.rate_exponent):
            return ""
        if self.eta2 is None or not (self.eta.resolved and self.eta2.resolved):
            return "eta is not resolved at both rates"
        if self.rate_pair is None:
            return (
                "no added strain at which both rates flowed (they are compared over one strain: a flowing "
                "rubble's stress still rises with strain)"
            )
        return "its uncertainty exceeds 0.5"


# ---------------------------------------------------------------------------- reading a folder
def _read_level(folder: Path, tag: str, probes: dict, d_tol: float, x_held: bool) -> ProbeResult:
    """The measurements of one level (every probe log complete); with x held
    in the probes, a G above its Voigt bound is none (:func:`within_voigt`),
    and so is a solid's eta loaded faster than it (:func:`measure_eta_rate`)."""
    g_log = log_path(folder, "G", tag)
    G = measure_G(g_log, probes["G"], d_tolerance=0.25 * d_tol)
    G_aff = measure_G_affine(g_log)
    if x_held:
        G = within_voigt(G, G_aff)
    d = G.info["d_start"]
    if not G.resolved and "tail_transits" in probes.get("eta", {}):
        # rubble: G of the state the slow loading reached, where the checkpoint's
        # own state (at rest under the run's confinement) gave none
        tail = measure_G_tail(log_path(folder, "eta", tag), probes["eta"], d_tolerance=0.25 * d_tol)
        if x_held:  # against the Voigt bound of the state it unloaded (the tail's own G_affine)
            tail = within_voigt(tail, measure_G_affine(log_path(folder, "eta", tag)))
        G = better_G(G, tail, "the G probe", "unloaded after the slow loading")
    G_ref = G.value if G.resolved else G_aff.value
    if "creep" in probes:
        eta = measure_eta_creep(log_path(folder, "creep", tag), probes["creep"], d_tolerance=d_tol)
        eta2 = pair = None
    else:
        # with x held no elastic loading is stiffer than G_affine (the Voigt bound)
        upper = G_aff.value if x_held and G_aff.status == UPPER_BOUND else float("nan")
        logs = [log_path(folder, k, tag) for k in ("eta", "eta2")]
        eta, eta2 = (
            measure_eta_rate(lg, probes[k], G_ref, d_tolerance=d_tol, G_upper=upper)
            for lg, k in zip(logs, ("eta", "eta2"))
        )
        pair = equal_strain_pair(logs, (probes["eta"], probes["eta2"]), (eta, eta2), G_ref, d_tol, upper)
    eps_x = checkpoint_lateral_strain(g_log)
    if abs(eps_x) > LATERAL_STRAIN_MAX:
        G, eta = unconfined(G, eps_x), unconfined(eta, eps_x)
        eta2 = unconfined(eta2, eps_x) if eta2 is not None else None
        pair = None
    return ProbeResult(tag, d, G, G_aff, eta, eta2, pair)


def _scene_value(folder: Path, key: str, default):
    """``key`` of the folder's scene.json, ``default`` where it has none."""
    try:
        from .folder import RunFolder

        return json.loads(RunFolder(folder).scene_json.read_text())[key]
    except (OSError, ValueError, KeyError):
        return default


def analyze(folder, fit: bool = True) -> list[ProbeResult]:
    """Measure G, G_affine, eta and tau at every probed checkpoint of
    ``folder``; write ``rheology.csv`` and ``rheology.json`` there; return the
    rows (d descending). A level whose probe logs are missing or incomplete
    (no end line) is left out, with a warning, and listed in rheology.json."""
    from .folder import RunFolder

    rf = RunFolder(folder)
    folder = rf.path
    run = rf.require_run()
    if rf.probe_dir.is_dir():
        rf.check_scene()  # only this scene's probe logs
    probes = run.get("probes", {})
    if "G" not in probes:
        raise ValueError(f"{folder}/run.json names no G probe (a deck from an older pyhidem: write it again)")
    d_tol = float(_scene_value(folder, "probe_d_tolerance", 0.01))
    x_held = _scene_value(folder, "probe_x", None) == "held"
    expected = checkpoints(folder, rf.checkpoint_glob(run))
    if not expected:
        raise FileNotFoundError(f"{folder}: no checkpoints (run `pyhidem run {folder}` first)")
    results, missing = [], []
    for tag, _ in expected:
        bad = [k for k in probes if not is_complete(log_path(folder, k, tag), k)]
        if bad:
            why = ", ".join(f"{k} {'incomplete' if log_path(folder, k, tag).exists() else 'missing'}" for k in bad)
            missing.append({"level": tag, "reason": why})
            warnings.warn(
                f"pyhidem analyze: level {tag} left out: {why} (run `pyhidem probe {folder} --level {tag}`)",
                stacklevel=2,
            )
            continue
        results.append(_read_level(folder, tag, probes, d_tol, x_held))
    results.sort(key=lambda r: -r.d)
    if not results:
        raise FileNotFoundError(
            f"{folder}: none of the {len(expected)} checkpoint level(s) has complete probe "
            f"logs (run `pyhidem probe {folder}` first)"
        )
    _write_csv(folder / "rheology.csv", results)
    doc = {
        "units": {
            "d": "1 (fraction of intact beams)",
            "G_Pa": "Pa",
            "eta_Pa_s": "Pa s",
            "tau_s": "s",
            "G_affine_Pa": "Pa",
            "eta_rate_exponent": "1 (sigma ~ eps_dot^n)",
            "G_err_Pa, eta_err_Pa_s, tau_err_s, eta_rate_exponent_err": "one sigma, in the unit of the value",
        },
        "statuses": {
            "resolved": "measured, with its one-sigma uncertainty",
            "lower_bound": "the true value is at least this (eta of a solid, set by the window)",
            "upper_bound": "the true value is at most this (G_affine, the Voigt bound)",
            "unresolved": "not measured; the reason says why",
        },
        "levels_expected": [t for t, _ in expected],
        "levels_missing": missing,
        "rows": [r.to_dict() for r in results],
        "transition": transition(results),
        "run": run,
        "method": __doc__.strip().split("\n\n")[0],
    }
    if fit:
        doc["fit"] = fit_theory(results)
    (folder / "rheology.json").write_text(json.dumps(doc, indent=1, default=json_default) + "\n")
    return results


def json_default(v):
    """``json.dumps``'s ``default`` for pyhidem's result files: numpy scalars and arrays."""
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.ndarray):
        return v.tolist()
    raise TypeError(f"not JSON serialisable: {type(v).__name__}")


def _write_csv(path: Path, results: list[ProbeResult]) -> None:
    def val(m: Measurement) -> str:
        return f"{m.value:.6g}" if m.status != UNRESOLVED else "nan"

    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "d",
                "G_Pa",
                "G_err_Pa",
                "G_status",
                "eta_Pa_s",
                "eta_err_Pa_s",
                "eta_status",
                "tau_s",
                "tau_err_s",
                "tau_status",
                "G_affine_Pa",
                "eta_rate_exponent",
                "eta_rate_exponent_err",
            ]
        )
        for r in results:
            tau = r.tau
            w.writerow(
                [
                    f"{r.d:.6g}",
                    val(r.G),
                    f"{r.G.uncertainty:.3g}",
                    r.G.status,
                    val(r.eta),
                    f"{r.eta.uncertainty:.3g}",
                    r.eta.status,
                    val(tau),
                    f"{tau.uncertainty:.3g}",
                    tau.status,
                    f"{r.G_affine.value:.6g}",
                    f"{r.rate_exponent:.3g}",
                    f"{r.rate_exponent_uncertainty:.2g}",
                ]
            )


def read_rheology(folder) -> dict[str, np.ndarray]:
    """Columns of ``folder/rheology.csv`` as arrays (status columns as strings)."""
    with open(Path(folder) / "rheology.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = {}
    for k in rows[0] if rows else []:
        col = [row[k] for row in rows]
        out[k] = np.array(col) if k.endswith("_status") else np.array([float(x) for x in col])
    return out


# ---------------------------------------------------------------------------- the loading's peak
#: the peak of a loading is only a lower bound when its last sigma_y is within this
#: share of the largest: the stress was still rising (or level) when the loading stopped
PEAK_CENSORED_SHARE = 0.99


def loading_peak(sigma_y) -> tuple[int, bool]:
    """Where the loading's sigma_y (Pa, in time order) peaks, and whether that
    peak is only a lower bound: the last value is within
    :data:`PEAK_CENSORED_SHARE` of the largest, so the ice had not yet failed."""
    s = np.asarray(sigma_y, dtype=float)
    if s.size == 0 or not np.isfinite(s).any():
        raise ValueError("sigma_y: no finite values")
    k = int(np.nanargmax(s))
    return k, bool(s[-1] >= PEAK_CENSORED_SHARE * s[k])


#: a run's collapse is over once sigma_y has fallen below this share of its peak
COLLAPSED_SHARE = 0.1


def rubble_stress(sigma_y, sigma_x, peak: int) -> dict | None:
    """The run's own deviatoric stress sigma_y - sigma_x (Pa) after its collapse:
    over the thermo rows from the first one after the peak (row ``peak``) where
    sigma_y has fallen below :data:`COLLAPSED_SHARE` of it, to the end; its
    median, 5 and 95 % points and the rows; None where it never fell that far.

    Not a probe's measurement: it is the rubble's stress under the run's own
    loading (x under its pressure and stops). What it is for: at one loading
    rate the bound of eta before the transition is about sigma_peak / rate (a
    solid bounded by what it carried) and the rubble's eta about its flow
    stress over the rate, so the drop one rate can show is about
    log10(sigma_peak / sigma_flow): ``drop_estimate_orders`` with the median,
    ``drop_estimate_range`` over the 5 and 95 % points (None at an end whose
    stress is not positive). An estimate, not a bound: the probes' rubble may
    flow below or above the run's median (sea-ice-rate: 2.27 kPa at its first
    resolved level against a 3.56 kPa median)."""
    sy, sx = np.asarray(sigma_y, float), np.asarray(sigma_x, float)
    after = np.flatnonzero((np.arange(sy.size) > peak) & (sy < COLLAPSED_SHARE * sy[peak]))
    if after.size == 0:
        return None
    dev = (sy - sx)[after[0] :]
    dev = dev[np.isfinite(dev)]
    if dev.size == 0:
        return None
    p05, med, p95 = (float(v) for v in np.percentile(dev, [5, 50, 95]))

    def orders(flow: float) -> float | None:
        return math.log10(sy[peak] / flow) if flow > 0 and sy[peak] > 0 else None

    return {
        "median_Pa": med,
        "p05_Pa": p05,
        "p95_Pa": p95,
        "rows": int(dev.size),
        "drop_estimate_orders": orders(med),
        "drop_estimate_range": [orders(p95), orders(p05)],
    }


#: the strain window (eps_y) over which :func:`loading_modulus` takes the loading's
#: first slope: past the settling's last ringing, before the first beams break
#: (eps_y 4.6e-4 in the sea-ice demo scene)
ELASTIC_EPS = (1e-4, 4e-4)


def loading_modulus(eps_y, sigma_y, before: int | None = None) -> float:
    """The loading's first slope d sigma_y / d eps_y (Pa) over
    :data:`ELASTIC_EPS` (rows before index ``before`` only, e.g. the peak's);
    nan with fewer than 3 rows there."""
    e, s = np.asarray(eps_y, float), np.asarray(sigma_y, float)
    rows = (e > ELASTIC_EPS[0]) & (e < ELASTIC_EPS[1])
    if before is not None:
        rows &= np.arange(e.size) < before
    return float(np.polyfit(e[rows], s[rows], 1)[0]) if rows.sum() >= 3 else float("nan")


#: the collapses of the sea-ice demo scene against their energy ratio B
#: (:func:`collapse_energy_ratio`; bench/collapse_energy_demo.md, from the sweeps' tables;
#: bench/FINDINGS.md, "The collapse's energy"): with B >= 15.5 (15.5-238, all under the signed
#: criterion: alpha 0.35 m with edge pressure 4.7-100 kPa, porosity 0.05-0.1, either lattice
#: orientation; alpha 0.7 m with x held) every collapse pulverised, d at the end 0.000-0.038 of
#: d at the peak (9 runs); with B 9.16-14.5 (porosity 0.2, the signed criterion, alpha 0.35 m)
#: it kept 0.16-0.26 of the beams but only 0.04 of the footprint, crushed but for a few floes
#: (2 runs); with B 0.19-4.05 (the clipped criterion, alpha = 1.4 and 2.8 m with x held, or
#: porosity 0.3 with the study's criterion and alpha) it kept 0.32-0.53 of the beams and
#: 0.17-0.54 of the footprint, in fragments (10 runs). No run had B < 0.19, none between 4.05
#: and 9.16 or between 14.5 and 15.5; none formed a band
COLLAPSE_AGAINST_ENERGY = {
    "pulverised_from": 15.5,
    "crushed_from": 9.16,
    "crushed_up_to": 14.5,
    "fragments_up_to": 4.05,
    "smallest_measured": 0.19,
}


def beam_break_energy(scene) -> float:
    """The energy (J) one beam of the scene holds when it breaks in pure
    tension, E w^2 d0 eps_c^2 / 2 (axial stiffness E w^2 / d0 at the break
    elongation eps_c d0), the mean over its strength classes."""
    eps_c2 = float(np.mean(np.square(scene.strength_levels())))
    return 0.5 * scene.E * scene.w**2 * scene.d0 * eps_c2


def collapse_energy_ratio(
    scene, sigma_peak: float, modulus: float, d_peak: float, n_atoms: int, n_lattice: int
) -> float:
    """B: the elastic energy the ice holds at the peak stress over the energy
    that breaking every beam still intact in tension takes.

    The stored energy is sigma_peak^2 / (2 ``modulus``) over the ice's volume
    (``n_atoms`` particles of the FCC volume d0^3/sqrt 2); with ``modulus`` the
    loading's first slope (:func:`loading_modulus`) it is a lower bound, since
    the diffuse damage before the peak only softens the ice. One beam takes
    :func:`beam_break_energy` to break in tension (one broken by its rotation
    term alone holds of order E I / d0 (eps_c d0 / alpha)^2, 1-4x that for the
    demo's alpha = 0.35 m); ``d_peak`` of the ``n_lattice`` beams of the
    lattice (those left out for porosity included, as the thermo's damage
    counts) are intact. A collapse that releases B times what breaking them
    all takes can break far more than a band of width l (l/L of them)."""
    if not (modulus > 0 and d_peak > 0 and n_atoms > 0 and n_lattice > 0):
        return float("nan")
    volume = n_atoms * scene.d0**3 / math.sqrt(2.0)
    stored = sigma_peak**2 / (2.0 * modulus) * volume
    return float(stored / (d_peak * n_lattice * beam_break_energy(scene)))


# ---------------------------------------------------------------------------- the transition
def transition(rows: list[ProbeResult]) -> dict:
    """The largest fall of eta between a level with a value (resolved, or a
    lower bound above the lower side's value) and the next level below it
    whose eta is resolved (a drop onto a bound or an unresolved value is no
    drop; levels between the two, unresolved ones inside an avalanche or lower
    bounds below the lower side's eta, which allow any drop, are counted in
    ``levels_between_unresolved``).
    ``orders_is_lower_bound`` when the upper side is a lower bound. With no
    such pair: ``{"found": False, "reason": ...}``; a run in which eta rises
    as d falls says so."""
    best = None
    for j, b in enumerate(rows):
        if b.eta.status != RESOLVED:
            continue
        # the nearest level above that says something: a resolved eta, or a lower bound above eta here
        # (a bound below it, e.g. rubble loading elastically for a while, allows any drop and is skipped);
        # unresolved levels inside an avalanche are skipped too, and both are counted
        i = next(
            (
                k
                for k in range(j - 1, -1, -1)
                if rows[k].eta.status == RESOLVED
                or (rows[k].eta.status == LOWER_BOUND and rows[k].eta.value > b.eta.value)
            ),
            None,
        )
        if i is None:
            continue
        a = rows[i]
        orders = math.log10(a.eta.value / b.eta.value)
        if best is None or orders > best[0]:
            best = (orders, i, j)
    if best is None:
        n_res = sum(r.eta.status == RESOLVED for r in rows)
        return {
            "found": False,
            "reason": f"no level with a resolved eta below a level with a value "
            f"(resolved or a lower bound) ({n_res} resolved eta of {len(rows)})",
        }
    orders, i, j = best
    a, b, skipped = rows[i], rows[j], j - i - 1
    # where G on either side of the drop is unresolved, the nearest level beyond it with a resolved G
    near = next((r for r in rows[j:] if r.G.resolved), None) if not b.G.resolved else None
    above = a if a.G.resolved else next((r for r in reversed(rows[:i]) if r.G.resolved), None)
    out = {
        "found": orders > 0,
        "levels_between_unresolved": skipped,
        "d_before": a.d,
        "d_after": b.d,
        "eta_before": a.eta.value,
        "eta_after": b.eta.value,
        "eta_before_status": a.eta.status,
        "eta_after_status": b.eta.status,
        "orders": orders,
        "orders_is_lower_bound": a.eta.status == LOWER_BOUND,
        "G_before": a.G_Pa,
        "G_after": b.G_Pa,
        "G_before_status": a.G.status,
        "G_after_status": b.G.status,
        "G_orders": (math.log10(a.G.value / b.G.value) if a.G.resolved and b.G.resolved else None),
        # G after unresolved but bounded above (its own bound or G_affine): G falls at least this far
        "G_orders_at_least": (
            math.log10(above.G.value / b.G_upper_bound[0])
            if above is not None and not b.G.resolved and b.G_upper_bound[0] > 0
            else None
        ),
        "G_after_upper_bound": (b.G_upper_bound[1] or None) if not b.G.resolved else None,
        "G_before_nearest": (
            None if above is None or above is a else {"level": above.level, "d": above.d, "G": above.G.value}
        ),
        "G_after_nearest": None if near is None else {"level": near.level, "d": near.d, "G": near.G.value},
        "G_orders_nearest": (
            math.log10(above.G.value / near.G.value)
            if near is not None and above is not None and near.G.value > 0
            else None
        ),
    }
    if orders <= 0:
        out["reason"] = "eta does not fall between any two neighbouring levels with a resolved lower side"
    return out


def transition_summary(rows: list[ProbeResult]) -> str:
    """The transition as one line of text, saying what each number is."""
    tr = transition(rows)
    if not tr.get("found"):
        return f"transition: none measured ({tr['reason']})"
    bound = "at least " if tr["orders_is_lower_bound"] else ""
    text = (
        f"transition: eta falls {bound}{tr['orders']:.2f} orders of magnitude between d = {tr['d_before']:.4f} "
        f"({'>= ' if tr['orders_is_lower_bound'] else ''}{tr['eta_before']:.3g} Pa s) and d = "
        f"{tr['d_after']:.4f} ({tr['eta_after']:.3g} Pa s, resolved)"
        + (
            f", {tr['levels_between_unresolved']} level(s) between unresolved or bounded below it"
            if tr["levels_between_unresolved"]
            else ""
        )
    )
    if tr["G_orders"] is not None:
        text += (
            f"; G (resolved on both sides) {tr['G_before']:.3g} -> {tr['G_after']:.3g} Pa, {tr['G_orders']:+.2f} orders"
        )
    else:
        text += f"; G not resolved on both sides ({tr['G_before_status']}, {tr['G_after_status']})"
        up = tr.get("G_before_nearest")
        G_before = up["G"] if up else tr["G_before"]
        if up:
            text += f"; the nearest resolved G above it: {up['G']:.3g} Pa at d = {up['d']:.4f} (level {up['level']})"
        if tr.get("G_orders_at_least") is not None:
            text += (
                f", but G after is at most {tr['G_after_upper_bound']}, so G falls at least "
                f"{tr['G_orders_at_least']:.2f} "
                f"orders ({G_before:.3g} Pa -> <= {10 ** -tr['G_orders_at_least'] * G_before:.3g} Pa)"
            )
        if tr.get("G_orders_nearest") is not None:
            n = tr["G_after_nearest"]
            text += (
                f"; the nearest resolved G below it: {n['G']:.3g} Pa at d = {n['d']:.4f} (level {n['level']}), "
                f"{tr['G_orders_nearest']:.2f} orders below G before"
            )
    return text


# ---------------------------------------------------------------------------- the theory fit
#: the resolved eta a theory fit uses must span at least this factor in d
MIN_FIT_D_SPAN = 1.5


def _fit_resolved(rows: list[ProbeResult]):
    """(RunFit or None, why not): :func:`pyhidem.theory.fit_run` on resolved
    values only, with their uncertainties where every resolved eta has one."""
    from . import theory

    d = np.array([r.d for r in rows])
    eta_res = np.array([r.eta.status == RESOLVED for r in rows])
    n = int(eta_res.sum())
    if n < MIN_FIT_POINTS:
        return None, (
            f"{n} resolved eta value(s), need at least {MIN_FIT_POINTS} "
            f"({int(sum(r.eta.status == LOWER_BOUND for r in rows))} lower bounds are censored, not values)"
        )
    d_res = d[eta_res]
    if d_res.max() < MIN_FIT_D_SPAN * d_res.min():
        return None, (
            f"the {n} resolved eta all lie at d = {d_res.min():.4g}-{d_res.max():.4g} (a span of "
            f"{d_res.max() / d_res.min():.3g}x, need {MIN_FIT_D_SPAN:g}x): they give eta at one damage, not its "
            "dependence on d"
        )
    eta = np.array([r.eta.value if ok else np.nan for r, ok in zip(rows, eta_res)])
    eta_err = np.array([r.eta.uncertainty if ok else np.nan for r, ok in zip(rows, eta_res)])
    G = np.array([r.G_Pa for r in rows])
    G_err = np.array([r.G.uncertainty if r.G.resolved else np.nan for r in rows])
    eta_err = np.where(np.isfinite(eta_err) & (eta_err > 0), eta_err, np.nan)
    use_err = bool(np.all(np.isfinite(eta_err[eta_res])))
    try:
        return theory.fit_run(d, G, eta, G_err=G_err if use_err else None, eta_err=eta_err if use_err else None), ""
    except theory.TheoryError as exc:
        return None, f"{type(exc).__name__}: {exc}"


def fit_theory(rows: list[ProbeResult]) -> dict:
    """The theory fit (:func:`pyhidem.theory.fit_run`) on resolved values only.

    Lower bounds are censored data, never values: they are left out of the
    least squares and checked against the fitted curve afterwards (a bound
    above the fitted eta is listed in ``censored_violations``). Left out, with
    the reason, when fewer than :data:`MIN_FIT_POINTS` resolved eta values
    constrain it. Errors of the fit that mean "these points cannot be
    fitted" (:class:`~pyhidem.theory.TheoryError`) are reported; anything else
    is a bug and raises."""
    res, why = _fit_resolved(rows)
    n = sum(r.eta.status == RESOLVED for r in rows)
    if res is None:
        return {"status": "not fitted", "reason": why, "n_resolved_eta": n}
    errs = all(math.isfinite(r.eta.uncertainty) and r.eta.uncertainty > 0 for r in rows if r.eta.resolved)
    out = {
        "status": "fitted",
        "n_resolved_eta": n,
        "uncertainties": "one sigma" if errs else "from the scatter (covariance)",
        **res.to_dict(),
    }
    low = [r for r in rows if r.eta.status == LOWER_BOUND]
    if low and res.eta_sequence is not None:
        model = np.asarray(res.eta_sequence.curve(np.array([r.d for r in low])), dtype=float)
        out["censored_violations"] = [
            {"level": r.level, "d": r.d, "eta_lower_bound": r.eta.value, "eta_fitted": float(m)}
            for r, m in zip(low, model)
            if m < r.eta.value
        ]
    return out


# ---------------------------------------------------------------------------- output
def format_table(rows: list[ProbeResult]) -> str:
    """The rheology table as text (SI units), every value with its status:
    ``>=`` a lower bound, ``<=`` an upper bound, ``?`` unresolved (the reason
    is in rheology.json); a resolved value with its one-sigma uncertainty,
    relative (``± 1.2%``), the exponent n with its absolute one."""

    def rel(m: Measurement) -> str:
        u = m.uncertainty / abs(m.value) if m.status == RESOLVED and m.value else float("nan")
        return f"±{100 * u:.2g}%" if math.isfinite(u) else ""

    def cell(m: Measurement, width: int = 11, err: bool = True) -> str:
        if m.status == UNRESOLVED:
            return f"{'?':>{width + 2}s}" + (f" {'':7s}" if err else "")
        mark = ">=" if m.status == LOWER_BOUND else ("<=" if m.status == UPPER_BOUND else "  ")
        return f"{mark}{m.value:{width}.4g}" + (f" {rel(m):7s}" if err else "")

    def exponent(r: ProbeResult) -> str:
        n, u = r.rate_exponent, r.rate_exponent_uncertainty
        return f"{n:.2f} ± {u:.2f}".replace("-0.00 ", "0.00 ") if math.isfinite(n) else "?"

    lines = [
        f"{'d':>7s} {'G (Pa)':>13s} {'':7s} {'eta (Pa s)':>13s} {'':7s} {'tau (s)':>13s} {'':7s} "
        f"{'G_affine (Pa)':>14s} {'n (sigma~rate^n)':>16s}"
    ]
    for r in rows:
        lines.append(
            f"{r.d:7.4f} {cell(r.G)} {cell(r.eta)} {cell(r.tau)} {cell(r.G_affine, 12, err=False)} {exponent(r):>16s}"
        )
    lines.append(
        "± one sigma, relative (n: absolute); "
        ">= lower bound (eta of a solid: the stress rose elastically through the probe's window or its extension; tau "
        "of such an eta, or eta / G_affine where G is unresolved); "
        "<= upper bound (G_affine: every particle moved with the mean strain, the Voigt bound, not G; "
        "G where an unloading changed the stress by less than its fluctuations); "
        "? unresolved (reason in rheology.json)"
    )
    return "\n".join(lines)


def figures(folder, results=None, log=print) -> list[Path]:
    """The figures of a run folder (PNG, SI units): Figure 4 (G, eta, tau
    against d with the theory; resolved values as circles, lower bounds as
    triangles, G_affine as grey squares) and, when the run wrote per-atom
    dumps, Figure 3 (fragment sizes, keel depths, strain changes, spectrum)
    and the damage and strain maps of its last dump. A part that cannot be
    made is said through ``log`` and skipped."""
    from .figures import NoFit, figure4

    folder = Path(folder)
    made = []
    if results is None:
        results = analyze(folder, fit=False)
    d = np.array([r.d for r in results])
    G = np.array([r.G_Pa for r in results])
    eta = np.array([r.eta_Pa_s for r in results])
    lower = np.array([r.eta.status == LOWER_BOUND for r in results])
    G_aff = np.array([r.G_affine.value for r in results])
    # every level with something to draw: G, eta (a value or a bound) or G_affine
    ok = np.isfinite(d) & ((eta > 0) | (G > 0) | (G_aff > 0))
    if ok.any():
        fit, _ = _fit_resolved(results)
        made.append(
            Path(
                figure4(
                    d[ok],
                    G[ok],
                    eta[ok],
                    fit if fit is not None else NoFit(),
                    folder / "figure4.png",
                    eta_lower=lower[ok],
                    G_inf=G_aff[ok],
                    title=f"{folder.name}: G(d), eta(d), tau(d)",
                )
            )
        )
    n_bad = int(np.sum(~np.isfinite(G)))
    if n_bad and log:
        log(f"figure4: {n_bad} probed level(s) without a resolved G (not drawn there)")
    if list((folder / "dumps").glob("atoms.*.txt")):
        from .figures import statistics_figures
        from .runstats import run_statistics

        try:
            st = run_statistics(folder)
        except (ValueError, FileNotFoundError) as exc:  # a statistic that cannot be computed here
            if log:
                log(f"figure3: not made ({exc})")
            return made
        statistics_figures(st, folder, title=f"{folder.name}: step {st.step}, d = {st.damage:.3f}")
        made += [folder / "figure3.png", folder / "damage_map.png", folder / "strain_map.png"]
    elif log:
        log("figure3: the run wrote no per-atom dumps (deck option dump_every)")
    return made
