"""Finding and loading the LAMMPS engine (the PyPI ``lammps`` wheel by default).

The wheel's ``liblammps.so`` links ``libmpi.so.12`` from the ``mpich`` wheel,
which the dynamic loader does not find by itself when LAMMPS is used in-process;
:func:`load_lammps` pre-loads it so that ``from lammps import lammps`` works.
"""

from __future__ import annotations

import ctypes
import glob
import os
import shutil
import sys
from pathlib import Path

__all__ = ["load_lammps", "lmp_executable", "mpiexec_executable", "plugin_dir"]

_preloaded = False


def _mpi_library() -> str | None:
    candidates = []
    try:
        from importlib import metadata

        for f in metadata.files("mpich") or []:
            if Path(str(f)).name.startswith("libmpi.so.12"):
                candidates.append(str(f.locate()))
    except Exception:
        pass
    candidates += glob.glob(os.path.join(sys.prefix, "lib", "libmpi.so.12*"))
    for c in candidates:
        if os.path.exists(c):
            return c
    return None


def load_lammps():
    """Return the ``lammps.lammps`` class, with the wheel's MPI library loaded."""
    global _preloaded
    if not _preloaded:
        lib = _mpi_library()
        if lib:
            ctypes.CDLL(lib, mode=ctypes.RTLD_GLOBAL)
        _preloaded = True
    from lammps import lammps

    return lammps


def lmp_executable() -> str:
    """The ``lmp`` next to this Python (the wheel's console script), else on PATH."""
    exe = Path(sys.executable).parent / "lmp"
    if exe.exists():
        return str(exe)
    found = shutil.which("lmp")
    if not found:
        raise FileNotFoundError("no `lmp` found: install the `lammps` wheel (pip install 'lammps[mpi]')")
    return found


def mpiexec_executable() -> str:
    """``mpiexec`` of the mpich wheel next to this Python, else on PATH."""
    exe = Path(sys.executable).parent / "mpiexec"
    if exe.exists():
        return str(exe)
    found = shutil.which("mpiexec") or shutil.which("mpirun")
    if not found:
        raise FileNotFoundError("no mpiexec found: install the `mpich` wheel or an MPI")
    return found


def plugin_dir() -> str:
    """Folder holding ``hidemplugin.so`` (``HIDEM_PLUGIN_DIR`` overrides; the
    entry point that ``lmp`` uses answers the same)."""
    import pyhidem_lammps

    return pyhidem_lammps.plugin_dir()
