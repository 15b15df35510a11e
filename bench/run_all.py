"""``make bench``: run every benchmark and collect their tables in bench/RESULTS.md.

Each benchmark writes its own markdown table under bench/out/ (ignored by git);
this script runs them one after the other (so that they do not compete for the
two cores) and concatenates the tables, with the machine and the date, then the
hand-written findings of bench/FINDINGS.md and the studies' cost table.
"""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

from benchutil import cpu_model  # noqa: E402  (bench/ is on sys.path)

HERE = Path(__file__).resolve().parent
BENCHES = [
    ("bench_bonds.py", ["--ranks", "1", "2"], "bonds.md"),
    ("bench_buoyancy.py", [], "buoyancy.md"),
    ("bench_lattice.py", [], "lattice.md"),
    ("bench_timestep.py", [], "timestep.md"),
    (
        "bench_fracture_dt.py",
        ["--size", "tiny", "--seeds", "1", "2", "--values", "0.7", "0.35", "--strain-max", "0.0012"],
        "fracture_dt.md",
    ),
    ("bench_compare.py", [], "compare.md"),
    ("bench_pareto.py", [], "pareto.md"),
    ("bench_features.py", [], "features.md"),
    ("bench_longrun.py", [], "longrun.md"),
    ("bench_scaling.py", [], "scaling.md"),
    ("bench_layout.py", [], "layout.md"),
    ("bench_memory.py", ["--sizes", "100", "300", "770"], "memory.md"),
]


#: where the findings start in RESULTS.md (everything after it is rewritten by --refresh)
FINDINGS_MARK = "<!-- from here on: bench/FINDINGS.md and the studies' table; edit them there -->"


def findings_section() -> list[str]:
    """bench/FINDINGS.md, the hand-written findings from the benchmarks' runs, less its
    own title and preamble (up to its first section), so that they survive a rerun."""
    text = (HERE / "FINDINGS.md").read_text()
    start = text.find("\n## ")
    return [FINDINGS_MARK, "", text[start + 1 :].rstrip(), ""] if start >= 0 else []


def refresh() -> int:
    """``run_all.py --refresh``: rewrite what follows :data:`FINDINGS_MARK` in RESULTS.md
    (FINDINGS.md, then the studies' table from docs/reproduction/) without rerunning any
    benchmark."""
    path = HERE / "RESULTS.md"
    text = path.read_text()
    i = text.find(FINDINGS_MARK)
    if i < 0:
        print(f"{path}: no findings mark ({FINDINGS_MARK}); rerun make bench", file=sys.stderr)
        return 1
    path.write_text(text[:i] + "\n".join(findings_section() + study_section()) + "\n")
    print(f"refreshed the findings and the studies' table of {path}")
    return 0


def main() -> int:
    out = HERE / "out"
    out.mkdir(exist_ok=True)
    parts = [
        "# pyhidem benchmarks",
        "",
        f"Written by `make bench` on {datetime.datetime.now().isoformat(timespec='minutes')}, "
        f"{cpu_model()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        "LAMMPS 22Jul2025 (PyPI wheel, MPICH). Ratios are measured side by side in one run; "
        "absolute times are for this machine only.",
        "",
    ]
    failed = []
    t_all = time.perf_counter()
    load0 = os.getloadavg()[0]
    for script, args, table in BENCHES:
        t0 = time.perf_counter()
        t0_wall = time.time()
        print(f"== {script} {' '.join(args)}", flush=True)
        proc = subprocess.run([sys.executable, str(HERE / script)] + args, cwd=HERE.parent)
        dt = time.perf_counter() - t0
        if not (out / table).exists() or (out / table).stat().st_mtime < t0_wall:
            failed.append(script)
            parts += [f"## {script}", "", f"FAILED (exit {proc.returncode}, no table).", ""]
            continue
        note = "" if proc.returncode == 0 else f"; exit {proc.returncode}: a requirement in its table is not met"
        if proc.returncode:
            failed.append(script)
        parts += [(out / table).read_text().rstrip(), "", f"_({script}: {dt:.0f} s{note})_", ""]
    total = time.perf_counter() - t_all
    load1 = os.getloadavg()[0]
    busy = (
        " (above the core count: other jobs shared the machine, and the 2-rank timings suffer most)"
        if max(load0, load1) > (os.cpu_count() or 1)
        else " (no more than the core count)"
    )
    parts.insert(
        4,
        f"Total: {total / 60:.1f} min for all benchmarks; 1-minute load average {load0:.1f} at the "
        f"start, {load1:.1f} at the end{busy}"
        f"{' (failed: ' + ', '.join(failed) + ')' if failed else ''}.",
    )
    parts.insert(5, "")
    parts += findings_section()
    parts += study_section()
    (HERE / "RESULTS.md").write_text("\n".join(parts) + "\n")
    import shutil

    for png in ("compare.png", "pareto.png"):  # the plots, next to RESULTS.md (bench/out is not kept)
        if (out / png).exists():
            shutil.copy(out / png, HERE / png)
    print(f"wrote {HERE / 'RESULTS.md'}")
    return 1 if failed else 0


def study_section() -> list[str]:
    """The cost and wall time of the studies whose results are kept under
    docs/reproduction/ (``pyhidem study NAME --results ...``), from their summaries."""
    import json

    from pyhidem.study import timing_caveat

    rows, shared = [], []
    for path in sorted((HERE.parent / "docs" / "reproduction").glob("*/summary.json")):
        s = json.loads(path.read_text())
        for m in s["members"]:
            if m.get("status") == "not run":
                continue
            run, probe = m.get("run_wall_s") or 0.0, m.get("probe_wall_s") or 0.0
            rate = m.get("throughput_atom_steps_per_core_s")  # None: a resumed run's last start only
            name = m["member"]
            if timing_caveat(m):
                shared.append(f"{s['study']} {name}: {timing_caveat(m)}.")
                name += " (shared)"
            rows.append(
                f"| {s['study']} | {name} | {m['particles']:,} | {m['simulated_s']:.4g} | {run:.0f} "
                f"({m['run_np']} ranks) | {probe:.0f} | {(run * m['run_np'] + 2 * probe) / 3600:.2f} | "
                f"{'-' if rate is None else f'{rate:.3g}'} |"
            )
    if not rows:
        return []
    return [
        "## Studies: cost and wall time (pyhidem study, docs/reproduction/)",
        "",
        "From each study's summary.json; core-hours = run wall x ranks + probe wall x 2 (two probes at a time, "
        "one rank each); the throughput is the run's own (atom-steps over wall x ranks).",
        "",
        "| study | member | particles | simulated (s) | run wall (s) | probes wall (s) | core-hours | "
        "atom-steps per core-second |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        *[f"- {line}" for line in shared],
        *([""] if shared else []),
    ]


if __name__ == "__main__":
    sys.exit(refresh() if sys.argv[1:] == ["--refresh"] else main())
