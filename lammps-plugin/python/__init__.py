"""Where the compiled pyhidem LAMMPS plugin (``hidemplugin.so``) lives.

The PyPI ``lammps`` wheel calls :func:`plugin_dir` through the ``lammps.plugins``
entry point and adds the directory to ``LAMMPS_PLUGIN_PATH``, so plain ``lmp``
loads ``bond_style hidem/beam`` and ``fix buoyancy`` with no ``plugin load`` line.
"""

import os

__all__ = ["plugin_dir", "plugin_path"]


def plugin_dir() -> str:
    """Directory holding ``hidemplugin.so``.

    ``HIDEM_PLUGIN_DIR`` overrides it (a development build of the plugin):
    LAMMPS keeps the first plugin of a name that it loads, so the override must
    come through here, ahead of the installed copy.
    """
    override = os.environ.get("HIDEM_PLUGIN_DIR")
    if override:
        return os.path.abspath(override)
    return os.path.dirname(os.path.abspath(__file__))


def plugin_path() -> str:
    """Full path of ``hidemplugin.so``."""
    return os.path.join(plugin_dir(), "hidemplugin.so")
