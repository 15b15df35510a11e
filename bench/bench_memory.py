"""Where the memory per particle goes: the compression scene's deck set up
(``run 0``) with parts of it taken away, LAMMPS's own count of each.

The sea-ice compression scene (the demo scene at the study's rate) widened to
L x L, on 1 rank. Variants of its settling deck, each set up once: the deck as
written (``special_bonds lj 0 1 1 coul 0 1 1``: bonded pairs out of the contact
list); ``coul 1 1 1`` (bonded pairs in it, flagged: the other working
setting); the neighbour bins at LAMMPS's default (half the cutoff, as the
decks had them before); no pair style (no contact list or
history); no pair style and ``bond_style zero`` (no beam references either).
Their differences give the contact list with its history, the beams'
references, and the rest (LAMMPS's per-atom arrays, the bond list, the bins).
Writes bench/out/memory.md.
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

LMP = REPO / ".venv" / "bin" / "lmp"
_MEM = re.compile(r"Per MPI rank memory allocation \(min/avg/max\) = [\d.]+ \| ([\d.]+)")

#: name -> (what it is, the deck's lines rewritten: pattern -> replacement)
VARIANTS = {
    "deck": ("the deck as written", {}),
    "coul1": ("special_bonds lj 0 1 1 coul 1 1 1", {r"^special_bonds .*$": "special_bonds   lj 0 1 1 coul 1 1 1"}),
    "bins": ("neighbour bins at LAMMPS's default size", {r"^neigh_modify\s+binsize .*$": ""}),
    "nopair": ("no pair style", {r"^pair_style .*$": "pair_style      none", r"^pair_coeff .*$": ""}),
    "nobeam": (
        "no pair style, bond_style zero",
        {
            r"^pair_style .*$": "pair_style      none",
            r"^pair_coeff .*$": "",
            r"^bond_style .*$": "bond_style      zero",
            r"^bond_coeff .*$": "bond_coeff      *",
        },
    ),
}


def settle_deck(L: float, folder: Path) -> tuple[str, int]:
    """The deck up to its settling run, set up only (``run 0``), and the particle count."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = preset("sea-ice", "demo", lx=L, ly=L, strain_rate=STUDY_RATE, strain_max=1e-5, dump_every=None)
    info = write_scene(sc, folder)
    deck = (folder / "in.lammps").read_text()
    deck = re.sub(r"^run\s+\d+\s*$", "run 0\nquit", deck, count=1, flags=re.M)
    return deck, info.n_atoms


def megabytes(folder: Path, deck: str, edits: dict) -> float:
    """LAMMPS's "Per MPI rank memory allocation" (Mbytes of 2^20) of the edited deck."""
    for pattern, repl in edits.items():
        deck, n = re.subn(pattern, repl, deck, flags=re.M)
        if n == 0:
            raise RuntimeError(f"bench_memory: no line of the deck matches {pattern!r}")
    (folder / "in.mem").write_text(deck)
    subprocess.run(
        [str(LMP), "-in", "in.mem", "-log", "log.mem"],
        cwd=folder,
        check=True,
        capture_output=True,
        env={k: v for k, v in dict(os.environ, OMP_NUM_THREADS="1").items() if k != "HIDEM_PLUGIN_DIR"},
    )
    return float(_MEM.search((folder / "log.mem").read_text()).group(1))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=float, nargs="+", default=[100.0, 300.0], help="L (m) of the scenes")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory(prefix="pyhidem-memory-") as tmp:
        for L in args.sizes:
            folder = Path(tmp) / f"L{L:g}"
            deck, n = settle_deck(L, folder)
            mb = {name: megabytes(folder, deck, edits) for name, (_, edits) in VARIANTS.items()}
            b = {k: v * 1048576 / n for k, v in mb.items()}
            rows.append((L, n, b))
            print(L, n, {k: round(v) for k, v in b.items()}, flush=True)
    lines = [
        "## Memory per particle: where it goes",
        "",
        f"{cpu_model()}, 1 rank; LAMMPS's count after setting up the settling run of the sea-ice scene at L x L "
        "(bytes per particle). The decks' special_bonds lj 0 1 1 coul 0 1 1 (bonded pairs out of the contact "
        "list). Contacts = the deck less no pair style; references = no pair style less "
        "bond_style zero; the rest = LAMMPS's per-atom arrays, the bond list and the bins.",
        "",
        "| L (m) | particles | deck | contacts | beam references | the rest | with coul 1 1 1 "
        "| with LAMMPS's default bins |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for L, n, b in rows:
        lines.append(
            f"| {L:g} | {n:,} | {b['deck']:.0f} | {b['deck'] - b['nopair']:.0f} | {b['nopair'] - b['nobeam']:.0f} "
            f"| {b['nobeam']:.0f} | {b['coul1']:.0f} | {b['bins']:.0f} |"
        )
    write_report(HERE / "out" / "memory.md", "\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
