"""bond_style hidem/beam in data files: the beams' reference state and the broken
beams written by ``write_data`` (section HidemBeams of the internal fix) and read
back with ``read_data ... add merge fix hidem_beam hidem/beam HidemBeams``.

The reference is the restart file: a fracturing bar continued from a data file
written at the same step as a restart file must have the same forces (to 1e-10
of the largest) and the same later breaks as the one continued from the restart
(the Open MPI LAMMPS 4Feb2025 side of it is in test_openmpi.py)."""

from __future__ import annotations

import numpy as np
import pytest
from beamutil import (
    BAR_WRITE_STEP,
    bar_continue_deck,
    bar_write_deck,
    continuation_difference,
    pair_commands,
)
from conftest import lammps_error, read_thermo, run_lmp

from pyhidem.datafile import read_data

# rounding of the frames' round trip (body frame -> space-frame quaternion ->
# body frame) and of a different summation order: measured 1e-12 (forces),
# 4e-12 (torques); a lost reference would give differences of order 1
TOL = 1e-10


def _qaxis1(q: np.ndarray) -> np.ndarray:
    """First column of the rotation matrix of each unit quaternion (w, x, y, z)."""
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], axis=-1)


@pytest.fixture(scope="module")
def bar(tmp_path_factory):
    """The bar loaded to step 700 (newton_bond on), its restart continuation."""
    root = tmp_path_factory.mktemp("bar")
    run_lmp(bar_write_deck("on"), root / "", name="in.write")
    (root / "restart").mkdir()
    run_lmp(bar_continue_deck("restart", "../mid.restart"), root / "restart", name="in.continue")
    return root


def test_section_holds_every_beam_with_its_state(bar):
    """Header and section as the doc page says: every beam once, the broken ones
    with type 0 (and only those missing from Bonds), the break counts of the
    run, rest lengths of the lattice (d0 = 1 m, to rounding), unit frames."""
    d = read_data(bar / "mid.data")
    th = read_thermo((bar / "log.lammps").read_text())[-1]
    n_breaks = int(th["f_hidem_beam[1]"][-1])
    assert d.timestep == BAR_WRITE_STEP and 10 < n_breaks < 100
    assert len(d.beams) == 598 and d.breaks[0] == n_breaks and sum(d.breaks[1:]) == n_breaks
    broken = d.beam_types == 0
    assert broken.sum() == n_breaks and len(d.bonds) == 598 - n_breaks
    intact_pairs = {tuple(p) for p in d.beams[~broken]}
    assert intact_pairs == {tuple(p) for p in d.bonds}  # atom1 is the Bonds line's first atom
    assert np.allclose(d.rest_length, 1.0, atol=1e-12)
    assert np.allclose(np.linalg.norm(d.frames, axis=2), 1.0, atol=1e-15)
    assert np.all(d.frames[broken] == [1.0, 0.0, 0.0, 0.0])


def test_frames_are_the_chord_when_the_beams_form(tmp_path):
    """Written right after the beams formed (run 0), each end's frame has the
    chord atom1 -> atom2 of the data file's positions as its first axis."""
    deck = bar_write_deck("on").replace(f"run {BAR_WRITE_STEP}", "run 0")
    run_lmp(deck, tmp_path)
    d = read_data(tmp_path / "mid.data")
    pos = dict(zip(d.ids, d.positions))
    chord = np.array([pos[b] - pos[a] for a, b in d.beams])
    chord /= np.linalg.norm(chord, axis=1)[:, None]
    for end in (0, 1):
        assert np.abs(_qaxis1(d.frames[:, end]) - chord).max() < 1e-14


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions (w, x, y, z), row by row."""
    w1, x1, y1, z1 = a.T
    w2, x2, y2, z2 = b.T
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=1,
    )


def test_frames_of_beams_between_turned_particles_come_back_to_rounding(tmp_path):
    """Beams formed between particles turned at random, so that the packed store
    (three components of each end's body-frame quaternion, the largest left out)
    leaves out each of w, x, y and z for some ends: written right after forming,
    both ends' frames in space are the same frame with the chord as its first axis
    to 1e-14, and the beams hold less energy than one beam stretched by 1e-12
    (a misfit of single precision, 6e-8 rad, would give 1e-14 J a beam)."""
    deck = bar_write_deck("on").replace(
        f"run {BAR_WRITE_STEP}", "compute qq all property/atom quatw quati quatj quatk\nrun 0"
    )
    deck = deck.replace("create_bonds many", "set group all quat/random 4871\ncreate_bonds many")
    deck = deck.replace(
        "write_data mid.data",
        "write_data mid.data\nwrite_dump all custom quat.txt id c_qq[*] modify format float %.17g\n"
        'print "EBOND $(ebond:%.17g)"',
    )
    proc = run_lmp(deck, tmp_path)
    d = read_data(tmp_path / "mid.data")
    pos = dict(zip(d.ids, d.positions))
    chord = np.array([pos[b] - pos[a] for a, b in d.beams])
    chord /= np.linalg.norm(chord, axis=1)[:, None]
    q1, q2 = d.frames[:, 0], d.frames[:, 1]
    same = np.minimum(np.abs(q1 - q2).max(axis=1), np.abs(q1 + q2).max(axis=1))
    assert len(d.beams) > 500 and same.max() < 1e-14
    assert np.abs(_qaxis1(q1) - chord).max() < 1e-14
    # the body-frame references the store packed: conj(particle) * frame in space
    rows = np.loadtxt(tmp_path / "quat.txt", skiprows=9)
    quat = {int(r[0]): r[1:] for r in rows}
    conj = np.array([1.0, -1.0, -1.0, -1.0])
    body = np.concatenate(
        [
            _qmul(np.array([quat[a] * conj for a, _ in d.beams]), q1),
            _qmul(np.array([quat[b] * conj for _, b in d.beams]), q2),
        ]
    )
    assert set(np.argmax(np.abs(body), axis=1)) == {0, 1, 2, 3}
    ebond = float(next(line.split()[1] for line in proc.stdout.splitlines() if line.startswith("EBOND")))
    one_beam = 0.5 * 1e9 * 0.6**2 * 1.0 * (1e-12) ** 2  # E w^2 L0 eps^2 / 2, J
    assert 0.0 <= ebond < one_beam


@pytest.mark.parametrize("np_", [1, 2])
def test_data_file_continues_like_the_restart(bar, tmp_path, np_):
    """From the data file (on 1 and 2 ranks) the bar has the forces and torques of
    the restart continuation to 1e-10 of the largest, the same 20+ later breaks
    (step and beam), and the same state 800 steps on."""
    run_lmp(bar_continue_deck("data", str(bar / "mid.data")), tmp_path, np_=np_)
    diff = continuation_difference(bar / "restart", tmp_path)
    print(f"\n[data file, {np_} rank(s)] " + " ".join(f"{k} {diff[k]:.2e}" for k in ("force", "torque", "position")))
    assert diff["force"] < TOL and diff["torque"] < TOL
    assert len(diff["breaks_a"]) >= 20 and diff["breaks_b"] == diff["breaks_a"]
    assert diff["position"] < 1e-12 and diff["omega"] < 1e-9


def test_newton_bond_off(tmp_path):
    """With newton_bond off (each atom stores its bonds) the same holds, 2 ranks."""
    run_lmp(bar_write_deck("off"), tmp_path, name="in.write")
    for start, src, np_ in (("restart", "../mid.restart", 1), ("data", "../mid.data", 2)):
        (tmp_path / start).mkdir()
        run_lmp(bar_continue_deck(start, src, newton="off"), tmp_path / start, np_=np_)
    diff = continuation_difference(tmp_path / "restart", tmp_path / "data")
    assert diff["force"] < TOL and diff["torque"] < TOL
    assert len(diff["breaks_a"]) >= 20 and diff["breaks_b"] == diff["breaks_a"]


def test_broken_beam_comes_back_broken(tmp_path):
    """The one beam of a pair, broken, then written: read back it is a type-0 bond
    again (no energy, counted in [6], not in [5]) and the break count goes on."""
    deck = (
        pair_commands((0, 0, 0), (1.0, 0, 0), eps_c=2e-4, alpha=0.35)
        + """
group tip id 2
fix mv tip move linear 0.02 0 0
timestep 1e-4
thermo_style custom step ebond f_hidem_beam[1] f_hidem_beam[5] f_hidem_beam[6]
run 200
write_data broken.data
write_data plain.data nofix
"""
    )
    run_lmp(deck, tmp_path)
    d = read_data(tmp_path / "broken.data")
    assert d.breaks == (1, 1, 0) and d.beam_types.tolist() == [0] and len(d.bonds) == 0
    assert "HidemBeams" not in (tmp_path / "plain.data").read_text()
    back = """
units si
atom_style bpm/sphere
region box block -20 20 -20 20 -20 20
create_box 1 box bond/types 1 extra/bond/per/atom 4 extra/special/per/atom 8
bond_style hidem/beam
read_data broken.data add merge fix hidem_beam hidem/beam HidemBeams
comm_modify vel yes
thermo_style custom step ebond bonds f_hidem_beam[1] f_hidem_beam[5] f_hidem_beam[6]
run 0
"""
    run_lmp(back, tmp_path, name="in.back")
    th = read_thermo((tmp_path / "log.lammps").read_text())[-1]
    assert th["f_hidem_beam[1]"][0] == 1 and th["f_hidem_beam[5]"][0] == 0 and th["f_hidem_beam[6]"][0] == 1
    assert th["E_bond"][0] == 0 and th["Bonds"][0] == 1


def test_twisted_beam_keeps_its_reference(tmp_path):
    """A beam twisted and bent after it formed, written and read back: same bond
    energy, to rounding (a beam that formed anew, from the twisted configuration,
    would have none)."""
    deck = (
        pair_commands((0, 0, 0), (1.0, 0, 0), eps_c=1.0, alpha=0.35)
        + f"""
run 0
set atom 2 quat 1 0.3 0.2 {float(np.degrees(2e-4))!r}
set atom 2 y 2e-4
thermo_modify format float %.17g
run 0
write_data twisted.data
"""
    )
    run_lmp(deck, tmp_path)
    e0 = read_thermo((tmp_path / "log.lammps").read_text())[-1]["E_bond"][0]
    back = """
units si
atom_style bpm/sphere
region box block -20 20 -20 20 -20 20
create_box 1 box bond/types 1 extra/bond/per/atom 4 extra/special/per/atom 8
bond_style hidem/beam
read_data twisted.data add merge fix hidem_beam hidem/beam HidemBeams
comm_modify vel yes
thermo_style custom step ebond
thermo_modify format float %.17g
run 0
"""
    run_lmp(back, tmp_path, name="in.back")
    e1 = read_thermo((tmp_path / "log.lammps").read_text())[-1]["E_bond"][0]
    assert e0 > 0 and e1 == pytest.approx(e0, rel=1e-9)


# ---------------------------------------------------------------- bad input
def _read_back(tmp_path, data: str, extra: str = "extra/bond/per/atom 12", fix: str = "hidem/beam HidemBeams") -> str:
    (tmp_path / "x.data").write_text(data)
    deck = f"""
units si
atom_style bpm/sphere
boundary f f f
region box block -5.6 14.1 -5.6 9.9 -5.6 8.5 units box
create_box 3 box bond/types 1 {extra} extra/special/per/atom 60
bond_style hidem/beam
pair_style zero 1.2
read_data x.data add merge fix hidem_beam {fix}
comm_modify vel yes
pair_coeff * *
run 0
"""
    proc = run_lmp(deck, tmp_path, name="in.bad", check=False)
    assert proc.returncode != 0
    return lammps_error(proc.stdout + proc.stderr) or ""


def _replace_line(text: str, k: int, new) -> str:
    """``text`` with the k-th HidemBeams line passed through ``new``."""
    head, body = text.split("HidemBeams", 1)
    comment, rest = body.split("\n\n", 1)
    lines = rest.split("\n")
    lines[k] = new(lines[k])
    return head + "HidemBeams" + comment + "\n\n" + "\n".join(lines)


def test_too_few_bond_slots_stops_with_a_message(bar, tmp_path):
    """create_box with room for each atom's intact beams but not for its broken
    ones too: the error names create_box, not a lost beam. (The bar's atoms have
    no more beams than the busiest has intact ones: one more broken beam is
    written in for it.)"""
    d = read_data(bar / "mid.data")
    intact = np.bincount(d.beams[d.beam_types > 0, 0])
    room, busiest = int(intact.max()), int(intact.argmax())
    n = len(d.beams)
    text = (bar / "mid.data").read_text().replace(f"{n} hidem/beam beams", f"{n + 1} hidem/beam beams")
    text = text.rstrip("\n") + f"\n{busiest} 144 0 1 1 0 0 0 1 0 0 0\n"
    err = _read_back(tmp_path, text, extra=f"extra/bond/per/atom {room}")
    assert f"more than {room} intact and broken beams" in err and "create_box" in err, err


@pytest.mark.parametrize(
    "case, expect",
    [
        ("no header", "without the header line"),
        ("not a number", "column 4 is not a number"),
        ("not a bond", "is not in the Bonds section"),
        ("bad type", "out of range"),
    ],
)
def test_bad_data_file_stops_with_a_message(bar, tmp_path, case, expect):
    """Each way a HidemBeams section can be wrong stops read_data with an error
    that names it, never a silent reference from the configuration."""
    text = (bar / "mid.data").read_text()
    fix = "hidem/beam HidemBeams"
    if case == "no header":
        text = text.replace("598 hidem/beam beams\n", "")
    elif case == "not a number":
        text = _replace_line(text, 0, lambda ln: " ".join(ln.split()[:3] + ["x"] + ln.split()[4:]))
    elif case == "not a bond":
        text = _replace_line(text, 0, lambda ln: " ".join([ln.split()[0], "144"] + ln.split()[2:]))
    elif case == "bad type":
        text = _replace_line(text, 0, lambda ln: " ".join(ln.split()[:2] + ["7"] + ln.split()[3:]))
    err = _read_back(tmp_path, text, fix=fix)
    assert expect in err, err


def test_section_without_the_fix_keyword_is_an_error(bar, tmp_path):
    """A plain read_data of such a file stops (LAMMPS: an unknown header or
    section), rather than forming the beams anew from the deformed configuration."""
    err = _read_back(tmp_path, (bar / "mid.data").read_text(), fix="NULL HidemBeams")
    assert "Unknown identifier in data file" in err or "hidem/beam" in err, err


@pytest.mark.parametrize("layout", ["axes_layout", "quat_layout"])
def test_restart_in_an_earlier_layout_continues_like_its_data_file(tmp_path, layout):
    """Restart files of earlier plugins (tests/data/: two body-frame axes per beam
    end, 14 values a slot; a whole quaternion per end and the partner as a
    double, 10 values) are read into the packed layout; each continues as the
    data file written at the same step (layout-free): the same forces to 1e-10,
    the same 20+ later breaks."""
    from pathlib import Path

    src = Path(__file__).parent / "data" / layout
    for start in ("restart", "data"):
        (tmp_path / start).mkdir()
        run_lmp(bar_continue_deck(start, str(src / f"mid.{start}")), tmp_path / start)
    diff = continuation_difference(tmp_path / "data", tmp_path / "restart")
    print(f"\n[{layout} restart vs its data file] " + " ".join(f"{k} {diff[k]:.2e}" for k in ("force", "torque")))
    assert diff["force"] < TOL and diff["torque"] < TOL
    assert len(diff["breaks_a"]) >= 20 and diff["breaks_b"] == diff["breaks_a"]
