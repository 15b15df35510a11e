"""Probes and the rheology they give: G of a linear elastic block, the files
of `pyhidem analyze` on a tiny run."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pyhidem.deck import write_scene
from pyhidem.rheology import analyze, read_rheology, run_probes
from pyhidem.run import run_deck
from pyhidem.scene import preset

BIN = Path(sys.executable).parent


def _elastic_G(folder: Path, probe_strain: float, strain_max: float) -> float:
    """G probe on an unbreakable block loaded to strain_max."""
    scene = preset("sea-ice", "tiny", eps_c=1.0, alpha=0.0, strain_max=strain_max,
                   probe_fast_strain=probe_strain)
    write_scene(scene, folder)
    run_deck(None, folder)
    shutil.copy(folder / "checkpoints" / "final.restart", folder / "checkpoints" / "ckpt.d1.restart")
    run_probes(folder, progress=None)
    (row,) = analyze(folder, fit=False)
    assert row.d == 1.0
    return row.G_Pa


def test_G_of_a_linear_elastic_block(tmp_path):
    """An unbreakable block: the G probe gives the same stiffness (within 2 %)
    for probe strains 5e-5 and 2e-4 and at two loading levels (linear
    elasticity), and it lies between the bounds of the lattice: above 1e8 Pa and
    below the beam material's E = 1e9 Pa."""
    g1 = _elastic_G(tmp_path / "a", 5e-5, 1e-3)
    g2 = _elastic_G(tmp_path / "b", 2e-4, 1e-3)
    g3 = _elastic_G(tmp_path / "c", 1e-4, 2e-3)
    assert g2 == pytest.approx(g1, rel=0.02)
    assert g3 == pytest.approx(g1, rel=0.02)
    assert 1e8 < g1 < 1e9


def test_analyze_a_tiny_run_end_to_end(tmp_path):
    """deck -> run -> probe -> analyze on the tiny sea-ice preset writes
    rheology.csv (d, G_Pa, eta_Pa_s, tau_s; one row per checkpoint, d falling)
    and rheology.json (the same rows with units)."""
    for cmd in (["deck", "sea-ice", "--size", "tiny", "--out", str(tmp_path)],
                ["run", str(tmp_path), "--quiet"], ["probe", str(tmp_path), "--quiet"],
                ["analyze", str(tmp_path)]):
        subprocess.run([str(BIN / "pyhidem")] + cmd, check=True, capture_output=True)
    table = read_rheology(tmp_path)
    assert list(table) == ["d", "G_Pa", "eta_Pa_s", "tau_s"]
    n_ckpt = len(list((tmp_path / "checkpoints").glob("ckpt.d*.restart")))
    assert len(table["d"]) == n_ckpt >= 3
    assert np.all(np.diff(table["d"]) < 0)
    assert np.allclose(table["tau_s"], table["eta_Pa_s"] / table["G_Pa"], rtol=1e-4)
    doc = json.loads((tmp_path / "rheology.json").read_text())
    assert doc["units"]["G_Pa"] == "Pa" and doc["units"]["eta_Pa_s"] == "Pa s"
    assert len(doc["rows"]) == n_ckpt


def _fake_probe_log(path, t, eps, sig, damage=1.0):
    lines = ["run 0", "   Step         v_simt         v_sigx         v_sigy         v_epsx         v_epsy        v_damage"]
    for k, (ti, ei, si) in enumerate(zip(t, eps, sig)):
        lines.append(f"{k} {ti:.12g} 0 {si:.12g} 0 {ei:.12g} {damage}")
    lines.append("Loop time of 0.1 on 1 procs for 10 steps")
    path.write_text("\n".join(lines) + "\n")


def test_eta_from_two_rates_of_a_kelvin_voigt_solid(tmp_path):
    """sigma = G eps + eta deps/dt: the two-rate eta probe recovers eta (1e-6)
    whatever G, while the single-rate sigma/rate counts G eps as viscous."""
    from pyhidem.rheology import probe_eta
    G, eta, eps0, strain = 4e8, 3e7, 1e-3, 1e-3
    for i, rate in enumerate((0.01, 0.0025)):
        t = np.linspace(0.0, strain / rate, 201)
        eps = eps0 + rate * t
        _fake_probe_log(tmp_path / f"eta{i}.log", t, eps, G * eps + eta * rate)
    got, d0, d1 = probe_eta(tmp_path / "eta0.log", tmp_path / "eta1.log")
    assert got == pytest.approx(eta, rel=1e-6)
    apparent, _, _ = probe_eta(tmp_path / "eta0.log")
    assert apparent == pytest.approx(G * (eps0 + 0.75 * strain) / 0.01 + eta, rel=1e-3)  # elastic counted as viscous
