"""Scenes and decks: presets, validation, the compression protocol end to end,
the floating slab, resume from restart."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import read_thermo, run_lmp

from pyhidem.deck import estimate, write_scene
from pyhidem.launch import run_deck
from pyhidem.scene import ParameterError, preset
from pyhidem.timestep import choose_timestep
from pyhidem.validation import FloatingSlab


def _loading_block(log_text: str) -> dict:
    """The loading phase's thermo, its runs joined (the repeated rows dropped)."""
    from pyhidem.dumps import merge_thermo

    blocks = [b for b in read_thermo(log_text) if "v_sigy" in b]
    return merge_thermo(blocks, list(blocks[0]))


def _check_compression_run(folder: Path, screen: str, min_pre: int = 5):
    assert "DONE step" in screen
    th = _loading_block((folder / "log.lammps").read_text())
    d, eps, sig, nb = th["v_damage"], th["v_epsy"], th["v_sigy"], th["f_hidem_beam[1]"]
    run = json.loads((folder / "run.json").read_text())
    assert th["Step"][-1] == run["total_steps"]
    # before the first break, once the start's transient is over (the plates
    # meeting the ice, which settled under its edge pressure: the boundary
    # rings by a few kPa while its speed ramps up over 5 transits), strain
    # grows and stress with it (1e-9 relative slack)
    pre = np.nonzero(nb > 0)[0][0]
    deck = (folder / "in.lammps").read_text()
    t0 = sum(float(re.search(rf"variable\s+{v} equal (\S+)", deck).group(1)) for v in ("tload", "tramp"))
    k0 = int(np.searchsorted(th["v_simt"], t0))
    assert pre - k0 > min_pre
    assert np.all(np.diff(eps[k0:pre]) > 0)
    assert np.all(np.diff(sig[k0:pre]) > -1e-9 * np.abs(sig[:pre]).max())
    assert sig[pre - 1] > 0
    # then the ice fractures (under the signed criterion the tiny slab splits
    # once, to d = 0.67, and then holds its confined pieces): damage falls,
    # never rises
    assert np.all(np.diff(d) <= 1e-12) and d[-1] < 0.8
    ckpts = sorted((folder / "checkpoints").glob("ckpt.*.restart"))
    assert len(ckpts) >= 3
    breaks = [ln for ln in open(folder / "breaks.txt") if not ln.startswith("#")]
    assert len(breaks) == int(nb[-1])
    return th


@pytest.mark.parametrize("np_", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_tiny_compression_end_to_end(tmp_path, np_):
    """`pyhidem deck sea-ice --size tiny` then `lmp -in in.lammps` (1 and 2 ranks):
    the run reaches its last step, sigma_y rises monotonically with eps_y before
    the first break, the ice then fractures (d < 0.8), checkpoints are written at
    the damage levels and every break is logged."""
    info = write_scene(preset("sea-ice", "tiny"), tmp_path)
    proc = run_lmp(None if False else info.deck.read_text(), tmp_path, np_=np_)
    th = _check_compression_run(tmp_path, proc.stdout)
    assert _young_against_bond_sum(tmp_path, th, preset("sea-ice", "tiny")) == pytest.approx(1.0, abs=0.05)


def _young_against_bond_sum(folder: Path, th: dict, scene) -> float:
    """The small-strain modulus along y (x under a constant pressure, z free)
    over the lattice's Young's modulus, 1/S22 of pyhidem.elastic's constants
    scaled to the finite, porous body by the bond sum (C22 - C12) over the data
    file's own bonds (tests/test_probes.py). Error budget: the perturbed lattice
    relaxes below the affine sum, the contacts add to it."""
    from test_probes import _beam_springs, affine_bond_sum

    from pyhidem.elastic import scene_constants, uniaxial

    C = scene_constants(scene)
    per_bond_sum = uniaxial(C)[0] / (C[1, 1] - C[0, 1])  # 1 + nu = 1.190 for the cube lattice
    pre = np.nonzero(th["f_hidem_beam[1]"] > 0)[0][0]
    k = pre // 2
    modulus = th["v_sigy"][k] / th["v_epsy"][k]
    return modulus / (per_bond_sum * affine_bond_sum(folder, *_beam_springs(scene)))


def test_the_turned_lattice_is_stiffer_along_y(tmp_path):
    """The FCC beam lattice is cubic (Zener ratio 1.31), so a slab turned 45
    degrees about z (lattice_orientation = diagonal) loads along [110]: its
    modulus along y is that of the cubic constants rotated (pyhidem.elastic),
    scaled to its own bonds as for the cube lattice (measured +1.3 %, the cube
    lattice +2.3 %; allowed 5 %), and its lateral ratio eps_x/eps_y falls from
    the cube lattice's 0.19 to 0.059 (measured 0.043, and 0.182 for the cube
    lattice: the finite slab's, below the infinite lattice's; allowed 0.03)."""
    from pyhidem.elastic import scene_constants, uniaxial

    scene = preset("sea-ice", "tiny", lattice_orientation="diagonal")
    write_scene(scene, tmp_path)
    run_deck(None, tmp_path)
    th = _loading_block((tmp_path / "log.lammps").read_text())
    assert _young_against_bond_sum(tmp_path, th, scene) == pytest.approx(1.0, abs=0.05)
    pre = np.nonzero(th["f_hidem_beam[1]"] > 0)[0][0]
    k = pre // 2
    lateral = -th["v_epsx"][k] / th["v_epsy"][k]
    assert lateral == pytest.approx(uniaxial(scene_constants(scene))[1][0], abs=0.03)


def test_resume_deck_continues_from_a_restart(tmp_path):
    """The resume deck from a restart in the middle ends with the uninterrupted
    run's DONE line (step, time, damage, breaks) and break log, to the last
    digit (more in test_folder_resume.py)."""
    from pyhidem.folder import cut_back

    info = write_scene(preset("sea-ice", "tiny"), tmp_path)
    first = run_lmp(info.deck.read_text(), tmp_path).stdout
    done = re.findall(r"^DONE step .*$", first, re.M)[-1]
    breaks = (tmp_path / "breaks.txt").read_text()
    restarts = sorted((tmp_path / "restart").glob("restart.*.restart"), key=lambda p: int(p.name.split(".")[1]))
    mid = restarts[len(restarts) // 2]
    # what pyhidem run does before a resume: the break log (and the rest) back to its step
    cut_back(tmp_path, int(mid.name.split(".")[1]), "restart/restart.*.restart")
    cmd = [
        str(Path(sys.executable).parent / "lmp"),
        "-in",
        "in.resume.lammps",
        "-var",
        "restart_file",
        str(mid.relative_to(tmp_path)),
        "-log",
        "log.resume",
    ]
    out = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, check=True).stdout
    total = json.loads((tmp_path / "run.json").read_text())["total_steps"]
    assert f"DONE step {total} " in done
    assert re.findall(r"^DONE step .*$", out, re.M)[-1] == done
    assert (tmp_path / "breaks.txt").read_text() == breaks


def test_floating_slab_reaches_its_draft(tmp_path):
    """A bonded slab dropped 0.3 m above its floating position rests with draft
    rho_i/rho_w H. Error budget: the heave left after the deck's settling and
    the slab's thickness taken from its layers; measured +0.17 %, allowed
    0.5 %."""
    slab = FloatingSlab()
    deck, expected = slab.write(tmp_path)
    proc = run_lmp(deck, tmp_path)
    got = float(re.search(r"DRAFT_M (\S+)", proc.stdout).group(1))
    assert got == pytest.approx(expected, rel=0.005)


def test_time_step_far_above_hidem():
    """The chosen step comes from the stiffest mode (the beams) with the default
    safety 0.7 (half the measured stability limit, bench_timestep.py), and is
    several times HiDEM's fixed 1e-4 s for both presets."""
    for name in ("sea-ice", "ice-shelf"):
        s = preset(name, "demo")
        assert s.safety == 0.7
        dt, bounds, reason = choose_timestep(s)
        assert dt == pytest.approx(0.7 * min(bounds.values()))
        assert min(bounds, key=bounds.get) == "beams" and "beams" in reason
        assert dt > 3e-4  # > 3x HiDEM (beams damped at ratio 0.1 lower the bound by 0.71)


def test_deck_holds_only_what_the_scene_needs(tmp_path):
    info = write_scene(preset("sea-ice", "tiny"), tmp_path)
    text = info.deck.read_text()
    assert "dump " not in text  # no dumps unless asked for
    assert "fix             float all buoyancy" in text and "pair_style      granular" in text
    info2 = write_scene(preset("sea-ice", "tiny", dump_every=100), tmp_path / "dumps")
    assert "dump            atoms all custom 100" in info2.deck.read_text()


def test_paper_size_is_estimated_not_built(tmp_path):
    est = estimate(preset("sea-ice", "paper"))
    assert est["particles"] > 1e8 and est["core_hours"] > 1e4
    out = subprocess.run(
        [
            str(Path(sys.executable).parent / "pyhidem"),
            "deck",
            "sea-ice",
            "--size",
            "paper",
            "--out",
            str(tmp_path / "paper"),
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "core-hours" in out and "add --yes" in out and not (tmp_path / "paper" / "ice.data").exists()


@pytest.mark.parametrize(
    "changes,needle",
    [
        (dict(thickness=-1.0), "thickness must be a finite number > 0"),
        (dict(d0=12.0), "d0 = 12.0 m must not exceed thickness"),
        (dict(strain_rate=10.0), "is not quasi-static"),
        (dict(porosity=1.2), "porosity must be in [0, 1)"),
        (dict(perturbation=0.3), "perturbation must be in [0, 0.1036)"),
        (dict(rho_i=1100.0), "must be < rho_w"),
        (dict(nu=0.5), "nu must be in (-1, 0.5)"),
        (dict(lx=4.0), "lx = 4.0 m must be >= 4 d0"),
        (dict(checkpoints=(0.9, 1.5)), "checkpoints must be damage levels in (0, 1)"),
    ],
)
def test_scene_validation_names_the_parameter(changes, needle):
    with pytest.raises(ParameterError) as info:
        preset("sea-ice", "tiny", **changes)
    assert needle in str(info.value)


def test_set_overrides_by_name_and_rejects_unknown():
    s = preset("sea-ice", "tiny").with_settings(["strain_rate=0.01", "dt=auto", "checkpoints=0.9,0.8"])
    assert s.strain_rate == 0.01 and s.dt is None and s.checkpoints == (0.9, 0.8)
    with pytest.raises(ParameterError, match="unknown scene parameter 'colour'"):
        preset("sea-ice", "tiny").with_settings(["colour=red"])
    with pytest.raises(ParameterError, match="is not a valid"):
        preset("sea-ice", "tiny").with_settings(["strain_rate=fast"])
    proc = subprocess.run(
        [
            str(Path(sys.executable).parent / "pyhidem"),
            "deck",
            "sea-ice",
            "--out",
            "/nonexistent/x",
            "--set",
            "thickness=-3",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "thickness must be a finite number > 0" in proc.stderr


@pytest.mark.mpi
def test_second_run_keeps_beam_energy_on_two_ranks(tmp_path):
    """Regression: the setup of a second run re-sorts atoms and rebuilds ghosts
    on every rank; the beams' energy must be the same before and after (it once
    jumped by 8 orders of magnitude when references stuck to old atom indices)."""
    info = write_scene(preset("sea-ice", "tiny"), tmp_path)
    text = info.deck.read_text()
    cut = text.index("# --- loading")
    deck = (
        text[:cut].replace(
            "bond_coeff      *",
            "thermo_style custom step ebond\nthermo_modify format float %.12g\nbond_coeff      *",
            1,
        )
        + "run 0\nrun 0\n"
    )
    run_lmp(deck, tmp_path, np_=2, name="in.two")
    blocks = [b for b in read_thermo((tmp_path / "log.lammps").read_text()) if "E_bond" in b]
    e1, e2, e3 = blocks[-3]["E_bond"][-1], blocks[-2]["E_bond"][0], blocks[-1]["E_bond"][0]
    assert e2 == pytest.approx(e1, rel=1e-9) and e3 == pytest.approx(e1, rel=1e-9)
    assert 0 < e1 < 1e4  # gravity and buoyancy load the beams a little


def test_pyhidem_run_equals_running_by_hand(tmp_path):
    """`pyhidem run DIR` and `cd DIR && lmp -in in.lammps` give the same final
    state (serial runs are deterministic)."""
    bin_ = Path(sys.executable).parent
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        subprocess.run(
            [str(bin_ / "pyhidem"), "deck", "sea-ice", "--size", "tiny", "--out", str(d)],
            check=True,
            capture_output=True,
        )
    subprocess.run([str(bin_ / "pyhidem"), "run", str(a), "--quiet"], check=True, capture_output=True)
    out = subprocess.run(
        [str(bin_ / "lmp"), "-in", "in.lammps"], cwd=b, check=True, capture_output=True, text=True
    ).stdout
    done_b = re.search(r"DONE .*", out).group(0)
    done_a = re.findall(r"^DONE step \d.*", (a / "log.lammps").read_text(), re.M)[-1]
    assert done_a == done_b


def test_tension_bar_validation_scene(tmp_path):
    """The uniaxial tension bar: stress linear in strain before the first break
    (fit residual < 25 % of the stress scale: elastic waves ride on it); its
    slope against the bulk lattice's Young's modulus along [100], 1/S11 from
    the beams' springs (6.30e8 Pa): the 4 x 4 d0 section's surfaces miss
    bonds, measured 0.771 of it, allowed 0.72-0.82; the first break where the
    strain concentrates next to the pulled layers, measured at 1.58 eps_c of
    bar strain, allowed 1.4-1.8 eps_c (the dynamic overshoot of the loading
    at 0.005 1/s); no stress left once the bar has come apart, every break
    logged."""
    from pyhidem.validation import TensionBar

    bar = TensionBar()
    run_lmp(bar.write(tmp_path), tmp_path)
    th = read_thermo((tmp_path / "log.lammps").read_text())[-1]
    eps, sig, nb = th["v_strain"], th["v_stress"], th["f_hidem_beam[1]"]
    first = np.nonzero(nb > 0)[0][0]
    slope, icpt = np.polyfit(eps[:first], sig[:first], 1)
    resid = sig[:first] - (slope * eps[:first] + icpt)
    from pyhidem.elastic import beam_springs, lattice_constants

    C = lattice_constants(*beam_springs(bar.E, 0.0, 0.6 * bar.d0, bar.d0), bar.d0)
    E100 = 1.0 / np.linalg.inv(C)[0, 0]
    assert 0.72 < slope / E100 < 0.82
    assert np.abs(resid).max() < 0.25 * np.abs(sig[:first]).max()
    assert 1.4 * bar.eps_c < eps[first] < 1.8 * bar.eps_c
    assert abs(sig[-1]) < 1e-3 * np.abs(sig[:first]).max()
    breaks = [ln for ln in open(tmp_path / "breaks.txt") if not ln.startswith("#")]
    assert len(breaks) == int(nb[-1])


def test_ice_shelf_preset_is_a_raster_body_of_varying_thickness(tmp_path):
    """ice-shelf: thickness growing along x from `thickness` to `thickness_max`
    (as the demo and paper presets have it; the tiny preset is uniform, see
    scene.py), floating in hydrostatic balance; the run fractures end to end.
    A tiny body's columns are a few particles thick, so it floats tilted at
    rest, and the deck says so."""
    s = preset("ice-shelf", "tiny", thickness_max=140.0)
    assert preset("ice-shelf", "demo").thickness_max > preset("ice-shelf", "demo").thickness
    with pytest.warns(UserWarning, match="floats tilted at rest"):
        info = write_scene(s, tmp_path)
    from pyhidem.datafile import read_data

    data = read_data(info.data_file)
    x, z = data.positions[:, 0], data.positions[:, 2]
    thin, thick = x < x.min() + 0.25 * np.ptp(x), x > x.max() - 0.25 * np.ptp(x)
    assert np.ptp(z[thick]) > np.ptp(z[thin]) + s.d0  # thicker where x is larger
    # hydrostatic: the base sits deeper where the ice is thicker, about rho_i/rho_w of the gain
    assert z[thick].min() < z[thin].min() - 0.5 * s.rho_i / s.rho_w * (s.thickness_max - s.thickness) * 0.5
    proc = run_lmp(info.deck.read_text(), tmp_path)
    assert "DONE step" in proc.stdout
    th = _loading_block((tmp_path / "log.lammps").read_text())
    assert np.all(np.diff(th["v_damage"]) <= 1e-12) and th["v_damage"][-1] < 0.9
    assert len(list((tmp_path / "checkpoints").glob("ckpt.*.restart"))) >= 3


def test_damage_counts_the_beams_left_out_by_porosity(tmp_path):
    """With porosity p the run starts at d = 1 - p (the beams left out of the
    data file count as broken), to within the rounding of p times the count."""
    s = preset("sea-ice", "tiny", porosity=0.2, strain_max=0.0005)
    info = write_scene(s, tmp_path)
    run_lmp(info.deck.read_text(), tmp_path)
    th = _loading_block((tmp_path / "log.lammps").read_text())
    full = info.n_bonds + info.n_bonds_left_out
    assert th["v_damage"][0] == pytest.approx(info.n_bonds / full, rel=1e-9)
    assert th["v_damage"][0] == pytest.approx(0.8, abs=1e-3)


def test_python_api_write_and_run(tmp_path):
    """The Python API reaches as far as the CLI: Scene.write() then Scene.run()."""
    s = preset("sea-ice", "tiny", strain_max=0.0005)
    info = s.write(tmp_path)
    assert info.deck.exists() and info.n_atoms > 500
    res = s.run(tmp_path, progress=None)
    assert res.returncode == 0 and res.steps_done == info.total_steps


def test_strong_beam_damping_lowers_the_time_step_and_stays_stable(tmp_path):
    """Explicit damping shrinks Verlet's stability region: with beam_damping 0.5
    the chosen step is smaller (by sqrt(1+z^2)-z for the stiffest mode's ratio z)
    and the run is stable (it went unstable at step 27 when damping was ignored)."""
    weak, strong = preset("sea-ice", "tiny"), preset("sea-ice", "tiny", beam_damping=0.5, strain_max=0.002)
    assert choose_timestep(strong)[0] < 0.5 * choose_timestep(weak)[0]
    info = write_scene(strong, tmp_path)
    proc = run_lmp(info.deck.read_text(), tmp_path)
    assert "DONE step" in proc.stdout


def test_strength_classes_weibull_levels_and_validation():
    """Scene.strength_weibull: the classes' eps_c are Weibull quantiles with
    mean eps_c (to 1e-12), increasing, wider for a smaller modulus; bad values
    name the parameter."""
    s = preset("sea-ice", "tiny", strength_weibull=3.0, strength_types=16)
    lv = np.array(s.strength_levels())
    assert len(lv) == 16 and np.all(np.diff(lv) > 0)
    assert lv.mean() == pytest.approx(s.eps_c, rel=1e-12)
    wide = np.array(preset("sea-ice", "tiny", strength_weibull=1.5).strength_levels())
    assert wide.std() > lv.std()
    assert preset("sea-ice", "tiny").strength_levels() == [2e-4]
    for bad, msg in (
        (dict(strength_weibull=0.0), "strength_weibull"),
        (dict(strength_weibull=2.0, strength_types=0), "strength_types"),
        # weakest of 10 classes at m = 0.3: (-ln 0.95)^(1/0.3) / mean = 1.1e-4 x eps_c
        (dict(strength_weibull=0.3, strength_types=10), "weakest class"),
    ):
        with pytest.raises(ParameterError, match=msg):
            preset("sea-ice", "tiny", **bad)
    # the limit is the weakest class against 1e-3 of the mean, not the modulus alone:
    # m = 1 with 100 classes puts the weakest at 5.0e-3 of the mean and is allowed
    weakest = min(preset("sea-ice", "tiny", strength_weibull=1.0, strength_types=100).strength_levels())
    assert weakest / 2e-4 == pytest.approx(5.03e-3, rel=0.01)


def test_strength_classes_in_the_data_file_and_the_run(tmp_path):
    """With strength classes the data file holds one bond type per beam (all 16
    used, about equally), the deck one bond_coeff per class with its eps_c, and
    in the run the weak classes break first: the median class of the first 5 %
    of breaks is below that of all breaks."""
    from pyhidem.datafile import read_data
    from pyhidem.dumps import read_break_log

    scene = preset("sea-ice", "tiny", strength_weibull=2.0)
    info = write_scene(scene, tmp_path)
    data = read_data(info.data_file)
    counts = np.bincount(data.bond_types, minlength=17)[1:]
    assert counts.min() > 0.7 * counts.mean() and counts.sum() == info.n_bonds
    text = info.deck.read_text()
    for k, e in enumerate(scene.strength_levels(), start=1):
        assert f"bond_coeff      {k} {scene.E!r} {scene.nu!r} {scene.w!r} {e!r} " in text
    run_deck(None, tmp_path)
    brk = read_break_log(tmp_path / "breaks.txt")
    types = np.asarray(brk["type"], dtype=int)
    assert len(types) > 200
    first = types[: max(10, len(types) // 20)]
    assert np.median(first) < np.median(types)


def test_write_data_refuses_bond_types_of_the_wrong_length(tmp_path):
    from pyhidem.datafile import write_data
    from pyhidem.lattice import Slab

    body = Slab(lx=8.0, ly=8.0, thickness=2.0, d0=2.0).build()
    with pytest.raises(ValueError, match="bond_type must be one integer >= 1 or one per bond"):
        write_data(tmp_path / "x.data", body, bond_type=np.ones(len(body.bonds) - 1, dtype=np.int64))
    with pytest.raises(ValueError, match="bond_type"):
        write_data(tmp_path / "x.data", body, bond_type=np.zeros(len(body.bonds), dtype=np.int64))


def test_dynamic_loading_warning():
    """A loading that adds more strain per elastic crossing of min(L, 5 H) than
    2e-4 1/s does in the demo scene (0.048 eps_c, the fastest rate measured not
    to change its fracture) warns, with the rate that is within it: the tiny
    preset (1e-3 1/s in 24 m) and the demo scene at 4e-4 1/s (2x) do; the demo
    preset and the demo scene at the study's rate do not."""
    import warnings

    from pyhidem.scene import QUASI_STATIC_STRAIN_PER_CROSSING as QC
    from pyhidem.scene import DynamicLoadingWarning
    from pyhidem.study import STUDY_RATE

    with pytest.warns(DynamicLoadingWarning, match="not rate-converged") as w:
        s = preset("sea-ice", "tiny")
    t_reach = min(max(s.lx, s.ly), 5 * s.thickness) / s.wave_speed
    assert f"strain_rate <= {QC * s.eps_c / t_reach:.3g} 1/s is within it" in str(w[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DynamicLoadingWarning)
        demo = preset("sea-ice", "demo")
        preset("sea-ice", "demo", strain_rate=STUDY_RATE)
    assert demo.strain_per_crossing()[2] == pytest.approx(QC, rel=0.01) and demo.rate_excess() is None
    with pytest.warns(DynamicLoadingWarning, match="elastic wave crosses 50 m"):
        ex = preset("sea-ice", "demo", strain_rate=4e-4).rate_excess()
    assert ex["factor"] == pytest.approx(2.0, rel=0.01)


def _loading_with_virial_sxx(scene, folder):
    """Run ``scene`` in ``folder`` with the internal (virial) sigma_xx of all
    particles over the volume area_x Wx0 added to the thermo (``v_sxx_int``);
    (the loading's thermo, the DeckInfo)."""
    from pyhidem.dumps import merge_thermo

    info = write_scene(scene, folder)
    info.deck.write_text(
        info.deck.read_text().replace(
            "thermo_style    custom step v_simt",
            "compute         vir all stress/atom NULL virial\n"
            "compute         virsum all reduce sum c_vir[1]\n"
            "variable        sxx_int equal -c_virsum/(v_area_x*v_Wx0)\n"
            "thermo_style    custom step v_simt v_sxx_int",
        )
    )
    run_deck(None, info.folder)
    blocks = [b for b in read_thermo((info.folder / "log.lammps").read_text()) if "v_sigy" in b]
    return merge_thermo(blocks, list(blocks[0])), info


def test_edges_confinement_acts_from_the_start_of_the_loading(tmp_path):
    """confinement = edges: thermo sigma_x is the set pressure at every row of
    the loading, and the ice really carries it: the internal (virial) stress
    sigma_xx of all particles, averaged over the loading of an unbreakable
    slab (no gravity, so that only the edges load it in x) over the volume
    area_x Wx0 (the edge force times the edge columns' distance is its
    virial in equilibrium), is the pressure within 10 % (the time mean after
    the first tenth of the loading; measured -0.4 %, rows scattering by 21 %
    as the step load rings). With ``outside`` the same
    slab feels no pressure (sigma_x = 0: the ice never leaves the footprint)."""
    from pyhidem.dumps import merge_thermo

    P = 2.0e4
    scene = preset(
        "sea-ice",
        "tiny",
        eps_c=1.0,
        alpha=0.0,
        strain_max=1e-3,
        confining_pressure=P,
        floating=False,
        contacts=False,
        checkpoint_strain_every=None,
    )
    th, _ = _loading_with_virial_sxx(scene, tmp_path / "edges")
    assert np.all(th["v_sigx"] == pytest.approx(P, rel=1e-12))
    n = len(th["v_sxx_int"])
    mean = float(np.mean(th["v_sxx_int"][n // 10 :]))
    assert mean == pytest.approx(P, rel=0.10), mean
    out = write_scene(scene.replace(confinement="outside"), tmp_path / "outside")
    run_deck(None, out.folder)
    blocks = [b for b in read_thermo((out.folder / "log.lammps").read_text()) if "v_sigy" in b]
    assert np.all(merge_thermo(blocks, list(blocks[0]))["v_sigx"] == 0.0)


def _soft_slab(P: float, **extra):
    """The tiny sea-ice slab, unbreakable and soft (E = 1e6 Pa), loaded at
    1e-3 1/s to 4e-3 under an edge pressure P, no gravity or contacts."""
    return preset(
        "sea-ice",
        "tiny",
        E=1.0e6,
        contact_E=1.0e6,
        boundary_stiffness=1.0e7,
        eps_c=1.0,
        alpha=0.0,
        strain_rate=1e-3,
        strain_max=4e-3,
        confining_pressure=P,
        floating=False,
        contacts=False,
        checkpoint_strain_every=None,
        **extra,
    )


def test_edge_stops_hold_ice_that_gives_way_to_the_pressure(tmp_path):
    """confinement = edges with its stops: a slab too soft for its pressure
    (E = 1e6 Pa, P = 5e3 Pa: P/E = 5e-3, five times the stops' 1e-3) is
    squeezed until its edge columns meet the stops and is held there: over
    the loading's second half eps_x stays below the stop strain plus the
    columns' own spread of x (their innermost particle meets the wall first)
    plus twice the stops' static give under the full pressure (the columns
    ring against them); sigma_x, the pressure less the stops' reaction,
    falls below P (by the 20 % or more that the stops carry) and is what the
    slab carries: its internal (virial) sigma_xx, both averaged over that
    half, within 10 % (measured 2,528
    against 2,426 Pa, +4.2 %; eps_x 3.7e-3). Without the stops the same slab
    closes by > 0.3 % (measured 1.6 % at most)."""
    from pyhidem.dumps import merge_thermo

    P = 5.0e3
    scene = _soft_slab(P)
    th, info = _loading_with_virial_sxx(scene, tmp_path / "stops")
    deck = info.deck.read_text()
    from pyhidem.datafile import read_data

    x = read_data(info.folder / "ice.data").positions[:, 0]
    spread = 2 * max(np.ptp(x[x < x.min() + 0.5]), np.ptp(x[x > x.max() - 0.5])) / np.ptp(x)
    give = float(re.search(r"# pressed (\S+) m further", deck).group(1)) * 2 / np.ptp(x)
    half = slice(len(th["v_sigx"]) // 2, None)
    eps_x = float(np.mean(th["v_epsx"][half]))
    assert scene.confinement_stop < eps_x < scene.confinement_stop + spread + 2 * give, (eps_x, spread, give)
    sx, sxx = float(np.mean(th["v_sigx"][half])), float(np.mean(th["v_sxx_int"][half]))
    assert sx < 0.8 * P
    assert sx == pytest.approx(sxx, rel=0.10), (sx, sxx)
    free = write_scene(scene.replace(confinement_stop=None), tmp_path / "free")
    run_deck(None, free.folder)
    blocks = [b for b in read_thermo((free.folder / "log.lammps").read_text()) if "v_sigy" in b]
    assert merge_thermo(blocks, list(blocks[0]))["v_epsx"].max() > 0.003


def test_particles_the_porosity_cut_loose_are_not_in_the_body(tmp_path):
    """The demo scene at porosity 0.3, seed 2, cut one corner particle loose (no
    beam left); through the settling the edge pressure pushed it into its stop,
    which threw it out with 1.4e9 N as the loading began (sigma_x -1.37 MPa,
    measured). The deck leaves it out and the data file says so."""
    from pyhidem.datafile import read_data

    info = write_scene(preset("sea-ice", "demo", porosity=0.3, seed=2), tmp_path)
    data = read_data(tmp_path / "ice.data")
    assert info.n_atoms == 4287 and data.meta["particles_detached"] == 1
    assert set(np.unique(data.bonds)) == set(data.ids)  # every particle keeps a beam


def test_a_particle_past_its_stop_as_the_stop_is_made_is_an_error(tmp_path):
    """A stop made while a particle of its column is already half the wall's reach
    inside it would throw that particle out with a force of order k rc: the run stops
    with an error naming the stop (here the low edge column moved 0.4 m in, in the data
    file, before the run)."""
    from pyhidem.launch import LammpsError

    info = write_scene(preset("sea-ice", "tiny", strain_max=1e-4), tmp_path)
    path = tmp_path / "ice.data"
    lines = path.read_text().split("\n")
    first = lines.index("Atoms # bpm/sphere") + 2
    last = lines.index("", first)
    xmin = min(float(line.split()[5]) for line in lines[first:last])
    for i in range(first, last):
        w = lines[i].split()
        if float(w[5]) < xmin + 0.35:
            w[5] = repr(float(w[5]) + 0.4)
            lines[i] = " ".join(w)
    path.write_text("\n".join(lines))
    with pytest.raises(LammpsError, match="half the reach of its stop stopl inside it"):
        run_deck(None, info.folder)


def test_spread_stops_hold_ice_that_spreads_against_the_pressure(tmp_path):
    """confinement = edges with spread stops: a soft unbreakable slab loaded in
    y spreads in x (its Poisson ratio, ~0.2) against a pressure too small to
    hold it (100 Pa against the ~500 Pa a held x would carry). Free, its x
    strain passes -5e-4 by the end of the loading; with spread stops at 2e-4
    it is held (eps_x above -2e-4 less twice the stops' give, over the
    loading's second half), sigma_x (the pressure plus the walls' reaction)
    rises above 1.5 x the pressure, and it is what the slab carries: its
    internal (virial) sigma_xx within 10 % (both means over that half;
    measured 187.6 against 187.0 Pa, eps_x -2.29e-4; free -6.13e-4)."""
    from pyhidem.dumps import merge_thermo

    P = 100.0
    scene = _soft_slab(P, perturbation=0.0, confinement_spread_stop=2e-4)
    th, info = _loading_with_virial_sxx(scene, tmp_path / "spread")
    assert "fix             spreadl exlo wall/harmonic xlo" in info.deck.read_text()
    half = slice(len(th["v_sigx"]) // 2, None)
    eps_x = th["v_epsx"][half]
    assert eps_x.min() > -2e-4 * 1.5, eps_x.min()
    sx, sxx = float(np.mean(th["v_sigx"][half])), float(np.mean(th["v_sxx_int"][half]))
    assert sx > 1.5 * P
    assert sx == pytest.approx(sxx, rel=0.10), (sx, sxx)
    for bad, msg in (
        (dict(confinement_spread_stop=0.0), "confinement_spread_stop must be None or an x strain"),
        (dict(confinement_spread_stop=0.2), "confinement_spread_stop must be None or an x strain"),
        (dict(confinement="held", confining_pressure=None), "confinement_spread_stop acts on the edge columns"),
    ):
        with pytest.raises(ParameterError, match=msg):
            scene.replace(**bad)
    free = write_scene(scene.replace(confinement_spread_stop=None), tmp_path / "free")
    run_deck(None, free.folder)
    blocks = [b for b in read_thermo((free.folder / "log.lammps").read_text()) if "v_sigy" in b]
    assert merge_thermo(blocks, list(blocks[0]))["v_epsx"].min() < -5e-4


def _plate_shear(folder):
    """Largest spread, over each plate's particles, of their y displacement
    between the first and the last dump (m), and the plates' mean
    displacement (m)."""
    from pyhidem.dumps import read_dumps

    deck = (folder / "in.lammps").read_text()
    y_plo = float(re.search(r"region\s+rylo block INF INF INF (\S+) ", deck).group(1))
    y_phi = float(re.search(r"region\s+ryhi block INF INF (\S+) INF", deck).group(1))
    frames = read_dumps(folder / "dumps")
    y0, y1 = frames[0].columns["y"], frames[-1].columns["y"]
    spread, moved = 0.0, []
    for plate in (y0 < y_plo, y0 > y_phi):
        u = y1[plate] - y0[plate]
        spread = max(spread, float(np.ptp(u)))
        moved.append(abs(float(u.mean())))
    return spread, min(moved)


def test_the_plates_move_as_one_in_y(tmp_path):
    """fix aveforce moves each plate's particles with one y acceleration, so it
    keeps whatever differences their y velocities have when it starts: the
    deck sets them to the plate's mean there. Over the loading of the floating
    tiny slab (unbreakable, to eps_y = 5e-4) the particles of each plate move
    by the same y displacement within 1e-6 m (the dumps print 1e-7 m) while the plates move by more
    than 1 mm (measured 1e-7 m, 4.5 mm); without those lines they sheared by more
    than 1e-5 m (1.3e-4 m measured; in the
    demo scene by 9.6e-6 rad/s across its thickness at every loading rate,
    which broke the beams at the plates' corners first, sooner the slower the
    loading)."""
    scene = preset("sea-ice", "tiny", eps_c=1.0, alpha=0.0, strain_max=5e-4, checkpoints=(0.01,), dump_every=200)
    info = write_scene(scene, tmp_path / "fixed")
    run_deck(None, info.folder)
    spread, moved = _plate_shear(info.folder)
    assert spread < 1e-6 and moved > 1e-3, (spread, moved)
    old = write_scene(scene, tmp_path / "old")
    text = old.deck.read_text()
    assert text.count("velocity        p") == 2
    old.deck.write_text("\n".join(line for line in text.splitlines() if not line.startswith("velocity        p")))
    run_deck(None, old.folder)
    spread_old, _ = _plate_shear(old.folder)
    assert spread_old > 1e-5, spread_old


@pytest.mark.parametrize("orientation", ["cube", "diagonal"])
def test_the_plates_and_edges_hold_a_row_of_every_layer(orientation):
    """The y plates and the x-edge columns take the outer row of every layer, in
    either lattice orientation (the diagonal lattice's outer rows alternate by
    layer, d0/2 apart: a margin of half the layer spacing took only half the
    layers), and no second row of any layer."""
    from pyhidem.deck import _build_body, _footprint

    scene = preset("sea-ice", "tiny", lattice_orientation=orientation)
    ice = _build_body(scene)
    pos = ice.body.positions
    fp = _footprint(pos, ice.face_margin)
    layer = np.rint((pos[:, 2] - pos[:, 2].min()) / ice.h).astype(int)
    layers = set(layer)
    assert len(layers) == 7
    for mask, axis in ((fp.plo, 1), (fp.phi, 1), (fp.elo, 0), (fp.ehi, 0)):
        assert set(layer[mask]) == layers
        for k in layers:  # one row per layer: a single x (or y) value, within the perturbation
            other = pos[mask & (layer == k), axis]
            assert np.ptp(other) < 4 * scene.perturbation * scene.d0


def test_a_diagonal_lattice_is_for_slabs_only():
    with pytest.raises(ParameterError, match="lattice_orientation must be one of"):
        preset("sea-ice", "tiny", lattice_orientation="hex")
    with pytest.raises(ParameterError, match="is for slabs"):
        preset("sea-ice", "tiny", thickness_max=14.0, lattice_orientation="diagonal")


def test_the_scene_tension_reaches_every_bond_coeff():
    """``tension = "positive"`` writes the plugin's keyword on each strength
    class's bond_coeff; the default (signed) leaves it out, as the plugin's own
    default; another word is refused, naming the parameter."""
    from pyhidem.deck import _coeff_lines

    signed = preset("sea-ice", "tiny")
    assert "tension" not in _coeff_lines(signed)
    clipped = signed.replace(tension="positive", strength_weibull=5.0, strength_types=3)
    lines = [ln for ln in _coeff_lines(clipped).splitlines() if ln.startswith("bond_coeff")]
    assert len(lines) == 3 and all(ln.split()[7:9] == ["tension", "positive"] for ln in lines)
    with pytest.raises(ParameterError, match="tension must be one of"):
        preset("sea-ice", "tiny", tension="clipped")
