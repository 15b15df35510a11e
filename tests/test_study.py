"""pyhidem.study: a named series of scenes run end to end, its cost model, its
summary and its report against the paper (on the tiny study: one tiny sea-ice
member)."""

from __future__ import annotations

import json
import warnings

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
    assert c["particles"] == run["n_atoms"] and c["steps"] == steps
    rate = throughput(run["n_atoms"], 2)
    assert c["throughput"] == rate and c["core_hours"] == pytest.approx(
        run["n_atoms"] * steps / rate / 3600.0, rel=1e-12
    )
    assert c["wall_s"] == pytest.approx(c["core_hours"] * 3600.0 / 2, rel=1e-12)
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
    the report has a row for every paper quantity, with this run's numbers."""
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
    assert json.loads((tmp_path / "summary.json").read_text())["members"][0]["levels"] == m["levels"]
    # resumable: a second call finds every stage done and runs nothing; results kept on request
    again: list[str] = []
    S.run_study("tiny", tmp_path, np_=1, jobs=2, log=again.append, results=tmp_path / "kept" / "tiny")
    assert (tmp_path / "kept" / "tiny.md").read_text() == report
    kept = json.loads((tmp_path / "kept" / "tiny" / "tiny" / "rheology.json").read_text())
    assert kept == rj
    assert not any("run on" in ln or "to probe" in ln for ln in again)
    assert any("(done)" in ln for ln in again)
