"""Validation scenes with analytic answers (SI units).

Each scene is a dataclass; ``deck()`` returns a LAMMPS input that a person can
read and run with ``lmp -in``; ``expected()`` returns the analytic result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .deck import render
from .timestep import beam_critical_dt, pick_timestep

__all__ = ["Cantilever", "FloatingSlab", "PullTest", "TensionBar"]


@dataclass
class Cantilever:
    """A straight chain of ``n_beams`` hidem/beam bonds along x, clamped at the
    first particle (not integrated), with a transverse tip load in -z.

    Parameters
    ----------
    n_beams : int
        Number of beams (particles = n_beams + 1).
    d0 : float
        Particle diameter and beam length, m.
    E, nu : float
        Young's modulus (Pa) and Poisson ratio of the beams.
    w : float or None
        Beam width, m (default 0.6 d0).
    rho : float
        Density of the particles, kg/m^3 (mass = rho * sphere volume here).
    tip_deflection_ratio : float
        The load is chosen so that the analytic tip deflection is this fraction
        of the length (small: linear theory).
    safety : float
        Time step as a fraction of the Verlet stability bound.
    """

    n_beams: int = 10
    d0: float = 1.0
    E: float = 1.0e9
    nu: float = 0.0
    w: float | None = None
    rho: float = 900.0
    tip_deflection_ratio: float = 1.0e-3
    safety: float = 0.25

    def __post_init__(self):
        if self.n_beams < 1:
            raise ValueError(f"n_beams must be >= 1, got {self.n_beams}")
        for name in ("d0", "E", "rho", "tip_deflection_ratio", "safety"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.w is None:
            self.w = 0.6 * self.d0

    @property
    def length(self) -> float:
        return self.n_beams * self.d0

    @property
    def EI(self) -> float:
        from .bpm import beam_section

        return self.E * beam_section(self.E, self.nu, self.w)["I"]

    @property
    def mass(self) -> float:
        return self.rho * math.pi * self.d0**3 / 6.0

    @property
    def load(self) -> float:
        """Tip load, N."""
        return 3.0 * self.EI * self.tip_deflection_ratio / self.length**2

    def expected(self) -> float:
        """Euler-Bernoulli tip deflection F L^3 / (3 E I), m."""
        return self.load * self.length**3 / (3.0 * self.EI)

    def timestep(self) -> float:
        """``safety`` x the beams' Verlet bound (a chain: 2 beams per particle)."""
        bound = beam_critical_dt(self.E, self.nu, self.w, self.d0, self.mass, 0.5 * self.d0, n_bonds=2)
        return pick_timestep({"beams": bound}, self.safety)[0]

    def deck(self) -> str:
        # first bending mode of the cantilever; critical viscous damping for it
        mu = self.mass / self.d0
        omega1 = 1.8751**2 * math.sqrt(self.EI / (mu * self.length**4))
        gamma = 2.0 * self.mass * omega1
        dt = self.timestep()
        steps = int(math.ceil(25.0 / omega1 / dt))
        L, d0 = self.length, self.d0
        return render(
            "cantilever",
            n_beams=self.n_beams,
            load=f"{self.load:.6g}",
            expected=f"{self.expected():.9g}",
            box_xlo=-d0,
            box_xhi=L + d0,
            box_lo=-L,
            box_hi=L,
            d0=d0,
            chain_xlo=-0.1 * d0,
            chain_xhi=L + 0.1 * d0,
            chain_lo=-0.1 * d0,
            chain_hi=0.1 * d0,
            rho=self.rho,
            E=self.E,
            nu=self.nu,
            w=self.w,
            pair_cut=1.1 * d0,
            bond_min=0.99 * d0,
            bond_max=1.01 * d0,
            tip_x=L - 0.1 * d0,
            omega1=f"{omega1:.6g}",
            gamma=f"{gamma:.6g}",
            fz=f"{-self.load:.9g}",
            dt=f"{dt:.6g}",
            safety=self.safety,
            tip_id=self.n_beams + 1,
            thermo=max(1, steps // 10),
            steps=steps,
        )


@dataclass
class PullTest:
    """Two particles joined by one beam; one end held, the other pulled along
    the bond at constant speed until the bond breaks.

    The bond must break in the first step whose strain exceeds ``eps_c``:
    ``eps_c < strain_at_break <= eps_c + speed*dt/d0``.
    """

    d0: float = 1.0
    E: float = 1.0e9
    nu: float = 0.0
    w: float | None = None
    eps_c: float = 2.0e-4
    alpha: float = 0.35
    speed: float = 0.013  # m/s
    dt: float = 1.0e-4  # s
    log: str = "breaks.txt"

    def __post_init__(self):
        if self.w is None:
            self.w = 0.6 * self.d0
        if not (self.speed > 0 and self.dt > 0 and self.eps_c > 0):
            raise ValueError("speed, dt and eps_c must be > 0")

    @property
    def strain_per_step(self) -> float:
        return self.speed * self.dt / self.d0

    def steps(self) -> int:
        return int(math.ceil(1.5 * self.eps_c / self.strain_per_step))

    def deck(self) -> str:
        d0 = self.d0
        return render(
            "pull",
            speed=self.speed,
            strain_per_step=f"{self.strain_per_step:.3g}",
            eps_c=self.eps_c,
            box_xlo=-2 * d0,
            box_xhi=3 * d0,
            box_lo=-2 * d0,
            box_hi=2 * d0,
            d0=d0,
            log=self.log,
            E=self.E,
            nu=self.nu,
            w=self.w,
            alpha=self.alpha,
            dt=self.dt,
            thermo=max(1, self.steps() // 10),
            steps=self.steps(),
        )


@dataclass
class FloatingSlab:
    """A bonded FCC slab dropped slightly above its floating position, with
    gravity, ``fix buoyancy`` and viscous damping, run until it rests. Its
    draft must be ``rho_i/rho_w`` of its thickness (the thickness of the volume
    its particles stand for: ``n_layers d0/sqrt(2)``)."""

    lx: float = 16.0
    ly: float = 16.0
    thickness: float = 10.0
    d0: float = 2.0
    rho_i: float = 917.0
    rho_w: float = 1025.0
    g: float = 9.81
    E: float = 1.0e9
    drop: float = 0.3
    water_drag: float = 10.0
    safety: float = 0.5

    def expected(self, thickness_eff: float) -> float:
        return self.rho_i / self.rho_w * thickness_eff

    def write(self, folder) -> tuple[str, float]:
        """Write ``ice.data`` into ``folder``; return the deck and the expected draft (m)."""
        from pathlib import Path

        from .datafile import write_data
        from .lattice import Slab, particle_volume

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        slab = Slab(lx=self.lx, ly=self.ly, thickness=self.thickness, d0=self.d0, rho=self.rho_i)
        body = slab.build()
        H = slab.thickness_eff
        expected = self.expected(H)
        body.positions[:, 2] += -expected + self.drop
        write_data(folder / "ice.data", body, margin=(self.d0, self.d0, H))
        m = self.rho_i * particle_volume(self.d0)
        w = 0.6 * self.d0
        # heave of the whole slab: stiffness rho_w g lx ly against its mass
        M = m * body.n_particles
        omega = math.sqrt(self.rho_w * self.g * slab.lx_eff * slab.ly_eff / M)
        dt = _lattice_timestep(self.E, w, self.d0, m, self.safety, heave_omega=omega)
        gamma = 2.0 * m * omega  # per particle: critical for the slab's heave
        steps = int(math.ceil(12.0 / omega / dt))
        deck = render(
            "floating_slab",
            n_atoms=body.n_particles,
            d0=self.d0,
            thickness=H,
            drop=self.drop,
            expected=f"{expected:.9g}",
            comm_cutoff=1.4 * self.d0,
            data_file="ice.data",
            beam_coeff=f"{self.E!r} 0.0 {w!r} 1.0 0.0 damp 0 0 0 0",
            pair_cut=1.2 * self.d0,
            dt=dt,
            g=self.g,
            rho_w=self.rho_w,
            rho_i=self.rho_i,
            water_drag=self.water_drag,
            omega_heave=f"{omega:.6g}",
            gamma=f"{gamma:.6g}",
            half_cell=0.5 * slab.h,
            thermo=max(1, steps // 10),
            steps=steps,
        )
        return deck, expected


@dataclass
class TensionBar:
    """An FCC bar along x (cube axes along x, y, z), its end layers pulled apart
    slowly. Before the first break the stress rises linearly with the strain
    (slope: the lattice's Young's modulus along [100]); the beams make 45
    degrees with the load, so far from the ends an affine stretch eps_x strains
    them by about eps_x/2, while next to the pulled layers the strain
    concentrates: the first beams break there, between eps_c and 3 eps_c of bar
    strain, and the bar then comes apart."""

    lx: float = 16.0
    ly: float = 4.0
    lz: float = 4.0
    d0: float = 1.0
    E: float = 1.0e9
    eps_c: float = 2.0e-4
    alpha: float = 0.35
    rho: float = 917.0
    rate: float = 0.005  # 1/s (quasi-static: rate x transit time << eps_c)
    safety: float = 0.5

    def write(self, folder) -> str:
        from pathlib import Path

        from .datafile import write_data
        from .lattice import Slab, particle_volume

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        slab = Slab(lx=self.lx, ly=self.ly, thickness=self.lz, d0=self.d0, rho=self.rho)
        body = slab.build()
        write_data(folder / "ice.data", body, margin=(2 * self.d0, self.d0, self.d0))
        x = body.positions[:, 0]
        h = slab.h
        x_lo, x_hi = x.min() + 0.5 * h, x.max() - 0.5 * h
        L0 = x[x > x_hi].mean() - x[x < x_lo].mean()
        m = self.rho * particle_volume(self.d0)
        w = 0.6 * self.d0
        dt = _lattice_timestep(self.E, w, self.d0, m, self.safety)
        speed = 0.5 * self.rate * L0
        steps = int(math.ceil(5.0 * self.eps_c / self.rate / dt))
        return render(
            "tension_bar",
            lx=slab.lx_eff,
            ly=slab.ly_eff,
            lz=slab.thickness_eff,
            d0=self.d0,
            speed=speed,
            rate=self.rate,
            comm_cutoff=1.4 * self.d0,
            data_file="ice.data",
            beam_coeff=f"{self.E!r} 0.0 {w!r} {self.eps_c!r} {self.alpha!r}",
            pair_cut=1.2 * self.d0,
            dt=dt,
            x_lo=x_lo,
            x_hi=x_hi,
            L0=L0,
            area=slab.ly_eff * slab.thickness_eff,
            thermo=max(1, steps // 200),
            steps=steps,
        )


def _lattice_timestep(
    E: float, w: float, d0: float, mass: float, safety: float, heave_omega: float | None = None
) -> float:
    """The validation lattices' step by the one policy: ``safety`` x the
    smallest bound of 12 undamped beams (nu = 0) and, when floating, the heave."""
    bounds = {"beams": beam_critical_dt(E, 0.0, w, d0, mass, 0.5 * d0, n_bonds=12)}
    if heave_omega is not None:
        bounds["heave"] = 2.0 / heave_omega
    return pick_timestep(bounds, safety)[0]
