"""Stable time steps for hidem/beam scenes.

Velocity Verlet is stable while ``dt < 2/omega_max``. For a particle with ``n``
beams, Gershgorin's theorem bounds ``omega_max**2`` by the largest row sum of the
mass-normalised stiffness of its beams (all beams taken aligned: a safe upper
bound, about 2-3x above the true value for an FCC lattice). Translational rows
see the axial (EA/L) and transverse (12EI/L^3) terms plus the transverse-rotation
coupling 6EI/L^2; rotational rows see the bending (4EI/L, 2EI/L), torsion (GJ/L)
and the same coupling. Inertia of a solid sphere, as ``fix nve/bpm/sphere`` uses.
"""
from __future__ import annotations

import math

__all__ = ["beam_omega_max", "beam_critical_dt"]


def beam_omega_max(E: float, nu: float, w: float, L: float, mass: float, radius: float,
                   n_bonds: int = 12, torsion_J: float | None = None) -> float:
    """Upper bound (rad/s) of the highest vibration frequency of a particle
    (``mass`` kg, ``radius`` m) held by ``n_bonds`` beams of length ``L`` m,
    width ``w`` m, Young's modulus ``E`` Pa and Poisson ratio ``nu``."""
    if min(E, w, L, mass, radius) <= 0 or n_bonds < 1:
        raise ValueError("E, w, L, mass, radius must be > 0 and n_bonds >= 1")
    A, I = w * w, w**4 / 12.0
    J = w**4 / 6.0 if torsion_J is None else torsion_J
    G = E / (2.0 * (1.0 + nu))
    inertia = 0.4 * mass * radius * radius
    ka, kt, kb = E * A / L, G * J / L, E * I / L
    k12, k6 = 12.0 * E * I / L**3, 6.0 * E * I / L**2
    cross = k6 / math.sqrt(mass * inertia)       # |K_ur| / sqrt(m I)
    # row sums (diagonal + the partner's entry), per beam
    row_axial = 2.0 * ka / mass
    row_trans = 2.0 * k12 / mass + 2.0 * cross
    row_bend = (4.0 * kb + 2.0 * kb) / inertia + 2.0 * cross
    row_twist = 2.0 * kt / inertia
    return math.sqrt(n_bonds * max(row_axial, row_trans, row_bend, row_twist))


def beam_critical_dt(*args, **kwargs) -> float:
    """``2/omega_max`` (s): the Verlet stability limit from :func:`beam_omega_max`."""
    return 2.0 / beam_omega_max(*args, **kwargs)
