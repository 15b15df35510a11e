"""The rheology of a run folder: statuses, the transition, the theory fit and
the files of `pyhidem analyze` on a tiny run end to end."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pyhidem.deck import write_scene
from pyhidem.launch import run_deck
from pyhidem.probes import LOWER_BOUND, RESOLVED, UNRESOLVED, UPPER_BOUND, Measurement, measure_G_affine
from pyhidem.rheology import (
    ProbeResult,
    analyze,
    fit_theory,
    format_table,
    loading_peak,
    read_rheology,
    run_probes,
    transition,
    transition_summary,
)
from pyhidem.scene import preset

BIN = Path(sys.executable).parent


def _m(value, status=RESOLVED, unc=None, **info):
    return Measurement(
        value, status, (0.05 * value if unc is None else unc) if status == RESOLVED else math.nan, "test", info
    )


def _row(level, d, G, eta, G_status=RESOLVED, eta_status=RESOLVED):
    return ProbeResult(level, d, _m(G, G_status), _m(1.1 * G, UPPER_BOUND), _m(eta, eta_status))


def test_a_peak_is_a_lower_bound_only_while_the_stress_still_rises_at_the_end():
    t = np.linspace(0.0, 1.0, 101)
    assert loading_peak(1e6 * t) == (100, True)  # still rising: no failure seen
    assert loading_peak(np.r_[1e6 * t, np.full(10, 0.995e6)]) == (100, True)  # level within 1 %
    assert loading_peak(np.r_[1e6 * t, np.full(10, 0.5e6)]) == (100, False)  # failed: a peak
    with pytest.raises(ValueError, match="no finite"):
        loading_peak([np.nan])


def test_transition_needs_a_resolved_lower_side():
    """The largest fall of eta between neighbouring levels whose lower side is
    resolved: a drop from a lower bound is 'at least'; a larger drop onto an
    unresolved value does not count; G on both sides is given when resolved."""
    rows = [
        _row("d0.9", 0.90, 9e8, 1e12, eta_status=LOWER_BOUND),
        _row("d0.7", 0.70, 7e8, 1e11, eta_status=LOWER_BOUND),
        _row("d0.68", 0.68, 6e8, 1e7),
        _row("d0.5", 0.50, 5e8, 1e3, eta_status=UNRESOLVED),
        _row("d0.3", 0.30, 1e8, 1e6),
    ]
    tr = transition(rows)
    assert tr["found"] and tr["d_before"] == 0.70 and tr["d_after"] == 0.68
    assert tr["orders"] == pytest.approx(4.0) and tr["orders_is_lower_bound"]
    assert tr["eta_before_status"] == LOWER_BOUND and tr["eta_after_status"] == RESOLVED
    assert tr["G_orders"] == pytest.approx(math.log10(7 / 6))
    text = transition_summary(rows)
    assert "at least 4.00 orders" in text and "resolved on both sides" in text
    table = format_table(rows)
    assert table.count(">=") >= 2 and "?" in table and "<=" in table


def test_transition_skips_bounds_below_the_lower_side():
    """Rubble that loads elastically for a while gives lower bounds (here
    >= 8e6) below the resolved eta further down (1.5e7): they allow any drop
    and do not hide the fall from the resolved 6e9 above them; a bound above
    the lower side (>= 2e7 over 1.5e7) is the nearest upper side."""
    rows = [
        _row("d0.59", 0.59, 3.5e8, 6e9),
        _row("e1", 0.0155, 1e7, 1e3, eta_status=UNRESOLVED),
        _row("e2", 0.0107, 1e7, 8e6, eta_status=LOWER_BOUND),
        _row("e3", 0.0086, 1e7, 1.5e7, G_status=UNRESOLVED),
    ]
    tr = transition(rows)
    assert tr["d_before"] == 0.59 and tr["d_after"] == 0.0086 and not tr["orders_is_lower_bound"]
    assert tr["orders"] == pytest.approx(math.log10(6e9 / 1.5e7)) and tr["levels_between_unresolved"] == 2
    # a bound above the lower side is the nearest upper side: the drop from 6e9 happened
    # between 0.59 and 0.0107, onto a bound, and is not claimed
    rows[2] = _row("e2", 0.0107, 1e7, 2e7, eta_status=LOWER_BOUND)
    tr = transition(rows)
    assert tr["d_before"] == 0.0107 and tr["orders_is_lower_bound"]
    assert tr["orders"] == pytest.approx(math.log10(2e7 / 1.5e7))


def test_transition_bounds_the_fall_of_G_by_G_affine():
    """Rubble whose G is unresolved: its G_affine (the Voigt upper bound, here
    1.1 x 2e7) bounds G after, so G falls at least log10(6e8 / 2.2e7) orders;
    with G after resolved there is no bound, the measured fall is given."""
    rows = [_row("d0.6", 0.60, 6e8, 5e9, eta_status=LOWER_BOUND), _row("e0.004", 0.01, 2e7, 1e7, G_status=UNRESOLVED)]
    tr = transition(rows)
    assert tr["G_orders"] is None
    assert tr["G_orders_at_least"] == pytest.approx(math.log10(6e8 / 2.2e7))
    assert f"G falls at least {math.log10(6e8 / 2.2e7):.2f} orders" in transition_summary(rows)
    rows[1] = _row("e0.004", 0.01, 2e7, 1e7)
    assert transition(rows)["G_orders_at_least"] is None
    assert transition(rows)["G_orders"] == pytest.approx(math.log10(30))
    # G's own upper bound (an unloading within the stress's fluctuations), tighter than G_affine, wins
    rows[1] = _row("e0.004", 0.01, 1e6, 1e7, G_status=UPPER_BOUND)
    tr = transition(rows)
    assert (
        tr["G_orders_at_least"] == pytest.approx(math.log10(6e8 / 1e6))
        and tr["G_after_upper_bound"] == "G's upper bound"
    )
    assert rows[1].tau.status == LOWER_BOUND and rows[1].tau.value == pytest.approx(1e7 / 1e6)


def test_transition_names_the_nearest_resolved_G_below_an_unresolved_one():
    """G unresolved at the level below the drop but resolved at a later level
    of the same rubble: the transition names that level and G's fall to it
    (log10(6e8 / 2e7) orders), and says nothing of the kind when G after is
    resolved or no later level has one."""
    rows = [
        _row("d0.6", 0.60, 6e8, 5e9, eta_status=LOWER_BOUND),
        _row("e0.003", 0.058, 2e7, 1e7, G_status=UNRESOLVED),
        _row("e0.004", 0.057, 3e7, 1e7, G_status=UNRESOLVED, eta_status=UNRESOLVED),
        _row("e0.005", 0.057, 2e7, 1e7, eta_status=UNRESOLVED),
    ]
    tr = transition(rows)
    assert tr["G_after_nearest"] == {"level": "e0.005", "d": 0.057, "G": 2e7}
    assert tr["G_orders_nearest"] == pytest.approx(math.log10(30))
    assert "nearest resolved G below it: 2e+07 Pa at d = 0.0570 (level e0.005), 1.48 orders" in transition_summary(rows)
    rows[3] = _row("e0.005", 0.057, 2e7, 1e7, G_status=UNRESOLVED, eta_status=UNRESOLVED)
    assert transition(rows)["G_after_nearest"] is None and "nearest" not in transition_summary(rows)
    rows[1] = _row("e0.003", 0.058, 2e7, 1e7)
    assert transition(rows)["G_after_nearest"] is None


def test_transition_names_the_nearest_resolved_G_above_an_unresolved_one():
    """G unresolved at the level above the drop (its unloading not linear, as
    at sea-ice-rate's last intact level) but resolved one level higher: G
    before is taken there, and the fall to G after's bound (1.1 x 2e7, the
    rows' G_affine) and to the nearest resolved G below are both from it;
    with no resolved G above, neither is claimed."""
    rows = [
        _row("d0.61", 0.61, 3.4e8, 1e9, eta_status=LOWER_BOUND),
        _row("d0.6", 0.60, 6e8, 5e9, G_status=UNRESOLVED, eta_status=LOWER_BOUND),
        _row("e0.003", 0.058, 2e7, 1e7, G_status=UNRESOLVED),
        _row("e0.005", 0.057, 1e7, 1e7, eta_status=UNRESOLVED),
    ]
    tr = transition(rows)
    assert tr["d_before"] == 0.60 and tr["G_before_nearest"] == {"level": "d0.61", "d": 0.61, "G": 3.4e8}
    assert tr["G_orders_at_least"] == pytest.approx(math.log10(3.4e8 / 2.2e7))
    assert tr["G_orders_nearest"] == pytest.approx(math.log10(34))
    text = transition_summary(rows)
    assert "nearest resolved G above it: 3.4e+08 Pa at d = 0.6100" in text and "1.53 orders below G before" in text
    rows[0] = _row("d0.61", 0.61, 3.4e8, 1e9, G_status=UNRESOLVED, eta_status=LOWER_BOUND)
    tr = transition(rows)
    assert tr["G_before_nearest"] is None and tr["G_orders_at_least"] is None and tr["G_orders_nearest"] is None


def test_transition_says_when_eta_rises_or_nothing_is_resolved():
    rising = [_row("a", 0.9, 9e8, 1e9), _row("b", 0.8, 8e8, 1e10)]
    tr = transition(rising)
    assert not tr["found"] and "does not fall" in tr["reason"]
    assert "none measured" in transition_summary(rising)
    bounds = [_row("a", 0.9, 9e8, 1e12, eta_status=LOWER_BOUND), _row("b", 0.8, 8e8, 1e11, eta_status=LOWER_BOUND)]
    tr = transition(bounds)
    assert not tr["found"] and "0 resolved eta" in tr["reason"]


def test_fit_uses_resolved_values_only_and_needs_four():
    """Lower bounds are censored, never values: with three resolved eta the
    fit is left out with the reason (the lower bounds do not count)."""
    rows = [_row(f"d{d}", d, 5e8 * d, 1e12, eta_status=LOWER_BOUND) for d in (0.95, 0.9, 0.85, 0.8)]
    rows += [_row(f"d{d}", d, 3e8 * d, 1e7 * math.exp(5 * d)) for d in (0.6, 0.5, 0.4)]
    fit = fit_theory(rows)
    assert fit["status"] == "not fitted" and "3 resolved eta" in fit["reason"]


def test_resolved_eta_at_one_damage_are_not_fitted_as_a_d_dependence():
    """The sea-ice-rate study's rubble: 17 resolved eta all at d = 0.2172-0.2182
    gave a 'fitted' Maxwell exponent of -58 and l/L at its bound; resolved values
    spanning less than 1.5x in d are eta at one damage, and the fit says so."""
    rows = [_row(f"d{d}", d, 5e8 * d, 1e12, eta_status=LOWER_BOUND) for d in (0.9, 0.8, 0.7)]
    rows += [_row(f"e{k}", 0.2172 + 1e-4 * k, 1.2e7, 2e8 * (1 + 0.01 * k)) for k in range(8)]
    fit = fit_theory(rows)
    assert fit["status"] == "not fitted" and "at one damage" in fit["reason"]


def test_a_crash_in_the_fit_is_not_hidden(monkeypatch):
    """Only the theory's own 'cannot fit these points' errors become a
    reason; anything else (a bug) raises."""
    from pyhidem import theory

    rows = [_row(f"d{d}", d, 3e8 * d, 1e7 * math.exp(5 * d)) for d in (0.7, 0.6, 0.5, 0.4, 0.3)]

    def boom(*a, **k):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(theory, "fit_run", boom)
    with pytest.raises(ZeroDivisionError):
        fit_theory(rows)


def test_tau_status_follows_G_and_eta():
    solid = _row("a", 0.9, 4e8, 2e12, eta_status=LOWER_BOUND)
    assert solid.tau.status == LOWER_BOUND and solid.tau.value == pytest.approx(5e3)
    flow = _row("b", 0.5, 2e8, 2e9)
    assert flow.tau.status == RESOLVED and flow.tau.value == pytest.approx(10.0)
    assert flow.tau.uncertainty == pytest.approx(10.0 * math.hypot(0.05, 0.05))
    # G unresolved: G_affine (1.1e8, an upper bound of G) makes eta / G_affine a lower bound of tau
    noG = _row("c", 0.3, 1e8, 1e9, G_status=UNRESOLVED)
    assert math.isnan(noG.G_Pa)
    assert noG.tau.status == LOWER_BOUND and noG.tau.value == pytest.approx(1e9 / 1.1e8)
    nothing = ProbeResult("d", 0.3, _m(1e8, UNRESOLVED), _m(1.1e8, UPPER_BOUND), _m(1e9, UNRESOLVED))
    assert nothing.tau.status == UNRESOLVED


def test_the_table_and_the_csv_give_each_resolved_value_its_uncertainty(tmp_path):
    """A resolved value is printed with its one-sigma uncertainty (relative),
    a bound and an unresolved value with none; rheology.csv has the same
    uncertainties, tau's propagated from eta's and G's in quadrature."""
    from pyhidem.rheology import _write_csv

    rows = [
        ProbeResult("a", 0.9, _m(4e8, unc=8e6), _m(4.4e8, UPPER_BOUND), _m(2e12, LOWER_BOUND)),
        ProbeResult("b", 0.5, _m(2e8, unc=2e7), _m(2.2e8, UPPER_BOUND), _m(2e9, unc=6e7)),
    ]
    lines = format_table(rows).splitlines()
    assert "±2%" in lines[1] and lines[1].count("±") == 1  # G only: eta and tau are bounds
    # G 10 %, eta 3 %, tau = eta / G with hypot(0.1, 0.03) = 10.4 %
    assert "±10%" in lines[2] and "±3%" in lines[2] and "±10%" in lines[2].split("±3%")[1]
    _write_csv(tmp_path / "rheology.csv", rows)
    table = read_rheology(tmp_path)
    assert table["G_err_Pa"] == pytest.approx([8e6, 2e7], rel=1e-3)
    assert math.isnan(table["tau_err_s"][0]) and math.isnan(table["eta_rate_exponent_err"][1])
    assert table["tau_err_s"][1] == pytest.approx(10.0 * math.hypot(0.1, 0.03), rel=5e-3)  # 3 digits


def test_the_rubble_stress_after_the_collapse_and_the_drop_it_allows():
    """The run's sigma_y - sigma_x from the first row after the peak below 10 %
    of it, to the end: a load to 1 MPa, a collapse, then rubble at 2 kPa
    against sigma_x 1.5 kPa (+-100 Pa) gives a median of 500 Pa and
    log10(1e6 / 500) = 3.30 orders; the rows of the collapse above 10 % of
    the peak are not counted; no collapse, no estimate."""
    from pyhidem.rheology import rubble_stress

    rng = np.random.default_rng(1)
    load = np.linspace(0.0, 1e6, 50)
    fall = np.array([6e5, 3e5, 1.2e5])  # the avalanche, still above 10 % of the peak
    rubble = 2000.0 + rng.uniform(-100.0, 100.0, 201)
    sy = np.r_[load, fall, rubble]
    sx = np.r_[np.full(load.size + fall.size, 1500.0), np.full(rubble.size, 1500.0)]
    rs = rubble_stress(sy, sx, 49)
    assert rs["rows"] == 201
    assert rs["median_Pa"] == pytest.approx(500.0, abs=20.0)
    assert rs["p05_Pa"] < rs["median_Pa"] < rs["p95_Pa"] and rs["p95_Pa"] - rs["p05_Pa"] < 200.0
    assert rs["drop_estimate_orders"] == pytest.approx(math.log10(1e6 / rs["median_Pa"]), rel=1e-12)
    lo, hi = rs["drop_estimate_range"]
    assert lo < rs["drop_estimate_orders"] < hi
    # a rubble whose stress turns negative at times: no upper end of the range
    sx2 = sx.copy()
    sx2[-100:] = 2600.0
    assert rubble_stress(sy, sx2, 49)["drop_estimate_range"][1] is None
    # still rising, or levelled off above 10 % of the peak: no collapse, no estimate
    assert rubble_stress(load, np.zeros_like(load), 49) is None
    assert rubble_stress(np.r_[load, fall], np.zeros(53), 49) is None


def test_G_affine_reads_the_central_difference(tmp_path):
    log = tmp_path / "G.log"
    log.write_text("x\nPROBE G inst strain 1e-05 splus 5000 sminus -3000\ny\n")
    m = measure_G_affine(log)
    assert m.value == pytest.approx(8000 / 2e-5) and m.status == UPPER_BOUND
    log.write_text("no affine step here\n")
    assert measure_G_affine(log).status == UNRESOLVED
    log.write_text("PROBE G inst strain 0 splus 2 sminus 0\n")
    with pytest.raises(ValueError, match="strain 0"):
        measure_G_affine(log)


@pytest.mark.mpi
def test_G_affine_on_two_ranks(tmp_path):
    """The affine steps and the virial sum do not depend on the domain
    decomposition: G_affine of the same checkpoint on 1 and 2 ranks agree to 1e-9."""
    scene = preset("sea-ice", "tiny", eps_c=1.0, alpha=0.0, strain_max=1e-3, checkpoint_strain_every=None)
    write_scene(scene, tmp_path)
    run_deck(None, tmp_path)
    shutil.copy(tmp_path / "checkpoints" / "final.restart", tmp_path / "checkpoints" / "ckpt.d1.restart")
    got = []
    for np_ in (1, 2):
        (log,) = [p for p in run_probes(tmp_path, np=np_, progress=None, levels=["d1"]) if p.name.startswith("G.")]
        got.append(measure_G_affine(log).value)
    assert got[0] > 1e8
    assert got[1] == pytest.approx(got[0], rel=1e-9)


@pytest.mark.mpi
def test_ice_shelf_tiny_end_to_end_on_two_ranks(tmp_path):
    """The ice-shelf tiny preset, run on 2 ranks and probed: at least three
    levels with a resolved G (each at most 1.1 x its affine bound), no
    unresolved level without a reason, and no LAMMPS warning but the known
    ones (a restart read on another rank count; a new thermo_style after
    thermo_modify): the comm-cutoff warning of the keeled body is gone."""
    for cmd in (
        ["deck", "ice-shelf", "--size", "tiny", "--out", str(tmp_path)],
        ["run", str(tmp_path), "--np", "2", "--quiet"],
        ["probe", str(tmp_path), "--quiet"],
        ["analyze", str(tmp_path), "--no-figures"],
    ):
        proc = subprocess.run([str(BIN / "pyhidem")] + cmd, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    # analyze ends with the run's loading line, read from its thermo
    assert "\nloading: Peak sigma_y " in proc.stdout or "\nloading: No peak" in proc.stdout, proc.stdout
    table = read_rheology(tmp_path)
    res_G = table["G_status"] == RESOLVED
    assert res_G.sum() >= 3
    assert np.all(table["G_Pa"][res_G] <= 1.1 * table["G_affine_Pa"][res_G])
    known = ("Restart file used different # of processors", "New thermo_style command")
    logs = [tmp_path / "log.lammps"] + sorted((tmp_path / "probes").glob("*.log"))
    warnings = {
        ln.strip()
        for f in logs
        for ln in f.read_text().splitlines()
        if ln.startswith("WARNING") and not any(k in ln for k in known)
    }
    assert warnings == set()


def test_analyze_a_tiny_run_end_to_end(tmp_path):
    """deck -> run -> probe -> analyze on the tiny sea-ice preset (the CLI):
    every checkpoint level is in rheology.csv with a status for G, eta and
    tau; at least three levels have a resolved G, each within 10 % of the
    affine bound or below it; eta of the intact ice is a lower bound (a
    solid: its stress over the loading rate, > 1e8 Pa s), never a value; the fit says
    whether it was made and why; the files agree."""
    for cmd in (
        ["deck", "sea-ice", "--size", "tiny", "--out", str(tmp_path)],
        ["run", str(tmp_path), "--quiet"],
        ["probe", str(tmp_path), "--quiet"],
        ["analyze", str(tmp_path), "--no-figures"],
    ):
        proc = subprocess.run([str(BIN / "pyhidem")] + cmd, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    table = read_rheology(tmp_path)
    n_ckpt = len(list((tmp_path / "checkpoints").glob("ckpt.*.restart")))
    assert len(table["d"]) == n_ckpt >= 8
    assert np.all(np.diff(table["d"]) <= 0)
    statuses = {RESOLVED, LOWER_BOUND, UNRESOLVED}
    for col in ("G_status", "eta_status", "tau_status"):
        assert set(table[col]) <= statuses | ({UPPER_BOUND} if col == "G_status" else set())
    res_G = table["G_status"] == RESOLVED
    assert res_G.sum() >= 3
    assert np.all(table["G_Pa"][res_G] > 0)
    assert np.all(table["G_Pa"][res_G] <= 1.1 * table["G_affine_Pa"][res_G])
    assert np.all(np.isnan(table["G_Pa"][table["G_status"] == UNRESOLVED]))
    upper = table["G_status"] == UPPER_BOUND  # an unloading within the fluctuations
    assert np.all(table["G_Pa"][upper] > 0)
    intact = table["d"] > 0.999
    assert intact.any() and set(table["eta_status"][intact]) <= {LOWER_BOUND, UNRESOLVED}
    # the bound of a solid loaded at 1e-3 1/s: its stress (> 1e5 Pa) over the rate
    assert np.all(table["eta_Pa_s"][intact & (table["eta_status"] == LOWER_BOUND)] > 1e8)
    doc = json.loads((tmp_path / "rheology.json").read_text())
    assert len(doc["rows"]) == n_ckpt and doc["levels_missing"] == []
    for row in doc["rows"]:
        for key in ("G", "eta", "tau"):
            assert row[key]["status"] in statuses and row[key]["reason"]
    assert doc["fit"]["status"] in ("fitted", "not fitted")
    if doc["fit"]["status"] == "not fitted":
        assert "resolved eta" in doc["fit"]["reason"] or "Error" in doc["fit"]["reason"]
    tr = doc["transition"]
    assert ("found" in tr) and (tr["found"] or tr["reason"])
    # where eta is resolved on both sides of a fall in d, eta falls with d (the sign of the trend)
    res = [r for r in doc["rows"] if r["eta"]["status"] == RESOLVED]
    if len(res) >= 2:
        assert res[0]["eta"]["value"] >= res[-1]["eta"]["value"] or res[0]["d"] - res[-1]["d"] < 0.05


def test_a_missing_or_cut_log_is_named_not_dropped(tmp_path):
    """analyze lists every expected level: a deleted log and a log cut before
    its end line are named in rheology.json (and warned about), never used."""
    scene = preset("sea-ice", "tiny", eps_c=1.0, alpha=0.0, strain_max=8e-4, checkpoint_strain_every=2.5e-4)
    write_scene(scene, tmp_path)
    run_deck(None, tmp_path)
    run_probes(tmp_path, progress=None)
    (tmp_path / "probes" / "eta.e0.00025.log").unlink()
    g = tmp_path / "probes" / "G.e0.0005.log"
    g.write_text(g.read_text()[: len(g.read_text()) // 3])
    with pytest.warns(UserWarning, match="left out"):
        rows = analyze(tmp_path, fit=False)
    assert [r.level for r in rows] == ["e0.00075"]
    doc = json.loads((tmp_path / "rheology.json").read_text())
    missing = {m["level"]: m["reason"] for m in doc["levels_missing"]}
    assert "eta missing" in missing["e0.00025"] and "G incomplete" in missing["e0.0005"]


def test_probe_refuses_an_unknown_level_or_no_checkpoints(tmp_path):
    write_scene(preset("sea-ice", "tiny"), tmp_path)
    with pytest.raises(FileNotFoundError, match="no checkpoints"):
        run_probes(tmp_path, progress=None)
    (tmp_path / "checkpoints" / "ckpt.d0.9.restart").write_text("x")
    with pytest.raises(ValueError, match="d0.5"):
        run_probes(tmp_path, levels=["d0.5"], progress=None)


def test_figure4_without_any_resolved_G(tmp_path):
    """A run whose G probes were all unresolved still gets its Figure 4 (eta
    and its lower bounds drawn, the G panel says so)."""
    from pyhidem.figures import figure4

    d = np.array([0.9, 0.8, 0.7, 0.6])
    path = figure4(
        d,
        np.full(4, np.nan),
        np.array([1e11, 1e10, 1e7, 1e6]),
        None,
        tmp_path / "f4.png",
        eta_lower=np.array([True, True, False, False]),
    )
    assert path.stat().st_size > 10_000


def _shift_eps_x(log: Path, shift: float) -> None:
    """Add ``shift`` to the v_epsx column of every thermo row of a probe log."""
    out, col = [], None
    for line in log.read_text().splitlines():
        words = line.split()
        if "v_epsx" in words:
            col = words.index("v_epsx")
        elif col is not None and len(words) > col and words[0].isdigit():
            try:
                words[col] = repr(float(words[col]) + shift)
                line = " ".join(words)
            except ValueError:
                col = None
        else:
            col = None if words[:2] == ["Loop", "time"] else col
        out.append(line)
    log.write_text("\n".join(out) + "\n")


def test_a_level_whose_ice_left_its_x_edges_is_unresolved_not_a_value(tmp_path):
    """The same probe logs with the whole eps_x column moved by -0.3 (the ice spread
    30 % sideways before the checkpoint, as the demo's rubble did, 24-53 %) and by
    +0.01 (within LATERAL_STRAIN_MAX): differences and rates are unchanged, so every
    measurement is the same, but at -0.3 G and both etas of that level are unresolved,
    saying why and keeping what was measured; the other levels are untouched."""
    from pyhidem.probes import LATERAL_STRAIN_MAX

    scene = preset("sea-ice", "tiny", eps_c=1.0, alpha=0.0, strain_max=8e-4, checkpoint_strain_every=2.5e-4)
    write_scene(scene, tmp_path)
    run_deck(None, tmp_path)
    run_probes(tmp_path, progress=None)
    before = {r.level: r for r in analyze(tmp_path, fit=False)}
    assert 0.01 < LATERAL_STRAIN_MAX < 0.3
    for kind in ("G", "eta", "eta2"):
        _shift_eps_x(tmp_path / "probes" / f"{kind}.e0.0005.log", -0.3)
        _shift_eps_x(tmp_path / "probes" / f"{kind}.e0.00075.log", 0.01)
    after = {r.level: r for r in analyze(tmp_path, fit=False)}
    assert after.keys() == before.keys()
    for level, row in after.items():
        old = before[level]
        pairs = [(row.G, old.G), (row.eta, old.eta), (row.eta2, old.eta2)]
        if level != "e0.0005":
            for new, was in pairs:
                assert (new.status, new.reason) == (was.status, was.reason)
                assert new.value == pytest.approx(was.value, rel=1e-9, nan_ok=True)
            continue
        for new, was in pairs:
            assert new.status == UNRESOLVED and "did not hold the ice" in new.reason and "0.3" in new.reason
            assert new.info["status_as_measured"] == was.status
            assert new.info["value_as_measured"] == pytest.approx(was.value, rel=1e-9, nan_ok=True)
            assert new.info["eps_x_at_checkpoint"] == pytest.approx(
                was.info.get("eps_x_at_checkpoint", 0.0) - 0.3, abs=0.01
            )
        assert row.tau.status == UNRESOLVED


def test_a_beam_s_break_energy_is_the_plugin_s_bond_energy_at_eps_c(tmp_path):
    """beam_break_energy (used by the collapse's energy ratio B) against the
    plugin's own bond energy of one beam stretched to eps_c: within 1e-6."""
    from beamutil import pair_commands
    from conftest import read_thermo, run_lmp

    from pyhidem.rheology import beam_break_energy

    scene = preset("sea-ice", "tiny")
    d0, eps_c = scene.d0, scene.eps_c
    deck = pair_commands((0, 0, 0), (d0, 0, 0), d0=d0, E=scene.E, nu=scene.nu, w=scene.w, eps_c=eps_c, alpha=0.0)
    # the first run records the rest frame; then the tip is moved to just below the break
    deck += f"run 0\ngroup tip id 2\ndisplace_atoms tip move {0.999999 * eps_c * d0!r} 0 0 units box\nrun 0\n"
    run_lmp(deck, tmp_path)
    runs = read_thermo((tmp_path / "log.lammps").read_text())
    assert runs[0]["E_bond"][-1] == 0 and runs[-1]["f_hidem_beam[1]"][-1] == 0  # at rest, then unbroken
    ebond = runs[-1]["E_bond"][-1]
    assert ebond == pytest.approx(beam_break_energy(scene) * 0.999999**2, rel=1e-6)
    # the strength classes: the mean of eps_c^2, not the square of the mean
    weibull = scene.replace(strength_weibull=3.0, strength_types=4)
    levels = np.asarray(weibull.strength_levels())
    assert beam_break_energy(weibull) == pytest.approx(0.5 * scene.E * scene.w**2 * d0 * np.mean(levels**2), rel=1e-12)
    assert beam_break_energy(weibull) > beam_break_energy(scene)


def test_the_collapse_energy_ratio_is_the_stored_energy_over_the_intact_beams():
    """B for the demo slab's lattice: the stored energy sigma^2 / 2M over the
    lattice builder's own volume, over d x the lattice's beams x one beam's
    energy; B = 1 at the sigma that balances them, and B ~ sigma^2 / (M d)."""
    from pyhidem.deck import _build_body
    from pyhidem.rheology import beam_break_energy, collapse_energy_ratio

    scene = preset("sea-ice", "demo")
    body = _build_body(scene).body
    n, n_lattice, M, d = body.n_particles, body.n_bonds_full, 4.9e8, 0.6
    sigma_1 = math.sqrt(2.0 * M * d * n_lattice * beam_break_energy(scene) / body.volume)
    assert collapse_energy_ratio(scene, sigma_1, M, d, n, n_lattice) == pytest.approx(1.0, rel=1e-12)
    assert collapse_energy_ratio(scene, 3 * sigma_1, M, d, n, n_lattice) == pytest.approx(9.0, rel=1e-12)
    assert collapse_energy_ratio(scene, sigma_1, M / 2, d / 2, n, n_lattice) == pytest.approx(4.0, rel=1e-12)
    # the demo's own collapse (1.30 MPa at M = E_y 4.906e8, d 0.587) stored ~55x what breaking every beam takes
    assert 40 < collapse_energy_ratio(scene, 1.30e6, 4.906e8, 0.587, n, n_lattice) < 70
    assert math.isnan(collapse_energy_ratio(scene, 1e6, 0.0, d, n, n_lattice))


def test_the_loading_modulus_is_the_slope_before_the_first_breaks():
    from pyhidem.rheology import loading_modulus

    e = np.linspace(0, 1e-3, 101)
    s = np.where(e < 5e-4, 5e8 * e, 2.5e5 + 1e8 * (e - 5e-4))  # softens past 5e-4
    assert loading_modulus(e, s) == pytest.approx(5e8, rel=1e-9)
    assert math.isnan(loading_modulus(e, s, before=10))  # rows before the window only
