"""bond_style hidem/beam: stiffness matrix, objectivity, energy, single().

Tolerances are stated next to each assertion; perturbations are small enough
(1e-7 relative) that the geometric non-linearity stays below them.
"""

from __future__ import annotations

import numpy as np
import pytest
from beamutil import E_ICE, beam_stiffness_global, pair_commands, quat_from_axis_angle, quat_mul, random_quat, rotmat

NU = 0.3
W = 0.6


def _state(lmp):
    """Positions, quaternions, forces and torques ordered by atom ID."""
    tag = lmp.numpy.extract_atom("id")
    n = lmp.extract_global("nlocal")
    order = np.argsort(tag[:n])

    def get(name):
        return np.array(lmp.numpy.extract_atom(name)[:n][order])

    return order, get


def _forces(lmp):
    lmp.command("run 0 post no")
    order, get = _state(lmp)
    return np.concatenate([get("f")[0], get("torque")[0], get("f")[1], get("torque")[1]])


def _set(lmp, x=None, q=None):
    n = lmp.extract_global("nlocal")
    tag = lmp.numpy.extract_atom("id")[:n]
    order = np.argsort(tag)
    if x is not None:
        X = lmp.numpy.extract_atom("x")
        for k, i in enumerate(order):
            X[i, :] = x[k]
    if q is not None:
        Q = lmp.numpy.extract_atom("quat")
        for k, i in enumerate(order):
            Q[i, :] = q[k]


def _pair(lmp_factory, axis, rng, L0=1.0, **kw):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    x0 = np.array([0.3, -0.2, 0.1])
    x = np.array([x0 - 0.5 * L0 * axis, x0 + 0.5 * L0 * axis])
    lmp = lmp_factory(pair_commands(x[0], x[1], nu=NU, w=W, **kw))
    q = np.array([random_quat(rng), random_quat(rng)])
    _set(lmp, q=q)
    lmp.command("run 0 post no")  # the bond takes its reference here
    return lmp, x, q


def _perturb(x, q, k, h):
    """Displace DOF k (x_i, th_i, x_j, th_j) by h (m or rad, space frame)."""
    x = x.copy()
    q = q.copy()
    end, kind, comp = k // 6, (k % 6) // 3, k % 3
    if kind == 0:
        x[end, comp] += h
    else:
        q[end] = quat_mul(quat_from_axis_angle(np.eye(3)[comp], h), q[end])
    return x, q


@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 0, 1), (0, 0, -1), (1, 2, 3), (-0.3, 0.1, 0.95)])
def test_small_deformation_is_euler_bernoulli_12x12(lmp_factory, axis):
    """Central differences of the forces/torques equal the 12x12 beam matrix
    (axial EA/L, transverse 12EI/L^3, coupling 6EI/L^2, bending 4EI/L, 2EI/L,
    torsion GJ/L with J = w^4/6) to 1e-6 of its largest entry, for any bond
    direction, vertical ones included."""
    rng = np.random.default_rng(1)
    L0 = 1.0
    lmp, x, q = _pair(lmp_factory, axis, rng, L0=L0, extra="break no")
    Kn = np.zeros((12, 12))
    h = 1e-7
    for k in range(12):
        xp, qp = _perturb(x, q, k, h)
        _set(lmp, xp, qp)
        fp = _forces(lmp)
        xm, qm = _perturb(x, q, k, -h)
        _set(lmp, xm, qm)
        fm = _forces(lmp)
        Kn[:, k] = -(fp - fm) / (2 * h)
    A, I, J = W**2, W**4 / 12, W**4 / 6
    K = beam_stiffness_global(E_ICE, E_ICE / (2 * (1 + NU)), A, I, J, L0, axis)
    err = np.abs(Kn - K).max() / np.abs(K).max()
    assert err < 1e-6, f"max |K_num - K_EB| / max|K_EB| = {err:.2e}"
    # every non-zero block is present (not hidden by the normalisation): torsion is smallest
    kt = E_ICE / (2 * (1 + NU)) * J / L0
    assert np.abs(Kn - K).max() < 1e-4 * kt


@pytest.mark.parametrize("angle_deg", [90.0, 179.0, 180.0, 237.0])
def test_rigid_rotation_gives_no_load(lmp_factory, angle_deg):
    """Any rigid rotation of the bonded pair leaves force and torque zero
    (to 1e-9 of EA times a 1e-4 strain) and the energy zero."""
    rng = np.random.default_rng(7)
    for axis_b in [(1, 0, 0), (0, 0, 1), (0.2, -0.7, 0.4)]:
        lmp, x, q = _pair(lmp_factory, axis_b, rng, extra="break no")
        ax = rng.normal(size=3)
        R = rotmat(ax, np.radians(angle_deg))
        qr = quat_from_axis_angle(ax, np.radians(angle_deg))
        c = x.mean(axis=0)
        xr = (x - c) @ R.T + c
        qq = np.array([quat_mul(qr, q[0]), quat_mul(qr, q[1])])
        _set(lmp, xr, qq)
        F = _forces(lmp)
        scale = E_ICE * W**2 * 1e-4
        assert np.abs(F).max() < 1e-9 * scale
        assert abs(lmp.get_thermo("ebond")) < 1e-12 * scale


def test_deformed_state_is_objective(lmp_factory):
    """Rotating a deformed pair rigidly by R rotates its forces and torques by R
    (to 1e-9 relative) and leaves the energy unchanged."""
    rng = np.random.default_rng(3)
    lmp, x, q = _pair(lmp_factory, (0.4, 0.5, -0.2), rng, extra="break no")
    xd = x + rng.normal(scale=1e-4, size=x.shape)
    qd = np.array([quat_mul(quat_from_axis_angle(rng.normal(size=3), 3e-4), qi) for qi in q])
    _set(lmp, xd, qd)
    F0 = _forces(lmp).reshape(4, 3)
    e0 = lmp.get_thermo("ebond")
    for ang in (90.0, 179.0):
        ax = rng.normal(size=3)
        R = rotmat(ax, np.radians(ang))
        qr = quat_from_axis_angle(ax, np.radians(ang))
        c = xd.mean(axis=0)
        _set(lmp, (xd - c) @ R.T + c, np.array([quat_mul(qr, qi) for qi in qd]))
        F = _forces(lmp).reshape(4, 3)
        assert np.abs(F - F0 @ R.T).max() < 1e-9 * np.abs(F0).max()
        assert lmp.get_thermo("ebond") == pytest.approx(e0, rel=1e-9)


def test_momentum_balance_and_energy_gradient(lmp_factory):
    """At a finite deformation, forces sum to zero, torques balance the force
    couple (angular momentum), and the forces are minus the gradient of ebond
    (central differences, 1e-6 relative): the beam is conservative."""
    rng = np.random.default_rng(11)
    lmp, x, q = _pair(lmp_factory, (1, 1, 0), rng, extra="break no")
    xd = x + rng.normal(scale=2e-3, size=x.shape)
    qd = np.array([quat_mul(quat_from_axis_angle(rng.normal(size=3), 5e-3), qi) for qi in q])
    _set(lmp, xd, qd)
    F = _forces(lmp).reshape(4, 3)
    fi, ti, fj, tj = F
    fscale = np.abs(F).max()
    assert np.abs(fi + fj).max() < 1e-10 * fscale
    L = ti + tj + np.cross(xd[0], fi) + np.cross(xd[1], fj)
    assert np.abs(L).max() < 1e-9 * fscale
    h = 1e-7
    for k in range(12):
        xp, qp = _perturb(xd, qd, k, h)
        _set(lmp, xp, qp)
        lmp.command("run 0 post no")
        ep = lmp.get_thermo("ebond")
        xm, qm = _perturb(xd, qd, k, -h)
        _set(lmp, xm, qm)
        lmp.command("run 0 post no")
        em = lmp.get_thermo("ebond")
        assert -(ep - em) / (2 * h) == pytest.approx(F.ravel()[k], rel=1e-5, abs=1e-6 * fscale)


def test_single_matches_compute(lmp_factory):
    """compute bond/local (single()) gives the bond's energy, its axial force
    and the extras (strain, rotation angle, criterion value, shear force)."""
    rng = np.random.default_rng(5)
    lmp, x, q = _pair(lmp_factory, (0, 1, 0), rng, eps_c=1e-3, alpha=0.5, extra="break no")
    xd = x.copy()
    xd[1] += np.array([0.0, 2e-4, 0.0])  # stretch 2e-4 m
    th = 4e-4
    qd = q.copy()
    qd[1] = quat_mul(quat_from_axis_angle((0, 1, 0), th), q[1])  # twist 4e-4 rad
    _set(lmp, xd, qd)
    lmp.commands_string("""
compute bl all bond/local engpot force b1 b2 b3 b4
compute sb all reduce sum c_bl[1] c_bl[2] c_bl[3] c_bl[4] c_bl[5] c_bl[6] inputs local
thermo_style custom step ebond c_sb[1] c_sb[2] c_sb[3] c_sb[4] c_sb[5] c_sb[6]
run 0 post no
""")
    vec = lmp.extract_compute("sb", 0, 1)  # global vector
    e, fax, strain, dth, crit, fsh = (vec[k] for k in range(6))
    assert e == pytest.approx(lmp.get_thermo("ebond"), rel=1e-12)
    assert strain == pytest.approx(2e-4, rel=1e-9)
    assert dth == pytest.approx(th, rel=1e-6)
    assert crit == pytest.approx((2e-4 + 0.5 * th) / 1e-3, rel=1e-6)
    ka = E_ICE * W**2 / 1.0
    assert abs(fax) == pytest.approx(ka * 2e-4, rel=1e-6)
    assert fsh < 1e-6 * abs(fax)


TALLY_COLS = ["c_pb"] + [f"c_pg[{k}]" for k in range(1, 7)]


@pytest.mark.parametrize("ranks,newton", [(1, "on"), (2, "on"), (2, "off")])
def test_global_tallies_match_the_per_atom_ones(tmp_path, ranks, newton):
    """The bond style sums the global energy and virial itself when no
    per-atom tally is asked for (ev_tally_xyz otherwise): on a deformed FCC
    block (every particle moved up to 2 cm and turned at random after its
    beams formed), compute pe bond and compute pressure NULL bond agree to
    1e-12 between a step without per-atom computes and one with them, and
    there the per-atom sums (pe/atom, stress/atom) give the same energy and
    virial; with beams shared across 2 ranks and newton_bond off, each rank
    counts half of a shared beam."""
    from beamutil import fcc_commands
    from conftest import read_thermo, run_lmp

    cols = " ".join(TALLY_COLS)
    sums = " ".join(f"c_ss[{k}]" for k in range(1, 7))
    deck = (
        fcc_commands(4, 3, 2, newton=newton)
        + f"""
run 0 post no
displace_atoms all random 0.02 0.02 0.02 4711 units box
set group all quat/random 1234
compute pb all pe bond
compute pg all pressure NULL bond
thermo_style custom step {cols} vol
thermo_modify format float %.17g
run 0 post no
compute sa all stress/atom NULL bond
compute ea all pe/atom bond
compute ss all reduce sum c_sa[1] c_sa[2] c_sa[3] c_sa[4] c_sa[5] c_sa[6]
compute es all reduce sum c_ea
thermo_style custom step {cols} c_es {sums} vol
thermo_modify format float %.17g
run 0 post no
"""
    )
    run_lmp(deck, tmp_path, np_=ranks)
    blocks = read_thermo((tmp_path / "log.lammps").read_text())
    glob, peratom = blocks[-2], blocks[-1]
    assert abs(glob["c_pb"][0]) > 1.0  # the block is deformed: J of bond energy
    scale = max(abs(glob[c][0]) for c in TALLY_COLS[1:])  # Pa: the largest virial pressure
    assert glob["c_pb"][0] == pytest.approx(peratom["c_pb"][0], rel=1e-12)
    for c in TALLY_COLS[1:]:
        assert glob[c][0] == pytest.approx(peratom[c][0], rel=1e-12, abs=1e-12 * scale)
    assert peratom["c_es"][0] == pytest.approx(peratom["c_pb"][0], rel=1e-12)
    vol = peratom["Volume"][0]
    for k in range(1, 7):  # stress/atom is minus the virial per atom (pressure x volume)
        assert -peratom[f"c_ss[{k}]"][0] / vol == pytest.approx(peratom[f"c_pg[{k}]"][0], rel=1e-10, abs=1e-12 * scale)
