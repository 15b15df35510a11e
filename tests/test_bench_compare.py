"""The bpm variants of pyhidem's decks (pyhidem.bpm.bpm_deck, used by
bench/bench_compare.py): the rewrite leaves no hidem/beam command, runs, and
the intact tiny slab's G from the probe agrees with hidem/beam's (the mapping
is exact to first order; bpm/spring has no bending, so its G is lower)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from pyhidem.bpm import bpm_deck
from pyhidem.deck import write_scene
from pyhidem.scene import preset

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))
from bench_features import measure  # noqa: E402


def _commands(text):
    return [ln.split() for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]


@pytest.mark.parametrize("style", ["bpm/rotational", "bpm/spring"])
def test_rewrite_replaces_every_hidem_command(tmp_path, style):
    scene = preset("sea-ice", "tiny")
    info = write_scene(scene, tmp_path)
    for name in ["in.lammps"] + [p.name for p in sorted(tmp_path.glob("probe_*.lammps"))]:
        text = bpm_deck((tmp_path / name).read_text(), scene, style, info.n_bonds)
        cmds = _commands(text)
        assert not any("hidem" in w for c in cmds for w in c), name
        first_box = min(i for i, c in enumerate(cmds) if c[0] in ("read_data", "read_restart"))
        styles = [i for i, c in enumerate(cmds) if c[0] == "bond_style"]
        assert styles and all(i > first_box for i in styles), name
        assert all(cmds[i][1:] == [style, "smooth", "no", "overlay/pair", "yes"] for i in styles)
        coeffs = [c for c in cmds if c[0] == "bond_coeff"]
        assert coeffs and all(len(c) == 2 + (12 if style == "bpm/rotational" else 3) for c in coeffs)
        assert any(c[0] == "compute" and "nbond/atom" in c for c in cmds)
    with pytest.raises(ValueError):
        bpm_deck("bond_style hidem/beam\n", scene, "bpm/harmonic", 1)


def test_intact_G_agrees_with_bpm_rotational(tmp_path):
    """Pre-fracture G probe of the tiny scene: bpm/rotational with the mapped
    coefficients within 1 % of hidem/beam; bpm/spring (axial springs only, no
    bending or shear stiffness: another lattice) differs by more than 1 %."""

    def rewrite(style):
        return lambda text, scene, info: bpm_deck(text, scene, style, info.n_bonds)

    h = measure("hidem", {}, tmp_path)
    r = measure("rot", {}, tmp_path, rewrite=rewrite("bpm/rotational"))
    s = measure("spring", {}, tmp_path, rewrite=rewrite("bpm/spring"))
    assert h["G_Pa"] > 1e8
    assert r["G_Pa"] == pytest.approx(h["G_Pa"], rel=0.01)
    assert abs(s["G_Pa"] / h["G_Pa"] - 1) > 0.01
    assert r["deck_has"]["pair_style"] and s["deck_has"]["buoyancy"]
