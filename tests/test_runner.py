"""pyhidem.runner, .run, .progress, .slurm: running a run folder with progress, errors, resume, SLURM.

Tiny plain-LAMMPS decks (LJ fcc, no plugin needed), written by the tests.
"""

from __future__ import annotations

import _thread
import json
import os
import shutil
import signal
import stat
import subprocess
import threading
import time
from pathlib import Path

import pytest

from pyhidem import progress
from pyhidem.dumps import ThermoParser
from pyhidem.launch import LammpsError, launch_command
from pyhidem.runner import find_restart, run
from pyhidem.slurm import write_slurm

HEAD = """\
units lj
atom_style atomic
lattice fcc 0.8442
region box block 0 {n} 0 {n} 0 {n}
create_box 1 box
create_atoms 1 box
mass 1 1.0
velocity all create 1.0 87287 loop geom
"""
FORCES = """\
pair_style lj/cut 2.5
pair_coeff 1 1 1.0 1.0 2.5
fix 1 all nve
variable damage equal step/1000
thermo_style custom step time temp v_damage
thermo 10
"""


def deck(run="run 100", n=4, restart="restart 50 restart/restart.*.restart", extra=""):
    return HEAD.format(n=n) + FORCES + (restart + "\n" if restart else "") + extra + run + "\n"


RESUME = """\
units lj
atom_style atomic
read_restart ${restart_file}
print "RESUMING FROM ${restart_file}"
fix 1 all nve
variable damage equal step/1000
thermo_style custom step time temp v_damage
thermo 10
restart 50 restart/restart.*.restart
run 100 upto
"""

RUN_JSON = {
    "total_steps": 100,
    "dt_s": 0.005,
    "thermo_columns": {"step": "Step", "time": "Time", "damage": "v_damage"},
    "restart_glob": "restart/*.restart",
    "resume_deck": "in.resume.lammps",
}


def make_dir(tmp_path, text=None, run_json=RUN_JSON, resume_deck=None, name="case"):
    d = tmp_path / name
    d.mkdir()
    (d / "in.lammps").write_text(deck() if text is None else text)
    if run_json is not None:
        (d / "run.json").write_text(json.dumps(run_json))
    if resume_deck is not None:
        (d / "in.resume.lammps").write_text(resume_deck)
    return d


def progress_lines(err: str) -> list[str]:
    return [l for l in err.splitlines() if l.startswith("pyhidem run:")]


def procs_in(d: Path) -> list[int]:
    """Live processes whose working folder is ``d``."""
    found = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                if os.readlink(p / "cwd") == str(d.resolve()):
                    found.append(int(p.name))
            except OSError:
                pass
    return found


def wait_gone(d: Path, timeout=5.0) -> list[int]:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        left = procs_in(d)
        if not left:
            return []
        time.sleep(0.05)
    return procs_in(d)


def executable(path: Path, text: str) -> Path:
    path.write_text(text)
    path.chmod(path.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return path


FAKE_SRUN = """\
#!/bin/sh
printf '%s\\n' "$@" > "$SRUN_ARGS"
while [ $# -gt 0 ]; do
  case "$1" in
    -n) shift 2 ;;
    -*) shift ;;
    *) break ;;
  esac
done
exec "$@"
"""


# --------------------------------------------------------------------------
# progress


def test_progress_lines_reach_total(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(progress, "LINE_INTERVAL_S", 0.0)
    d = make_dir(tmp_path)
    res = run(d, progress=False)
    assert res.returncode == 0
    assert res.steps_done == 100
    assert res.resumed_from is None
    assert res.log_path == d.resolve() / "log.lammps"
    assert "Loop time" in res.log_path.read_text()
    assert res.wall_s > 0
    lines = progress_lines(capsys.readouterr().err)
    assert lines[0].startswith("pyhidem run: step 0/100 (0.0%)")
    assert lines[-1].startswith("pyhidem run: step 100/100 (100.0%)")
    assert len(lines) == 11  # every thermo line, thermo 10
    assert "t=0.5 s" in lines[-1] and "damage=0.1" in lines[-1] and "ETA 0:00:00" in lines[-1]
    assert "ETA" in lines[5]


def test_progress_lines_are_periodic_and_end_at_total(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(progress, "LINE_INTERVAL_S", 3600.0)
    d = make_dir(tmp_path)
    run(d, progress=True)  # stderr is captured, not a TTY: plain lines
    lines = progress_lines(capsys.readouterr().err)
    assert len(lines) == 2
    assert "step 0/100" in lines[0] and "step 100/100" in lines[1]


def test_progress_counts_steps_over_several_run_commands(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(progress, "LINE_INTERVAL_S", 0.0)
    d = make_dir(tmp_path, deck(run="run 60\nrun 40"))
    res = run(d, progress=False)
    assert res.steps_done == 100
    steps = [l.split()[3] for l in progress_lines(capsys.readouterr().err)]
    assert steps[-1] == "100/100"
    assert steps.count("60/100") == 1  # the second block's first row is not repeated


def test_progress_without_run_json(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(progress, "LINE_INTERVAL_S", 0.0)
    text = deck().replace("thermo_style custom step time temp v_damage", "thermo_style custom step temp")
    d = make_dir(tmp_path, text, run_json=None)
    res = run(d, progress=False)
    assert res.steps_done == 100
    last = progress_lines(capsys.readouterr().err)[-1]
    assert last.startswith("pyhidem run: step 100 ")  # no total
    assert "ETA" not in last and "damage" not in last and "t=" not in last


def test_progress_time_from_dt_when_no_time_column(tmp_path, capsys):
    text = deck().replace("thermo_style custom step time temp v_damage", "thermo_style custom step temp")
    d = make_dir(tmp_path, text, run_json={"total_steps": 100, "dt_s": 0.25})
    run(d, progress=False)
    last = progress_lines(capsys.readouterr().err)[-1]
    assert "t=25 s" in last and "damage" not in last


def test_progress_tqdm_bar(tmp_path, capsys):
    pytest.importorskip("tqdm")
    d = make_dir(tmp_path)
    res = run(d, progress="bar")
    assert res.steps_done == 100
    err = capsys.readouterr().err
    assert "100/100" in err and "damage=0.1" in err
    assert not progress_lines(err)


def test_progress_none_is_silent(tmp_path, capsys):
    d = make_dir(tmp_path)
    run(d, progress=None)
    cap = capsys.readouterr()
    assert cap.err == "" and cap.out == ""


def test_batch_lines_throttle_and_eta():
    """A batch of 5 jobs ending at t = 2, 4, 20, 21, 30 s with lines at most
    every 10 s: the first, the first due (t = 20) and the last are shown; the
    ETA is the jobs left at the mean time per job done."""
    clock = iter([0.0, 2.0, 2.0, 4.0, 20.0, 20.0, 21.0, 30.0, 30.0])
    lines = []
    b = progress.BatchLines(5, lines.append, interval=10.0, clock=lambda: next(clock))
    for name in "abcde":
        b.done(name)
    assert lines == [
        "probes: 1/5 done (last: a), elapsed 0:00:02, ETA 0:00:08",
        "probes: 3/5 done (last: c), elapsed 0:00:20, ETA 0:00:13",
        "probes: 5/5 done (last: e), elapsed 0:00:30, ETA 0:00:00",
    ]


def test_batch_lines_beat_while_long_jobs_run():
    """Two probes running from t = 0 with lines due every 30 s: a beat at
    t = 20 s says nothing, one at 31 s names both running jobs, one at 40 s
    (9 s after it) nothing; the first ends at 65 s (shown: 34 s since the
    last line), a beat at 80 s says nothing and one at 96 s names the job
    left. So a line comes at least every interval (plus the beat's period)
    however long the jobs run."""
    clock = iter([0.0, 20.0, 31.0, 40.0, 65.0, 65.0, 80.0, 96.0])
    lines = []
    b = progress.BatchLines(2, lines.append, interval=30.0, clock=lambda: next(clock))
    b.started("eta from e0.004")
    b.started("eta2 from e0.004")
    b.beat()
    b.beat()
    b.beat()
    b.done("eta from e0.004")
    b.beat()
    b.beat()
    assert lines == [
        "probes: 0/2 done (running: eta from e0.004, eta2 from e0.004), elapsed 0:00:31, ETA ?",
        "probes: 1/2 done (last: eta from e0.004), elapsed 0:01:05, ETA 0:01:05",
        "probes: 1/2 done (running: eta2 from e0.004), elapsed 0:01:36, ETA 0:01:36",
    ]


def test_batch_heartbeat_thread_beats_and_stops():
    """The heartbeat thread calls beat() while the block runs and stops with it."""
    lines = []
    b = progress.BatchLines(1, lines.append, interval=1e-3)
    b.started("G from d0.9")
    with b.heartbeat(every=0.01):
        time.sleep(0.2)
    n = len(lines)
    time.sleep(0.05)
    assert n >= 3 and len(lines) == n and "running: G from d0.9" in lines[0]


def test_batch_lines_count_jobs_from_threads():
    """Jobs ending in 8 threads are all counted once, and the last line says so."""
    lines = []
    b = progress.BatchLines(64, lines.append, interval=1e9)
    workers = [threading.Thread(target=lambda: [b.done("x") for _ in range(8)]) for _ in range(8)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert b.n_done == 64
    assert len(lines) == 2 and lines[-1].startswith("probes: 64/64 done")


def test_thermo_parser_skips_warnings_and_ends_at_loop_time():
    p = ThermoParser()
    lines = [
        "Per MPI rank memory 3.1 | 3.1 | 3.1 Mbytes",
        "   Step   Time   Temp",
        "  0   0   1.0",
        "WARNING: something odd (src/x.cpp:1)",
        " 10 0.05 0.8",
        "Loop time of 0.01 on 1 procs for 10 steps with 256 atoms",
        "1 2 3",
    ]
    rows = [r for r in map(p.feed, lines) if r is not None]
    assert rows == [{"Step": 0.0, "Time": 0.0, "Temp": 1.0}, {"Step": 10.0, "Time": 0.05, "Temp": 0.8}]


# --------------------------------------------------------------------------
# errors


def test_error_becomes_lammps_error(tmp_path):
    d = make_dir(tmp_path, deck(extra="bogus_command 1 2\n"))
    with pytest.raises(LammpsError) as ei:
        run(d, progress=None)
    e = ei.value
    assert e.message.startswith("ERROR: Unknown command: bogus_command 1 2")
    assert "Last input line: bogus_command 1 2" in e.message
    assert e.returncode != 0
    assert e.log_path == d.resolve() / "log.lammps"
    assert "Unknown command" in str(e) and "log.lammps" in str(e)


@pytest.mark.mpi
def test_mpi_error_on_proc_becomes_lammps_error(tmp_path):
    d = make_dir(tmp_path, deck(restart="", extra="write_restart nodir/x.restart\n"))
    with pytest.raises(LammpsError) as ei:
        run(d, np=2, progress=None)
    e = ei.value
    assert e.message.startswith("ERROR on proc 0: Cannot open restart file nodir/x.restart")
    assert e.returncode != 0
    assert e.log_path == d.resolve() / "log.lammps"
    assert wait_gone(d) == []


def test_find_error_matches_on_proc_and_last_input_line():
    out = (
        "Step Temp\n0 1\nERROR on proc 3: Bond atoms 1 2 missing (src/x.cpp:9)\n"
        "Last input line: run 10\nAbort(1) on node 3\n"
    )
    assert LammpsError.find_error(out) == (
        "ERROR on proc 3: Bond atoms 1 2 missing (src/x.cpp:9)\nLast input line: run 10"
    )
    assert LammpsError.find_error("all fine\n") is None


def test_nonzero_exit_without_error_line_quotes_tail(tmp_path):
    d = make_dir(tmp_path)
    fake = executable(tmp_path / "fake_lmp", "#!/bin/sh\necho starting\necho 'it went wrong'\nexit 3\n")
    with pytest.raises(LammpsError) as ei:
        run(d, lmp=str(fake), progress=None)
    e = ei.value
    assert e.returncode == 3
    assert "status 3" in e.message and "it went wrong" in e.message
    assert "it went wrong" in e.output_tail


# --------------------------------------------------------------------------
# resume


def interrupted_dir(tmp_path):
    """A folder whose run stopped at step 60 (restart files at 20, 40, 60) of 100."""
    d = make_dir(tmp_path, deck(run="run 60", restart="restart 20 restart/restart.*.restart"), resume_deck=RESUME)
    res = run(d, progress=None)
    assert res.steps_done == 60
    names = sorted(p.name for p in (d / "restart").iterdir())
    assert names == ["restart.20.restart", "restart.40.restart", "restart.60.restart"]
    # the newest file by mtime is not the newest by step: step numbers win
    later = time.time() + 100
    os.utime(d / "restart" / "restart.20.restart", (later, later))
    return d


def test_resume_picks_newest_restart(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(progress, "LINE_INTERVAL_S", 0.0)
    d = interrupted_dir(tmp_path)
    first_log = (d / "log.lammps").read_text()
    capsys.readouterr()
    res = run(d, progress=False)
    newest = d.resolve() / "restart" / "restart.60.restart"
    assert res.resumed_from == newest
    i = res.command.index("-var")
    assert res.command[i : i + 3] == ["-var", "restart_file", "restart/restart.60.restart"]
    assert res.command[res.command.index("-in") + 1] == "in.resume.lammps"
    assert res.steps_done == 100
    log = (d / "log.lammps").read_text()
    assert "RESUMING FROM restart/restart.60.restart" in log
    assert (d / "log.lammps.1").read_text() == first_log  # the first part's log is kept
    lines = progress_lines(capsys.readouterr().err)
    assert lines[0].startswith("pyhidem run: step 60/100")
    assert lines[-1].startswith("pyhidem run: step 100/100")
    # LAMMPS restarts its Time column at 0 after read_restart; progress shows
    # the time since the start of the simulation
    assert "t=0.3 s" in lines[0] and "t=0.5 s" in lines[-1]


def test_resume_skips_a_truncated_restart(tmp_path):
    """A restart file cut short (a kill while LAMMPS wrote it) is renamed *.bad
    and the run resumes from the next newest."""
    d = interrupted_dir(tmp_path)
    newest = d / "restart" / "restart.60.restart"
    newest.write_bytes(newest.read_bytes()[:200])
    res = run(d, progress=None)
    assert res.resumed_from == d.resolve() / "restart" / "restart.40.restart"
    assert (d / "restart" / "restart.60.restart.bad").exists()
    assert res.steps_done == 100


def test_resume_false_starts_fresh(tmp_path):
    d = interrupted_dir(tmp_path)
    res = run(d, progress=None, resume=False)
    assert res.resumed_from is None
    assert "-var" not in res.command
    assert res.command[res.command.index("-in") + 1] == "in.lammps"
    assert "RESUMING" not in (d / "log.lammps").read_text()
    assert not (d / "log.lammps.1").exists()
    # the old trajectory's restarts are gone, the fresh run wrote its own
    assert res.steps_done == 60
    assert {p.name for p in (d / "restart").iterdir()} == {
        "restart.20.restart",
        "restart.40.restart",
        "restart.60.restart",
    }
    # (restart.20 was rewritten: its mtime is no longer 100 s in the future)
    assert (d / "restart" / "restart.20.restart").stat().st_mtime < time.time() + 50


def test_no_resume_deck_starts_fresh(tmp_path):
    d = interrupted_dir(tmp_path)
    (d / "in.resume.lammps").unlink()
    res = run(d, progress=None)
    assert res.resumed_from is None and "-var" not in res.command


def test_find_restart_by_number_then_mtime(tmp_path):
    r = tmp_path / "restart"
    r.mkdir()
    assert find_restart(tmp_path) is None
    for n in (5, 100, 40):
        (r / f"restart.{n}.restart").write_text("x")
    assert find_restart(tmp_path).name == "restart.100.restart"
    (tmp_path / "a.rst").write_text("x")
    (tmp_path / "b.rst").write_text("x")
    t = time.time()
    os.utime(tmp_path / "a.rst", (t + 10, t + 10))
    assert find_restart(tmp_path, "*.rst").name == "a.rst"


def _interrupt_when_restart_appears(d: Path, limit=20.0):
    """A thread that interrupts the main thread once a restart file exists;
    ``thread.fired`` says whether it did (within ``limit`` s)."""

    def watch():
        end = time.monotonic() + limit
        while time.monotonic() < end:
            if list((d / "restart").glob("*.restart")):
                time.sleep(0.2)
                t.fired = True
                _thread.interrupt_main()
                return
            time.sleep(0.02)

    t = threading.Thread(target=watch, daemon=True)
    t.fired = False
    t.start()
    return t


@pytest.fixture
def python_sigint():
    """Python's own SIGINT handler for the test: a job started with SIGINT
    ignored (``nohup ... &``, some CI runners) inherits SIG_IGN, and then
    neither Ctrl-C nor ``_thread.interrupt_main`` raises KeyboardInterrupt."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


@pytest.mark.parametrize("np_", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_ctrl_c_stops_lammps_and_next_run_resumes(tmp_path, np_, python_sigint):
    long = deck(n=8, run="run 200000", restart="restart 100 restart/restart.*.restart")
    resume = RESUME.replace("run 100 upto", "run 10")
    d = make_dir(tmp_path, long, resume_deck=resume, run_json=dict(RUN_JSON, total_steps=200000))
    watcher = _interrupt_when_restart_appears(d)
    t0 = time.monotonic()
    # the timeout ends the run if the watcher never fires (a TimeoutExpired, not
    # a KeyboardInterrupt: the test fails instead of running on)
    with pytest.raises(KeyboardInterrupt):
        run(d, np=np_, progress=None, timeout=40)
    watcher.join()
    assert watcher.fired
    assert time.monotonic() - t0 < 25
    assert wait_gone(d) == []
    res = run(d, np=np_, progress=None)
    assert res.resumed_from is not None and res.resumed_from.parent == d.resolve() / "restart"
    assert "-var" in res.command
    step = int(res.resumed_from.name.split(".")[1])
    assert res.steps_done == step + 10


def test_timeout_terminates(tmp_path):
    d = make_dir(tmp_path, deck(n=8, run="run 200000", restart=""))
    with pytest.raises(subprocess.TimeoutExpired):
        run(d, progress=None, timeout=1.0)
    assert wait_gone(d) == []


# --------------------------------------------------------------------------
# launchers


def test_srun_launcher_with_extra_words(tmp_path):
    d = make_dir(tmp_path)
    bindir = tmp_path / "bin"
    bindir.mkdir()
    executable(bindir / "srun", FAKE_SRUN)
    args_file = tmp_path / "srun_args"
    env = {"PATH": f"{bindir}{os.pathsep}{os.environ.get('PATH', '')}", "SRUN_ARGS": str(args_file)}
    res = run(d, np=2, launcher="srun --mpi=pmi2", env=env, progress=None)
    assert res.steps_done == 100
    assert res.command[:4] == [str(bindir / "srun"), "--mpi=pmi2", "-n", "2"]
    args = args_file.read_text().split("\n")
    assert args[:3] == ["--mpi=pmi2", "-n", "2"]
    # each rank runs lmp through the rank wrapper (ranks > 0 write log.rank<N>.txt)
    assert args[3:5] == ["sh", "-c"] and args[7].endswith("lmp") and "in.lammps" in args


def test_launch_command_shapes():
    assert len(launch_command(1)) == 1  # serial: plain lmp
    cmd = launch_command(3, "mpiexec")
    assert cmd[1:3] == ["-n", "3"] and Path(cmd[0]).name == "mpiexec"
    assert launch_command(1, None) == launch_command(1, "mpiexec")


# --------------------------------------------------------------------------
# SLURM


def test_write_slurm(tmp_path, capsys):
    d = make_dir(tmp_path, resume_deck=RESUME)
    path = write_slurm(
        d,
        64,
        time="2-00:00:00",
        partition="compute",
        account="glac01",
        job_name="calving",
        modules=["lammps/2025"],
        lmp="lmp_mpi -sf omp",
        extra_sbatch=["--mem=8G", "#SBATCH --exclusive"],
    )
    assert path == d.resolve() / "job.slurm"
    text = path.read_text()
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err == ""
    assert subprocess.run(["bash", "-n", str(path)], capture_output=True).returncode == 0
    assert text.startswith("#!/bin/bash\n")
    for want in (
        "#SBATCH --ntasks=64",
        "#SBATCH --time=2-00:00:00",
        "#SBATCH --partition=compute",
        "#SBATCH --account=glac01",
        "#SBATCH --job-name=calving",
        "#SBATCH --mem=8G",
        "#SBATCH --exclusive",
        "module load lammps/2025",
        "srun lmp_mpi -sf omp -in in.lammps -log log.lammps",
        'srun lmp_mpi -sf omp -in in.resume.lammps -log log.lammps -var restart_file "$restart"',
    ):
        assert want in text, want
    # all #SBATCH lines come before the first command
    first_cmd = next(i for i, l in enumerate(text.splitlines()[1:]) if l and not l.startswith("#"))
    assert all(not l.startswith("#SBATCH") for l in text.splitlines()[1 + first_cmd :])


def test_write_slurm_script_picks_branch(tmp_path):
    if shutil.which("bash") is None:
        pytest.skip("no bash")
    d = make_dir(tmp_path, resume_deck=RESUME)
    path = write_slurm(d, 4)
    assert "#SBATCH --job-name=case" in path.read_text()
    bindir = tmp_path / "bin"
    bindir.mkdir()
    executable(bindir / "srun", '#!/bin/sh\necho "srun $*"\n')
    env = dict(os.environ, PATH=f"{bindir}{os.pathsep}{os.environ.get('PATH', '')}")
    out = subprocess.run(["bash", str(path)], cwd=d, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "srun lmp -in in.lammps -log log.lammps" in out.stdout
    for n in (5, 100, 40):
        (d / "restart" / f"restart.{n}.restart").write_text("x")
    (d / "log.lammps").write_text("old log")
    out = subprocess.run(["bash", str(path)], cwd=d, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert ("srun lmp -in in.resume.lammps -log log.lammps -var restart_file restart/restart.100.restart") in out.stdout
    assert (d / "log.lammps.1").read_text() == "old log"
    # submitted from elsewhere: refuses
    out = subprocess.run(["bash", str(path)], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode != 0 and "submit from the run folder" in out.stderr


# --------------------------------------------------------------------------
# bad arguments


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(np=0), "np"),
        (dict(np=-2), "np"),
        (dict(np=2.0), "np"),
        (dict(np=True), "np"),
        (dict(launcher="qsub"), "launcher"),
        (dict(np=2, launcher="bogus -x"), "launcher"),
        (dict(np=2, launcher=None), "launcher"),
        (dict(progress="fancy"), "progress"),
        (dict(timeout=0), "timeout"),
        (dict(timeout=-1.0), "timeout"),
        (dict(resume="yes"), "resume"),
        (dict(lmp=""), "lmp"),
    ],
)
def test_run_bad_arguments(tmp_path, kwargs, name):
    d = make_dir(tmp_path)
    with pytest.raises(ValueError, match=name):
        run(d, **kwargs)
    assert not (d / "log.lammps").exists()


def test_run_bad_dir(tmp_path):
    with pytest.raises(ValueError, match=r"dir .* is not a folder"):
        run(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match=r"dir .* has no in.lammps"):
        run(tmp_path / "empty")


def test_run_bad_run_json(tmp_path):
    d = make_dir(tmp_path, run_json=None)
    (d / "run.json").write_text("{not json")
    with pytest.raises(ValueError, match="run.json"):
        run(d)
    (d / "run.json").write_text(json.dumps({"total_steps": "many"}))
    with pytest.raises(ValueError, match="total_steps"):
        run(d)
    (d / "run.json").write_text(json.dumps({"restart_glob": "/abs/*.restart"}))
    with pytest.raises(ValueError, match="restart_glob"):
        run(d)


def test_run_missing_executables(tmp_path):
    d = make_dir(tmp_path)
    with pytest.raises(FileNotFoundError, match="lmp"):
        run(d, lmp="no-such-lmp-here")
    with pytest.raises(FileNotFoundError, match="launcher"):
        run(d, np=2, launcher="srun", env={"PATH": str(tmp_path)})


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(ntasks=0), "ntasks"),
        (dict(ntasks="8"), "ntasks"),
        (dict(ntasks=4, time="tomorrow"), "time"),
        (dict(ntasks=4, partition="a\nb"), "partition"),
        (dict(ntasks=4, extra_sbatch=["mem=8G"]), "extra_sbatch"),
        (dict(ntasks=4, lmp=""), "lmp"),
    ],
)
def test_write_slurm_bad_arguments(tmp_path, kwargs, name):
    d = make_dir(tmp_path)
    with pytest.raises(ValueError, match=name):
        write_slurm(d, **kwargs)
    assert not (d / "job.slurm").exists()
    with pytest.raises(ValueError, match="dir"):
        write_slurm(tmp_path / "nowhere", 4)


def test_write_slurm_resume_cuts_back_and_checks_the_scene(tmp_path):
    """job.slurm's resume does what pyhidem run does first: it refuses a
    restart of another scene, and cuts the break log, energy tally, dumps and
    checkpoints back to the restart's step; the energy tally the resumed deck
    writes anew is joined to the part before."""
    if shutil.which("bash") is None or shutil.which("awk") is None:
        pytest.fail("job.slurm needs bash and awk")
    rj = dict(RUN_JSON, restart_glob="restart/restart.*.restart", break_log="breaks.txt", scene_hash="0123456789abcdef")
    d = make_dir(tmp_path, resume_deck=RESUME, run_json=rj)
    (d / "restart").mkdir()
    (d / "restart" / "SCENE").write_text("0123456789abcdef\n")
    for n in (20, 30):
        (d / "restart" / f"restart.{n}.restart").write_text("x")
    head = "# hidem/beam break log\n# step time tag_lo tag_hi x\n"
    (d / "breaks.txt").write_text(head + "".join(f"{s} 0.1 {s} {s + 1} 0\n" for s in (10, 30, 40, 50)))
    (d / "energy.txt").write_text("# TimeStep pe ke\n" + "".join(f"{s} 1 2\n" for s in (10, 20, 30, 40)))
    (d / "dumps").mkdir()
    for s in (10, 30, 45):
        (d / "dumps" / f"atoms.{s}.txt").write_text("x")
    (d / "checkpoints").mkdir()
    old, new = d / "checkpoints" / "ckpt.d0.9.restart", d / "checkpoints" / "ckpt.d0.8.restart"
    old.write_text("x")
    new.write_text("x")
    t = time.time()
    os.utime(old, (t - 100, t - 100))
    os.utime(d / "restart" / "restart.30.restart", (t - 50, t - 50))
    path = write_slurm(d, 4)
    bindir = tmp_path / "bin"
    bindir.mkdir()
    # a resumed deck: writes its energy tally anew from the restart's step on
    executable(
        bindir / "srun",
        "#!/bin/sh\necho \"srun $*\"\nprintf '# TimeStep pe ke\\n30 1 2\\n40 3 4\\n50 5 6\\n' > energy.txt\n",
    )
    env = dict(os.environ, PATH=f"{bindir}{os.pathsep}{os.environ.get('PATH', '')}")
    out = subprocess.run(["bash", str(path)], cwd=d, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "-var restart_file restart/restart.30.restart" in out.stdout
    assert [ln.split()[0] for ln in (d / "breaks.txt").read_text().splitlines() if not ln.startswith("#")] == [
        "10",
        "30",
    ]
    assert (d / "energy.txt").read_text() == "# TimeStep pe ke\n10 1 2\n20 1 2\n30 1 2\n40 3 4\n50 5 6\n"
    assert sorted(p.name for p in (d / "dumps").iterdir()) == ["atoms.10.txt", "atoms.30.txt"]
    assert sorted(p.name for p in (d / "checkpoints").iterdir()) == ["ckpt.d0.9.restart"]
    # another scene's restart: refused before srun
    (d / "restart" / "SCENE").write_text("fedcba9876543210\n")
    out = subprocess.run(["bash", str(path)], cwd=d, env=env, capture_output=True, text=True)
    assert out.returncode == 1 and "written by another scene" in out.stderr
    assert "srun" not in out.stdout


# --------------------------------------------------------------------------
# run_deck (the probes' runner)


@pytest.mark.parametrize("np_", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_run_deck_returns_output_or_raises_the_error(tmp_path, np_):
    from pyhidem.launch import run_deck

    out = run_deck(deck(run="run 20", restart=""), tmp_path, np=np_)
    assert "Loop time" in out
    assert not list(tmp_path.glob("log.rank*.txt"))  # rank files go after success
    with pytest.raises(LammpsError) as ei:
        run_deck(deck(run="run 20", restart="", extra="bogus_command 1\n"), tmp_path, np=np_)
    assert ei.value.message.startswith("ERROR") and "bogus_command" in ei.value.message
    assert ei.value.returncode != 0
    assert wait_gone(tmp_path) == []
