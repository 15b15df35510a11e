"""Cost of one bond evaluation: hidem/beam next to upstream bpm/rotational and
bpm/spring, same 16 000-atom FCC slab, same run, serial.

The time is LAMMPS's own "Bond" row of the timing breakdown, divided by the
number of bonds and steps. Writes bench/out/bonds.md (a markdown table).
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchutil import write_report  # noqa: E402

from pyhidem.engine import lmp_executable, mpiexec_executable  # noqa: E402

D0 = 1.0
A = D0 * 2**0.5

STYLES = {
    "hidem/beam": (
        "bond_style hidem/beam",
        "bond_coeff 1 1e9 0.0 0.6 2e-4 0.35 damp 1e4 1e4 1e3 1e3 break no",
        "special_bonds lj 1 1 1 coul 1 1 1",
    ),
    "bpm/rotational": (
        "bond_style bpm/rotational",
        "bond_coeff 1 3.6e8 1.8e8 1.8e6 3.6e6 1e20 1e20 1e20 1e20 1e4 1e4 1e3 1e3",
        "special_bonds lj 0 1 1 coul 1 1 1",
    ),
    "bpm/spring": ("bond_style bpm/spring", "bond_coeff 1 3.6e8 1e20 1e4", "special_bonds lj 0 1 1 coul 1 1 1"),
}


def deck(style: str, coeff: str, special: str, nx: int, ny: int, nz: int, steps: int) -> str:
    return f"""
units si
atom_style bpm/sphere
boundary p p f
newton on off
lattice fcc {A!r}
region box block 0 {nx} 0 {ny} -1 {nz + 1}
region ice block 0 {nx} 0 {ny} 0 {nz - 0.01}
create_box 1 box bond/types 1 extra/bond/per/atom 14 extra/special/per/atom 60
create_atoms 1 region ice
set type 1 diameter {D0}
set type 1 density 900
comm_modify vel yes cutoff {1.5 * D0}
special_bonds lj 0 1 1
bond_style zero
bond_coeff *
pair_style zero {1.05 * D0}
pair_coeff * *
create_bonds many all all 1 {0.99 * D0} {1.01 * D0}
{special}
{style}
{coeff}
neighbor {0.3 * D0} bin
velocity all create 1e22 4928 loop geom
fix 1 all nve/bpm/sphere
timestep 1e-4
thermo {steps}
run {steps}
"""


def bond_time(log: str) -> tuple[float, float, int, int]:
    bond = float(re.search(r"^Bond\s*\|\s*\S+\s*\|\s*\S+\s*\|\s*(\S+)", log, re.M).group(1))
    loop = float(re.search(r"Loop time of (\S+) on", log).group(1))
    natoms = int(re.search(r"Created (\d+) atoms", log).group(1))
    nbonds = int(re.search(r"new total = (\d+)", log).group(1))
    return bond, loop, natoms, nbonds


def run(style_name: str, nx: int, ny: int, nz: int, steps: int, np_: int, workdir: Path) -> dict:
    path = workdir / f"in.{style_name.replace('/', '_')}.{np_}"
    path.write_text(deck(*STYLES[style_name], nx, ny, nz, steps))
    cmd = [lmp_executable(), "-in", path.name, "-log", "none", "-nocite"]
    if np_ > 1:
        cmd = [mpiexec_executable(), "-n", str(np_)] + cmd
    env = dict(os.environ, OMP_NUM_THREADS="1")
    out = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, env=env, check=True).stdout
    # the avg column of the Bond row is per rank; with newton_bond off a bond
    # across ranks is computed twice, so count evaluations per rank time
    bond, loop, natoms, nbonds = bond_time(out)
    return {
        "style": style_name,
        "ranks": np_,
        "atoms": natoms,
        "bonds": nbonds,
        "steps": steps,
        "bond_s": bond,
        "loop_s": loop,
        "ns_per_bond": 1e9 * bond * np_ / (nbonds * steps),
        "atom_steps_per_s": natoms * steps / loop,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--cells", type=int, nargs=3, default=(20, 20, 10), help="FCC cells nx ny nz")
    ap.add_argument("--ranks", type=int, nargs="+", default=[1])
    ap.add_argument(
        "--rounds", type=int, default=3, help="interleaved rounds; the fastest Bond time of each style is kept"
    )
    ap.add_argument("--out", default=str(HERE / "out" / "bonds.md"))
    args = ap.parse_args(argv)
    best: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.rounds):
            for np_ in args.ranks:
                for name in STYLES:
                    r = run(name, *args.cells, args.steps, np_, Path(tmp))
                    print(f"{name:16s} ranks={np_}  {r['ns_per_bond']:8.1f} ns/bond", flush=True)
                    if (name, np_) not in best or r["bond_s"] < best[(name, np_)]["bond_s"]:
                        best[(name, np_)] = r
    rows = [best[(name, np_)] for np_ in args.ranks for name in STYLES]
    ref = {r["ranks"]: r["ns_per_bond"] for r in rows if r["style"] == "bpm/rotational"}
    lines = [
        "## Bond evaluation cost (same slab, same run)",
        "",
        f"Machine: {platform.node()} ({platform.processor() or platform.machine()}, {os.cpu_count()} cores), "
        f"LAMMPS 22Jul2025 (PyPI wheel), {datetime.date.today().isoformat()}. "
        f"FCC slab {args.cells[0]}x{args.cells[1]}x{args.cells[2]} cells, {args.steps} steps, "
        f"fastest of {args.rounds} interleaved rounds, "
        "`newton on off`, velocity Verlet (`fix nve/bpm/sphere`), `pair_style zero` (no contact cost). "
        "Time = LAMMPS's `Bond` timer row (s, per rank) x ranks / (bonds x steps).",
        "",
        "| bond style | ranks | atoms | bonds | Bond time (s) | ns per bond evaluation | ratio to bpm/rotational |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['style']} | {r['ranks']} | {r['atoms']} | {r['bonds']} | {r['bond_s']:.3f} | "
            f"{r['ns_per_bond']:.1f} | {r['ns_per_bond'] / ref[r['ranks']]:.3f} |"
        )
    write_report(args.out, "\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
