"""Stress tests of bond_style hidem/beam: a breakage storm, a time step past
the stability limit, extreme stiffness. Nothing may crash, lose atoms or go
NaN silently."""
from __future__ import annotations

import numpy as np
import pytest

from beamutil import fcc_commands, nve_energy_run
from conftest import lammps_error, read_thermo, run_lmp
from pyhidem.timestep import beam_critical_dt

RHO = 900.0
D0 = 1.0
MASS = RHO * np.pi * D0**3 / 6


def test_breakage_storm_every_bond_within_a_few_steps(tmp_path):
    """A slab given a sudden 1 %/step stretch (50x eps_c per step) loses every
    bond within a few steps; the run finishes with all atoms, finite values, no
    bond energy left, and kinetic energy not above the starting total."""
    deck = fcc_commands(6, 6, 2, d0=D0, E=1e9, nu=0.0, boundary="s s s").replace(
        "bond_style hidem/beam", "bond_style hidem/beam log breaks.txt log/every 1")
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


def test_below_predicted_limit_is_stable_for_extreme_stiffness(tmp_path):
    """E from 1e6 to 1e12 Pa: at 0.5 of the predicted (Gershgorin) step the
    motion stays bounded over 2000 steps (energy within 5 %)."""
    for E in (1e6, 1e12):
        dt = 0.5 * beam_critical_dt(E, 0.3, 0.6, D0, MASS, 0.5 * D0, n_bonds=12)
        deck = fcc_commands(2, 2, 2, d0=D0, E=E, nu=0.3, boundary="s s s", extra="break no")
        v = 1e-5 * np.sqrt(E / RHO)          # strain ~ 1e-5
        deck += nve_energy_run(MASS, v, dt, 2000)
        run_lmp(deck, tmp_path, name=f"in.{E:g}")
        th = read_thermo((tmp_path / "log.lammps").read_text())[-1]
        e = th["v_etot"]
        assert np.all(np.isfinite(e))
        assert np.abs(e / e[0] - 1).max() < 0.05, f"E = {E:g}"
