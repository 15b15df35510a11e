"""Before/after at the sizes that matter: this plugin against the plugin of an
earlier git revision, side by side in one run.

The first 426 steps of the settling run (fracture off) of the sea-ice
compression scene (the demo scene at the study's rate) widened to L x L, on 1
rank, once with the revision's plugin and its decks' special_bonds
(``--before-weights``; 9f3c19c: lj 1 1 1, every bonded pair in the contact
list) and once with this plugin and the decks' own settings, the two
interleaved ``--rounds`` times (the fastest round of each is reported: this
2-core machine is shared). Per size: atom-steps per second of the loop, ns
per beam of LAMMPS's Bond time, Pair time, memory per particle (LAMMPS's "Per
MPI rank memory allocation" over the particles). Writes bench/out/layout.md.

The default revision, 9f3c19c, is the last before issue #17's changes (a
bond-list-ordered copy of the references, two axes per beam end, a rotation
matrix per particle, contacts of intact beams in the pair list).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(REPO))
from benchutil import cpu_model, write_report  # noqa: E402

from pyhidem.deck import write_scene  # noqa: E402
from pyhidem.scene import preset  # noqa: E402
from pyhidem.study import STUDY_RATE  # noqa: E402

BEFORE = "9f3c19c"
LMP = REPO / ".venv" / "bin" / "lmp"


def build_plugin(rev: str, where: Path) -> Path:
    """The plugin of git revision ``rev``, built for this CPU against the wheel."""
    tree = where / f"tree-{rev}"
    if not tree.exists():
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "-f", "--detach", str(tree), rev], check=True)
    build = tree / "build"
    py = REPO / ".venv" / "bin" / "python"
    subprocess.run(
        [
            "cmake",
            "-S",
            str(tree / "lammps-plugin"),
            "-B",
            str(build),
            f"-DPython3_EXECUTABLE={py}",
            "-DHIDEM_NATIVE=ON",
        ],
        check=True,
        capture_output=True,
    )
    subprocess.run(["cmake", "--build", str(build), "-j2"], check=True, capture_output=True)
    return build


#: steps of the settling run timed (the decks' settling has grown since the first tables: it
#: lasts 30 crossings of the x width now, 6,377 steps at L = 100 m)
STEPS = 426


def scene_deck(L: float, folder: Path) -> str:
    """The first STEPS steps of the L x L scene's settling run (its deck up to that run, then quit)."""
    if not (folder / "in.lammps").exists():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sc = preset("sea-ice", "demo", lx=L, ly=L, strain_rate=STUDY_RATE, strain_max=1e-5, dump_every=None)
        write_scene(sc, folder)
    deck = (folder / "in.lammps").read_text()
    return re.sub(r"^run\s+\d+\s*$", f"run {STEPS}\nquit", deck, count=1, flags=re.M)


def deck_weights(deck: str) -> str:
    """The special_bonds weights a deck sets."""
    return re.search(r"^special_bonds\s+(.*?)\s*$", deck, re.M).group(1)


def run_once(folder: Path, deck: str, plugin_dir: Path | None) -> dict:
    (folder / "in.bench").write_text(deck)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.pop("HIDEM_PLUGIN_DIR", None)
    if plugin_dir is not None:
        env["HIDEM_PLUGIN_DIR"] = str(plugin_dir)
    subprocess.run(
        [str(LMP), "-in", "in.bench", "-log", "log.bench"], cwd=folder, env=env, check=True, capture_output=True
    )
    s = (folder / "log.bench").read_text()
    part = {m.group(1): float(m.group(2)) for m in re.finditer(r"^(Pair|Bond)\s+\|\s+([\d.e+-]+)", s, re.M)}
    loop, steps = re.search(r"^Loop time of ([\d.e+-]+) on \d+ procs for (\d+) steps", s, re.M).groups()
    mem = float(re.search(r"Per MPI rank memory allocation \(min/avg/max\) = [\d.]+ \| ([\d.]+)", s).group(1))
    atoms = int(re.search(r"^\s+(\d+) atoms$", s, re.M).group(1))
    beams = int(re.search(r"^\s+(\d+) bonds$", s, re.M).group(1))
    loop, steps = float(loop), int(steps)
    return {
        "atoms": atoms,
        "beams": beams,
        "loop": loop,
        "rate": atoms * steps / loop,
        "ns_beam": part["Bond"] / (steps * beams) * 1e9,
        "pair": part["Pair"],
        "bytes": mem * 1048576 / atoms,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=float, nargs="+", default=[100.0, 300.0], help="L (m) of the scenes")
    ap.add_argument("--before", default=BEFORE, help="git revision to compare with")
    ap.add_argument(
        "--before-weights",
        default="lj 1 1 1 coul 1 1 1",
        help="special_bonds weights of the revision's decks (9f3c19c: lj 1 1 1 coul 1 1 1)",
    )
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="pyhidem-layout-"))
    old = build_plugin(args.before, work)
    rows = []
    for L in args.sizes:
        folder = work / f"L{int(L)}"
        deck = scene_deck(L, folder)
        before_deck = re.sub(r"^special_bonds .*$", f"special_bonds   {args.before_weights}", deck, flags=re.M)
        best = {}
        for _ in range(args.rounds):
            for name, d, plugin in (("before", before_deck, old), ("after", deck, None)):
                r = run_once(folder, d, plugin)
                print(f"L={L:g} m {name}: {r}", flush=True)
                if name not in best or r["loop"] < best[name]["loop"]:
                    best[name] = r
        rows.append((L, best["before"], best["after"]))
    lines = [
        f"{cpu_model()}, 1 rank. First {STEPS} steps of the settling run (fracture off) of the sea-ice scene "
        "at L x L; "
        f"before = plugin of {args.before} with special_bonds {args.before_weights}, after = this tree with "
        f"the decks' {deck_weights(deck)}; fastest of {args.rounds} interleaved rounds.",
        "",
        "| L (m) | particles | beams | atom-steps/s before | after | ratio | ns per beam before | after "
        "| Pair (s) before | after | bytes per particle before | after |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for L, b, a in rows:
        lines.append(
            f"| {L:g} | {a['atoms']:,} | {a['beams']:,} | {b['rate']:.3g} | {a['rate']:.3g} | "
            f"{a['rate'] / b['rate']:.2f} | {b['ns_beam']:.1f} | {a['ns_beam']:.1f} | {b['pair']:.2f} | "
            f"{a['pair']:.2f} | {b['bytes']:.0f} | {a['bytes']:.0f} |"
        )
    text = "\n".join(["## Before/after #17: memory layout and contacts", "", *lines])
    write_report(HERE / "out" / "layout.md", text)
    subprocess.run(
        ["git", "-C", str(REPO), "worktree", "remove", "--force", str(work / f"tree-{args.before}")], check=False
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
