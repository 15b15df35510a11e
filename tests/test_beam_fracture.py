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
    return (
        pair_commands(
            (0, 0, 0), (L0, 0, 0), eps_c=EPS_C, alpha=ALPHA, extra=extra, style_args="log breaks.txt log/every 1"
        )
        + f"""
group tip id 2
fix mv tip move linear {v} 0 0
timestep {dt}
compute nb all nbond/atom
compute snb all reduce sum c_nb
thermo_style custom step ebond f_hidem_beam[1] f_hidem_beam[2] f_hidem_beam[3] f_hidem_beam[5] f_hidem_beam[6] c_snb
thermo 1
run {steps}
write_restart broken.restart
write_data broken.data nofix
"""
    )


def test_pure_tension_breaks_at_eps_c_within_one_step(tmp_path):
    """Pulled at constant speed, the bond breaks in the first step whose strain
    exceeds eps_c: eps_c < strain_break <= eps_c + one step's strain increment."""
    v, dt = 0.013, 1e-4  # 1.3e-6 strain per step
    run_lmp(_pull_deck(v, dt, 250), tmp_path)
    rows = _read_breaks(tmp_path / "breaks.txt")
    assert len(rows) == 1
    step, strain, dth, tterm, rterm, dominant = (
        int(rows[0][0]),
        float(rows[0][7]),
        float(rows[0][8]),
        float(rows[0][9]),
        float(rows[0][10]),
        rows[0][12],
    )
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
    """write_data ... nofix (no HidemBeams section, see test_beam_datafile.py)
    leaves type-0 bonds out (LAMMPS's read_data rejects type 0): read back by a
    plain read_data, the broken bond does not come back to life."""
    run_lmp(_pull_deck(0.02, 1e-4, 200), tmp_path)
    text = (tmp_path / "broken.data").read_text()
    assert "0 bonds" in text and "\nBonds" not in text
    assert "break yes rotation angle torsion hidem" in text  # coefficients are kept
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


@pytest.mark.parametrize("extra", ["", "tension positive"])
def test_compression_never_breaks(tmp_path, extra):
    """Compressed to 50 eps_c the bond holds: the signed tension term (the
    default) lowers the criterion, the positive one is 0, and without rotation
    nothing else adds to it."""
    v, dt = -0.02, 1e-4
    run_lmp(_pull_deck(v, dt, 500, extra=extra), tmp_path)  # strain -1e-2
    th = read_thermo((tmp_path / "log.lammps").read_text())[0]
    assert th["f_hidem_beam[1]"][-1] == 0 and th["f_hidem_beam[5]"][-1] == 1
    assert not _read_breaks(tmp_path / "breaks.txt")


def test_break_no_keyword_keeps_bond(tmp_path):
    run_lmp(_pull_deck(0.05, 1e-4, 200, extra="break no"), tmp_path)  # strain 1e-3 = 5 eps_c
    th = read_thermo((tmp_path / "log.lammps").read_text())[0]
    assert th["f_hidem_beam[1]"][-1] == 0 and th["E_bond"][-1] > 0


@pytest.mark.parametrize(
    "axis,mode", [((1, 0, 0), "angle"), ((0, 0, 1), "angle"), ((0, 1, 1), "angle"), ((0, 1, 1), "maxcomp")]
)
def test_pure_rotation_breaks_at_eps_c_L0_over_alpha(lmp_factory, axis, mode):
    """Rotating one end in place (twist about the bond or bending) breaks the bond
    when alpha*|dtheta| first exceeds eps_c*L0, to within one rotation increment.
    With `rotation maxcomp` (HiDEM) |dtheta| is the largest space component of
    the relative rotation vector, so a rotation about (0,1,1) breaks later by sqrt(2)."""
    lmp = lmp_factory(
        pair_commands((0, 0, 0), (L0, 0, 0), eps_c=EPS_C, alpha=ALPHA, extra=f"rotation {mode}")
        + "thermo_style custom step f_hidem_beam[1] f_hidem_beam[3]\nrun 0 post no"
    )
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
        if lmp.extract_fix("hidem_beam", 0, 1, 0) > 0:  # global vector [1]
            broke_at = k
            break
    assert broke_at is not None
    assert (broke_at - 1) * dth <= th_c * (1 + 1e-9) < broke_at * dth
    assert lmp.extract_fix("hidem_beam", 0, 1, 2) == 1  # [3]: rotation-dominated


def _rotate_until_break(lmp, axis, dth, nstep):
    """Turn atom 2 about ``axis`` in steps of ``dth`` (rad, from its current
    orientation), one `run 1` each; the number of the step it broke in, or None."""
    tag = lmp.numpy.extract_atom("id")
    i2 = int(np.nonzero(tag[:2] == 2)[0][0])
    q0 = np.array(lmp.numpy.extract_atom("quat")[i2])
    for k in range(1, nstep + 1):
        Q = lmp.numpy.extract_atom("quat")
        Q[i2, :] = quat_mul(quat_from_axis_angle(axis, k * dth), q0)
        lmp.command("run 1 pre no post no")
        if lmp.extract_fix("hidem_beam", 0, 1, 0) > 0:
            return k
    return None


def _set_length(lmp, length):
    """Put atom 2 at (length, 0, 0), atom 1 staying at the origin."""
    tag = lmp.numpy.extract_atom("id")
    i2 = int(np.nonzero(tag[:2] == 2)[0][0])
    lmp.numpy.extract_atom("x")[i2, :] = (length, 0.0, 0.0)


@pytest.mark.parametrize("delta", [0.5, 1.0])
@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 0, 1)])
@pytest.mark.parametrize("extra,signed", [("", True), ("tension signed", True), ("tension positive", False)])
def test_compressed_beam_breaks_at_more_rotation(lmp_factory, tmp_path, delta, axis, extra, signed):
    """A beam shortened by delta (in eps_c L0), then twisted or bent in small
    steps, breaks when alpha |dtheta| first exceeds (1 + delta) eps_c L0 with
    the signed tension term (the default, HiDEM's), and at eps_c L0 with
    `tension positive` (elongation clipped at 0), to within one increment. The
    log holds the signed (or clipped) tension term and the strain."""
    log = tmp_path / "breaks.txt"
    lmp = lmp_factory(
        pair_commands((0, 0, 0), (L0, 0, 0), eps_c=EPS_C, alpha=ALPHA, extra=extra, style_args=f"log {log} log/every 1")
        + "run 0 post no"
    )
    shorten = delta * EPS_C * L0
    _set_length(lmp, L0 - shorten)
    lmp.command("run 0 post no")
    assert lmp.extract_fix("hidem_beam", 0, 1, 0) == 0  # compression alone: intact
    th_c = (EPS_C * L0 + (shorten if signed else 0.0)) / ALPHA
    nstep = 400
    dth = 1.5 * th_c / nstep
    k = _rotate_until_break(lmp, axis, dth, nstep)
    assert k is not None
    assert (k - 1) * dth <= th_c * (1 + 1e-9) < k * dth
    assert lmp.extract_fix("hidem_beam", 0, 1, 2) == 1  # [3]: rotation-dominated
    lmp.close()
    rows = _read_breaks(log)
    assert len(rows) == 1
    strain, tterm, rterm, dominant = float(rows[0][7]), float(rows[0][9]), float(rows[0][10]), rows[0][12]
    assert strain == pytest.approx(-delta * EPS_C, rel=1e-6)
    assert tterm == (pytest.approx(-delta, rel=1e-6) if signed else 0.0)
    assert tterm + rterm > 1.0 and dominant == "r"


@pytest.mark.parametrize("extra", ["", "tension positive"])
def test_stretched_beam_breaks_at_less_rotation(lmp_factory, extra):
    """A beam stretched by 0.5 eps_c L0 breaks under rotation at
    alpha |dtheta| = 0.5 eps_c L0, with either tension rule."""
    lmp = lmp_factory(pair_commands((0, 0, 0), (L0, 0, 0), eps_c=EPS_C, alpha=ALPHA, extra=extra) + "run 0 post no")
    stretch = 0.5 * EPS_C * L0
    _set_length(lmp, L0 + stretch)
    lmp.command("run 0 post no")
    th_c = (EPS_C * L0 - stretch) / ALPHA
    nstep = 400
    dth = 1.5 * th_c / nstep
    k = _rotate_until_break(lmp, (0, 1, 1), dth, nstep)
    assert k is not None
    assert (k - 1) * dth <= th_c * (1 + 1e-9) < k * dth


def test_tension_mode_in_data_file_and_restart(tmp_path):
    """`tension positive` is written by write_data (and read back) and kept by
    restart files: a compressed, bent beam read back breaks at eps_c L0/alpha."""
    deck = (
        pair_commands((0, 0, 0), (L0, 0, 0), eps_c=EPS_C, alpha=ALPHA, extra="tension positive")
        + """
run 0
write_data pos.data
write_restart pos.restart
"""
    )
    run_lmp(deck, tmp_path)
    assert "torsion hidem tension positive" in (tmp_path / "pos.data").read_text()
    deck = f"""
read_restart pos.restart
set atom 2 x {L0 - EPS_C * L0}
set atom 2 quat 0 0 1 {float(np.degrees(1.001 * EPS_C * L0 / ALPHA))!r}
run 1
print "BREAKS $(f_hidem_beam[1])"
write_data back.data
"""
    proc = run_lmp(deck, tmp_path, name="in.restart")
    assert "BREAKS 1\n" in proc.stdout  # signed would need 2 eps_c L0 of rotation
    assert "tension positive" in (tmp_path / "back.data").read_text()


def _two_pairs_deck(log_args):
    """Two separate beams (atoms 1-2 at y = 0, 3-4 at y = 5), their second ends
    pulled along x at 0.02 and 0.01 m/s: 1-2 breaks at step 101, 3-4 at 201."""
    return f"""
units si
atom_style bpm/sphere
boundary f f f
newton on on
region box block -20 20 -20 20 -20 20
create_box 1 box bond/types 1 extra/bond/per/atom 4 extra/special/per/atom 8
create_atoms 1 single 0.0 0.0 0.0
create_atoms 1 single {L0!r} 0.0 0.0
create_atoms 1 single 0.0 5.0 0.0
create_atoms 1 single {L0!r} 5.0 0.0
set type 1 diameter 1.0
set type 1 density 900.0
comm_modify vel yes
special_bonds lj 0 1 1
bond_style hidem/beam {log_args}
bond_coeff 1 1e9 0.3 0.6 {EPS_C} {ALPHA}
create_bonds single/bond 1 1 2
create_bonds single/bond 1 3 4
special_bonds lj 1 1 1
group tipa id 2
group tipb id 4
fix mva tipa move linear 0.02 0 0
fix mvb tipb move linear 0.01 0 0
timestep 1e-4
thermo_style custom step f_hidem_beam[1]
run 150
write_restart mid.restart
"""


@pytest.mark.parametrize("restyle", [False, True])
def test_break_log_settings_survive_restart(tmp_path, restyle):
    """The break log's settings are in the restart file: a run continued with
    read_restart and no bond_style line appends the later break to the same
    log (each break once). Re-issuing bond_style (a new style: bond_coeff
    again) with another log after read_restart sends the later breaks there."""
    run_lmp(_two_pairs_deck("log breaks.txt log/every 1"), tmp_path)
    rows = _read_breaks(tmp_path / "breaks.txt")
    assert [(r[0], r[2], r[3]) for r in rows] == [("101", "1", "2")]
    cont = (
        """
read_restart mid.restart
"""
        + (f"bond_style hidem/beam log other.txt\nbond_coeff 1 1e9 0.3 0.6 {EPS_C} {ALPHA}\n" if restyle else "")
        + """
fix mvb tipb move linear 0.01 0 0
run 100
print "BREAKS $(f_hidem_beam[1])"
"""
    )
    proc = run_lmp(cont, tmp_path, name="in.cont")
    rows = _read_breaks(tmp_path / "breaks.txt")
    text = (tmp_path / "breaks.txt").read_text()
    assert text.count("# step time") == 1  # one header: appended, not rewritten
    if restyle:
        assert [(r[0], r[2], r[3]) for r in rows] == [("101", "1", "2")]
        other = _read_breaks(tmp_path / "other.txt")
        assert [(r[0], r[2], r[3]) for r in other] == [("201", "3", "4")]
    else:
        assert [(r[0], r[2], r[3]) for r in rows] == [("101", "1", "2"), ("201", "3", "4")]
    assert "BREAKS 2\n" in proc.stdout  # the count came through the restart too


def test_break_log_every_flushes_all_records(tmp_path):
    """Records buffered between flushes (log/every 1000 > run length) are
    written at the end of the run, one line per break."""
    deck = _pull_deck(0.05, 1e-4, 100).replace("log/every 1", "log/every 1000")
    run_lmp(deck, tmp_path)
    assert len(_read_breaks(tmp_path / "breaks.txt")) == 1
