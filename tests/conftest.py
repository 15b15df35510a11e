"""Shared helpers for the pyhidem test suite.

Two ways to drive LAMMPS:

* :func:`lmp_instance` -- the ``lammps`` Python module in this process (fast, gives
  numpy views of forces and torques); the plugin comes through the
  ``lammps.plugins`` entry point exactly as for ``lmp``.
* :func:`run_lmp` -- the ``lmp`` console script in a subprocess (serial or under
  ``mpiexec -n N``), for MPI and end-to-end checks.

``HIDEM_PLUGIN_DIR`` (a folder with ``hidemplugin.so``) overrides the installed
plugin, for working on the C++ without reinstalling.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from pyhidem.launch import launch_command


def _env() -> dict:
    # HIDEM_PLUGIN_DIR reaches LAMMPS through the `lammps.plugins` entry point
    # (pyhidem_lammps.plugin_dir honours it), ahead of the installed plugin
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def source_env() -> dict:
    """The environment for a ``python -m pyhidem.cli`` subprocess that imports
    this source tree's pyhidem (the console script imports the installed copy)."""
    import pyhidem

    env = _env()
    env["PYTHONPATH"] = str(Path(pyhidem.__file__).resolve().parent.parent) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def cli_command(*args: str) -> list[str]:
    """``pyhidem ARGS`` as a command line for :func:`source_env`."""
    import sys

    return [sys.executable, "-m", "pyhidem.cli", *args]


class LammpsFailed(RuntimeError):
    pass


def run_lmp(
    deck: str, cwd: Path, np_: int = 1, name: str = "in.lammps", timeout: float = 600.0, check: bool = True
) -> subprocess.CompletedProcess:
    """Write ``deck`` to ``cwd/name`` and run it with ``lmp`` (``mpiexec -n np_``)."""
    cwd = Path(cwd)
    (cwd / name).write_text(deck)
    cmd = launch_command(np_, "mpiexec") + ["-in", name, "-log", "log.lammps"]
    proc = subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise LammpsFailed(f"lmp failed (rc={proc.returncode}):\n{proc.stdout[-4000:]}\n{proc.stderr[-2000:]}")
    return proc


def lammps_error(output: str) -> str | None:
    """The first ``ERROR...`` line LAMMPS printed, or None."""
    m = re.search(r"^ERROR.*$", output, re.M)
    return m.group(0) if m else None


def read_thermo(log_text: str) -> list[dict[str, np.ndarray]]:
    """Thermo blocks of a LAMMPS log as dicts of column arrays (pyhidem's reader)."""
    from pyhidem.dumps import parse_thermo

    return parse_thermo(log_text)


def lmp_instance(*cmds: str):
    """A ``lammps.lammps`` object with screen and log off; run ``cmds`` in it."""
    from pyhidem.engine import load_lammps

    lammps = load_lammps()
    lmp = lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    for c in cmds:
        lmp.commands_string(c)
    return lmp


@pytest.fixture
def lmp_factory():
    made = []

    def make(*cmds: str):
        lmp = lmp_instance(*cmds)
        made.append(lmp)
        return lmp

    yield make
    for lmp in made:
        lmp.close()
