"""pyhidem.folder: a run folder knows its scene, refuses to mix runs, cuts an
interrupted run's outputs back to its restart, and is locked while in use.

Most checks need no LAMMPS run (fake restart headers, fake results); the
ones that run LAMMPS use the tiny LJ decks of test_runner."""

from __future__ import annotations

import json
import os
import signal
import struct
import subprocess
import time
from pathlib import Path

import pytest
from conftest import cli_command as _cli
from conftest import source_env as _env
from test_runner import RESUME, RUN_JSON, deck, make_dir

from pyhidem import folder as F
from pyhidem.deck import write_scene
from pyhidem.folder import FolderBusy, FolderError, RunFolder
from pyhidem.runner import run
from pyhidem.scene import preset


def fake_restart(path: Path, step: int) -> Path:
    """The header of a LAMMPS restart file up to NTIMESTEP (what restart_step reads)."""
    b = b"LammpS RestartT\0" + struct.pack("<ii", 1, 3)
    b += struct.pack("<ii", 0, 12) + b"22 Jul 2025\0"
    for flag in (1, 48, 2):
        b += struct.pack("<ii", flag, 4)
    b += struct.pack("<ii", 3, 8) + struct.pack("<ii", 4, 3) + b"si\0"
    b += struct.pack("<iq", 5, step) + b"\0" * 64
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b)
    return path


@pytest.fixture(scope="module")
def tiny_scene():
    return preset("sea-ice", "tiny")


@pytest.fixture
def decked(tmp_path, tiny_scene):
    d = tmp_path / "run"
    write_scene(tiny_scene, d)
    return d


def add_results(d: Path) -> list[str]:
    names = [
        "restart/restart.100.restart",
        "checkpoints/ckpt.d0.9.restart",
        "probes/G.d0.9.log",
        "breaks.txt",
        "log.lammps",
        "log.lammps.1",
        "rheology.csv",
        "rheology.json",
        "dumps/atoms.100.txt",
        "energy.txt",
    ]
    for n in names:
        (d / n).parent.mkdir(parents=True, exist_ok=True)
        (d / n).write_text("old run\n")
    return names


# --------------------------------------------------------------------------
# item 1: a folder knows its scene


def test_run_json_holds_the_scene_hash(decked, tiny_scene):
    rf = RunFolder(decked)
    h = F.scene_hash(tiny_scene)
    assert rf.stored_hash() == h == rf.scene_hash() == F.text_hash(rf.scene_json.read_bytes())
    for sub in ("restart", "checkpoints", "probes"):
        assert rf.tag(sub) == h
    assert rf.is_pyhidem() and rf.results() == []
    other = F.scene_hash(tiny_scene.replace(strain_rate=0.01))
    assert other != h


def test_deck_refuses_a_folder_with_results_unless_replace(decked, tiny_scene):
    names = add_results(decked)
    with pytest.raises(FolderError) as ei:
        write_scene(tiny_scene.replace(strain_rate=0.01), decked)
    msg = str(ei.value)
    assert "\n" not in msg and "--replace" in msg
    for part in ("restart/", "checkpoints/", "probes/", "breaks.txt", "log.lammps", "rheology.csv"):
        assert part in msg
    assert all((decked / n).exists() for n in names)  # nothing touched
    new = tiny_scene.replace(strain_rate=0.01)
    write_scene(new, decked, replace=True)
    assert not any((decked / n).exists() for n in names)
    rf = RunFolder(decked)
    assert rf.stored_hash() == F.scene_hash(new) == rf.tag("restart") == rf.tag("probes")
    write_scene(new, decked)  # no results: no question


@pytest.mark.parametrize("replace", [False, True])
def test_deck_never_overwrites_a_users_files(tmp_path, tiny_scene, replace):
    d = tmp_path / "mine"
    d.mkdir()
    (d / "in.lammps").write_text("my own deck\n")
    (d / "log.lammps").write_text("my own log\n")
    with pytest.raises(FolderError, match="did not write") as ei:
        write_scene(tiny_scene, d, replace=replace)
    assert "in.lammps" in str(ei.value) and "\n" not in str(ei.value)
    assert (d / "in.lammps").read_text() == "my own deck\n"
    assert (d / "log.lammps").read_text() == "my own log\n"
    # files of other names are the user's business and stay
    other = tmp_path / "notes"
    other.mkdir()
    (other / "notes.txt").write_text("mine\n")
    write_scene(tiny_scene, other, replace=replace)
    assert (other / "notes.txt").read_text() == "mine\n" and (other / "in.lammps").exists()


def test_deck_out_is_a_file_or_cannot_be_made(tmp_path, tiny_scene):
    f = tmp_path / "afile"
    f.write_text("x")
    with pytest.raises(FolderError, match="is a file"):
        write_scene(tiny_scene, f)
    with pytest.raises(FolderError, match="cannot create"):
        write_scene(tiny_scene, f / "sub")
    with pytest.raises(FolderError, match="cannot create"):
        write_scene(tiny_scene, "/proc/pyhidem-cannot-be-here")


def test_run_refuses_a_restart_of_another_scene(decked, tiny_scene):
    rf = RunFolder(decked)
    fake_restart(decked / "restart" / "restart.100.restart", 100)
    # another scene's restart (its SCENE tag), found before LAMMPS starts
    (decked / "restart" / "SCENE").write_text("0123456789abcdef\n")
    with pytest.raises(FolderError, match="written by another scene"):
        run(decked, progress=None)
    # no tag: cannot tell
    (decked / "restart" / "SCENE").unlink()
    with pytest.raises(FolderError, match="cannot tell which scene"):
        run(decked, progress=None)
    # scene.json edited after the deck was written
    rf.write_tags(rf.stored_hash())
    rf.scene_json.write_text(rf.scene_json.read_text().replace('"seed": 1', '"seed": 2'))
    with pytest.raises(FolderError, match="not the scene the decks were written for"):
        run(decked, progress=None)
    assert not (decked / "log.lammps").exists()
    assert not rf.lock_path.exists()


def test_fresh_run_starts_without_the_old_results(decked):
    """run --fresh in a pyhidem folder deletes every result of the earlier run
    (probes and rheology.* too: they would describe the old trajectory)."""
    add_results(decked)
    notes = []
    res = run(decked, progress=None, resume=False, log=notes.append)
    assert res.resumed_from is None and res.returncode == 0
    assert any("--fresh: deleted" in n for n in notes)
    for n in (
        "probes/G.d0.9.log",
        "rheology.csv",
        "rheology.json",
        "log.lammps.1",
        "dumps/atoms.100.txt",
        "energy.txt",
    ):
        assert not (decked / n).exists(), n
    assert RunFolder(decked).tag("restart") == RunFolder(decked).stored_hash()
    assert res.warnings == []  # the break log matches the run's count


# --------------------------------------------------------------------------
# item 2: cutting an interrupted run back to its restart


BREAK_HEAD = (
    "# hidem/beam break log (SI when units si)\n"
    "# step time tag_lo tag_hi x y z strain dtheta_rad tension_term rotation_term type dominant\n"
)


def _break_row(step, a, b):
    return f"{step} {step * 1e-3:.10g} {a} {b} 1 2 3 1e-4 1e-3 1.0 0.5 1 t\n"


def test_restart_step_reads_the_header(tmp_path):
    assert F.restart_step(fake_restart(tmp_path / "a.restart", 12345)) == 12345
    (tmp_path / "b.restart").write_bytes(b"not a restart")
    assert F.restart_step(tmp_path / "b.restart") is None
    assert F.restart_step(tmp_path / "missing") is None
    # a real one: LAMMPS writes it at step 37
    d = make_dir(tmp_path, deck(run="run 37", restart="", extra="") + "write_restart x.restart\n", run_json=None)
    run(d, progress=None)
    assert F.restart_step(d / "x.restart") == 37


def test_cut_back_trims_every_output_to_the_restart_step(tmp_path):
    d = tmp_path / "f"
    d.mkdir()
    rows = [_break_row(s, s, s + 1) for s in (10, 20, 30, 40, 50)]
    (d / "breaks.txt").write_text(BREAK_HEAD + "".join(rows) + "60 0.06 7")  # torn last line
    (d / "energy.txt").write_text(
        "# Time-averaged data for fix etally\n# TimeStep c_etally_pe c_etally_ke\n"
        + "".join(f"{s} 1.0 2.0\n" for s in (10, 20, 30, 40))
    )
    for s in (0, 25, 30, 45):
        (d / "dumps").mkdir(exist_ok=True)
        (d / "dumps" / f"atoms.{s}.txt").write_text("x")
    fake_restart(d / "restart" / "restart.30.restart", 30)
    fake_restart(d / "restart" / "restart.20.restart", 20)
    fake_restart(d / "checkpoints" / "ckpt.d0.9.restart", 15)
    fake_restart(d / "checkpoints" / "ckpt.d0.8.restart", 35)
    fake_restart(d / "checkpoints" / "final.restart", 50)
    notes = F.cut_back(d, 30, "restart/restart.*.restart")
    assert (d / "breaks.txt").read_text() == BREAK_HEAD + "".join(rows[:3])
    assert sorted(p.name for p in (d / "dumps").iterdir()) == ["atoms.0.txt", "atoms.25.txt", "atoms.30.txt"]
    assert sorted(p.name for p in (d / "checkpoints").iterdir()) == ["ckpt.d0.9.restart"]
    assert sorted(p.name for p in (d / "restart").iterdir()) == ["restart.20.restart", "restart.30.restart"]
    assert len(notes) == 4 and all("\n" not in n for n in notes)
    # the energy tally is set aside (the resumed deck writes energy.txt anew),
    # then joined with what the resumed run wrote after step 30
    assert not (d / "energy.txt").exists() and (d / ".energy.txt.before").exists()
    (d / "energy.txt").write_text(
        "# Time-averaged data for fix etally\n# TimeStep c_etally_pe c_etally_ke\n30 1.0 2.0\n40 1.5 2.5\n50 1.6 2.6\n"
    )
    assert F.merge_energy(d)
    lines = (d / "energy.txt").read_text().splitlines()
    assert [ln.split()[0] for ln in lines if not ln.startswith("#")] == ["10", "20", "30", "40", "50"]
    assert lines[4] == "30 1.0 2.0" and lines[5] == "40 1.5 2.5"
    assert not (d / ".energy.txt.before").exists() and not F.merge_energy(d)


def test_cut_back_after_a_killed_resume_joins_the_energy_first(tmp_path):
    """A resumed run killed before it joined its energy tally: the next resume
    joins the parts, then cuts them to its own restart."""
    d = tmp_path / "f"
    d.mkdir()
    (d / ".energy.txt.before").write_text("# h\n10 1 1\n20 1 1\n")
    (d / "energy.txt").write_text("# h\n30 1 1\n40 1 1\n50 1 1\n")
    F.cut_back(d, 40, break_log=None)
    F.merge_energy(d)
    rows = [ln.split()[0] for ln in (d / "energy.txt").read_text().splitlines() if ln[0] != "#"]
    assert rows == ["10", "20", "30", "40"]


def test_atomic_file_keeps_the_good_file_on_failure(tmp_path):
    p = tmp_path / "probes" / "G.d0.9.log"
    p.parent.mkdir()
    with F.atomic_file(p) as tmp:
        tmp.write_text("good\n")
        assert not p.exists()
    assert p.read_text() == "good\n"
    with pytest.raises(RuntimeError):
        with F.atomic_file(p) as tmp:
            tmp.write_text("half")
            raise RuntimeError("probe failed")
    assert p.read_text() == "good\n"
    assert (tmp_path / "probes" / "G.d0.9.log.failed").read_text() == "half"
    assert not tmp.exists()


# --------------------------------------------------------------------------
# item 2: the lock


def _sleeper() -> subprocess.Popen:
    return subprocess.Popen(["sleep", "60"], start_new_session=True)


def _lock_file(d: Path, pid: int, groups=()) -> None:
    info = {
        "pid": pid,
        "start": None,
        "what": "run",
        "command": "pyhidem run x",
        "since": "2025-01-01T00:00:00",
        "groups": [{"pgid": g, "start": None, "what": "lmp"} for g in groups],
    }
    (d / RunFolder.LOCK).write_text(json.dumps(info))


def _dead_pid() -> int:
    p = subprocess.Popen(["true"])
    p.wait()
    return p.pid


def test_a_live_lock_refuses_a_second_run_naming_the_processes(tmp_path):
    d = make_dir(tmp_path, resume_deck=RESUME)
    lmp = _sleeper()  # stands for the ranks a kill -9 left behind
    try:
        _lock_file(d, _dead_pid(), groups=[lmp.pid])
        with pytest.raises(FolderBusy) as ei:
            run(d, progress=None)
        msg = str(ei.value)
        assert f"sleep (pid {lmp.pid})" in msg and f"kill {lmp.pid}" in msg and "\n" not in msg
        assert not (d / "log.lammps").exists()
        with pytest.raises(FolderBusy):
            RunFolder(d).prepare()  # nor may a deck --replace delete under it
    finally:
        lmp.kill()
        lmp.wait()
    # all gone now: the stale lock is taken over, with a note
    notes = []
    res = run(d, progress=None, log=notes.append)
    assert res.steps_done == 100
    assert any("taking over the lock" in n and "no longer running" in n for n in notes)
    assert not (d / RunFolder.LOCK).exists()


def test_the_lock_names_the_launched_group_while_running(tmp_path):
    """While run() works, the lock file names this process and the lmp group;
    afterwards it is gone."""
    d = make_dir(tmp_path, deck(n=8, run="run 4000", restart=""))
    seen = {}

    def watch():
        end = time.monotonic() + 30
        while time.monotonic() < end and "groups" not in seen:
            info = RunFolder(d).lock_info()
            if info and info.get("groups"):
                seen.update(info)
                seen["live"] = RunFolder(d).live_lock()
            time.sleep(0.02)

    import threading

    t = threading.Thread(target=watch)
    t.start()
    run(d, progress=None)
    t.join()
    assert seen.get("pid") == os.getpid() and seen["what"] == "run"
    assert seen["groups"][0]["what"] == "lmp"
    # this process's own lock is not "another live run"; the lmp group is named
    assert [name for _, name in seen["live"]] == ["lmp"]
    assert not (d / RunFolder.LOCK).exists()


def _wait_for(pred, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = pred()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError("timed out waiting")


@pytest.mark.parametrize("np_", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_kill_9_of_pyhidem_leaves_lmp_and_the_lock_names_it(tmp_path, np_):
    """kill -9 of pyhidem alone: its lmp ranks (and mpiexec) go on; a second run
    refuses, naming them; once they are gone the stale lock is taken over.
    (The deck writes no thermo rows: a rank writing to the dead pyhidem's pipe
    would die of SIGPIPE at its next row.)"""
    quiet = deck(n=8, run="run 400000", restart="restart 200 restart/restart.*.restart")
    quiet = quiet.replace("thermo 10\n", "thermo 10000000\n")
    d = make_dir(
        tmp_path,
        quiet,
        resume_deck=RESUME.replace("run 100 upto", "run 10"),
        run_json=dict(RUN_JSON, total_steps=400000),
    )
    first = subprocess.Popen(
        _cli("run", str(d), "--np", str(np_), "--quiet"),
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    groups = []
    try:
        info = _wait_for(lambda: (RunFolder(d).lock_info() or {}).get("groups") and RunFolder(d).lock_info())
        groups = [g["pgid"] for g in info["groups"]]
        _wait_for(lambda: list((d / "restart").glob("*.restart")))
        os.kill(first.pid, signal.SIGKILL)
        first.wait()
        live = RunFolder(d).live_lock()
        names = {n for _, n in live}
        assert "lmp" in names and (np_ == 1 or "mpiexec" in names), live
        second = subprocess.run(_cli("run", str(d)), env=_env(), capture_output=True, text=True, timeout=60)
        assert second.returncode == 2
        err = second.stderr.strip()
        assert len(err.splitlines()) == 1 and "in use by a live run" in err and "lmp (pid" in err
        assert "Traceback" not in second.stderr
    finally:
        for g in groups:
            try:
                os.killpg(g, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if first.poll() is None:
            first.kill()
    _wait_for(lambda: not RunFolder(d).live_lock(), timeout=10)
    # the dead run's lock is stale now: the next run takes it over and resumes
    third = subprocess.run(
        _cli("run", str(d), "--np", str(np_)), env=_env(), capture_output=True, text=True, timeout=120
    )
    assert third.returncode == 0, third.stderr
    assert "taking over the lock" in third.stderr
    assert not (d / RunFolder.LOCK).exists()


def test_check_scene_of_the_probes(decked):
    rf = RunFolder(decked)
    rf.check_scene()  # the deck tagged probes/ with its scene
    (decked / "probes" / "SCENE").write_text("0123456789abcdef\n")
    with pytest.raises(FolderError, match="another scene"):
        rf.check_scene()
    (decked / "probes" / "SCENE").unlink()
    with pytest.raises(FolderError, match="cannot tell"):
        rf.check_scene("probes")


def test_a_write_that_fails_half_way_leaves_the_folder_retryable(tmp_path, tiny_scene, monkeypatch):
    """A deck that fails after the data file was written (here a template
    error) removes what it wrote: the next try in the same folder succeeds
    instead of refusing a folder that "holds files pyhidem did not write"."""
    import pyhidem.deck as D

    def broken(*a, **k):
        raise KeyError("deck template 'compression' has no placeholder for ['P']")

    monkeypatch.setattr(D, "_write_run_decks", broken)
    with pytest.raises(KeyError):
        write_scene(tiny_scene, tmp_path / "run")
    assert not (tmp_path / "run" / "ice.data").exists()
    monkeypatch.undo()
    info = write_scene(tiny_scene, tmp_path / "run")
    assert info.data_file.exists() and RunFolder(tmp_path / "run").is_pyhidem()


def test_a_parameter_added_later_stays_out_of_scene_json_at_its_default():
    """Run folders written before lattice_orientation existed keep their hash: at
    its default ("cube") it is not in scene.json, and a scene.json without it reads
    back as the same scene; set to another value it is written and hashed."""
    from pyhidem.folder import scene_hash, scene_json
    from pyhidem.scene import ADDED_LATER, Scene, preset

    cube = preset("sea-ice", "tiny")
    diag = cube.replace(lattice_orientation="diagonal")
    assert set(ADDED_LATER) <= set(cube.to_dict())
    assert "lattice_orientation" not in json.loads(scene_json(cube))
    assert Scene(**json.loads(scene_json(cube))) == cube
    assert json.loads(scene_json(diag))["lattice_orientation"] == "diagonal"
    assert Scene(**json.loads(scene_json(diag))) == diag and scene_hash(diag) != scene_hash(cube)
