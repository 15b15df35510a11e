"""Launching ``lmp``: the one place that builds its command line (serial, under
``mpiexec`` or ``srun``), runs it in a process group of its own, stops that
group, and turns a LAMMPS ERROR into a Python exception that quotes it.

:func:`launch_command` is the command line; :func:`run_deck` runs one deck and
returns its output (probes, validation scenes); :func:`pyhidem.runner.run`
runs a whole run folder with progress and resume on the same two pieces.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import subprocess
from pathlib import Path
from typing import Mapping, Sequence

from .engine import lmp_executable, mpiexec_executable

__all__ = [
    "LammpsError",
    "launch_command",
    "run_deck",
    "start",
    "terminate",
    "RANK_FILES",
    "rank_wrapper",
    "rank_error",
]

#: Files the ranks other than 0 write their screen output to (see :func:`rank_wrapper`).
RANK_FILES = "log.rank*.txt"
# rank 0 keeps the launcher's pipe (progress, the thermo lines); every other
# rank writes its output straight to log.rank<N>.txt in the run folder. When a
# rank aborts, the launcher (MPICH's hydra) tears the others down and may drop
# output it had not yet passed on -- a rank's ERROR line among it (1 run in 10
# to 30 here); a file the rank writes itself keeps it. The rank comes from the
# launcher's environment (hydra, Open MPI, SLURM); without one every process
# keeps the pipe, as before.
_RANK_SH = (
    'r="${PMI_RANK:-${OMPI_COMM_WORLD_RANK:-${SLURM_PROCID:-0}}}"; '
    'if [ "$r" = 0 ]; then exec "$@"; fi; exec "$@" > "log.rank$r.txt" 2>&1'
)


_LAUNCHERS = {
    "mpiexec": "mpiexec",
    "mpirun": "mpiexec",
    "mpiexec.hydra": "mpiexec",
    "mpirun.openmpi": "mpiexec",
    "mpiexec.openmpi": "mpiexec",
    "mpirun.mpich": "mpiexec",
    "mpiexec.mpich": "mpiexec",
    "srun": "srun",
}
_NO_LAUNCHER = {"", "none", "serial"}

_ERROR_RE = re.compile(r"^\s*(ERROR(?: on proc \d+)?:.*)$", re.M)
_LAST_INPUT_RE = re.compile(r"^\s*(Last input line:.*)$", re.M)


class LammpsError(RuntimeError):
    """LAMMPS stopped with an ERROR; the message is LAMMPS's own.

    Parameters
    ----------
    message : str
        The ``ERROR`` (or ``ERROR on proc N``) line LAMMPS printed, followed by
        its ``Last input line: ...`` line when there is one; or, when LAMMPS
        exited without an ERROR line, a note with the tail of its output.
    returncode : int or None
        Exit status of ``lmp`` (or of the MPI launcher).
    log_path : pathlib.Path or None
        The LAMMPS log of the failed run.
    deck_path : pathlib.Path or None
        The input deck that was run.
    output_tail : str
        The last lines of the screen output (stdout and stderr).

    Attributes
    ----------
    message, returncode, log_path, deck_path, output_tail
        As given.
    """

    def __init__(
        self,
        message: str,
        returncode: int | None = None,
        log_path: str | os.PathLike | None = None,
        deck_path: str | os.PathLike | None = None,
        output_tail: str = "",
    ):
        self.message = message
        self.returncode = returncode
        self.log_path = Path(log_path) if log_path is not None else None
        self.deck_path = Path(deck_path) if deck_path is not None else None
        self.output_tail = output_tail
        where = []
        if self.deck_path is not None:
            where.append(f"deck {self.deck_path}")
        if self.log_path is not None:
            where.append(f"log {self.log_path}")
        if returncode is not None and not _ERROR_RE.search(message):
            where.insert(0, f"exit status {returncode}")
        super().__init__(message + (f"\n({', '.join(where)})" if where else ""))

    @staticmethod
    def find_error(output: str) -> str | None:
        """The first ``ERROR``/``ERROR on proc N`` line in ``output`` (plus the
        ``Last input line`` that LAMMPS prints after it), or None."""
        m = _ERROR_RE.search(output)
        if not m:
            return None
        msg = m.group(1).rstrip()
        # LAMMPS prints "Last input line:" right after the ERROR line (rank 0 only)
        nxt = output[m.end() :].lstrip("\r\n").splitlines()[:3]
        for line in nxt:
            lm = _LAST_INPUT_RE.match(line)
            if lm:
                msg += "\n" + lm.group(1).rstrip()
                break
        return msg

    @classmethod
    def from_output(
        cls, output: str, returncode: int | None, log_path=None, deck_path=None, tail_lines: int = 20
    ) -> "LammpsError":
        """Build the error from LAMMPS's screen output: quote its ERROR line,
        or, if there is none, the last ``tail_lines`` lines of the output."""
        lines = output.rstrip().splitlines()
        tail = "\n".join(lines[-tail_lines:])
        msg = cls.find_error(output)
        if msg is None:
            msg = (
                f"lmp exited with status {returncode} without an ERROR line; last output:\n{tail}"
                if tail
                else f"lmp exited with status {returncode} and no output"
            )
        return cls(msg, returncode=returncode, log_path=log_path, deck_path=deck_path, output_tail=tail)


def rank_wrapper(lmp_cmd: list[str]) -> list[str]:
    """``lmp_cmd`` wrapped so that ranks other than 0 write their output to
    ``log.rank<N>.txt`` (for the command after ``mpiexec -n N``)."""
    return ["sh", "-c", _RANK_SH, "sh", *lmp_cmd]


def rank_error(workdir, remove: bool = False) -> str | None:
    """The first ERROR line in the rank files of ``workdir`` (or None); with
    ``remove``, the files are deleted."""
    msg = None
    for p in sorted(Path(workdir).glob(RANK_FILES)):
        if msg is None:
            try:
                msg = LammpsError.find_error(p.read_text(errors="replace"))
            except OSError:
                pass
        if remove:
            try:
                p.unlink()
            except OSError:
                pass
    return msg


def _which(exe: str, env: Mapping[str, str]) -> str | None:
    if os.sep in exe:
        return exe if os.access(exe, os.X_OK) else None
    return shutil.which(exe, path=env.get("PATH", os.defpath))


def launch_command(
    np: int = 1,
    launcher: str | None = "mpiexec",
    lmp: str | Sequence[str] | None = None,
    env: Mapping[str, str] | None = None,
) -> list[str]:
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
            raise ValueError(f"np={np} needs a launcher (launcher={launcher!r}): use 'mpiexec' or 'srun'")
        return lmp_cmd
    kind = _LAUNCHERS.get(os.path.basename(words[0]))
    if kind is None:
        raise ValueError(
            f"unknown launcher {words[0]!r} (launcher={launcher!r}): "
            f"expected one of {sorted(set(_LAUNCHERS))} or 'none'"
        )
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


def run_deck(
    deck: str | None,
    workdir,
    np: int = 1,
    name: str = "in.lammps",
    *,
    variables=None,
    log: str = "log.lammps",
    timeout: float | None = None,
    lmp: str | Sequence[str] | None = None,
    launcher: str | None = "mpiexec",
) -> str:
    """Write ``deck`` (unless None) to ``workdir/name`` and run it with ``lmp``
    (``lmp`` and ``launcher`` as :func:`launch_command` takes them: default the
    wheel's ``lmp`` under its ``mpiexec``).

    Returns LAMMPS's screen output. Raises :class:`LammpsError` quoting the
    first ``ERROR`` line if LAMMPS fails (from the screen output, or from the
    log when the MPI launcher tore the ranks down before passing it on).

    LAMMPS runs in a process group of its own, recorded in the lock of
    ``workdir`` when this process holds it (:mod:`pyhidem.folder`), and
    terminated with all its ranks when this call is interrupted (Ctrl-C, a
    timeout).
    """
    from .folder import register_child, unregister_child

    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    if deck is not None:
        (workdir / name).write_text(deck)
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")
    cmd = launch_command(np, launcher, lmp=lmp, env=env) + ["-in", name, "-log", str(log)]
    for key, value in (variables or {}).items():
        cmd += ["-var", str(key), str(value)]
    if np > 1:
        rank_error(workdir, remove=True)
    proc = start(cmd, workdir, env)
    try:
        register_child(workdir, proc.pid, os.path.basename(cmd[0]))
        stdout, stderr = proc.communicate(timeout=timeout)
    except BaseException:
        terminate(proc)
        raise
    finally:
        unregister_child(workdir, proc.pid)
    out = stdout + stderr
    if proc.returncode != 0:
        if not _ERROR_RE.search(out):
            # the launcher may have dropped it: the other ranks' files, rank 0's log
            logged = rank_error(workdir)
            if logged is None:
                try:
                    logged = LammpsError.find_error((workdir / log).read_text(errors="replace"))
                except OSError:
                    logged = None
            if logged:
                out = logged + "\n" + out
        raise LammpsError.from_output(out, proc.returncode, log_path=workdir / log, deck_path=workdir / name)
    if np > 1:
        rank_error(workdir, remove=True)
    return out


def start(cmd: list[str], cwd, env: Mapping[str, str], merge_stderr: bool = False) -> subprocess.Popen:
    """Start ``cmd`` in ``cwd`` in a process group of its own (so that
    :func:`terminate` stops it with its ranks), stdin closed, text output piped
    (stderr into stdout with ``merge_stderr``, line-buffered for a reader)."""
    return subprocess.Popen(
        cmd,
        cwd=cwd,
        env=dict(env),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT if merge_stderr else subprocess.PIPE,
        text=True,
        errors="replace",
        bufsize=1 if merge_stderr else -1,
        start_new_session=True,
    )


def terminate(proc: subprocess.Popen, grace: float = 10.0) -> None:
    """Stop ``proc``'s process group (``lmp``, or the launcher and its ranks):
    SIGTERM, then SIGKILL after ``grace`` s (at once on a second Ctrl-C)."""

    def send(sig):
        try:
            if hasattr(os, "killpg"):
                os.killpg(proc.pid, sig)
            else:  # pragma: no cover - not POSIX
                proc.send_signal(sig)
        except (ProcessLookupError, PermissionError):
            pass

    if proc.poll() is None:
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
