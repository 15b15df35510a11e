"""How many intact beams does compression alone hold together? From each
checkpoint of a compression run (a run folder of ``pyhidem run`` or of
``bench_fracture_dt.py``), the state of every intact beam (``compute
bond/local`` of the plugin's extra values: strain, |dtheta|, criterion ratio),
and the share of them whose rotation term alone, alpha |dtheta|, already
exceeds the threshold eps_c L0: under the signed criterion they hold only
because they are compressed, and break as soon as their compression is
released (by an unloading, or a crack's stress drop passing by). That share is
the fuel of an avalanche: each break unloads its neighbours.

    python bench/bench_held_beams.py runs/tension/sea-ice-demo-tensionsigned-seed1 [more folders]

Prints one row per checkpoint (eps_y, d, the shares) as a markdown table;
``--out`` writes it to a file as well. Reads the scene from each folder's
scene.json; runs LAMMPS once per checkpoint (``run 0``, seconds each).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from pyhidem.folder import read_scene_json  # noqa: E402
from pyhidem.launch import run_deck  # noqa: E402
from pyhidem.scene import Scene  # noqa: E402

DUMP = "held_beams.dump"


def beam_states(folder: Path, ckpt: str) -> np.ndarray:
    """Per intact beam of checkpoint ``ckpt`` (relative to ``folder``): bond
    type, strain (dL/L0), |dtheta| (rad), criterion ratio; one row each."""
    head = (folder / "probe_G.lammps").read_text().split("# --- loading")[0]
    deck = (
        head + "compute hbs all bond/local b1 b2 b3\n"
        "compute hbt all property/local btype\n"
        f"dump hbd all local 1 {DUMP} c_hbt c_hbs[1] c_hbs[2] c_hbs[3]\n"
        "run 0\n"
    )
    run_deck(deck, folder, name="held_beams.lammps", variables={"ckpt": ckpt, "tag": "held"}, log="held_beams.log")
    return np.loadtxt(folder / DUMP, skiprows=9, ndmin=2)


def held_shares(scene: Scene, states: np.ndarray) -> dict:
    """The shares of intact beams compressed, and held by compression alone
    (rotation term >= 1 and >= 0.5 of the threshold)."""
    btype, strain, _dtheta, ratio = states.T
    eps_c = np.asarray(scene.strength_levels())[btype.astype(int) - 1]
    tension = strain if scene.tension == "signed" else np.maximum(strain, 0.0)
    rot = ratio - tension / eps_c  # alpha |dtheta| / (eps_c L0)
    return dict(
        beams=len(states),
        compressed=float(np.mean(strain < 0)),
        held=float(np.mean(rot >= 1.0)),
        held_half=float(np.mean(rot >= 0.5)),
        rot_p90=float(np.quantile(rot, 0.9)),
    )


def checkpoints(folder: Path) -> list[tuple[float, str]]:
    """The strain-level checkpoints of a run folder, (eps_y, path), in order."""
    found = []
    for p in (folder / "checkpoints").glob("ckpt.e*.restart"):
        m = re.match(r"ckpt\.e([0-9.eE+-]+)\.restart$", p.name)
        if m:
            found.append((float(m.group(1)), f"checkpoints/{p.name}"))
    return sorted(found)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    lines = [
        "| run | eps_y | intact beams | compressed | held by compression (rotation term >= 1) "
        "| rotation term >= 0.5 | rotation term, 90th percentile |",
        "|---|---|---|---|---|---|---|",
    ]
    for folder in args.folders:
        scene = read_scene_json(folder / "scene.json")
        for eps, ckpt in checkpoints(folder):
            s = held_shares(scene, beam_states(folder, ckpt))
            lines.append(
                f"| {folder.name} | {eps:g} | {s['beams']:,} | {s['compressed']:.3f} | {s['held']:.3f} "
                f"| {s['held_half']:.3f} | {s['rot_p90']:.2f} |"
            )
            print(lines[-1], flush=True)
    if args.out:
        args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
