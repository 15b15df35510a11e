"""bond_style hidem/beam: fracture criterion, irreversibility, bookkeeping."""
from __future__ import annotations

import numpy as np
import pytest

from beamutil import pair_commands, quat_from_axis_angle, quat_mul
from conftest import read_thermo, run_lmp

EPS_C = 2e-4
ALPHA = 0.35
L0 = 1.0


def _read_breaks(path):
    rows = [ln.split() for ln in open(path) if ln.strip() and not ln.startswith("#")]
    return rows


def _pull_deck(v, dt, steps, extra=""):
    return pair_commands((0, 0, 0), (L0, 0, 0), eps_c=EPS_C, alpha=ALPHA, extra=extra,
                         style_args="log breaks.txt log/every 1") + f"""
group tip id 2
fix mv tip move linear {v} 0 0
timestep {dt}
compute nb all nbond/atom
compute snb all reduce sum c_nb
thermo_style custom step ebond f_hidem_beam[1] f_hidem_beam[2] f_hidem_beam[3] f_hidem_beam[5] f_hidem_beam[6] c_snb
thermo 1
run {steps}
write_restart broken.restart
write_data broken.data
"""


def test_pure_tension_breaks_at_eps_c_within_one_step(tmp_path):
    """Pulled at constant speed, the bond breaks in the first step whose strain
    exceeds eps_c: eps_c < strain_break <= eps_c + one step's strain increment."""
    v, dt = 0.013, 1e-4                 # 1.3e-6 strain per step
    run_lmp(_pull_deck(v, dt, 250), tmp_path)
    rows = _read_breaks(tmp_path / "breaks.txt")
    assert len(rows) == 1
    step, strain, dth, tterm, rterm, dominant = int(rows[0][0]), float(rows[0][7]), float(rows[0][8]), float(rows[0][9]), float(rows[0][10]), rows[0][12]
    dstrain = v * dt / L0
    assert EPS_C < strain <= EPS_C + dstrain * (1 + 1e-9)
    assert step == int(np.floor(EPS_C / dstrain)) + 1
    assert dth == 0.0 and rterm == 0.0 and dominant == "t" and tterm > 1.0
    th = read_thermo((tmp_path / "log.lammps").read_text())[0]
    k = np.searchsorted(th["Step"], step)
    # intact until the step before, broken (type 0, no energy) from that step on
    assert th["f_hidem_beam[5]"][k - 1] == 1 and th["f_hidem_beam[5]"][k] == 0
    assert th["f_hidem_beam[1]"][-1] == 1 and th["f_hidem_beam[2]"][-1] == 1
    assert th["f_hidem_beam[3]"][-1] == 0
    assert th["E_bond"][k] == 0.0 and th["c_snb"][k] == 0 and th["c_snb"][k - 1] == 2
    # the broken bond is still there, with type 0: it counts in the total
    assert th["f_hidem_beam[6]"][-1] == 1


def test_broken_bond_survives_restart(tmp_path):
    """After read_restart, the broken bond is still type 0 (no energy, nbond 0,
    still counted in the total), the break count is restored and pushing the
    particles back together does not heal it."""
    run_lmp(_pull_deck(0.02, 1e-4, 200), tmp_path)
    deck = f"""
read_restart broken.restart
comm_modify vel yes
bond_coeff 1 1e9 0.3 0.6 {EPS_C} {ALPHA}
group tip id 2
fix mv tip move linear -0.02 0 0
timestep 1e-4
compute nb all nbond/atom
compute snb all reduce sum c_nb
thermo_style custom step ebond f_hidem_beam[1] f_hidem_beam[5] f_hidem_beam[6] c_snb
thermo 50
run 200
"""
    run_lmp(deck, tmp_path, name="in.restart")
    th = read_thermo((tmp_path / "log.lammps").read_text())[0]
    assert np.all(th["f_hidem_beam[1]"] == 1)
    assert np.all(th["f_hidem_beam[5]"] == 0) and np.all(th["f_hidem_beam[6]"] == 1)
    assert np.all(th["E_bond"] == 0) and np.all(th["c_snb"] == 0)


def test_write_data_drops_broken_bond_and_it_stays_broken(tmp_path):
    """write_data leaves type-0 bonds out (LAMMPS's read_data rejects type 0):
    read back, the broken bond does not come back to life."""
    run_lmp(_pull_deck(0.02, 1e-4, 200), tmp_path)
    text = (tmp_path / "broken.data").read_text()
    assert "0 bonds" in text and "\nBonds" not in text
    assert "break yes rotation angle torsion hidem" in text    # coefficients are kept
    deck = """
units si
atom_style bpm/sphere
bond_style hidem/beam
read_data broken.data extra/bond/per/atom 4
comm_modify vel yes
compute nb all nbond/atom
compute snb all reduce sum c_nb
thermo_style custom step ebond c_snb
run 0
"""
    run_lmp(deck, tmp_path, name="in.readback")
    th = read_thermo((tmp_path / "log.lammps").read_text())[0]
    assert th["c_snb"][0] == 0 and th["E_bond"][0] == 0


def test_compression_never_breaks(tmp_path):
    """Compressed to 50 eps_c the bond holds (the criterion uses max(dL, 0))."""
    v, dt = -0.02, 1e-4
    run_lmp(_pull_deck(v, dt, 500), tmp_path)   # strain -1e-2
    th = read_thermo((tmp_path / "log.lammps").read_text())[0]
    assert th["f_hidem_beam[1]"][-1] == 0 and th["f_hidem_beam[5]"][-1] == 1
    assert not _read_breaks(tmp_path / "breaks.txt")


def test_break_no_keyword_keeps_bond(tmp_path):
    run_lmp(_pull_deck(0.05, 1e-4, 200, extra="break no"), tmp_path)   # strain 1e-3 = 5 eps_c
    th = read_thermo((tmp_path / "log.lammps").read_text())[0]
    assert th["f_hidem_beam[1]"][-1] == 0 and th["E_bond"][-1] > 0


@pytest.mark.parametrize("axis,mode", [((1, 0, 0), "angle"), ((0, 0, 1), "angle"),
                                       ((0, 1, 1), "angle"), ((0, 1, 1), "maxcomp")])
def test_pure_rotation_breaks_at_eps_c_L0_over_alpha(lmp_factory, axis, mode):
    """Rotating one end in place (twist about the bond or bending) breaks the bond
    when alpha*|dtheta| first exceeds eps_c*L0, to within one rotation increment.
    With `rotation maxcomp` (HiDEM) |dtheta| is the largest space component of
    the relative rotation vector, so a rotation about (0,1,1) breaks later by sqrt(2)."""
    lmp = lmp_factory(pair_commands((0, 0, 0), (L0, 0, 0), eps_c=EPS_C, alpha=ALPHA,
                                    extra=f"rotation {mode}") +
                      "thermo_style custom step f_hidem_beam[1] f_hidem_beam[3]\nrun 0 post no")
    th_c = EPS_C * L0 / ALPHA
    if mode == "maxcomp" and np.count_nonzero(axis) == 2:
        th_c *= np.sqrt(2.0)
    nstep = 400
    dth = 1.5 * th_c / nstep
    tag = lmp.numpy.extract_atom("id")
    i2 = int(np.nonzero(tag[:2] == 2)[0][0])
    q0 = np.array(lmp.numpy.extract_atom("quat")[i2])
    broke_at = None
    for k in range(1, nstep + 1):
        Q = lmp.numpy.extract_atom("quat")
        Q[i2, :] = quat_mul(quat_from_axis_angle(axis, k * dth), q0)
        lmp.command("run 1 pre no post no")
        if lmp.extract_fix("hidem_beam", 0, 1, 0) > 0:     # global vector [1]
            broke_at = k
            break
    assert broke_at is not None
    assert (broke_at - 1) * dth <= th_c * (1 + 1e-9) < broke_at * dth
    assert lmp.extract_fix("hidem_beam", 0, 1, 2) == 1   # [3]: rotation-dominated


def test_break_log_every_flushes_all_records(tmp_path):
    """Records buffered between flushes (log/every 1000 > run length) are
    written at the end of the run, one line per break."""
    deck = _pull_deck(0.05, 1e-4, 100).replace("log/every 1", "log/every 1000")
    run_lmp(deck, tmp_path)
    assert len(_read_breaks(tmp_path / "breaks.txt")) == 1
