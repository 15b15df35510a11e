"""Helpers for the hidem/beam tests: small scenes, rotations, the analytic beam."""

from __future__ import annotations

import numpy as np

E_ICE = 1.0e9  # Pa
RHO_ICE = 900.0  # kg/m^3


def pair_commands(
    x1, x2, d0=1.0, E=E_ICE, nu=0.3, w=0.6, eps_c=2e-4, alpha=0.35, extra="", newton="on", box=20.0, style_args=""
):
    """Two particles joined by one hidem/beam bond (units si), no integrator."""
    return f"""
units si
atom_style bpm/sphere
boundary f f f
newton on {newton}
region box block {-box} {box} {-box} {box} {-box} {box}
create_box 1 box bond/types 1 extra/bond/per/atom 4 extra/special/per/atom 8
create_atoms 1 single {float(x1[0])!r} {float(x1[1])!r} {float(x1[2])!r}
create_atoms 1 single {float(x2[0])!r} {float(x2[1])!r} {float(x2[2])!r}
set type 1 diameter {d0}
set type 1 density {RHO_ICE}
comm_modify vel yes
special_bonds lj 0 1 1
bond_style hidem/beam {style_args}
bond_coeff 1 {E} {nu} {w} {eps_c} {alpha} {extra}
create_bonds single/bond 1 1 2
special_bonds lj 1 1 1
thermo_style custom step ebond f_hidem_beam[1]
"""


def fcc_commands(
    nx,
    ny,
    nz,
    d0=1.0,
    E=E_ICE,
    nu=0.0,
    w=None,
    eps_c=2e-4,
    alpha=0.35,
    extra="",
    newton="on",
    boundary="f f f",
    pad=2.0,
):
    """An FCC block of nx*ny*nz unit cells (nearest-neighbour distance d0), all
    nearest neighbours bonded with hidem/beam."""
    w = 0.6 * d0 if w is None else w
    a = d0 * np.sqrt(2.0)
    lo = -pad * a
    return f"""
units si
atom_style bpm/sphere
boundary {boundary}
newton on {newton}
lattice fcc {float(a)!r}
region box block {lo} {nx * a - lo} {lo} {ny * a - lo} {lo} {nz * a - lo} units box
region ice block 0 {nx * a - 0.01 * a} 0 {ny * a - 0.01 * a} 0 {nz * a - 0.01 * a} units box
create_box 1 box bond/types 1 extra/bond/per/atom 14 extra/special/per/atom 60
create_atoms 1 region ice
reset_atoms id sort yes
set type 1 diameter {d0}
set type 1 density {RHO_ICE}
comm_modify vel yes
special_bonds lj 0 1 1
bond_style hidem/beam
bond_coeff 1 {E} {nu} {w} {eps_c} {alpha} {extra}
pair_style zero {1.2 * d0}
pair_coeff * *
create_bonds many all all 1 {0.99 * d0} {1.01 * d0}
special_bonds lj 1 1 1
"""


# the 6 x 3 x 2 FCC bar of fcc_commands(6, 3, 2, d0=1): its end layers pulled apart
# along x at +-speed (m/s), the rest integrated
PULLED_BAR = """
region lend block INF 0.5 INF INF INF INF units box
region rend block 7.7 INF INF INF INF INF units box
group lend region lend
group rend region rend
group free subtract all lend rend
fix 1 free nve/bpm/sphere
fix 2 lend move linear -{speed} 0 0 units box
fix 3 rend move linear {speed} 0 0 units box
"""


def pulled_bar_commands(speed=0.05):
    """Commands that pull the end layers of the fcc_commands(6, 3, 2) bar apart."""
    return PULLED_BAR.format(speed=speed)


def nve_energy_run(mass, speed, dt, steps, thermo="v_etot"):
    """Deck lines: random velocities of about ``speed`` (m/s) on particles of
    ``mass`` (kg), NVE with rotations, ``v_etot`` = kinetic + rotational + bond
    energy (J) in thermo every 100 steps, then ``steps`` steps of ``dt`` (s)."""
    return f"""
velocity all create {float(mass * speed**2 / 1.380649e-23)!r} 4321 loop geom
fix 1 all nve/bpm/sphere
compute erot all erotate/sphere
compute kin all ke
compute pb all pe bond
variable etot equal c_kin+c_erot+c_pb
timestep {dt!r}
thermo_style custom step {thermo}
thermo_modify format float %.12g
thermo 100
run {steps}
"""


def quat_from_axis_angle(axis, angle):
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def rotmat(axis, angle):
    q = quat_from_axis_angle(axis, angle)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def random_quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def beam_stiffness_local(E, G, A, I, J, L):
    """Standard 12x12 Euler-Bernoulli stiffness in the local frame (axis 1 along
    the beam); DOF order [u1 u2 u3 th1 th2 th3] of end i, then of end j."""
    K = np.zeros((12, 12))
    ka, kt = E * A / L, G * J / L

    def put(idx, block):
        for a, p in enumerate(idx):
            for b, q in enumerate(idx):
                K[p, q] += block[a][b]

    put([0, 6], [[ka, -ka], [-ka, ka]])
    put([3, 9], [[kt, -kt], [-kt, kt]])
    c = E * I / L**3
    # plane 1-2: deflection u2, rotation th3
    put(
        [1, 5, 7, 11],
        c
        * np.array(
            [
                [12, 6 * L, -12, 6 * L],
                [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                [-12, -6 * L, 12, -6 * L],
                [6 * L, 2 * L * L, -6 * L, 4 * L * L],
            ]
        ),
    )
    # plane 1-3: deflection u3, rotation th2 (opposite coupling sign)
    put(
        [2, 4, 8, 10],
        c
        * np.array(
            [
                [12, -6 * L, -12, -6 * L],
                [-6 * L, 4 * L * L, 6 * L, 2 * L * L],
                [-12, 6 * L, 12, 6 * L],
                [-6 * L, 2 * L * L, 6 * L, 4 * L * L],
            ]
        ),
    )
    return K


def beam_stiffness_global(E, G, A, I, J, L, axis):
    e1 = np.asarray(axis, float) / np.linalg.norm(axis)
    t = np.eye(3)[np.argmin(np.abs(e1))]
    e2 = t - t.dot(e1) * e1
    e2 /= np.linalg.norm(e2)
    e3 = np.cross(e1, e2)
    R = np.vstack([e1, e2, e3])  # rows: local axes in global coordinates
    T = np.kron(np.eye(4), R)
    return T.T @ beam_stiffness_local(E, G, A, I, J, L) @ T


# ---------------------------------------------------------------- data-file continuation
# The bar of the data-file tests: 6 x 3 x 2 FCC cells (144 particles, 598 beams,
# d0 = 1 m), its end layers typed 2 and 3 and held at their velocity, stretched
# and sheared by a velocity ramp: beams break from step 454 on, 21 by step 700,
# where a restart file and a data file are written; 800 more steps break 24 more.
BAR_WRITE_STEP = 700
BAR_CONTINUE_STEPS = 800
_BAR_BOX = "-5.6 14.1 -5.6 9.9 -5.6 8.5"


def bar_write_deck(newton: str = "on") -> str:
    """Load the bar to step 700 and write ``mid.restart`` and ``mid.data`` there."""
    return f"""
units si
atom_style bpm/sphere
boundary f f f
newton on {newton}
lattice fcc 1.4142135623730951
region box block {_BAR_BOX} units box
region ice block 0 8.4 0 4.2 0 2.8 units box
create_box 3 box bond/types 1 extra/bond/per/atom 14 extra/special/per/atom 60
create_atoms 1 region ice
reset_atoms id sort yes
region lo block INF 0.5 INF INF INF INF units box
region hi block 7.9 INF INF INF INF INF units box
set region lo type 2
set region hi type 3
set type * diameter 1.0
set type * density 900
comm_modify vel yes
special_bonds lj 0 1 1
bond_style hidem/beam log breaks.txt log/every 1
bond_coeff 1 1e9 0.3 0.6 2e-4 0.35
pair_style zero 1.2
pair_coeff * *
create_bonds many all all 1 0.99 1.01
special_bonds lj 1 1 1
velocity all ramp vx -0.2 0.2 x 0 8.4 units box
velocity all ramp vz 0.05 -0.05 x 0 8.4 sum yes units box
{_BAR_DYNAMICS}
run {BAR_WRITE_STEP}
write_restart mid.restart
write_data mid.data
"""


_BAR_DYNAMICS = """group lo type 2
group hi type 3
fix f1 lo setforce 0 0 0
fix f2 hi setforce 0 0 0
fix nve all nve/bpm/sphere
timestep 1e-5
thermo 100
thermo_style custom step ebond f_hidem_beam[1] f_hidem_beam[5] f_hidem_beam[6] bonds
thermo_modify format float %.15g"""


def bar_continue_deck(start: str, source: str, newton: str = "on") -> str:
    """Continue the bar 800 steps from ``source`` (``start`` = ``"restart"`` or
    ``"data"``): forces and torques of its first step in ``f.dump``, the state at
    its end in ``x.dump``, its breaks in ``breaks.txt``."""
    if start == "restart":
        head = f"""
read_restart {source}
newton on {newton}
bond_style hidem/beam log breaks.txt log/every 1
bond_coeff 1 1e9 0.3 0.6 2e-4 0.35
comm_modify vel yes
pair_style zero 1.2
pair_coeff * *
"""
    else:
        head = f"""
units si
atom_style bpm/sphere
boundary f f f
newton on {newton}
region box block {_BAR_BOX} units box
create_box 3 box bond/types 1 extra/bond/per/atom 12 extra/special/per/atom 60
special_bonds lj 1 1 1
bond_style hidem/beam log breaks.txt log/every 1
comm_modify vel yes
pair_style zero 1.2
read_data {source} add merge fix hidem_beam hidem/beam HidemBeams
reset_timestep {BAR_WRITE_STEP}
"""
    return (
        head
        + _BAR_DYNAMICS
        + f"""
run 0
write_dump all custom f.dump id fx fy fz tqx tqy tqz modify sort id format float %.17g
run {BAR_CONTINUE_STEPS}
write_dump all custom x.dump id x y z vx vy vz omegax omegay omegaz modify sort id format float %.17g
print "BREAKS $(f_hidem_beam[1]) INTACT $(f_hidem_beam[5]) ALL $(f_hidem_beam[6])"
"""
    )


def read_sorted_dump(path) -> np.ndarray:
    """The per-atom rows of a one-frame LAMMPS custom dump (sorted by id)."""
    lines = open(path).read().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS"))
    return np.array([[float(v) for v in ln.split()] for ln in lines[i + 1 :]])


def break_events(path) -> list[tuple[int, int, int]]:
    """(step, tag_lo, tag_hi) of every break in a hidem/beam break log."""
    rows = [ln.split() for ln in open(path) if ln.strip() and not ln.startswith("#")]
    return [(int(r[0]), int(r[2]), int(r[3])) for r in rows]


def continuation_difference(a, b) -> dict:
    """How far the bar continued in folder ``b`` is from the one in folder ``a``:
    force, torque differences over the largest force, torque at the first step;
    position difference over the bar's length and angular-velocity difference
    over the largest at the end; the two folders' later breaks."""
    from pathlib import Path

    a, b = Path(a), Path(b)
    fa, fb = read_sorted_dump(a / "f.dump"), read_sorted_dump(b / "f.dump")
    xa, xb = read_sorted_dump(a / "x.dump"), read_sorted_dump(b / "x.dump")
    assert np.array_equal(fa[:, 0], fb[:, 0]) and np.array_equal(xa[:, 0], xb[:, 0])

    def rel(u, v):
        return float(np.abs(u - v).max() / np.abs(u).max())

    return {
        "force": rel(fa[:, 1:4], fb[:, 1:4]),
        "torque": rel(fa[:, 4:7], fb[:, 4:7]),
        "position": float(np.abs(xa[:, 1:4] - xb[:, 1:4]).max() / 8.4),
        "omega": rel(xa[:, 7:10], xb[:, 7:10]),
        "breaks_a": break_events(a / "breaks.txt"),
        "breaks_b": break_events(b / "breaks.txt"),
    }
