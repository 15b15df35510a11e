"""Running ``lmp`` (serial or under MPI) on a deck, with LAMMPS errors turned
into Python exceptions that quote them."""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

from .engine import lmp_executable, mpiexec_executable

__all__ = ["LammpsError", "run_deck"]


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


def run_deck(deck: str | None, workdir, np: int = 1, name: str = "in.lammps", *, variables=None,
             log: str = "log.lammps", timeout: float | None = None) -> str:
    """Write ``deck`` (unless None) to ``workdir/name`` and run it with ``lmp``.

    Returns LAMMPS's screen output. Raises :class:`LammpsError` quoting the
    first ``ERROR`` line if LAMMPS fails.
    """
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    if deck is not None:
        (workdir / name).write_text(deck)
    cmd = [lmp_executable(), "-in", name, "-log", log]
    for key, value in (variables or {}).items():
        cmd += ["-var", str(key), str(value)]
    if np > 1:
        cmd = [mpiexec_executable(), "-n", str(np)] + cmd
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, env=env, timeout=timeout)
    out = proc.stdout + proc.stderr
    if proc.returncode != 0:
        raise LammpsError.from_output(out, proc.returncode, log_path=workdir / log,
                                      deck_path=workdir / name)
    return out
