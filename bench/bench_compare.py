"""The same compression scene with hidem/beam, bpm/rotational and bpm/spring.

Physics (sea-ice ``tiny`` preset, 1 rank): the deck pyhidem writes for the
scene is run as written (hidem/beam) and rewritten for each upstream bond
style by :func:`pyhidem.bpm.bpm_deck` (mapped coefficients of
:mod:`pyhidem.bpm`, ``smooth no``, ``overlay/pair yes``; contacts, loading,
buoyancy, time step and checkpoints unchanged). Reported side by side: the
damage history d(eps_y), G and eta from the probes at every checkpoint
(:mod:`pyhidem.rheology`).

Speed (sea-ice ``demo`` preset on 100 m x 100 m, 17 644 particles; 1 and 2 MPI ranks): the
whole scene -- beams, Hertz-Mindlin contacts, loading fixes, buoyancy,
integration -- for a fixed number of loading steps; atom-steps per second from
LAMMPS's loop time, and the 2-rank speed-up.

Writes bench/out/compare.md, bench/out/compare.png and
bench/out/compare.json.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchutil import cpu_model, write_report  # noqa: E402

from pyhidem.bpm import BOND_MODELS, bpm_deck  # noqa: E402
from pyhidem.deck import write_scene  # noqa: E402
from pyhidem.dumps import merge_thermo, parse_thermo  # noqa: E402
from pyhidem.launch import run_deck  # noqa: E402
from pyhidem.rheology import analyze, run_probes  # noqa: E402
from pyhidem.scene import preset  # noqa: E402

_LOOP = re.compile(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_BOND = re.compile(r"^Bond\s*\|\s*\S+\s*\|\s*(\S+)", re.M)
TARGET_SPEED = 3.0  # whole scene: hidem/beam >= 3x bpm/rotational's atom-steps/s
TARGET_MPI = 1.7  # 2 ranks >= 1.7x 1 rank


def prepare(model: str, scene, folder: Path):
    """Write the scene's decks into ``folder``, rewritten for ``model``."""
    info = write_scene(scene, folder)
    if model != "hidem":
        for p in [folder / "in.lammps"] + sorted(folder.glob("probe_*.lammps")):
            p.write_text(bpm_deck(p.read_text(), scene, model, info.n_bonds))
    return info


def physics(model: str, work: Path) -> dict:
    scene = preset("sea-ice", "tiny")
    folder = work / ("phys-" + model.replace("/", "_"))
    info = prepare(model, scene, folder)
    t0 = time.perf_counter()
    out = run_deck(None, folder, np=1)
    wall = time.perf_counter() - t0
    loops = [tuple(float(x) for x in m.groups()) for m in _LOOP.finditer(out)]
    loop_s = sum(l[0] for l in loops)
    steps = sum(l[2] for l in loops)
    cols = ("v_simt", "v_epsy", "v_damage", "v_sigy")
    blocks = [b for b in parse_thermo((folder / "log.lammps").read_text()) if all(c in b for c in cols)]
    th = merge_thermo(blocks, cols)
    run_probes(folder, np=1, progress=None)
    rows = analyze(folder, fit=False)
    eps, d = np.asarray(th["v_epsy"], float), np.asarray(th["v_damage"], float)
    broke = np.nonzero(d < 1.0 - 0.5 / info.n_bonds)[0]
    return {
        "model": model,
        "n_atoms": info.n_atoms,
        "n_bonds": info.n_bonds,
        "dt_s": info.dt,
        "steps": int(steps),
        "loop_s": loop_s,
        "wall_s": wall,
        "atom_steps_per_s": info.n_atoms * steps / loop_s,
        "eps_first_break": float(eps[broke[0]]) if len(broke) else None,
        "d_at": {f"{e:g}": float(np.interp(e, eps, d)) for e in (0.002, 0.005, 0.01, 0.02)},
        "d_final": float(d[-1]),
        "peak_sigy_Pa": float(np.max(th["v_sigy"])),
        "history": {"eps_y": eps.tolist(), "d": d.tolist(), "sigma_y": list(map(float, th["v_sigy"]))},
        "probes": [
            {"level": r.level, "d": r.d, "d_end": r.d_end, "G_Pa": r.G_Pa, "eta_Pa_s": r.eta_Pa_s} for r in rows
        ],
    }


SPEED_FOOTPRINT = 100.0  # m: 17 644 particles at d0 = 2 m, about the 16k-atom slab of bench_bonds


def speed(model: str, ranks: int, steps: int, work: Path, size: str) -> dict:
    """Whole-scene atom-steps/s: settle 50 steps, then ``steps`` loading steps,
    on the preset ``size`` with a footprint of SPEED_FOOTPRINT x SPEED_FOOTPRINT."""
    fp = dict(lx=SPEED_FOOTPRINT, ly=SPEED_FOOTPRINT)
    scene0 = preset("sea-ice", size, **fp)
    folder = work / f"speed-{size}-{model.replace('/', '_')}"
    if not (folder / "in.lammps").exists():
        from pyhidem.timestep import choose_timestep

        dt = choose_timestep(scene0)[0]
        scene = preset("sea-ice", size, settle_time=50 * dt, **fp)
        prepare(model, scene, folder)
        text = (folder / "in.lammps").read_text()
        cut = text.index("# slow loading")
        (folder / "in.speed").write_text(text[:cut] + f"run             {steps}\n")
    out = run_deck(None, folder, np=ranks, name="in.speed", log=f"log.speed.{ranks}")
    loop, procs, nsteps, natoms = (float(x) for x in _LOOP.findall(out)[-1])
    bond = float(_BOND.findall(out)[-1])
    return {
        "model": model,
        "ranks": ranks,
        "atoms": int(natoms),
        "steps": int(nsteps),
        "loop_s": loop,
        "bond_s": bond,
        "bond_share": bond / loop,
        "atom_steps_per_s": natoms * nsteps / loop,
    }


def plot(phys: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    for r in phys:
        h = r["history"]
        ax[0].plot(h["eps_y"], h["d"], label=r["model"])
        p = [q for q in r["probes"] if np.isfinite(q["G_Pa"])]
        ax[1].plot([q["d"] for q in p], [q["G_Pa"] for q in p], "o-", label=r["model"])
        ax[2].plot([q["d"] for q in p], [abs(q["eta_Pa_s"]) for q in p], "o-", label=r["model"])
    ax[0].set(xlabel="eps_y (1)", ylabel="d (fraction of intact beams)", title="damage history")
    ax[1].set(xlabel="d at the checkpoint", ylabel="G (Pa)", title="G from the probes")
    ax[2].set(xlabel="d at the checkpoint", ylabel="|eta| (Pa s)", yscale="log", title="|eta| from the probes")
    for a in ax:
        a.legend()
        a.grid(alpha=0.3)
    fig.suptitle("sea-ice tiny preset: same scene, three bond styles")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=400, help="timed loading steps of the speed scene")
    ap.add_argument("--size", default="demo", help="preset size of the speed scene")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved speed rounds (the fastest kept)")
    ap.add_argument("--out", default=str(HERE / "out" / "compare.md"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        phys = []
        for model in BOND_MODELS:
            phys.append(physics(model, work))
            print(f"physics {model}: d_final {phys[-1]['d_final']:.3f}", flush=True)
        best: dict = {}
        load = []
        for _ in range(args.rounds):
            for ranks in (1, 2):
                for model in BOND_MODELS:
                    load.append(os.getloadavg()[0])
                    r = speed(model, ranks, args.steps, work, args.size)
                    print(f"speed {model} ranks={ranks}: {r['atom_steps_per_s']:.3g} atom-steps/s", flush=True)
                    if (model, ranks) not in best or r["loop_s"] < best[(model, ranks)]["loop_s"]:
                        best[(model, ranks)] = r
        spd = [best[(m, n)] for n in (1, 2) for m in BOND_MODELS]
    plot(phys, out.with_suffix(".png"))
    out.with_suffix(".json").write_text(json.dumps({"physics": phys, "speed": spd}, indent=1) + "\n")

    lines = [
        "## Same compression scene, three bond styles",
        "",
        f"{platform.node()}, {cpu_model()}, {os.cpu_count()} cores, LAMMPS 22Jul2025 (PyPI wheel, MPICH), "
        f"{datetime.date.today().isoformat()}. hidem/beam decks as pyhidem writes them; bpm decks rewritten "
        "by `pyhidem.bpm.bpm_deck` (mapped coefficients, `smooth no`, `overlay/pair yes`, settling "
        "unbreakable). Plot: `bench/out/compare.png` (make bench copies it to bench/compare.png).",
        "",
        f"### Physics: sea-ice `tiny` preset ({phys[0]['n_atoms']} particles, {phys[0]['n_bonds']} beams, "
        f"dt = {phys[0]['dt_s']:.3e} s, 1 rank)",
        "",
        "| bond style | first break at eps_y | d at eps_y 0.002 | 0.005 | 0.01 | 0.02 (end) | peak sigma_y (Pa) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in phys:
        fb = f"{r['eps_first_break']:.2e}" if r["eps_first_break"] is not None else "none"
        lines.append(
            f"| {r['model']} | {fb} | {r['d_at']['0.002']:.3f} | {r['d_at']['0.005']:.3f} | "
            f"{r['d_at']['0.01']:.3f} | {r['d_at']['0.02']:.3f} | {r['peak_sigy_Pa']:.3g} |"
        )
    lines += [
        "",
        "G (Pa) and eta (Pa s) from the probes at each checkpoint (d = the checkpoint's damage; "
        "d_end = the lowest damage the probes reached: a probe that breaks beams measures a moving state)",
        "",
        "| checkpoint | " + " | ".join(f"{r['model']}: d, d_end, G (Pa), eta (Pa s)" for r in phys) + " |",
        "|---|" + "---|" * len(phys),
    ]
    levels = sorted({q["level"] for r in phys for q in r["probes"]}, key=lambda s: -float(s[1:]))
    for lv in levels:
        cells = []
        for r in phys:
            q = next((q for q in r["probes"] if q["level"] == lv), None)
            cells.append(
                "not reached" if q is None else f"{q['d']:.3f}, {q['d_end']:.3f}, {q['G_Pa']:.3g}, {q['eta_Pa_s']:.3g}"
            )
        lines.append(f"| {lv} | " + " | ".join(cells) + " |")
    sp = {(r["model"], r["ranks"]): r for r in spd}
    lines += [
        "",
        f"### Speed: whole scene, sea-ice `{args.size}` preset on {SPEED_FOOTPRINT:g} m x "
        f"{SPEED_FOOTPRINT:g} m ({spd[0]['atoms']} particles), "
        f"{args.steps} loading steps (beams, contacts, loading fixes, buoyancy, integration); fastest of "
        f"{args.rounds} interleaved rounds; 1-minute load average before the runs {min(load):.1f} to "
        f"{max(load):.1f} (this 2-core machine is shared: a load above 1 during a 2-rank run means "
        "another process competed for the cores)",
        "",
        "| bond style | ranks | loop (s) | Bond share of the loop | atom-steps/s | "
        "hidem/beam speed / this style's (same ranks) | 2-rank speed-up |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in spd:
        ref = sp[("hidem", r["ranks"])]["atom_steps_per_s"]
        up = f"{r['atom_steps_per_s'] / sp[(r['model'], 1)]['atom_steps_per_s']:.2f}" if r["ranks"] == 2 else "-"
        lines.append(
            f"| {r['model']} | {r['ranks']} | {r['loop_s']:.2f} | {r['bond_share']:.0%} | "
            f"{r['atom_steps_per_s']:.3g} | {ref / r['atom_steps_per_s']:.2f} | {up} |"
        )
    h1 = sp[("hidem", 1)]["atom_steps_per_s"]
    ratio = min(sp[("hidem", n)]["atom_steps_per_s"] / sp[("bpm/rotational", n)]["atom_steps_per_s"] for n in (1, 2))
    mpi = sp[("hidem", 2)]["atom_steps_per_s"] / h1
    dt = phys[0]["dt_s"]
    n_demo = spd[0]["atoms"]
    sim_per_core_h = dt * h1 / n_demo * 3600.0
    tiny_rate = phys[0]["atom_steps_per_s"]
    lines += [
        "",
        f"- target whole scene >= {TARGET_SPEED:g}x bpm/rotational's atom-steps/s: "
        f"{'met' if ratio >= TARGET_SPEED else 'NOT met'} ({ratio:.2f}x, the lower of 1 and 2 ranks)",
        f"- target 2 ranks >= {TARGET_MPI:g}x 1 rank (hidem/beam): "
        f"{'met' if mpi >= TARGET_MPI else 'NOT met'} ({mpi:.2f}x)",
        f"- simulated seconds per core-hour, this sea-ice scene ({n_demo} particles) with hidem/beam, 1 rank: "
        f"{sim_per_core_h:.3g} s at pyhidem's dt = {dt:.3e} s; {sim_per_core_h * 1e-4 / dt:.3g} s at "
        f"HiDEM's fixed 1e-4 s (same atom-steps/s); `tiny` ({phys[0]['n_atoms']} particles, whole "
        f"protocol): {dt * tiny_rate / phys[0]['n_atoms'] * 3600:.3g} s "
        f"({1e-4 * tiny_rate / phys[0]['n_atoms'] * 3600:.3g} s at 1e-4 s)",
    ]
    write_report(out, "\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
