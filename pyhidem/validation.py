"""Validation scenes with analytic answers (SI units).

Each scene is a dataclass; ``deck()`` returns a LAMMPS input that a person can
read and run with ``lmp -in``; ``expected()`` returns the analytic result.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .timestep import beam_critical_dt

__all__ = ["Cantilever", "PullTest", "read_break_log"]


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
        return self.E * self.w**4 / 12.0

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
        return self.safety * beam_critical_dt(self.E, self.nu, self.w, self.d0, self.mass,
                                              0.5 * self.d0, n_bonds=2)

    def deck(self) -> str:
        # first bending mode of the cantilever; critical viscous damping for it
        mu = self.mass / self.d0
        omega1 = 1.8751**2 * math.sqrt(self.EI / (mu * self.length**4))
        gamma = 2.0 * self.mass * omega1
        dt = self.timestep()
        steps = int(math.ceil(25.0 / omega1 / dt))
        L = self.length
        return f"""# Cantilever: {self.n_beams} hidem/beam bonds, clamped at atom 1, tip load {self.load:.6g} N
# analytic tip deflection F L^3/(3EI) = {self.expected():.9g} m
units           si
atom_style      bpm/sphere
boundary        f f f
region          box block {-self.d0} {L + self.d0} {-L} {L} {-L} {L}
create_box      1 box bond/types 1 extra/bond/per/atom 2 extra/special/per/atom 4
lattice         sc {self.d0}
region          chain block {-0.1 * self.d0} {L + 0.1 * self.d0} {-0.1 * self.d0} {0.1 * self.d0} {-0.1 * self.d0} {0.1 * self.d0} units box
create_atoms    1 region chain
set             type 1 diameter {self.d0}
set             type 1 density {self.rho}
comm_modify     vel yes
special_bonds   lj 0 1 1
bond_style      hidem/beam
bond_coeff      1 {self.E} {self.nu} {self.w} 1.0 0.0 break no
pair_style      zero {1.1 * self.d0}
pair_coeff      * *
create_bonds    many all all 1 {0.99 * self.d0} {1.01 * self.d0}
special_bonds   lj 1 1 1
group           root id 1
group           free subtract all root
region          tipr block {L - 0.1 * self.d0} INF INF INF INF INF units box
group           tip region tipr
fix             1 free nve/bpm/sphere
# critical damping of the first bending mode (omega1 = {omega1:.6g} rad/s)
fix             2 free viscous {gamma:.6g}
fix             3 tip addforce 0 0 {-self.load:.9g}
timestep        {dt:.6g}
variable        dz equal z[{self.n_beams + 1}]
thermo_style    custom step time ebond v_dz
thermo_modify   format float %.12g
thermo          {max(1, steps // 10)}
run             {steps}
print           "TIP_DEFLECTION_M $(-v_dz:%.12g)"
"""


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
    speed: float = 0.013        # m/s
    dt: float = 1.0e-4          # s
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
        return f"""# Pull test: one hidem/beam bond pulled at {self.speed} m/s until it breaks (eps_c = {self.eps_c})
units           si
atom_style      bpm/sphere
boundary        f f f
region          box block {-2 * d0} {3 * d0} {-2 * d0} {2 * d0} {-2 * d0} {2 * d0}
create_box      1 box bond/types 1 extra/bond/per/atom 1 extra/special/per/atom 2
create_atoms    1 single 0 0 0
create_atoms    1 single {d0} 0 0
set             type 1 diameter {d0}
set             type 1 density 917
comm_modify     vel yes
special_bonds   lj 0 1 1
bond_style      hidem/beam log {self.log} log/every 1
bond_coeff      1 {self.E} {self.nu} {self.w} {self.eps_c} {self.alpha}
create_bonds    single/bond 1 1 2
special_bonds   lj 1 1 1
group           tip id 2
fix             pull tip move linear {self.speed} 0 0 units box
timestep        {self.dt}
thermo_style    custom step time ebond f_hidem_beam[1]
thermo          {max(1, self.steps() // 10)}
run             {self.steps()}
"""


def read_break_log(path) -> list[dict]:
    """Rows of a hidem/beam break log (``bond_style hidem/beam log FILE``)."""
    names = ["step", "time", "tag_lo", "tag_hi", "x", "y", "z", "strain", "dtheta",
             "tension_term", "rotation_term", "type", "dominant"]
    rows = []
    with open(path) as fh:
        for line in fh:
            if not line.strip() or line.startswith("#"):
                continue
            parts = line.split()
            row = dict(zip(names, parts))
            for k in names[:-1]:
                row[k] = float(row[k]) if k not in ("step", "tag_lo", "tag_hi", "type") else int(row[k])
            rows.append(row)
    return rows
