"""pyhidem.export: parameters for continuum models and the netCDF fields.

Synthetic run folders with known parameters (the fits recover them within their
uncertainty; what one run cannot constrain is left out with the reason), and a
real tiny run (every format written, the fields conserve the break count)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from pyhidem import export as X
from pyhidem.folder import scene_json
from pyhidem.scene import preset

G0, NU, ETA0, ALPHA = 5e8, 0.25, 1e8, 3.0


def _synthetic(folder, eta_d=(0.1, 0.2, 0.3, 0.4), seed=1):
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = preset("sea-ice", "tiny")
    (folder / "scene.json").write_text(scene_json(scene))
    rows = []
    for k, d in enumerate((0.9, 0.85, 0.8)):
        G = G0 * d * (1 + 0.01 * rng.standard_normal())
        rows.append(
            {
                "level": f"d{d}",
                "d": d,
                "G": {
                    "status": "resolved",
                    "value": G,
                    "uncertainty": 0.01 * G,
                    "sigma_x_ratio": NU + 0.005 * rng.standard_normal(),
                },
                "eta": {"status": "lower_bound", "value": 1e10 * (k + 1), "uncertainty": None},
            }
        )
    for d in eta_d:
        eta = ETA0 * d**ALPHA * (1 + 0.05 * rng.standard_normal())
        rows.append(
            {
                "level": f"e{d}",
                "d": d,
                "G": {"status": "unresolved", "value": None},
                "eta": {"status": "resolved", "value": eta, "uncertainty": 0.05 * eta, "stress_Pa": 3000.0 * d},
            }
        )
    doc = {"rows": rows, "transition": {"found": True, "d_before": 0.8, "d_after": max(eta_d)}}
    (folder / "rheology.json").write_text(json.dumps(doc))
    log = "Step v_simt v_sigx v_sigy v_damage\n0 0 1000 0 0.9\n10 1 1000 1.0e6 0.8\n20 2 1000 5e4 0.4\nLoop time of 1\n"
    (folder / "log.lammps").write_text(log)
    return scene


def _by_name(params):
    return {p.name: p for p in params}


def test_fits_recover_the_parameters_they_were_built_from(tmp_path):
    scene = _synthetic(tmp_path)
    p = _by_name(X.fit_parameters(tmp_path))
    E0 = G0 * (1 + NU)
    assert p["E0"].status == "resolved" and abs(p["E0"].value - E0) <= 3 * p["E0"].uncertainty + 0.01 * E0
    assert abs(p["nu0"].value - NU) <= 3 * p["nu0"].uncertainty
    # the moduli are the cubic lattice's in the scene's orientation: each says so, with both
    for name in ("G0", "nu0", "E0"):
        assert "(cube), 7.33e+08 Pa and 0.059 in the diagonal one" in p[name].measured_from
    assert p["alpha"].status == "resolved" and abs(p["alpha"].value - ALPHA) <= 3 * p["alpha"].uncertainty
    assert p["alpha"].d_range == (0.1, 0.4)
    # the intact eta is a lower bound: so is lambda0 = eta0 / E0, the largest eta/d over E0
    assert p["lambda0"].status == "lower_bound"
    assert p["lambda0"].value == pytest.approx((3e10 / 0.8) / p["E0"].value)
    # the peak is the run's, but set by the beams' damping: left out of the configs, with the reason
    strength = p["compr_strength"]
    assert strength.value == pytest.approx(1.0e6) and strength.status == "left out"
    assert (
        f"beam_damping = {scene.beam_damping:g}, porosity = {scene.porosity:g} and tension = signed only"
        in strength.reason
    )
    assert "1e+06 Pa" in strength.reason
    stress = np.array([0.1, 0.2, 0.3, 0.4]) * 3000.0 + scene.pressure
    assert p["P_star"].value == pytest.approx(stress.mean())
    for name in ("tan_phi", "C_lab"):
        assert p[name].status == "left out" and "two confinements" in p[name].reason


def test_a_run_still_rising_at_its_end_gives_its_strength_as_a_lower_bound(tmp_path):
    """No failure seen (sigma_y at its largest when the loading stopped, as the
    1 km shelf at the study's rate to 2 %): compr_strength is a lower bound at the
    last sigma_y, never a peak, and the configs say so."""
    _synthetic(tmp_path)
    log = (
        "Step v_simt v_sigx v_sigy v_damage\n0 0 1000 0 0.9\n10 1 1000 1.0e6 0.7\n20 2 1000 2.0e6 0.7\nLoop time of 1\n"
    )
    (tmp_path / "log.lammps").write_text(log)
    p = _by_name(X.fit_parameters(tmp_path))["compr_strength"]
    assert p.status == "lower_bound" and p.value == pytest.approx(2.0e6)
    assert "still rising" in p.reason and "beam_damping" not in p.reason
    cfg = X.export(tmp_path, "nextsim").read_text()
    assert "# compr_strength: left out (>= 2e+06 Pa): no peak" in cfg


def test_the_flow_stress_adds_each_probes_own_sigma_x(tmp_path):
    """With x held in the probes, sigma_x is the edges' reaction, not the run's
    pressure: P* = mean of (sigma_y - sigma_x) + that probe's sigma_x, here
    500 Pa more at each level than the pressure would give."""
    scene = _synthetic(tmp_path)
    doc = json.loads((tmp_path / "rheology.json").read_text())
    for r in doc["rows"]:
        if "stress_Pa" in r["eta"]:
            r["eta"]["sigma_x_Pa"] = scene.pressure + 500.0
    (tmp_path / "rheology.json").write_text(json.dumps(doc))
    p = _by_name(X.fit_parameters(tmp_path))
    stress = np.array([0.1, 0.2, 0.3, 0.4]) * 3000.0 + scene.pressure + 500.0
    assert p["P_star"].value == pytest.approx(stress.mean())
    assert f"{scene.pressure + 500.0:.3g} Pa on average" in p["P_star"].measured_from


def test_a_narrow_d_range_leaves_the_exponent_out(tmp_path):
    _synthetic(tmp_path, eta_d=(0.30, 0.32, 0.34, 0.36))
    alpha = _by_name(X.fit_parameters(tmp_path))["alpha"]
    assert alpha.status == "left out" and "local slope" in alpha.reason


def test_the_configs_hold_only_what_was_measured(tmp_path):
    _synthetic(tmp_path)
    params = _by_name(X.fit_parameters(tmp_path))
    cfg = X.export(tmp_path, "nextsim").read_text()
    assert "[dynamics]" in cfg and f"young={params['E0'].value:.6g}" in cfg
    assert f"exponent_relaxation_sigma={params['alpha'].value:.6g}" in cfg
    keys = {ln.split("=")[0] for ln in cfg.splitlines() if "=" in ln and not ln.startswith("#")}
    assert keys == {"young", "nu0", "exponent_relaxation_sigma"}
    assert (
        "# compr_strength: left out" in cfg
        and "# tan_phi: left out" in cfg
        and "# undamaged_time_relaxation_sigma: left out (>=" in cfg
    )
    dg = X.export(tmp_path, "nextsimdg").read_text()
    assert "lambda0=" not in dg and "# lambda0: left out" in dg and f"young={params['E0'].value:.6g}" in dg
    doc = json.loads(X.export(tmp_path, "json").read_text())
    assert {q["name"] for q in doc["parameters"]} == set(params)
    assert all(q["unit"] for q in doc["parameters"])
    table = X.export(tmp_path, "table").read_text()
    assert table.count("\n| ") == len(params) + 1
    with pytest.raises(ValueError, match="to must be one of"):
        X.export(tmp_path, "csv")


@pytest.fixture(scope="module")
def tiny_dumped(tmp_path_factory):
    from pyhidem.deck import write_scene
    from pyhidem.probes import run_probes
    from pyhidem.rheology import analyze
    from pyhidem.runner import run

    folder = tmp_path_factory.mktemp("tiny_export")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        write_scene(preset("sea-ice", "tiny", dump_every=500), folder)
        run(folder, np=1, progress=None)
        run_probes(folder, progress=None, jobs=2)
        analyze(folder)
    return folder


def test_a_tiny_run_exports_every_format_and_its_fields_count_every_break(tiny_dumped):
    import xarray as xr

    from pyhidem.dumps import dump_files, dump_step, read_break_log

    for to in X.FORMATS:
        assert X.export(tiny_dumped, to).is_file()
    for p in json.loads((tiny_dumped / "export" / "params.json").read_text())["parameters"]:
        assert p["status"] in ("resolved", "lower_bound", "left out")
        assert p["status"] == "resolved" or p["reason"]
    path = X.write_fields(tiny_dumped)
    ds = xr.open_dataset(path, engine="scipy")
    files = dump_files(tiny_dumped)
    assert ds.sizes["time"] == len(files) and ds.attrs["Conventions"] == "CF-1.8"
    dmg = ds["damage"].values
    assert np.nanmin(dmg) >= 0.0 and np.nanmax(dmg) <= 1.0
    # the broken-beam density integrates to the number of breaks up to each dumped step
    br = read_break_log(tiny_dumped / "breaks.txt")
    cell = float(ds["x"][1] - ds["x"][0]) * float(ds["y"][1] - ds["y"][0])
    for k, f in enumerate(files):
        n = int((br["step"] <= dump_step(f)).sum())
        assert ds["broken_density"].values[k].sum() * cell == pytest.approx(n, rel=1e-9, abs=1e-9)
    ds.close()
