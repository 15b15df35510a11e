"""A resumed compression run is the uninterrupted run (issue 14 items 2, 3).

The tiny sea-ice scene with an energy tally and dumps, run once without a
break (the reference), then

- resumed from a restart file in the middle, with every output of the later
  steps still in the folder (as after a kill just before the end), and
- killed with ``kill -9`` (pyhidem, mpiexec and the lmp ranks) at random
  points twice, then run to the end,

on 1 and 2 ranks. Both must end with the reference's DONE line (step, time,
damage, breaks) and the very same outputs, byte for byte: break log (each
beam once), energy tally, dumps, checkpoints; every thermo row of every log
equals the reference's row of that step."""

from __future__ import annotations

import os
import random
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest
from conftest import cli_command
from conftest import source_env as _env

from pyhidem import cli
from pyhidem.folder import RunFolder
from pyhidem.runner import run

SETTINGS = ["energy_tally=true", "dump_every=250", "strain_max=0.0016"]


def make_deck(d: Path) -> Path:
    argv = ["deck", "sea-ice", "--size", "tiny", "--out", str(d)]
    for s in SETTINGS:
        argv += ["--set", s]
    assert cli.main(argv) == 0
    return d


def done_line(d: Path) -> str:
    lines = re.findall(r"^DONE step .*$", (d / "log.lammps").read_text(), re.M)
    assert lines, f"{d}: no DONE line"
    return lines[-1]


def outputs(d: Path) -> dict:
    out = {"DONE": done_line(d)}
    for name in ("breaks.txt", "energy.txt"):
        out[name] = (d / name).read_bytes()
    for sub in ("dumps", "checkpoints"):
        out[sub] = {p.name: p.read_bytes() for p in sorted((d / sub).iterdir())}
    return out


def thermo_rows(d: Path) -> dict[tuple, tuple]:
    """Every thermo row (7+ numbers, first an integer step) of every log in
    ``d``, by (step, number of columns: the settling and the loading print
    different ones); a row in several logs must be the same in each."""
    rows: dict[tuple, tuple] = {}
    for log in sorted(d.glob("log.lammps*")):
        for line in log.read_text(errors="replace").splitlines():
            w = line.split()
            if len(w) < 7 or not w[0].isdigit():
                continue
            try:
                vals = tuple(float(x) for x in w)
            except ValueError:
                continue
            key = (int(w[0]), len(w))
            assert rows.setdefault(key, vals) == vals, f"{log.name}: step {key[0]} differs"
    return rows


def compare(got: Path, ref: Path) -> None:
    a, b = outputs(got), outputs(ref)
    assert a["DONE"] == b["DONE"]
    breaks = [ln for ln in a["breaks.txt"].decode().splitlines() if not ln.startswith("#")]
    beams = [tuple(ln.split()[2:4]) for ln in breaks]
    assert len(beams) == len(set(beams)) > 0, "a beam logged twice"
    assert f"breaks {len(beams)}" in a["DONE"]
    for key in ("breaks.txt", "energy.txt", "dumps", "checkpoints"):
        assert a[key] == b[key], key
    ra, rb = thermo_rows(got), thermo_rows(ref)
    assert ra == {s: rb[s] for s in ra} and max(ra) == max(rb)


@pytest.fixture(scope="module", params=[1, pytest.param(2, marks=pytest.mark.mpi)])
def reference(request, tmp_path_factory):
    np_ = request.param
    d = make_deck(tmp_path_factory.mktemp(f"ref{np_}") / "run")
    res = run(d, np=np_, progress=None)
    assert res.resumed_from is None and res.warnings == []
    restarts = sorted((d / "restart").glob("restart.*.restart"), key=lambda p: int(p.name.split(".")[1]))
    assert len(restarts) >= 8
    return np_, d


def test_resume_in_the_middle_is_the_uninterrupted_run(reference, tmp_path):
    np_, ref = reference
    d = tmp_path / "run"
    shutil.copytree(ref, d)
    restarts = sorted((d / "restart").glob("restart.*.restart"), key=lambda p: int(p.name.split(".")[1]))
    mid = restarts[len(restarts) // 2]
    for p in restarts[len(restarts) // 2 + 1 :]:
        p.unlink()  # killed right after writing `mid`, everything else still there
    notes = []
    res = run(d, np=np_, progress=None, log=notes.append)
    assert res.resumed_from == mid.resolve()
    assert res.warnings == []
    step = int(mid.name.split(".")[1])
    # what the restart had not seen was cut back: break rows, energy rows, dumps, checkpoints
    assert any("energy.txt" in n for n in notes) and any("dumps/" in n for n in notes)
    assert notes[0] == f"resuming from restart/{mid.name} (step {step})"
    assert all(f"step {step}" in n for n in notes)
    compare(d, ref)


def _kill_all(proc: subprocess.Popen, d: Path) -> None:
    """kill -9 of pyhidem and of everything its lock names (mpiexec, the ranks)."""
    live = RunFolder(d).live_lock()
    os.kill(proc.pid, signal.SIGKILL)
    for pid, _ in live:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.wait()
    end = time.monotonic() + 10
    while RunFolder(d).live_lock() and time.monotonic() < end:
        time.sleep(0.05)
    assert not RunFolder(d).live_lock()


@pytest.mark.parametrize("seed", [14])
def test_killed_twice_at_random_points_then_resumed(reference, tmp_path, seed):
    np_, ref = reference
    n_restarts = len(list((ref / "restart").glob("restart.*.restart")))
    d = make_deck(tmp_path / "run")
    rng = random.Random(seed * 10 + np_)
    # two kill points: after the k-th restart file appeared, plus a random delay
    ks = sorted(rng.sample(range(1, n_restarts - 1), 2))
    cmd = cli_command("run", str(d), "--np", str(np_), "--quiet")
    killed_at = []
    for k in ks:
        proc = subprocess.Popen(
            cmd, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True
        )
        end = time.monotonic() + 120
        while len(list((d / "restart").glob("restart.*.restart"))) < k:
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < end
            time.sleep(0.01)
        time.sleep(rng.uniform(0.0, 0.4))
        assert proc.poll() is None, "the run ended before it could be killed"
        killed_at.append(len(list((d / "restart").glob("restart.*.restart"))))
        _kill_all(proc, d)
        assert (d / RunFolder.LOCK).exists()  # a dead run's lock stays behind
    done = subprocess.run(cmd[:-1], env=_env(), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "taking over the lock" in done.stderr and "pyhidem run: resuming from restart/" in done.stderr
    assert "warning" not in done.stderr
    compare(d, ref)
