"""Where the compiled pyhidem LAMMPS plugin (``hidemplugin.so``) lives.

The PyPI ``lammps`` wheel calls :func:`plugin_dir` through the ``lammps.plugins``
entry point and adds the directory to ``LAMMPS_PLUGIN_PATH``, so plain ``lmp``
loads ``bond_style hidem/beam`` and ``fix buoyancy`` with no ``plugin load`` line.
"""
import os

__all__ = ["plugin_dir", "plugin_path"]


def plugin_dir() -> str:
    """Directory holding ``hidemplugin.so``."""
    return os.path.dirname(os.path.abspath(__file__))


def plugin_path() -> str:
    """Full path of ``hidemplugin.so``."""
    return os.path.join(plugin_dir(), "hidemplugin.so")
