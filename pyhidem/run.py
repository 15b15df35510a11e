"""Running ``lmp`` (serial or under MPI) on a deck, with LAMMPS errors turned
into Python exceptions that quote them."""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

from .engine import lmp_executable, mpiexec_executable

__all__ = ["LammpsError", "run_deck", "RANK_FILES", "rank_wrapper", "rank_error"]

#: Files the ranks other than 0 write their screen output to (see :func:`rank_wrapper`).
RANK_FILES = "log.rank*.txt"
# rank 0 keeps the launcher's pipe (progress, the thermo lines); every other
# rank writes its output straight to log.rank<N>.txt in the run folder. When a
# rank aborts, the launcher (MPICH's hydra) tears the others down and may drop
# output it had not yet passed on -- a rank's ERROR line among it (1 run in 10
# to 30 here); a file the rank writes itself keeps it. The rank comes from the
# launcher's environment (hydra, Open MPI, SLURM); without one every process
# keeps the pipe, as before.
_RANK_SH = ('r="${PMI_RANK:-${OMPI_COMM_WORLD_RANK:-${SLURM_PROCID:-0}}}"; '
            'if [ "$r" = 0 ]; then exec "$@"; fi; exec "$@" > "log.rank$r.txt" 2>&1')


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

    def __init__(self, message: str, returncode: int | None = None,
                 log_path: str | os.PathLike | None = None,
                 deck_path: str | os.PathLike | None = None,
                 output_tail: str = ""):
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
        nxt = output[m.end():].lstrip("\r\n").splitlines()[:3]
        for line in nxt:
            lm = _LAST_INPUT_RE.match(line)
            if lm:
                msg += "\n" + lm.group(1).rstrip()
                break
        return msg

    @classmethod
    def from_output(cls, output: str, returncode: int | None, log_path=None,
                    deck_path=None, tail_lines: int = 20) -> "LammpsError":
        """Build the error from LAMMPS's screen output: quote its ERROR line,
        or, if there is none, the last ``tail_lines`` lines of the output."""
        lines = output.rstrip().splitlines()
        tail = "\n".join(lines[-tail_lines:])
        msg = cls.find_error(output)
        if msg is None:
            msg = (f"lmp exited with status {returncode} without an ERROR line; "
                   f"last output:\n{tail}" if tail else
                   f"lmp exited with status {returncode} and no output")
        return cls(msg, returncode=returncode, log_path=log_path,
                   deck_path=deck_path, output_tail=tail)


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


def run_deck(deck: str | None, workdir, np: int = 1, name: str = "in.lammps", *, variables=None,
             log: str = "log.lammps", timeout: float | None = None) -> str:
    """Write ``deck`` (unless None) to ``workdir/name`` and run it with ``lmp``.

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
    cmd = [lmp_executable(), "-in", name, "-log", log]
    for key, value in (variables or {}).items():
        cmd += ["-var", str(key), str(value)]
    if np > 1:
        rank_error(workdir, remove=True)
        cmd = [mpiexec_executable(), "-n", str(np)] + rank_wrapper(cmd)
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")
    proc = subprocess.Popen(cmd, cwd=workdir, env=env, stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            errors="replace", start_new_session=True)
    try:
        register_child(workdir, proc.pid, os.path.basename(cmd[0]))
        stdout, stderr = proc.communicate(timeout=timeout)
    except BaseException:
        _kill_group(proc)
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
        raise LammpsError.from_output(out, proc.returncode, log_path=workdir / log,
                                      deck_path=workdir / name)
    if np > 1:
        rank_error(workdir, remove=True)
    return out


def _kill_group(proc: subprocess.Popen, grace: float = 5.0) -> None:
    """Terminate ``proc``'s process group (SIGTERM, then SIGKILL)."""
    import signal
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass
        try:
            proc.wait(timeout=grace)
            break
        except subprocess.TimeoutExpired:
            continue
    try:
        os.killpg(proc.pid, signal.SIGKILL)        # ranks that outlive the launcher
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()
