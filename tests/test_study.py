"""pyhidem.study: a named series of scenes run end to end, its cost model, its
summary and its report against the paper (on the tiny study: one tiny sea-ice
member)."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from pyhidem import study as S
from pyhidem.costmodel import throughput
from pyhidem.folder import RunFolder


def _quiet(*_a, **_k):
    pass


def test_cost_counts_the_run_and_the_probes_of_every_checkpoint(tmp_path):
    (c,) = S.study_cost(S.STUDIES["tiny"], tmp_path, np_=2)
    run = RunFolder(tmp_path / "tiny").require_run()
    scene = S.STUDIES["tiny"].members[0].scene()
    n_ckpt = S._n_checkpoints(scene)
    steps = run["total_steps"] + n_ckpt * sum(p["steps"] for p in run["probes"].values())
    most = run["total_steps"] + n_ckpt * sum(p["max_steps"] for p in run["probes"].values())
    # each probe's most steps: its window, the x hold (4 tau), its flow extension and its tail
    assert all(p["max_steps"] > p["steps"] for p in run["probes"].values())
    eta = run["probes"]["eta"]
    tail = 2 * math.ceil(2 * eta["flow_s"] / run["dt_s"])
    assert eta["max_steps"] > math.ceil(eta["flow_s"] / run["dt_s"]) + tail
    assert c["particles"] == run["n_atoms"] and c["steps"] == steps
    rate = throughput(run["n_atoms"], 2)
    assert c["throughput"] == rate and c["core_hours"] == pytest.approx(
        run["n_atoms"] * steps / rate / 3600.0, rel=1e-12
    )
    assert c["wall_s"] == pytest.approx(c["core_hours"] * 3600.0 / 2, rel=1e-12)
    assert c["core_hours_most"] == pytest.approx(run["n_atoms"] * most / rate / 3600.0, rel=1e-12)
    assert c["wall_s_most"] == pytest.approx(c["core_hours_most"] * 3600.0 / 2, rel=1e-12)
    assert not c["done"]


def test_a_study_above_an_hour_needs_yes_and_runs_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(S, "CONFIRM_ABOVE_S", 0.0)
    with pytest.raises(PermissionError, match="--yes"):
        S.run_study("tiny", tmp_path, np_=1, log=_quiet)
    assert not (tmp_path / "tiny" / "log.lammps").exists()


def test_unknown_study_or_member_is_an_error(tmp_path):
    with pytest.raises(ValueError, match="unknown study"):
        S.run_study("no-such-study", tmp_path, log=_quiet)
    with pytest.raises(ValueError, match="L999"):
        S.run_study("tiny", tmp_path, members=["L999"], log=_quiet)


def test_tiny_study_end_to_end_resumes_and_reports_its_own_numbers(tmp_path):
    """The tiny study runs, probes and analyses its member; a second call runs
    nothing again; summary.json holds what rheology.json and the thermo say;
    the report has a row for every paper quantity, with this run's numbers;
    with ``reanalyze`` a third call analyses the member again (its
    rheology.json overwritten beforehand comes back) and runs nothing."""
    lines: list[str] = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary = S.run_study("tiny", tmp_path, np_=1, jobs=2, log=lines.append)
    assert any(ln.startswith("tiny: run on 1 rank") for ln in lines)
    (m,) = summary["members"]
    folder = tmp_path / "tiny"
    run = RunFolder(folder).require_run()
    rj = json.loads((folder / "rheology.json").read_text())
    assert m["particles"] == run["n_atoms"] and m["levels"] == len(rj["rows"])
    rec = json.loads((folder / "study.json").read_text())
    assert rec["throughput_atom_steps_per_core_s"] == pytest.approx(
        run["n_atoms"] * run["total_steps"] / rec["run_wall_s"], rel=1e-9
    )
    assert m["load_max"] >= 0.0 and m["cores"] >= 1  # how busy the machine was, for the timings
    assert 0.0 <= m["d_final"] <= m["d_at_peak"] <= 1.0
    tr = rj["transition"]
    if tr.get("found"):
        d_init = run["n_bonds"] / (run["n_bonds"] + run["n_bonds_left_out"])
        assert m["d_frac_rel"] == pytest.approx(tr["d_before"] / d_init, rel=1e-12)
        assert m["transition"]["orders"] == pytest.approx(tr["orders"])
    report = (tmp_path / "reproduction.md").read_text()
    for name in (
        "d_frac",
        "intact G/d",
        "eta drop",
        "eta drop one rate can show",
        "eta/G after fragmentation",
        "critical exponent",
        "l/L",
        "n(s) exponent",
        "keel depth scale",
        "n(delta eps) exponent",
        "P(k) slope",
    ):
        assert f"| {name}" in report, name
    assert f"{m['particles']:,} particles" in report
    # the demo's loading line says what the summary says of the rubble's stress after the collapse
    words = S.loading_words(folder, S.STUDIES["tiny"].members[0].scene())
    est = (m.get("rubble_stress") or {}).get("drop_estimate_orders")
    assert (f"= {est:.2f} orders" in words) if est is not None else ("After the collapse" not in words)
    assert json.loads((tmp_path / "summary.json").read_text())["members"][0]["levels"] == m["levels"]
    # resumable: a second call finds every stage done and runs nothing; results kept on request
    again: list[str] = []
    S.run_study("tiny", tmp_path, np_=1, jobs=2, log=again.append, results=tmp_path / "kept" / "tiny")
    assert (tmp_path / "kept" / "tiny.md").read_text() == report
    kept = json.loads((tmp_path / "kept" / "tiny" / "tiny" / "rheology.json").read_text())
    assert kept == rj
    assert not any("run on" in ln or "to probe" in ln for ln in again)
    assert any("(done)" in ln for ln in again)
    # after a change of the analysis: --reanalyze analyses the probed member again, runs nothing
    (tmp_path / "tiny" / "rheology.json").write_text("{}")
    third: list[str] = []
    S.run_study("tiny", tmp_path, np_=1, jobs=2, log=third.append, reanalyze=True)
    assert json.loads((tmp_path / "tiny" / "rheology.json").read_text()) == rj
    assert not any("run on" in ln or "to probe" in ln for ln in third)
    assert any("tiny: 0 member(s) to run" in ln for ln in third)


def test_kept_results_leave_out_a_member_not_analysed(tmp_path):
    """--results copies the files of the members analysed, and nothing of one
    whose decks alone were written (sea-ice-size-demo-rate's L200): its
    scene.json and run.json would read as a member that ran."""
    study = S.STUDIES["sea-ice-size-demo-rate"]
    root, dest = tmp_path / "runs", tmp_path / "kept"
    for m in study.members:
        (root / m.name).mkdir(parents=True)
        (root / m.name / "scene.json").write_text("{}")
        (root / m.name / "run.json").write_text("{}")
    (root / "L050" / "rheology.json").write_text("{}")
    (root / "L050" / "study.json").write_text(json.dumps({"analyze_done": True}))
    (root / "summary.json").write_text("{}")
    S.keep_results(study, root, dest)
    assert sorted(p.name for p in dest.iterdir()) == ["L050", "summary.json"]
    assert sorted(p.name for p in (dest / "L050").iterdir()) == [
        "rheology.json",
        "run.json",
        "scene.json",
        "study.json",
    ]


def test_the_drop_one_rate_can_show_is_an_estimate_from_the_run():
    """The report's row: log10(sigma_peak / sigma_flow) with the run's rubble
    stress, labelled an estimate; a summary written before it says so instead
    of claiming the stress never fell; no peak, no estimate."""
    rs = {"median_Pa": 500.0, "p05_Pa": 300.0, "p95_Pa": 800.0, "rows": 40}
    rs |= {"drop_estimate_orders": math.log10(1e6 / 500.0), "drop_estimate_range": [math.log10(1e6 / 800.0), None]}
    q, paper, text, ratio, verdict = S._drop_estimate_row({"peak_sigma_y_Pa": 1e6, "rubble_stress": rs})
    assert text.startswith("3.30 (>= 3.1 over its 5-95 %") and "500 Pa" in text and "estimate" in verdict
    assert "predates" in S._drop_estimate_row({"peak_sigma_y_Pa": 1e6})[2]
    assert "never fell" in S._drop_estimate_row({"peak_sigma_y_Pa": 1e6, "rubble_stress": None})[2]
    assert "no peak" in S._drop_estimate_row({"peak_is_lower_bound": True, "rubble_stress": None})[2]


def test_timings_on_a_shared_machine_are_said_not_to_be_the_cost():
    """A member whose run or probes saw the 1-minute load average above the
    cores (sea-ice-size-demo-rate's rerun of 2026-12-25 shared 2 cores with a
    CI run and a demo: L100 took 1,650 s + 2,390 s against 520 s + 1,540 s
    alone) is flagged, in the report's line and bench/RESULTS.md's table; one
    at or below them, or with no load recorded (older summaries), is not."""
    assert "4.2 on 2 cores" in S.timing_caveat({"load_max": 4.2, "cores": 2})
    assert "not the cost" in S.timing_caveat({"load_max": 4.2, "cores": 2})
    assert S.timing_caveat({"load_max": 2.4, "cores": 2}) == ""  # the member's own 2 ranks and a little more
    assert S.timing_caveat({}) == S.timing_caveat({"load_max": float("nan"), "cores": 2}) == ""


def test_the_ice_shelf_is_compared_with_what_the_paper_says_of_it():
    """The committed sea-ice-rate member read against the ice shelf's paper values:
    its eta drop against about 4 orders, its d_frac against the bound below sea
    ice's 0.74, and every quantity the paper gives no number for shown as "-",
    with no verdict of agreement or disagreement."""
    from pathlib import Path

    summary = json.loads((Path(__file__).parents[1] / "docs/reproduction/sea-ice-rate/summary.json").read_text())
    (m,) = summary["members"]
    sea = {r[0]: r for r in S._rows_of(m, S.PAPER)}
    shelf = {r[0]: r for r in S._rows_of(m, S.PAPER_ICE_SHELF)}
    assert sea.keys() == shelf.keys()
    d_frac = shelf["d_frac (relative to the intact beams)"]
    below = m["d_frac_rel"] < 0.74
    assert d_frac[1].startswith("< 0.74") and d_frac[4] == ("agrees (below it)" if below else "differs (not below it)")
    drop = shelf["eta drop at the transition (orders)"]
    assert drop[1] == "~4" and float(drop[3]) == pytest.approx(m["transition"]["orders"] / 4.0, rel=5e-3)
    tau = "eta/G after fragmentation (s)"
    assert sea[tau][1] == "10" and shelf[tau][1] == "-" and shelf[tau][3] == "-"
    unvalued = [row for row in shelf.values() if row[1] == "-"]
    assert len(unvalued) >= 8
    for q, _paper, _run, ratio, verdict in unvalued:
        assert ratio == "-" and not verdict.startswith(("agrees", "differs")), q


def test_ice_shelf_rate_is_the_shelf_demo_scene_at_the_study_rate(tmp_path):
    (member,) = S.STUDIES["ice-shelf-rate"].members
    scene = member.scene()
    assert (scene.preset, scene.lx, scene.ly, scene.d0) == ("ice-shelf", 1000.0, 1000.0, 20.0)
    assert scene.strain_rate == S.STUDY_RATE and scene.strain_max == 0.02
    assert S.STUDIES["ice-shelf-rate"].paper is S.PAPER_ICE_SHELF


def test_the_demo_rate_size_series_starts_at_the_demo_scene():
    """sea-ice-size-demo-rate's L050 is the scene `make demo` runs (so its report can be
    checked against the README's table), and its other members differ from it in the
    footprint alone."""
    from pyhidem.scene import preset

    demo = preset("sea-ice", "demo", dump_every=4000)
    members = S.STUDIES["sea-ice-size-demo-rate"].members
    assert [m.name for m in members] == ["L050", "L100", "L200"]
    assert members[0].scene() == demo
    for m in members[1:]:
        L = float(m.name[1:])
        assert m.scene() == demo.replace(lx=L, ly=L)


def test_tau_of_a_member_loaded_faster_is_compared_with_the_papers_over_the_rate_ratio():
    """tau ~ sigma_flow / (G rate): a member at 2e-4 1/s (7.2x the study's rate) with
    tau = 2 s is compared with 10 s / 7.2 = 1.39 s (within 3x: agrees), not with 10 s; one at
    the study's rate, or a summary without its rate, with 10 s."""
    m = {"after": {"tau": {"status": "resolved", "value": 2.0, "n": 3}}}
    P = {k: v[0] for k, v in S.PAPER.items()}
    fast = S._after_rows(dict(m, strain_rate_per_s=2e-4), P)[0][-1]
    assert fast.startswith("at 7.2x the study's rate: agrees (within a factor 3)") and "1.39 s" in fast
    assert S._after_rows(dict(m, strain_rate_per_s=S.STUDY_RATE), P)[0][-1] == "differs (not within a factor 3)"
    assert S._after_rows(m, P)[0][-1] == "differs (not within a factor 3)"
    # a lower bound of 5 s: consistent with 10 s, above 3 x 1.39 s
    bound = {"after": {"tau": {"status": "lower_bound", "value": 5.0, "n": 2}}}
    assert S._after_rows(bound, P)[0][-1] == "bound consistent"
    assert S._after_rows(dict(bound, strain_rate_per_s=2e-4), P)[0][-1].startswith(
        "at 7.2x the study's rate: bound above 3 x the paper"
    )


def test_a_member_loaded_faster_than_fracture_was_measured_rate_independent_is_said_to_be_dynamic():
    """The report's differences name a loading faster than the rates at which
    fracture was measured to be rate-independent (the ice shelf's at the study's
    rate: a reach of 500 m, 1.4x the strain per elastic crossing of the fastest), with the factor,
    and say nothing of it for a member within them (sea ice at the study's rate)."""
    from pathlib import Path

    (m,) = json.loads((Path(__file__).parents[1] / "docs/reproduction/sea-ice-rate/summary.json").read_text())[
        "members"
    ]
    shelf = S.STUDIES["ice-shelf-rate"].members[0].scene().rate_excess()
    assert S.STUDIES["sea-ice-rate"].members[0].scene().rate_excess() is None
    assert shelf["factor"] == pytest.approx(1.39, rel=0.01)
    text = " ".join(S._differences([dict(m, rate_excess=shelf)]))
    assert f"{shelf['factor']:.1f}x" in text and "not rate-converged" in text and "500 m" in text
    assert "not rate-converged" not in " ".join(S._differences([dict(m, rate_excess=None)]))


def test_the_peak_stress_is_reported_as_the_beams_damping_s():
    """The peak stress moved 5.5x between beam damping ratios 0.01 and 1.0 in the demo
    scene (bench/fracture_damping_demo.md, fracture_damping_low_demo.md): the member's
    section and the differences say it is a result at the member's damping, with the
    ratios measured; a summary written before the caveat existed prints the peak without
    it."""
    from pathlib import Path

    (m,) = json.loads((Path(__file__).parents[1] / "docs/reproduction/sea-ice-rate/summary.json").read_text())[
        "members"
    ]
    scene = S.STUDIES["sea-ice-rate"].members[0].scene()
    m = dict(m, peak_caveat=scene.peak_caveat())
    section = " ".join(S._member_section(m, S.PAPER))
    assert f"beam_damping = {scene.beam_damping:g}, porosity = {scene.porosity:g} and tension = signed only" in section
    assert "0.75, 0.93, 1.30, 2.98, 4.10 MPa at beam_damping 0.01, 0.03, 0.1, 0.3, 1" in section
    assert "2 of 2 seeds collapsed at 1.265 MPa on average with porosity 0.1, 1 of 2 with 0.05" in section
    assert "beam_damping" in " ".join(S._differences([m]))
    old = dict(m)
    del old["peak_caveat"]
    assert "beam_damping" not in " ".join(S._member_section(old, S.PAPER)) + " ".join(S._differences([old]))


def test_a_d_frac_that_agrees_is_said_to_be_the_lattices():
    """In the demo scene the diffuse damage at the peak was the cube lattice's
    family of beams across the load (d 0.656) or, turned 45 degrees, 0.770
    (bench/fracture_orientation_demo.md): both within 0.1 of the paper's 0.74.
    The d_frac row's agreement and the differences say it is the lattice's; a
    summary written before the caveat existed gives the bare verdict."""
    from pathlib import Path

    (m,) = json.loads((Path(__file__).parents[1] / "docs/reproduction/sea-ice-rate/summary.json").read_text())[
        "members"
    ]
    scene = S.STUDIES["sea-ice-rate"].members[0].scene()
    m = dict(m, d_frac_caveat=scene.d_frac_caveat())
    (row,) = [r for r in S._rows_of(m, S.PAPER) if r[0].startswith("d_frac")]
    assert row[-1] == "agrees (within 0.1), by the lattice's geometry (below)"
    text = " ".join(S._differences([m]))
    assert f"Its d_frac ({m['d_frac_rel']:.3g} of the intact beams) is set by the lattice's geometry" in text
    assert "0.656 (cube), 0.77 (diagonal)" in text
    old = dict(m)
    del old["d_frac_caveat"]
    (row,) = [r for r in S._rows_of(old, S.PAPER) if r[0].startswith("d_frac")]
    assert row[-1] == "agrees (within 0.1)" and "geometry" not in " ".join(S._differences([old]))


def test_a_kept_report_is_rewritten_with_its_scenes_caveats_and_its_own_numbers(tmp_path):
    """``pyhidem study NAME --report --results DIR`` runs nothing: the caveats that
    follow from each member's kept scene.json are taken afresh (a summary written
    before them gains them), every measured number stays the summary's, and a
    folder with no summary is a one-line error."""
    import shutil
    from pathlib import Path

    from pyhidem.cli import main

    kept = tmp_path / "sea-ice-rate"
    shutil.copytree(Path(__file__).parents[1] / "docs/reproduction/sea-ice-rate", kept)
    summary = json.loads((kept / "summary.json").read_text())
    for key in ("peak_caveat", "d_frac_caveat", "rate_excess"):
        summary["members"][0].pop(key, None)
    (kept / "summary.json").write_text(json.dumps(summary))
    assert main(["study", "sea-ice-rate", "--report", "--results", str(kept)]) == 0
    text = (tmp_path / "sea-ice-rate.md").read_text()
    assert (
        "by the lattice's geometry (below)" in text
        and "beam_damping = 0.1, porosity = 0.1 and tension = signed only" in text
    )
    after = json.loads((kept / "summary.json").read_text())["members"][0]
    assert after["d_frac_caveat"] and after["rate_excess"] is None
    assert {k: v for k, v in after.items() if k not in ("peak_caveat", "d_frac_caveat", "rate_excess")} == {
        k: v for k, v in summary["members"][0].items()
    }
    assert main(["study", "sea-ice-rate", "--report", "--results", str(tmp_path / "none")]) == 2
    assert main(["study", "sea-ice-rate", "--report"]) == 2


def test_a_member_that_never_failed_has_no_peak_but_a_lower_bound():
    """The 1 km shelf at the study's rate loaded elastically to 2 % after its
    diffuse damage: its section says there was no peak and gives sigma_y as a
    lower bound, and the differences say the fragmented phase was not reached
    rather than naming the peak a result of the beams' damping."""
    from pathlib import Path

    (m,) = json.loads((Path(__file__).parents[1] / "docs/reproduction/sea-ice-rate/summary.json").read_text())[
        "members"
    ]
    m = dict(m, peak_is_lower_bound=True, peak_sigma_y_Pa=9.42e6, eps_y_at_peak=0.019, eps_y_final=0.019)
    section = " ".join(S._member_section(m, S.PAPER))
    assert "No peak: sigma_y was still rising when the loading stopped, so the peak is >= 9.42e+06 Pa" in section
    text = " ".join(S._differences([m]))
    assert "It had not failed when the loading stopped" in text and "beam_damping" not in text


def test_fragment_statistics_are_compared_from_the_fragmented_phase_only():
    """A member that never fragmented (the 1 km shelf to 2 %) has its last dump's
    statistics called not comparable; a fit whose uncertainty reaches its value
    (a P(k) slope of -10.8 +- 15) is unresolved; the rest are compared."""
    fr = {
        "fragmented_phase": True,
        "size": {"status": "resolved", "value": 2.3, "uncertainty": 0.1},
        "spectrum": {"status": "resolved", "value": -10.8, "uncertainty": 15.0},
    }
    rows = {r[0]: r[-1] for r in S._fragment_rows({"fragments": fr}, {k: v[0] for k, v in S.PAPER.items()})}
    assert rows["n(s) exponent"].startswith("agrees")
    assert rows["P(k) slope"] == "unresolved (its uncertainty is not below its value)"
    rows = {r[0]: r[-1] for r in S._fragment_rows({"fragments": dict(fr, fragmented_phase=False)}, {})}
    assert rows["n(s) exponent"].startswith("not comparable") and rows["P(k) slope"].startswith("not comparable")


def test_an_unresolved_G_after_the_drop_is_reported_with_the_nearest_resolved_one():
    """The transition's G after is unresolved (bounded by G_affine): the report's
    G-drop row gives that bound and the drop to the nearest resolved G below,
    as rheology.json's transition names it."""
    from pathlib import Path

    root = Path(__file__).parents[1] / "docs/reproduction/sea-ice-rate"
    (m,) = json.loads((root / "summary.json").read_text())["members"]
    tr = json.loads((root / "L050/rheology.json").read_text())["transition"]
    m = dict(
        m,
        transition=dict(
            m["transition"], **{k: tr[k] for k in ("G_before_nearest", "G_after_nearest", "G_orders_nearest")}
        ),
    )
    row = {r[0]: r for r in S._rows_of(m, S.PAPER)}["G drop at the transition (orders)"]
    near = tr["G_after_nearest"]
    assert row[2].startswith(f">= {tr['G_orders_at_least']:.2f}")
    assert f"{tr['G_orders_nearest']:.2f} " in row[2] and "to the nearest resolved G below it" in row[2]
    assert f"d = {near['d']:.3g}" in row[2]
    up = tr.get("G_before_nearest")  # G unresolved at the level above the drop: the nearest resolved above it
    assert (up is None) == ("nearest resolved G above it" not in row[2])


def test_the_strain_windows_walk_back_through_the_fragmented_phase_only(monkeypatch, tmp_path):
    """n(delta eps) pools consecutive, non-overlapping 30 s windows that end at
    the last dump and go back while d < d_frac at both ends of each: dumps
    every 15 s, d below d_frac from t = 60 s on; the windows ending at 150,
    120, 90 s count (their starts at 120, 90, 60 s are fragmented), the one
    ending at 60 s does not (it starts at 30 s, before the transition); a dump
    that cannot be read ends the walk there, keeping the windows after it."""
    from types import SimpleNamespace

    import pyhidem.runstats as R

    dt = 0.5
    d_of = {t: (0.9 if t < 60 else 0.3) for t in range(0, 151, 15)}

    def fake(folder, step=None, window=30.0):
        t1 = 150 if step is None else int(step * dt)
        t0 = max(0, t1 - 30)
        return SimpleNamespace(step=int(t1 / dt), step0=int(t0 / dt), time=float(t1), time0=float(t0), damage=d_of[t1])

    monkeypatch.setattr(R, "run_statistics", fake)
    wins = S._fragmented_windows(tmp_path, fake(tmp_path), d_frac=0.74, window=30.0)
    assert [(w.time0, w.time) for w in wins] == [(120.0, 150.0), (90.0, 120.0), (60.0, 90.0)]
    unfragmented = S._fragmented_windows(tmp_path, SimpleNamespace(step=1, step0=0, damage=0.9), 0.74, 30.0)
    assert unfragmented == []

    def unreadable_before_100_s(folder, step=None, window=30.0):
        if step is not None and step * dt < 100:
            raise ValueError("dump unreadable")
        return fake(folder, step, window)

    monkeypatch.setattr(R, "run_statistics", unreadable_before_100_s)
    wins = S._fragmented_windows(tmp_path, fake(tmp_path), d_frac=0.74, window=30.0)
    assert [(w.time0, w.time) for w in wins] == [(120.0, 150.0)]


def test_a_run_that_lammps_stops_after_its_checkpoints_is_probed_and_reported_as_stopped(monkeypatch, tmp_path):
    """A member's run that LAMMPS stops (here: the beams' overshoot check) once
    it has written checkpoints is recorded as stopped, with LAMMPS's first line
    and the step its thermo reached, instead of ending the study, and the
    report says the run stopped. Without a checkpoint the error propagates."""
    import pyhidem.runner as runner
    from pyhidem.launch import LammpsError

    (member,) = S.STUDIES["tiny"].members
    folder = tmp_path / "tiny"
    S._write_member(member, folder)
    msg = "ERROR: Bond hidem/beam: the 5 beams that broke in step 99 had their fracture criterion rise by 4.5 x"

    def stops(folder, **kw):
        raise LammpsError(msg + "\nLast input line: run ${segend} upto")

    monkeypatch.setattr(runner, "run", stops)
    with pytest.raises(LammpsError):
        S._run_stage(member, folder, 1, log=lambda s: None)
    (folder / "checkpoints" / "ckpt.d0.99.restart").write_bytes(b"")
    said = []
    S._run_stage(member, folder, 1, log=said.append)
    rec = S._member_record(folder)
    assert rec["run_stopped"] == msg and "run_done" not in rec
    assert any("STOPPED" in s for s in said)
    m = {"member": "tiny", "L_m": 24.0, "particles": 1, "simulated_s": 1.0, "run_wall_s": 1.0, "run_np": 1}
    m.update(
        throughput_atom_steps_per_core_s=1.0,
        probe_wall_s=1.0,
        levels=1,
        peak_sigma_y_Pa=1.0,
        eps_y_at_peak=1e-3,
        d_at_peak=0.9,
        d_final=0.5,
        eps_y_final=2e-3,
        total_steps=1000,
        run_stopped=msg,
        run_stopped_step=99,
    )
    text = "\n".join(S._member_section(m, S.PAPER))
    assert "**The run stopped at step 99 of 1000**" in text and msg in text


def test_without_a_transition_intact_G_is_taken_before_the_peak_stress_only():
    """Where no transition was found, "intact G/d" may not average fragmented
    levels (the ice shelf's jammed rubble at d = 0.075 has a resolved G): only
    levels at or above the d of the peak stress count."""
    rows = [
        {"d": 0.9, "G": {"status": "resolved", "value": 4.5e8}},
        {"d": 0.8, "G": {"status": "unresolved", "value": 4.0e8}},
        {"d": 0.075, "G": {"status": "resolved", "value": 5.0e7}},
    ]
    g = S._intact_G_over_d(rows, 0.65, "the peak stress")
    assert g["n"] == 1 and g["value"] == pytest.approx(4.5e8 / 0.9)
    none = S._intact_G_over_d(rows[1:], 0.65, "the peak stress (d = 0.65; no transition found)")
    assert none["status"] == "unresolved" and "peak stress" in none["reason"]


def test_a_resumed_runs_logs_are_read_in_the_order_they_were_written(tmp_path):
    """log.lammps holds only the last start of a resumed run; the earlier
    starts' logs (log.lammps.K) come first, K numerically."""
    from pyhidem.folder import RunFolder

    for name in ("log.lammps", "log.lammps.10", "log.lammps.2", "log.lammps.1", "log.lammps.bak"):
        (tmp_path / name).write_text("")
    assert [p.name for p in RunFolder(tmp_path).run_logs()] == [
        "log.lammps.1",
        "log.lammps.2",
        "log.lammps.10",
        "log.lammps",
    ]


def test_the_collapse_s_energy_is_said_against_the_collapses_measured(tmp_path):
    """A member that collapsed carries B (the elastic energy at its peak over the
    energy of breaking its intact beams) from its own thermo, run.json and
    scene.json; the differences name it against the thresholds measured (above
    15.5 every demo collapse pulverised, at 9.16-14.5 they crushed all but a few floes, up
    to 4.05 they left fragments); a
    member without it (a summary written before, or one that never failed)
    says nothing of it."""
    from pyhidem.rheology import COLLAPSE_AGAINST_ENERGY as C
    from pyhidem.rheology import collapse_energy_ratio
    from pyhidem.scene import preset

    (m,) = json.loads((Path(__file__).parents[1] / "docs/reproduction/sea-ice-rate/summary.json").read_text())[
        "members"
    ]
    m = {k: v for k, v in m.items() if k != "collapse_energy_ratio"}  # as a summary written before B
    assert "B = " not in " ".join(S._differences([m]))
    assert f"every collapse measured with B >= {C['pulverised_from']:g} pulverised" in " ".join(
        S._differences([dict(m, collapse_energy_ratio=55.0)])
    )
    assert "left fragments" in S._energy_words(2.0) and "crushed all but a few floes" in S._energy_words(12.0)
    assert "no collapse was measured between B 4.05 and 9.16" in S._energy_words(8.0)
    assert "no collapse was measured between B 14.5 and 15.5" in S._energy_words(15.0)
    assert "no collapse was measured with B below" in S._energy_words(0.1)
    # from a run folder's files: a linear loading to 1 MPa at E_y = 5e8, then a drop
    scene = preset("sea-ice", "tiny")
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "scene.json").write_text(json.dumps(scene.to_dict()))
    (folder / "run.json").write_text(json.dumps({"n_atoms": 1000, "n_bonds": 5400, "n_bonds_left_out": 600}))
    e = np.linspace(0, 3e-3, 301)
    t = {"v_epsy": e, "v_sigy": np.where(e <= 2e-3, 5e8 * e, 1e4), "v_damage": np.full(301, 0.8)}
    b = S.run_energy_ratio(folder, t, 200)
    assert b == pytest.approx(collapse_energy_ratio(scene, 1e6, 5e8, 0.8, 1000, 6000), rel=1e-9)
