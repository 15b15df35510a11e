"""What each optional part of a deck costs, and a minimal deck for a
pre-fracture G probe against an all-features deck.

Scene: the sea-ice ``tiny`` preset loaded to eps_y = 1e-4 (no beam breaks),
then the G probe of :mod:`pyhidem.rheology` from its final restart (as
bench_pareto.py). Variants: every optional part on (contacts, beam damping,
gravity + buoyancy, break log, energy tally, per-atom dumps every 50 steps),
each part off in turn, and the minimal deck (all off). Cost: LAMMPS's loop
time of the run and the G probe (s; best of ``--rounds`` interleaved rounds),
per atom-step and in total (beam damping also sets the time step, so the
steps differ). G must agree with the all-features deck to 1 %.

Writes bench/out/features.md and bench/out/features.json.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchutil import cpu_model, write_report  # noqa: E402

from pyhidem.deck import write_scene  # noqa: E402
from pyhidem.launch import run_deck  # noqa: E402
from pyhidem.probes import measure_G  # noqa: E402
from pyhidem.scene import preset  # noqa: E402

_LOOP = re.compile(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms")
PRE = dict(strain_max=5e-4)
FULL = dict(contacts=True, beam_damping=0.1, floating=True, break_log=True, energy_tally=True, dump_every=50)
OFF = {
    "contacts": dict(contacts=False),
    "beam damping": dict(beam_damping=0.0),
    "gravity + buoyancy": dict(floating=False),
    "break log": dict(break_log=False),
    "energy tally": dict(energy_tally=False),
    "dumps": dict(dump_every=None),
}
# what a pre-fracture G probe needs: the beams and their damping (without it the
# holds do not settle in 5 transits: G comes out several % off, see the table)
MINIMAL = dict(contacts=False, beam_damping=0.1, floating=False, break_log=False, energy_tally=False, dump_every=None)
BARE = {**MINIMAL, "beam_damping": 0.0}


def loops(text: str) -> tuple[float, float]:
    """(loop seconds, atom-steps) summed over the runs of a LAMMPS output."""
    t = a = 0.0
    for m in _LOOP.finditer(text):
        t += float(m.group(1))
        a += float(m.group(3)) * float(m.group(4))
    return t, a


def no_confinement(text: str, scene=None, info=None) -> str:
    """Bench-only rewrite: the two confining `fix addforce ... region` lines
    left out, to show what they cost."""
    return "\n".join(ln for ln in text.splitlines() if ln.split()[:2] not in (["fix", "confl"], ["fix", "confr"]))


def measure(label: str, settings: dict, work: Path, rewrite=None) -> dict:
    scene = preset("sea-ice", "tiny", **{**PRE, **settings})
    folder = work / re.sub(r"[^A-Za-z0-9]+", "_", label)
    if folder.exists():
        shutil.rmtree(folder)
    info = write_scene(scene, folder)
    if rewrite is not None:
        for name in ("in.lammps", "probe_G.lammps"):
            (folder / name).write_text(rewrite((folder / name).read_text(), scene, info))
    t, a = loops(run_deck(None, folder, np=1))
    shutil.copy(folder / "checkpoints" / "final.restart", folder / "checkpoints" / "ckpt.d1.restart")
    out = run_deck(
        None,
        folder,
        name="probe_G.lammps",
        log="probes/G.d1.log",
        variables={"ckpt": "checkpoints/ckpt.d1.restart", "tag": "d1"},
    )
    tp, ap = loops(out)
    spec = json.loads((folder / "run.json").read_text())["probes"]["G"]
    Gm = measure_G(folder / "probes" / "G.d1.log", spec)
    G, G_err = Gm.value, Gm.uncertainty
    deck = (folder / "in.lammps").read_text()
    return {
        "label": label,
        "settings": settings,
        "dt_s": info.dt,
        "loop_s": t + tp,
        "atom_steps": a + ap,
        "us_per_atom_step": 1e6 * (t + tp) / (a + ap),
        "G_Pa": G,
        "G_err_Pa": G_err,
        "deck_has": {
            "pair_style": _has(deck, "pair_style"),
            "buoyancy": _has(deck, "fix", "buoyancy"),
            "gravity": _has(deck, "fix", "gravity"),
            "log": "breaks.txt" in deck,
            "energy": _has(deck, "fix", "ave/time"),
            "dump": _has(deck, "dump"),
        },
    }


def _has(deck: str, command: str, word: str = "") -> bool:
    """Whether a command line (not a comment) ``command ... word ...`` is in the deck."""
    return any(
        ln.split()[:1] == [command] and word in ln.split() or (not word and ln.split()[:1] == [command])
        for ln in deck.splitlines()
        if ln.strip() and not ln.lstrip().startswith("#")
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", default=str(HERE / "out" / "features.md"))
    args = ap.parse_args(argv)
    variants = (
        [("all features", FULL)]
        + [(f"without {k}", {**FULL, **v}) for k, v in OFF.items()]
        + [("minimal", MINIMAL), ("minimal without beam damping", BARE)]
    )
    extra = {"minimal, confinement fixes removed (bench-only rewrite)": (MINIMAL, no_confinement)}
    best: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.rounds):
            for label, settings in variants + [(k, v[0]) for k, v in extra.items()]:
                r = measure(label, settings, Path(tmp), rewrite=extra[label][1] if label in extra else None)
                if label not in best or r["loop_s"] < best[label]["loop_s"]:
                    best[label] = r
    rows = [best[label] for label, _ in variants] + [best[k] for k in extra]
    full, minimal = rows[0], best["minimal"]
    Path(args.out).with_suffix(".json").write_text(json.dumps(rows, indent=1) + "\n")
    lines = [
        "## Skip what a scene does not need (pre-fracture G probe)",
        "",
        f"{platform.node()}, {cpu_model()}, {os.cpu_count()} cores, LAMMPS 22Jul2025 (PyPI wheel), "
        f"{datetime.date.today().isoformat()}, 1 rank. Sea-ice `tiny` preset loaded to eps_y = 1e-4, then "
        "the G probe from its final restart; time = LAMMPS loop time of both (best of "
        f"{args.rounds} interleaved rounds). Scene switches: `contacts`, `beam_damping` (0 leaves `damp` "
        "out and allows a longer step), `floating`, `break_log`, `energy_tally`, `dump_every`.",
        "",
        "| deck | dt (s) | atom-steps | loop (s) | us per atom-step | cost of the part left out "
        "(us per atom-step) | G (Pa) | G / all features |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        part = (
            f"{full['us_per_atom_step'] - r['us_per_atom_step']:+.3f}"
            if r["label"].startswith("without")
            else f"{minimal['us_per_atom_step'] - r['us_per_atom_step']:+.3f} (against minimal)"
            if "removed" in r["label"]
            else "-"
        )
        lines.append(
            f"| {r['label']} | {r['dt_s']:.3e} | {r['atom_steps']:.3g} | {r['loop_s']:.3f} | "
            f"{r['us_per_atom_step']:.3f} | {part} | {r['G_Pa']:.6g} | {r['G_Pa'] / full['G_Pa']:.4f} |"
        )
    dG = abs(minimal["G_Pa"] / full["G_Pa"] - 1)
    lines += [
        "",
        f"- minimal deck against all features: {full['loop_s'] / minimal['loop_s']:.2f}x faster to the "
        f"answer ({full['us_per_atom_step'] / minimal['us_per_atom_step']:.2f}x per atom-step, "
        f"{full['atom_steps'] / minimal['atom_steps']:.2f}x fewer atom-steps from the longer step); "
        f"G differs by {dG:.2%} ({'within' if dG <= 0.01 else 'NOT within'} 1 %)",
        "- the minimal deck has no `pair_style`, no `fix buoyancy`/`gravity`, no break log, "
        "no energy tally, no dumps: "
        + ("yes" if not any(minimal["deck_has"].values()) else f"NO ({minimal['deck_has']})"),
        "- what stays in every deck: the loading fixes (`fix aveforce` on the plates; the confining "
        "pressure as `fix addforce ... region` on ice past the footprint, left out when P = 0; "
        "decks/loading.lammps) and the integrator; the last row shows what the confinement costs per "
        "atom-step",
    ]
    write_report(args.out, "\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
