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
