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

__all__ = ["beam_omega_max", "beam_critical_dt", "hertz_omega", "damping_factor", "pick_timestep", "choose_timestep"]


def beam_omega_max(
    E: float,
    nu: float,
    w: float,
    L: float,
    mass: float,
    radius: float,
    n_bonds: int = 12,
    torsion_J: float | None = None,
) -> float:
    """Upper bound (rad/s) of the highest vibration frequency of a particle
    (``mass`` kg, ``radius`` m) held by ``n_bonds`` beams of length ``L`` m,
    width ``w`` m, Young's modulus ``E`` Pa and Poisson ratio ``nu``."""
    if min(E, w, L, mass, radius) <= 0 or n_bonds < 1:
        raise ValueError("E, w, L, mass, radius must be > 0 and n_bonds >= 1")
    from .bpm import beam_section

    sec = beam_section(E, nu, w)
    A, I, G = sec["A"], sec["I"], sec["G"]
    J = sec["J"] if torsion_J is None else torsion_J
    inertia = 0.4 * mass * radius * radius
    ka, kt, kb = E * A / L, G * J / L, E * I / L
    k12, k6 = 12.0 * E * I / L**3, 6.0 * E * I / L**2
    cross = k6 / math.sqrt(mass * inertia)  # |K_ur| / sqrt(m I)
    # row sums (diagonal + the partner's entry), per beam
    row_axial = 2.0 * ka / mass
    row_trans = 2.0 * k12 / mass + 2.0 * cross
    row_bend = (4.0 * kb + 2.0 * kb) / inertia + 2.0 * cross
    row_twist = 2.0 * kt / inertia
    return math.sqrt(n_bonds * max(row_axial, row_trans, row_bend, row_twist))


def beam_critical_dt(*args, **kwargs) -> float:
    """``2/omega_max`` (s): the Verlet stability limit from :func:`beam_omega_max`."""
    return 2.0 / beam_omega_max(*args, **kwargs)


def hertz_omega(E: float, nu: float, radius: float, mass: float, overlap: float) -> float:
    """rad/s of two equal spheres in Hertz contact at ``overlap`` (m):
    F = 4/3 E* sqrt(R*) delta^1.5 with E* = E/(2(1-nu^2)), R* = R/2; k = dF/ddelta
    against the reduced mass m/2."""
    e_star = E / (2.0 * (1.0 - nu * nu))
    k = 2.0 * e_star * math.sqrt(0.5 * radius * overlap)
    return math.sqrt(2.0 * k / mass)


def damping_factor(zeta: float) -> float:
    """Verlet's stability limit of a damped oscillator relative to the undamped
    one: omega dt < 2 (sqrt(1 + zeta^2) - zeta)."""
    return math.sqrt(1.0 + zeta * zeta) - zeta


def pick_timestep(
    bounds: dict[str, float],
    safety: float,
    given: float | None = None,
    what: str = "stability bound 2/omega",
    note: str = "",
) -> tuple[float, str]:
    """pyhidem's one time-step policy: ``safety`` times the smallest of
    ``bounds`` (mode -> s), or the ``given`` step with how it compares.

    Every scene goes through it (:func:`choose_timestep` for ice scenes, the
    validation scenes, :func:`pyhidem.rubble.choose_rubble_timestep` with the
    Rayleigh time as its bound); ``what`` names the kind of bound in the
    reason, ``note`` is added to it. Returns ``(dt in s, reason)``.
    """
    if not bounds or not all(b > 0 and math.isfinite(b) for b in bounds.values()):
        raise ValueError(f"bounds must be positive finite times (s), got {bounds!r}")
    if not (math.isfinite(safety) and 0 < safety <= 1):
        raise ValueError(f"safety must be in (0, 1], got {safety!r}")
    stiffest = min(bounds, key=bounds.get)
    limit = bounds[stiffest]
    detail = ", ".join(f"{k} {v:.3g} s" for k, v in bounds.items())
    if given is not None:
        return given, (f"given; {given / limit:.2f} x the smallest {what} ({stiffest}; {detail}){note}")
    return safety * limit, f"{safety:g} x the smallest {what}, from the {stiffest} ({detail}){note}"


def choose_timestep(scene) -> tuple[float, dict, str]:
    """Time step (s) for a :class:`pyhidem.scene.Scene` by :func:`pick_timestep`:
    ``safety`` times the smallest Verlet bound 2/omega of the modes present --
    beams (Gershgorin bound for 12 beams, reduced for their damping), contacts
    (Hertz at an overlap of 5 % of d0), heave (buoyancy).

    The beams' damping is explicit: a particle held by n beams, each damped at
    the ratio ``beam_damping`` of its own mode, has its stiffest mode damped at
    about sqrt(n) times that ratio (the Gershgorin sums of the damping and of the
    stiffness), which lowers Verlet's limit by ``damping_factor``.

    Returns ``(dt, {mode: bound_s}, reason)``; a given ``scene.dt`` is kept, and
    the reason then says how it compares with the bound.
    """
    m = scene.particle_mass
    r = 0.5 * scene.d0
    zeta = math.sqrt(12.0) * scene.beam_damping
    beams = 2.0 / beam_omega_max(scene.E, scene.nu, scene.w, scene.d0, m, r, n_bonds=12)
    bounds = {
        "beams": beams * damping_factor(zeta),
        "contacts": 2.0 / hertz_omega(scene.contact_modulus, scene.contact_nu, r, m, 0.05 * scene.d0),
        "heave": 2.0 / math.sqrt(scene.rho_w * scene.g * math.pi * r * r / m),
    }
    damp = (
        f"; the beams' bound includes their damping (ratio {zeta:.2g} of the stiffest mode: "
        f"x{damping_factor(zeta):.3f})"
        if scene.beam_damping > 0
        else ""
    )
    dt, reason = pick_timestep(bounds, scene.safety, scene.dt, note=damp)
    return dt, bounds, reason
