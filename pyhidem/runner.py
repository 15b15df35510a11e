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
LAMMPS ``ERROR`` into :class:`~pyhidem.run.LammpsError`.  A run that was
interrupted (Ctrl-C, a killed job) resumes from its newest restart file through
the resume deck, which reads the restart file named by the LAMMPS variable
``restart_file``.  :func:`write_slurm` writes a SLURM batch script doing the
same on a cluster.
"""
from __future__ import annotations

import json
import math
import os
import queue
import re
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time as _time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Iterable, Mapping, Sequence

from .engine import lmp_executable, mpiexec_executable
from .folder import (RunFolder, cut_back, merge_energy, register_child,
                     restart_step, unregister_child)
from .run import LammpsError, rank_error, rank_wrapper

__all__ = ["RunResult", "LammpsError", "run", "write_slurm", "read_run_json",
           "find_restart", "launch_command", "ThermoParser"]

#: Deck run by :func:`run` for a fresh start.
DECK = RunFolder.DECK
#: LAMMPS log kept in the run folder.
LOG = RunFolder.LOG
#: Run description written by the deck writer.
RUN_JSON = RunFolder.RUN_JSON
DEFAULT_RESTART_GLOB = "restart/*.restart"
DEFAULT_RESUME_DECK = RunFolder.RESUME_DECK
DEFAULT_COLUMNS = {"step": "Step", "time": "Time", "damage": "v_damage"}
#: Seconds between two plain progress lines (the first and last always show).
LINE_INTERVAL_S = 30.0
#: Seconds the child gets to exit after SIGTERM before it is killed.
TERMINATE_GRACE_S = 10.0

_LAUNCHERS = {"mpiexec": "mpiexec", "mpirun": "mpiexec", "mpiexec.hydra": "mpiexec",
              "srun": "srun"}
_NO_LAUNCHER = {"", "none", "serial"}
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
        if isinstance(total, bool) or not isinstance(total, (int, float)) or total < 0 \
                or int(total) != total:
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
    for key, default in (("restart_glob", DEFAULT_RESTART_GLOB),
                         ("resume_deck", DEFAULT_RESUME_DECK)):
        v = data.get(key) or default
        if not isinstance(v, str):
            raise ValueError(f"{path}: {key} must be a string, got {v!r}")
        out[key] = v
    if Path(out["restart_glob"]).is_absolute() or ".." in Path(out["restart_glob"]).parts:
        raise ValueError(f"{path}: restart_glob must be relative to the run folder, "
                         f"got {out['restart_glob']!r}")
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


# --------------------------------------------------------------------------
# thermo output


class ThermoParser:
    """Turns LAMMPS screen lines into thermo rows.

    A thermo block starts with a header line whose first word is the step
    column (``Step``); the header names the columns.  Rows are lines of as many
    numbers as the header has names; ``WARNING`` lines inside a block are
    skipped; ``Loop time`` ends a block.

    Parameters
    ----------
    step_col : str
        Name of the step column.
    """

    def __init__(self, step_col: str = "Step"):
        self.step_col = step_col
        self.columns: list[str] | None = None

    def feed(self, line: str) -> dict[str, float] | None:
        """Parse one line; return a row (column name -> value) or None."""
        parts = line.split()
        if not parts:
            return None
        if parts[0] in (self.step_col, "Step"):
            try:
                float(parts[-1])
            except ValueError:
                self.columns = parts
                return None
        if self.columns is None:
            return None
        if parts[0] == "Loop" and line.lstrip().startswith("Loop time"):
            self.columns = None
            return None
        if len(parts) != len(self.columns):
            return None
        try:
            values = [float(p) for p in parts]
        except ValueError:
            return None
        return dict(zip(self.columns, values))


def _fmt_hms(seconds: float | None) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "?"
    s = int(round(seconds))
    h, s = divmod(s, 3600)
    m, s = divmod(s, 60)
    return f"{h}:{m:02d}:{s:02d}"


class _Progress:
    """Progress state shared by the bar and the plain lines."""

    def __init__(self, total: int | None, dt_s: float | None, columns: Mapping[str, str]):
        self.total = total
        self.dt_s = dt_s
        self.columns = columns
        self.step: int | None = None
        self.first_step: int | None = None
        self.first_wall: float | None = None
        self.sim_time: float | None = None
        self.damage: float | None = None
        self.t0 = _time.monotonic()
        # read_restart does not restore LAMMPS's accumulated time (Time starts
        # at 0 again): a resumed run shifts Time to step * dt_s at its first row
        self.resumed = False
        self.time_offset = 0.0

    def update(self, row: Mapping[str, float]) -> bool:
        step_col = self.columns.get("step", "Step")
        step = row.get(step_col, row.get("Step"))
        if step is None or not math.isfinite(step):
            return False
        self.step = int(step)
        now = _time.monotonic()
        t = row.get(self.columns.get("time", "Time"))
        if self.first_step is None:
            self.first_step, self.first_wall = self.step, now
            if self.resumed and t is not None and self.dt_s is not None:
                self.time_offset = self.step * self.dt_s - t
        if t is None:
            if self.dt_s is not None:
                t = self.step * self.dt_s
        else:
            t += self.time_offset
        self.sim_time = t
        self.damage = row.get(self.columns.get("damage", "v_damage"))
        return True

    def eta(self) -> float | None:
        if self.total is None or self.step is None or self.first_step is None:
            return None
        done = self.step - self.first_step
        if done <= 0:
            return None
        rate = done / max(_time.monotonic() - self.first_wall, 1e-9)
        return max(self.total - self.step, 0) / rate

    def extras(self) -> str:
        bits = []
        if self.sim_time is not None:
            bits.append(f"t={self.sim_time:.4g}" + (" s" if self.dt_s is not None else ""))
        if self.damage is not None:
            bits.append(f"damage={self.damage:.4g}")
        return "  ".join(bits)

    def line(self) -> str:
        step = self.step if self.step is not None else 0
        if self.total:
            head = f"step {step}/{self.total} ({100.0 * step / self.total:.1f}%)"
        else:
            head = f"step {step}"
        parts = [head]
        ex = self.extras()
        if ex:
            parts.append(ex)
        parts.append(f"elapsed {_fmt_hms(_time.monotonic() - self.t0)}")
        if self.total is not None:
            parts.append(f"ETA {_fmt_hms(self.eta())}")
        return "pyhidem run: " + "  ".join(parts)

    # the display side; overridden below
    def show(self, final: bool = False) -> None:  # pragma: no cover - abstract
        pass

    def close(self) -> None:
        pass


class _Silent(_Progress):
    pass


class _Lines(_Progress):
    """Plain lines on a stream, at most every :data:`LINE_INTERVAL_S`."""

    def __init__(self, *a, stream: IO[str] | None = None, **kw):
        super().__init__(*a, **kw)
        self.stream = stream
        self.last_shown: float | None = None
        self.last_step_shown: int | None = None

    def _out(self) -> IO[str]:
        return self.stream if self.stream is not None else sys.stderr

    def show(self, final: bool = False) -> None:
        if self.step is None:
            return
        now = _time.monotonic()
        due = (self.last_shown is None or now - self.last_shown >= LINE_INTERVAL_S)
        if self.step == self.last_step_shown:
            return  # (a new run command repeats the last step)
        if due or final:
            out = self._out()
            print(self.line(), file=out)
            out.flush()
            self.last_shown, self.last_step_shown = now, self.step

    def close(self) -> None:
        self.show(final=True)


class _Bar(_Progress):
    """A tqdm bar on stderr."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.bar = None
        self.n = 0

    def show(self, final: bool = False) -> None:
        if self.step is None:
            return
        if self.bar is None:
            from tqdm import tqdm
            # a resumed run starts the bar where its restart left off
            self.n = self.first_step or 0
            self.bar = tqdm(total=self.total, initial=self.n, unit="step",
                            file=sys.stderr, dynamic_ncols=True, desc="lammps")
        delta = self.step - self.n
        if delta:
            self.n = self.step
            self.bar.set_postfix_str(self.extras(), refresh=False)
            if delta > 0:
                self.bar.update(delta)
            else:  # a step counter going back (reset_timestep)
                self.bar.n = self.step
                self.bar.refresh()
        elif final:
            self.bar.set_postfix_str(self.extras())

    def close(self) -> None:
        if self.bar is not None:
            self.show(final=True)
            self.bar.close()


def _have_tqdm() -> bool:
    import importlib.util
    return importlib.util.find_spec("tqdm") is not None


def _make_progress(progress, total, dt_s, columns) -> _Progress:
    if progress is True or progress == "auto":
        isatty = getattr(sys.stderr, "isatty", lambda: False)
        try:
            tty = bool(isatty())
        except Exception:
            tty = False
        kind = "bar" if (tty and _have_tqdm()) else "lines"
    elif progress is False or progress == "lines":
        kind = "lines"
    elif progress is None or progress in ("none", "off"):
        kind = "none"
    elif progress == "bar":
        if not _have_tqdm():
            raise ValueError("progress='bar' needs tqdm (pip install tqdm)")
        kind = "bar"
    else:
        raise ValueError(f"progress must be True, False, None, 'auto', 'bar', 'lines' "
                         f"or 'none', got {progress!r}")
    cls = {"bar": _Bar, "lines": _Lines, "none": _Silent}[kind]
    return cls(total, dt_s, columns)


# --------------------------------------------------------------------------
# the command line


def _which(exe: str, env: Mapping[str, str]) -> str | None:
    if os.sep in exe:
        return exe if os.access(exe, os.X_OK) else None
    return shutil.which(exe, path=env.get("PATH", os.defpath))


def launch_command(np: int = 1, launcher: str | None = "mpiexec",
                   lmp: str | Sequence[str] | None = None,
                   env: Mapping[str, str] | None = None) -> list[str]:
    """The launcher part of the command line: ``[lmp]``, ``[mpiexec, -n, N, lmp]``
    or ``[srun, ..., -n, N, lmp]``.

    Parameters
    ----------
    np : int
        Number of MPI ranks (>= 1).
    launcher : str or None
        ``"mpiexec"`` (or ``"mpirun"``), ``"srun"``, optionally followed by
        extra words (``"srun --mpi=pmi2"``, split with :func:`shlex.split`), a
        full path to one of them, or None / ``"none"`` / ``"serial"`` for no
        launcher (``np`` must then be 1).  With ``mpiexec`` and ``np == 1``
        ``lmp`` runs without a launcher; the bare word ``mpiexec`` means the
        ``mpiexec`` next to this Python (the mpich wheel's) if there is one.
    lmp : str or sequence of str or None
        The LAMMPS executable (words allowed, e.g. ``"lmp -sf omp"``); default
        :func:`pyhidem.engine.lmp_executable`.
    env : mapping or None
        Environment whose ``PATH`` is searched.

    Returns
    -------
    list of str

    Raises
    ------
    ValueError
        If ``np`` is not an integer >= 1, ``launcher`` is unknown, or ``lmp``
        is empty.
    FileNotFoundError
        If the launcher or ``lmp`` is not found.
    """
    if isinstance(np, bool) or not isinstance(np, int) or np < 1:
        raise ValueError(f"np must be an integer >= 1, got {np!r}")
    env = os.environ if env is None else env
    if lmp is None:
        lmp_cmd = [lmp_executable()]
    else:
        lmp_cmd = shlex.split(lmp) if isinstance(lmp, str) else [str(w) for w in lmp]
        if not lmp_cmd:
            raise ValueError(f"lmp must name an executable, got {lmp!r}")
        found = _which(lmp_cmd[0], env)
        if found is None:
            raise FileNotFoundError(f"lmp: executable {lmp_cmd[0]!r} not found")
        lmp_cmd[0] = found
    if launcher is None:
        words: list[str] = []
    elif isinstance(launcher, str):
        try:
            words = shlex.split(launcher)
        except ValueError as e:
            raise ValueError(f"launcher {launcher!r} cannot be split: {e}") from None
    else:
        raise ValueError(f"launcher must be a string or None, got {launcher!r}")
    if not words or words[0].lower() in _NO_LAUNCHER:
        if np != 1:
            raise ValueError(f"np={np} needs a launcher (launcher={launcher!r}): "
                             "use 'mpiexec' or 'srun'")
        return lmp_cmd
    kind = _LAUNCHERS.get(os.path.basename(words[0]))
    if kind is None:
        raise ValueError(f"unknown launcher {words[0]!r} (launcher={launcher!r}): "
                         f"expected one of {sorted(set(_LAUNCHERS))} or 'none'")
    if kind == "mpiexec" and np == 1:
        return lmp_cmd
    if words[0] == "mpiexec":
        try:
            exe = mpiexec_executable()
        except FileNotFoundError as e:
            raise FileNotFoundError(f"launcher {launcher!r}: {e}") from None
    else:
        exe = _which(words[0], env)
        if exe is None:
            raise FileNotFoundError(f"launcher {launcher!r}: {words[0]!r} not found on PATH")
    # ranks other than 0 write their output to files of their own (run.rank_wrapper)
    return [exe] + words[1:] + ["-n", str(np)] + rank_wrapper(lmp_cmd)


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


def _terminate(proc: subprocess.Popen, grace: float) -> None:
    """SIGTERM the child's process group, then SIGKILL it after ``grace`` s."""
    if proc.poll() is not None:
        return
    def send(sig):
        try:
            if hasattr(os, "killpg"):
                os.killpg(proc.pid, sig)
            else:  # pragma: no cover - not POSIX
                proc.send_signal(sig)
        except (ProcessLookupError, PermissionError):
            pass
    send(signal.SIGTERM)
    try:
        proc.wait(timeout=grace)
    except subprocess.TimeoutExpired:
        send(signal.SIGKILL)
        proc.wait()
    except KeyboardInterrupt:  # a second Ctrl-C: no more grace
        send(signal.SIGKILL)
        proc.wait()
        raise
    # the group may outlive its leader (MPI ranks): make sure it is gone
    if hasattr(os, "killpg"):
        send(signal.SIGKILL)


def _reader(stream, q: queue.Queue) -> None:
    try:
        for line in stream:
            q.put(line)
    finally:
        q.put(None)


def run(dir, np: int = 1, launcher: str | None = "mpiexec", progress=True, resume: bool = True,
        lmp=None, env=None, timeout=None, log=None) -> RunResult:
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
                return _run_once(d, np=np, launcher=launcher, progress=progress, resume=resume,
                                 lmp=lmp, env=env, timeout=timeout, note=note, notes=notes)
            except LammpsError as exc:
                bad = getattr(exc, "resumed_from", None)
                if bad is None or "restart" not in str(exc).lower() or not Path(bad).exists():
                    raise
                Path(bad).rename(Path(str(bad) + ".bad"))
                note(f"{Path(bad).relative_to(d)} cannot be read (cut short?): renamed "
                     f"{Path(bad).name}.bad, resuming from the one before")


def _run_once(dir, np: int = 1, launcher: str | None = "mpiexec", progress=True,
        resume: bool = True, lmp: str | Sequence[str] | None = None,
        env: Mapping[str, str] | None = None, timeout: float | None = None,
        note=None, notes=None) -> RunResult:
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
        :func:`launch_command`.
    progress : bool, str or None
        True / ``"auto"``: a tqdm bar on stderr when stderr is a terminal and
        tqdm is installed, else plain progress lines on stderr (at most every
        :data:`LINE_INTERVAL_S` seconds, plus the first and the last state).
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
    if timeout is not None and (isinstance(timeout, bool) or
                                not isinstance(timeout, (int, float)) or not timeout > 0):
        raise ValueError(f"timeout must be a positive number of seconds or None, got {timeout!r}")
    if not isinstance(resume, bool):
        raise ValueError(f"resume must be True or False, got {resume!r}")
    if env is not None and not isinstance(env, Mapping):
        raise ValueError(f"env must be a mapping of environment variables, got {type(env).__name__}")
    full_env = dict(os.environ)
    full_env.setdefault("OMP_NUM_THREADS", "1")
    if env:
        full_env.update({str(k): str(v) for k, v in env.items()})
    cfg = read_run_json(d)
    bar = _make_progress(progress, cfg["total_steps"], cfg["dt_s"], cfg["thermo_columns"])
    try:
        base = launch_command(np, launcher, lmp, full_env)
    except BaseException:
        _close_quietly(bar)
        raise

    restart_glob = cfg["restart_glob"]
    resume_deck = d / cfg["resume_deck"]
    restart = find_restart(d, restart_glob)
    resumed_from: Path | None = None
    rf = RunFolder(d)
    ours = rf.is_pyhidem()
    break_log = cfg.get("break_log") if isinstance(cfg.get("break_log"), str) else None
    try:
        if resume and restart is not None and resume_deck.is_file():
            rf.check_resume(restart)
            step = restart_step(restart)
            if step is None:
                step = _last_int(restart.name)
            note(f"resuming from {restart.relative_to(d).as_posix()}"
                 + (f" (step {step})" if step is not None else ""))
            if ours and step is not None:
                for msg in cut_back(d, step, restart_glob, break_log=break_log):
                    note(f"resuming at step {step}: {msg}")
            resumed_from = restart
            _rotate_log(d)
            args = ["-in", cfg["resume_deck"], "-log", LOG,
                    "-var", "restart_file", restart.relative_to(d).as_posix()]
            deck_path = resume_deck
            bar.resumed = True
        else:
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
                    note(f"no restart file to resume from: starting over without the "
                         f"earlier start's outputs ({gone})")
            args = ["-in", DECK, "-log", LOG]
            deck_path = d / DECK
    except BaseException:
        _close_quietly(bar)
        raise
    static = _glob_static_dir(restart_glob)
    if static:
        (d / static).mkdir(parents=True, exist_ok=True)
    cmd = base + args

    parser = ThermoParser(cfg["thermo_columns"].get("step", "Step"))
    last_row: dict = {}
    tail: deque[str] = deque(maxlen=400)
    error_lines: list[str] = []  # the first ERROR line and the few after it
    t0 = _time.monotonic()
    deadline = t0 + timeout if timeout is not None else None
    rank_error(d, remove=True)                 # an earlier run's rank files
    try:
        proc = subprocess.Popen(cmd, cwd=d, env=full_env, stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, errors="replace", bufsize=1,
                                start_new_session=True)
    except BaseException:
        _close_quietly(bar)
        if resumed_from is not None:
            merge_energy(d)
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
                    _terminate(proc, TERMINATE_GRACE_S)
                    raise subprocess.TimeoutExpired(cmd, timeout, output="".join(tail))
                continue
            if line is None:
                break
            tail.append(line)
            if error_lines and len(error_lines) < 4:
                error_lines.append(line)
            elif not error_lines and line.lstrip().startswith("ERROR"):
                error_lines.append(line)
            row = parser.feed(line)
            if row is not None:
                last_row = row
                if bar.update(row):
                    bar.show()
        rc = proc.wait()
    except BaseException:
        # Ctrl-C, timeout, anything: do not leave LAMMPS running
        _terminate(proc, TERMINATE_GRACE_S)
        _close_quietly(bar)
        raise
    finally:
        reader.join(timeout=1.0)
        if proc.stdout is not None:
            proc.stdout.close()
        if resumed_from is not None:
            # the resumed deck wrote its energy tally anew: join the part before
            merge_energy(d)
        if proc.poll() is not None:
            unregister_child(d, proc.pid)
    wall = _time.monotonic() - t0
    _close_quietly(bar)
    if rc != 0 or error_lines:
        # the ERROR block first (it may have scrolled out of the tail), then the tail
        out = "".join(error_lines) + "".join(tail)
        if not error_lines:
            # under MPI the launcher may tear the ranks down before it has passed
            # their ERROR line on: the other ranks wrote theirs to their own
            # files, rank 0 to its log
            logged = rank_error(d) or LammpsError.find_error(_read_text(d / LOG))
            if logged:
                out = logged + "\n" + out
        err = LammpsError.from_output(out, rc, log_path=d / LOG, deck_path=deck_path)
        err.resumed_from = resumed_from
        raise err
    rank_error(d, remove=True)
    warnings = []
    if ours and break_log:
        w = _check_break_log(d / break_log, cfg["thermo_columns"].get("breaks"),
                             cfg["thermo_columns"].get("step", "Step"), last_row)
        if w:
            warnings.append(w)
    return RunResult(returncode=rc, log_path=d / LOG,
                     steps_done=bar.step if bar.step is not None else 0,
                     wall_s=wall, resumed_from=resumed_from, command=cmd,
                     notes=list(notes), warnings=warnings)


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
    return (f"{path.name} holds {n} breaks up to step {step}, the run counted {counted} "
            f"({column}): the break log is {'incomplete' if n < counted else 'duplicated'}")


def _read_text(path: Path) -> str:
    try:
        return path.read_text(errors="replace")
    except OSError:
        return ""


def _close_quietly(bar: _Progress) -> None:
    try:
        bar.close()
    except Exception:
        pass


# --------------------------------------------------------------------------
# SLURM


def _slurm_cut_back(break_log: str | None) -> list[str]:
    """Bash lines of job.slurm's resume branch that do what :func:`run` does
    before a resume: refuse a restart of another scene (``restart/SCENE``
    against run.json's ``scene_hash``) and cut the outputs the restart has not
    seen back to its step (break-log and energy-tally rows, later dumps and
    checkpoints; :func:`pyhidem.folder.cut_back`)."""
    lines = [
        "    # the restart must belong to this folder's scene",
        "    if [ -f restart/SCENE ] && [ -f run.json ]; then",
        "        want=$(grep -o '\"scene_hash\": *\"[0-9a-f]*\"' run.json | grep -o '[0-9a-f]\\{16\\}' || true)",
        "        have=$(cat restart/SCENE)",
        '        if [ -n "$want" ] && [ "$want" != "$have" ]; then',
        '            echo "job.slurm: $restart was written by another scene ($have; run.json: $want)" >&2',
        "            exit 1",
        "        fi",
        "    fi",
        "    # cut what the restart has not seen back to its step",
    ]
    if break_log:
        q = shlex.quote(break_log)
        lines += [f"    if [ -f {q} ]; then",
                  f"        awk -v s=\"$restart_step\" '/^#/ || $1 <= s' {q} > {q}.tmp && mv {q}.tmp {q}",
                  "    fi"]
    lines += [
        "    # (an energy tally set aside by a resume that was killed: joined first)",
        "    if [ -f .energy.txt.before ] && [ -f energy.txt ]; then",
        "        last=$(awk '!/^#/ {s = $1} END {print s + 0}' .energy.txt.before)",
        "        awk -v s=\"$last\" '!/^#/ && $1 > s' energy.txt >> .energy.txt.before",
        "        mv .energy.txt.before energy.txt",
        "    fi",
        "    if [ -f energy.txt ]; then",
        "        awk -v s=\"$restart_step\" '/^#/ || $1 <= s' energy.txt > .energy.txt.before && rm energy.txt",
        "    fi",
        "    if [ -d dumps ]; then",
        "        for f in dumps/*; do",
        '            m=$(basename "$f" | grep -o "[0-9][0-9]*" | tail -n 1 || true)',
        '            if [ -n "$m" ] && [ "$((10#$m))" -gt "$restart_step" ]; then rm -f "$f"; fi',
        "        done",
        "    fi",
        "    if [ -d checkpoints ]; then",
        '        find checkpoints -name "*.restart" -newer "$restart" -delete',
        "    fi",
    ]
    return lines


_TIME_RE = re.compile(r"^(\d+-\d{1,2}(:\d{2}){0,2}|\d+(:\d{2}){0,2})$")
_SAFE_GLOB_RE = re.compile(r"^[A-Za-z0-9_./*?\[\]-]+$")


def _sbatch_value(name: str, value) -> str:
    s = str(value)
    if not s or any(c in s for c in "\n\r") or s != s.strip():
        raise ValueError(f"{name} must be a one-line value without surrounding spaces, got {value!r}")
    return s


def write_slurm(dir, ntasks: int, time: str = "24:00:00", partition: str | None = None,
                account: str | None = None, job_name: str | None = None,
                modules: Iterable[str] = (), lmp: str = "lmp",
                extra_sbatch: Iterable[str] = ()) -> Path:
    """Write a SLURM batch script ``DIR/job.slurm`` that runs the folder.

    The script runs ``srun lmp -in in.lammps -log log.lammps``; when the
    folder holds restart files (run.json's ``restart_glob``) and the resume
    deck, it runs ``srun lmp -in in.resume.lammps -var restart_file <newest>``
    instead (the newest by the last number in the file name), keeping the
    previous log as ``log.lammps.K``, so resubmitting a job that ran out of
    time continues it. Before a resume it does what :func:`run` does: it
    refuses a restart of another scene (``restart/SCENE`` against run.json's
    ``scene_hash``) and cuts the break log, energy tally, dumps and
    checkpoints back to the restart's step (with awk; checkpoints by their
    time, newer than the restart file).  Submit it from the run folder: ``cd DIR && sbatch
    job.slurm``.  Nothing is printed.

    Parameters
    ----------
    dir : str or os.PathLike
        Run folder holding ``in.lammps``.
    ntasks : int
        MPI ranks (``#SBATCH --ntasks``).
    time : str
        Wall-time limit in a SLURM format (``MM``, ``HH:MM:SS``, ``D-HH:MM``...).
    partition, account, job_name : str or None
        ``--partition``, ``--account``, ``--job-name`` (default: the folder's name).
    modules : iterable of str
        Environment modules to ``module load`` first.
    lmp : str
        LAMMPS executable on the cluster (words allowed, e.g. ``"lmp -sf omp"``).
    extra_sbatch : iterable of str
        More sbatch options, e.g. ``"--mem=8G"`` (a leading ``#SBATCH`` is
        allowed).

    Returns
    -------
    pathlib.Path
        The script, ``DIR/job.slurm``.

    Raises
    ------
    ValueError
        For a bad argument (``ntasks < 1``, a malformed ``time``, ``dir``
        without ``in.lammps``, a multi-line option...).
    """
    d = _check_dir(dir)
    if isinstance(ntasks, bool) or not isinstance(ntasks, int) or ntasks < 1:
        raise ValueError(f"ntasks must be an integer >= 1, got {ntasks!r}")
    if not isinstance(time, str) or not _TIME_RE.match(time.strip()):
        raise ValueError(f"time must be a SLURM time limit such as '24:00:00' or "
                         f"'2-00:00:00', got {time!r}")
    if isinstance(modules, str):
        modules = [modules]
    if isinstance(extra_sbatch, str):
        extra_sbatch = [extra_sbatch]
    if not isinstance(lmp, str) or not shlex.split(lmp):
        raise ValueError(f"lmp must name an executable, got {lmp!r}")
    cfg = read_run_json(d)
    restart_glob, resume_deck = cfg["restart_glob"], cfg["resume_deck"]
    break_log = cfg.get("break_log") if isinstance(cfg.get("break_log"), str) else None
    if break_log is not None and not _SAFE_GLOB_RE.match(break_log):
        raise ValueError(f"break_log {break_log!r} in {d / RUN_JSON} has characters the batch "
                         "script cannot use safely")
    if not _SAFE_GLOB_RE.match(restart_glob):
        raise ValueError(f"restart_glob {restart_glob!r} in {d / RUN_JSON} has characters "
                         "the batch script cannot glob safely")

    name = job_name if job_name is not None else d.name
    sb = [f"#SBATCH --job-name={_sbatch_value('job_name', name)}",
          f"#SBATCH --ntasks={ntasks}",
          f"#SBATCH --time={time.strip()}",
          "#SBATCH --output=slurm-%j.out"]
    if partition is not None:
        sb.append(f"#SBATCH --partition={_sbatch_value('partition', partition)}")
    if account is not None:
        sb.append(f"#SBATCH --account={_sbatch_value('account', account)}")
    for opt in extra_sbatch:
        o = _sbatch_value("extra_sbatch", opt)
        if o.startswith("#SBATCH"):
            o = o[len("#SBATCH"):].strip()
        if not o.startswith("-"):
            raise ValueError(f"extra_sbatch entries must be sbatch options like '--mem=8G', got {opt!r}")
        sb.append(f"#SBATCH {o}")
    mods = []
    for m in modules:
        m = _sbatch_value("modules", m)
        mods.append(f"module load {shlex.quote(m)}")
    lmp_q = " ".join(shlex.quote(w) for w in shlex.split(lmp))
    static = _glob_static_dir(restart_glob)
    q_deck, q_resume, q_log = (shlex.quote(x) for x in (DECK, resume_deck, LOG))
    lines = [
        "#!/bin/bash",
        *sb,
        "",
        f"# written by pyhidem for {d.name}; submit from the run folder:",
        "#   cd <run folder> && sbatch job.slurm",
        "# resubmitting after a time-out resumes from the newest restart file",
        "set -euo pipefail",
        "",
        f"if [ ! -f {q_deck} ]; then",
        f'    echo "job.slurm: no {DECK} here ($PWD): submit from the run folder" >&2',
        "    exit 1",
        "fi",
        *mods,
        'export OMP_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"',
    ]
    if static:
        lines.append(f"mkdir -p {shlex.quote(static)}")
    lines += [
        "",
        "# newest restart file: the largest step number in its name",
        'restart=""',
        "restart_step=-1",
        f"for f in {restart_glob}; do",
        '    [ -f "$f" ] || continue',
        '    n=$(basename "$f" | grep -o "[0-9][0-9]*" | tail -n 1 || true)',
        '    n=$((10#${n:-0}))',
        '    if [ "$n" -gt "$restart_step" ]; then',
        '        restart="$f"',
        '        restart_step="$n"',
        "    fi",
        "done",
        "",
        f'if [ -n "$restart" ] && [ -f {q_resume} ]; then',
        f"    if [ -f {q_log} ]; then",
        "        k=1",
        f"        while [ -e {q_log}.$k ]; do k=$((k + 1)); done",
        f"        mv {q_log} {q_log}.$k",
        "    fi",
        '    echo "resuming from $restart"',
        *_slurm_cut_back(break_log),
        "    rc=0",
        f'    srun {lmp_q} -in {q_resume} -log {q_log} -var restart_file "$restart" || rc=$?',
        "    # the resumed deck wrote its energy tally anew: join the part before",
        "    if [ -f .energy.txt.before ]; then",
        '        if [ -f energy.txt ]; then awk -v s="$restart_step" \'!/^#/ && $1 > s\' energy.txt '
        ">> .energy.txt.before; fi",
        "        mv .energy.txt.before energy.txt",
        "    fi",
        '    exit "$rc"',
        "else",
        f"    srun {lmp_q} -in {q_deck} -log {q_log}",
        "fi",
        "",
    ]
    path = d / "job.slurm"
    path.write_text("\n".join(lines))
    return path
