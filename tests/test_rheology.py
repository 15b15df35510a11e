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


def _elastic_probe(folder: Path, probe_strain: float, strain_max: float, **settings):
    """G and creep probes on an unbreakable block loaded to strain_max."""
    scene = preset("sea-ice", "tiny", eps_c=1.0, alpha=0.0, strain_max=strain_max,
                   probe_fast_strain=probe_strain, **settings)
    write_scene(scene, folder)
    run_deck(None, folder)
    shutil.copy(folder / "checkpoints" / "final.restart", folder / "checkpoints" / "ckpt.d1.restart")
    run_probes(folder, progress=None)
    (row,) = analyze(folder, fit=False)
    assert row.d == 1.0
    return row


def test_G_of_a_linear_elastic_block(tmp_path):
    """An unbreakable block: the G probe gives the same stiffness (within 2 %)
    for probe strains 5e-5 and 2e-4 and at two loading levels (linear
    elasticity), and it lies between the bounds of the lattice: above 1e8 Pa and
    below the beam material's E = 1e9 Pa."""
    r1 = _elastic_probe(tmp_path / "a", 5e-5, 1e-3)
    r2 = _elastic_probe(tmp_path / "b", 2e-4, 1e-3)
    r3 = _elastic_probe(tmp_path / "c", 1e-4, 2e-3)
    g1 = r1.G_Pa
    assert r2.G_Pa == pytest.approx(g1, rel=0.02)
    assert r3.G_Pa == pytest.approx(g1, rel=0.02)
    assert 1e8 < g1 < 1e9
    # the same block under its held stress does not creep: eta is only bounded
    # below (1e10 Pa s over this 0.9 s window), far above fragmented ice (1e6-1e9 Pa s)
    for r in (r1, r2, r3):
        assert not r.eta_resolved
        assert r.eta_Pa_s > 1e10


def test_G_inf_of_a_linear_elastic_block(tmp_path):
    """The instantaneous (affine) stiffness of an unbreakable block against the
    boundary probe's relaxed G: two measures of one stiffness under different
    loadings (uniaxial strain at one instant; uniaxial stress after transits of
    relaxation, free surfaces included). On a perfect FCC lattice (every
    particle a centre of symmetry: the affine strain is the equilibrium one in
    the bulk) and on the preset's perturbed lattice they agree within 5 %
    (measured: -2.8 % and -0.9 %). Central differences of 1e-5 and 1e-6 agree to 1e-3
    (linear response), and a block loaded twice as far has the same G_inf (2 %)."""
    perfect = _elastic_probe(tmp_path / "p", 1e-4, 1e-3, perturbation=0.0)
    assert perfect.G_inf_Pa == pytest.approx(perfect.G_Pa, rel=0.05)
    r1 = _elastic_probe(tmp_path / "a", 1e-4, 1e-3)
    r2 = _elastic_probe(tmp_path / "b", 1e-4, 1e-3, probe_instant_strain=1e-6)
    r3 = _elastic_probe(tmp_path / "c", 1e-4, 2e-3)
    assert r1.G_inf_Pa == pytest.approx(r1.G_Pa, rel=0.05)
    assert r2.G_inf_Pa == pytest.approx(r1.G_inf_Pa, rel=1e-3)
    assert r3.G_inf_Pa == pytest.approx(r1.G_inf_Pa, rel=0.02)
    assert r1.tau_inf_s == pytest.approx(r1.eta_Pa_s / r1.G_inf_Pa)


@pytest.mark.mpi
def test_G_inf_on_two_ranks(tmp_path):
    """The affine steps and the virial sum do not depend on the domain
    decomposition: G_inf of the same checkpoint on 1 and 2 ranks agree to 1e-9."""
    scene = preset("sea-ice", "tiny", eps_c=1.0, alpha=0.0, strain_max=1e-3)
    write_scene(scene, tmp_path)
    run_deck(None, tmp_path)
    shutil.copy(tmp_path / "checkpoints" / "final.restart", tmp_path / "checkpoints" / "ckpt.d1.restart")
    from pyhidem.rheology import probe_G_inf
    got = []
    for np_ in (1, 2):
        (log,) = [p for p in run_probes(tmp_path, np=np_, progress=None) if p.name.startswith("G.")]
        got.append(probe_G_inf(log))
    assert got[0] > 1e8
    assert got[1] == pytest.approx(got[0], rel=1e-9)


def test_probe_G_inf_reads_the_central_difference(tmp_path):
    from pyhidem.rheology import probe_G_inf
    log = tmp_path / "G.log"
    log.write_text("x\nPROBE G inst strain 1e-05 splus 5000 sminus -3000\ny\n")
    assert probe_G_inf(log) == pytest.approx(8000 / 2e-5)
    log.write_text("no instantaneous step here\n")
    assert np.isnan(probe_G_inf(log))
    log.write_text("PROBE G inst strain 0 splus 2 sminus 0\n")
    with pytest.raises(ValueError, match="strain 0"):
        probe_G_inf(log)


def test_analyze_a_tiny_run_end_to_end(tmp_path):
    """deck -> run -> probe -> analyze on the tiny sea-ice preset writes
    rheology.csv (d, G_Pa, eta_Pa_s, tau_s; one row per checkpoint, d falling)
    and rheology.json (the same rows with units)."""
    for cmd in (["deck", "sea-ice", "--size", "tiny", "--out", str(tmp_path)],
                ["run", str(tmp_path), "--quiet"], ["probe", str(tmp_path), "--quiet"],
                ["analyze", str(tmp_path)]):
        subprocess.run([str(BIN / "pyhidem")] + cmd, check=True, capture_output=True)
    table = read_rheology(tmp_path)
    assert list(table) == ["d", "G_Pa", "eta_Pa_s", "tau_s", "G_inf_Pa", "tau_inf_s"]
    # the instantaneous stiffness is measured at every level, rubble included
    assert np.all(table["G_inf_Pa"] > 0)
    assert np.allclose(table["tau_inf_s"], table["eta_Pa_s"] / table["G_inf_Pa"], rtol=1e-4)
    n_ckpt = len(list((tmp_path / "checkpoints").glob("ckpt.d*.restart")))
    assert len(table["d"]) == n_ckpt >= 3
    assert np.all(np.diff(table["d"]) < 0)
    assert np.allclose(table["tau_s"], table["eta_Pa_s"] / table["G_Pa"], rtol=1e-4, equal_nan=True)
    doc = json.loads((tmp_path / "rheology.json").read_text())
    assert doc["units"]["G_Pa"] == "Pa" and doc["units"]["eta_Pa_s"] == "Pa s"
    assert len(doc["rows"]) == n_ckpt
    # G is written only where the probe measured a stiffness (nan otherwise)
    for row, G in zip(doc["rows"], table["G_Pa"]):
        assert np.isnan(G) == (not row["G_reliable"])
        if row["G_reliable"]:
            assert G == pytest.approx(row["G_Pa"], rel=1e-5) and G > 0


def _fake_probe_log(path, t, eps, sig, damage=1.0):
    lines = ["run 0", "   Step         v_simt         v_sigx         v_sigy         v_epsx         v_epsy        v_damage"]
    for k, (ti, ei, si) in enumerate(zip(t, eps, sig)):
        lines.append(f"{k} {ti:.12g} 0 {si:.12g} 0 {ei:.12g} {damage}")
    lines.append("Loop time of 0.1 on 1 procs for 10 steps")
    path.write_text("\n".join(lines) + "\n")


def test_eta_from_the_creep_of_a_maxwell_body(tmp_path):
    """Under a held stress a Maxwell body creeps at sigma/eta after its elastic
    step: the creep probe recovers eta within 1 % through elastic ringing
    (a damped oscillation of the strain, 5 % of the creep strain)."""
    from pyhidem.rheology import probe_eta
    G, eta, sigma = 4e8, 3e7, 2e5
    t = np.linspace(0.0, 2.0, 401)
    eps = sigma / G + sigma / eta * t + 0.05 * sigma / eta * 2.0 * np.exp(-t / 0.5) * np.sin(40 * t)
    _fake_probe_log(tmp_path / "eta.log", t, eps, np.full_like(t, sigma))
    got, d0, d1, resolved = probe_eta(tmp_path / "eta.log")
    assert resolved
    assert got == pytest.approx(eta, rel=0.01)


def test_eta_of_an_elastic_solid_is_a_lower_bound(tmp_path):
    """A solid that stops straining under the held stress (strain constant up
    to ringing and noise of 1e-9): the creep is not resolved, and the value
    returned is a lower bound far above any eta the window could resolve,
    consistent with the data (sigma / bound below the noise slope)."""
    from pyhidem.rheology import probe_eta
    rng = np.random.default_rng(3)
    sigma = 2e5
    t = np.linspace(0.0, 2.0, 401)
    eps = 5e-4 + 1e-7 * np.exp(-t / 0.3) * np.sin(40 * t) + 1e-9 * rng.standard_normal(t.size)
    _fake_probe_log(tmp_path / "eta.log", t, eps, np.full_like(t, sigma))
    got, _, _, resolved = probe_eta(tmp_path / "eta.log")
    assert not resolved
    assert got > 1e13          # sigma / eta below ~1e-8 1/s, i.e. 2e-8 of strain over the window
    slope = np.polyfit(t[200:], eps[200:], 1)[0]
    assert sigma / got > abs(slope)


def test_transition_summary_finds_the_largest_eta_drop():
    """The demo's transition line: the largest fall of eta between neighbouring
    levels (here 4 orders between d = 0.70 and 0.68), G on either side from
    clean probes only (the G inside the avalanche is skipped)."""
    from pyhidem.demo import format_table, transition_summary
    from pyhidem.rheology import ProbeResult
    rows = [ProbeResult("d0.9", 0.90, 0.90, 9e8, 1e12, False, 0.90),
            ProbeResult("d0.7", 0.70, 0.70, 7e8, 1e11, False, 0.70),
            ProbeResult("d0.68", 0.68, 0.40, -3e8, 1e7, True, 0.40),     # inside the avalanche
            ProbeResult("d0.3", 0.30, 0.30, 1e8, 1e6, True, 0.30)]
    assert not rows[2].G_reliable and rows[3].G_reliable
    text = transition_summary(rows)
    assert "at least 4.00 orders" in text and "d = 0.7000 and d = 0.6800" in text
    assert "7e+08 Pa at d = 0.7000 and 1e+08 Pa at d = 0.3000" in text
    table = format_table(rows)
    assert table.count(">=") >= 4 and "*" in table


def test_figure4_without_any_clean_G(tmp_path):
    """A run whose G probes were all inside the avalanche (G all nan) still
    gets its Figure 4 (eta and its lower bounds drawn, the G panel says so)."""
    from pyhidem.theory import figure4
    d = np.array([0.9, 0.8, 0.7, 0.6])
    path = figure4(d, np.full(4, np.nan), np.array([1e11, 1e10, 1e7, 1e6]), None, tmp_path / "f4.png",
                   eta_lower=np.array([True, True, False, False]))
    assert path.stat().st_size > 10_000


def test_eta_of_a_runaway_creep(tmp_path):
    """Ice that runs away under the held stress stops the probe early (few
    thermo rows): eta is the held stress over the mean rate (exact here), and a
    short log whose strain did not grow is an error, not a number."""
    from pyhidem.rheology import probe_eta
    t = np.linspace(0.0, 0.05, 12)
    _fake_probe_log(tmp_path / "run.log", t, 1e-3 + 0.2 * t, np.full_like(t, 5e4))
    eta, _, _, resolved = probe_eta(tmp_path / "run.log")
    assert resolved and eta == pytest.approx(5e4 / 0.2, rel=1e-9)
    _fake_probe_log(tmp_path / "flat.log", t, np.full_like(t, 1e-3), np.full_like(t, 5e4))
    with pytest.raises(ValueError, match="did not grow"):
        probe_eta(tmp_path / "flat.log")
