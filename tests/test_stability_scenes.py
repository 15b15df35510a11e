"""Stability of whole scenes (issue #6): a compressed pile-up of broken ice,
extreme stiffness ratios, particles crossing the waterline fast, a short
version of the long floating run, and errors that say what went wrong and
where. Each test is a few seconds; the long run (1e6 steps) is in
bench/bench_longrun.py."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest
from beamutil import fcc_commands, nve_energy_run
from conftest import lammps_error, read_thermo, run_lmp

from pyhidem.deck import write_scene
from pyhidem.launch import LammpsError, run_deck
from pyhidem.scene import preset
from pyhidem.timestep import beam_critical_dt, choose_timestep

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))
from bench_longrun import TOL_M, drift, floating_deck  # noqa: E402

RHO = 900.0
D0 = 1.0
MASS = RHO * np.pi * D0**3 / 6


def _loading_rows(folder: Path) -> dict:
    from pyhidem.dumps import merge_thermo

    cols = ("v_simt", "v_sigy", "v_epsy", "v_damage", "KinEng")
    blocks = [b for b in read_thermo((folder / "log.lammps").read_text()) if all(c in b for c in cols)]
    return {k: np.asarray(v, float) for k, v in merge_thermo(blocks, cols).items()}


@pytest.mark.parametrize("contact_ratio", [1.0, 100.0])
def test_compressed_pile_up(tmp_path, contact_ratio):
    """The tiny sea-ice scene compressed to 4 % strain, far past its total
    fracture (a pile-up of fragments held by contacts), with contacts as stiff
    as the beams and 100x stiffer (the time step follows them): no LAMMPS
    error (lost atoms stop a run: `thermo_modify lost error` is LAMMPS's
    default), every thermo value finite, the damage falls below 0.8 (it did
    break up), and the kinetic energy never exceeds the work the plates did
    (max sigma_y x strain x volume)."""
    scene = preset(
        "sea-ice", "tiny", strain_rate=0.04, strain_max=0.04, contact_E=contact_ratio * 1e9, checkpoints=(0.5,)
    )
    info = write_scene(scene, tmp_path)
    run_deck(None, tmp_path)
    th = _loading_rows(tmp_path)
    for k, v in th.items():
        assert np.all(np.isfinite(v)), k
    assert th["v_epsy"][-1] > 0.035
    assert th["v_damage"][-1] < 0.8  # signed criterion: 0.67 (the slab splits)
    volume = scene.lx * scene.ly * scene.thickness
    work = np.max(np.abs(th["v_sigy"])) * th["v_epsy"][-1] * volume  # J, an upper bound
    assert np.max(th["KinEng"]) < work
    assert "DONE" in (tmp_path / "log.lammps").read_text()
    if contact_ratio > 1:
        dt, bounds, _ = choose_timestep(scene)
        assert min(bounds, key=bounds.get) == "contacts" or dt < bounds["contacts"]
        assert info.dt == dt


def test_two_beam_stiffnesses_1e4_apart(tmp_path):
    """One FCC block, half its beams 1e4x stiffer than the others (E = 1e8 and
    1e12 Pa): at half the predicted step of the stiff beams the motion stays
    bounded over 3000 steps (energy within 2 %), nothing non-finite."""
    E_soft, E_stiff = 1e8, 1e12
    deck = fcc_commands(3, 3, 2, d0=D0, E=E_soft, nu=0.3, boundary="s s s", extra="break no")
    deck = deck.replace("bond/types 1", "bond/types 2")
    a = D0 * np.sqrt(2.0)
    create = f"create_bonds many all all 1 {0.99 * D0} {1.01 * D0}"
    assert create in deck
    deck = deck.replace(
        create,
        f"""region left block INF {1.5 * a} INF INF INF INF units box
group left region left
group right subtract all left
bond_coeff 2 {E_stiff} 0.3 0.6 2e-4 0.35 break no
create_bonds many left left 2 {0.99 * D0} {1.01 * D0}
create_bonds many right all 1 {0.99 * D0} {1.01 * D0}""",
    )
    dt = 0.5 * beam_critical_dt(E_stiff, 0.3, 0.6, D0, MASS, 0.5 * D0, n_bonds=12)
    v = 1e-5 * np.sqrt(E_soft / RHO)
    deck += nve_energy_run(MASS, v, dt, 3000, thermo="v_etot c_pb bonds")
    run_lmp(deck, tmp_path)
    th = read_thermo((tmp_path / "log.lammps").read_text())[-1]
    e = th["v_etot"]
    assert np.all(np.isfinite(e)) and np.all(np.isfinite(th["c_pb"]))
    assert np.abs(e / e[0] - 1).max() < 0.02
    assert th["c_pb"].max() > 0  # the beams do carry energy


def test_slab_crossing_the_waterline_fast(tmp_path):
    """A bonded slab thrown down through the waterline at 30 m/s (each
    particle crosses its own diameter in ~100 steps, the buoyancy rising from
    0 to full within them), then up again: with gravity and buoyancy
    conservative (`fix_modify energy yes`) and water drag dissipative, the total
    energy never rises above its start (0.5 % of the start's kinetic energy
    allowed for the integration), the slab slows down, no atom is lost,
    nothing is non-finite."""
    deck = fcc_commands(4, 4, 2, d0=D0, E=1e9, nu=0.0, boundary="s s s", extra="break no")
    dt = 0.3 * beam_critical_dt(1e9, 0.0, 0.6, D0, MASS, 0.5 * D0, n_bonds=12)
    deck += f"""
displace_atoms all move 0 0 3.0 units box
velocity all set 0 0 -30 units box
fix 1 all nve/bpm/sphere
fix grav all gravity 9.81 vector 0 0 -1
fix_modify grav energy yes
fix float all buoyancy 1025 {RHO} 0.0 9.81 linear 200
fix_modify float energy yes
compute erot all erotate/sphere
compute kin all ke
compute pea all pe
variable etot equal c_kin+c_erot+c_pea
variable zmin equal bound(all,zmin)
timestep {dt!r}
thermo_style custom step atoms v_zmin c_kin v_etot
thermo_modify format float %.12g lost error
thermo 50
run 6000
"""
    run_lmp(deck, tmp_path)
    th = read_thermo((tmp_path / "log.lammps").read_text())[-1]
    for col in ("v_zmin", "c_kin", "v_etot"):
        assert np.all(np.isfinite(th[col])), col
    assert np.all(th["Atoms"] == th["Atoms"][0])
    assert th["v_zmin"].min() < -3.0  # it did go through the waterline
    ke0 = th["c_kin"][0]
    assert np.max(th["v_etot"]) <= th["v_etot"][0] + 5e-3 * ke0
    assert th["c_kin"][-1] < ke0  # buoyancy and drag slowed it


def test_floating_level_does_not_drift_short(tmp_path):
    """The tiny sea-ice scene floating at rest (settled, heave damped, then
    free with fracture on) for 2e4 steps (6.4 s, over one heave period): the
    mean level moves by at most 1 mm (bench_longrun.py runs 1e6 steps), no
    beam breaks, no atom lost, everything finite."""
    deck, info = floating_deck(tmp_path, 20000)
    run_deck(deck, tmp_path, name="in.longrun")
    r = drift((tmp_path / "log.lammps").read_text())
    assert r["finite"] and r["atoms_kept"]
    assert r["breaks"] == 0
    assert abs(r["drift_m"]) <= TOL_M, r
    # it floats at its draft: the centre of mass sits near rho_i/rho_w below mid-thickness
    assert -6.0 < r["z_first_m"] < -2.0


def test_unstable_scene_stops_with_what_and_where(tmp_path):
    """The tiny scene with a time step 5x its stability bound: pyhidem's run
    raises LammpsError quoting the beam style's ERROR, which names the bond
    (its two atom IDs), the step, and the likely cause."""
    dt0, bounds, _ = choose_timestep(preset("sea-ice", "tiny"))
    scene = preset("sea-ice", "tiny", dt=5 * min(bounds.values()))
    write_scene(scene, tmp_path)
    with pytest.raises(LammpsError) as exc:
        run_deck(None, tmp_path)
    msg = str(exc.value)
    assert "Bond hidem/beam" in msg
    assert "bond " in msg and " at step " in msg
    assert "time step" in msg


def test_lost_atoms_stop_the_run(tmp_path):
    """Unbonded particles driven apart at a time step far past the contact
    bound leave a fixed box: the run stops with LAMMPS's 'Lost atoms' error
    (what) and the step it happened at in the thermo (where), not silently."""
    deck = f"""
units si
atom_style bpm/sphere
boundary f f f
region box block -3 3 -3 3 -3 3 units box
create_box 1 box
create_atoms 1 single 0 0 0 units box
create_atoms 1 single 0.5 0 0 units box
set type 1 diameter {D0}
set type 1 density {RHO}
pair_style granular
pair_coeff * * hertz/material 1e9 0.5 0.3 tangential mindlin NULL 1.0 0.4
comm_modify vel yes
fix 1 all nve/bpm/sphere
timestep 1e-2
thermo 1
run 100
"""
    proc = run_lmp(deck, tmp_path, check=False)
    err = lammps_error(proc.stdout + proc.stderr)
    assert proc.returncode != 0 and err is not None
    assert "Lost atoms" in err or "Out of range atoms" in err or "Non-numeric" in err, err


def _first_breaks(folder: Path, n: int = 2) -> list[tuple[int, int, float]]:
    """The first ``n`` breaks of a run: (tag_lo, tag_hi, time since the loading began, s)."""
    from pyhidem.dumps import read_break_log

    deck = (folder / "in.lammps").read_text()
    t_load = float(re.search(r"variable\s+tload equal (\S+)", deck).group(1))
    b = read_break_log(folder / "breaks.txt")[:n]
    return [(int(r["tag_lo"]), int(r["tag_hi"]), float(r["time"]) - t_load) for r in b]


def test_fracture_onset_converges_with_the_time_step_and_the_settling(tmp_path):
    """The tiny sea-ice scene loaded until its first beams break, at the
    presets' time step (0.7 of the beams' bound), at half of it, and with a
    settling twice as long: the same two beams break first, at the same time
    after the loading began within 0.1 % (a step of the time step is 0.07 %
    of it; measured: the same step at half the step, one step earlier after
    the long settling). Until the plates started the loading moving as one in
    y the long settling moved it by 1.25 % (the plates sheared at a rate set
    by the velocities the settling left). Before the edge pressure rose
    smoothly while the ice settled, the first break moved 4.7 % between 0.7
    and 0.1 of the bound, and a different beam broke first after a 2 s
    settling: the ice still rang from the step of its pressure."""
    base = preset("sea-ice", "tiny", strain_max=1.2e-3, checkpoints=(0.5,))
    runs = {
        "default": base,
        "half dt": base.replace(safety=0.35),
        "long settle": base.replace(settle_time=2.0 * base.settle_seconds()),
    }
    first = {}
    for name, scene in runs.items():
        folder = tmp_path / name.replace(" ", "_")
        write_scene(scene, folder)
        run_deck(None, folder)
        first[name] = _first_breaks(folder)
    ref = first["default"]
    assert len(ref) == 2, first
    for name, got in first.items():
        assert [b[:2] for b in got] == [b[:2] for b in ref], (name, first)
        tol = 1e-3
        for (_, _, t), (_, _, t0) in zip(got, ref):
            assert abs(t - t0) <= tol * t0, (name, first)
