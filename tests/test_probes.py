"""The probes measured on materials whose answer is known independently.

* G and G_affine of the intact beam lattice against its elastic constants,
  computed from the lattice geometry and the beam stiffnesses alone
  (:mod:`pyhidem.elastic`: every FCC site is a centre of symmetry, so a
  uniform strain is the equilibrium one and the constants are a bond sum);
* eta of a lattice of dashpots (beams of negligible stiffness with normal and
  shear damping of known coefficient), whose viscosity is the same sum with
  the damping coefficients in place of the stiffnesses;
* the classification of eta, G and tau on synthetic logs (flow, a solid, a
  transient, a probe that broke on or stopped early).
"""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest

from pyhidem.deck import write_scene
from pyhidem.elastic import beam_springs, lattice_constants
from pyhidem.launch import run_deck
from pyhidem.probes import LOWER_BOUND, RESOLVED, UNRESOLVED, UPPER_BOUND, measure_eta_rate, measure_G, measure_G_tail
from pyhidem.rheology import analyze, run_probes
from pyhidem.scene import preset


def uniaxial_moduli(C: np.ndarray) -> tuple[float, float]:
    """(G, G_affine) as the probes define them, from the constants: G =
    delta(sigma_y - sigma_x)/delta(eps_y - eps_x) under a load along y with
    sigma_x and sigma_z held (the unloading probe); G_affine the same under a
    strain along y alone (the affine step)."""
    S = np.linalg.inv(C)
    return 1.0 / (S[1, 1] - S[0, 1]), C[1, 1] - C[0, 1]


def affine_bond_sum(folder, k_axial: float, k_transverse: float, strain: float = 1e-5) -> float:
    """delta(sigma_y - sigma_x) / strain of the body of a run folder under a
    uniform strain along y, summed here over the data file's own bonds
    (springs as in :func:`lattice_constants`), over the volume the probes
    use (the loaded area times the plates' distance, from the deck): the
    finite body's affine modulus, surfaces included, computed without LAMMPS."""
    from pyhidem.datafile import read_data

    data = read_data(folder / "ice.data")
    index = {int(i): k for k, i in enumerate(data.ids)}
    pos = data.positions
    bonds = np.array([[index[int(a)], index[int(b)]] for a, b in data.bonds])
    deck = (folder / "in.lammps").read_text()
    area_y = float(re.search(r"variable\s+area_y equal (\S+)", deck).group(1))
    Ly0 = float(re.search(r"variable\s+Ly0 equal (\S+)", deck).group(1))
    r = pos[bonds[:, 1]] - pos[bonds[:, 0]]
    L = np.linalg.norm(r, axis=1)
    n = r / L[:, None]
    u = np.zeros_like(r)
    u[:, 1] = -strain * r[:, 1]  # compression along y
    un = (u * n).sum(axis=1)[:, None] * n
    f = k_axial * un + k_transverse * (u - un)
    sxx, syy = -(f[:, 0] * r[:, 0]).sum(), -(f[:, 1] * r[:, 1]).sum()
    return (syy - sxx) / (area_y * Ly0) / strain


def _beam_springs(scene) -> tuple[float, float]:
    return beam_springs(scene.E, scene.nu, scene.w, scene.d0)


def _probe_one_state(folder, scene, np_=1):
    """Run ``scene`` to its strain_max, make its final state checkpoint d1,
    probe it; the one row of analyze()."""
    write_scene(scene, folder)
    run_deck(None, folder, np=np_)
    shutil.copy(folder / "checkpoints" / "final.restart", folder / "checkpoints" / "ckpt.d1.restart")
    for p in (folder / "checkpoints").glob("ckpt.[de]0*.restart"):
        p.unlink()
    lines = []
    logs = run_probes(folder, np=np_, progress=lines.append, report_every=1e9)
    # progress: the first probe's end and the last one's, counted
    assert len(lines) == min(2, len(logs)) and lines[-1].startswith(f"probes: {len(logs)}/{len(logs)} done")
    (row,) = analyze(folder, fit=False)
    return row


ELASTIC = dict(
    eps_c=1.0,
    alpha=0.0,
    strain_rate=2e-3,
    strain_max=1e-3,
    perturbation=0.0,
    contacts=False,
    floating=False,
    confining_pressure=0.0,
    checkpoints=(0.5,),
    checkpoint_strain_every=None,
    porosity=0.0,
)


@pytest.mark.parametrize("probe_x", ["held", "pressure"])
def test_G_and_G_affine_of_the_intact_lattice_against_its_elastic_constants(tmp_path, probe_x):
    """An unbreakable perfect lattice (beams only: no contacts, no floating)
    loaded to eps_y = 1e-3, probed. Independent answers: the bulk lattice's
    constants (axial E A/L and transverse 12 E I/L^3 springs on the FCC bonds;
    for cubic symmetry the unloading G = 1/(S22 - S12) and the affine
    C22 - C12 coincide, 5.29e8 Pa, Poisson ratio -S12/S22 = 0.190), and the
    same springs summed over the finite body's own bonds (its free surfaces
    miss bonds: 4.69e8 Pa). Error budget: G_affine is that sum evaluated by
    LAMMPS (measured -0.4 %), allowed 0.5 %; the unloading G (+0.1 %, its
    uncertainty 1.8 %) allowed 3 %, with the x edges held (the probes' default)
    or free (the run's pressure, here 0): for cubic symmetry both give
    1/(S22 - S12). The lattice's Poisson ratio -S12/S22 = 0.190 comes back as
    the lateral strain of the unloading with x free (measured 0.188, allowed
    5 %) and as the x reaction's share of the unloading stress with x held
    (measured 0.2035, +6.8 %: the reaction of the finite body's edge columns
    over the nominal area ly H, corners and free top and bottom included;
    allowed 10 %)."""
    scene = preset("sea-ice", "tiny", **ELASTIC, probe_x=probe_x)
    k_a, k_t = _beam_springs(scene)
    C = lattice_constants(k_a, k_t, scene.d0)
    G_bulk, Gaff_bulk = uniaxial_moduli(C)
    S = np.linalg.inv(C)
    row = _probe_one_state(tmp_path, scene)
    G_body = affine_bond_sum(tmp_path, k_a, k_t)
    assert G_body < G_bulk  # surfaces miss bonds
    assert row.G_affine.value == pytest.approx(G_body, rel=5e-3)
    assert row.G.status == RESOLVED, row.G.reason
    assert row.G.value == pytest.approx(G_body, rel=0.03)
    assert row.G.value <= row.G_affine.value + 2 * row.G.uncertainty  # the affine bound is above
    assert row.G.uncertainty < 0.03 * row.G.value
    # the eta probe's tail unloads the state its slow loading reached: the same G
    tail = measure_G_tail(
        tmp_path / "probes" / "eta.d1.log", json.loads((tmp_path / "run.json").read_text())["probes"]["eta"]
    )
    assert tail.status == RESOLVED, tail.reason
    assert tail.value == pytest.approx(G_body, rel=0.03)
    if probe_x == "pressure":
        assert row.G.info["lateral_ratio"] == pytest.approx(-S[0, 1] / S[1, 1], rel=0.05)
    else:
        assert row.G.info["lateral_ratio"] < 1e-9  # the edges did not move
        assert row.G.info["sigma_x_ratio"] == pytest.approx(-S[0, 1] / S[1, 1], rel=0.10)
    # an elastic solid under slow loading: eta is a lower bound, never a value
    assert row.eta.status == LOWER_BOUND and row.eta2.status == LOWER_BOUND


def _dashpot_coeffs(deck_text: str, gn: float, gs: float) -> str:
    """The decks' beams turned into dashpots: a stiffness E of 1e3 Pa (1e-6 of
    ice) and normal/shear damping gn, gs (N s/m; no rolling or twisting
    damping: an affine flow does not rotate the sites)."""
    return re.sub(
        r"^(bond_coeff\s+\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+).*$",
        lambda m: f"{m.group(1)} 1000.0 {m.group(3)} {m.group(4)} {m.group(5)} {m.group(6)} damp {gn!r} {gs!r} 0.0 0.0",
        deck_text,
        flags=re.M,
    )


def test_eta_of_a_lattice_of_dashpots(tmp_path):
    """A body whose deformation is carried by dashpots of known coefficient,
    loaded at 1e-3 1/s: the rate probes' eta against the same dashpots summed
    over the body's own bonds (the affine flow of a centrosymmetric lattice;
    the bulk lattice gives 1.24e7 Pa s, the finite body's surfaces miss
    bonds), and its rate exponent n = 1 (Newtonian). Error budget: surfaces
    relax a little (as for G, < 1 %), the residual elastic stress of the
    1e3 Pa beams (< 1e-4 of the viscous one) and the flow's transient after
    the slower probe starts (momentum diffuses across the body in rho L^2 /
    eta = 0.05 s of its 0.115 s window); measured -0.5 % (1.085e7 against
    1.090e7 Pa s), allowed 3 %."""
    gn, gs = 2.0e7, 5.0e6
    scene = preset(
        "sea-ice",
        "tiny",
        **{
            **ELASTIC,
            "strain_rate": 1e-3,
            "strain_max": 2e-4,
            "dt": 2e-5,
            "settle_time": 0.0,
            "probe_eta_strain": 2e-5,
        },
    )
    write_scene(scene, tmp_path)
    for deck in ["in.lammps"] + [p.name for p in tmp_path.glob("probe_*.lammps")]:
        path = tmp_path / deck
        path.write_text(_dashpot_coeffs(path.read_text(), gn, gs))
    run_deck(None, tmp_path)
    shutil.copy(tmp_path / "checkpoints" / "final.restart", tmp_path / "checkpoints" / "ckpt.d1.restart")
    run_probes(tmp_path, progress=None)
    (row,) = analyze(tmp_path, fit=False)
    eta_body = affine_bond_sum(tmp_path, gn, gs)
    assert eta_body < uniaxial_moduli(lattice_constants(gn, gs, scene.d0))[0]
    for m in (row.eta, row.eta2):
        assert m.status == RESOLVED, m.reason
        assert m.value == pytest.approx(eta_body, rel=0.03)
        assert m.uncertainty < 0.03 * m.value
    assert row.rate_exponent == pytest.approx(1.0, abs=0.03)


# ---------------------------------------------------------------------------- synthetic logs
def _log(path, t, eps, sig, damage=None, kind="eta"):
    damage = np.ones_like(t) if damage is None else damage
    lines = ["   Step         v_simt         v_sigx         v_sigy         v_epsx         v_epsy        v_damage"]
    for k, (ti, ei, si, di) in enumerate(zip(t, eps, sig, damage)):
        lines.append(f"{k} {ti:.12g} 0 {si:.12g} 0 {ei:.12g} {di:.12g}")
    lines += ["Loop time of 0.1 on 1 procs for 10 steps", f"PROBE {kind} end step 10"]
    path.write_text("\n".join(lines) + "\n")
    return path


SPEC = {"rate_1_per_s": 1e-3, "window_s": 1.0}


def test_eta_of_steady_flow_is_resolved(tmp_path):
    """Rubble flowing at its flow stress (5 kPa, steady) under 1e-3 1/s with
    elastic ringing: eta = 5e6 Pa s within its uncertainty, and the
    uncertainty is small."""
    t = np.linspace(0.0, 1.0, 401)
    eps = 1e-3 * t + 2e-6 * np.sin(60 * t) * np.exp(-t)
    sig = 5e3 + 50 * np.sin(60 * t)
    m = measure_eta_rate(_log(tmp_path / "a.log", t, eps, sig), SPEC, G_ref=3e8)
    assert m.status == RESOLVED, m.reason
    assert abs(m.value - 5e6) < 3 * m.uncertainty and m.uncertainty < 0.05 * m.value


def test_eta_of_a_solid_is_a_lower_bound(tmp_path):
    """Ice loading elastically (stress rising at G times the strain rate):
    eta is the lower bound stress_end / rate, never a value."""
    t = np.linspace(0.0, 1.0, 401)
    eps = 1e-3 * t
    sig = 3e5 + 4e8 * eps
    m = measure_eta_rate(_log(tmp_path / "s.log", t, eps, sig), SPEC, G_ref=4e8)
    assert m.status == LOWER_BOUND
    assert m.value == pytest.approx((3e5 + 4e5) / 1e-3, rel=1e-3)


@pytest.mark.parametrize("case", ["transient", "broke", "stopped", "no_G"])
def test_eta_unresolved_cases(tmp_path, case):
    """A transient (stress following the strain at 30 % of G), a probe in
    which d fell by 0.025, one that stopped at a quarter of its window, and a
    rising stress with no stiffness to compare it with: unresolved, each with
    its reason."""
    t = np.linspace(0.0, 1.0, 401)
    eps = 1e-3 * t
    sig = 3e5 + 0.3 * 4e8 * eps
    damage = None
    G_ref = 4e8
    if case == "broke":
        sig = np.full_like(t, 5e3)
        damage = np.linspace(0.5, 0.475, t.size)  # d falls by 0.025
    if case == "stopped":
        t, eps, sig = t[:100], eps[:100], np.full(100, 5e3)
    if case == "no_G":
        sig, G_ref = 5e3 * (1 + 0.6 * t), float("nan")
    m = measure_eta_rate(_log(tmp_path / "u.log", t, eps, sig, damage), SPEC, G_ref=G_ref)
    assert m.status == UNRESOLVED
    assert {
        "transient": "transient",
        "broke": "d fell by 0.0250",
        "stopped": "stopped after",
        "no_G": "no measured stiffness",
    }[case] in m.reason


def _with_marks(path, marks):
    """Insert the eta probe's phase lines (``PROBE eta window end ... t T s``)
    after the thermo row whose time first reaches each T."""
    lines = path.read_text().splitlines()
    header = lines[0]
    out, pending = [], sorted(marks.items(), key=lambda kv: kv[1])
    for ln in lines:
        out.append(ln)
        parts = ln.split()
        if pending and len(parts) == 7 and parts[0].isdigit() and float(parts[1]) >= pending[0][1] - 1e-12:
            name, tm = pending.pop(0)
            # as LAMMPS writes it: the run ends, the mark, the next run's header and first row
            out += [
                "Loop time of 0.1 on 1 procs for 10 steps",
                f"PROBE eta {name} step 0 t {tm!r} s damage 1",
                header,
                ln,
            ]
    path.write_text("\n".join(out) + "\n")
    return path


@pytest.mark.parametrize("rubble", ["flows_later", "never_steady"])
def test_eta_of_rubble_over_the_flow_extension(tmp_path, rubble):
    """Rubble whose stress builds up over 0.4 s at 1e-3 1/s and then flows at
    1 kPa: the 0.2 s window sees a transient (unresolved), the 1 s extension a
    steady flow, eta = 1e6 Pa s within its uncertainty, with both windows in
    the reason. A stress that keeps building at the same pace through the
    extension is unresolved, with both reasons."""
    spec = {"rate_1_per_s": 1e-3, "window_s": 0.2, "flow_s": 1.0}
    t = np.linspace(0.0, 1.0, 801)
    eps = 1e-3 * t
    G_ref = 1e7
    build = 0.3 * G_ref * eps  # 30 % of G_ref: a transient
    sig = np.minimum(build, 1e3) if rubble == "flows_later" else 1e2 + build
    path = _with_marks(_log(tmp_path / "r.log", t, eps, sig), {"window end": 0.2, "flow end": 1.0})
    m = measure_eta_rate(path, spec, G_ref=G_ref)
    if rubble == "flows_later":
        assert m.status == RESOLVED, m.reason
        assert abs(m.value - 1e6) < 3 * m.uncertainty + 1e-9 and m.uncertainty < 0.05 * m.value
        assert "extension" in m.reason and "transient" in m.reason
        assert m.info["window_s"] == 1.0
    else:
        assert m.status == UNRESOLVED
        assert m.reason.count("transient") == 2 and "extension" in m.reason
    # without the marks (a log of a probe deck from before the extension) the
    # whole log is the window: the same log read with window_s = flow_s
    plain = measure_eta_rate(_log(tmp_path / "p.log", t, eps, sig), {**spec, "window_s": 1.0}, G_ref=G_ref)
    assert plain.status == m.status


@pytest.mark.parametrize("then", ["flows_on", "loads_elastically", "breaks", "climbs_to_its_flow", "climbs_on"])
def test_a_flow_in_the_window_must_last_through_the_extension(tmp_path, then):
    """A stress flat over the 0.2 s window (1 MPa at 1e-3 1/s): resolved where
    it stays flat through the 1 s extension; where the stress then rises
    elastically (at G_ref) the ice is a solid, a lower bound over the
    extension; where d falls by 0.02 in the extension it was the flat top
    before a failure, unresolved; where it climbs on to flow at 6.7x the
    window's stress (rubble reloaded from near rest: the demo's at eps_y 6e-3
    paused at 1.4 kPa, then flowed at 3.7 kPa), the window caught a pause on
    the way, never the window's eta: the extension's flow, held flat over its
    second half, is eta; one still climbing 35 % over it (sea-ice-rate's at
    4e-3: 145 Pa in the window, 1.3 kPa rising 38 % in the extension) is
    unresolved, with both values."""
    spec = {"rate_1_per_s": 1e-3, "window_s": 0.2, "flow_s": 1.0}
    t = np.linspace(0.0, 1.0, 801)
    eps = 1e-3 * t
    G_ref = 3e8
    sig = np.full_like(t, 1e6)
    damage = None
    if then == "loads_elastically":
        sig = 1e6 + G_ref * np.maximum(eps - 2e-4, 0.0)
    if then == "breaks":
        damage = 0.6 - 0.02 * np.maximum(t - 0.2, 0.0) / 0.8
    if then in ("climbs_to_its_flow", "climbs_on"):
        G_ref = 1e7
        top = [1e3, 1e3] if then == "climbs_to_its_flow" else [700.0, 1e3]
        sig = np.interp(t, [0.0, 0.25, 0.5, 1.0], [150.0, 150.0, *top])
    path = _with_marks(_log(tmp_path / "w.log", t, eps, sig, damage), {"window end": 0.2, "flow end": 1.0})
    m = measure_eta_rate(path, spec, G_ref=G_ref)
    if then == "climbs_to_its_flow":
        assert m.status == RESOLVED and "a pause on the way" in m.reason, m.reason
        assert m.value == pytest.approx(1e6, rel=1e-3)
        assert m.info["window_pause_eta_Pa_s"] == pytest.approx(1.5e5, rel=1e-3)  # kept for the record
        return
    if then == "climbs_on":
        assert m.status == UNRESOLVED and "on its way to the flow stress" in m.reason, m.reason
        assert m.value == pytest.approx(1.5e5, rel=1e-3)  # the window's, kept for the record
        assert m.info["extension_eta_Pa_s"] == pytest.approx(8.5e5, rel=0.01)
        return
    if then == "flows_on":
        assert m.status == RESOLVED and m.value == pytest.approx(1e9, rel=1e-3)
        assert m.info["confirmed_over_s"] == 1.0
    elif then == "loads_elastically":
        assert m.status == LOWER_BOUND and "not a flow" in m.reason
        assert m.value == pytest.approx((1e6 + G_ref * 8e-4) / 1e-3, rel=0.01)
    else:
        assert m.status == UNRESOLVED and "peak before failure" in m.reason


@pytest.mark.parametrize("then", ["flows", "loads_on", "breaks", "plateaus_breaking"])
def test_a_solid_in_the_window_is_judged_over_the_extension_too(tmp_path, then):
    """Rubble reloading elastically (at G_ref = 1e7 Pa) through the 0.2 s
    window at 1e-3 1/s: where it then flows at 3 kPa over the 1 s extension
    (d held; sea-ice-rate's rubble at eps_y 1.6e-2: a bound of 1.71e8 Pa s in
    the window, a flow at 1.85e8 over the extension) eta is that flow,
    resolved; where it loads on elastically the extension's end gives the
    tighter bound; where d falls by 0.02 in the extension the window's bound
    stands, and so it does where the stress levels off while d falls by
    0.005, within the probe's tolerance but past the G probe's quarter of it
    (intact ice at its peak: sea-ice-rate's intact levels lost 0.003-0.006
    over their extensions, its rubble 0)."""
    spec = {"rate_1_per_s": 1e-3, "window_s": 0.2, "flow_s": 1.0}
    t = np.linspace(0.0, 1.0, 801)
    eps = 1e-3 * t
    G_ref = 1e7
    sig = 1e2 + G_ref * eps
    damage = None
    if then in ("flows", "plateaus_breaking"):
        sig = np.minimum(sig, 3e3)
    if then in ("breaks", "plateaus_breaking"):
        damage = 0.3 - (0.02 if then == "breaks" else 0.005) * np.maximum(t - 0.2, 0.0) / 0.8
    path = _with_marks(_log(tmp_path / "s.log", t, eps, sig, damage), {"window end": 0.2, "flow end": 1.0})
    m = measure_eta_rate(path, spec, G_ref=G_ref)
    window_bound = (1e2 + G_ref * 2e-4) / 1e-3
    if then == "flows":
        assert m.status == RESOLVED and m.value == pytest.approx(3e6, rel=1e-3), m.reason
        assert "reached its flow stress" in m.reason
        assert m.info["window_lower_bound_Pa_s"] == pytest.approx(window_bound, rel=0.01)
    elif then == "loads_on":
        assert m.status == LOWER_BOUND and m.value == pytest.approx((1e2 + G_ref * 1e-3) / 1e-3, rel=0.01)
        assert "tighter bound" in m.reason
    else:
        assert m.status == LOWER_BOUND and m.value == pytest.approx(window_bound, rel=0.01)
        why = {"breaks": "d fell", "plateaus_breaking": "a solid's plateau"}[then]
        assert why in m.info["extension_unresolved_because"], m.reason


@pytest.mark.parametrize("G_upper", [float("nan"), 2.5e7, 1e7])
def test_a_solid_loads_no_faster_than_its_voigt_bound(tmp_path, G_upper):
    """A stress rising at 3e7 Pa per unit strain against G_ref 1e7 Pa: a solid
    (a lower bound) where no Voigt bound is known or where it is 2.5e7 Pa
    (1.2x, within :data:`VOIGT_SLACK`); above 1.5 x a G_affine of 1e7 Pa it
    is faster than any elastic loading of the body (the avalanche's ringing
    measured 5.9x in sea-ice-rate): unresolved, naming the bound."""
    from pyhidem.probes import VOIGT_SLACK

    t = np.linspace(0.0, 1.0, 401)
    eps = 1e-3 * t
    sig = 1e2 + 3e7 * eps
    m = measure_eta_rate(_log(tmp_path / "v.log", t, eps, sig), SPEC, G_ref=1e7, G_upper=G_upper)
    if np.isfinite(G_upper) and 3e7 > VOIGT_SLACK * G_upper:
        assert m.status == UNRESOLVED and "Voigt bound" in m.reason and "3 x G_affine" in m.reason, m.reason
    else:
        assert m.status == LOWER_BOUND, m.reason
        assert m.value == pytest.approx((1e2 + 3e4) / 1e-3, rel=1e-3)


def test_the_rate_exponent_compares_both_rates_over_one_strain(tmp_path):
    """A rate-independent rubble (n = 0 exactly) whose flow stress hardens
    slowly with strain, 1 kPa (1 + 300 eps), reached over its first 0.1 s
    (settling, a time, as in the probes), loaded at 1e-3 and 4e-3 1/s for 1 s
    each: the slow rate flows in its 0.2 s window, the fast one's 0.05 s
    window is a transient, and its extension (4x the strain) flows at a
    higher stress. Compared as they were measured the hardening reads as
    n = 0.43; over one added strain (1e-3) n = 0 within 0.02."""
    from pyhidem.probes import equal_strain_pair
    from pyhidem.rheology import ProbeResult

    G_ref = 1e7
    specs, logs = [], []
    for k, rate in enumerate((1e-3, 4e-3)):
        spec = {"rate_1_per_s": rate, "window_s": 2e-4 / rate, "flow_s": 1.0}
        t = np.linspace(0.0, 1.0, 4001)
        eps = rate * t
        sig = 1e3 * (1 + 300 * eps) * np.minimum(t / 0.1, 1.0)
        marks = {"window end": spec["window_s"], "flow end": 1.0}
        logs.append(_with_marks(_log(tmp_path / f"e{k}.log", t, eps, sig), marks))
        specs.append(spec)
    pair = tuple(measure_eta_rate(lg, sp, G_ref=G_ref) for lg, sp in zip(logs, specs))
    assert [m.status for m in pair] == [RESOLVED, RESOLVED], [m.reason for m in pair]
    assert pair[0].info["window_s"] == pytest.approx(0.2) and pair[1].info["window_s"] == 1.0
    gauge = _m_affine = pair[0]  # any Measurement: G is not what is tested here
    as_measured = ProbeResult("e", 0.1, gauge, _m_affine, *pair, rate_pair=pair)
    assert as_measured.rate_exponent == pytest.approx(0.43, abs=0.02)
    same = equal_strain_pair(logs, specs, pair, G_ref)
    assert same is not None
    assert [m.info["window_s"] for m in same] == [pytest.approx(1.0), pytest.approx(0.25)]
    row = ProbeResult("e", 0.1, gauge, _m_affine, *pair, rate_pair=same)
    assert row.rate_exponent == pytest.approx(0.0, abs=0.02)
    # a fast rate that settles over 0.5 s flows only over its extension (4e-3), which the
    # slow rate's 1 s never reaches: no strain at which both flow, no exponent
    slow = 1e3 * (1 + 300 * 4e-3 * t) * np.minimum(t / 0.5, 1.0)
    late = _with_marks(_log(tmp_path / "t.log", t, 4e-3 * t, slow), marks)
    fast = measure_eta_rate(late, specs[1], G_ref=G_ref)
    assert fast.status == RESOLVED and fast.info["window_s"] == 1.0, fast.reason
    assert equal_strain_pair([logs[0], late], specs, (pair[0], fast), G_ref) is None
    none = ProbeResult("e", 0.1, gauge, _m_affine, pair[0], fast, rate_pair=None).to_dict()
    assert np.isnan(none["eta_rate_exponent"]) and "no added strain" in none["eta_rate_exponent_reason"]


def test_G_of_an_elastic_unloading_and_of_rubble_that_rearranges(tmp_path):
    """An unloading ramp on a linear solid gives its slope (resolved, 1e-6);
    one whose slope doubles along the ramp is not linear (unresolved); one
    whose stress change is within the stress's fluctuations gives an upper
    bound (change + 2 rms) / strain, above the true G, and is resolved once
    the fluctuations are small."""
    spec = {"ramp_s": 1.0, "fit_from_s": 0.2}
    t = np.linspace(0.0, 1.0, 201)
    eps = 1e-3 - 1e-4 * t
    sig = 4e5 - 3e8 * (1e-3 - eps)
    m = measure_G(_log(tmp_path / "g.log", t, eps, sig, kind="G"), spec)
    assert m.status == RESOLVED and m.value == pytest.approx(3e8, rel=1e-6)
    sig2 = 4e5 - 3e8 * (1e-3 - eps) * (1 + 2 * t)
    m2 = measure_G(_log(tmp_path / "g2.log", t, eps, sig2, kind="G"), spec)
    assert m2.status == UNRESOLVED and "not linear" in m2.reason
    # rubble: a 300 Pa unloading in 400 Pa rms of contact rearrangement (as in
    # the demo's rubble) is no elastic response, whatever slope the fit finds
    noise = np.random.default_rng(1).normal(0.0, 400.0, t.size)
    sig3 = 2e3 - 3e6 * (1e-3 - eps) + noise
    m3 = measure_G(_log(tmp_path / "g3.log", t, eps, sig3, kind="G"), spec)
    assert m3.status == UPPER_BOUND and "within its fluctuations" in m3.reason
    assert m3.value > 3e6  # a bound above the G the log was made with
    # the same unloading with 10 Pa rms is resolved, within its uncertainty
    sig4 = 2e3 - 3e6 * (1e-3 - eps) + noise / 40
    m4 = measure_G(_log(tmp_path / "g4.log", t, eps, sig4, kind="G"), spec)
    assert m4.status == RESOLVED and abs(m4.value - 3e6) < 3 * m4.uncertainty


def test_a_G_above_its_voigt_bound_is_not_G():
    """With x held G_affine bounds the elastic G from above: a resolved G more
    than 3 of its uncertainties above it (the rubble's 2.56e7 +- 0.17e7 Pa
    against the bare step's 1.85e7, measured) is unresolved with the reason;
    within 3 (the tiny scene's 4.93e8 +- 0.17e8 against 4.65e8) it stands, and
    bounds of G are left alone."""
    from pyhidem.probes import Measurement, within_voigt

    aff = Measurement(1.85e7, UPPER_BOUND, float("nan"), "affine", {})
    m = within_voigt(Measurement(2.56e7, RESOLVED, 0.166e7, "ramp", {"d_start": 0.017}), aff)
    assert m.status == UNRESOLVED and "4.3 sigma above G_affine" in m.reason and m.info["d_start"] == 0.017
    ok = Measurement(4.93e8, RESOLVED, 0.173e8, "ramp", {})
    assert within_voigt(ok, Measurement(4.65e8, UPPER_BOUND, float("nan"), "affine", {})) is ok
    bound = Measurement(5e7, UPPER_BOUND, float("nan"), "fluctuations", {})
    assert within_voigt(bound, aff) is bound


def test_run_json_names_every_probe(tmp_path):
    """The default scene gets the G probe and the two rate probes (the second
    at 4 x the rate, both extended for the time the first needs to reach a
    strain of 1e-3, the first with the
    unloading tail); the creep option replaces them by one creep probe."""
    info = write_scene(preset("sea-ice", "tiny"), tmp_path / "a")
    probes = json.loads((info.folder / "run.json").read_text())["probes"]
    assert set(probes) == {"G", "eta", "eta2"}
    eta, eta2 = probes["eta"], probes["eta2"]
    assert eta2["rate_1_per_s"] == pytest.approx(4.0 * eta["rate_1_per_s"])
    assert eta["flow_s"] == pytest.approx(eta2["flow_s"])  # as long as the slower one needs
    assert eta["flow_s"] * eta["rate_1_per_s"] == pytest.approx(1e-3)
    assert "tail_transits" in eta and "tail_transits" not in eta2
    assert "tail start" in (info.folder / "probe_eta.lammps").read_text()
    assert "tail start" not in (info.folder / "probe_eta2.lammps").read_text()
    info = write_scene(preset("sea-ice", "tiny", probe_eta_kind="creep"), tmp_path / "b")
    assert set(json.loads((info.folder / "run.json").read_text())["probes"]) == {"G", "creep"}


def test_held_confinement_is_plane_strain_with_the_lattice_poisson_ratio(tmp_path):
    """confinement = held (the x-edge columns held from the start of the
    loading): the same unbreakable lattice loaded to eps_y = 1e-3. The x edges
    do not move (eps_x constant to 1e-12 through the loading) and sigma_x,
    their reaction, is the lattice's Poisson ratio -S12/S22 = 0.190 times
    sigma_y (z free: sigma_x = nu_yx sigma_y in plane strain along x), the
    slope of sigma_x against sigma_y over the loading's second half (past the
    ramp's ringing; measured 0.205, +7.6 %). Allowed 10 %: the same edge-column reaction over the
    nominal area measured +6.8 % in the held probe above. The probe from its
    final state still finds G of the body within 3 %."""
    from pyhidem.dumps import merge_thermo, read_thermo

    scene = preset("sea-ice", "tiny", **{**ELASTIC, "confining_pressure": None}, confinement="held")
    k_a, k_t = _beam_springs(scene)
    S = np.linalg.inv(lattice_constants(k_a, k_t, scene.d0))
    row = _probe_one_state(tmp_path, scene)
    blocks = [b for b in read_thermo(tmp_path / "log.lammps") if "v_sigy" in b]
    th = merge_thermo(blocks, list(blocks[0]))
    assert np.ptp(th["v_epsx"]) < 1e-12
    half = slice(len(th["v_sigy"]) // 2, None)
    slope = np.polyfit(th["v_sigy"][half], th["v_sigx"][half], 1)[0]
    assert slope == pytest.approx(-S[0, 1] / S[1, 1], rel=0.10), slope
    assert row.G.status == RESOLVED, row.G.reason
    assert row.G.value == pytest.approx(affine_bond_sum(tmp_path, k_a, k_t), rel=0.03)


def test_G_affine_moves_the_contacts_friction_springs(lmp_factory):
    """G_affine's affine step through the probes' own deck lines
    (:class:`pyhidem.probes.AffineStep`) on two spheres touching at 45 degrees
    in the x-y plane, no beam: compressing along y turns the pair and slides it
    tangentially, so delta(sigma_y - sigma_x)/strain = (k_t r^2/2 - F_n r)/V,
    with k_t = 2 a E / ((2 - nu)(1 + nu)) the Mindlin stiffness of LAMMPS's
    ``tangential mindlin NULL`` (a = sqrt(R delta) for R = r1 r2/(r1 + r2)) and
    F_n the Hertz force read from LAMMPS. A bare ``displace_atoms`` leaves the
    contact history alone and gives -F_n r / V (here -0.017 of the answer).
    Within 1 % (measured +0.01 %); the particles' velocities and angular
    velocities come back to what they were, their positions to strain^2 of the
    pair's size, and the probe's clock moves on by the steps taken."""
    from pyhidem.probes import AFFINE_HISTORY_STEPS, AffineStep

    E, nu, R, overlap, dt = 1.0e9, 0.3, 1.0, 0.02, 1.0e-4
    r = 2 * R - overlap
    c = float(r / np.sqrt(2.0))
    coeffs = "bond_coeff      1 1000000000.0 0.0 1.2 0.0002 0.35"
    thermo = "thermo_style    custom step v_simt\nthermo_modify   format float %.10g"
    lmp = lmp_factory(
        f"""
units si
atom_style bpm/sphere
boundary f f f
newton on on
region box block -10 10 -10 10 -10 10
create_box 1 box bond/types 1 extra/bond/per/atom 4 extra/special/per/atom 8
create_atoms 1 single 0 0 0
create_atoms 1 single {c!r} {c!r} 0
set type 1 diameter {2 * R}
set type 1 density 917
comm_modify vel yes
special_bonds lj 0 1 1 coul 0 1 1
bond_style hidem/beam
{coeffs}
pair_style granular
pair_coeff * * hertz/material {E} 0.5 {nu} tangential mindlin NULL 1.0 0.4 damping tsuji
timestep {dt}
fix nve all nve/bpm/sphere
group plo id 1
group phi id 2
variable area_y equal 1.0
variable Ly0 equal 1.0
variable simt equal step*dt
variable tck equal 0.0
velocity all set 0.01 -0.02 0.03 units box
set atom 2 omega 0.004 -0.005 0.006
{thermo}
run 0 post no
variable fn equal sqrt(fx[2]^2+fy[2]^2+fz[2]^2)
variable fn0 equal $(v_fn)
"""
    )

    def state():
        order = np.argsort(lmp.numpy.extract_atom("id")[:2])
        return np.hstack([np.array(lmp.numpy.extract_atom(q)[:2])[order] for q in ("x", "v", "omega")])

    before = state()
    block = AffineStep(coeffs, "fix             nve all nve/bpm/sphere", dt).block(thermo, 1e-5)
    lmp.commands_string(block)
    lmp.commands_string("variable gaff equal $((v_ginf_p-v_ginf_m)/(2*1e-05))")
    G_aff = lmp.extract_variable("gaff", None, 0)
    fn = lmp.extract_variable("fn0", None, 0)
    a = np.sqrt(R / 2 * overlap)
    k_t = 2 * a * E / ((2 - nu) * (1 + nu))
    expected = k_t * r**2 / 2 - fn * r
    assert G_aff == pytest.approx(expected, rel=0.01), (G_aff, expected, -fn * r)
    # positions to strain^2 of the pair's size (the ramp's +1, -2, +1 steps), velocities exactly
    moved = state() - before
    assert np.abs(moved[:, :3]).max() < 2 * 1e-5**2 * r and np.abs(moved[:, 3:]).max() < 1e-15, moved
    assert lmp.extract_variable("tck", None, 0) == pytest.approx(3 * AFFINE_HISTORY_STEPS * dt)
