"""Tests of ``fix buoyancy`` (exact spherical-cap buoyancy with water / air drag).

Each test checks an analytic result, a conservation law or the upstream
``fix addforce`` + atom-style-variable recipe, with the tolerance of the issue.
Measured errors are printed (``pytest -s``) so they can be reported.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import lammps_error, read_thermo, run_lmp
from scipy.optimize import brentq

RHO_W = 1025.0
RHO_I = 900.0
G = 9.81


# ---------------------------------------------------------------- analytic model


def fraction(s):
    return s * s * (3.0 - 2.0 * s)


def buoyancy_ref(z, R, m, zw, rho_w=RHO_W, rho_i=RHO_I, g=G):
    """Buoyant force (z) and potential energy per particle, numpy."""
    z, R, m = (np.asarray(a, float) for a in (z, R, m))
    h = zw - z + R
    s = np.clip(h / (2.0 * R), 0.0, 1.0)
    mb = rho_w * g * m / rho_i
    F = mb * fraction(s)
    U = np.where(h >= 2.0 * R, mb * (h - R), mb * 2.0 * R * s**3 * (1.0 - 0.5 * s))
    U = np.where(h <= 0.0, 0.0, U)
    return F, U


def equilibrium_s(ratio):
    """Immersion s = h/2R at which the submerged fraction equals ratio."""
    return brentq(lambda s: fraction(s) - ratio, 0.0, 1.0, xtol=1e-15, rtol=1e-15)


def recipe_commands(zw, rho_w=RHO_W, rho_i=RHO_I, g=G, name="af"):
    """The same force from upstream parts: fix addforce + atom-style variables."""
    c = rho_w * g / rho_i
    return f"""
variable bh atom {zw!r}-z+radius
variable bs atom ternary(v_bh<=0.0,0.0,ternary(v_bh>=2.0*radius,1.0,v_bh/(2.0*radius)))
variable bfz atom {c!r}*mass*(v_bs*v_bs*(3.0-2.0*v_bs))
variable bu atom ternary(v_bh<=0.0,0.0,ternary(v_bh>=2.0*radius,{c!r}*mass*(v_bh-radius),&
  {c!r}*mass*2.0*radius*(v_bs*v_bs*v_bs*(1.0-0.5*v_bs))))
fix {name} all addforce 0.0 0.0 v_bfz energy v_bu
"""


def box_commands(style="sphere", zlo=-20.0, zhi=20.0, half=10.0, boundary="p p f"):
    return f"""
units si
atom_style {style}
atom_modify map array
boundary {boundary}
region box block {-half} {half} {-half} {half} {zlo} {zhi}
create_box 1 box
"""


def random_particles(rng, n, zw, half=9.0):
    """Heights spanning the waterline: above, cut by it, fully under."""
    R = rng.uniform(0.2, 1.5, n)
    rho = rng.uniform(500.0, 1200.0, n)
    z = zw + R * rng.uniform(-3.0, 3.0, n)
    z[:4] = zw + R[:4] * np.array([1.0, -1.0, 0.0, 1.0 - 1e-9])  # edges of the cap
    xy = rng.uniform(-half, half, (n, 2))
    lines = []
    for i in range(n):
        lines.append(f"create_atoms 1 single {float(xy[i, 0])!r} {float(xy[i, 1])!r} {float(z[i])!r} units box")
    for i in range(n):
        lines.append(f"set atom {i + 1} diameter {float(2 * R[i])!r} density {float(rho[i])!r}")
    mass = rho * 4.0 / 3.0 * np.pi * R**3
    return "\n".join(lines), z, R, mass


def sorted_by_id(lmp, name):
    ids = lmp.numpy.extract_atom("id")
    nloc = lmp.extract_global("nlocal")
    a = np.array(lmp.numpy.extract_atom(name)[:nloc], copy=True)
    return a[np.argsort(ids[:nloc])]


def fix_vector(lmp, fid, k):
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

    return lmp.extract_fix(fid, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, k)


def fix_scalar(lmp, fid):
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR

    return lmp.extract_fix(fid, LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)


def load_print(path):
    return np.loadtxt(path, comments="#", ndmin=2)


def relerr(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


# ---------------------------------------------------------------- force law


def test_force_energy_and_outputs_match_the_formula(lmp_factory):
    rng = np.random.default_rng(1)
    zw = 0.37
    make, z, R, m = random_particles(rng, 300, zw)
    lmp = lmp_factory(
        box_commands(),
        make,
        f"""
fix b all buoyancy {RHO_W} {RHO_I} {zw} {G}
fix_modify b energy yes
run 0
""",
    )
    f = sorted_by_id(lmp, "f")
    F, U = buoyancy_ref(z, R, m, zw)
    err_f = relerr(f[:, 2], F)
    assert np.all(f[:, :2] == 0.0)
    assert err_f < 1e-13
    # exactly zero above the water, exactly the full force below
    assert np.all(f[z - R > zw + 1e-12, 2] == 0.0)
    full = z + R <= zw
    np.testing.assert_allclose(f[full, 2], RHO_W * G * m[full] / RHO_I, rtol=1e-15)
    e = fix_scalar(lmp, "b")
    assert abs(e - U.sum()) <= 1e-12 * np.abs(U).sum()
    frac = F / (RHO_W * G * m / RHO_I)
    assert abs(fix_vector(lmp, "b", 0) - F.sum()) <= 1e-12 * F.sum()
    vsub = np.sum(frac * m / RHO_I)
    assert abs(fix_vector(lmp, "b", 1) - vsub) <= 1e-12 * vsub
    assert fix_vector(lmp, "b", 2) == np.count_nonzero(zw - z + R > 0)
    assert fix_vector(lmp, "b", 6) == zw
    # pe includes the buoyancy energy with fix_modify energy yes
    assert abs(lmp.get_thermo("pe") - U.sum()) <= 1e-12 * np.abs(U).sum()
    print(f"\nforce vs formula: max rel err {err_f:.2e}")


def test_force_is_minus_energy_gradient(lmp_factory):
    """F = -dU/dz across the cap, at both cap edges and fully submerged."""
    lmp = lmp_factory(
        box_commands(),
        """
create_atoms 1 single 0 0 0 units box
set atom 1 diameter 1.0 density 900
fix b all buoyancy 1025 900 0.0 9.81
""",
    )
    dz = 1e-5
    worst = 0.0
    for z in [0.6, 0.5 - 1e-3, 0.3, 0.0, -0.2, -0.5 + 1e-3, -0.8]:
        e = []
        for zz in (z - dz, z + dz):
            lmp.command(f"set atom 1 z {zz!r}")
            lmp.command("run 0")
            e.append(fix_scalar(lmp, "b"))
        lmp.command(f"set atom 1 z {z!r}")
        lmp.command("run 0")
        fz = sorted_by_id(lmp, "f")[0, 2]
        fd = -(e[1] - e[0]) / (2 * dz)
        scale = RHO_W * G * (math.pi / 6.0)
        worst = max(worst, abs(fd - fz) / scale)
    assert worst < 1e-7
    print(f"\n-dU/dz vs F: max err {worst:.1e} of the full buoyant force")


def test_same_force_as_addforce_recipe(lmp_factory):
    rng = np.random.default_rng(2)
    zw = -0.21
    make, z, R, m = random_particles(rng, 300, zw)
    lmp = lmp_factory(
        box_commands(),
        make,
        f"""
fix b all buoyancy {RHO_W} {RHO_I} {zw} {G}
fix_modify b energy yes
run 0
""",
    )
    f1 = sorted_by_id(lmp, "f")
    e1 = fix_scalar(lmp, "b")
    lmp.commands_string("unfix b\n" + recipe_commands(zw) + "fix_modify af energy yes\nrun 0\n")
    f2 = sorted_by_id(lmp, "f")
    e2 = fix_scalar(lmp, "af")
    err = relerr(f1, f2)
    assert err < 1e-12
    assert abs(e1 - e2) <= 1e-12 * abs(e2)
    print(f"\nfix vs addforce recipe: max rel force diff {err:.2e}, energy {abs(e1 - e2) / abs(e2):.2e}")


def test_level_variable(lmp_factory):
    """An equal-style water level (tide + swell) is evaluated every step."""
    rng = np.random.default_rng(3)
    make, z, R, m = random_particles(rng, 100, 0.0)
    lmp = lmp_factory(
        box_commands(),
        make,
        """
variable zw equal 0.4*sin(2*PI*time/7.0)+0.1*cos(2*PI*time/1.3)
fix b all buoyancy 1025 900 0.0 9.81 level v_zw
timestep 0.01
run 123
""",
    )
    t = 123 * 0.01
    zw = 0.4 * math.sin(2 * math.pi * t / 7.0) + 0.1 * math.cos(2 * math.pi * t / 1.3)
    F, _ = buoyancy_ref(z, R, m, zw)
    f = sorted_by_id(lmp, "f")
    assert relerr(f[:, 2], F) < 1e-13
    assert abs(fix_vector(lmp, "b", 6) - zw) < 1e-15
    # z_w given directly as v_name works the same
    lmp.commands_string("unfix b\nfix b all buoyancy 1025 900 v_zw 9.81\nrun 0")
    assert relerr(sorted_by_id(lmp, "f")[:, 2], F) < 1e-13


# ---------------------------------------------------------------- physics


def sphere_deck(z0, extra="", R=0.5, rho_set=900.0, dt=1e-3, zlo=-20.0, zhi=20.0):
    return (
        box_commands(zlo=zlo, zhi=zhi)
        + f"""
create_atoms 1 single 0 0 {z0!r} units box
set atom 1 diameter {2 * R!r} density {rho_set!r}
fix nve all nve/sphere
fix g all gravity {G} vector 0 0 -1
timestep {dt}
{extra}
"""
    )


def test_free_sphere_settles_at_density_ratio(lmp_factory):
    """Damped, a free sphere floats with submerged volume fraction rho_i/rho_w.
    Here m = 700 * sphere volume but rho_i = 900: V = m/rho_i, not the sphere."""
    R, rho_set = 0.5, 700.0
    Vs = 4.0 / 3.0 * math.pi * R**3
    m = rho_set * Vs
    V = m / RHO_I
    ratio = RHO_I / RHO_W
    s = equilibrium_s(ratio)
    a2 = R * R - (2 * R * s - R) ** 2
    k = RHO_W * G * (V / Vs) * math.pi * a2
    c_crit = 2.0 * math.sqrt(k * m)
    c_lin = c_crit / (ratio * math.pi * R * R)
    lmp = lmp_factory(
        sphere_deck(
            R + 0.2,
            R=R,
            rho_set=rho_set,
            extra=f"""
fix b all buoyancy {RHO_W} {RHO_I} 0.0 {G} linear {c_lin!r}
run 12000
""",
        )
    )
    frac = fix_vector(lmp, "b", 1) / V
    z = sorted_by_id(lmp, "x")[0, 2]
    z_eq = R - 2 * R * s
    err = abs(frac - ratio)
    assert err < 1e-6
    assert abs(z - z_eq) < 1e-6 * R
    print(f"\nsettled fraction {frac:.10f} vs {ratio:.10f}: err {err:.1e}; z err {abs(z - z_eq):.1e} m")


def test_minimize_floats_at_density_ratio(lmp_factory):
    """Minimization (no drag in min_post_force) finds the same equilibrium."""
    lmp = lmp_factory(
        box_commands(),
        f"""
create_atoms 1 single 0 0 0.3 units box
set atom 1 diameter 1.0 density 900
variable gz atom -mass*{G}
variable ge atom mass*{G}*z
fix g all addforce 0 0 v_gz energy v_ge
fix_modify g energy yes
fix b all buoyancy {RHO_W} {RHO_I} 0.0 {G} linear 100
fix_modify b energy yes
minimize 0 1e-10 1000 10000
""",
    )
    frac = fix_vector(lmp, "b", 1) / (math.pi / 6.0)
    assert abs(frac - RHO_I / RHO_W) < 1e-9


def slab_commands(nx, ny, nz, d0=1.0, z_bottom=-3.3, E=1e8, c_lin=3000.0, extra=""):
    """Periodic FCC slab of 2*nz (100) layers, nearest neighbours joined by
    hidem/beam (no breaking); each particle stands for the FCC volume d0^3/sqrt2."""
    a = d0 * math.sqrt(2.0)
    rho_set = RHO_I * (d0**3 / math.sqrt(2.0)) / (math.pi / 6.0 * d0**3)
    return f"""
units si
atom_style bpm/sphere
atom_modify map array
boundary p p f
newton on on
lattice fcc {a!r}
region box block 0 {nx} 0 {ny} -8 8
region ice block 0 {nx} 0 {ny} 0 {nz - 0.01}
create_box 1 box bond/types 1 extra/bond/per/atom 14 extra/special/per/atom 60
create_atoms 1 region ice
set type 1 diameter {d0}
set type 1 density {rho_set!r}
displace_atoms all move 0 0 {z_bottom} units box
comm_modify vel yes
special_bonds lj 0 1 1
bond_style hidem/beam
bond_coeff 1 {E} 0.0 {0.6 * d0} 2e-4 0.35 damp 2e4 2e4 2e3 2e3 break no
pair_style zero {1.2 * d0}
pair_coeff * *
create_bonds many all all 1 {0.99 * d0} {1.01 * d0}
special_bonds lj 1 1 1
fix nve all nve/bpm/sphere
fix g all gravity {G} vector 0 0 -1
fix b all buoyancy {RHO_W} {RHO_I} 0.0 {G} linear {c_lin}
{extra}
"""


def test_bonded_slab_draft(lmp_factory):
    """A bonded FCC slab of thickness H floats with draft rho_i/rho_w*H. Error
    budget: H is taken from the layers' mean spacing (the slab's compression
    under its own weight and buoyancy, E = 1e8 Pa, is ~1e-4 of it), the heave
    is damped out (velocities < 1e-6 m/s); measured 0.105 %, allowed 0.3 %."""
    d0, nlayers = 1.0, 6
    lmp = lmp_factory(
        slab_commands(2, 2, nlayers // 2, d0=d0, z_bottom=-3.3),
        """
timestep 5e-4
run 20000
""",
    )
    x = sorted_by_id(lmp, "x")
    v = sorted_by_id(lmp, "v")
    zs = np.sort(x[:, 2])
    npl = len(zs) // nlayers
    layers = zs.reshape(nlayers, npl).mean(axis=1)
    spacing = (layers[-1] - layers[0]) / (nlayers - 1)
    H = nlayers * spacing
    bottom = layers[0] - 0.5 * spacing
    draft = 0.0 - bottom
    target = RHO_I / RHO_W * H
    err = abs(draft - target) / target
    assert np.max(np.abs(v)) < 1e-6
    assert abs(spacing - d0 / math.sqrt(2)) < 0.01 * d0
    assert err < 0.003
    print(f"\nslab draft {draft:.5f} m vs rho_i/rho_w*H = {target:.5f} m (H = {H:.5f}): err {100 * err:.3f} %")


def test_heave_period_small_oscillation(lmp_factory, tmp_path):
    """Period of small heave = 2 pi sqrt(m / (rho_w g (V/Vs) pi a^2)), a = waterplane radius."""
    R, rho_set = 0.5, 800.0
    Vs = 4.0 / 3.0 * math.pi * R**3
    m = rho_set * Vs
    V = m / RHO_I
    s = equilibrium_s(RHO_I / RHO_W)
    z_eq = R - 2 * R * s
    a2 = R * R - (z_eq - 0.0) ** 2
    k = RHO_W * G * (V / Vs) * math.pi * a2
    T = 2 * math.pi * math.sqrt(m / k)
    dt = 5e-4
    nsteps = int(6 * T / dt)
    out = tmp_path / "z.txt"
    lmp_factory(
        sphere_deck(
            z_eq + 0.002 * R,
            R=R,
            rho_set=rho_set,
            dt=dt,
            extra=f"""
fix b all buoyancy {RHO_W} {RHO_I} 0.0 {G}
fix p all print 1 "$(time:%.10g) $(z[1]:%.17g)" file {out} screen no
run {nsteps}
""",
        )
    )
    t, z = load_print(out).T
    y = z - z_eq
    # upward zero crossings, linearly interpolated
    idx = np.where((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    assert len(tc) >= 4
    T_meas = np.mean(np.diff(tc))
    err = abs(T_meas - T) / T
    assert err < 0.02
    print(f"\nheave period {T_meas:.6f} s vs linear theory {T:.6f} s: err {100 * err:.3f} %")


def test_energy_conserved_bobbing_through_waterline(lmp_factory, tmp_path):
    """No drag: kinetic + gravity + buoyancy energy is conserved over 1e4 steps
    while the sphere drops in, goes fully under, and jumps out again."""
    R, rho = 0.5, 500.0  # light ice, so that a dive stays short
    out = tmp_path / "e.txt"
    lmp_factory(
        sphere_deck(
            R + 0.5,
            R=R,
            rho_set=rho,
            dt=2.5e-4,
            extra=f"""
fix b all buoyancy {RHO_W} {rho} 0.0 {G}
fix_modify g energy yes
fix_modify b energy yes
compute ke all ke
fix p all print 10 "$(step) $(c_ke:%.17g) $(pe:%.17g) $(z[1]:%.17g) $(f_b[3]:%.17g)" file {out} screen no
run 10000
""",
        )
    )
    step, ke, pe, z, nwet = load_print(out).T
    et = ke + pe
    scale = ke.max()  # the energy that is exchanged
    drift = np.max(np.abs(et - et[0])) / scale
    rel_total = np.max(np.abs(et - et[0])) / abs(et[0])
    end = abs(et[-1] - et[0]) / scale
    assert np.any(z - R > 0.4) and np.any(z + R < 0.0)  # well out, and fully under
    assert np.count_nonzero(np.diff(nwet) != 0) >= 3  # in, out, in again
    assert drift < 1e-6 and rel_total < 1e-6
    print(f"\nenergy over 1e4 steps: max deviation {drift:.2e} of max KE ({rel_total:.2e} of |E|), end-start {end:.1e}")


def neutral_deck(extra, dt=1e-3, R=0.5):
    """A neutrally buoyant sphere (rho_i = rho_w) fully under water: no net vertical force."""
    return sphere_deck(-5.0, R=R, rho_set=RHO_W, dt=dt, extra=extra)


def test_linear_drag_decay_rate(lmp_factory, tmp_path):
    R = 0.5
    m = RHO_W * 4 / 3 * math.pi * R**3
    A = math.pi * R * R
    gamma = 2.0
    c_lin = gamma * m / A
    out = tmp_path / "v.txt"
    lmp_factory(
        neutral_deck(f"""
velocity all set 1.5 -0.5 0.0 units box
fix b all buoyancy {RHO_W} {RHO_W} 0.0 {G} linear {c_lin!r}
fix p all print 100 "$(time:%.10g) $(vx[1]:%.17g) $(vy[1]:%.17g) $(vz[1]:%.17g)" file {out} screen no
run 2000
""")
    )
    t, vx, vy, vz = load_print(out).T
    sel = t > 0
    rate = -np.log(vx[sel] / 1.5) / t[sel]
    err = np.max(np.abs(rate - gamma)) / gamma
    assert err < 0.01
    assert np.max(np.abs(vz)) < 1e-9
    np.testing.assert_allclose(vy / vx, -0.5 / 1.5, rtol=1e-9)
    print(f"\nlinear drag decay rate err {100 * err:.4f} %")


def test_quadratic_drag(lmp_factory, tmp_path):
    R, Cd, v0 = 0.5, 0.8, 2.0
    m = RHO_W * 4 / 3 * math.pi * R**3
    A = math.pi * R * R
    beta = 0.5 * RHO_W * Cd * A / m
    out = tmp_path / "v.txt"
    lmp_factory(
        neutral_deck(f"""
velocity all set {v0} 0.0 0.0 units box
fix b all buoyancy {RHO_W} {RHO_W} 0.0 {G} quadratic {Cd}
fix p all print 100 "$(time:%.10g) $(vx[1]:%.17g)" file {out} screen no
run 3000
""")
    )
    t, vx = load_print(out).T
    ref = v0 / (1 + beta * v0 * t)
    err = np.max(np.abs(vx - ref) / ref)
    assert err < 0.01
    print(f"\nquadratic drag v(t) err {100 * err:.4f} %")


def test_rotational_drag(lmp_factory, tmp_path):
    """Linear: I dw/dt = -c A R^2 w (I = 0.4 m R^2); quadratic: -1/2 rho Cd A R^3 |w| w."""
    R = 0.5
    m = RHO_W * 4 / 3 * math.pi * R**3
    A = math.pi * R * R
    c_lin, Cd, w0, fac = 300.0, 0.6, 3.0, 0.7
    out = tmp_path / "w.txt"
    lmp_factory(
        neutral_deck(f"""
velocity all set 0 0 0 units box
set atom 1 omega 0.0 {w0} 0.0
compute w all property/atom omegay
compute wy all reduce sum c_w
fix b all buoyancy {RHO_W} {RHO_W} 0.0 {G} linear {c_lin} rotation {fac}
fix p all print 100 "$(time:%.10g) $(c_wy:%.17g)" file {out} screen no
run 2000
unfix b
unfix p
set atom 1 omega 0.0 {w0} 0.0
fix b all buoyancy {RHO_W} {RHO_W} 0.0 {G} quadratic {Cd}
fix p all print 100 "$(time:%.10g) $(c_wy:%.17g)" append {out} screen no
run 2000
""")
    )
    data = load_print(out)
    lin, quad = data[:21], data[21:]
    I = 0.4 * m * R * R
    gam = fac * c_lin * A * R * R / I
    t = lin[1:, 0]
    err_l = np.max(np.abs(-np.log(lin[1:, 1] / w0) / t - gam)) / gam
    beta = 0.5 * RHO_W * Cd * A * R**3 / I
    t0 = quad[0, 0]
    ref = w0 / (1 + beta * w0 * (quad[:, 0] - t0))
    err_q = np.max(np.abs(quad[:, 1] - ref) / ref)
    assert err_l < 0.01 and err_q < 0.01
    print(f"\nrotational drag: linear rate err {100 * err_l:.4f} %, quadratic err {100 * err_q:.4f} %")


def test_air_drag_only_above_water(lmp_factory, tmp_path):
    R = 0.5
    m = 900 * 4 / 3 * math.pi * R**3
    A = math.pi * R * R
    a_lin, Cd, rho_a = 50.0, 1.0, 1.2
    out = tmp_path / "v.txt"
    # no gravity: a sphere 3 m above the water, water drag on (must not act)
    lmp_factory(
        box_commands()
        + f"""
create_atoms 1 single 0 0 3.0 units box
set atom 1 diameter {2 * R} density 900
fix nve all nve/sphere
timestep 1e-3
velocity all set 2.0 0 0 units box
fix b all buoyancy {RHO_W} {RHO_I} 0.0 {G} linear 1e5 air/linear {a_lin} air/quadratic {Cd} {rho_a} wind 0.5 0.0
fix p all print 100 "$(time:%.10g) $(vx[1]:%.17g) $(f_b[4]:%.17g)" file {out} screen no
run 2000
"""
    )
    t, vx, fdx = load_print(out).T
    # dv/dt = -(a_lin A + 1/2 rho_a Cd A |u|) u / m, u = v - 0.5: integrate the ODE
    from scipy.integrate import solve_ivp

    sol = solve_ivp(
        lambda _, u: -(a_lin * A + 0.5 * rho_a * Cd * A * abs(u)) * u / m,
        (0, t[-1]),
        [1.5],
        t_eval=t,
        rtol=1e-12,
        atol=1e-14,
    )
    ref = sol.y[0] + 0.5
    err = np.max(np.abs(vx - ref) / np.abs(ref - 0.5 + 1e-300).max())
    assert err < 0.01
    assert fdx[0] < 0 and np.all(np.isfinite(fdx))
    print(f"\nair drag err {100 * err:.4f} % of the initial relative speed")


def test_current_drags_floating_particle(lmp_factory, tmp_path):
    """A floating sphere at rest in a current (0.3, -0.2) is dragged up to the
    current: v - u decays as exp(-c f A t / m), f = rho_i/rho_w the floating fraction."""
    R = 0.5
    m = RHO_I * 4 / 3 * math.pi * R**3
    A = math.pi * R * R
    ratio = RHO_I / RHO_W
    s = equilibrium_s(ratio)
    z_eq = R - 2 * R * s
    c_lin = 1.0 * m / (ratio * A)  # rate 1/s
    out = tmp_path / "v.txt"
    lmp_factory(
        sphere_deck(
            z_eq,
            R=R,
            extra=f"""
fix b all buoyancy {RHO_W} {RHO_I} 0.0 {G} linear {c_lin!r} current 0.3 -0.2
fix p all print 100 "$(time:%.10g) $(vx[1]:%.17g) $(vy[1]:%.17g) $(z[1]:%.17g)" file {out} screen no
run 12000
""",
        )
    )
    t, vx, vy, z = load_print(out).T
    ref = 1.0 - np.exp(-t)
    err = max(np.max(np.abs(vx / 0.3 - ref)), np.max(np.abs(vy / -0.2 - ref)))
    assert err < 0.01
    assert abs(vx[-1] - 0.3) < 1e-5 and abs(vy[-1] + 0.2) < 1e-5
    assert np.max(np.abs(z - z_eq)) < 1e-6
    print(f"\ncurrent: approach err {100 * err:.4f} % of the current; final v = ({vx[-1]:.8f}, {vy[-1]:.8f})")


# ---------------------------------------------------------------- parallel, restart


def mixed_deck(tail, seed=7, n=400):
    """Many spheres near the waterline with velocities and spins, all keywords on."""
    rng = np.random.default_rng(seed)
    make, _, _, _ = random_particles(rng, n, 0.1)
    return (
        box_commands()
        + make
        + f"""
variable vx atom 0.8*sin(12.9898*id+{seed})
variable vy atom 0.8*cos(78.233*id)
variable vz atom 0.5*sin(4.1*id*id)
velocity all set v_vx v_vy v_vz units box
set group all omega 0.3 -0.2 0.5
variable zw equal 0.1+0.2*sin(time)
fix nve all nve/sphere
fix g all gravity {G} vector 0 0 -1
fix b all buoyancy {RHO_W} {RHO_I} 0.0 {G} level v_zw linear 200 quadratic 0.5 current 0.2 0.1 &
  air/linear 2 air/quadratic 1.0 1.2 wind -3 1
fix_modify b energy yes
thermo_style custom step pe f_b f_b[1] f_b[2] f_b[3] f_b[4] f_b[5] f_b[6]
thermo_modify format float %.17g
thermo 50
timestep 1e-3
"""
        + tail
    )


def read_dump(path):
    lines = Path(path).read_text().splitlines()
    i = lines.index(next(l for l in lines if l.startswith("ITEM: ATOMS")))
    a = np.array([[float(v) for v in l.split()] for l in lines[i + 1 :]])
    return a[np.argsort(a[:, 0])]


@pytest.mark.mpi
def test_same_forces_on_1_and_2_ranks(tmp_path):
    tail = """
run 100
dump d all custom 1 forces.dump id x y z fx fy fz tqx tqy tqz
dump_modify d format float %.17g sort id
run 0
"""
    res = {}
    for np_ in (1, 2):
        wd = tmp_path / f"np{np_}"
        wd.mkdir()
        run_lmp(mixed_deck(tail), wd, np_=np_)
        log = (wd / "log.lammps").read_text()
        assert f"on {np_} procs for 100 steps with 400 atoms" in log
        res[np_] = (read_dump(wd / "forces.dump"), read_thermo(log)[-1])
    d1, d2 = res[1][0], res[2][0]
    err = relerr(d2[:, 4:], d1[:, 4:])
    assert d1.shape == d2.shape and err < 1e-12
    for col in ("PotEng", "f_b", "f_b[1]", "f_b[2]", "f_b[3]"):
        a, b = res[1][1][col][-1], res[2][1][col][-1]
        assert abs(a - b) <= 1e-12 * max(abs(a), 1.0), col
    print(f"\n1 vs 2 ranks: max rel force/torque diff {err:.1e}")


def test_restart_continuation_exact(tmp_path):
    dump = """
dump d all custom 100 {name} id x y z vx vy vz fx fy fz omegax omegay omegaz
dump_modify d format float %.17g sort id
"""
    run_lmp(
        mixed_deck("run 100\nwrite_restart mid.restart\n" + dump.format(name="a.dump") + "run 100\n"),
        tmp_path,
        name="in.a",
    )
    restart = (
        f"""
units si
read_restart mid.restart
variable zw equal 0.1+0.2*sin(time)
fix nve all nve/sphere
fix g all gravity {G} vector 0 0 -1
fix b all buoyancy {RHO_W} {RHO_I} 0.0 {G} level v_zw linear 200 quadratic 0.5 current 0.2 0.1 &
  air/linear 2 air/quadratic 1.0 1.2 wind -3 1
timestep 1e-3
"""
        + dump.format(name="b.dump")
        + "run 100\n"
    )
    run_lmp(restart, tmp_path, name="in.b")

    def last(path):
        txt = Path(path).read_text().split("ITEM: TIMESTEP")[-1]
        assert txt.split()[0] == "200"
        p = tmp_path / (Path(path).name + ".last")
        p.write_text("ITEM: TIMESTEP" + txt)
        return read_dump(p)

    a, b = last(tmp_path / "a.dump"), last(tmp_path / "b.dump")
    assert a.shape == b.shape == (400, 13)
    diff = np.max(np.abs(a - b))
    assert diff == 0.0, diff


# ---------------------------------------------------------------- input checking

GOOD = "fix b all buoyancy 1025 900 0.0 9.81"


@pytest.mark.parametrize(
    "fixline, style, expect",
    [
        ("fix b all buoyancy 0 900 0.0 9.81", "sphere", "rho_w"),
        ("fix b all buoyancy 1025 -900 0.0 9.81", "sphere", "rho_i"),
        ("fix b all buoyancy 1025 900 0.0 0", "sphere", "g (gravity)"),
        ("fix b all buoyancy 1025 900 0.0 9.81 wobble 1", "sphere", "wobble"),
        ("fix b all buoyancy 1025 900 0.0 9.81 linear -1", "sphere", "linear"),
        ("fix b all buoyancy 1025 900 0.0 9.81 air/quadratic 1.0", "sphere", "air/quadratic"),
        ("fix b all buoyancy 1025 900 0.0 9.81 level 3.0", "sphere", "level"),
        ("fix b all buoyancy 1025 900 0.0 9.81 level v_nope\nrun 0", "sphere", "nope"),
        ("variable a atom z\nfix b all buoyancy 1025 900 0.0 9.81 level v_a\nrun 0", "sphere", "equal-style"),
        ("fix b all buoyancy 1025 900 0.0", "sphere", "rho_w rho_i z_w g"),
        (GOOD, "atomic", "radius and mass"),
    ],
)
def test_bad_input_names_the_argument(tmp_path, fixline, style, expect):
    deck = box_commands(style=style) + "create_atoms 1 single 0 0 0 units box\n"
    if style == "atomic":
        deck += "mass 1 1.0\n"
    deck += fixline + "\n"
    proc = run_lmp(deck, tmp_path, check=False)
    err = lammps_error(proc.stdout + proc.stderr)
    assert err is not None, proc.stdout[-2000:]
    assert expect in err, err


def test_sinking_ice_warns_but_runs(tmp_path):
    deck = sphere_deck(0.0) + "fix b all buoyancy 1025 1100 0.0 9.81\nrun 10\n"
    proc = run_lmp(deck, tmp_path)
    out = proc.stdout
    assert re.search(r"WARNING: Fix buoyancy rho_i = 1100 >= rho_w = 1025", out), out[-2000:]
    assert lammps_error(out) is None
