"""The rubble scene (beam-free fragments) for LAMMPS and LIGGGHTS.

Pure-Python checks (fragment sizes, packing, decks, CLI, log reading) always run.
The engine checks run the scene with the wheel's ``lmp`` and Debian's
``liggghts``; ``make test`` installs LIGGGHTS and requires it
(``PYHIDEM_REQUIRE_ENGINES=liggghts``: missing, those tests fail; otherwise they
are skipped when it is absent).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from engineutil import need

from pyhidem.cli import main as cli_main
from pyhidem.deck import DECKS_DIR, _fmt
from pyhidem.dumps import parse_thermo, read_dump
from pyhidem.rubble import (
    Rubble,
    analyze_rubble,
    choose_rubble_timestep,
    fragment_diameters,
    pack,
    rayleigh_time,
    read_rubble_log,
    rubble_preset,
    rubble_width_strain,
    run_rubble,
    tangential_damping_ratio,
    write_rubble,
)
from pyhidem.scene import ParameterError


def _liggghts_missing():
    try:
        from pyhidem.rubble import liggghts_executable

        liggghts_executable()
        return None
    except FileNotFoundError as exc:
        return str(exc)


LIGGGHTS_MISSING = _liggghts_missing()


# --------------------------------------------------------------------------- fragments
def test_fragment_diameters_follow_the_truncated_power_law():
    rng = np.random.default_rng(7)
    d = fragment_diameters(rng, 2.0e4, 0.5, 2.0, 2.2)
    assert d.min() >= 0.5 and d.max() <= 2.0
    vol = math.pi / 6 * d**3
    assert 2.0e4 <= vol.sum() < 2.0e4 + vol.max()
    # maximum-likelihood exponent of a power law truncated to [0.5, 2]
    grid = np.linspace(1.5, 3.0, 301)

    def loglike(a):
        norm = (2.0 ** (1 - a) - 0.5 ** (1 - a)) / (1 - a)
        return -a * np.log(d).sum() - len(d) * np.log(norm)

    a_hat = grid[np.argmax([loglike(a) for a in grid])]
    print(f"\n{len(d)} fragments, fitted size exponent {a_hat:.3f} (drawn with 2.2)")
    assert abs(a_hat - 2.2) < 0.05


def test_pack_is_overlap_free_inside_the_box_at_the_packing_fraction():
    r = rubble_preset("tiny")
    pos, d = pack(r)
    rad = 0.5 * d
    L = np.array([r.lx, r.ly, r.lz])
    assert np.all(pos - rad[:, None] >= -1e-12) and np.all(pos + rad[:, None] <= L + 1e-12)
    from scipy.spatial import cKDTree

    pairs = cKDTree(pos).query_pairs(d.max(), output_type="ndarray")
    gap = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1) - rad[pairs[:, 0]] - rad[pairs[:, 1]]
    phi = (math.pi / 6 * d**3).sum() / np.prod(L)
    print(f"\n{len(d)} fragments, packing fraction {phi:.4f}, smallest gap {gap.min():.2e} m")
    assert gap.min() > -1e-6 * r.d_min
    assert r.packing <= phi < r.packing + math.pi / 6 * r.d_max**3 / np.prod(L)
    # the same seed gives the same fragments
    pos2, d2 = pack(r)
    assert np.array_equal(pos, pos2) and np.array_equal(d, d2)


def test_pack_says_when_the_packing_is_too_dense():
    with pytest.raises(ValueError, match="packing = 0.59"):
        pack(rubble_preset("tiny", packing=0.59), max_iter=50)


@pytest.mark.parametrize(
    "changes, name",
    [
        (dict(d_max=0.4), "d_max"),
        (dict(rate_ratio=1.0), "rate_ratio"),
        (dict(window=(0.1, 0.5)), "window"),
        (dict(packing=0.7), "packing"),
        (dict(lz=1.0), "lz"),
        (dict(friction=-0.1), "friction"),
        (dict(nu=0.5), "nu"),
        (dict(dt=0.0), "dt"),
        (dict(restitution=0.0), "restitution"),
    ],
)
def test_bad_parameters_are_named(changes, name):
    with pytest.raises(ParameterError, match=name):
        rubble_preset("tiny", **changes)


def test_bad_size_is_named():
    with pytest.raises(ParameterError, match="size"):
        Rubble(size="paper")


def test_settings_and_unknown_names():
    r = rubble_preset("tiny").with_settings(["strain_rate=0.4", "window=0.02 0.1", "dt=none"])
    assert r.strain_rate == 0.4 and r.window == (0.02, 0.1) and r.dt is None
    with pytest.raises(ParameterError, match="unknown rubble parameter 'E0'"):
        r.with_settings(["E0=1"])
    with pytest.raises(ParameterError, match="size must be one of"):
        rubble_preset("paper")


# --------------------------------------------------------------------------- contact model
@pytest.mark.parametrize("nu", [0.0, 0.3, 0.45])
def test_tangential_damping_ratio_is_liggghts_gamma_t_over_gamma_n(nu):
    E = 1e9
    # one material: E* = E / (2 (1 - nu^2)), G* = E / (4 (2 - nu)(1 + nu)) (LIGGGHTS and LAMMPS mixing)
    Es = 1.0 / (2 * (1 - nu * nu) / E)
    Gs = 1.0 / (2 * 2 * (2 - nu) * (1 + nu) / E)
    R, delta = 0.25, 1e-3
    Sn, St = 2 * Es * math.sqrt(R * delta), 8 * Gs * math.sqrt(R * delta)
    assert tangential_damping_ratio(nu) == pytest.approx(math.sqrt(St / Sn), rel=1e-12)


def test_time_step_is_a_fraction_of_the_rayleigh_time():
    r = rubble_preset("tiny")
    G = r.E / (2 * (1 + r.nu))
    tr = math.pi * 0.25 * math.sqrt(r.rho_i / G) / (0.1631 * r.nu + 0.8766)
    assert rayleigh_time(r) == pytest.approx(tr, rel=1e-12)
    dt, why = choose_rubble_timestep(r)
    assert dt == pytest.approx(0.15 * tr) and "Rayleigh" in why
    assert choose_rubble_timestep(r.replace(dt=1e-5))[0] == 1e-5


# --------------------------------------------------------------------------- decks
def test_decks_for_both_engines_describe_the_same_scene(tmp_path):
    r = rubble_preset("tiny")
    a = write_rubble(r, tmp_path / "lmp", engine="lammps")
    b = write_rubble(r, tmp_path / "lg", engine="liggghts")
    assert (tmp_path / "lmp" / "rubble.data").read_bytes() == (tmp_path / "lg" / "rubble.data").read_bytes()
    assert a.dt == b.dt and a.steps == b.steps and a.rates == b.rates == {"fast": 0.5, "slow": 0.25}
    assert a.decks["fast"].name == "in.lammps" and b.decks["fast"].name == "in.liggghts"
    lmp = a.decks["fast"].read_text()
    lg = b.decks["fast"].read_text()
    for text in (lmp, lg):
        assert "@" not in text.replace("@ m", "")  # every placeholder filled
        assert f"timestep        {_fmt(a.dt)}" in text
        assert "(x<0.0)" in text and f"(x>{r.lx!r})" in text
        assert f"run             {a.steps['fast']}" in text
    xt = tangential_damping_ratio(r.nu)
    assert (
        f"hertz/material {r.E!r} {r.restitution!r} {r.nu!r} tangential mindlin NULL {xt!r} "
        f"{r.friction!r} damping coeff_restitution"
    ) in lmp
    assert "pair_style      gran model hertz tangential history" in lg
    assert f"coefficientFriction peratomtypepair 1 {r.friction!r}" in lg
    assert f"move/mesh mesh top linear 0.0 -{r.strain_rate * r.ly!r} 0.0" in lg
    stl = (tmp_path / "lg" / "wall_top.stl").read_text()
    ys = {float(line.split()[2]) for line in stl.splitlines() if line.strip().startswith("vertex")}
    assert ys == {r.ly}
    assert "in.slow.lammps" in str(a.decks["slow"]) and "in.slow.liggghts" in str(b.decks["slow"])


def test_the_installed_package_has_both_templates():
    assert (DECKS_DIR / "rubble.lammps").is_file()
    assert (DECKS_DIR / "rubble.liggghts").is_file()


def test_cli_deck_rubble(tmp_path, capsys):
    assert cli_main(["deck", "rubble", "--engine", "liggghts", "--size", "tiny", "--out", str(tmp_path / "lg")]) == 0
    assert (tmp_path / "lg" / "in.liggghts").is_file() and (tmp_path / "lg" / "in.slow.liggghts").is_file()
    assert "liggghts -in in.liggghts" in capsys.readouterr().out
    assert (
        cli_main(["deck", "rubble", "--size", "tiny", "--out", str(tmp_path / "lmp"), "--set", "strain_rate=0.4"]) == 0
    )
    assert "strain rate 0.4 1/s" in capsys.readouterr().out
    assert (tmp_path / "lmp" / "in.lammps").is_file()
    assert cli_main(["deck", "rubble", "--size", "paper", "--out", str(tmp_path / "x")]) == 2
    assert "size must be one of" in capsys.readouterr().err
    assert cli_main(["deck", "sea-ice", "--engine", "liggghts", "--out", str(tmp_path / "y")]) == 2
    assert "only the rubble scene runs on LIGGGHTS" in capsys.readouterr().err
    assert cli_main(["deck", "rubble", "--out", str(tmp_path / "z"), "--set", "packing=0.8"]) == 2
    assert "packing must be < 0.6" in capsys.readouterr().err


def test_read_rubble_log_takes_either_engines_headers(tmp_path):
    lmp = "Step v_simt v_eps v_sigtop v_sigbot v_sigx KinEng\n0 0 0 0 0 0 0\n10 0.01 0.001 5 4 1 2\nLoop time of 1\n"
    lg = (
        "    Step          simt            eps         sigtop         sigbot           sigx         KinEng \n"
        "       0 0 0 0 0 0 0 \n      10 0.01 0.001 5 4 1 2 \nLoop time of 1 on 1 procs\n"
    )
    for name, text in (("log.lammps", lmp), ("log.liggghts", lg)):
        (tmp_path / name).write_text(text)
        t = read_rubble_log(tmp_path / name)
        assert list(t["Step"]) == [0, 10] and t["sigtop"][1] == 5.0 and t["sigx"][1] == 1.0
    (tmp_path / "bad").write_text("Step KinEng\n0 0\n")
    with pytest.raises(ValueError, match="rubble columns"):
        read_rubble_log(tmp_path / "bad")


# --------------------------------------------------------------------------- engines
@pytest.fixture
def liggghts():
    need("liggghts", LIGGGHTS_MISSING)


def _short(r: Rubble, **kw) -> Rubble:
    return r.replace(strain_max=0.05, window=(0.0, 0.05), **kw)


def test_liggghts_dumps_and_log_are_read_like_lammps_ones(tmp_path, liggghts):
    """A short run on both engines with dumps: pyhidem's readers read LIGGGHTS's
    dump and log; both engines start from the same fragments and, before the
    trajectories part (round-off grows in a granular flow), move them alike."""
    r = _short(rubble_preset("tiny"), dump_every=100)
    frames = {}
    for engine in ("lammps", "liggghts"):
        info = write_rubble(r, tmp_path / engine, engine=engine)
        run_rubble(info.folder, tags=("fast",))
        files = sorted((tmp_path / engine / "dumps").glob("fast.*.txt"), key=lambda p: int(p.name.split(".")[1]))
        assert len(files) == info.steps["fast"] // 100 + 1
        frames[engine] = [read_dump(files[0]), read_dump(files[3])]
        log = (tmp_path / engine / ("log.lammps" if engine == "lammps" else "log.liggghts")).read_text()
        assert any("sigtop" in b or "v_sigtop" in b for b in parse_thermo(log))
    (a0, a3), (b0, b3) = frames["lammps"], frames["liggghts"]
    assert b0.n_atoms == a0.n_atoms == info.n_fragments
    assert b0.names[:6] == ["id", "type", "radius", "x", "y", "z"]
    assert np.array_equal(a0.ids, b0.ids)
    assert np.allclose(a0["radius"], b0["radius"], rtol=1e-8)
    assert np.abs(a0.positions - b0.positions).max() < 1e-8
    dx = np.linalg.norm(a3.positions - b3.positions, axis=1)
    moved = np.abs(a3.positions - a0.positions).max()
    print(
        f"\nstep {a3.step}: fragments moved up to {moved:.3g} m; LAMMPS vs LIGGGHTS positions differ by "
        f"{np.median(dx):.3g} m (median), {dx.max():.3g} m (max)"
    )
    assert a3.step == b3.step == 300 and moved > 0.1
    assert np.median(dx) < 0.01 * moved
    assert abs(rubble_width_strain(a3, r.lx) - rubble_width_strain(b3, r.lx)) < 2e-3


def test_without_friction_both_engines_follow_the_same_trajectory(tmp_path, liggghts):
    """friction = 0 leaves the Hertz normal force, its restitution damping, the
    flat walls (LIGGGHTS's moving mesh, LAMMPS's moving plane region) and the
    integrator: the two engines then move every fragment alike to 1e-7 m over
    300 steps (3 impacts of the wall deep). The friction's differences are in
    docs/engines.md."""
    r = _short(rubble_preset("tiny", friction=0.0), dump_every=300)
    frames = {}
    for engine in ("lammps", "liggghts"):
        info = write_rubble(r, tmp_path / engine, engine=engine)
        run_rubble(info.folder, tags=("fast",))
        frames[engine] = (
            read_dump(tmp_path / engine / "dumps" / "fast.0.txt"),
            read_dump(tmp_path / engine / "dumps" / "fast.300.txt"),
        )
    a0, a = frames["lammps"]
    b = frames["liggghts"][1]
    moved = np.abs(a.positions - a0.positions).max()
    dx = np.abs(a.positions - b.positions).max()
    dv = np.abs(a.velocities - b.velocities).max()
    print(
        f"\nfriction 0, step 300: fragments moved up to {moved:.3g} m; LAMMPS vs LIGGGHTS: "
        f"max |dx| {dx:.3g} m, max |dv| {dv:.3g} m/s"
    )
    assert moved > 0.1
    assert dx < 1e-7
    assert dv < 1e-5


def test_same_rubble_same_stress_and_eta_on_lammps_and_liggghts(tmp_path, liggghts):
    """The tiny rubble (about 740 fragments) at 0.5 and 0.25 1/s on both engines:
    effective stress over the strain window and eta = delta(sigma)/delta(rate)
    agree within 10 %. Error budget: the two engines integrate the same
    contact law with different code (LIGGGHTS' hertz/history against LAMMPS'
    granular hertz/material), so the fragments' trajectories part after a few
    collisions and the agreement is that of two samples of one granular flow,
    not of one trajectory (without friction, the test above follows one
    trajectory to 1e-7 m); measured 2-5 % on both quantities, allowed 2 x the
    largest."""
    r = rubble_preset("tiny")
    res, walls = {}, {}
    for engine in ("lammps", "liggghts"):
        info = write_rubble(r, tmp_path / engine, engine=engine)
        walls[engine] = run_rubble(info.folder)
        res[engine] = analyze_rubble(info.folder)
    a, b = res["lammps"], res["liggghts"]
    d_sig = b.sigma_Pa / a.sigma_Pa - 1
    d_slow = b.sigma["slow"] / a.sigma["slow"] - 1
    d_eta = b.eta_Pa_s / a.eta_Pa_s - 1
    print(f"\nrubble tiny, {info.n_fragments} fragments, strain window {r.window}:")
    for e, x in res.items():
        print(
            f"  {e:8s}: sigma {x.sigma['fast']:.5g} Pa at {x.rates['fast']:g} 1/s, {x.sigma['slow']:.5g} Pa "
            f"at {x.rates['slow']:g} 1/s, eta {x.eta_Pa_s:.5g} Pa s "
            f"(runs {walls[e]['fast']:.1f} + {walls[e]['slow']:.1f} s)"
        )
    print(f"  LIGGGHTS vs LAMMPS: sigma {d_sig:+.2%}, slow sigma {d_slow:+.2%}, eta {d_eta:+.2%}")
    # the stress is the compaction's, well above the confinement, and grows with the rate
    assert a.sigma_Pa > 2 * r.confining_pressure and a.eta_Pa_s > 0 and b.eta_Pa_s > 0
    assert abs(d_sig) < 0.10
    assert abs(d_slow) < 0.10
    assert abs(d_eta) < 0.10


def test_liggghts_error_is_quoted(tmp_path, liggghts):
    info = write_rubble(_short(rubble_preset("tiny")), tmp_path, engine="liggghts")
    deck = info.decks["fast"]
    deck.write_text(
        deck.read_text().replace("pair_style      gran model hertz", "pair_style      gran model nosuchmodel")
    )
    from pyhidem.rubble import LiggghtsError

    with pytest.raises(LiggghtsError, match="ERROR"):
        run_rubble(tmp_path, tags=("fast",), timeout=60)


def test_run_rubble_names_a_bad_tag(tmp_path):
    write_rubble(_short(rubble_preset("tiny")), tmp_path, engine="lammps")
    with pytest.raises(ValueError, match="tags"):
        run_rubble(tmp_path, tags=("medium",))
