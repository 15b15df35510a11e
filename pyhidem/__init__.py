"""pyhidem: first-principles ice fracture in stock LAMMPS.

The LAMMPS side is a plugin (``bond_style hidem/beam``, ``fix buoyancy``) that the
PyPI ``lammps`` wheel loads by itself; this package builds scenes, runs ``lmp`` and
turns the output into an effective rheology.
"""

__version__ = "0.1.0"
