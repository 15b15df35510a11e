"""The cost model: whole-scene throughput and memory per particle against size.

The compression scene of the sea-ice preset (the demo scene at the study's
rate) widened to L x L, on 1 and 2 ranks, its deck cut to a short settling run
(``--settle`` steps) and the first ``--steps`` steps of its loading (fracture
on, the boundary and the confinement acting): the throughput is those steps
times the particles over LAMMPS's loop time of the loading run times the
ranks (core-seconds: the set-up, the data file's read and the settling are
outside it; an MPI rank that waits busy-waits, so its core counts). Memory:
LAMMPS's "Per MPI rank memory allocation" (avg x ranks) of the loading run
over the particles. Writes bench/out/scaling.md and pyhidem/cost_model.json
(what pyhidem's estimates use).
"""

from __future__ import annotations

import argparse
import datetime
import json
import re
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


_LOOP_RE = re.compile(r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def timed_deck(deck: str, settle: int, steps: int) -> str:
    """The deck with its settling run cut to ``settle`` steps and its loading
    (the checkpoint loop) replaced by one run of ``steps`` steps."""
    deck, n = re.subn(r"^run\s+\d+\s*$", f"run             {settle}", deck, count=1, flags=re.M)
    i = deck.find("label           nextlevel")
    if n != 1 or i < 0:
        raise RuntimeError("bench_scaling: the deck has no settling run or no checkpoint loop to replace")
    return deck[:i] + f"run             {steps}\n"


def _loop_run(folder: Path, ranks: int) -> tuple[float, int, int, float]:
    """(loop time s, ranks, steps, MB per rank) of the folder's last run."""
    cmd = launch_command(ranks, "mpiexec") + ["-in", "in.bench", "-log", "log.bench"]
    subprocess.run(cmd, cwd=folder, check=True, capture_output=True)
    log = (folder / "log.bench").read_text()
    t, procs, steps, _ = _LOOP_RE.findall(log)[-1]
    mem = float(_MEM_RE.findall(log)[-1])
    return float(t), int(procs), int(steps), mem


def measure(L: float, ranks: list[int], tmp: Path, settle: int = 20, steps: int = 300, rounds: int = 1) -> list[dict]:
    """One row per rank count for the L x L scene: its ranks run in turn, ``rounds``
    times (1, 2, 1, 2, ... on one data file), each row from its fastest round; every
    round's loop core-seconds kept (``rounds_core_s``), so that a speedup can be read
    pairwise, round by round, on this shared machine."""
    info = write_scene(_scene(L, 1e-6), tmp / f"L{L:g}")
    deck = (info.folder / "in.lammps").read_text()
    (info.folder / "in.bench").write_text(timed_deck(deck, settle, steps))
    runs = {r: [] for r in ranks}
    for _ in range(rounds):
        for r in ranks:
            runs[r].append(_loop_run(info.folder, r))
            print(f"L = {L:g} m, {r} rank(s): loop {runs[r][-1][0]:.2f} s", flush=True)
    (info.folder / "ice.data").unlink()  # the data files of 1e6 particles are 200 MB each
    n = info.n_atoms
    rows = []
    for r in ranks:
        t, procs, n_steps, mb = min(runs[r])
        rows.append(
            {
                "L_m": L,
                "particles": n,
                "ranks": r,
                "steps": n_steps,
                "loop_core_s": t * procs,
                "atom_steps_per_core_s": n * n_steps / (t * procs),
                "bytes_per_particle": mb * r * 1048576 / n,  # LAMMPS prints Mbytes of 2^20
                "rounds_core_s": [run[0] * run[1] for run in runs[r]],
            }
        )
    return rows


def speedups(rows: list[dict]) -> list[str]:
    """Per size, the speedup of each rank count over 1 rank in each round (loop time
    of 1 rank over that of n ranks, the runs of one round being neighbours in time)."""
    out = []
    for L in sorted({r["L_m"] for r in rows}):
        one = [r for r in rows if r["L_m"] == L and r["ranks"] == 1 and r.get("rounds_core_s")]
        for r in rows:
            if not one or r["L_m"] != L or r["ranks"] == 1 or not r.get("rounds_core_s"):
                continue
            pairs = zip(one[0]["rounds_core_s"], r["rounds_core_s"])
            ratios = ", ".join(f"{a / (b / r['ranks']):.2f}x" for a, b in pairs)
            out.append(
                f"L = {L:g} m ({r['particles']:,} particles), {r['ranks']} ranks against 1, round by round: {ratios}"
            )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=float, nargs="+", default=[100.0, 300.0], help="L (m) of the scenes")
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=300, help="steps of the loading run that is timed")
    ap.add_argument("--settle", type=int, default=20, help="steps of the settling run before it (not timed)")
    ap.add_argument("--rounds", type=int, default=1, help="runs of each rank count, interleaved (the fastest is kept)")
    ap.add_argument(
        "--merge", action="store_true", help="add the rows to pyhidem/cost_model.json's (same sizes replaced)"
    )
    ap.add_argument("--no-model", action="store_true", help="do not write pyhidem/cost_model.json")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for L in args.sizes:
            rows += measure(L, args.ranks, Path(tmp), args.settle, args.steps, args.rounds)
    when = datetime.date.today().isoformat()
    if args.merge and COST_MODEL.is_file():
        new = {(r["particles"], r["ranks"]) for r in rows}
        old = [r for r in json.loads(COST_MODEL.read_text())["rows"] if (r["particles"], r["ranks"]) not in new]
        rows = sorted(old + rows, key=lambda r: (r["particles"], r["ranks"]))
    lines = [
        "## Cost model: throughput and memory against size",
        "",
        f"{when}, {cpu_model()}. The sea-ice compression scene (d0 = 2 m, 10 m thick, the study's rate) at L x L; "
        f"throughput = the first {args.steps} steps of the loading (fracture on) times the particles over LAMMPS's "
        "loop time times the ranks (set-up, data file and settling outside it); "
        f"the rank counts of a size run in turn, {args.rounds} round(s), the fastest kept.",
        "",
        "| L (m) | particles | ranks | atom-steps per core-second | memory per particle (bytes) |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['L_m']:g} | {r['particles']:,} | {r['ranks']} | {r['atom_steps_per_core_s']:.3g} | "
        f"{r['bytes_per_particle']:.0f} |"
        for r in rows
    ]
    lines += ["", *(f"- {line}" for line in speedups(rows))]
    write_report(HERE / "out" / "scaling.md", "\n".join(lines))
    if not args.no_model:
        COST_MODEL.write_text(json.dumps({"measured": f"{when}, {cpu_model()}", "rows": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
