"""bond_style hidem/beam in dynamics: cantilever, energy, newton, MPI, restart."""

from __future__ import annotations

import re

import numpy as np
import pytest
from beamutil import beam_stiffness_global, fcc_commands, pulled_bar_commands
from conftest import read_thermo, run_lmp

from pyhidem.validation import Cantilever


def test_cantilever_tip_deflection(tmp_path):
    """A chain of 10 beams clamped at one end reproduces F L^3/(3EI). Error
    budget: the Euler-Bernoulli element is exact for nodal loads; what is left
    is the co-rotational geometry at a tip deflection of 1e-3 of the length
    ((delta/L)^2 ~ 1e-6) and the damped settling; measured -1.75e-6, allowed
    1e-5."""
    c = Cantilever(n_beams=10)
    proc = run_lmp(c.deck(), tmp_path)
    got = float(re.search(r"TIP_DEFLECTION_M (\S+)", proc.stdout).group(1))
    assert got == pytest.approx(c.expected(), rel=1e-5)


def _cluster_omega_max(lmp, E, nu, w, d0, rho):
    """Exact highest frequency (rad/s) of the linearised cluster."""
    n = lmp.extract_global("nlocal")
    tag = np.array(lmp.numpy.extract_atom("id")[:n])
    x = np.array(lmp.numpy.extract_atom("x")[:n])
    index = {t: k for k, t in enumerate(tag)}
    nb, flat = lmp.gather_bonds()
    bonds = np.array(flat[: 3 * nb]).reshape(-1, 3)
    K = np.zeros((6 * n, 6 * n))
    G = E / (2 * (1 + nu))
    for _, a, b in bonds:
        i, j = index[a], index[b]
        r = x[j] - x[i]
        L = np.linalg.norm(r)
        k = beam_stiffness_global(E, G, w * w, w**4 / 12, w**4 / 6, L, r)
        dofs = np.r_[6 * i : 6 * i + 6, 6 * j : 6 * j + 6]
        K[np.ix_(dofs, dofs)] += k
    m = rho * np.pi * d0**3 / 6
    inertia = 0.4 * m * (d0 / 2) ** 2
    minv = np.tile(np.r_[np.full(3, 1 / np.sqrt(m)), np.full(3, 1 / np.sqrt(inertia))], n)
    lam = np.linalg.eigvalsh(K * minv[:, None] * minv[None, :])
    return np.sqrt(lam.max())


def test_nve_energy_drift_below_1e5_at_0p2_of_stability_limit(lmp_factory, tmp_path):
    """No damping, no breaking: over 1e4 steps at 0.2 of the exact Verlet limit
    2/omega_max of the cluster, total energy (translational + rotational
    kinetic + ebond) drifts by < 1e-5 of itself.

    Verlet's energy *fluctuates* by O((omega dt)^2) (here ~0.5 %, bounded); the
    drift is the secular part: after a 1000-step warm-up that lets the random
    start share its energy among the modes, the mean over the last 2500 steps
    minus the mean over the first 2500 of the 1e4 measured steps."""
    E, nu, d0, rho = 1e9, 0.3, 1.0, 900.0
    w = 0.6 * d0
    lmp = lmp_factory(fcc_commands(2, 2, 2, d0=d0, E=E, nu=nu, extra="break no"))
    omega = _cluster_omega_max(lmp, E, nu, w, d0, rho)
    dt = float(0.2 * 2.0 / omega)
    rng = np.random.default_rng(2)
    n = lmp.extract_global("nlocal")
    v = lmp.numpy.extract_atom("v")
    om = lmp.numpy.extract_atom("omega")
    v[:n] = rng.normal(scale=0.01, size=(n, 3))
    om[:n] = rng.normal(scale=0.01, size=(n, 3))
    out = tmp_path / "etot.txt"
    lmp.commands_string(f"""
fix 1 all nve/bpm/sphere
compute erot all erotate/sphere
variable etot equal ke+c_erot+ebond
timestep {dt!r}
run 1000 post no
fix av all ave/time 1 1 1 v_etot file {out}
run 10000 post no
""")
    e = np.loadtxt(out)[:, 1]
    assert len(e) >= 10000
    drift = abs(e[-2500:].mean() - e[:2500].mean()) / e.mean()
    assert drift < 1e-5, f"relative drift {drift:.2e}"
    assert (e.max() - e.min()) / e.mean() < 1e-2  # fluctuation bounded, no blow-up


def _slab_deck(
    newton,
    extra="break no",
    vel="velocity all create 1e24 4928 loop geom",
    steps=1000,
    dumpname="final.dump",
    boundary="p p f",
    restart_at=None,
):
    deck = fcc_commands(6, 4, 2, d0=1.0, E=1e9, nu=0.0, newton=newton, boundary=boundary, extra=extra)
    deck += f"""
{vel}
fix 1 all nve/bpm/sphere
timestep 1e-4
thermo_style custom step ebond f_hidem_beam[1]
thermo_modify format float %.15g
thermo 100
"""
    if restart_at:
        deck += f"run {restart_at}\nwrite_restart mid.restart\nrun {steps - restart_at}\n"
    else:
        deck += f"run {steps}\n"
    deck += f"write_dump all custom {dumpname} id xu yu zu modify sort id format float %.17g\n"
    return deck


def _read_dump(path):
    lines = open(path).read().splitlines()
    k = lines.index(next(ln for ln in lines if ln.startswith("ITEM: ATOMS")))
    return np.array([[float(v) for v in ln.split()] for ln in lines[k + 1 :]])


def _initial_positions(tmp_path):
    deck = _slab_deck("on", steps=0, dumpname="init.dump")
    run_lmp(deck, tmp_path, name="in.init")
    return _read_dump(tmp_path / "init.dump")


@pytest.mark.mpi
def test_same_trajectory_newton_on_off_1_and_2_ranks(tmp_path):
    """Before any break, newton_bond on/off and 1/2 MPI ranks give the same
    positions to 1e-10 of the largest displacement (periodic in x and y, so
    bonds cross ranks and periodic images)."""
    x0 = _initial_positions(tmp_path)
    results = {}
    for newton in ("on", "off"):
        for np_ in (1, 2):
            name = f"final_{newton}_{np_}.dump"
            run_lmp(_slab_deck(newton, dumpname=name), tmp_path, np_=np_, name=f"in.{newton}{np_}")
            results[(newton, np_)] = _read_dump(tmp_path / name)
    ref = results[("on", 1)]
    assert np.array_equal(ref[:, 0], x0[:, 0])
    disp = np.abs(ref[:, 1:] - x0[:, 1:]).max()
    assert disp > 1e-4  # it did move
    for key, res in results.items():
        err = np.abs(res[:, 1:] - ref[:, 1:]).max() / disp
        assert err < 1e-10, f"{key}: {err:.2e}"


def _first_breaks(path):
    rows = [ln.split() for ln in open(path) if ln.strip() and not ln.startswith("#")]
    assert rows, "no break happened"
    first = min(int(r[0]) for r in rows)
    return first, sorted((int(r[2]), int(r[3])) for r in rows if int(r[0]) == first), len(rows)


@pytest.mark.mpi
def test_cross_rank_break_same_step(tmp_path):
    """A slab stretched by a velocity ramp breaks its first bonds in the same step
    with the same bonds on 1 rank (newton on) and 2 ranks (newton off, where both
    ranks hold a bond across them and must agree); afterwards every atom's
    bond count matches."""
    out = {}
    for newton, np_ in (("on", 1), ("off", 2), ("on", 2)):
        tag = f"{newton}{np_}"
        deck = fcc_commands(8, 3, 2, d0=1.0, E=1e9, nu=0.0, newton=newton, boundary="f f f")
        deck = deck.replace("bond_style hidem/beam", f"bond_style hidem/beam log breaks_{tag}.txt")
        deck += f"""
velocity all ramp vx -0.5 0.5 x 0 11.3137 sum yes
fix 1 all nve/bpm/sphere
timestep 1e-4
compute nb all nbond/atom
run 300
write_dump all custom nb_{tag}.dump id c_nb modify sort id
"""
        run_lmp(deck, tmp_path, np_=np_, name=f"in.{tag}")
        out[tag] = (_first_breaks(tmp_path / f"breaks_{tag}.txt"), _read_dump(tmp_path / f"nb_{tag}.dump"))
    ref_first, ref_nb = out["on1"]
    for tag, (first, nb) in out.items():
        assert first[0] == ref_first[0] and first[1] == ref_first[1], tag
        assert np.array_equal(nb, ref_nb), tag


def test_restart_continuation_reproduces_uninterrupted_run(tmp_path):
    """write_restart mid-run (during the fracture), read_restart and continue:
    positions equal those of the uninterrupted run to 1e-12 and the bonds that
    break after the restart are the same ones, in the same steps."""
    steps = 600
    deck = fcc_commands(6, 3, 2, d0=1.0, E=1e9, nu=0.0, boundary="f f f")
    deck = deck.replace("bond_style hidem/beam", "bond_style hidem/beam log breaks_full.txt log/every 1")
    deck += (
        pulled_bar_commands(0.05)
        + f"""
timestep 1e-4
restart 20 mid.*.restart
thermo_style custom step ebond f_hidem_beam[1]
run {steps}
write_dump all custom full.dump id xu yu zu modify sort id format float %.17g
"""
    )
    run_lmp(deck, tmp_path, name="in.full")
    rows_full = [ln.split()[:4] for ln in open(tmp_path / "breaks_full.txt") if not ln.startswith("#")]
    bsteps = sorted(int(r[0]) for r in rows_full)
    assert len(bsteps) > 10, "the scene must fracture"
    mid = bsteps[len(bsteps) // 2]
    start = 20 * (mid // 20)
    if start >= mid:
        start -= 20
    assert bsteps[0] <= start < bsteps[-1]
    cont = f"""
read_restart mid.{start}.restart
comm_modify vel yes
bond_style hidem/beam log breaks_cont.txt log/every 1
bond_coeff 1 1000000000.0 0.0 0.6 0.0002 0.35
region lend block INF 0.5 INF INF INF INF units box
fix 1 free nve/bpm/sphere
fix 2 lend move linear -0.05 0 0 units box
fix 3 rend move linear 0.05 0 0 units box
timestep 1e-4
thermo_style custom step ebond f_hidem_beam[1]
run {steps - start}
write_dump all custom cont.dump id xu yu zu modify sort id format float %.17g
"""
    run_lmp(cont, tmp_path, name="in.cont")
    full = _read_dump(tmp_path / "full.dump")
    contd = _read_dump(tmp_path / "cont.dump")
    assert np.abs(full - contd).max() < 1e-12 * np.abs(full).max()
    rows_cont = [ln.split()[:4] for ln in open(tmp_path / "breaks_cont.txt") if not ln.startswith("#")]
    after = [r for r in rows_full if int(r[0]) > start]
    assert after and len(after) < len(rows_full)
    assert [(r[0], r[2], r[3]) for r in after] == [(r[0], r[2], r[3]) for r in rows_cont]
    th = read_thermo((tmp_path / "log.lammps").read_text())
    assert th[-1]["f_hidem_beam[1]"][-1] == len(rows_full)


@pytest.mark.parametrize("np_", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_references_follow_atoms_through_migration_and_sorting(tmp_path, np_):
    """Beam references stay attached to their bonds when LAMMPS reorders atoms:
    (a) a slab translating rigidly across the rank boundary, atoms re-sorted
    every 10 steps, carries no beam energy at any time; (b) a vibrating slab
    run, then `run 0` (whose setup re-sorts atoms and rebuilds the ghosts
    without a neighbor build in between) gives the same beam energy before
    and after. A reference attached to the wrong bond shows as a huge energy."""
    deck = fcc_commands(4, 3, 2, d0=1.0, E=1e9, nu=0.0, boundary="f f f", pad=8.0, extra="break no")
    deck += """
atom_modify sort 10 0.4
velocity all set 20.0 5.0 0.0
fix 1 all nve/bpm/sphere
timestep 1e-4
thermo_style custom step ebond
thermo_modify format float %.12g
thermo 50
run 500
run 0
velocity all create 1e23 5531 loop geom
run 300
run 0
run 0
"""
    run_lmp(deck, tmp_path, np_=np_)
    blocks = [b for b in read_thermo((tmp_path / "log.lammps").read_text()) if "E_bond" in b]
    for block in blocks[:2]:
        assert np.abs(block["E_bond"]).max() < 1e-6, block["E_bond"]
    vib, after, again = blocks[2]["E_bond"][-1], blocks[3]["E_bond"][0], blocks[4]["E_bond"][0]
    assert vib > 1.0
    assert after == pytest.approx(vib, rel=1e-9) and again == pytest.approx(vib, rel=1e-9)
