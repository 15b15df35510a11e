"""Stress tests of bond_style hidem/beam: a breakage storm, a time step past
the stability limit, extreme stiffness. Nothing may crash, lose atoms or go
NaN silently."""

from __future__ import annotations

import re

import numpy as np
import pytest
from beamutil import fcc_commands, nve_energy_run, pulled_bar_commands
from conftest import lammps_error, read_thermo, run_lmp

from pyhidem.timestep import beam_critical_dt

RHO = 900.0
D0 = 1.0
MASS = RHO * np.pi * D0**3 / 6


def _storm_deck(style_args):
    deck = fcc_commands(6, 6, 2, d0=D0, E=1e9, nu=0.0, boundary="s s s").replace(
        "bond_style hidem/beam", f"bond_style hidem/beam log breaks.txt log/every 1 {style_args}"
    )
    dt = 1e-4
    deck += f"""
velocity all ramp vx -50 50 x 0 8.4853 sum yes
velocity all ramp vy -50 50 y 0 8.4853 sum yes
fix 1 all nve/bpm/sphere
compute erot all erotate/sphere
variable etot equal ke+c_erot+ebond
timestep {dt}
thermo_style custom step atoms ke c_erot ebond v_etot f_hidem_beam[1] f_hidem_beam[5] f_hidem_beam[6]
thermo_modify lost error format float %.12g
thermo 1
run 20
"""
    return deck


def test_breakage_storm_is_a_named_error_by_default(tmp_path):
    """The storm below stretches every beam by about 6 eps_c in the first step:
    the time step does not resolve it, and the default overshoot check stops
    the run in that step, naming the time step, with the breaks logged."""
    proc = run_lmp(_storm_deck(""), tmp_path, check=False)
    err = lammps_error(proc.stdout + proc.stderr)
    assert proc.returncode != 0 and err is not None
    assert "broke in step 1 had their fracture criterion rise by" in err, err
    assert "the time step 0.0001 is too large" in err and "overshoot off" in err
    rows = [ln for ln in open(tmp_path / "breaks.txt") if not ln.startswith("#")]
    assert len(rows) > 1000


def test_breakage_storm_every_bond_within_a_few_steps(tmp_path):
    """A slab given a sudden stretch (velocities of +-50 m/s across 8.5 m, up
    to 6 eps_c per step in a beam) loses every bond within a few steps; with
    the time-step check off (`overshoot off`) the run finishes with all atoms,
    finite values, no bond energy left, and kinetic energy not above the
    starting total."""
    deck = _storm_deck("overshoot off")
    run_lmp(deck, tmp_path)
    th = read_thermo((tmp_path / "log.lammps").read_text())[0]
    nbonds = th["f_hidem_beam[6]"][0]
    assert nbonds > 1000
    assert th["f_hidem_beam[1]"][-1] == nbonds and th["f_hidem_beam[5]"][-1] == 0
    first_all = int(np.argmax(th["f_hidem_beam[5]"] == 0))
    assert 0 < first_all <= 5, "every bond gone within 5 steps"
    assert np.all(th["Atoms"] == th["Atoms"][0])
    for col in ("KinEng", "c_erot", "E_bond", "v_etot"):
        assert np.all(np.isfinite(th[col]))
    assert th["E_bond"][-1] == 0.0
    assert th["v_etot"][-1] <= th["v_etot"][0] * (1 + 1e-9)
    rows = [ln for ln in open(tmp_path / "breaks.txt") if not ln.startswith("#")]
    assert len(rows) == nbonds


def test_time_step_past_stability_fails_loudly(tmp_path):
    """With breaking off and the time step 5x the Verlet bound, the run must stop
    with an ERROR from the bond style that says the run is unstable and names
    the bond, not finish with garbage."""
    dtc = beam_critical_dt(1e9, 0.0, 0.6, D0, MASS, 0.5 * D0, n_bonds=12)
    deck = fcc_commands(3, 3, 2, d0=D0, E=1e9, nu=0.0, boundary="s s s", extra="break no")
    deck += f"""
velocity all create 1e22 1234 loop geom
fix 1 all nve/bpm/sphere
timestep {5 * dtc!r}
thermo 100
run 20000
"""
    proc = run_lmp(deck, tmp_path, check=False)
    err = lammps_error(proc.stdout + proc.stderr)
    assert proc.returncode != 0 and err is not None
    assert "the run is unstable" in err or "non-finite force on bond" in err, err


@pytest.mark.parametrize("np_", [1, pytest.param(2, marks=pytest.mark.mpi)])
@pytest.mark.parametrize("factor", [26.0, 5.0])
def test_time_step_past_stability_with_breaking_fails_loudly(tmp_path, factor, np_):
    """With breakable beams an unstable step breaks them instead of stretching
    them to 3x: the run must still stop with an ERROR (the overshoot check:
    the breaking beams' criterion rose by more than eps_c L0 in one step) that
    names the time step and its bound, not finish with every beam broken."""
    dtc = beam_critical_dt(1e9, 0.0, 0.6, D0, MASS, 0.5 * D0, n_bonds=12)
    dt = factor * dtc
    deck = fcc_commands(4, 4, 2, d0=D0, E=1e9, nu=0.0, boundary="s s s").replace(
        "bond_style hidem/beam", "bond_style hidem/beam log breaks.txt"
    )
    deck += f"""
velocity all create 1e22 1234 loop geom
fix 1 all nve/bpm/sphere
timestep {dt!r}
thermo 100
run 2000
"""
    proc = run_lmp(deck, tmp_path, np_=np_, check=False)
    err = lammps_error(proc.stdout + proc.stderr)
    assert proc.returncode != 0 and err is not None
    assert f"the time step {dt!r} is too large" in err, err
    bound = float(re.search(r"Verlet bound of about ([0-9.e+-]+)", err).group(1))
    assert bound == pytest.approx(dtc, rel=1e-3)
    step = int(re.search(r"broke in step (\d+)", err).group(1))
    assert step <= 3
    rows = [ln for ln in open(tmp_path / "breaks.txt") if not ln.startswith("#")]
    assert 0 < len(rows) < 532  # stopped before every beam broke


@pytest.mark.parametrize("np_", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_stable_fracture_passes_the_time_step_check(tmp_path, np_):
    """A bar pulled apart at +-0.05 m/s with a stable step (0.26 of the bound)
    breaks hundreds of beams; the largest mean criterion rise of a step's
    breaks (f_hidem_beam[7]) stays far below the overshoot limit (1)."""
    deck = (
        fcc_commands(6, 3, 2, d0=D0, E=1e9, nu=0.0, boundary="f f f")
        + pulled_bar_commands(0.05)
        + """
timestep 1e-4
run 600
print "BREAKS $(f_hidem_beam[1]) RISE $(f_hidem_beam[7])"
"""
    )
    proc = run_lmp(deck, tmp_path, np_=np_)
    m = re.search(r"^BREAKS (\S+) RISE (\S+)", proc.stdout, re.M)
    assert float(m.group(1)) > 300
    assert 0.0 < float(m.group(2)) < 0.3


def test_below_predicted_limit_is_stable_for_extreme_stiffness(tmp_path):
    """E from 1e6 to 1e12 Pa: at 0.5 of the predicted (Gershgorin) step the
    motion stays bounded over 2000 steps (energy within 5 %)."""
    for E in (1e6, 1e12):
        dt = 0.5 * beam_critical_dt(E, 0.3, 0.6, D0, MASS, 0.5 * D0, n_bonds=12)
        deck = fcc_commands(2, 2, 2, d0=D0, E=E, nu=0.3, boundary="s s s", extra="break no")
        v = 1e-5 * np.sqrt(E / RHO)  # strain ~ 1e-5
        deck += nve_energy_run(MASS, v, dt, 2000)
        run_lmp(deck, tmp_path, name=f"in.{E:g}")
        th = read_thermo((tmp_path / "log.lammps").read_text())[-1]
        e = th["v_etot"]
        assert np.all(np.isfinite(e))
        assert np.abs(e / e[0] - 1).max() < 0.05, f"E = {E:g}"
