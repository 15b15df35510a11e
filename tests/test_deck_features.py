"""Optional parts of the decks (Scene.contacts, floating, break_log,
energy_tally, beam_damping = 0, dump_every): a part that is off leaves its
commands out of every deck written, and a minimal deck measures the same
pre-fracture G as the all-features deck (bench/bench_features.py times them)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from pyhidem.deck import write_scene
from pyhidem.scene import ParameterError, preset

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))
from bench_features import FULL, MINIMAL, _has, measure  # noqa: E402

DECKS = ("in.lammps", "in.resume.lammps", "probe_G.lammps", "probe_eta.lammps")
OFF = dict(contacts=False, floating=False, break_log=False, energy_tally=False, beam_damping=0.0, dump_every=None)
ON = dict(contacts=True, floating=True, break_log=True, energy_tally=True, beam_damping=0.1, dump_every=50)


def _decks(folder: Path) -> dict[str, str]:
    return {n: (folder / n).read_text() for n in DECKS if (folder / n).exists()}


def _bond_style_lines(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if ln.split()[:1] == ["bond_style"]]


def _bond_coeff_lines(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if ln.split()[:1] == ["bond_coeff"]]


def test_parts_off_leave_their_commands_out(tmp_path):
    write_scene(preset("sea-ice", "tiny", **OFF), tmp_path)
    decks = _decks(tmp_path)
    assert set(decks) >= {"in.lammps", "in.resume.lammps", "probe_G.lammps"}
    for name, text in decks.items():
        assert not _has(text, "pair_style") and not _has(text, "pair_coeff"), name
        assert not _has(text, "fix", "buoyancy") and not _has(text, "fix", "gravity"), name
        assert not _has(text, "fix_modify"), name
        assert not _has(text, "fix", "ave/time") and "etally" not in text, name
        assert not _has(text, "dump") and not _has(text, "dump_modify"), name
        for ln in _bond_style_lines(text):
            # no break log: only the decks' time-step check keyword is left
            assert ln.split() == ["bond_style", "hidem/beam", "overshoot", "3"], (name, ln)
        for ln in _bond_coeff_lines(text):
            assert "damp" not in ln.split(), (name, ln)
        # what every deck keeps: beams, integrator, loading
        assert _has(text, "fix", "nve/bpm/sphere") and _has(text, "fix", "aveforce"), name
    assert not (tmp_path / "dumps").exists()


def test_parts_on_are_in_every_deck(tmp_path):
    write_scene(preset("sea-ice", "tiny", **ON), tmp_path)
    decks = _decks(tmp_path)
    for name, text in decks.items():
        assert _has(text, "pair_style", "granular"), name
        assert _has(text, "fix", "buoyancy") and _has(text, "fix", "gravity"), name
        assert _has(text, "fix_modify", "energy") and _has(text, "fix", "ave/time"), name
        for ln in _bond_style_lines(text):
            assert "log" in ln or "log/append" in ln, (name, ln)
        assert all("damp" in ln.split() for ln in _bond_coeff_lines(text)), name
    assert _has(decks["in.lammps"], "dump")


def test_defaults_keep_every_part_but_the_energy_tally(tmp_path):
    s = preset("sea-ice", "tiny")
    assert (s.contacts, s.floating, s.break_log, s.energy_tally) == (True, True, True, False)
    write_scene(s, tmp_path)
    text = (tmp_path / "in.lammps").read_text()
    assert _has(text, "pair_style", "granular") and _has(text, "fix", "buoyancy")
    assert "log breaks.txt" in text and " damp " in text and "etally" not in text


def test_switches_are_checked_and_parsed():
    s = preset("sea-ice", "tiny").with_settings(["contacts=false", "energy_tally=yes", "floating=0"])
    assert (s.contacts, s.energy_tally, s.floating) == (False, True, False)
    with pytest.raises(ParameterError, match="contacts"):
        preset("sea-ice", "tiny", contacts="no")
    with pytest.raises(ParameterError, match="break_log"):
        preset("sea-ice", "tiny").with_settings(["break_log=maybe"])


def test_minimal_deck_gives_the_same_G_as_all_features(tmp_path):
    """Pre-fracture G probe of the tiny preset: the minimal deck (no contacts,
    no gravity/buoyancy, no break log, no energy tally, no dumps; beam damping
    kept) agrees with the all-features deck within twice their combined
    uncertainty (the unloading ramp's G is known to 1-2 %; measured 1.6 %
    apart)."""
    full = measure("full", FULL, tmp_path)
    minimal = measure("minimal", MINIMAL, tmp_path)
    assert full["G_Pa"] > 1e8
    err = float(np.hypot(full["G_err_Pa"], minimal["G_err_Pa"]))
    assert 0 < err < 0.03 * full["G_Pa"]
    assert abs(minimal["G_Pa"] - full["G_Pa"]) < 2 * err
    assert not any(minimal["deck_has"].values()), minimal["deck_has"]
    assert all(full["deck_has"].values()), full["deck_has"]
