"""The cost model: whole-scene throughput and memory per particle against size.

The compression scene of the sea-ice preset (the demo scene at the study's
rate) widened to L x L, on 1 and 2 ranks: two runs of the same deck that differ
only in their loading length; their difference in CPU time (all ranks, so
another job on the machine does not skew it) over the difference in atom-steps
is the throughput, free of the set-up. Memory: LAMMPS's "Per MPI rank memory
allocation" (avg x ranks) over the particles. Writes bench/out/scaling.md and
pyhidem/cost_model.json (what pyhidem's estimates use).
"""

from __future__ import annotations

import argparse
import datetime
import json
import re
import resource
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchutil import cpu_model, write_report  # noqa: E402

from pyhidem.costmodel import COST_MODEL  # noqa: E402
from pyhidem.deck import write_scene  # noqa: E402
from pyhidem.launch import launch_command  # noqa: E402
from pyhidem.scene import preset  # noqa: E402
from pyhidem.study import STUDY_RATE  # noqa: E402

_MEM_RE = re.compile(r"Per MPI rank memory allocation \(min/avg/max\) = [\d.]+ \| ([\d.]+) \| [\d.]+ Mbytes")


def _scene(L: float, strain: float):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return preset(
            "sea-ice",
            "demo",
            lx=L,
            ly=L,
            strain_rate=STUDY_RATE,
            strain_max=strain,
            dump_every=None,
            checkpoint_strain_every=None,
        )


def _cpu_run(folder: Path, ranks: int) -> tuple[float, float]:
    """(CPU seconds of all ranks, MB per rank) of running the folder's deck."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    cmd = launch_command(ranks, "mpiexec") + ["-in", "in.lammps", "-log", "log.lammps"]
    subprocess.run(cmd, cwd=folder, check=True, capture_output=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    mem = max(float(m) for m in _MEM_RE.findall((folder / "log.lammps").read_text()))
    return cpu, mem


def measure(L: float, ranks: int, tmp: Path, strains: tuple[float, float] = (1e-5, 3e-5)) -> dict:
    short, long = strains
    info = {}
    for strain in strains:
        info[strain] = write_scene(_scene(L, strain), tmp / f"L{L:g}_{ranks}_{strain:g}")
    cpu = {s: _cpu_run(i.folder, ranks) for s, i in info.items()}
    for i in info.values():  # the data files of 1e6 particles are 200 MB each
        (i.folder / "ice.data").unlink()
    n = info[short].n_atoms
    steps = info[long].total_steps - info[short].total_steps
    d_cpu = cpu[long][0] - cpu[short][0]
    return {
        "L_m": L,
        "particles": n,
        "ranks": ranks,
        "steps": steps,
        "cpu_s": d_cpu,
        "atom_steps_per_core_s": n * steps / d_cpu,
        "bytes_per_particle": cpu[long][1] * ranks * 1048576 / n,  # LAMMPS prints Mbytes of 2^20
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=float, nargs="+", default=[100.0, 300.0], help="L (m) of the scenes")
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument(
        "--strains",
        type=float,
        nargs=2,
        default=[1e-5, 3e-5],
        help="the two loading lengths (strain) whose difference is timed",
    )
    ap.add_argument(
        "--merge", action="store_true", help="add the rows to pyhidem/cost_model.json's (same sizes replaced)"
    )
    ap.add_argument("--no-model", action="store_true", help="do not write pyhidem/cost_model.json")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for L in args.sizes:
            for r in args.ranks:
                rows.append(measure(L, r, Path(tmp), tuple(args.strains)))
                print(rows[-1], flush=True)
    when = datetime.date.today().isoformat()
    if args.merge and COST_MODEL.is_file():
        new = {(r["particles"], r["ranks"]) for r in rows}
        old = [r for r in json.loads(COST_MODEL.read_text())["rows"] if (r["particles"], r["ranks"]) not in new]
        rows = sorted(old + rows, key=lambda r: (r["particles"], r["ranks"]))
    lines = [
        "## Cost model: throughput and memory against size",
        "",
        f"{when}, {cpu_model()}. The sea-ice compression scene (d0 = 2 m, 10 m thick, the study's rate) at L x L; "
        "throughput = extra atom-steps of a longer loading over the extra CPU time of all ranks (set-up cancels).",
        "",
        "| L (m) | particles | ranks | atom-steps per core-second | memory per particle (bytes) |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['L_m']:g} | {r['particles']:,} | {r['ranks']} | {r['atom_steps_per_core_s']:.3g} | "
        f"{r['bytes_per_particle']:.0f} |"
        for r in rows
    ]
    write_report(HERE / "out" / "scaling.md", "\n".join(lines))
    if not args.no_model:
        COST_MODEL.write_text(json.dumps({"measured": f"{when}, {cpu_model()}", "rows": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
