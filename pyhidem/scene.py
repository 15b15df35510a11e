"""Scenes: an ice body and a loading protocol, with presets (SI units).

A :class:`Scene` holds every parameter of a compression run by name, so that
``pyhidem deck sea-ice --size tiny --set strain_rate=0.005`` can override any of
them. :func:`preset` gives the ``sea-ice`` and ``ice-shelf`` scenes in sizes
``tiny`` (a test, under a minute here), ``demo`` (under 10 minutes on 2 cores)
and ``paper`` (10 km x 10 km, for a cluster).

Example
-------
>>> from pyhidem.scene import preset
>>> s = preset("sea-ice", "tiny", strain_rate=0.01)
>>> s.thickness, s.d0
(10.0, 2.0)
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, fields

import numpy as np

from .lattice import MAX_PERTURBATION, ORIENTATIONS, particle_volume

__all__ = [
    "Scene",
    "preset",
    "PRESETS",
    "SIZES",
    "ParameterError",
    "DynamicLoadingWarning",
    "PEAK_AGAINST_BEAM_DAMPING",
    "D_PEAK_AGAINST_ORIENTATION",
    "COLLAPSE_AGAINST_POROSITY",
]


class ParameterError(ValueError):
    """A scene parameter is out of its allowed range; the message names it."""


class DynamicLoadingWarning(UserWarning):
    """The loading is fast against the elastic transit for brittle fracture."""


#: how fast a loading may be for its fracture to be rate-independent: the strain, in eps_c,
#: added while an elastic wave crosses a fracture's reach (Scene.strain_per_crossing) at
#: 2e-4 1/s in the demo scene (reach 50 m, 0.048 s), the fastest rate its fracture was
#: measured at against a slower one: against 5e-5 1/s (2 seeds, bench/fracture_rate_demo.md)
#: the first break came at the same strain, 1 % of the beams broke 2.3 % earlier and the peak
#: differed by -0.16 +- 0.10 MPa, inside the seeds' own spread; the study's rate (sea-ice-rate)
#: followed the same curve (peak 1.35 MPa against 1.25-1.33 at 2e-4). Before 2026-12-22
#: the demo at 2e-4 peaked 3.4x above the study's rate: two artefacts, both fixed, made
#: fracture look rate-dependent (the settling's ringing, and plates that sheared at a
#: constant rate, the longer the slower the loading)
QUASI_STATIC_STRAIN_PER_CROSSING = 0.048

#: parameters added after run folders were written, with their defaults: scene.json leaves
#: them out while they are at it, so that those folders keep their scene hash
ADDED_LATER = {"lattice_orientation": "cube", "tension": "signed"}

#: the peak stress against the beams' damping ratio (``beam_damping``): sea-ice demo scene,
#: seed 1, 2e-4 1/s, peak sigma_y (Pa) at each ratio (bench/fracture_damping_demo.md; 0.01
#: and 0.03, HiDEM's 1e4 scale^3 N s/m at this scale, from bench/fracture_damping_low_demo.md).
#: The first break and the diffuse damage (d 0.57-0.60 at the peak) did not move; the collapse
#: from there to rubble came later the more the beams were damped, and pulverised the slab at
#: every ratio. Realisations of one scene scatter by about 0.15 MPa. The beams' damping has no
#: measured value for ice, so a peak stress is this model's at its damping, not the ice's.
PEAK_AGAINST_BEAM_DAMPING = {0.01: 7.506e5, 0.03: 9.307e5, 0.1: 1.303e6, 0.3: 2.981e6, 1.0: 4.102e6}

#: the collapse against ``porosity`` (the beams removed at random, the lattice's flaws):
#: sea-ice demo scene, 2e-4 1/s, seeds 1 and 2 (bench/fracture_porosity_demo.md and
#: fracture_porosity_low_demo.md): porosity -> (seeds that collapsed, of 2; the peak
#: sigma_y (Pa) of those that did, or the largest sigma_y of those that had not when the
#: loading stopped). Up to 0.1 every slab that collapsed pulverised (d at the end
#: 0.0003-0.022); none that did not had lost more than the x-z family of beams (d 0.63-0.68
#: held). With 0.2 and 0.3 (bench/fracture_porosity_high_demo.md) both seeds collapsed sooner
#: and kept more: crushed but for a few floes (0.2), fragments (0.3).
COLLAPSE_AGAINST_POROSITY = {
    0.0: (0, 3.73e6),
    0.02: (0, 5.40e6),
    0.05: (1, 2.92e6),
    0.1: (2, 1.265e6),
    0.2: (2, 5.03e5),
    0.3: (2, 2.43e5),
}

#: the peak stress against the fracture criterion's tension term (``tension``): sea-ice demo
#: scene, 2e-4 1/s, mean of seeds 1 and 2 (bench/fracture_tension_demo.md): signed (the
#: default, HiDEM's) 1.265 MPa at eps_y 3.2e-3 and pulverised; clipped at zero (``positive``)
#: 0.355 MPa at 8.4e-4, leaving fragments (d 0.29-0.33; bench/FINDINGS.md, "The collapse's energy")
PEAK_AGAINST_TENSION = {"signed": 1.265e6, "positive": 3.546e5}

#: the diffuse damage at the peak stress against the lattice's orientation, relative to the
#: intact beams: sea-ice demo scene, 2e-4 1/s, mean of seeds 1 and 2 (+- 0.005;
#: bench/fracture_orientation_demo.md). In the cube orientation every beam with no y
#: component (the x-z family across the load, 32 % of the intact beams) broke before the
#: peak in both seeds, against 3-4 % of the other two families: the diffuse damage is that
#: family, d = 2/3 less the few others. Turned 45 degrees (``diagonal``) the beams along x
#: broke (79-81 %), 11-13 % of the diagonals and 2 % of those along y. A d_frac near the
#: paper's 0.74 is the lattice's geometry under a load along y, not a property of the ice.
D_PEAK_AGAINST_ORIENTATION = {"cube": 0.656, "diagonal": 0.770}


#: settling under an ``edges`` pressure (Scene.settle_seconds): the pressure rises smoothly
#: over this many elastic crossings of the x width, and the settling lasts at least
#: SETTLE_X_CROSSINGS of them. Applied as a step at t = 0 (before 2026-12-22) it rang the
#: demo slab's in-plane modes (270-360 J of kinetic energy beside its centre of mass's,
#: 10-20 J without the pressure, decaying by e in ~1.2 s), the settling (20 crossings of
#: the thickness, 0.19 s) ended long before they had, and the first beams broke on that
#: ringing: at eps_y 1.6e-4 on average over 6 seeds against 4.5e-4 now (the same at 0.7,
#: 0.35 and 0.175 of the beams' bound), and at a time that moved 4.7 % between 0.7 and 0.1
#: of it in the tiny scene (now 0.07 %; bench/bench_fracture_dt.py, bench/RESULTS.md)
PRESSURE_RAMP_X_CROSSINGS = 20.0
SETTLE_X_CROSSINGS = 30.0


class Settable:
    """``replace`` and ``with_settings`` for a dataclass of parameters whose
    ``__post_init__`` validates them; ``_kind`` names it in errors."""

    _kind = "scene"

    def replace(self, **changes):
        """A copy with ``changes`` applied (names checked)."""
        names = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ParameterError(f"unknown {self._kind} parameter(s) {unknown}; known: {sorted(names)}")
        return dataclasses.replace(self, **changes)

    def with_settings(self, settings: list[str]):
        """Apply ``name=value`` strings (from ``--set``), parsed by field type."""
        changes = {}
        types = {f.name: str(f.type) for f in fields(self)}
        for item in settings:
            if "=" not in item:
                raise ParameterError(f"--set expects name=value, got {item!r}")
            name, value = (s.strip() for s in item.split("=", 1))
            if name not in types:
                raise ParameterError(f"unknown {self._kind} parameter {name!r}; known: {sorted(types)}")
            changes[name] = _parse(name, value, types[name])
        return self.replace(**changes)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass
class Scene(Settable):
    """Every parameter of a compression run (SI units).

    Geometry
        ``lx``, ``ly`` (m): footprint of the slab (y is the loading axis);
        ``thickness`` (m); ``thickness_max`` (m, None = a uniform slab): the
        thickness then grows linearly along x from ``thickness`` to
        ``thickness_max``, built from elevation rasters (an ice shelf floating
        in equilibrium); ``d0`` (m): particle diameter and beam length;
        ``perturbation``: random displacement of the lattice sites, a fraction
        of d0 (< 0.1036); ``porosity``: fraction of beams broken from the start;
        ``seed``; ``lattice_orientation`` (slabs): ``cube`` (the FCC cube axes
        along x, y, z: a third of the beams have no y component, and under y
        compression the lattice's own Poisson expansion breaks them all first)
        or ``diagonal`` (turned 45 degrees about z: neighbours along x and y,
        and 8 of 12 beams at 45 degrees to both).
    Beams (``bond_style hidem/beam``)
        ``E`` (Pa), ``nu``, ``width_ratio`` (beam side w = width_ratio d0),
        ``eps_c``, ``alpha`` (m), ``beam_damping``: damping ratio of a beam's
        own modes (dimensionless); ``tension``: the fracture criterion's
        tension term, ``signed`` (HiDEM's: the elongation, so compression
        holds rotation back) or ``positive`` (the elongation clipped at zero:
        a compressed beam breaks at the same rotation as an unloaded one);
        ``strength_weibull``: Weibull modulus m of
        the beams' critical strain (None = every beam at eps_c): the beams are
        split into ``strength_types`` bond types whose eps_c are the Weibull
        quantiles at (k + 1/2)/n, scaled so that their mean is ``eps_c``, each
        beam drawn into one at random (seeded).
    Ice and water
        ``rho_i``, ``rho_w`` (kg/m^3), ``g`` (m/s^2), ``water_drag`` (linear
        drag, Pa s/m per unit cross-section; ``fix buoyancy linear``).
    Contacts (``pair_style granular``, Hertz + Mindlin)
        ``contact_E`` (Pa, default E), ``contact_nu``, ``friction``,
        ``restitution``.
    Loading (SPEC.md section 4)
        ``strain_rate`` (1/s): rate at which the y boundary's rest position
        moves in; ``strain_max``: the loading stops there; ``boundary_stiffness``
        S (Pa); ``confining_pressure`` (Pa) in x (None = the floating rubble's
        own spreading pressure, see :attr:`pressure`), applied as ``confinement``
        says: ``edges`` (default) on the x-edge particles (the outer columns)
        from the start of the settling, so that sigma_x is the pressure from
        the start of the loading (a biaxial test), ``held`` (no pressure: the x-edge columns held
        at their x from the start of the loading, plane strain in x, sigma_x
        their reaction; floating rubble can neither spread under its own
        :attr:`spreading_pressure` nor be squeezed by a pressure above it),
        or ``outside`` (the study's literal rule, for
        ``paper`` scenes): on every particle that has moved a quarter of a
        lattice spacing past the footprint, which confines only once the ice
        has spread by that much; ``confinement_stop`` (``edges`` only; None =
        none): the x strain by which the edge columns may close before stops
        hold them, so that ice carrying less than the pressure (rubble) is held
        at the stops, sigma_x its reaction, instead of being squeezed by the
        pressure without end; ``confinement_spread_stop`` (``edges`` only;
        None = none, the default but in the ice shelf's demo preset): the x
        strain by which the edge columns may move out before outer stops hold
        them, for rubble whose spreading pressure exceeds the confinement (the
        shelf's: 47 kPa against 10.6), which otherwise spreads without end;
        ``settle_time`` (s) before the load, with fracture off (None =
        :meth:`settle_seconds`: long enough for the edge pressure to rise
        smoothly and the ice to stop ringing from it).
    Time and output
        ``dt`` (s, None = chosen from the stiffest mode), ``safety`` (fraction of
        the stability bound), ``thermo_every``, ``restart_every``, ``dump_every``
        (None = no per-atom dumps), ``checkpoints``: damage levels, as fractions
        of the starting damage (1 - porosity), at which the slow run writes
        restart files for the probes; ``checkpoint_every``: steps between
        checks of the damage against the next level (None = 25, or thermo_every
        if smaller), short enough to catch levels inside an avalanche.
    Probes (from each checkpoint, ``pyhidem probe``; :mod:`pyhidem.probes`)
        G_affine: the whole ice compressed along y by +-``probe_instant_strain``
        in one affine step, which the contacts' friction springs take up too
        (the Voigt upper bound of the stiffness). G: the
        boundary unloads by at most ``probe_fast_strain`` and at most
        ``probe_G_fraction`` of the elastic range (sigma_y - sigma_x)/G_affine
        over ``probe_G_transits`` elastic transit times; G = slope of
        (sigma_y - sigma_x) against (eps_y - eps_x) from
        ``probe_G_skip_transits`` transits on. eta (``probe_eta_kind =
        "rate"``, the study's slow loading): the boundary goes on loading at
        ``probe_eta_rate`` (None = ``strain_rate``) and at
        ``probe_eta_rate_factor`` times it, each until the boundary has added
        ``probe_eta_strain`` (at least ``probe_eta_min_transits`` elastic
        transits); eta = stress / the ice's strain rate where the stress is
        steady, a lower bound where it rises elastically. Where that window
        shows neither, each goes on to a strain of ``probe_eta_flow_strain``
        while d holds (rubble reaches its flow stress only after ~1e-3 of
        strain: in the demo's rubble with x held, sigma_y - sigma_x rose from
        < 0 to its flow value over 2 s at 2e-4 1/s), and that longer window
        is measured. The first (``eta``) then unloads by
        ``probe_G_tail_fraction`` x (sigma_y - sigma_x)/G_affine (at most
        ``probe_fast_strain``) over ``probe_G_transits`` transits at
        sqrt(G_affine/rho_i): G of the flowing state, taken where the G probe
        from the checkpoint is unresolved. Where the stress fell by less than
        a tenth (rubble: G_affine overestimates its stiffness many times; in
        the demo's rubble an unloading by 6.8e-4 changed the stress by 20 Pa
        of 2.8 kPa), a second unloading 3 x as large, at most
        ``probe_G_tail_max_strain``; an unloading whose stress change stays
        within twice the stress's fluctuations bounds G from above. Ice is
        not unloaded that far (under the signed criterion, less compression
        breaks beams: 1e-3 broke 1 % of the ice shelf's). ``"creep"``: the
        checkpoint's stress held instead for the slow probe's window (stopping
        once eps_y has grown by ``probe_eta_max_strain``). A probe in which d falls by more than
        ``probe_d_tolerance`` (relative; 0.5 % for G) is unresolved. ``probe_x``:
        the x boundary during a probe, ``"held"`` (default: the x-edge columns
        stay where the checkpoint left them and sigma_x is their reaction) or
        ``"pressure"`` (the run's confinement goes on). Held, because floating
        rubble under a held pressure is at rest only at its own spreading
        pressure (about rho_i g h (1 - rho_i/rho_w) / 2, 4.7 kPa for 10 m ice):
        in the demo it spread in x at 25-180 x the imposed rate under 1.06 kPa
        and thickened (x shortened 23 % in 10 s) under 4.7 kPa, so a pressure
        probe of rubble measures that drift, not the load. For an elastic or
        viscous body of cubic or isotropic symmetry, held or free x give the
        same (sigma_y - sigma_x)/(eps_y - eps_x) (tests/test_probes.py). The
        edges are first brought to rest (x velocity decaying over tau =
        ``probe_x_hold_transits`` elastic transits, for 4 tau, the y boundary
        at rest), then held exactly: an instant stop of spreading rubble broke
        beams in it.
    Optional parts (a scene pays only for what it uses; the defaults keep all of
    them but the energy tally, as before these switches existed)
        ``contacts``: Hertz-Mindlin contacts (``pair_style granular``; off: no
        pair style, fine while no particles touch, e.g. intact ice);
        ``floating``: gravity and ``fix buoyancy`` (off: no vertical load);
        ``break_log``: the beams' break log files; ``energy_tally``: the
        buoyancy energy in the potential energy and ``energy.txt`` (pe, ke
        every thermo step). ``beam_damping = 0`` leaves the ``damp`` keyword
        out, ``dump_every = None`` the dumps.
    """

    preset: str = "sea-ice"
    size: str = "tiny"
    # geometry
    lx: float = 24.0
    ly: float = 24.0
    thickness: float = 10.0
    thickness_max: float | None = None
    d0: float = 2.0
    perturbation: float = 0.02
    porosity: float = 0.0
    seed: int = 1
    lattice_orientation: str = "cube"
    # beams
    E: float = 1.0e9
    nu: float = 0.0
    width_ratio: float = 0.6
    eps_c: float = 2.0e-4
    alpha: float = 0.35
    beam_damping: float = 0.1
    tension: str = "signed"
    strength_weibull: float | None = None
    strength_types: int = 16
    # ice and water
    rho_i: float = 917.0
    rho_w: float = 1025.0
    g: float = 9.81
    water_drag: float = 10.0
    # contacts
    contact_E: float | None = None
    contact_nu: float = 0.3
    friction: float = 0.4
    restitution: float = 0.5
    # loading
    strain_rate: float = 0.01
    strain_max: float = 0.03
    boundary_stiffness: float = 1.0e10
    confining_pressure: float | None = None
    confinement: str = "edges"
    confinement_stop: float | None = 1e-3
    confinement_spread_stop: float | None = None
    settle_time: float | None = None
    # time and output
    dt: float | None = None
    safety: float = 0.7
    thermo_every: int | None = None
    restart_every: int | None = None
    dump_every: int | None = None
    checkpoints: tuple = (0.99, 0.97, 0.95, 0.9, 0.85, 0.8, 0.75, 0.7, 0.6, 0.5)
    checkpoint_every: int | None = None
    checkpoint_strain_every: float | None = None
    # probes from each checkpoint (pyhidem/probes.py)
    probe_fast_strain: float = 1.0e-4
    probe_G_fraction: float = 0.3
    probe_G_transits: float = 10.0
    probe_G_skip_transits: float = 2.0
    probe_instant_strain: float = 1.0e-5
    probe_eta_kind: str = "rate"
    probe_eta_rate: float | None = None
    probe_eta_rate_factor: float = 4.0
    probe_eta_strain: float = 1.0e-4
    probe_eta_flow_strain: float = 1.0e-3
    probe_G_tail_fraction: float = 1.0
    probe_G_tail_max_strain: float = 1.0e-3
    probe_eta_min_transits: float = 5.0
    probe_eta_max_strain: float = 0.01
    probe_d_tolerance: float = 0.01
    probe_x: str = "held"
    probe_x_hold_transits: float = 2.0
    # optional parts of the decks
    contacts: bool = True
    floating: bool = True
    break_log: bool = True
    energy_tally: bool = False

    def __post_init__(self):
        self.checkpoints = tuple(float(c) for c in self.checkpoints)
        self.validate()

    # -- derived quantities ------------------------------------------------
    @property
    def w(self) -> float:
        """Beam width, m."""
        return self.width_ratio * self.d0

    @property
    def particle_mass(self) -> float:
        """kg: rho_i times the volume an FCC particle stands for."""
        return self.rho_i * particle_volume(self.d0)

    @property
    def sphere_diameter(self) -> float:
        """m: the particles' diameter in LAMMPS (d0 less twice the lattice
        perturbation, so that perturbed neighbours do not overlap; also the
        contacts' cutoff and what ``fix buoyancy`` floats)."""
        return self.d0 * (1 - 2 * self.perturbation)

    @property
    def wave_speed(self) -> float:
        """sqrt(E/rho_i), m/s."""
        return math.sqrt(self.E / self.rho_i)

    @property
    def contact_modulus(self) -> float:
        return self.E if self.contact_E is None else self.contact_E

    @property
    def ridging_stress(self) -> float:
        """(rho_w - rho_i) g h, Pa: the scale of the stress a floating rubble
        layer of the ice's thickness carries before it thickens (ridges);
        10.6 kPa for 10 m of sea ice."""
        return (self.rho_w - self.rho_i) * self.g * self.thickness

    @property
    def spreading_pressure(self) -> float:
        """rho_i g h (1 - rho_i/rho_w) / 2, Pa: the depth-averaged lateral
        pressure a floating layer of loose rubble of the ice's thickness exerts
        (its freeboard's and draft's hydrostatic excess); below it the rubble
        spreads sideways, above it the rubble thickens. 4.7 kPa for 10 m of
        sea ice."""
        return 0.5 * self.rho_i * self.g * self.thickness * (1.0 - self.rho_i / self.rho_w)

    @property
    def pressure(self) -> float:
        """The confining pressure in x, Pa: ``confining_pressure``, or by
        default :attr:`spreading_pressure` (4.74 kPa for 10 m sea ice); 0
        with ``held`` confinement.

        Why the spreading pressure: fragmented floating ice is a cohesionless
        granular layer that pushes sideways with about that pressure, and
        without stops a constant pressure on its edges held the rubble at no
        value tried (the demo scene, sea ice 50 m, measured): under 1.06 kPa
        the rubble spread sideways by 24-53 % at its checkpoints; under
        4.74 kPa without the ``edges`` stops (``confinement_stop``) its edges
        were squeezed through it (eps_x +1.0 at 40 s, the kinetic energy
        rising as t^2) while it carried sigma_y 3-4 kPa. With the stops,
        under 4.74 kPa: applied at the start of the loading, the rubble
        spread to eps_x -0.037 after the avalanche and came back to -0.005,
        flowing (eta resolved at 2 rubble levels, G there only bounded);
        settled under it (``make demo`` of 2026-12-21), it spread to -0.013
        and was then held at the stops (eta resolved at 2 rubble levels, G at
        2). Under 10.6 kPa (the ridging scale) it was pressed onto the stops
        and jammed there (G resolved at 3 rubble levels, eta only lower
        bounds: the stress rose elastically). The intact ice carries MPa, so
        the pressure is < 1 % of its peak stress either way."""
        if self.confinement == "held":
            return 0.0
        if self.confining_pressure is not None:
            return float(self.confining_pressure)
        return self.spreading_pressure

    def beam_damping_coefficients(self) -> tuple[float, float, float, float]:
        """(gamma_n, gamma_s, gamma_r, gamma_t) of ``bond_coeff ... damp``: the
        damping ratio ``beam_damping`` of each mode of one beam between two
        particles (reduced mass m/2, reduced inertia I/2)."""
        m = self.particle_mass
        inertia = 0.4 * m * (0.5 * self.d0) ** 2
        from .bpm import beam_section

        L, E = self.d0, self.E
        sec = beam_section(E, self.nu, self.w)
        ka = E * sec["A"] / L
        ks = 12 * E * sec["I"] / L**3
        kr = 4 * E * sec["I"] / L
        kt = sec["G"] * sec["J"] / L
        z = self.beam_damping
        return (
            2 * z * math.sqrt(ka * m / 2),
            2 * z * math.sqrt(ks * m / 2),
            2 * z * math.sqrt(kr * inertia / 2),
            2 * z * math.sqrt(kt * inertia / 2),
        )

    def settle_seconds(self) -> float:
        """Settling time, s: the given one, else 20 crossings of the thickness by
        an elastic wave (the slab starts at its floating draft; settling lets
        gravity and buoyancy load the beams), and with an ``edges`` pressure at
        least :data:`SETTLE_X_CROSSINGS` crossings of the x width, over whose
        first :data:`PRESSURE_RAMP_X_CROSSINGS` the pressure rises smoothly
        (:meth:`pressure_ramp_seconds`)."""
        if self.settle_time is not None:
            return self.settle_time
        t = 20.0 * self.thickness / self.wave_speed
        if self.confinement == "edges" and self.pressure > 0:
            t = max(t, SETTLE_X_CROSSINGS * self.lx / self.wave_speed)
        return t

    def pressure_ramp_seconds(self) -> float:
        """s over which an ``edges`` pressure rises from 0 while the ice settles
        (``(1 - cos(pi t / T)) / 2``): :data:`PRESSURE_RAMP_X_CROSSINGS` crossings
        of the x width, at most 2/3 of the settling (0 without settling: the
        pressure is then a step at the start of the loading)."""
        return min(PRESSURE_RAMP_X_CROSSINGS * self.lx / self.wave_speed, 2.0 / 3.0 * self.settle_seconds())

    def strength_levels(self) -> list[float]:
        """eps_c of each bond type (1 type without ``strength_weibull``)."""
        if self.strength_weibull is None:
            return [self.eps_c]
        n = self.strength_types
        u = (np.arange(n) + 0.5) / n
        q = (-np.log1p(-u)) ** (1.0 / self.strength_weibull)  # Weibull quantiles, unit scale
        return [float(v) for v in self.eps_c * q / q.mean()]

    # -- validation -----------------------------------------------------------
    def validate(self) -> None:
        """Check every parameter; a bad one is a :class:`ParameterError` naming
        it, its unit and the range it must be in. A loading fast enough to make
        fracture dynamic is a :class:`DynamicLoadingWarning`."""
        self._validate_geometry()
        self._validate_material()
        self._validate_physics()
        self._validate_run()
        self._validate_probes()
        self._validate_output()

    def _positive(self, name: str) -> None:
        v = getattr(self, name)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be a finite number > 0, got {v!r}")

    def _validate_geometry(self) -> None:
        """Sizes, densities, rates and the lattice fitting in the ice."""
        for name in (
            "lx",
            "ly",
            "thickness",
            "d0",
            "E",
            "width_ratio",
            "eps_c",
            "rho_i",
            "rho_w",
            "g",
            "strain_rate",
            "strain_max",
            "boundary_stiffness",
            "safety",
        ):
            self._positive(name)
        if self.thickness_max is not None and not self.thickness_max >= self.thickness:
            raise ParameterError(
                f"thickness_max must be >= thickness = {self.thickness} m or None, got {self.thickness_max}"
            )
        if self.d0 > self.thickness:
            raise ParameterError(
                f"d0 = {self.d0} m must not exceed thickness = {self.thickness} m "
                "(at least one particle layer through the ice)"
            )
        for name in ("lx", "ly"):
            if getattr(self, name) < 4 * self.d0:
                raise ParameterError(f"{name} = {getattr(self, name)} m must be >= 4 d0 = {4 * self.d0} m")

    def _validate_material(self) -> None:
        """Elasticity, lattice disorder, strength classes, the fracture criterion."""
        if not -1.0 < self.nu < 0.5:
            raise ParameterError(f"nu must be in (-1, 0.5), got {self.nu}")
        if not 0.0 <= self.perturbation < MAX_PERTURBATION:
            raise ParameterError(
                f"perturbation must be in [0, {MAX_PERTURBATION:.4f}) (fraction of d0), got {self.perturbation}"
            )
        if not 0.0 <= self.porosity < 1.0:
            raise ParameterError(f"porosity must be in [0, 1), got {self.porosity}")
        if self.lattice_orientation not in ORIENTATIONS:
            raise ParameterError(
                f"lattice_orientation must be one of {list(ORIENTATIONS)}, got {self.lattice_orientation!r}"
            )
        if self.lattice_orientation != "cube" and self.thickness_max is not None:
            raise ParameterError(
                f"lattice_orientation = {self.lattice_orientation!r} is for slabs: an ice shelf "
                "(thickness_max set) is laid with the cube axes along x, y, z"
            )
        if self.strength_weibull is not None and not (
            math.isfinite(self.strength_weibull) and self.strength_weibull > 0
        ):
            raise ParameterError(
                f"strength_weibull must be a Weibull modulus > 0 or None, got {self.strength_weibull!r}"
            )
        if (
            isinstance(self.strength_types, bool)
            or not isinstance(self.strength_types, int)
            or not 1 <= self.strength_types <= 1000
        ):
            raise ParameterError(f"strength_types must be an integer in [1, 1000], got {self.strength_types!r}")
        if self.strength_weibull is not None:
            weakest = min(self.strength_levels()) / self.eps_c
            if weakest < MIN_STRENGTH_RATIO:
                raise ParameterError(
                    f"strength_weibull = {self.strength_weibull:g} with strength_types = {self.strength_types} "
                    f"gives a weakest class with eps_c = {weakest:.2e} x the mean (below "
                    f"{MIN_STRENGTH_RATIO:g}): those beams break at the first vibration, they are porosity, "
                    "not strength; use a larger modulus, fewer types, or porosity"
                )
        if self.tension not in TENSIONS:
            raise ParameterError(f"tension must be one of {list(TENSIONS)}, got {self.tension!r}")
        if self.alpha < 0:
            raise ParameterError(f"alpha must be >= 0 (m), got {self.alpha}")

    def _validate_physics(self) -> None:
        """Floating, confinement, damping, contacts."""
        if self.rho_i >= self.rho_w:
            raise ParameterError(f"rho_i = {self.rho_i} must be < rho_w = {self.rho_w} kg/m^3 for floating ice")
        if self.confinement not in CONFINEMENTS:
            raise ParameterError(f"confinement must be one of {list(CONFINEMENTS)}, got {self.confinement!r}")
        for name in ("confinement_stop", "confinement_spread_stop"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and 0 < v < 0.1):
                raise ParameterError(f"{name} must be None or an x strain in (0, 0.1), got {v!r}")
        if self.confinement_spread_stop is not None and self.confinement != "edges":
            raise ParameterError(
                f"confinement_spread_stop acts on the edge columns of confinement = 'edges', "
                f"not {self.confinement!r}: leave it None"
            )
        if self.confinement == "held" and self.confining_pressure is not None:
            raise ParameterError(
                "confining_pressure has no effect with confinement = 'held' (the x edges are held, "
                f"sigma_x is their reaction), got {self.confining_pressure!r}: leave it None"
            )
        if self.confining_pressure is not None and not (
            math.isfinite(self.confining_pressure) and self.confining_pressure >= 0
        ):
            raise ParameterError(f"confining_pressure must be >= 0 (Pa) or None, got {self.confining_pressure!r}")
        for name in ("beam_damping", "water_drag", "friction"):
            if getattr(self, name) < 0:
                raise ParameterError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not 0.0 < self.restitution <= 1.0:
            raise ParameterError(f"restitution must be in (0, 1], got {self.restitution}")
        if self.contact_E is not None and not self.contact_E > 0:
            raise ParameterError(f"contact_E must be > 0 (Pa) or None, got {self.contact_E}")
        if not -1.0 < self.contact_nu < 0.5:
            raise ParameterError(f"contact_nu must be in (-1, 0.5), got {self.contact_nu}")

    def _validate_run(self) -> None:
        """Time step, settling, strain and how fast the loading is."""
        if self.safety > 1.0:
            raise ParameterError(f"safety must be in (0, 1], got {self.safety}")
        if self.dt is not None and not self.dt > 0:
            raise ParameterError(f"dt must be > 0 (s) or None, got {self.dt}")
        if self.settle_time is not None and self.settle_time < 0:
            raise ParameterError(f"settle_time must be >= 0 (s) or None, got {self.settle_time}")
        if self.strain_max >= 0.5:
            raise ParameterError(f"strain_max must be < 0.5, got {self.strain_max}")
        # quasi-static: the loading must be slow against the elastic wave transit
        transit = max(self.lx, self.ly) / self.wave_speed
        if self.strain_rate * transit > 1e-3:
            raise ParameterError(
                f"strain_rate = {self.strain_rate} 1/s is not quasi-static for this scene: the "
                f"strain added while an elastic wave crosses it ({transit:.3g} s) must be < 1e-3; "
                f"use strain_rate <= {1e-3 / transit:.3g} 1/s"
            )
        excess = self.rate_excess()
        if excess is not None:
            warnings.warn(
                f"strain_rate = {self.strain_rate:g} 1/s is faster than fracture was measured to be "
                f"rate-independent: {excess['text']}, so its peak stress, the damage after the avalanche "
                f"and the rubble's eta and G are not rate-converged; strain_rate <= {excess['rate_bound']:.3g} 1/s "
                "is within it",
                DynamicLoadingWarning,
                stacklevel=4,
            )

    def strain_per_crossing(self) -> tuple[float, float, float]:
        """(reach in m, its elastic transit in s, strain added in that transit in
        units of eps_c): a fracture's reach is the scene, at most 5 thicknesses."""
        reach = min(max(self.lx, self.ly), 5.0 * self.thickness)
        t_reach = reach / self.wave_speed
        return reach, t_reach, self.strain_rate * t_reach / self.eps_c

    def rate_excess(self) -> dict | None:
        """How far the loading is faster than fracture was measured to be
        rate-independent, or None: the strain added, in eps_c, while an elastic
        wave crosses a fracture's reach against
        :data:`QUASI_STATIC_STRAIN_PER_CROSSING`. A dict with ``strain_eps_c``,
        ``bound_eps_c``, ``factor``, ``rate_bound`` (1/s) and ``text``."""
        reach, t_reach, per_crossing = self.strain_per_crossing()
        if per_crossing <= QUASI_STATIC_STRAIN_PER_CROSSING * 1.01:  # the bound is rounded to 2 digits
            return None
        return dict(
            strain_eps_c=per_crossing,
            bound_eps_c=QUASI_STATIC_STRAIN_PER_CROSSING,
            factor=per_crossing / QUASI_STATIC_STRAIN_PER_CROSSING,
            rate_bound=QUASI_STATIC_STRAIN_PER_CROSSING * self.eps_c / t_reach,
            text=(
                f"it adds {per_crossing:.2g} eps_c of strain while an elastic wave crosses {reach:.3g} m "
                f"({t_reach:.3g} s), more than the {QUASI_STATIC_STRAIN_PER_CROSSING:g} eps_c of the fastest rate "
                "at which the demo scene's fracture was measured the same as at a 4x slower one"
            ),
        )

    def peak_caveat(self) -> str:
        """What a peak stress of this scene is: the collapse's, set by the beams'
        damping (:data:`PEAK_AGAINST_BEAM_DAMPING`), the porosity's flaws
        (:data:`COLLAPSE_AGAINST_POROSITY`) and the criterion's tension term
        (:data:`PEAK_AGAINST_TENSION`), a sentence to print with it."""
        measured = ", ".join(f"{v / 1e6:.2f}" for v in PEAK_AGAINST_BEAM_DAMPING.values())
        ratios = ", ".join(f"{z:g}" for z in PEAK_AGAINST_BEAM_DAMPING)
        p = COLLAPSE_AGAINST_POROSITY
        t = PEAK_AGAINST_TENSION
        return (
            f"a result at beam_damping = {self.beam_damping:g}, porosity = {self.porosity:g} and tension = "
            f"{self.tension} only: the collapse that ends the peak comes later the more the beams are damped "
            f"(the demo scene peaked at {measured} MPa at beam_damping {ratios}) and the fewer flaws the porosity "
            f"leaves (2 of 2 seeds collapsed at {p[0.1][1] / 1e6:.3f} MPa on average with porosity 0.1, "
            f"{p[0.05][0]} of 2 with 0.05, none with 0.02 by {p[0.02][1] / 1e6:.1f} MPa or with 0 by "
            f"{p[0.0][1] / 1e6:.1f} MPa, and 2 of 2 at {p[0.2][1] / 1e6:.2f} and {p[0.3][1] / 1e6:.2f} MPa with 0.2 "
            "and 0.3, leaving floes), and far sooner with the criterion's tension term clipped at zero "
            f"({t['positive'] / 1e6:.3f} MPa against {t['signed'] / 1e6:.3f} signed); neither the beams' damping "
            "nor the flaws have a measured value for ice"
        )

    def d_frac_caveat(self) -> str:
        """What a d_frac of this scene is: its lattice's geometry
        (:data:`D_PEAK_AGAINST_ORIENTATION`), a sentence to print with it."""
        measured = ", ".join(f"{v:.3g} ({k})" for k, v in D_PEAK_AGAINST_ORIENTATION.items())
        return (
            f"set by the lattice's geometry (lattice_orientation = {self.lattice_orientation} here): the "
            f"demo scene's diffuse damage at the peak stress was {measured} of the intact beams, in the "
            "cube orientation the whole family of beams with no y component, broken to the last one, and "
            "3-4 % of the others"
        )

    def anisotropy_caveat(self) -> str:
        """What an intact modulus of this scene is: the cubic lattice's along y
        in its orientation (:mod:`pyhidem.elastic`), a sentence to print with it."""
        from .elastic import scene_constants, uniaxial, zener_ratio

        C = {o: scene_constants(self.replace(lattice_orientation=o)) for o in ORIENTATIONS}
        other = "diagonal" if self.lattice_orientation == "cube" else "cube"
        here, there = uniaxial(C[self.lattice_orientation]), uniaxial(C[other])
        return (
            f"the FCC beam lattice is cubic, not isotropic (Zener ratio "
            f"{zener_ratio(C['cube']):.2f}): its Young's modulus "
            f"along y and lateral ratio are {here[0]:.3g} Pa and {here[1][0]:.3f} in this scene's "
            f"lattice_orientation ({self.lattice_orientation}), {there[0]:.3g} Pa and {there[1][0]:.3f} in the "
            f"{other} one (the infinite intact lattice), so a modulus measured here is this orientation's"
        )

    def _validate_probes(self) -> None:
        """Checkpoints and probe settings."""
        for c in self.checkpoints:
            if not 0.0 < c < 1.0:
                raise ParameterError(f"checkpoints must be damage levels in (0, 1), got {c}")
        for name in (
            "probe_fast_strain",
            "probe_G_fraction",
            "probe_G_transits",
            "probe_instant_strain",
            "probe_eta_rate_factor",
            "probe_eta_strain",
            "probe_eta_min_transits",
            "probe_eta_max_strain",
            "probe_d_tolerance",
            "probe_eta_flow_strain",
            "probe_G_tail_fraction",
            "probe_G_tail_max_strain",
            "probe_x_hold_transits",
        ):
            self._positive(name)
        if not self.probe_G_skip_transits < self.probe_G_transits:
            raise ParameterError(
                f"probe_G_skip_transits = {self.probe_G_skip_transits} must be < "
                f"probe_G_transits = {self.probe_G_transits} (the fit needs part of the ramp)"
            )
        if self.probe_x not in PROBE_X:
            raise ParameterError(f"probe_x must be one of {list(PROBE_X)}, got {self.probe_x!r}")
        if self.probe_eta_kind not in ("rate", "creep"):
            raise ParameterError(f"probe_eta_kind must be 'rate' or 'creep', got {self.probe_eta_kind!r}")
        if self.probe_eta_rate is not None and not self.probe_eta_rate > 0:
            raise ParameterError(f"probe_eta_rate must be > 0 (1/s) or None, got {self.probe_eta_rate!r}")
        if self.probe_eta_rate_factor == 1.0:
            raise ParameterError("probe_eta_rate_factor must differ from 1 (the second rate gives the rate exponent)")

    def _validate_output(self) -> None:
        """Switches and output intervals."""
        for name in ("contacts", "floating", "break_log", "energy_tally"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if self.checkpoint_strain_every is not None and not self.checkpoint_strain_every > 0:
            raise ParameterError(f"checkpoint_strain_every must be > 0 or None, got {self.checkpoint_strain_every!r}")
        for name in ("thermo_every", "restart_every", "dump_every", "checkpoint_every"):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, int) or v < 1):
                raise ParameterError(f"{name} must be an integer >= 1 or None, got {v!r}")

    def write(self, folder, deck_name: str = "in.lammps"):
        """Write this scene's data file and decks into ``folder``
        (:func:`pyhidem.deck.write_scene`); returns the :class:`~pyhidem.deck.DeckInfo`."""
        from .deck import write_scene

        return write_scene(self, folder, deck_name=deck_name)

    def run(self, folder, np: int = 1, **kwargs):
        """Write (unless ``folder`` already holds this scene's decks) and run it
        with ``lmp`` (:func:`pyhidem.runner.run`); returns the run's result."""
        from pathlib import Path

        from .runner import run

        if not (Path(folder) / "in.lammps").exists():
            self.write(folder)
        return run(folder, np=np, **kwargs)


def _parse(name: str, value: str, typ: str):
    v = value.strip()
    if typ == "bool":
        if v.lower() in ("1", "true", "yes", "on"):
            return True
        if v.lower() in ("0", "false", "no", "off"):
            return False
        raise ParameterError(f"{name} = {value!r} is not a valid bool (true/false, yes/no, 1/0)")
    if "None" in typ and v.lower() in ("none", "auto", ""):
        return None
    try:
        if typ.startswith("int") or typ == "int | None":
            return int(v)
        if typ.startswith("float") or "float" in typ:
            return float(v)
        if typ.startswith("tuple"):
            return tuple(float(x) for x in v.replace(",", " ").split())
    except ValueError:
        raise ParameterError(f"{name} = {value!r} is not a valid {typ}") from None
    return v


SIZES = ("tiny", "demo", "paper")
CONFINEMENTS = ("edges", "held", "outside")
TENSIONS = ("signed", "positive")
PROBE_X = ("held", "pressure")
# the weakest strength class may not fall below this fraction of the mean eps_c
# (Weibull moduli under ~0.15 with many classes): such beams break at rest
MIN_STRENGTH_RATIO = 1e-3

# per preset and size: footprint, thickness, d0 and what differs (SI)
PRESETS: dict[str, dict[str, dict]] = {
    "sea-ice": {
        # tiny: the test scene (seconds); quasi-static for fracture (1e-3 1/s: 0.1 eps_c per
        # transit of its 5 thicknesses), strain levels every 2.5e-4 sample the phases between
        # its avalanches, where the damage levels cannot (d jumps past them)
        "tiny": dict(
            lx=24.0,
            ly=24.0,
            thickness=10.0,
            d0=2.0,
            strain_rate=1e-3,
            strain_max=0.003,
            checkpoints=(0.99, 0.9, 0.7),
            checkpoint_strain_every=2.5e-4,
        ),
        # demo: slow enough for quasi-static fracture (2e-4 1/s adds 1e-5 = 0.05 eps_c per
        # transit), the study's alpha = 0.35 m, porosity 0.1, loaded to 1 % (the signed
        # criterion makes compressed beams stronger: the avalanche came at eps_y = 3.1e-3 in
        # one run and not by 4.8e-3 in another of the same scene, so 5e-3 is not enough);
        # damage levels dense where the avalanche comes (d / d_init ~ 0.67), none below 0.6
        # (levels inside the avalanche land in its rubble once a probe's x hold has passed,
        # d ~ 0.01: they repeated the strain levels at 1/4 of the probes' cost), strain levels
        # every 2e-3 for the rubble after it (it keeps its d; every 1e-3, 9 levels, took the
        # demo to 11.3 min on 2 cores, its rubble probes 25-50 s each)
        "demo": dict(
            lx=50.0,
            ly=50.0,
            thickness=10.0,
            d0=2.0,
            strain_rate=2e-4,
            strain_max=0.01,
            alpha=0.35,
            porosity=0.1,
            checkpoint_strain_every=2e-3,
            checkpoints=(0.99, 0.95, 0.9, 0.85, 0.8, 0.75, 0.7, 0.68, 0.66, 0.64, 0.6),
        ),
        "paper": dict(
            lx=10000.0,
            ly=10000.0,
            thickness=10.0,
            d0=2.0,
            strain_rate=2.8e-5,
            strain_max=0.10,
            alpha=0.35,
            porosity=0.1,
            confinement="outside",
        ),
    },
    "ice-shelf": {
        # tiny: quasi-static for fracture (1e-4 1/s: 0.1 eps_c per transit of the 240 m scene);
        # uniform thickness: with keels to 140 m (1-2 particles of 20 m) the body broke under
        # its own buoyancy from the start (d 0.99 -> 0.75 by eps_y = 8e-4, the x edges moving
        # 1.5 % at any pressure, d falling 0.2-0.5 in every probe, no level resolved, and a
        # LAMMPS comm-cutoff warning on 2 ranks); uniform: G resolved at 6 levels, eta lower
        # bounds at 9, no comm-cutoff warning. Confined by 10.6 kPa (a tenth of its ridging
        # scale), not its rubble's spreading pressure (47 kPa for 100 m): under 47 kPa beams
        # broke during the G unloading at 13 of 14 levels (G resolved at 1; at 10.6 kPa, 5):
        # the unloading (~3e4 Pa) is of the order of that pressure, and under the signed
        # criterion less compression breaks beams. Its rubble is then not held (it spreads)
        "tiny": dict(
            lx=240.0,
            confining_pressure=1.06e4,
            ly=240.0,
            thickness=100.0,
            thickness_max=None,
            d0=20.0,
            strain_rate=1e-4,
            strain_max=0.003,
            alpha=3.5,
            checkpoints=(0.99, 0.9, 0.7),
            checkpoint_strain_every=2.5e-4,
        ),
        # demo: no porosity (unlike sea ice's 0.1): so at the study's rate it lost the x-z family
        # of beams (d 0.681) and loaded elastically to 9.42 MPa at 2 % without collapsing; with
        # porosity 0.1 it collapsed at 1.77 MPa and pulverised (bench/FINDINGS.md). Neither is a
        # band; the flaws' density has no measured value for a shelf
        "demo": dict(
            lx=1000.0,
            ly=1000.0,
            confining_pressure=1.06e4,  # as tiny's
            # its rubble's spreading pressure (47 kPa) exceeds that: at the study's rate it spread
            # to eps_x -0.16 by 280 s (particles at ~1 m/s) and the run stopped at 450 s on the
            # beams' overshoot check; spread stops hold it within the probes' 2 % lateral check
            confinement_spread_stop=0.01,
            thickness=100.0,
            thickness_max=200.0,
            d0=20.0,
            strain_rate=5e-4,
            strain_max=0.05,
            alpha=3.5,
        ),
        "paper": dict(
            lx=10000.0,
            ly=10000.0,
            thickness=100.0,
            thickness_max=200.0,
            d0=10.0,
            strain_rate=2.8e-5,
            strain_max=0.10,
            alpha=1.75,
            confinement="outside",
        ),
    },
}


def preset(name: str, size: str = "tiny", **overrides) -> Scene:
    """The scene of preset ``name`` (``sea-ice``, ``ice-shelf``) in ``size``."""
    if name not in PRESETS:
        raise ParameterError(f"unknown preset {name!r}; known: {sorted(PRESETS)}")
    if size not in SIZES:
        raise ParameterError(f"unknown size {size!r}; known: {list(SIZES)}")
    values = dict(PRESETS[name][size])
    values.update(overrides)
    return Scene(preset=name, size=size, **values)
