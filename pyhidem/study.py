"""Studies: named series of scenes run end to end, and their report against the paper.

``pyhidem study NAME --out DIR`` writes, runs, probes and analyses every member
of a study in ``DIR/<member>/`` (resumable: a member's finished stages are kept,
an interrupted run resumes from its restart), then writes ``DIR/summary.json``
(what each member measured, with statuses) and ``DIR/reproduction.md`` (a
table per member against the paper, SPEC.md section 5, and the trend with
size). The cost is printed before anything runs; above an hour of wall time the
command needs ``--yes``.

Every number of the report comes from the members' own files (``rheology.json``,
the thermo log, the dumps); the paper's values are :data:`PAPER` (sea ice) and
:data:`PAPER_ICE_SHELF`.
"""

from __future__ import annotations

import json
import math
import os
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "Member",
    "Study",
    "STUDIES",
    "PAPER",
    "study_cost",
    "run_study",
    "summarize",
    "write_report",
    "rewrite_report",
]

#: the study's loading rate: 10 % strain in one hour (SPEC section 4), 1/s
STUDY_RATE = 0.1 / 3600.0
#: a study above this wall time (s) needs --yes
CONFIRM_ABOVE_S = 3600.0

#: the paper's numbers (SPEC.md section 5, sea ice), with the unit of each
PAPER = {
    "d_frac": (0.74, "1 (relative to the intact beams)"),
    "G_intact_over_d": (1e9, "Pa"),
    "eta_drop_orders": (5.0, "orders of magnitude"),
    "tau_after_s": (10.0, "s"),
    "critical_exponent": (3.0, "1"),
    "l_over_L": (0.02, "1"),
    "size_exponent": (2.2, "1"),
    "keel_h0_m": (2.25, "m"),
    "strain_exponent": (2.4, "1"),
    "spectrum_slope": (-1.0, "1"),
}

#: what the paper says of the ice shelf (SPEC.md section 5): the drop of eta about one
#: order of magnitude smaller than sea ice's, more damage needed to reach the transition
#: (d_frac below sea ice's 0.74); no other number. A value of None has no paper value to
#: compare with (the report says so); ``d_frac_below`` is the bound the shelf's d_frac
#: should lie under
PAPER_ICE_SHELF = {
    **{k: (None, unit) for k, (_, unit) in PAPER.items()},
    "eta_drop_orders": (4.0, "orders of magnitude"),
    "d_frac_below": (PAPER["d_frac"][0], "1 (relative to the intact beams)"),
}


@dataclass(frozen=True)
class Member:
    """One scene of a study: a preset and size with overrides (SI units)."""

    name: str
    preset: str
    size: str
    overrides: dict = field(default_factory=dict)

    def scene(self):
        from .scene import preset

        return preset(self.preset, self.size, **self.overrides)


@dataclass(frozen=True)
class Study:
    """A named series of members and what it is for."""

    name: str
    purpose: str
    members: tuple
    #: the paper's values this study is compared with
    paper: dict = field(default_factory=lambda: dict(PAPER))


def _sea_ice(L: float) -> Member:
    # the demo scene (50 m, 10 m thick, d0 = 2 m) at the study's rate, to 2 % strain,
    # strain checkpoints every 0.1 % as the demo has; atom dumps every 32,000 steps
    # (14.4 s) for the fragment statistics over the study's 30 s windows (the
    # committed docs/reproduction/sea-ice-rate run predates them: it wrote none)
    return Member(
        f"L{int(L):03d}",
        "sea-ice",
        "demo",
        {"lx": float(L), "ly": float(L), "strain_rate": STUDY_RATE, "strain_max": 0.02, "dump_every": 32000},
    )


def _sea_ice_demo_rate(L: float) -> Member:
    # the demo scene as `make demo` runs it (2e-4 1/s to 1 %, 7x the study's rate; its
    # fracture measured rate-independent down to 5e-5 1/s at 50 m, bench/FINDINGS.md),
    # widened to L x L: the size series with probes at a cost the study's rate does not
    # allow here (L050 is the demo scene itself); atom dumps every 4,000 steps as the demo's
    return Member(f"L{int(L):03d}", "sea-ice", "demo", {"lx": float(L), "ly": float(L), "dump_every": 4000})


STUDIES = {
    "tiny": Study(
        "tiny",
        "the tiny sea-ice scene (24 m, loaded fast): a quick check of the study pipeline, not a reproduction",
        (Member("tiny", "sea-ice", "tiny", {}),),
    ),
    "sea-ice-rate": Study(
        "sea-ice-rate",
        "sea ice 50 m x 50 m x 10 m, d0 = 2 m, at the study's rate (2.8e-5 1/s) to 2 % strain",
        (_sea_ice(50),),
    ),
    "sea-ice-size": Study(
        "sea-ice-size",
        "the sea-ice-rate scene at L = 50, 100 and 200 m: the finite-size trend",
        (_sea_ice(50), _sea_ice(100), _sea_ice(200)),
    ),
    "sea-ice-size-demo-rate": Study(
        "sea-ice-size-demo-rate",
        "the demo scene (sea ice, 10 m thick, d0 = 2 m) at its own rate (2e-4 1/s, 7x the study's) to 1 % "
        "strain, at L = 50, 100 and 200 m: the finite-size trend with probes",
        (_sea_ice_demo_rate(50), _sea_ice_demo_rate(100), _sea_ice_demo_rate(200)),
    ),
    # the ice-shelf demo scene (1 km, d0 = 20 m) at the study's rate: the cost model gives
    # it 1.0 core-hour against sea-ice-rate's 1.6 (3.0 measured), the largest of the sizes
    # tried (240, 400, 600, 800, 1000 m) near that cost. Uniformly 100 m thick, as the
    # shelf's tiny scene: with the demo's keels to 200 m the body broke under its own
    # buoyancy as it was loaded (d = 0.76 at eps_y = 7e-5, 0.50 at 5.6e-4, measured);
    # atom dumps every 3,200 steps (14.4 s at its 4.5e-3 s step), as sea ice's. Half the
    # presets' time step (safety 0.35): at 0.7 its avalanche's rubble, hitting the spread stops
    # at 1-2 m/s, broke beams by up to 10 eps_c L0 in one step and the run stopped on the
    # beams' overshoot check at 145 s (without spread stops it spread to eps_x -0.16 and
    # stopped on the same check at 450 s); the dumps stay every 14.4 s. Strain levels every 4e-3
    # for its rubble (it fell below every damage level at once: the committed run of 2026-12-22
    # had none, and its rubble levels e0.0078/e0.0118/e0.0158 are its periodic restarts, copied)
    "ice-shelf-rate": Study(
        "ice-shelf-rate",
        "ice shelf 1 km x 1 km, 100 m thick, d0 = 20 m, at the study's rate (2.8e-5 1/s) to 2 % strain",
        (
            Member(
                "L1000",
                "ice-shelf",
                "demo",
                {
                    "strain_rate": STUDY_RATE,
                    "strain_max": 0.02,
                    "dump_every": 6400,
                    "thickness_max": None,
                    "safety": 0.35,
                    "checkpoint_strain_every": 4e-3,
                },
            ),
        ),
        paper=PAPER_ICE_SHELF,
    ),
}


# ---------------------------------------------------------------------------- cost
def _probe_steps(run: dict, most: bool = False) -> int:
    """Steps of all probes of one checkpoint (run.json's ``probes``): their
    windows alone, or (``most``) the most they can run, each one's window, x
    hold, flow extension and tail in full (``max_steps``; the window for run
    folders written before it). sea-ice-rate measured 2.43 core-hours for its
    run and probes, between the two (1.07 and 6.62): a probe's extension
    stops where d falls, and its tail is usually far shorter than its cap."""
    key = "max_steps" if most else "steps"
    return int(sum(p.get(key, p.get("steps", 0)) for p in run.get("probes", {}).values()))


def _n_checkpoints(scene) -> int:
    """Checkpoints a run can write at most: its damage levels and strain levels."""
    from .deck import strain_levels

    return len(scene.checkpoints) + len(strain_levels(scene))


def study_cost(study: Study, root, np_: int = 2, throughput: float | None = None) -> list[dict]:
    """The cost of each member still to run, from its decks (written when
    missing): run steps plus the steps of the probes of every checkpoint it
    may write, their windows alone and (an upper bound: a probe stops early
    where d falls) everything they can run, times
    its particles, at ``throughput`` atom-steps per core-second (a member's own
    measured throughput once it has run; else the measured cost model,
    :mod:`pyhidem.costmodel`), on ``np_`` cores. Returns one dict per
    member (``core_hours``, ``wall_s``: with the probes' windows alone;
    ``core_hours_most``, ``wall_s_most``: with every probe's extension and
    tail in full; ``done``)."""
    from .folder import RunFolder

    out = []
    for m in study.members:
        rf = RunFolder(Path(root) / m.name)
        _write_member(m, rf.path)
        run = rf.require_run()
        scene = m.scene()
        n = _n_checkpoints(scene)
        steps = run["total_steps"] + n * _probe_steps(run)
        most = run["total_steps"] + n * _probe_steps(run, most=True)
        rate = _member_record(rf.path).get("throughput_atom_steps_per_core_s") or throughput
        if rate is None:
            from .costmodel import throughput as model

            rate = model(run["n_atoms"], np_)
        core_s, core_most = run["n_atoms"] * steps / rate, run["n_atoms"] * most / rate
        out.append(
            {
                "member": m.name,
                "particles": run["n_atoms"],
                "steps": steps,
                "simulated_s": run["total_steps"] * run["dt_s"],
                "core_hours": core_s / 3600.0,
                "core_hours_most": core_most / 3600.0,
                "wall_s": core_s / max(1, np_),
                "wall_s_most": core_most / max(1, np_),
                "throughput": rate,
                "done": _stage_done(rf.path, "probe"),  # what is left costs no simulation
            }
        )
    return out


# ---------------------------------------------------------------------------- running
def _write_member(m: Member, folder: Path) -> None:
    """The member's decks, unless the folder already holds this member's scene."""
    from .deck import write_scene
    from .folder import RunFolder, scene_hash

    rf = RunFolder(folder)
    if rf.run_json.is_file() and rf.stored_hash() == scene_hash(m.scene()):
        return
    write_scene(m.scene(), folder)


def _member_record(folder: Path) -> dict:
    p = Path(folder) / "study.json"
    return json.loads(p.read_text()) if p.is_file() else {}


def _record(folder: Path, **items) -> None:
    rec = _member_record(folder)
    rec.update(items)
    (Path(folder) / "study.json").write_text(json.dumps(rec, indent=1) + "\n")


def _load() -> float:
    """The machine's 1-minute load average (nan where the OS does not say)."""
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def _load_record(folder: Path, load0: float) -> dict:
    """``load_max`` (the highest load average seen over a member's stages so
    far: ``load0`` at this stage's start, now, and before; None where none was
    known) and ``cores``, for :func:`timing_caveat`."""
    seen = [x for x in (load0, _load(), _member_record(folder).get("load_max")) if x is not None and math.isfinite(x)]
    return {"load_max": max(seen) if seen else None, "cores": os.cpu_count()}


#: a member's timings are flagged where the load average exceeded its cores by this factor (the
#: run's own ranks or probes load them fully, so a load just above the cores is not yet another job)
SHARED_LOAD_FACTOR = 1.25


def timing_caveat(m: dict) -> str:
    """Why a member's wall times are not its cost (``""`` where nothing says
    so): the machine's 1-minute load average, sampled at the start and end of
    the run and of the probes, exceeded its cores by :data:`SHARED_LOAD_FACTOR`
    (other jobs shared them)."""
    load, cores = m.get("load_max"), m.get("cores")
    if load is None or not cores or not load > SHARED_LOAD_FACTOR * cores:
        return ""
    return (
        f"shared machine: the 1-minute load average reached {load:.1f} on {cores} cores during the run "
        "or the probes, so these wall times are not the cost"
    )


def _stage_done(folder: Path, stage: str) -> bool:
    return bool(_member_record(folder).get(f"{stage}_done"))


def _run_stage(m: Member, folder: Path, np_: int, log) -> None:
    """The member's run. A run that LAMMPS stops (e.g. on the beams' overshoot
    check) after it wrote checkpoints is recorded as stopped, with the error
    and the step it reached, and its checkpoints are probed: the report then
    says the run did not finish (a stop before any checkpoint is raised)."""
    from .folder import RunFolder, restart_step
    from .launch import LammpsError
    from .probes import checkpoints
    from .runner import run

    rf = RunFolder(folder)
    log(f"{m.name}: run on {np_} rank(s)")
    t0, load0 = time.perf_counter(), _load()
    try:
        res = run(folder, np=np_, progress="lines", log=log)
    except LammpsError as exc:
        if not checkpoints(folder):
            raise
        first = next((ln for ln in str(exc).splitlines() if ln.strip()), str(exc))
        step = _last_thermo_step(folder)
        _record(
            folder,
            run_stopped=first[:600],
            run_stopped_step=step,
            run_wall_s=time.perf_counter() - t0,
            run_np=np_,
            **_load_record(folder, load0),
        )
        log(f"{m.name}: the run STOPPED at step {step} ({first[:200]}); probing the checkpoints it wrote")
        return
    wall = time.perf_counter() - t0
    info = rf.require_run()
    steps = info["total_steps"] - ((restart_step(res.resumed_from) if res.resumed_from else None) or 0)
    _record(
        folder,
        run_done=True,
        run_wall_s=wall,
        run_np=np_,
        throughput_atom_steps_per_core_s=info["n_atoms"] * steps / (wall * np_),
        **_load_record(folder, load0),
    )


def _run_thermo(folder: Path, cols: list[str]) -> dict:
    """``cols`` of the run's thermo over every start of a resumed run
    (log.lammps holds only the last one)."""
    from .dumps import merge_thermo, read_thermo
    from .folder import RunFolder

    return merge_thermo([b for log in RunFolder(folder).run_logs() for b in read_thermo(log)], cols)


def _last_thermo_step(folder: Path) -> int | None:
    """The last step of the run's thermo log (None if it has none)."""
    try:
        t = _run_thermo(folder, ["Step", "v_sigy"])
    except (OSError, ValueError, KeyError):
        return None
    return int(t["Step"][-1]) if len(t["Step"]) else None


def _run_member(m: Member, folder: Path, np_: int, jobs: int, log, reanalyze: bool = False) -> None:
    """Run, probe and analyse one member, skipping the stages it has finished
    (but the analysis, with ``reanalyze``)."""
    from .folder import RunFolder
    from .probes import checkpoints, is_complete, log_path, run_probes
    from .progress import LINE_INTERVAL_S
    from .rheology import analyze, figures

    rf = RunFolder(folder)
    if not (_stage_done(folder, "run") or _member_record(folder).get("run_stopped")):
        _run_stage(m, folder, np_, log)
    if not _stage_done(folder, "probe"):
        kinds = list(rf.require_run()["probes"])
        todo = [t for t, _ in checkpoints(folder) if not all(is_complete(log_path(folder, k, t), k) for k in kinds)]
        log(f"{m.name}: {len(todo)} checkpoint(s) to probe, {jobs} at a time")
        t0, load0 = time.perf_counter(), _load()
        if todo:
            run_probes(
                folder,
                np=1,
                levels=todo,
                jobs=jobs,
                progress=lambda msg: log(f"{m.name}: {msg}"),
                report_every=LINE_INTERVAL_S,
            )
        _record(
            folder,
            probe_done=True,
            probe_wall_s=time.perf_counter() - t0 + _member_record(folder).get("probe_wall_s", 0.0),
            **_load_record(folder, load0),
        )
    if reanalyze or not _stage_done(folder, "analyze"):
        rows = analyze(folder)
        figures(folder, rows, log=lambda msg: log(f"{m.name}: {msg}"))
        _record(folder, analyze_done=True)


def run_study(
    name: str,
    root,
    np_: int = 2,
    jobs: int = 2,
    yes: bool = False,
    members=None,
    log=print,
    cost_only: bool = False,
    results=None,
    reanalyze: bool = False,
) -> dict | None:
    """Run the study ``name`` in ``root`` (see the module) and return its summary.

    Raises ``ValueError`` for an unknown study or member, and ``PermissionError``
    when the remaining cost is above :data:`CONFIRM_ABOVE_S` of wall time and
    ``yes`` is not given. With ``results`` (a folder, e.g.
    ``docs/reproduction/sea-ice-rate``) the summary and the members' result
    files are copied there and the report is also written beside it
    (``docs/reproduction/sea-ice-rate.md``). With ``reanalyze`` the members
    already probed are analysed again (after a change of pyhidem's analysis;
    nothing is run or probed again)."""
    if name not in STUDIES:
        raise ValueError(f"unknown study {name!r}; known: {sorted(STUDIES)}")
    study = STUDIES[name]
    chosen = [m for m in study.members if members is None or m.name in members]
    if members is not None and len(chosen) != len(set(members)):
        raise ValueError(
            f"members {sorted(set(members) - {m.name for m in chosen})} are not in {name} "
            f"(have {[m.name for m in study.members]})"
        )
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    sub = Study(study.name, study.purpose, tuple(chosen))
    costs = study_cost(sub, root, np_)
    todo = [c for c in costs if not c["done"]]
    wall, most = sum(c["wall_s"] for c in todo), sum(c["wall_s_most"] for c in todo)
    for c in costs:
        log(
            f"{c['member']}: {c['particles']:,} particles, {c['simulated_s']:.4g} s simulated, "
            f"{c['core_hours']:.3g}-{c['core_hours_most']:.3g} core-hours at {c['throughput']:.3g} atom-steps "
            "per core-second" + (" (done)" if c["done"] else "")
        )
    log(
        f"{name}: {len(todo)} member(s) to run, {wall / 3600.0:.2g}-{most / 3600.0:.2g} h on {np_} core(s) "
        "(the probes' windows alone - every probe's extension and tail in full)"
    )
    if cost_only:
        return None
    if most > CONFIRM_ABOVE_S and not yes:
        raise PermissionError(f"{name} may take up to {most / 3600.0:.2g} h here: run it with --yes")
    for m in chosen:
        _run_member(m, root / m.name, np_, jobs, log, reanalyze)
    from .rheology import json_default

    summary = summarize(study, root)
    (root / "summary.json").write_text(json.dumps(summary, indent=1, default=json_default) + "\n")
    write_report(summary, root / "reproduction.md")
    if results is not None:
        keep_results(study, root, results)
        write_report(summary, Path(results).parent / f"{Path(results).name}.md")
    return summary


def _scene_caveats(scene) -> dict:
    """What a member's summary says that follows from its scene alone: its loading
    against the rates measured rate-independent, what its peak and its d_frac are.
    :func:`rewrite_report` refreshes them as what they rest on is measured."""
    return {
        "rate_excess": scene.rate_excess(),
        "peak_caveat": scene.peak_caveat(),
        "d_frac_caveat": scene.d_frac_caveat(),
    }


def rewrite_report(results) -> Path:
    """Rewrite the report of a study kept in ``results`` (e.g.
    ``docs/reproduction/sea-ice-rate``, from ``--results``) from its
    ``summary.json``, with each member's scene caveats (:func:`_scene_caveats`)
    taken afresh from its kept ``scene.json``; runs nothing, and every measured
    number stays the summary's. Returns the report's path."""
    from .folder import read_scene_json
    from .rheology import json_default

    results = Path(results)
    path = results / "summary.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no kept study here (pyhidem study NAME --results DIR writes one)")
    summary = json.loads(path.read_text())
    for m in summary["members"]:
        scene_json = results / m["member"] / "scene.json"
        if m.get("status") == "not run" or not scene_json.is_file():
            continue
        m.update(_scene_caveats(read_scene_json(scene_json)))
    path.write_text(json.dumps(summary, indent=1, default=json_default) + "\n")
    return write_report(summary, results.parent / f"{results.name}.md")


#: the files of a member kept with the report (not dumps, restarts or logs)
RESULT_FILES = (
    "rheology.csv",
    "rheology.json",
    "figure3.png",
    "figure4.png",
    "damage_map.png",
    "strain_map.png",
    "scene.json",
    "run.json",
    "study.json",
)


def keep_results(study: Study, root, dest) -> Path:
    """Copy the study's summary and each analysed member's result files
    (:data:`RESULT_FILES`) to ``dest`` (e.g. ``docs/reproduction/sea-ice-rate``),
    so that the report can be checked against them. A member not analysed
    (the summary lists it as not run) leaves nothing there: its decks alone
    would read as a member that ran."""
    import shutil

    root, dest = Path(root), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copy2(root / "summary.json", dest / "summary.json")
    for m in study.members:
        if not _stage_done(root / m.name, "analyze"):
            continue
        for name in RESULT_FILES:
            src = root / m.name / name
            if src.is_file():
                (dest / m.name).mkdir(exist_ok=True)
                shutil.copy2(src, dest / m.name / name)
    return dest


# ---------------------------------------------------------------------------- what a member measured
def _val(v) -> float:
    return float(v) if v is not None and v == v else float("nan")


def _thermo_summary(folder: Path) -> dict:
    """Peak sigma_y (a lower bound where it was still rising at the end), the strain
    at it and the final damage, from the run's thermo."""
    from .rheology import loading_peak, rubble_stress

    cols = ["v_sigy", "v_sigx", "v_epsy", "v_damage"]
    t = _run_thermo(folder, cols)
    k, censored = loading_peak(t["v_sigy"])
    out = {
        "peak_sigma_y_Pa": float(t["v_sigy"][k]),
        "peak_is_lower_bound": censored,
        "eps_y_at_peak": float(t["v_epsy"][k]),
        "d_at_peak": float(t["v_damage"][k]),
        "d_final": float(t["v_damage"][-1]),
        "eps_y_final": float(t["v_epsy"][-1]),
    }
    if not censored:
        out["collapse_energy_ratio"] = run_energy_ratio(folder, t, k)
        out["rubble_stress"] = rubble_stress(t["v_sigy"], t["v_sigx"], k)
    return out


def run_energy_ratio(folder: Path, t: dict, k: int) -> float | None:
    """B of a run folder at its peak, row ``k`` of its thermo ``t`` (``v_epsy``,
    ``v_sigy``, ``v_damage``): :func:`pyhidem.rheology.collapse_energy_ratio` with the
    loading's first slope and the folder's scene.json and run.json; None where
    that slope is not measurable."""
    from .folder import read_scene_json
    from .rheology import collapse_energy_ratio, loading_modulus

    modulus = loading_modulus(t["v_epsy"], t["v_sigy"], before=k)
    run = json.loads((folder / "run.json").read_text())
    scene = read_scene_json(folder / "scene.json")
    n_lattice = run["n_bonds"] + run.get("n_bonds_left_out", 0)
    b = collapse_energy_ratio(scene, float(t["v_sigy"][k]), modulus, float(t["v_damage"][k]), run["n_atoms"], n_lattice)
    return b if math.isfinite(b) else None


def _intact_G_over_d(rows: list[dict], d_min: float, before: str = "the transition") -> dict:
    """G/d over the resolved levels at d >= d_min (before the transition, or
    where none was found, at or before the peak stress)."""
    r = [x["G"]["value"] / x["d"] for x in rows if x["G"]["status"] == "resolved" and x["d"] >= d_min]
    if not r:
        return {"status": "unresolved", "reason": f"no resolved G before {before}", "n": 0}
    a = np.array(r)
    err = float(a.std(ddof=1) / math.sqrt(a.size)) if a.size > 1 else float("nan")
    return {
        "status": "resolved",
        "value": float(a.mean()),
        "uncertainty": err,
        "n": int(a.size),
        "spread": [float(a.min()), float(a.max())],
    }


def _after(rows: list[dict], d_after: float) -> dict:
    """G and tau at the levels at or after the transition (d <= d_after)."""
    post = [x for x in rows if x["d"] <= d_after * (1 + 1e-9)]
    G_res = [x["G"]["value"] for x in post if x["G"]["status"] == "resolved"]
    G_ub = [x["G"]["value"] for x in post if x["G"]["status"] == "upper_bound"]
    taus = [(x["tau"]["value"], x["tau"]["status"]) for x in post if x["tau"]["status"] in ("resolved", "lower_bound")]
    res = [v for v, s in taus if s == "resolved"]
    lb = [v for v, s in taus if s == "lower_bound"]
    if res:
        tau = {"status": "resolved", "value": float(np.median(res)), "n": len(res)}
    elif lb:
        tau = {
            "status": "lower_bound",
            "value": float(min(lb)),
            "range": [float(min(lb)), float(max(lb))],
            "n": len(lb),
            "reason": "G after the transition only bounded above: tau = eta/G is bounded below",
        }
    else:
        tau = {"status": "unresolved", "reason": "no level after the transition with eta and a G (or its bound)"}
    return {
        "n_levels": len(post),
        "G_resolved_levels": len(G_res),
        "G_upper_bound_levels": len(G_ub),
        "G_resolved": G_res,
        "G_upper_bounds": G_ub,
        "tau": tau,
    }


def _fragmented_windows(folder: Path, last, d_frac: float, window: float, most: int = 100) -> list:
    """The consecutive, non-overlapping ``window`` s strain windows that end
    at the last dump (``last``, its RunStatistics) and go back in time while
    d < ``d_frac`` at both their ends: the study's windows in the fragmented
    phase (latest first)."""
    from .runstats import run_statistics

    out, cur = [], last
    while len(out) < most and cur.step0 < cur.step and cur.damage < d_frac:
        try:
            prev = run_statistics(folder, step=cur.step0, window=window)
        except (ValueError, FileNotFoundError, IndexError):
            break  # an unreadable earlier dump ends the walk; the windows after it count
        if not prev.damage < d_frac:
            break
        out.append(cur)
        cur = prev
    return out


def _fragments(folder: Path, d_frac: float) -> dict:
    """The fragment statistics of the last dump over the study's 30 s window;
    n(delta eps) pooled over every 30 s window of the fragmented phase."""
    from .fragments import fit_exponential, fit_power_law, fit_spectrum_slope
    from .runstats import run_statistics

    try:
        st = run_statistics(folder, window=30.0)
    except (ValueError, FileNotFoundError, IndexError) as exc:
        return {"status": "unresolved", "reason": str(exc)}
    wins = _fragmented_windows(folder, st, d_frac, 30.0) if d_frac == d_frac else []
    out = {
        "step": st.step,
        "window_s": st.time - st.time0,
        "d": st.damage,
        "fragmented_phase": bool(st.damage < d_frac) if d_frac == d_frac else None,
        "strain_windows": len(wins),
    }
    if wins:
        out["strain_windows_from_s"] = wins[-1].time0
        out["strain_windows_to_s"] = wins[0].time
    dstrain = np.concatenate([w.dstrain for w in wins]) if len(wins) > 1 else st.dstrain

    def attempt(name, f):
        try:
            out[name] = f()
        except (ValueError, RuntimeError) as exc:
            out[name] = {"status": "unresolved", "reason": str(exc)}

    attempt("size", lambda: _fit_dict(fit_power_law(st.sizes[st.sizes > 0], discrete=True), "alpha", "sigma"))
    attempt("keel", lambda: _fit_dict(fit_exponential(st.keels[st.keels > 0]), "h0", "sigma"))
    attempt(
        "strain",
        lambda: _fit_dict(fit_power_law(dstrain[np.isfinite(dstrain) & (dstrain > 0)]), "alpha", "sigma"),
    )
    attempt("spectrum", lambda: _fit_dict(fit_spectrum_slope(st.k, st.P), "slope", "stderr"))
    return out


def _strain_windows_text(fr: dict) -> str:
    n = fr.get("strain_windows", 0)
    if n < 2:
        return ""
    return (
        f"; n(delta eps) pools the {n} non-overlapping 30 s windows of the fragmented phase "
        f"({fr['strain_windows_from_s']:.4g}-{fr['strain_windows_to_s']:.4g} s)"
    )


def _fit_dict(fit, value: str, err: str) -> dict:
    d = fit.to_dict()
    return {
        "status": "resolved",
        "value": float(d[value]),
        "uncertainty": float(d[err]),
        "n": int(d.get("n_tail", d.get("n", 0))),
    }


def _member_summary(m: Member, folder: Path) -> dict:
    """What one analysed member measured (every value with its status)."""
    from .folder import RunFolder

    rf = RunFolder(folder)
    run = rf.require_run()
    rj = json.loads((folder / "rheology.json").read_text())
    rows = rj["rows"]
    d_init = run["n_bonds"] / max(1, run["n_bonds"] + run["n_bonds_left_out"])
    tr = rj.get("transition") or {}
    rec = _member_record(folder)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = m.scene()
    s = {
        "member": m.name,
        "L_m": scene.lx,
        "strain_rate_per_s": scene.strain_rate,
        **_scene_caveats(scene),
        "particles": run["n_atoms"],
        "d_init": d_init,
        "run_wall_s": rec.get("run_wall_s"),
        "probe_wall_s": rec.get("probe_wall_s"),
        "run_np": rec.get("run_np"),
        "throughput_atom_steps_per_core_s": rec.get("throughput_atom_steps_per_core_s"),
        "load_max": rec.get("load_max"),
        "cores": rec.get("cores"),
        "simulated_s": run["total_steps"] * run["dt_s"],
        "total_steps": run["total_steps"],
        "run_stopped": rec.get("run_stopped"),
        "run_stopped_step": rec.get("run_stopped_step"),
        "levels": len(rows),
        **_thermo_summary(folder),
    }
    if tr.get("found"):
        s["transition"] = {
            k: tr.get(k)
            for k in (
                "d_before",
                "d_after",
                "eta_before",
                "eta_after",
                "eta_before_status",
                "eta_after_status",
                "orders",
                "orders_is_lower_bound",
                "G_orders",
                "G_orders_at_least",
                "G_before_nearest",
                "G_after_nearest",
                "G_orders_nearest",
            )
        }
        s["d_frac_rel"] = tr["d_before"] / d_init
        s["G_intact_over_d"] = _intact_G_over_d(rows, tr["d_before"])
        s["after"] = _after(rows, tr["d_after"])
    else:
        s["transition"] = {"found": False, "reason": tr.get("reason", "no transition in rheology.json")}
        # no transition: the intact ice is what came before the peak stress (levels after it
        # are fragmented, whatever their eta says)
        s["G_intact_over_d"] = _intact_G_over_d(
            rows, s["d_at_peak"], f"the peak stress (d = {s['d_at_peak']:.3g}; no transition found)"
        )
    fit = rj.get("fit") or {}
    s["fit"] = {**fit, "status": fit.get("status", "not fitted"), "reason": fit.get("reason")}
    s["fragments"] = _fragments(folder, s.get("d_frac_rel", float("nan")) * d_init)
    return s


def summarize(study: Study, root) -> dict:
    """The summary of every member of ``study`` under ``root`` (analysed ones;
    the others are listed as not run)."""
    root = Path(root)
    out = {"study": study.name, "purpose": study.purpose, "paper": study.paper, "members": []}
    for m in study.members:
        folder = root / m.name
        if _stage_done(folder, "analyze"):
            out["members"].append(_member_summary(m, folder))
        else:
            out["members"].append({"member": m.name, "L_m": m.scene().lx, "status": "not run"})
    out["trend"] = size_trends(out["members"], study.paper)
    return out


# ---------------------------------------------------------------------------- the report
def _fmt(v, unit: str = "") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    s = f"{v:.3g}"
    return f"{s} {unit}".strip()


def _verdict_close(value, paper, tol_abs=None, factor=None) -> str:
    if value is None or not math.isfinite(value):
        return "not measured"
    if paper is None:
        return "measured (no paper value)"
    if tol_abs is not None:
        ok, how = abs(value - paper) <= tol_abs, f"within {tol_abs:.2g}"
    else:
        ok, how = paper / factor <= value <= paper * factor, f"within a factor {factor:g}"
    return f"agrees ({how})" if ok else f"differs (not {how})"


def _pv(P: dict, key: str, spec: str = "g") -> str:
    """The paper's value of ``key`` as text, "-" where the paper gives none."""
    return "-" if P.get(key) is None else format(P[key], spec)


def _ratio(value, P: dict, key: str) -> str:
    """This run over the paper, "-" where either is missing."""
    return _fmt(value / P[key]) if value is not None and P.get(key) else "-"


def _d_frac_row(d, tr: dict, P: dict, caveat: bool = False) -> tuple:
    """The d_frac row; with ``caveat`` an agreement is named the lattice's (the
    member's ``d_frac_caveat``, told under "What differs")."""
    run = _fmt(d) + (f" (d = {tr['d_before']:.3g} of all beams)" if d is not None else "")
    name = "d_frac (relative to the intact beams)"
    below = P.get("d_frac_below")
    if P.get("d_frac") is None and below is not None:
        verdict = "not measured" if d is None else ("agrees (below it)" if d < below else "differs (not below it)")
        return (name, f"< {below:g} (more damage than sea ice)", run, "-", verdict)
    verdict = _verdict_close(d, P.get("d_frac"), tol_abs=0.1)
    if caveat and verdict.startswith("agrees"):
        verdict += ", by the lattice's geometry (below)"
    return (name, _pv(P, "d_frac"), run, _ratio(d, P, "d_frac"), verdict)


def _est(fit: dict, *keys) -> tuple[float, float] | None:
    """(value, stderr) of an Estimate inside the fit's dict, or None."""
    d = fit
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return (d.get("value"), d.get("stderr")) if isinstance(d, dict) and "value" in d else None


def _transition_rows(m: dict, P: dict) -> list[tuple]:
    """d_frac, intact G/d, the drop of eta (and the drop one rate can show) and of G."""
    tr = m.get("transition", {})
    d = m.get("d_frac_rel")
    g = m.get("G_intact_over_d", {})
    gv = g.get("value") if g.get("status") == "resolved" else None
    rows = [
        _d_frac_row(d, tr, P, caveat=bool(m.get("d_frac_caveat"))),
        (
            "intact G/d (Pa)",
            _pv(P, "G_intact_over_d", ".3g"),
            f"{gv:.3g} +- {g['uncertainty']:.2g} ({g['n']} levels)" if gv else g.get("reason", "-"),
            _ratio(gv, P, "G_intact_over_d"),
            _verdict_close(gv, P.get("G_intact_over_d"), factor=3),
        ),
    ]
    if tr.get("orders") is None:
        return rows + [
            (
                "eta drop at the transition (orders)",
                f"~{_pv(P, 'eta_drop_orders')}",
                tr.get("reason", "no transition"),
                "-",
                "not measured",
            ),
            _drop_estimate_row(m),
        ]
    o, lb = tr["orders"], tr["orders_is_lower_bound"]
    verdict = "at least 3 orders" if o >= 3 else ("a bound below 3 orders" if lb else "below 3 orders")
    rows.append(
        (
            "eta drop at the transition (orders)",
            f"~{_pv(P, 'eta_drop_orders')}",
            f"{'>= ' if lb else ''}{o:.2f} (eta before {tr['eta_before_status']}, after {tr['eta_after_status']})",
            _ratio(o, P, "eta_drop_orders"),
            verdict,
        )
    )
    rows.append(_drop_estimate_row(m))
    go, gl = tr.get("G_orders"), tr.get("G_orders_at_least")
    verdict = "agrees" if go is not None and go < 1 else ("differs" if (go or gl or 0) >= 1 else "-")
    if go is not None:
        text = f"{go:.2f}"
    else:
        up = tr.get("G_before_nearest")
        before = f"; G before at d = {up['d']:.3g}, the nearest resolved above it" if up else ""
        bound = f">= {gl:.2f} (G after only bounded above{before})" if gl else ""
        text = (bound + _nearest_G_text(tr)).removeprefix("; ")
        if not text:
            text, verdict = "not measured: G is resolved neither beside the drop nor beyond it", "not measured"
    rows.append(("G drop at the transition (orders)", "no large drop", text, "-", verdict))
    return rows


def _nearest_G_text(tr: dict) -> str:
    """Where G beside the transition is not resolved: the drop between the
    nearest levels beyond it with a resolved G, as the transition line names it."""
    up, near, on = tr.get("G_before_nearest"), tr.get("G_after_nearest"), tr.get("G_orders_nearest")
    if tr.get("G_orders") is not None or not near or on is None:
        return ""
    above = f" from the nearest resolved G above it ({_fmt(up['G'])} Pa at d = {up['d']:.3g})" if up else ""
    return f"; {on:.2f}{above} to the nearest resolved G below it ({_fmt(near['G'])} Pa at d = {near['d']:.3g})"


def _after_rows(m: dict, P: dict) -> list[tuple]:
    """eta/G and G after fragmentation."""
    a = m.get("after", {})
    tau = a.get("tau", {})
    tv = tau.get("value")
    ttxt = {
        "resolved": f"{_fmt(tv)} ({tau.get('n')} levels)",
        "lower_bound": f">= {_fmt(tv)} (bound, {tau.get('n')} levels)",
    }.get(tau.get("status"), tau.get("reason", "-"))
    tverd, tp = "not measured", P.get("tau_after_s")
    # the paper's tau is at its rate; a member loaded k x faster is compared with tau / k
    # (tau ~ sigma_flow / (G rate) for a rate-independent flow stress), and says so
    k = m.get("strain_rate_per_s", STUDY_RATE) / STUDY_RATE
    scaled = tp is not None and abs(k - 1) > 0.01
    ref = tp / k if scaled else tp
    if tau.get("status") == "resolved":
        tverd = _verdict_close(tv, ref, factor=3)
    elif tau.get("status") == "lower_bound" and tp is not None:
        tverd = "bound consistent" if tv <= 3 * ref else "bound above 3 x the paper"
    elif tau.get("status") == "lower_bound":
        tverd = "bounded (no paper value)"
    if scaled and tau.get("status") in ("resolved", "lower_bound"):
        tverd = (
            f"at {k:.2g}x the study's rate: {tverd} with the paper's value over {k:.2g} "
            f"({_fmt(ref)} s; tau ~ 1/rate for a rate-independent flow stress)"
        )
    n_res, n_ub = a.get("G_resolved_levels", 0), a.get("G_upper_bound_levels", 0)
    return [
        (
            "eta/G after fragmentation (s)",
            _pv(P, "tau_after_s"),
            ttxt,
            _ratio(tv, P, "tau_after_s"),
            tverd,
        ),
        (
            "G after fragmentation, resolved levels",
            ">= 3 (exponential decay)",
            f"{n_res} resolved, {n_ub} upper bounds",
            "-",
            "measured" if n_res >= 3 else ("not measured (bounds only)" if n_ub else "not measured"),
        ),
    ]


def _fit_rows(m: dict, P: dict) -> list[tuple]:
    """The critical exponent and l/L, from the theory fit when it was made."""
    fit = m.get("fit", {})
    rows = []
    for key, name, path in (
        ("critical_exponent", "critical exponent of eta", ("eta_critical", "gamma")),
        ("l_over_L", "l/L (eq. 2)", ("eta_sequence", "l_over_L")),
    ):
        e = _est(fit, *path) if fit.get("status") == "fitted" else None
        note = (fit.get("notes") or {}).get(path[0], "")
        if e is not None and "only bounded" in note:
            rows.append((name, _pv(P, key), f"only bounded: {note}", "-", "not measured"))
            continue
        if e is None or e[0] is None:
            rows.append(
                (name, _pv(P, key), f"{fit.get('status')}: {fit.get('reason') or 'no value'}", "-", "not measured")
            )
        else:
            v, err = e
            rows.append(
                (name, _pv(P, key), f"{v:.3g} +- {_fmt(err)}", _ratio(v, P, key), _verdict_close(v, P[key], factor=2))
            )
    return rows


def _fragment_rows(m: dict, P: dict) -> list[tuple]:
    """n(s), n(h), n(delta eps), P(k) of the last dump's window; compared only
    from the fragmented phase, and a fit whose uncertainty reaches its value is
    unresolved, never "measured"."""
    fr = m.get("fragments", {})
    rows = []
    for key, name, pk in (
        ("size", "n(s) exponent", "size_exponent"),
        ("keel", "keel depth scale h0 (m)", "keel_h0_m"),
        ("strain", "n(delta eps) exponent", "strain_exponent"),
        ("spectrum", "P(k) slope", "spectrum_slope"),
    ):
        f = fr.get(key, {})
        if f.get("status") != "resolved":
            rows.append((name, _pv(P, pk), f.get("reason", fr.get("reason", "-")), "-", "not measured"))
            continue
        tol = max(2 * f["uncertainty"], 0.15 * abs(P[pk])) if P.get(pk) is not None else None
        if fr.get("fragmented_phase") is not True:
            verdict = "not comparable (not the fragmented phase's, which the study's are)"
        elif not f["uncertainty"] < abs(f["value"]):
            verdict = "unresolved (its uncertainty is not below its value)"
        else:
            verdict = _verdict_close(f["value"], P[pk], tol_abs=tol)
        rows.append(
            (name, _pv(P, pk), f"{f['value']:.3g} +- {f['uncertainty']:.2g}", _ratio(f["value"], P, pk), verdict)
        )
    return rows


def _rows_of(m: dict, paper: dict) -> list[tuple[str, str, str, str, str]]:
    """(quantity, paper, this run, ratio, verdict) of one member against ``paper``
    (a study's: name -> (value or None, unit))."""
    P = {k: v[0] for k, v in paper.items()}
    return _transition_rows(m, P) + _after_rows(m, P) + _fit_rows(m, P) + _fragment_rows(m, P)


def _drop_estimate_row(m: dict) -> tuple[str, str, str, str, str]:
    """The drop of eta one loading rate can show here, estimated: log10 of the
    peak over the rubble's own sigma_y - sigma_x after the collapse
    (:func:`pyhidem.rheology.rubble_stress`), with its range over that stress's
    5-95 %. An estimate from the run's thermo, not a measurement."""
    q = "eta drop one rate can show, log10(sigma_peak / sigma_flow) (orders)"
    rs = m.get("rubble_stress")
    if not rs:
        if m.get("peak_is_lower_bound"):
            why = "no peak"
        elif "rubble_stress" not in m:
            why = "this summary predates it (pyhidem study --reanalyze adds it)"
        else:
            why = "sigma_y never fell below 10 % of its peak"
        return (q, "-", f"not estimated: {why}", "-", "not measured")
    flow = f"sigma_flow = {_rubble_stress_text(rs)}, {rs['rows']} thermo rows"
    b = rs.get("drop_estimate_orders")
    if b is None:
        return (q, "-", f"not estimated: {flow}, not positive", "-", "not measured")
    lo, hi = rs["drop_estimate_range"]
    span = f"{_fmt(lo)}-{_fmt(hi)}" if hi is not None else f">= {_fmt(lo)}"
    return (q, "-", f"{b:.2f} ({span} over its 5-95 %; {flow})", "-", "an estimate from the run, not a probe")


def _peak_words(m: dict) -> str:
    """The member's peak sigma_y with its caveat, or a lower bound where the stress
    was still rising at the end of the loading (no failure seen)."""
    at = f"{_fmt(m['peak_sigma_y_Pa'], 'Pa')} at eps_y {m['eps_y_at_peak']:.3g} (d {m['d_at_peak']:.3f}"
    if m.get("peak_is_lower_bound"):
        return f"No peak: sigma_y was still rising when the loading stopped, so the peak is >= {at})"
    return f"Peak sigma_y {at}{'; ' + m['peak_caveat'] if m.get('peak_caveat') else ''})"


def loading_words(folder: Path, scene) -> str:
    """The run's peak sigma_y with its caveat, and the collapse's energy ratio B
    where it collapsed (the line ``pyhidem demo`` prints)."""
    m = {**_thermo_summary(folder), "peak_caveat": scene.peak_caveat()}
    text = f"loading: {_peak_words(m)}."
    if m.get("collapse_energy_ratio") is not None:
        text += " " + _energy_words(m["collapse_energy_ratio"])
    words = _drop_estimate_words(m)
    return text + (" " + words if words else "")


def _rubble_stress_text(rs: dict) -> str:
    """The run's rubble stress after the collapse (:func:`pyhidem.rheology.rubble_stress`) in words."""
    return (
        f"the run's own sigma_y - sigma_x after the collapse, median {_fmt(rs['median_Pa'], 'Pa')} "
        f"(5-95 %: {_fmt(rs['p05_Pa'])} to {_fmt(rs['p95_Pa'])} Pa)"
    )


def _drop_estimate_words(m: dict) -> str:
    """What the rubble's own stress after the collapse says of the drop one
    loading rate can show (:func:`pyhidem.rheology.rubble_stress`); "" where it
    was not estimated."""
    rs = m.get("rubble_stress") or {}
    est = rs.get("drop_estimate_orders")
    if est is None:
        return ""
    need = f"; 3 orders would need a flow stress below {_fmt(m['peak_sigma_y_Pa'] / 1e3, 'Pa')}" if est < 3 else ""
    return (
        f"Sigma_flow, {_rubble_stress_text(rs)}: at one loading rate the bound of eta before "
        "the transition is about the peak stress over the rate and the rubble's eta about its flow stress over "
        f"the rate, so the drop one rate can show is about log10(sigma_peak / sigma_flow) = {est:.2f} orders here "
        f"with that median as sigma_flow (an estimate, not a probe's measurement){need}."
    )


def _energy_words(b: float) -> str:
    """What the collapse's energy ratio B says, against the collapses measured."""
    from .rheology import COLLAPSE_AGAINST_ENERGY as C

    if b >= C["pulverised_from"]:
        said = f"every collapse measured with B >= {C['pulverised_from']:g} pulverised the slab"
    elif b < C["smallest_measured"]:
        said = f"no collapse was measured with B below {C['smallest_measured']:g}"
    elif b <= C["fragments_up_to"]:
        said = f"collapses measured with B {C['smallest_measured']:g}-{C['fragments_up_to']:g} left fragments"
    elif C["crushed_from"] <= b <= C["crushed_up_to"]:
        said = (
            f"collapses measured with B {C['crushed_from']:g}-{C['crushed_up_to']:g} kept a sixth to a quarter "
            "of their beams but crushed all but a few floes"
        )
    else:
        lo, hi = (
            (C["fragments_up_to"], C["crushed_from"])
            if b < C["crushed_from"]
            else (C["crushed_up_to"], C["pulverised_from"])
        )
        said = f"no collapse was measured between B {lo:g} and {hi:g}"
    return (
        f"At its peak the ice held B = {b:.3g} times the energy of breaking every intact beam (a lower "
        f"bound: sigma^2 / 2 E_y with E_y the loading's first slope); in the sea-ice demo scene {said}, "
        'and no band has formed at any B measured (bench/FINDINGS.md, "The collapse\'s energy").'
    )


def _member_section(m: dict, paper: dict) -> list[str]:
    if m.get("status") == "not run":
        return [f"### {m['member']} (L = {m['L_m']:g} m): not run", ""]
    lines = [
        f"### {m['member']}: L = {m['L_m']:g} m, {m['particles']:,} particles",
        "",
        f"Run {_fmt(m['simulated_s'], 's')} simulated in {_fmt(m['run_wall_s'], 's')} wall on {m['run_np']} rank(s) "
        f"({_fmt(m['throughput_atom_steps_per_core_s'])} atom-steps per core-second); probes "
        f"{_fmt(m['probe_wall_s'], 's')} wall"
        f"{' (' + timing_caveat(m) + ')' if timing_caveat(m) else ''}; {m['levels']} probed levels. {_peak_words(m)}; "
        f"at the end d = {m['d_final']:.4f} (eps_y {m['eps_y_final']:.3g}).",
        "",
        "| quantity | paper | this run | ratio | verdict |",
        "|---|---|---|---|---|",
    ]
    if m.get("run_stopped"):
        lines[2:2] = [
            f"**The run stopped at step {m.get('run_stopped_step')} of {m.get('total_steps')}**: "
            f"{m['run_stopped']} Everything below was measured from the checkpoints it wrote before; "
            "the end values (d, eps_y) are those of its last thermo row.",
            "",
        ]
    lines += [f"| {q} | {p} | {r} | {x} | {v} |" for q, p, r, x, v in _rows_of(m, paper)]
    fr = m.get("fragments", {})
    if "window_s" in fr:
        lines += [
            "",
            f"Fragment statistics: the last dump (step {fr['step']}, d = {fr['d']:.3g}) over a "
            f"{fr['window_s']:.3g} s window; {_phase_words(fr.get('fragmented_phase'))} the "
            "fragmented phase" + _strain_windows_text(fr) + ".",
        ]
    return lines + [""]


def _phase_words(fragmented: bool | None) -> str:
    return {True: "in", False: "not in"}.get(fragmented, "no transition found, so not known to be in")


def size_trends(members: list[dict], paper: dict) -> dict:
    """The finite-size trend (:func:`pyhidem.trend.fit_size_trend`) of d_frac,
    the drop of eta and l/L over the analysed members, by quantity."""
    from .trend import fit_size_trend

    P = {k: v[0] for k, v in paper.items()}
    done = [m for m in members if m.get("status") != "not run" and m.get("d_frac_rel") is not None]
    L = [m["L_m"] for m in done]

    def ll(m):
        fit = m.get("fit", {})
        e = _est(fit, "eta_sequence", "l_over_L") if fit.get("status") == "fitted" else None
        note = (fit.get("notes") or {}).get("eta_sequence", "")
        return (float("nan") if e is None or e[0] is None else e[0]), "only bounded" in note

    lls = [ll(m) for m in done]
    trends = {
        "d_frac": fit_size_trend(
            "d_frac (relative to the intact beams)",
            L,
            [m["d_frac_rel"] for m in done],
            paper=P.get("d_frac"),
            limits=(0.0, 1.0),
        ),
        "eta_drop_orders": fit_size_trend(
            "eta drop at the transition (orders)",
            L,
            [m["transition"]["orders"] for m in done],
            bounds=[bool(m["transition"]["orders_is_lower_bound"]) for m in done],
            paper=P.get("eta_drop_orders"),
        ),
        "l_over_L": fit_size_trend(
            "l/L (eq. 2)",
            L,
            [v for v, _ in lls],
            bounds=[b for _, b in lls],
            paper=P.get("l_over_L"),
            limits=(0.0, 1.0),
        ),
    }
    return {k: t.to_dict() for k, t in trends.items()}


def _size_trend(members: list[dict], trends: dict | None = None) -> list[str]:
    done = [m for m in members if m.get("status") != "not run" and m.get("d_frac_rel") is not None]
    lines = ["## Finite-size trend", ""]
    if len(done) < 2:
        return lines + [f"{len(done)} member(s) analysed with a transition: no trend (needs two sizes or more).", ""]
    lines += [
        "| L (m) | d_frac | eta drop (orders) | d at the end | peak sigma_y (Pa) | sigma_flow, the run's (Pa) "
        "| drop one rate can show (orders) |",
        "|---|---|---|---|---|---|---|",
    ]
    for m in done:
        tr, rs = m["transition"], m.get("rubble_stress") or {}
        lines.append(
            f"| {m['L_m']:g} | {m['d_frac_rel']:.3g} | {'>= ' if tr['orders_is_lower_bound'] else ''}"
            f"{tr['orders']:.2f} | {m['d_final']:.3g} | {'>= ' if m.get('peak_is_lower_bound') else ''}"
            f"{m['peak_sigma_y_Pa']:.3g} | {_fmt(rs.get('median_Pa'))} | {_fmt(rs.get('drop_estimate_orders'))} |"
        )
    lines += [
        "",
        "Trend, a line in log10(L) (`pyhidem.trend`), and where it leads at the paper's 10 km:",
        "",
        "| quantity | per decade of L | at 10 km | paper | toward the paper with L | status |",
        "|---|---|---|---|---|---|",
    ]
    for t in (trends or {}).values():
        slope = _fmt(t["slope_per_decade"]) + (f" +- {_fmt(t['slope_err'])}" if t.get("slope_err") else "")
        at = _fmt(t["at_paper_L"]) + (f" +- {_fmt(t['at_paper_L_err'])}" if t.get("at_paper_L_err") else "")
        toward = {True: "yes", False: "no", None: "-"}[t["toward_paper"]]
        lines.append(
            f"| {t['quantity']} | {slope} | {at} | {_fmt(t['paper'])} | {toward} | {t['status']}: {t['reason']} |"
        )
    lines.append(
        "| shear-band width | - | - | - | - | not measured: pyhidem does not yet measure the band width "
        "(l/L is the theory fit's) |"
    )
    return lines + [""]


def _differences(members: list[dict]) -> list[str]:
    """What differs from the paper and why, each sentence from a member's numbers."""
    out = ["## What differs, and why", ""]
    for m in members:
        if m.get("status") == "not run":
            continue
        tr, a = m.get("transition", {}), m.get("after", {})
        bits = [
            f"**{m['member']}**: the scene is {m['L_m']:g} m wide, {10000.0 / m['L_m']:.0f}x smaller than the "
            "paper's 10 km, so d_frac, the drop and the band width are finite-size values."
        ]
        ex = m.get("rate_excess")
        if ex:
            bits.append(
                f"Its loading is {ex['factor']:.1f}x faster than fracture was measured to be rate-independent "
                f"({ex['text']}): its peak, its damage after the avalanche and its rubble's eta and G are not "
                "rate-converged."
            )
        if m.get("peak_is_lower_bound"):
            bits.append(
                f"It had not failed when the loading stopped: sigma_y rose to {_fmt(m['peak_sigma_y_Pa'], 'Pa')} at "
                f"eps_y {m['eps_y_final']:.3g} with d held at {m['d_final']:.3g}, so its strength is only bounded "
                "below and no fragmented phase was reached."
            )
        elif m.get("peak_caveat"):
            bits.append(
                f"Its peak sigma_y ({_fmt(m['peak_sigma_y_Pa'], 'Pa')}) is {m['peak_caveat']}; so is the lower "
                "bound of eta before the transition (about the last intact level's stress over the rate), "
                "and with it the drop's."
            )
        if m.get("collapse_energy_ratio") is not None:
            bits.append(_energy_words(m["collapse_energy_ratio"]))
        if m.get("d_frac_caveat") and m.get("d_frac_rel") is not None:
            bits.append(f"Its d_frac ({m['d_frac_rel']:.3g} of the intact beams) is {m['d_frac_caveat']}.")
        if tr.get("orders_is_lower_bound"):
            bits.append(
                f"The drop of eta is a lower bound ({tr['orders']:.2f} orders): eta before the transition is "
                "itself a lower bound (the ice loads elastically through the probe's window or its extension: an "
                "elastic-brittle model has no creep)."
            )
        if words := _drop_estimate_words(m):
            bits.append(words)
        tau = a.get("tau", {})
        if tau.get("status") == "lower_bound":
            bits.append(
                f"eta/G after fragmentation is only bounded below (>= {tau['value']:.3g} s) because G of the "
                f"rubble is bounded above at {a.get('G_upper_bound_levels', 0)} level(s) and resolved at "
                f"{a.get('G_resolved_levels', 0)}."
            )
        elif tau.get("status") == "resolved":
            bits.append(
                f"eta/G after fragmentation is {tau['value']:.3g} s (median of {tau['n']} levels); for a "
                "rate-independent flow stress it scales as 1/rate (tau ~ sigma_flow / (G rate))."
            )
        fr = m.get("fragments", {})
        if "window_s" in fr and fr.get("strain_windows", 0) > 1:
            bits.append(
                f"n(s) and n(h) are the last dump's (d = {fr['d']:.3g}); n(delta eps) pools "
                f"{fr['strain_windows']} windows of the fragmented phase."
            )
        elif "window_s" in fr:
            bits.append(
                f"The fragment statistics are one {fr['window_s']:.3g} s window at the end of the run "
                f"(d = {fr['d']:.3g}), not an average over the fragmented phase."
            )
        out += [" ".join(bits), ""]
    return out


def write_report(summary: dict, path) -> Path:
    """``reproduction.md`` from a study's summary: a table per member against
    the paper and the trend with size; every number from the summary."""
    lines = [
        f"# {summary['study']}: this run against the paper",
        "",
        f"{summary['purpose']}. Written by `pyhidem study {summary['study']}` from the members' own files "
        "(rheology.json, the thermo log, the last dump); the paper's values are SPEC.md section 5. Statuses: "
        "a value is resolved, a bound (>= or <=) or not measured, with the reason.",
        "",
    ]
    for m in summary["members"]:
        lines += _member_section(m, summary.get("paper") or PAPER)
    lines += _size_trend(summary["members"], summary.get("trend"))
    lines += _differences(summary["members"])
    path = Path(path)
    path.write_text("\n".join(lines))
    return path
