"""bond_style hidem/beam: bad input stops with a LAMMPS ERROR naming the argument;
non-finite forces stop the run naming the bond."""

from __future__ import annotations

import numpy as np
import pytest
from beamutil import pair_commands
from conftest import lammps_error, run_lmp


def _coeff_deck(coeff: str, style_args: str = "") -> str:
    deck = pair_commands((0, 0, 0), (1, 0, 0), style_args=style_args)
    return deck.replace("bond_coeff 1 1000000000.0 0.3 0.6 0.0002 0.35 ", f"bond_coeff {coeff}") + "run 0\n"


@pytest.mark.parametrize(
    "coeff,needle",
    [
        ("1 1e9 0.3 0.6 2e-4", "Incorrect number of args"),
        ("1 0 0.3 0.6 2e-4 0.35", "Young's modulus E"),
        ("1 -1e9 0.3 0.6 2e-4 0.35", "Young's modulus E"),
        ("1 1e9 0.5 0.6 2e-4 0.35", "Poisson ratio nu"),
        ("1 1e9 -1.0 0.6 2e-4 0.35", "Poisson ratio nu"),
        ("1 1e9 0.3 0 2e-4 0.35", "beam width w"),
        ("1 1e9 0.3 0.6 0 0.35", "critical strain eps_c"),
        ("1 1e9 0.3 0.6 2e-4 -0.1", "rotation coefficient alpha"),
        ("1 1e9 0.3 0.6 2e-4 0.35 damp 1 2 3", "damp needs 4 values"),
        ("1 1e9 0.3 0.6 2e-4 0.35 damp 1 -2 3 4", "damp coefficients must be >= 0"),
        ("1 1e9 0.3 0.6 2e-4 0.35 rotation euler", "rotation must be angle or maxcomp"),
        ("1 1e9 0.3 0.6 2e-4 0.35 torsion round", "torsion must be hidem or saint-venant"),
        ("1 1e9 0.3 0.6 2e-4 0.35 tension clipped", "tension must be signed or positive, got clipped"),
        ("1 1e9 0.3 0.6 2e-4 0.35 tension", "keyword tension needs signed or positive"),
        ("1 1e9 0.3 0.6 2e-4 0.35 stiff 3", "unknown bond_coeff keyword stiff"),
        ("1 1e9 0.3 0.6 abc 0.35", "Expected floating point parameter instead of 'abc'"),
        ("3 1e9 0.3 0.6 2e-4 0.35", "Numeric index 3 is out of bounds"),
    ],
)
def test_bad_bond_coeff(tmp_path, coeff, needle):
    proc = run_lmp(_coeff_deck(coeff), tmp_path, check=False)
    err = lammps_error(proc.stdout + proc.stderr)
    assert proc.returncode != 0 and err is not None, proc.stdout[-2000:]
    assert needle in err


@pytest.mark.parametrize(
    "args,needle",
    [
        ("log", "keyword log needs a file name"),
        ("log/every 0", "log/every must be >= 1"),
        ("colour red", "unknown keyword colour"),
        ("overshoot", "keyword overshoot needs a value or off"),
        ("overshoot 0", "overshoot must be > 0 or off, got 0"),
        ("overshoot -2", "overshoot must be > 0 or off, got -2"),
        ("overshoot lots", "Expected floating point parameter instead of 'lots'"),
    ],
)
def test_bad_bond_style_args(tmp_path, args, needle):
    deck = _coeff_deck("1 1e9 0.3 0.6 2e-4 0.35").replace("bond_style hidem/beam ", f"bond_style hidem/beam {args}")
    proc = run_lmp(deck, tmp_path, check=False)
    err = lammps_error(proc.stdout + proc.stderr)
    assert err is not None and needle in err


def test_too_many_bond_slots_per_atom_are_refused(tmp_path):
    """The bond list's slot index is one byte: 255 slots a particle (bonds per atom
    with extra/bond/per/atom) are refused by name, 254 run."""
    for extra, ok in ((254, True), (255, False)):
        deck = pair_commands((0, 0, 0), (1, 0, 0)).replace("extra/bond/per/atom 4", f"extra/bond/per/atom {extra}")
        proc = run_lmp(deck + "run 0\n", tmp_path, check=False)
        assert (proc.returncode == 0) == ok, (extra, lammps_error(proc.stdout))
        if not ok:
            assert "255 bond slots per atom" in lammps_error(proc.stdout) and "at most 254" in lammps_error(proc.stdout)


def test_missing_comm_modify_vel(tmp_path):
    deck = _coeff_deck("1 1e9 0.3 0.6 2e-4 0.35").replace("comm_modify vel yes", "")
    proc = run_lmp(deck, tmp_path, check=False)
    err = lammps_error(proc.stdout + proc.stderr)
    assert err is not None and "comm_modify vel yes" in err


def test_wrong_atom_style(tmp_path):
    deck = """
units si
atom_style bond
region box block -5 5 -5 5 -5 5
create_box 1 box bond/types 1 extra/bond/per/atom 2
mass 1 900
create_atoms 1 single 0 0 0
create_atoms 1 single 1 0 0
comm_modify vel yes
bond_style hidem/beam
bond_coeff 1 1e9 0.3 0.6 2e-4 0.35
create_bonds single/bond 1 1 2
run 0
"""
    proc = run_lmp(deck, tmp_path, check=False)
    err = lammps_error(proc.stdout + proc.stderr)
    assert err is not None and "requires atom style bpm/sphere" in err


def test_non_finite_force_stops_naming_the_bond(lmp_factory):
    """A NaN orientation of a bonded particle (LAMMPS itself catches NaN
    positions) stops the run with an error naming the bond and the step, not a
    silent NaN in the forces."""
    lmp = lmp_factory(pair_commands((0, 0, 0), (1, 0, 0)) + "run 0 post no")
    q = lmp.numpy.extract_atom("quat")
    q[1, :] = np.nan
    with pytest.raises(Exception) as info:
        lmp.command("run 0 post no")
    assert "non-finite force on bond 1-2" in str(info.value)


@pytest.mark.parametrize("gap,warned", [(0.3, True), (0.49, True), (0.6, False), (1.0, False)])
def test_overlapping_particles_are_warned_of(tmp_path, gap, warned):
    """A beam formed between particles closer than half their mean diameter
    (overlapping particles, e.g. a duplicated atom in a data file) gives one
    warning at setup naming the count and the closest distance in diameters;
    particles half a diameter apart or more give none."""
    deck = pair_commands((0, 0, 0), (gap, 0, 0)) + "run 0\n"
    proc = run_lmp(deck, tmp_path, check=False)
    out = proc.stdout + proc.stderr
    assert lammps_error(out) is None
    lines = [ln for ln in out.splitlines() if "closer than half their mean diameter" in ln]
    if warned:
        assert len(lines) == 1 and "1 beam(s)" in lines[0]
        assert f"closest {gap:.3g} x the diameter" in lines[0]
    else:
        assert lines == []
