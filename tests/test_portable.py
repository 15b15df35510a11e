"""Checkpoints as data files (pyhidem/portable.py, ``pyhidem datafiles`` and
``pyhidem probe --from data``): a probe that starts from the data-file form of
a checkpoint measures what the probe from the restart file measures.

On the tiny sea-ice run: at d < 0.9 no particles touch, so the two probes
differ only by the rounding of the beam frames (1e-10 measured, the thermo's
10 digits); at its last checkpoint 10 particle pairs touch, and the data file
has no contact history (the tangential displacement starts again from zero):
sigma_y then differs by 6e-7 and sigma_x by 6e-5 of their largest value over
the probe (measured), far below what the probes resolve.
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from conftest import cli_command, source_env

from pyhidem.datafile import read_data
from pyhidem.portable import GROUP_BITS, data_checkpoints, data_deck, start_block, write_data_checkpoints
from pyhidem.probes import checkpoints, log_path, probe_table, run_probes


def _pyhidem(*args, timeout=300):
    return subprocess.run(cli_command(*args), env=source_env(), capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """The tiny sea-ice run, its G probes from the restart checkpoints e0.00025
    (intact: before the first break) and the last one kept aside (logs in
    ``restart_probes/``). Not d0.9: since the slab settles at rest, that level
    lands inside its split (d = 0.75, beams breaking through the probe), where a
    data file's contacts without their tangential history change when a beam
    near its threshold breaks."""
    run = tmp_path_factory.mktemp("tiny") / "run"
    for args in (("deck", "sea-ice", "--size", "tiny", "--out", str(run)), ("run", str(run), "--quiet")):
        proc = _pyhidem(*args)
        assert proc.returncode == 0, proc.stderr[-3000:]
    levels = ["e0.00025", checkpoints(run)[-1][0]]
    run_probes(run, levels=levels, progress=None)
    (run / "restart_probes").mkdir()
    for tag in levels:
        log_path(run, "G", tag).rename(run / "restart_probes" / f"G.{tag}.log")
    return run, levels


def _max_rel(a, b, key):
    x, y = np.asarray(a[key]), np.asarray(b[key])
    assert x.shape == y.shape
    return float(np.abs(x - y).max() / np.abs(x).max())


def test_probe_from_data_file_measures_what_the_restart_probe_does(tiny):
    run, levels = tiny
    starts = write_data_checkpoints(run, levels=levels, progress=None)
    assert [p.name for p in starts] == [f"ckpt.{t}.start.lammps" for t in levels]
    assert [t for t, _ in data_checkpoints(run)] == levels
    run_probes(run, levels=levels, progress=None, source="data")
    # intact (e0.00025): the same to 1e-8; the last, broken level: the contacts' tangential history
    # starts again from zero in a data file, and the pieces pressed together by the edge
    # pressure slide (measured 2.4e-5 in sigma_y and 1.4e-3 in sigma_x under 4.74 kPa with
    # stops, 2026-12-21; below 1e-5 and 1e-3 under 1.06 kPa): allowed 1e-4 and 1e-2
    for tag, tol_y, tol_x in ((levels[0], 1e-8, 1e-8), (levels[1], 1e-4, 1e-2)):
        a = probe_table(run / "restart_probes" / f"G.{tag}.log")
        b = probe_table(log_path(run, "G", tag))
        assert np.array_equal(a["Step"], b["Step"]) and np.array_equal(a["v_damage"], b["v_damage"])
        dy, dx = _max_rel(a, b, "v_sigy"), _max_rel(a, b, "v_sigx")
        print(f"\n[{tag}] data vs restart probe: sigma_y {dy:.2e}, sigma_x {dx:.2e} of their largest")
        assert dy < tol_y and dx < tol_x
    assert "read_data" in log_path(run, "G", levels[0]).read_text()  # it did start from the data file


def test_data_checkpoint_holds_the_groups_and_the_beams(tiny):
    """The molecule IDs carry the compression deck's groups (60 particles each
    in the tiny scene's plates and edge columns); the beam section has every
    beam of the lattice, the broken ones (type 0) as many as the breaks."""
    run, levels = tiny
    write_data_checkpoints(run, levels=levels[-1:], progress=None)  # the broken level
    d = read_data(run / "checkpoints" / f"ckpt.{levels[-1]}.data")
    initial = read_data(run / "ice.data")
    for name, bit in GROUP_BITS:
        assert ((d.mol // bit) % 2).sum() == 60, name
    assert len(d.beams) == len(initial.bonds)
    assert (d.beam_types == 0).sum() == d.breaks[0] > 0
    text = start_block(run / "checkpoints" / f"ckpt.{levels[-1]}.data", run)
    assert f"reset_timestep  {d.timestep}" in text and "add merge fix hidem_beam hidem/beam HidemBeams" in text


def test_probe_from_data_without_data_files_says_what_to_do(tmp_path):
    run = tmp_path / "run"
    assert _pyhidem("deck", "sea-ice", "--size", "tiny", "--out", str(run)).returncode == 0
    with pytest.raises(FileNotFoundError, match="pyhidem datafiles"):
        run_probes(run, source="data", progress=None)
    with pytest.raises(ValueError, match="source must be"):
        run_probes(run, source="dump", progress=None)
    proc = _pyhidem("datafiles", str(run))
    assert proc.returncode == 1 and "no restart checkpoints" in proc.stderr
    proc = _pyhidem("datafiles", str(tmp_path))
    assert proc.returncode == 2 and "no run.json" in proc.stderr


def test_data_deck_refuses_a_deck_without_read_restart(tmp_path):
    (tmp_path / "x.lammps").write_text("units si\nread_data ice.data\n")
    with pytest.raises(ValueError, match="read_restart"):
        data_deck(tmp_path, "x.lammps")
