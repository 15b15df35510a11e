"""pyhidem: first-principles ice fracture in stock LAMMPS.

The LAMMPS side is a plugin (``bond_style hidem/beam``, ``fix buoyancy``) that the
PyPI ``lammps`` wheel loads by itself; this package builds scenes, runs ``lmp`` and
turns the output into an effective rheology (SI units throughout).

>>> import pyhidem as ph
>>> scene = ph.preset("sea-ice", "tiny", porosity=0.1)      # doctest: +SKIP
>>> ph.write_scene(scene, "run1")                          # doctest: +SKIP
>>> ph.runner.run("run1", np=2)                            # doctest: +SKIP
>>> ph.run_probes("run1"); ph.analyze("run1")              # doctest: +SKIP

Modules: ``lattice`` (FCC ice bodies), ``datafile`` (LAMMPS data files),
``scene`` (parameters and presets), ``deck`` (deck templates of ``decks/``),
``timestep``, ``launch`` (launching ``lmp``), ``runner`` (a run folder, resumable; with
``progress`` and ``slurm``), ``rheology`` (probes, G, eta),
``dumps``, ``fragments``, ``figures`` (statistics and figures), ``theory``
(eqs. 1-3 and fits), ``validation`` (scenes with analytic answers).
"""

__version__ = "0.1.0"  # the one place it is written: pyproject.toml reads it (metadata.version)

_LAZY = {
    "Scene": "scene",
    "preset": "scene",
    "PRESETS": "scene",
    "write_scene": "deck",
    "estimate": "deck",
    "write_slurm": "slurm",
    # (pyhidem.figures is the module of the figures; a run folder's figures are
    # pyhidem.rheology.figures)
    "run_probes": "rheology",
    "analyze": "rheology",
    "Slab": "lattice",
    "RasterBody": "lattice",
    "LammpsError": "launch",
}

__all__ = sorted(_LAZY) + ["__version__"]


def __getattr__(name):
    if name in (
        "runner",
        "rheology",
        "theory",
        "fragments",
        "figures",
        "dumps",
        "lattice",
        "datafile",
        "scene",
        "deck",
        "timestep",
        "validation",
        "engine",
        "launch",
        "progress",
        "slurm",
        "folder",
        "probes",
        "runstats",
    ):
        import importlib

        return importlib.import_module(f".{name}", __name__)
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'pyhidem' has no attribute {name!r}")
