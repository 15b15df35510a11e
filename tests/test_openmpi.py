"""The plugin under an Open MPI LAMMPS 4Feb2025 (``make lammps-openmpi``).

``make test`` builds ``.lammps-openmpi/bin/lmp`` and
``.lammps-openmpi/plugins/hidemplugin.so`` (``scripts/build_lammps_openmpi.sh``)
and requires them (``PYHIDEM_REQUIRE_ENGINES=openmpi``): missing, every test
here fails. Without that requirement (plain ``pytest``, or ``make test
PYHIDEM_ENGINES=wheel``) they are skipped when absent. Each check runs that ``lmp`` under
``mpirun --allow-run-as-root -np 2`` with ``LAMMPS_PLUGIN_PATH`` pointing at the
plugin folder: the other engine the plugin has to work with, besides the
PyPI wheel (22Jul2025, MPICH) that the rest of the suite uses.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from beamutil import bar_continue_deck, bar_write_deck, continuation_difference, fcc_commands
from conftest import cli_command, run_lmp, source_env
from engineutil import need

from pyhidem.dumps import read_break_log
from pyhidem.launch import launch_command
from pyhidem.validation import Cantilever, PullTest

ROOT = Path(__file__).resolve().parents[1]
PREFIX = ROOT / ".lammps-openmpi"
LMP = PREFIX / "bin" / "lmp"
PLUGINS = PREFIX / "plugins"
PLUGIN = PLUGINS / "hidemplugin.so"


def _mpirun() -> str | None:
    # Open MPI's own launcher, whatever `mpirun` the PATH (the venv: MPICH) has first
    for cand in ("/usr/bin/mpirun.openmpi", "/usr/bin/mpirun"):
        if os.access(cand, os.X_OK):
            return cand
    return shutil.which("mpirun.openmpi")


MPIRUN = _mpirun()

if not (LMP.exists() and PLUGIN.exists()):
    MISSING = (
        f"no Open MPI LAMMPS: {LMP.relative_to(ROOT)} or {PLUGIN.relative_to(ROOT)} is absent "
        "(build them with `make lammps-openmpi`)"
    )
elif MPIRUN is None:
    MISSING = "Open MPI's mpirun (/usr/bin/mpirun.openmpi) not found (apt-get install openmpi-bin)"
else:
    MISSING = None


@pytest.fixture(autouse=True)
def _open_mpi_lammps():
    need("openmpi", MISSING)


pytestmark = pytest.mark.mpi


def _env() -> dict:
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("OMPI_", "PMIX_", "PMI_", "HYDRA_", "MPICH_", "I_MPI_"))
    }
    env["LAMMPS_PLUGIN_PATH"] = str(PLUGINS)
    env["OMP_NUM_THREADS"] = "1"
    # containers: no CMA single-copy between ranks (ptrace is usually denied)
    env["OMPI_MCA_btl_vader_single_copy_mechanism"] = "none"
    env["OMPI_MCA_rmaps_base_oversubscribe"] = "1"
    env.pop("HIDEM_PLUGIN_DIR", None)
    return env


def run_ompi(deck: str, cwd: Path, np_: int = 2, name: str = "in.lammps", timeout: float = 120.0) -> str:
    """Run ``deck`` with the Open MPI ``lmp`` on ``np_`` ranks; return stdout."""
    cwd = Path(cwd)
    (cwd / name).write_text(deck)
    cmd = launch_command(np_, f"{MPIRUN} --allow-run-as-root", lmp=[str(LMP)], env=_env()) + [
        "-in",
        name,
        "-log",
        f"log.{name}",
        "-nocite",
    ]
    proc = subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise AssertionError(
            f"{' '.join(cmd)} failed (rc={proc.returncode}):\n{proc.stdout[-4000:]}\n{proc.stderr[-2000:]}"
        )
    return proc.stdout


def _n_ranks(out: str) -> int:
    m = re.findall(r"(\d+) by (\d+) by (\d+) MPI processor grid", out)
    assert m, "no processor grid in the output"
    a, b, c = map(int, m[-1])
    return a * b * c


def test_engine_is_4feb2025_open_mpi_with_the_plugin(tmp_path):
    out = run_ompi("region b block 0 1 0 1 0 1\ncreate_box 1 b\ninfo communication\nplugin list\n", tmp_path)
    assert "LAMMPS (4 Feb 2025" in out
    assert re.search(r"MPI version: Open MPI", out), out[-3000:]
    assert _n_ranks(out) == 2
    assert f"Loaded 1 plugins from {PLUGINS}" in out
    assert "bond style plugin hidem/beam" in out and "fix style plugin buoyancy" in out


def test_pull_breaks_at_eps_c_within_one_step(tmp_path):
    """The pull deck on 2 ranks: the two particles sit on different ranks (the
    box splits at x = 0.5 d0), so the ghost cutoff must reach across the bond."""
    p = PullTest()
    deck = p.deck()
    assert "comm_modify     vel yes" in deck
    deck = deck.replace("comm_modify     vel yes", f"comm_modify     vel yes cutoff {2.0 * p.d0}")
    out = run_ompi(deck, tmp_path, name="in.pull")
    assert _n_ranks(out) == 2
    brk = read_break_log(tmp_path / p.log)
    assert len(brk) == 1, brk
    strain = brk[0]["strain"]
    print(f"\n[openmpi -np 2] pull: break strain {strain:.9g} vs eps_c {p.eps_c} (+ one step {p.strain_per_step:.3g})")
    assert p.eps_c < strain <= p.eps_c + p.strain_per_step * (1 + 1e-9)


def test_cantilever_tip_deflection(tmp_path):
    c = Cantilever(n_beams=10)
    out = run_ompi(c.deck(), tmp_path, name="in.cantilever")
    assert _n_ranks(out) == 2
    got = float(re.search(r"TIP_DEFLECTION_M (\S+)", out).group(1))
    err = got / c.expected() - 1.0
    print(f"\n[openmpi -np 2] cantilever: tip {got:.9g} m vs F L^3/3EI {c.expected():.9g} m, rel err {err:.2e}")
    assert abs(err) < 1e-5  # as on the wheel engine (measured -1.75e-6 there)


def _read_dump(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS"))
    return np.array([[float(v) for v in ln.split()] for ln in lines[i + 1 :]])


def test_two_ranks_follow_the_one_rank_trajectory(tmp_path):
    """A small vibrating slab, with gravity and fix buoyancy, run 400 steps on 1
    and on 2 ranks: same positions (to 1e-9 d0) and same bond energy (1e-8)."""
    deck = fcc_commands(4, 3, 2, d0=1.0, E=1e9, nu=0.0, boundary="f f f", pad=3.0, extra="break no")
    deck += """
velocity all create 1e23 5531 loop geom
fix 1 all nve/bpm/sphere
fix 2 all gravity 9.81 vector 0 0 -1
fix 3 all buoyancy 1025 917 1.5 9.81 linear 10.0
timestep 1e-4
thermo_style custom step ebond ke
thermo_modify format float %.15g
thermo 400
run 400
write_dump all custom traj.dump id x y z vx vy vz modify sort id format float %.17g
"""
    res = {}
    for np_ in (1, 2):
        d = tmp_path / f"np{np_}"
        d.mkdir()
        out = run_ompi(deck, d, np_=np_, name="in.slab")
        assert _n_ranks(out) == np_
        ebond = [float(m.group(1)) for m in re.finditer(r"^\s*400\s+(\S+)\s+\S+\s*$", out, re.M)]
        assert ebond, out[-3000:]
        res[np_] = (_read_dump(d / "traj.dump"), ebond[-1])
    (a, ea), (b, eb) = res[1], res[2]
    assert np.array_equal(a[:, 0], b[:, 0])
    dx = np.abs(a[:, 1:4] - b[:, 1:4]).max()
    print(f"\n[openmpi] slab 1 vs 2 ranks: max |dx| {dx:.3e} m, E_bond {ea:.12g} vs {eb:.12g}")
    assert ea > 0.0
    assert dx < 1e-9
    assert eb == pytest.approx(ea, rel=1e-8)


def test_rubble_deck_on_two_ranks_matches_the_wheel(tmp_path):
    """The beam-free rubble scene (decks/rubble.lammps, pair_style granular and
    moving granular walls) on LAMMPS 4Feb2025 under Open MPI, 2 ranks, against
    the wheel's LAMMPS on 1 rank: the same effective stress over the strain window."""
    from pyhidem.rubble import read_rubble_log, rubble_preset, run_rubble, window_stress, write_rubble

    r = rubble_preset("tiny")
    info = write_rubble(r, tmp_path / "wheel", engine="lammps")
    run_rubble(info.folder, tags=("fast",))
    wheel = window_stress(read_rubble_log(info.folder / "log.lammps"), r.window)[0]
    ompi_dir = tmp_path / "ompi"
    write_rubble(r, ompi_dir, engine="lammps")
    out = run_ompi((ompi_dir / "in.lammps").read_text(), ompi_dir, name="in.lammps", timeout=300)
    assert _n_ranks(out) == 2 and "RUBBLE DONE" in out
    ompi = window_stress(read_rubble_log(ompi_dir / "log.in.lammps"), r.window)[0]
    print(
        f"\n[openmpi -np 2] rubble tiny: sigma {ompi:.6g} Pa vs the wheel's (1 rank) {wheel:.6g} Pa, "
        f"rel diff {ompi / wheel - 1:.2e}"
    )
    assert ompi == pytest.approx(wheel, rel=0.02)


def test_data_file_crosses_lammps_versions(tmp_path):
    """A data file with the beam state (section HidemBeams), written by the
    wheel's LAMMPS 22Jul2025 and read by LAMMPS 4Feb2025 on 2 ranks, and the
    other way round: the forces of the restart continuation on the writing side
    (1e-10 of the largest) and its later breaks, step for step."""
    # 22Jul2025 (wheel, 1 rank) writes; 4Feb2025 (2 ranks) reads
    w = tmp_path / "wheel"
    (w / "restart").mkdir(parents=True)
    run_lmp(bar_write_deck(), w, name="in.write")
    run_lmp(bar_continue_deck("restart", "../mid.restart"), w / "restart")
    (w / "ompi").mkdir()
    run_ompi(bar_continue_deck("data", "../mid.data"), w / "ompi")
    # 4Feb2025 (2 ranks) writes; 22Jul2025 (wheel, 1 rank) reads
    o = tmp_path / "ompi"
    (o / "restart").mkdir(parents=True)
    run_ompi(bar_write_deck(), o, name="in.write")
    run_ompi(bar_continue_deck("restart", "../mid.restart"), o / "restart")
    (o / "wheel").mkdir()
    run_lmp(bar_continue_deck("data", "../mid.data"), o / "wheel")
    assert "version 22 Jul 2025" in (w / "mid.data").read_text().splitlines()[0]
    assert "version 4 Feb 2025" in (o / "mid.data").read_text().splitlines()[0]
    for name, ref, other in (
        ("22Jul2025 -> 4Feb2025", w / "restart", w / "ompi"),
        ("4Feb2025 -> 22Jul2025", o / "restart", o / "wheel"),
    ):
        diff = continuation_difference(ref, other)
        print(
            f"\n[data file {name}] force {diff['force']:.2e} torque {diff['torque']:.2e} breaks {len(diff['breaks_b'])}"
        )
        assert diff["force"] < 1e-10 and diff["torque"] < 1e-10
        assert len(diff["breaks_a"]) >= 20 and diff["breaks_b"] == diff["breaks_a"]


def test_probe_from_a_data_file_on_another_lammps(tmp_path, monkeypatch):
    """The tiny sea-ice run on the wheel (22Jul2025); its e0.00025 checkpoint
    (intact: d0.9 lands inside the slab's split since it settles at rest)
    written as a data file (pyhidem datafiles) and probed by LAMMPS 4Feb2025 on 2 Open
    MPI ranks (pyhidem probe --from data --lmp ... --launcher ...): the stresses
    of the wheel's probe from the restart file, to the thermo's 10 digits."""
    from pyhidem.portable import write_data_checkpoints
    from pyhidem.probes import log_path, probe_table, run_probes

    run = tmp_path / "run"
    for args in (("deck", "sea-ice", "--size", "tiny", "--out", str(run)), ("run", str(run), "--quiet")):
        proc = subprocess.run(cli_command(*args), env=source_env(), capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-3000:]
    run_probes(run, levels=["e0.00025"], progress=None)
    wheel = probe_table(log_path(run, "G", "e0.00025"))
    write_data_checkpoints(run, levels=["e0.00025"], progress=None)
    for key, value in _env().items():
        if key.startswith("OMPI_") or key == "LAMMPS_PLUGIN_PATH":
            monkeypatch.setenv(key, value)
    monkeypatch.delenv("HIDEM_PLUGIN_DIR", raising=False)
    run_probes(
        run,
        np=2,
        levels=["e0.00025"],
        progress=None,
        source="data",
        lmp=str(LMP),
        launcher=f"{MPIRUN} --allow-run-as-root",
    )
    log = log_path(run, "G", "e0.00025")
    assert "LAMMPS (4 Feb 2025)" in log.read_text() and _n_ranks(log.read_text()) == 2
    ompi = probe_table(log)
    assert np.array_equal(wheel["Step"], ompi["Step"]) and np.array_equal(wheel["v_damage"], ompi["v_damage"])
    for key in ("v_sigy", "v_sigx"):
        rel = np.abs(wheel[key] - ompi[key]).max() / np.abs(wheel[key]).max()
        print(f"\n[4Feb2025, 2 ranks, from the wheel's data file] {key}: {rel:.2e} of the largest")
        assert rel < 1e-8
