"""Running ``lmp`` (serial or under MPI) on a deck, with LAMMPS errors turned
into Python exceptions that quote them."""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

from .engine import lmp_executable, mpiexec_executable

__all__ = ["LammpsError", "run_deck"]


class LammpsError(RuntimeError):
    """LAMMPS stopped with an ERROR; the message is LAMMPS's own."""


def run_deck(deck: str | None, workdir, np: int = 1, name: str = "in.lammps",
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
    if np > 1:
        cmd = [mpiexec_executable(), "-n", str(np)] + cmd
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, env=env, timeout=timeout)
    out = proc.stdout + proc.stderr
    if proc.returncode != 0:
        m = re.search(r"^ERROR.*$", out, re.M)
        msg = m.group(0) if m else f"lmp exited with status {proc.returncode}"
        raise LammpsError(f"{msg}\n(deck {workdir / name}, log {workdir / log})")
    return out
