"""hidem/beam vs upstream bpm/rotational with pyhidem.bpm's coefficient mapping.

Pair tests drive both styles in-process on the same two-particle geometry and
compare forces and torques; where the models cannot agree the documented ratio
is asserted instead (lammps-plugin/doc/bpm_mapping.rst).  Perturbations are
1e-3 (m or rad): bpm/rotational takes its angles through acos(), which loses
about 1e-8 rad absolute, so much smaller perturbations measure its round-off.
"""

from __future__ import annotations

import numpy as np
import pytest
from beamutil import quat_from_axis_angle, quat_mul

from pyhidem.bpm import bpm_bond_coeff, rotational_coefficients

E, NU, W, L0 = 1.0e9, 0.3, 0.6, 1.0
EPS_C, ALPHA = 2e-4, 0.35
DAMP = (3e6, 2e6, 5e5, 4e5)


def _deck(style, x1, x2, damp=(0, 0, 0, 0), smooth="no", breakable=False):
    head = f"""
units si
atom_style bpm/sphere
boundary f f f
newton on off
region box block -20 20 -20 20 -20 20
create_box 1 box bond/types 1 extra/bond/per/atom 4 extra/special/per/atom 8
create_atoms 1 single {float(x1[0])!r} {float(x1[1])!r} {float(x1[2])!r}
create_atoms 1 single {float(x2[0])!r} {float(x2[1])!r} {float(x2[2])!r}
set type 1 diameter 1.0
set type 1 density 900
comm_modify vel yes
special_bonds lj 0 1 1
bond_style zero
bond_coeff *
create_bonds single/bond 1 1 2
"""
    if style == "bpm":
        c = rotational_coefficients(E, NU, W, L0, EPS_C, ALPHA, damp=damp, breakable=breakable)
        return (
            head
            + f"""special_bonds lj 0 1 1 coul 1 1 1
bond_style bpm/rotational smooth {smooth} break {"yes" if breakable else "no"}
{bpm_bond_coeff(1, c)}
"""
        )
    d = " ".join(str(g) for g in damp)
    return (
        head
        + f"""special_bonds lj 1 1 1 coul 1 1 1
bond_style hidem/beam
bond_coeff 1 {E} {NU} {W} {EPS_C} {ALPHA} damp {d} break {"yes" if breakable else "no"}
"""
    )


def _order(lmp):
    n = lmp.extract_global("nlocal")
    return np.argsort(lmp.numpy.extract_atom("id")[:n])


def _set(lmp, x=None, q=None, v=None, om=None):
    for name, val in (("x", x), ("quat", q), ("v", v), ("omega", om)):
        if val is not None:
            arr = lmp.numpy.extract_atom(name)
            for k, i in enumerate(_order(lmp)):
                arr[i, :] = val[k]


def _ft(lmp):
    """[f_lo, t_lo, f_hi, t_hi] after a force evaluation."""
    lmp.command("run 0 post no")
    o = _order(lmp)
    f = np.array(lmp.numpy.extract_atom("f")[:2][o])
    t = np.array(lmp.numpy.extract_atom("torque")[:2][o])
    return np.concatenate([f[0], t[0], f[1], t[1]])


def _pair(lmp_factory, style, axis, q0=None, **kw):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    x = np.array([-0.5 * L0 * axis, 0.5 * L0 * axis]) + np.array([0.3, -0.2, 0.1])
    lmp = lmp_factory(_deck(style, x[0], x[1], **kw))
    q = np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]]) if q0 is None else q0
    _set(lmp, x=x, q=q)
    _ft(lmp)  # both styles take their reference here
    return lmp, x, q


def _perturbed(x, q, k, h):
    x, q = x.copy(), q.copy()
    end, kind, comp = k // 6, (k % 6) // 3, k % 3
    if kind == 0:
        x[end, comp] += h
    else:
        q[end] = quat_mul(quat_from_axis_angle(np.eye(3)[comp], h), q[end])
    return x, q


def _stiffness(lmp, x, q, h=1e-3):
    K = np.zeros((12, 12))
    for k in range(12):
        _set(lmp, *_perturbed(x, q, k, h))
        fp = _ft(lmp)
        _set(lmp, *_perturbed(x, q, k, -h))
        fm = _ft(lmp)
        K[:, k] = -(fp - fm) / (2 * h)
    return K


def _both(lmp_factory, axis, **kw):
    return (_pair(lmp_factory, "hidem", axis, **kw), _pair(lmp_factory, "bpm", axis, **kw))


@pytest.mark.parametrize("axis", [(1, 0, 0), (1, 2, 3)])
def test_full_12x12_stiffness_agrees(lmp_factory, axis):
    """With Kr=EA/L0, Ks=12EI/L0^3, Kb=EI/L0, Kt=GJ/L0 the whole small-
    deformation matrix agrees: every entry to 2e-6 of the largest (EA/L0) and
    the twist block to 1e-5 of GJ/L0 (central differences at 1e-3; the
    remainder is the O(h^2) geometric non-linearity, which differs)."""
    (lh, x, q), (lb, _, _) = _both(lmp_factory, axis)
    Kh, Kb = _stiffness(lh, x, q), _stiffness(lb, x, q)
    assert np.abs(Kb - Kh).max() < 2e-6 * np.abs(Kh).max()
    kt = E / (2 * (1 + NU)) * W**4 / 6 / L0
    e = np.asarray(axis, float) / np.linalg.norm(axis)
    Pt = np.kron(np.eye(4), np.outer(e, e))  # projection on axial components
    tw = [3, 4, 5, 9, 10, 11]
    assert np.abs((Pt @ (Kb - Kh) @ Pt)[np.ix_(tw, tw)]).max() < 1e-5 * kt


def _mode(lmp, x, q, dx=None, rot=None):
    """Apply displacements dx[2,3] and rotation vectors rot[2,3]; return f/t."""
    x = x + (0 if dx is None else np.asarray(dx, float))
    q = q.copy()
    if rot is not None:
        for e in range(2):
            ang = np.linalg.norm(rot[e])
            if ang > 0:
                q[e] = quat_mul(quat_from_axis_angle(rot[e], ang), q[e])
    _set(lmp, x=x, q=q)
    return _ft(lmp)


@pytest.mark.parametrize(
    "mode",
    ["stretch", "compress", "twist", "bend_symmetric", "bend_one_end", "shear_no_rotation", "shear_with_rotation"],
)
def test_deformation_modes(lmp_factory, mode):
    """Single modes of a bond along (1,2,3): axial stretch/compression (1e-9
    relative, both exact), twist (1e-6: psi vs sin psi is psi^2/6), and the
    bending/shear modes (5e-6 of the largest component)."""
    axis = np.array([1.0, 2.0, 3.0]) / np.sqrt(14)
    p = np.cross(axis, [1.0, 0, 0])
    p /= np.linalg.norm(p)
    a = 1e-3
    dx = rot = None
    if mode == "stretch":
        dx = [-0.5 * a * axis, 0.5 * a * axis]
    elif mode == "compress":
        dx = [0.5 * a * axis, -0.5 * a * axis]
    elif mode == "twist":
        rot = [-0.5 * a * axis, 0.5 * a * axis]
    elif mode == "bend_symmetric":
        rot = [a * p, -a * p]
    elif mode == "bend_one_end":
        rot = [np.zeros(3), a * p]
    elif mode == "shear_no_rotation":
        dx = [np.zeros(3), a * np.cross(axis, p)]
    else:
        dx = [np.zeros(3), a * np.cross(axis, p)]
        rot = [a * p, 0.3 * a * p]
    (lh, x, q), (lb, _, _) = _both(lmp_factory, axis)
    Fh = _mode(lh, x, q, dx, rot)
    Fb = _mode(lb, x, q, dx, rot)
    tol = {"stretch": 1e-9, "compress": 1e-9, "twist": 1e-6}.get(mode, 5e-6)
    assert np.abs(Fb - Fh).max() < tol * np.abs(Fh).max(), (Fb, Fh)


def test_kb_from_end_stiffness_is_wrong_by_documented_ratio(lmp_factory):
    """Using the beam's near-end bending 4EI/L0 as Kb (instead of EI/L0) makes a
    pure symmetric relative bending (no shear) exactly 4x too stiff."""
    axis = np.array([1.0, 0, 0])
    (lh, x, q), (lb, _, _) = _both(lmp_factory, axis)
    c = rotational_coefficients(E, NU, W, L0, EPS_C, ALPHA, breakable=False)
    c["Kb"] = 4 * E * W**4 / 12 / L0
    lb.command(bpm_bond_coeff(1, c))
    a = 1e-3
    rot = [a * np.array([0, 0, 1.0]), -a * np.array([0, 0, 1.0])]
    Th = _mode(lh, x, q, rot=rot)
    Tb = _mode(lb, x, q, rot=rot)
    assert Tb[5] / Th[5] == pytest.approx(4.0, rel=1e-6)


def test_finite_twist_ratio(lmp_factory):
    """At finite twist psi, bpm's torque Kt psi over the beam's
    dU/dpsi = GJ/L0 sin(psi) cos(psi) (energy GJ/(2L0) sin^2 psi) is
    2 psi / sin(2 psi) (1e-9): the models agree only to first order."""
    axis = np.array([1.0, 0, 0])
    (lh, x, q), (lb, _, _) = _both(lmp_factory, axis)
    psi = 0.4
    rot = [np.zeros(3), psi * axis]
    Th, Tb = _mode(lh, x, q, rot=rot), _mode(lb, x, q, rot=rot)
    assert Tb[9] / Th[9] == pytest.approx(2 * psi / np.sin(2 * psi), rel=1e-9)


def test_bpm_singular_for_bond_pointing_up(lmp_factory):
    """A bond whose higher-ID end lies exactly +z of the lower-ID end (at
    identity orientations) hits the singular point of bpm/rotational's
    bending/twist decomposition: it loses its twist stiffness entirely (and the
    bending torque on one end); hidem/beam has GJ/L0 there.  A 1e-9 tilt
    restores agreement (test_full_12x12 style, 2e-6)."""
    kt = E / (2 * (1 + NU)) * W**4 / 6 / L0
    for axis, ratio in (((0, 0, 1.0), 0.0), ((1e-9, 0, 1.0), 1.0)):
        axis = np.asarray(axis) / np.linalg.norm(axis)
        (lh, x, q), (lb, _, _) = _both(lmp_factory, axis)
        rot = [-0.5e-3 * axis, 0.5e-3 * axis]
        Th, Tb = _mode(lh, x, q, rot=rot), _mode(lb, x, q, rot=rot)
        assert Th[11] == pytest.approx(-kt * 1e-3, rel=1e-6)
        assert Tb[11] == pytest.approx(ratio * Th[11], rel=1e-6, abs=1e-9 * kt)


def test_reference_orientation_must_be_identity_for_bpm(lmp_factory):
    """Bonds formed between rotated particles: hidem/beam is stress-free
    (body-frame reference), bpm/rotational is not (its reference bond vector
    is in the space frame, compared with the bond seen from particle 2)."""
    q0 = np.array([quat_from_axis_angle([0, 1, 0], 0.2), quat_from_axis_angle([1, 1, 0], 0.1)])
    (lh, x, q), (lb, _, _) = _both(lmp_factory, (1, 0, 0), q0=q0)
    Fh, Fb = _ft(lh), _ft(lb)
    assert np.abs(Fh).max() < 1e-6
    assert np.abs(Fb).max() > 1e5  # ~ Kb * 0.1 rad and Ks * L0 * 0.1


def test_smoothing_scales_forces_by_one_minus_b4(lmp_factory):
    """With bpm's default smoothing, a stretch to half the break strain (B=0.5)
    gives (1 - 0.5^4) of the beam's force (1e-9); `smooth no` gives 1."""
    axis = np.array([1.0, 0, 0])
    lh, x, q = _pair(lmp_factory, "hidem", axis, breakable=True)
    lb, _, _ = _pair(lmp_factory, "bpm", axis, smooth="yes", breakable=True)
    d = 0.5 * EPS_C * L0
    dx = [np.zeros(3), d * axis]
    Fh, Fb = _mode(lh, x, q, dx), _mode(lb, x, q, dx)
    assert Fb[6] / Fh[6] == pytest.approx(1 - 0.5**4, rel=1e-9)


def test_damping_mapping(lmp_factory):
    """Random velocities and angular velocities on an undeformed bond: the
    damping forces and torques agree (1e-9 of the largest) with gnorm=gamma_n,
    gslide=gamma_s, groll=2 gamma_r/L0, gtwist=2 gamma_t."""
    rng = np.random.default_rng(5)
    axis = np.array([1.0, 2.0, -1.0])
    (lh, x, q), (lb, _, _) = _both(lmp_factory, axis, damp=DAMP)
    v, om = rng.normal(size=(2, 3)), rng.normal(size=(2, 3))
    _set(lh, v=v, om=om)
    _set(lb, v=v, om=om)
    Fh, Fb = _ft(lh), _ft(lb)
    assert np.abs(Fh).max() > 1e5
    assert np.abs(Fb - Fh).max() < 1e-9 * np.abs(Fh).max()


@pytest.mark.parametrize(
    "case,expect_h,expect_b",
    [
        ("tension_0.99", 1, 1),
        ("tension_1.01", 0, 0),
        ("bend_1.01", 0, 0),
        ("twist_1.01", 0, 0),
        # bending+twist, each 0.6 of theta_c: angle 0.85 theta_c (beam holds), B-sum 1.2 (bpm breaks)
        ("bend_twist_0.6", 1, 0),
        # compression 1 eps_c plus 1.5 theta_c of bending: bpm's B = -1 + 1.5 < 1 and the beam's
        # signed criterion -1 + 1.5 < 1 (eps_c L0 units): both hold
        ("compress_bend", 1, 1),
    ],
)
def test_break_thresholds(lmp_factory, case, expect_h, expect_b):
    """Break mapping Fcr = EA eps_c, Tcb = Kb theta_c, Tct = Kt theta_c,
    theta_c = eps_c L0/alpha: same for tension/bending/twist alone; different
    (documented) for combined rotation; under compression both hold (the
    signed tension term, as bpm's Fr)."""
    axis = np.array([1.0, 0, 0])
    p = np.array([0, 0, 1.0])
    thc = EPS_C * L0 / ALPHA
    dx = rot = None
    if case.startswith("tension"):
        dx = [np.zeros(3), float(case.split("_")[1]) * EPS_C * L0 * axis]
    elif case == "bend_1.01":
        rot = [np.zeros(3), 1.01 * thc * p]
    elif case == "twist_1.01":
        rot = [np.zeros(3), 1.01 * thc * axis]
    elif case == "bend_twist_0.6":
        rot = [np.zeros(3), 0.6 * thc * (p + axis)]
    else:
        dx = [np.zeros(3), -EPS_C * L0 * axis]
        rot = [np.zeros(3), 1.5 * thc * p]
    res = []
    for style in ("hidem", "bpm"):
        lmp, x, q = _pair(lmp_factory, style, axis, breakable=True)
        _mode(lmp, x, q, dx, rot)
        lmp.command("compute nb all nbond/atom")
        lmp.command("variable nb equal c_nb[1]")
        lmp.command("run 1 post no")  # BPM breaks only in steps, not in setup
        res.append(int(round(lmp.numpy.extract_compute("nb", 1, 1)[_order(lmp)[0]])))
    assert res == [expect_h, expect_b]


def _fcc_c11(lmp_factory, style, n=3, strain=1e-4):
    """C11 of a periodic FCC block (nearest neighbours bonded, d0 = L0) from
    an affine uniaxial x strain: -d(pxx)/d(strain).  By the cubic symmetry the
    affine state is in equilibrium (no net force or torque on any particle),
    so no relaxation is needed."""
    a = float(L0 * np.sqrt(2.0))
    if style == "bpm":
        c = rotational_coefficients(E, NU, W, L0, EPS_C, ALPHA, breakable=False)
        sw = f"special_bonds lj 0 1 1 coul 1 1 1\nbond_style bpm/rotational smooth no break no\n{bpm_bond_coeff(1, c)}"
    else:
        sw = f"special_bonds lj 1 1 1 coul 1 1 1\nbond_style hidem/beam\nbond_coeff 1 {E} {NU} {W} {EPS_C} {ALPHA} break no"  # noqa: E501
    lmp = lmp_factory(f"""
units si
atom_style bpm/sphere
boundary p p p
newton on off
lattice fcc {a!r}
region box block 0 {n} 0 {n} 0 {n}
create_box 1 box bond/types 1 extra/bond/per/atom 14 extra/special/per/atom 60
create_atoms 1 box
set type 1 diameter 1.0
set type 1 density 900
comm_modify vel yes
pair_style zero 1.2
pair_coeff * *
special_bonds lj 0 1 1
bond_style zero
bond_coeff *
create_bonds many all all 1 0.99 1.01
{sw}
thermo_style custom step pxx pyy pzz
run 0 post no
""")
    p0 = lmp.get_thermo("pxx")
    lmp.command(f"change_box all x scale {1 + strain!r} remap units box")
    lmp.command("run 0 post no")
    f = np.array(lmp.numpy.extract_atom("f")[: lmp.extract_global("nlocal")])
    t = np.array(lmp.numpy.extract_atom("torque")[: lmp.extract_global("nlocal")])
    return -(lmp.get_thermo("pxx") - p0) / strain, np.abs(f).max(), np.abs(t).max(), lmp.get_natoms()


def test_fcc_lattice_modulus_agrees(lmp_factory):
    """C11 of a periodic FCC block under a 1e-4 uniaxial x strain: bpm/rotational
    with the mapped coefficients gives hidem/beam's value to 1e-4 (measured
    ratio 1.0000265, i.e. O(strain): the second-order terms differ; the bonds at 45 degrees to x load their shear and
    bending terms, which agree to first order).  The affine state is in
    equilibrium for both (forces and torques below 1e-6 of one bond's axial
    force)."""
    ch, fh, th, n = _fcc_c11(lmp_factory, "hidem")
    cb, fb, tb, _ = _fcc_c11(lmp_factory, "bpm")
    fbond = E * W**2 * 1e-4
    assert max(fh, fb, th, tb) < 1e-6 * fbond
    assert ch > 0
    assert cb / ch == pytest.approx(1.0, abs=1e-4), (cb, ch)
    # bond shear/bending carry 26% of C11 (central springs alone: 2 EA/(L0 a))
    assert ch / (2 * E * W**2 / L0 / (L0 * np.sqrt(2))) == pytest.approx(1.36, abs=0.01)
