"""Running a prepared simulation folder: ``pyhidem run DIR``.

A run folder ``DIR`` holds ``in.lammps`` (the deck) and, written by the deck
writer, ``run.json``::

    {"total_steps": 200000, "dt_s": 1e-4,
     "thermo_columns": {"step": "Step", "time": "Time", "damage": "v_damage"},
     "restart_glob": "restart/*.restart",
     "resume_deck": "in.resume.lammps"}

Every key is optional.  :func:`run` starts ``lmp`` in ``DIR`` (serially, or
under ``mpiexec -n N`` / ``srun -n N``), reads its screen output line by line
and feeds a progress bar from the thermo lines (steps done / total, simulated
time, damage, ETA), keeps the LAMMPS log in ``DIR/log.lammps``, and turns a
LAMMPS ``ERROR`` into :class:`~pyhidem.launch.LammpsError`.  A run that was
interrupted (Ctrl-C, a killed job) resumes from its newest restart file through
the resume deck, which reads the restart file named by the LAMMPS variable
``restart_file``.  :func:`pyhidem.slurm.write_slurm` writes a SLURM batch script doing the
same on a cluster.
"""

from __future__ import annotations

import json
import os
import queue
import re
import subprocess
import threading
import time as _time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

from .dumps import ThermoParser
from .folder import RunFolder, cut_back, merge_energy, register_child, restart_step, unregister_child
from .launch import LammpsError, launch_command, rank_error, start, terminate
from .progress import Progress, make_progress

__all__ = ["RunResult", "LammpsError", "run", "read_run_json", "find_restart"]

#: Deck run by :func:`run` for a fresh start.
DECK = RunFolder.DECK
#: LAMMPS log kept in the run folder.
LOG = RunFolder.LOG
#: Run description written by the deck writer.
RUN_JSON = RunFolder.RUN_JSON
DEFAULT_RESTART_GLOB = "restart/*.restart"
DEFAULT_RESUME_DECK = RunFolder.RESUME_DECK
DEFAULT_COLUMNS = {"step": "Step", "time": "Time", "damage": "v_damage"}
#: Seconds the child gets to exit after SIGTERM before it is killed.
TERMINATE_GRACE_S = 10.0

_GLOB_CHARS = set("*?[")


@dataclass
class RunResult:
    """What :func:`run` did.

    Attributes
    ----------
    returncode : int
        Exit status of ``lmp`` (or of its launcher); 0 on success.
    log_path : pathlib.Path
        The LAMMPS log, ``DIR/log.lammps``.
    steps_done : int
        The last step number seen in the thermo output (absolute: a resumed run
        counts the steps before its restart too); 0 if no thermo line came.
    wall_s : float
        Wall-clock seconds of this invocation.
    resumed_from : pathlib.Path or None
        The restart file the run resumed from, None for a fresh start.
    command : list of str
        The command line that was run.
    notes : list of str
        What was done to the folder before the run (outputs of an
        interrupted run cut back to its restart, results of an earlier run
        deleted by a fresh start).
    warnings : list of str
        Problems found in the finished run's outputs (a break log that holds
        fewer or more breaks than the run counted).
    """

    returncode: int
    log_path: Path
    steps_done: int
    wall_s: float
    resumed_from: Path | None
    command: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    warnings: list = field(default_factory=list)


# --------------------------------------------------------------------------
# run.json and restart files


def read_run_json(dir) -> dict:
    """Read ``DIR/run.json`` with defaults for the missing keys.

    Parameters
    ----------
    dir : str or os.PathLike
        The run folder.

    Returns
    -------
    dict
        Keys ``total_steps`` (int or None), ``dt_s`` (float or None),
        ``thermo_columns`` (dict with ``step``, ``time``, ``damage``),
        ``restart_glob`` (str) and ``resume_deck`` (str), plus any other keys
        of the file unchanged.  A folder without ``run.json`` gets the defaults.

    Raises
    ------
    ValueError
        If ``run.json`` is not valid JSON or a key has the wrong type.
    """
    path = Path(dir) / RUN_JSON
    data: dict = {}
    if path.exists():
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}: not valid JSON ({e})") from None
        if not isinstance(data, dict):
            raise ValueError(f"{path}: expected a JSON object, got {type(data).__name__}")
    out = dict(data)
    total = data.get("total_steps")
    if total is not None:
        if isinstance(total, bool) or not isinstance(total, (int, float)) or total < 0 or int(total) != total:
            raise ValueError(f"{path}: total_steps must be a non-negative integer, got {total!r}")
        total = int(total)
    out["total_steps"] = total
    dt = data.get("dt_s")
    if dt is not None:
        if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not dt > 0:
            raise ValueError(f"{path}: dt_s must be a positive number, got {dt!r}")
        dt = float(dt)
    out["dt_s"] = dt
    cols = dict(DEFAULT_COLUMNS)
    given = data.get("thermo_columns") or {}
    if not isinstance(given, dict):
        raise ValueError(f"{path}: thermo_columns must be an object, got {given!r}")
    cols.update({k: v for k, v in given.items() if v})
    out["thermo_columns"] = cols
    for key, default in (("restart_glob", DEFAULT_RESTART_GLOB), ("resume_deck", DEFAULT_RESUME_DECK)):
        v = data.get(key) or default
        if not isinstance(v, str):
            raise ValueError(f"{path}: {key} must be a string, got {v!r}")
        out[key] = v
    if Path(out["restart_glob"]).is_absolute() or ".." in Path(out["restart_glob"]).parts:
        raise ValueError(f"{path}: restart_glob must be relative to the run folder, got {out['restart_glob']!r}")
    return out


def _last_int(name: str) -> int | None:
    nums = re.findall(r"\d+", name)
    return int(nums[-1]) if nums else None


def _restart_files(dir: Path, pattern: str) -> list[Path]:
    return [p for p in dir.glob(pattern) if p.is_file()]


def find_restart(dir, pattern: str = DEFAULT_RESTART_GLOB) -> Path | None:
    """The newest restart file of a run folder.

    Parameters
    ----------
    dir : str or os.PathLike
        The run folder.
    pattern : str
        Glob relative to ``dir`` (run.json's ``restart_glob``).

    Returns
    -------
    pathlib.Path or None
        The file with the largest step number in its name (the last integer of
        the file name, e.g. ``restart.12000.restart``); when some file names
        carry no number, the most recently modified file.  None if none match.
    """
    files = _restart_files(Path(dir), pattern)
    if not files:
        return None
    steps = [_last_int(p.name) for p in files]
    if all(s is not None for s in steps):
        return max(zip(steps, files), key=lambda sf: (sf[0], sf[1].stat().st_mtime))[1]
    return max(files, key=lambda p: p.stat().st_mtime)


def _glob_static_dir(pattern: str) -> str:
    """The leading folders of a glob that hold no wildcard (``restart`` for
    ``restart/*.restart``)."""
    parts = Path(pattern).parts[:-1]
    keep = []
    for part in parts:
        if _GLOB_CHARS & set(part):
            break
        keep.append(part)
    return str(Path(*keep)) if keep else ""


def _rotate_log(dir: Path) -> Path | None:
    """Move ``DIR/log.lammps`` to ``DIR/log.lammps.K`` (first free K)."""
    log = dir / LOG
    if not log.exists():
        return None
    k = 1
    while (dir / f"{LOG}.{k}").exists():
        k += 1
    dest = dir / f"{LOG}.{k}"
    log.rename(dest)
    return dest


def _check_dir(dir) -> Path:
    if dir is None:
        raise ValueError("dir must be a run folder, got None")
    d = Path(dir)
    if not d.is_dir():
        raise ValueError(f"dir {str(d)!r} is not a folder")
    if not (d / DECK).is_file():
        raise ValueError(f"dir {str(d)!r} has no {DECK}")
    return d.resolve()


# --------------------------------------------------------------------------
# running


def _reader(stream, q: queue.Queue) -> None:
    try:
        for line in stream:
            q.put(line)
    finally:
        q.put(None)


def run(
    dir,
    np: int = 1,
    launcher: str | None = "mpiexec",
    progress=True,
    resume: bool = True,
    lmp=None,
    env=None,
    timeout=None,
    log=None,
) -> RunResult:
    """Run a folder's deck; see :func:`_run_once` for the parameters.

    The folder is locked while the run works in it (:meth:`RunFolder.lock
    <pyhidem.folder.RunFolder.lock>`): a second run in it raises
    :class:`~pyhidem.folder.FolderBusy` naming the live processes (pyhidem,
    ``mpiexec``, the ``lmp`` ranks); a lock whose processes are all gone is
    taken over with a note.

    A restart file cut short (a run killed while writing it) makes the resumed
    run fail in ``read_restart``; it is then renamed ``*.bad`` and the run
    resumes from the next newest one.

    ``log`` (a callable, or None) gets a one-line note for what was done to
    the folder before the run (also in :attr:`RunResult.notes`).
    """
    d = _check_dir(dir)
    notes: list[str] = []

    def note(msg: str) -> None:
        notes.append(msg)
        if log is not None:
            log(msg)

    with RunFolder(d).lock("run", log=log):
        while True:
            try:
                return _run_once(
                    d,
                    np=np,
                    launcher=launcher,
                    progress=progress,
                    resume=resume,
                    lmp=lmp,
                    env=env,
                    timeout=timeout,
                    note=note,
                    notes=notes,
                )
            except LammpsError as exc:
                bad = getattr(exc, "resumed_from", None)
                if bad is None or "restart" not in str(exc).lower() or not Path(bad).exists():
                    raise
                Path(bad).rename(Path(str(bad) + ".bad"))
                note(
                    f"{Path(bad).relative_to(d)} cannot be read (cut short?): renamed "
                    f"{Path(bad).name}.bad, resuming from the one before"
                )


def _run_once(
    dir,
    np: int = 1,
    launcher: str | None = "mpiexec",
    progress=True,
    resume: bool = True,
    lmp: str | Sequence[str] | None = None,
    env: Mapping[str, str] | None = None,
    timeout: float | None = None,
    note=None,
    notes=None,
) -> RunResult:
    """Run LAMMPS on a run folder, with progress, errors and resume.

    Runs ``lmp -in in.lammps -log log.lammps`` in ``dir`` (under the MPI
    launcher when ``np > 1``).  If the folder holds restart files matching
    run.json's ``restart_glob`` and the resume deck (``resume_deck``,
    default ``in.resume.lammps``) exists, runs
    ``lmp -in in.resume.lammps -log log.lammps -var restart_file <newest>``
    instead; the previous log is then kept as ``log.lammps.K``.

    Parameters
    ----------
    dir : str or os.PathLike
        Run folder holding ``in.lammps`` (and ``run.json``, optional).
    np : int
        Number of MPI ranks.
    launcher : str or None
        ``"mpiexec"`` (default), ``"mpirun"`` or ``"srun"``, optionally with
        extra words (``"srun --mpi=pmi2"``); None for no launcher.  See
        :func:`pyhidem.launch.launch_command`.
    progress : bool, str or None
        True / ``"auto"``: a tqdm bar on stderr when stderr is a terminal and
        tqdm is installed, else plain progress lines on stderr (at most every
        :data:`pyhidem.progress.LINE_INTERVAL_S` seconds, plus the first and the last state).
        False / ``"lines"``: always the plain lines.  ``"bar"``: always the
        bar.  None / ``"none"``: nothing.  Progress shows the step against
        run.json's ``total_steps``, the simulated time (the thermo time
        column, shifted after a resume since ``read_restart`` starts LAMMPS's
        time at 0 again; else step * ``dt_s``), the damage column and the ETA.
    resume : bool
        Resume from the newest restart file when possible.  False starts from
        ``in.lammps`` and first deletes restart files left by an earlier run
        (those matching ``restart_glob``), so that a later resume cannot pick
        up a restart of the old trajectory; in a folder written by pyhidem
        every result of the earlier run goes (checkpoints, probes, dumps, the
        break log, energy tally, logs, ``rheology.*``).

        A resume in a pyhidem folder first checks that the restart file
        belongs to the folder's scene (:meth:`RunFolder.check_resume
        <pyhidem.folder.RunFolder.check_resume>`) and cuts the outputs that
        the restart has not seen back to its step
        (:func:`~pyhidem.folder.cut_back`: break-log and energy-tally rows,
        dumps, checkpoints of later steps), so that the resumed run continues
        them instead of writing those steps twice.  A fresh start there
        begins without the outputs of an earlier, unfinished one.
    lmp : str or sequence of str or None
        The LAMMPS executable; default the ``lmp`` of the lammps wheel.
    env : mapping or None
        Extra environment variables for LAMMPS, on top of ``os.environ``
        (``OMP_NUM_THREADS`` defaults to 1).
    timeout : float or None
        Seconds after which the run is terminated.

    Returns
    -------
    RunResult

    Raises
    ------
    ValueError
        For a bad argument (``np < 1``, ``dir`` without ``in.lammps``, an
        unknown ``launcher``, a bad ``progress`` or ``timeout``) or a bad
        ``run.json``.
    FileNotFoundError
        If ``lmp`` or the launcher cannot be found.
    LammpsError
        If LAMMPS stops with an ERROR (the message quotes it, with the
        ``Last input line``), or exits nonzero without one (the message holds
        the tail of its output).
    subprocess.TimeoutExpired
        If ``timeout`` ran out; the run was terminated.
    KeyboardInterrupt
        On Ctrl-C: the LAMMPS process group is terminated first, so that the
        next :func:`run` resumes from the last restart file.
    pyhidem.folder.FolderError
        (a ValueError) If the restart file belongs to another scene.
    """
    d = _check_dir(dir)
    note = note or (lambda msg: None)
    notes = [] if notes is None else notes
    full_env = _run_env(timeout, resume, env)
    cfg = read_run_json(d)
    bar = make_progress(progress, cfg["total_steps"], cfg["dt_s"], cfg["thermo_columns"])
    try:
        base = launch_command(np, launcher, lmp, full_env)
        args, deck_path, resumed_from = _start(d, cfg, resume, note)
    except BaseException:
        _close_quietly(bar)
        raise
    bar.resumed = resumed_from is not None
    static = _glob_static_dir(cfg["restart_glob"])
    if static:
        (d / static).mkdir(parents=True, exist_ok=True)
    cmd = base + args
    parser = ThermoParser(cfg["thermo_columns"].get("step", "Step"))
    t0 = _time.monotonic()
    try:
        rc, out = _stream(cmd, d, full_env, timeout, parser, bar)
    finally:
        if resumed_from is not None:
            # the resumed deck wrote its energy tally anew: join the part before
            merge_energy(d)
    wall = _time.monotonic() - t0
    _close_quietly(bar)
    if rc != 0 or out.error_lines:
        err = _lammps_error(d, rc, out, deck_path)
        err.resumed_from = resumed_from
        raise err
    rank_error(d, remove=True)
    warnings = []
    break_log = _break_log(cfg)
    if RunFolder(d).is_pyhidem() and break_log:
        w = _check_break_log(
            d / break_log, cfg["thermo_columns"].get("breaks"), cfg["thermo_columns"].get("step", "Step"), out.last_row
        )
        if w:
            warnings.append(w)
    return RunResult(
        returncode=rc,
        log_path=d / LOG,
        steps_done=bar.step if bar.step is not None else 0,
        wall_s=wall,
        resumed_from=resumed_from,
        command=cmd,
        notes=list(notes),
        warnings=warnings,
    )


def _run_env(timeout, resume, env) -> dict[str, str]:
    """The child's environment, after checking :func:`_run_once`'s plain arguments."""
    if timeout is not None and (isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not timeout > 0):
        raise ValueError(f"timeout must be a positive number of seconds or None, got {timeout!r}")
    if not isinstance(resume, bool):
        raise ValueError(f"resume must be True or False, got {resume!r}")
    if env is not None and not isinstance(env, Mapping):
        raise ValueError(f"env must be a mapping of environment variables, got {type(env).__name__}")
    full_env = dict(os.environ)
    full_env.setdefault("OMP_NUM_THREADS", "1")
    if env:
        full_env.update({str(k): str(v) for k, v in env.items()})
    return full_env


def _break_log(cfg: dict) -> str | None:
    return cfg.get("break_log") if isinstance(cfg.get("break_log"), str) else None


def _start(d: Path, cfg: dict, resume: bool, note) -> tuple[list[str], Path, Path | None]:
    """How this run starts: ``(lmp arguments, deck, restart resumed from or
    None)``; prepares the folder for it (outputs cut back to the restart, or
    an earlier run's results cleared)."""
    restart_glob = cfg["restart_glob"]
    resume_deck = d / cfg["resume_deck"]
    restart = find_restart(d, restart_glob)
    rf = RunFolder(d)
    ours = rf.is_pyhidem()
    break_log = _break_log(cfg)
    if resume and restart is not None and resume_deck.is_file():
        rf.check_resume(restart)
        step = restart_step(restart)
        if step is None:
            step = _last_int(restart.name)
        note(f"resuming from {restart.relative_to(d).as_posix()}" + (f" (step {step})" if step is not None else ""))
        if ours and step is not None:
            for msg in cut_back(d, step, restart_glob, break_log=break_log):
                note(f"resuming at step {step}: {msg}")
        _rotate_log(d)
        args = ["-in", cfg["resume_deck"], "-log", LOG, "-var", "restart_file", restart.relative_to(d).as_posix()]
        return args, resume_deck, restart
    if not resume and ours:
        gone = rf.clear_results()
        if gone:
            note(f"--fresh: deleted the earlier run's results ({gone})")
    elif not resume:
        for p in _restart_files(d, restart_glob):
            p.unlink()
    elif ours:
        gone = rf.clear_run_outputs(restart_glob, break_log)
        if gone:
            note(f"no restart file to resume from: starting over without the earlier start's outputs ({gone})")
    return ["-in", DECK, "-log", LOG], d / DECK, None


@dataclass
class _Output:
    """What :func:`_stream` kept of the screen output."""

    tail: deque = field(default_factory=lambda: deque(maxlen=400))
    error_lines: list = field(default_factory=list)  # the first ERROR line and the few after it
    last_row: dict = field(default_factory=dict)

    def take(self, line: str) -> None:
        self.tail.append(line)
        if self.error_lines and len(self.error_lines) < 4:
            self.error_lines.append(line)
        elif not self.error_lines and line.lstrip().startswith("ERROR"):
            self.error_lines.append(line)


def _stream(
    cmd: list[str], d: Path, full_env: dict, timeout: float | None, parser: ThermoParser, bar: Progress
) -> tuple[int, _Output]:
    """Run ``cmd`` in ``d`` in a process group of its own, feeding its screen
    output to the parser and the progress; stop the group on any exception
    (Ctrl-C, the timeout)."""
    out = _Output()
    deadline = _time.monotonic() + timeout if timeout is not None else None
    rank_error(d, remove=True)  # an earlier run's rank files
    try:
        proc = start(cmd, d, full_env, merge_stderr=True)
    except BaseException:
        _close_quietly(bar)
        raise
    q: queue.Queue = queue.Queue()
    reader = threading.Thread(target=_reader, args=(proc.stdout, q), daemon=True)
    reader.start()
    try:
        # the lock names the launched group (mpiexec and its ranks): a kill -9
        # of this process leaves them running, and a second run must see them
        register_child(d, proc.pid, Path(cmd[0]).name)
        while True:
            wait = 0.2
            if deadline is not None:
                wait = min(wait, max(deadline - _time.monotonic(), 0.0))
            try:
                line = q.get(timeout=wait)
            except queue.Empty:
                if deadline is not None and _time.monotonic() >= deadline:
                    terminate(proc, TERMINATE_GRACE_S)
                    raise subprocess.TimeoutExpired(cmd, timeout, output="".join(out.tail))
                continue
            if line is None:
                break
            out.take(line)
            row = parser.feed(line)
            if row is not None:
                out.last_row = row
                if bar.update(row):
                    bar.show()
        rc = proc.wait()
    except BaseException:
        # Ctrl-C, timeout, anything: do not leave LAMMPS running
        terminate(proc, TERMINATE_GRACE_S)
        _close_quietly(bar)
        raise
    finally:
        reader.join(timeout=1.0)
        if proc.stdout is not None:
            proc.stdout.close()
        if proc.poll() is not None:
            unregister_child(d, proc.pid)
    return rc, out


def _lammps_error(d: Path, rc: int, out: _Output, deck_path: Path) -> LammpsError:
    """The error of a failed run: its ERROR block first (it may have scrolled
    out of the tail), then the tail."""
    text = "".join(out.error_lines) + "".join(out.tail)
    if not out.error_lines:
        # under MPI the launcher may tear the ranks down before it has passed
        # their ERROR line on: the other ranks wrote theirs to their own
        # files, rank 0 to its log
        logged = rank_error(d) or LammpsError.find_error(_read_text(d / LOG))
        if logged:
            text = logged + "\n" + text
    return LammpsError.from_output(text, rc, log_path=d / LOG, deck_path=deck_path)


def _check_break_log(path: Path, column: str | None, step_col: str, last_row: dict) -> str | None:
    """A warning when the break log holds another number of breaks than the
    run counted at its last thermo row (breaks lost or written twice)."""
    if not column or not path.is_file() or column not in last_row:
        return None
    step, counted = int(last_row.get(step_col, -1)), int(last_row[column])
    n = 0
    with open(path, errors="replace") as fh:
        for line in fh:
            s = line.split(None, 1)
            if s and not s[0].startswith("#"):
                try:
                    if int(s[0]) <= step:
                        n += 1
                except ValueError:
                    pass
    if n == counted:
        return None
    return (
        f"{path.name} holds {n} breaks up to step {step}, the run counted {counted} "
        f"({column}): the break log is {'incomplete' if n < counted else 'duplicated'}"
    )


def _read_text(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except OSError:
        return ""


def _close_quietly(bar: Progress) -> None:
    try:
        bar.close()
    except Exception:
        pass
