"""Contacts between the particles of a beam (lammps-plugin/src/hidem_special.cpp).

With ``special_bonds lj 0 1 1`` the contact pair style leaves a beam's two
particles out while the beam holds; when it breaks, the plugin takes each out of
the other's 1-2 special list, so their contact acts from the next step on --
also when the two particles live on different MPI ranks (newton_bond on: only
one of them stores the beam), and after a restart or a data file brings the
broken beam back as a type-0 bond (LAMMPS's special build counts it).

The reference is analytic: two overlapping particles (overlap delta) joined by
a beam that a twist breaks; with a Hooke contact of stiffness k (no damping, no
friction) the force on a particle is exactly k delta along the line of centres
in every step after the break, and zero in the step of the break itself (the
beam no longer acts, the contact not yet). With ``lj 1 1 1`` the contact acts
throughout, beam or not.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import lammps_error, read_thermo, run_lmp

K_CONTACT = 1.0e6  # N/m, pair_style granular hooke
GAP = 0.95  # m, centre distance of the two particles of diameter 1 m: overlap 0.05 m
FLAGS = "lj 0 1 1 coul 1 1 1"  # bonded pairs in the contact list, flagged
LEFT_OUT = "lj 0 1 1 coul 0 1 1"  # bonded pairs not in the contact list at all
ALL = "lj 1 1 1 coul 1 1 1"  # today's decks: every pair in contact


def _deck(weights: str, swap: bool = False, steps: int = 60, tail: str = "", gap: float = GAP, vx: float = 0.0) -> str:
    """Two overlapping particles (centres ``gap`` apart), a beam that a twist of
    +-10 rad/s about the line of centres breaks within about 30 steps of 1 us, a
    Hooke contact; with ``vx`` the particles move at each other at vx each."""
    x1, x2 = (-gap / 2, gap / 2) if not swap else (gap / 2, -gap / 2)
    return f"""
units si
atom_style bpm/sphere
boundary f f f
newton on on
processors * 1 1
region box block -4 4 -4 4 -4 4
create_box 1 box bond/types 1 extra/bond/per/atom 4 extra/special/per/atom 8
create_atoms 1 single {x1!r} 0.1 0.0
create_atoms 1 single {x2!r} 0.1 0.0
set type 1 diameter 1.0
set type 1 density 900
comm_modify vel yes
special_bonds {weights}
bond_style hidem/beam
bond_coeff 1 1e9 0.3 0.6 2e-4 0.35
create_bonds single/bond 1 1 2
pair_style granular
pair_coeff * * hooke {K_CONTACT} 0.0 tangential linear_nohistory 0.0 0.0
neighbor 0.3 bin
fix 1 all nve/bpm/sphere
set atom 1 omega 10 0 0
set atom 2 omega -10 0 0
set atom 1 vx {float(vx * np.sign(x2 - x1))!r}
set atom 2 vx {float(-vx * np.sign(x2 - x1))!r}
timestep 1e-6
variable fx1 equal fx[1]
variable fx2 equal fx[2]
variable r equal sqrt((x[2]-x[1])^2+(y[2]-y[1])^2+(z[2]-z[1])^2)
variable dx equal x[2]-x[1]
thermo_style custom step f_hidem_beam[1] v_fx1 v_fx2 v_r v_dx
thermo_modify format float %.17g
thermo 1
run {steps}
{tail}"""


def _one_block(proc, log) -> list[dict]:
    assert lammps_error(proc.stdout) is None, lammps_error(proc.stdout)
    return read_thermo(log.read_text())


def _check_contact_after_break(t: dict, censored: bool) -> int:
    """Return the break step; assert the analytic contact force around it."""
    broken = np.nonzero(t["f_hidem_beam[1]"] > 0)[0]
    assert len(broken) > 5, "the twist did not break the beam"
    n = broken[0]
    assert t["f_hidem_beam[1]"][-1] == 1
    # after the break: the Hooke force k delta on particle 1, away from particle 2
    expect = -K_CONTACT * (1.0 - t["v_r"][n + 1 :]) * np.sign(t["v_dx"][n + 1 :])
    np.testing.assert_allclose(t["v_fx1"][n + 1 :], expect, rtol=1e-9)
    np.testing.assert_allclose(t["v_fx2"][n + 1 :], -expect, rtol=1e-9)
    if censored:
        # the step of the break: no beam any more, no contact yet
        assert t["v_fx1"][n] == 0.0 and t["v_fx2"][n] == 0.0
        # before it, no contact force along x (the twisted beam's forces are 1e-3 of it)
        assert np.abs(t["v_fx1"][1:n]).max() < 1e-2 * K_CONTACT * (1 - GAP)
    else:
        expect_n = -K_CONTACT * (1.0 - t["v_r"][n]) * np.sign(t["v_dx"][n])
        assert t["v_fx1"][n] == pytest.approx(expect_n, rel=1e-9)
    return int(t["Step"][n])


@pytest.mark.parametrize("weights", [FLAGS, LEFT_OUT])
@pytest.mark.parametrize("ranks,swap", [(1, False), (2, False), (2, True)])
def test_contact_of_a_broken_beam_acts_from_the_next_step(tmp_path, weights, ranks, swap):
    """On 2 ranks each particle has its own rank, and the beam is stored on
    atom 1 (newton_bond on): the other rank learns of the break from the
    plugin's exchange of broken pairs; swapped, the pair's neighbour-list entry
    sits on the other rank."""
    proc = run_lmp(_deck(weights, swap), tmp_path, np_=ranks)
    (t,) = _one_block(proc, tmp_path / "log.lammps")
    if ranks == 2:
        assert "2 by 1 by 1 MPI processor grid" in proc.stdout
    step = _check_contact_after_break(t, censored=True)
    assert 10 < step < 50


@pytest.mark.parametrize("weights", [FLAGS, LEFT_OUT])
@pytest.mark.parametrize("ranks", [1, 2])
@pytest.mark.parametrize("vx", [1.0, 0.0])
def test_contact_of_a_beam_broken_apart_acts_when_they_touch(tmp_path, weights, ranks, vx):
    """Broken 2 mm apart, the particles close at 2 m/s and touch about 1,000 steps
    later: the Hooke force k delta acts in every step they overlap and in no
    other. With bonded pairs left out of the list (coul 0) the plugin rebuilds it
    once, in the step before they touch, and not at all if they stay apart
    (LAMMPS's own count of list builds: 1, 0; never one for the break itself)."""
    proc = run_lmp(_deck(weights, steps=1400, gap=1.002, vx=vx), tmp_path, np_=ranks)
    (t,) = _one_block(proc, tmp_path / "log.lammps")
    n = np.nonzero(t["f_hidem_beam[1]"] > 0)[0][0]
    assert 20 < n < 100 and t["v_r"][n] > 1.0
    after = slice(n + 1, None)
    r = t["v_r"][after]
    touching = r < 1.0
    if vx > 0:
        assert 50 < touching.sum() < len(r) - 500  # they touch some 1,000 steps after the break
    else:
        assert not touching.any()
    expect = np.where(touching, -K_CONTACT * (1.0 - r) * np.sign(t["v_dx"][after]), 0.0)
    np.testing.assert_allclose(t["v_fx1"][after], expect, rtol=1e-9, atol=0.0)
    builds = [int(line.split()[-1]) for line in proc.stdout.splitlines() if line.startswith("Neighbor list builds")]
    assert builds == [1 if weights == LEFT_OUT and vx > 0 else 0]


def test_all_pairs_in_contact_with_lj_1(tmp_path):
    """Today's decks' weights: the contact acts throughout, the break changes nothing for it."""
    proc = run_lmp(_deck(ALL), tmp_path)
    (t,) = _one_block(proc, tmp_path / "log.lammps")
    _check_contact_after_break(t, censored=False)
    n = np.nonzero(t["f_hidem_beam[1]"] > 0)[0][0]
    expect = -K_CONTACT * (1.0 - t["v_r"][1:n]) * np.sign(t["v_dx"][1:n])
    assert np.abs(t["v_fx1"][1:n] - expect).max() < 1e-2 * K_CONTACT * (1 - GAP)


@pytest.mark.parametrize("weights", [FLAGS, LEFT_OUT])
@pytest.mark.parametrize("via", ["restart", "data"])
@pytest.mark.parametrize("ranks,swap", [(1, False), (2, False), (2, True)])
def test_broken_beam_from_a_file_is_no_special_pair(tmp_path, weights, via, ranks, swap):
    """A broken beam read back from a restart or data file (type 0: LAMMPS's
    special build lists its particles as 1-2 neighbours) is taken out of the
    special lists at setup: the particles collide and bounce."""
    write = "write_restart broken.restart" if via == "restart" else "write_data broken.data"
    # the break, then the contact pushes the particles apart (3.3 m/s, within 24 ms)
    proc = run_lmp(_deck(weights, swap, tail=f"thermo 1000\nrun 50000\n{write}"), tmp_path, np_=ranks)
    assert lammps_error(proc.stdout) is None, lammps_error(proc.stdout)
    t = read_thermo((tmp_path / "log.lammps").read_text())[-1]
    assert t["f_hidem_beam[1]"][-1] == 1 and t["v_r"][-1] > 1.05  # pushed apart by the contact
    if via == "restart":
        start = "read_restart broken.restart\n"
    else:
        start = (
            "region box block -4 4 -4 4 -4 4\n"
            "create_box 1 box bond/types 1 extra/bond/per/atom 4 extra/special/per/atom 8\n"
            "bond_style hidem/beam\n"
            "read_data broken.data add merge fix hidem_beam hidem/beam HidemBeams\n"
        )
    deck = f"""
units si
atom_style bpm/sphere
boundary f f f
newton on on
processors * 1 1
{start}
comm_modify vel yes
special_bonds {weights}
bond_style hidem/beam
bond_coeff 1 1e9 0.3 0.6 2e-4 0.35
pair_style granular
pair_coeff * * hooke {K_CONTACT} 0.0 tangential linear_nohistory 0.0 0.0
neighbor 0.3 bin
fix 1 all nve/bpm/sphere
timestep 1e-5
variable r equal sqrt((x[2]-x[1])^2+(y[2]-y[1])^2+(z[2]-z[1])^2)
variable dv equal vx[2]-vx[1]
thermo_style custom step f_hidem_beam[1] f_hidem_beam[5] v_r v_dv
thermo_modify format float %.17g
thermo 100
"""
    # sent at each other at 0.2 m/s: a contact stops them at an overlap of
    # 0.2 sqrt(m_eff/k) = 3 mm and they bounce; without one they pass through
    gap = t["v_r"][-1] - 1.0
    deck += f"""velocity all set 0 0 0
group one id 1
group two id 2
velocity one set {0.1 * t["v_dx"][-1] / abs(t["v_dx"][-1])} 0 0 units box
velocity two set {-0.1 * t["v_dx"][-1] / abs(t["v_dx"][-1])} 0 0 units box
run {int(gap / 0.2 / 1e-5) + 10000}
"""
    proc = run_lmp(deck, tmp_path, np_=ranks, name="in.again")
    assert lammps_error(proc.stdout) is None, lammps_error(proc.stdout)
    (t2,) = read_thermo((tmp_path / "log.lammps").read_text())[-1:]
    assert t2["f_hidem_beam[5]"][0] == 0  # no intact beam
    assert t2["v_r"].min() > 0.99, f"the particles came to {t2['v_r'].min():.3f} m: no contact"
    # approaching, then separating at the same speed (no damping): a bounce
    assert t2["v_dv"][-1] == pytest.approx(-t2["v_dv"][0], rel=1e-3)


def test_censored_neighbours_of_neighbours_are_refused(tmp_path):
    """lj 0 0 1 would censor the contacts of 1-3 neighbours too: a broken beam's
    particles, taken out of the 1-2 list, would then touch while a 1-3 pair
    does not; the run stops at setup with the weights and the fix named."""
    proc = run_lmp(_deck("lj 0 0 1 coul 0 1 1"), tmp_path, check=False)
    err = lammps_error(proc.stdout) or ""
    assert proc.returncode != 0
    assert "special_bonds lj 0 0 1" in err and "lj 0 1 1 coul 0 1 1" in err


def test_compression_deck_runs_as_with_all_pairs_in_contact(tmp_path):
    """The tiny sea-ice compression (its deck: lj 0 1 1 coul 0 1 1), the same deck
    with coul 1 1 1 (bonded pairs in the list, flagged) and with lj 1 1 1 (every
    pair in contact, as before): the intact beams' particles never touch and no
    broken pair came near enough to force a list build, so the three runs are the
    same to the last digit -- thermo, break log -- through fracture."""
    import subprocess

    from conftest import cli_command, source_env

    runs = {}
    for name, weights in (("censored", None), ("flags", FLAGS), ("all", ALL)):
        folder = tmp_path / name
        proc = subprocess.run(
            cli_command("deck", "sea-ice", "--size", "tiny", "--out", str(folder)),
            env=source_env(),
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 0, proc.stderr
        deck = (folder / "in.lammps").read_text()
        assert "special_bonds   lj 0 1 1 coul 0 1 1\n" in deck
        if weights:
            (folder / "in.lammps").write_text(deck.replace("lj 0 1 1 coul 0 1 1", weights))
        proc = run_lmp((folder / "in.lammps").read_text(), folder, name="in.lammps")
        runs[name] = (read_thermo((folder / "log.lammps").read_text()), (folder / "breaks.txt").read_text())
    ta, ba = runs["censored"]
    assert len(ba.splitlines()) > 1000
    for other in ("flags", "all"):
        tb, bb = runs[other]
        assert ba == bb, other
        assert len(ta) == len(tb)
        for a, b in zip(ta, tb):
            for key in a:
                assert np.array_equal(a[key], b[key]), (other, key)
