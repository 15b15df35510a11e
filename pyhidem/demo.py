"""``make demo``: the pipeline on a small default scene, with what it measured.

1. the beam's validation scenes with stock ``lmp`` (cantilever, pull test),
   next to their analytic answers;
2. the sea-ice compression protocol (preset ``sea-ice``, size ``demo`` by
   default, porosity 0.1): deck, run, G and eta probes from every checkpoint,
   analysis;
3. the table of G(d), eta(d), tau(d) and the figures (SI units).
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

from .dumps import read_break_log
from .folder import RunFolder
from .launch import run_deck
from .progress import LINE_INTERVAL_S
from .rheology import format_table, transition_summary
from .validation import Cantilever, PullTest


def validation(out: Path) -> bool:
    rows = []
    c = Cantilever(n_beams=10)
    screen = run_deck(c.deck(), out / "cantilever")
    got = float(re.search(r"TIP_DEFLECTION_M (\S+)", screen).group(1))
    rows.append((f"cantilever tip deflection, 10 beams, F = {c.load:.4g} N", "m", c.expected(), got))
    p = PullTest()
    run_deck(p.deck(), out / "pull")
    brk = read_break_log(out / "pull" / p.log)
    strain = float(brk[0]["strain"]) if len(brk) else float("nan")
    rows.append(
        (f"pull test: strain at break (eps_c = {p.eps_c:g}, {p.strain_per_step:.1e} per step)", "-", p.eps_c, strain)
    )
    w = max(len(r[0]) for r in rows)
    print(f"{'validation':{w}s}  {'unit':4s}  {'analytic':>12s}  {'measured':>12s}  {'rel. error':>10s}")
    for name, unit, ref, val in rows:
        print(f"{name:{w}s}  {unit:4s}  {ref:12.6g}  {val:12.6g}  {abs(val / ref - 1):10.2e}")
    return abs(rows[0][3] / rows[0][2] - 1) < 5e-3 and p.eps_c < strain <= p.eps_c + p.strain_per_step * (1 + 1e-9)


def _flush_print(line: str) -> None:
    """A progress line on stderr, where the run's own progress goes."""
    print(line, file=sys.stderr, flush=True)


def pipeline(out: Path, size: str, np: int, settings: list[str]) -> int:
    from .deck import write_scene
    from .rheology import analyze, run_probes
    from .runner import run
    from .scene import preset

    scene = preset("sea-ice", size, dump_every=4000 if size == "demo" else 500)
    scene = scene.with_settings(settings)
    t0 = time.perf_counter()
    info = write_scene(scene, out, replace=True)  # a demo run replaces the last one
    print(
        f"\nscene sea-ice/{size}: {info.n_atoms:,} particles, {info.n_bonds:,} beams "
        f"(+{info.n_bonds_left_out:,} broken from the start), {info.total_steps:,} steps of "
        f"{info.dt:.3g} s; folder {out}"
    )
    res = run(out, np=np, progress=True)
    t_run = time.perf_counter() - t0
    # small scenes: one rank per probe, np at once; a line at most every 30 s
    logs = run_probes(out, np=1, jobs=np, progress=_flush_print, report_every=LINE_INTERVAL_S)
    t_probe = time.perf_counter() - t0 - t_run
    rows = analyze(out)
    n_kinds = len(RunFolder(out).require_run()["probes"])
    print(f"run {t_run:.0f} s, {len(logs) // n_kinds} checkpoints probed in {t_probe:.0f} s ({np} probes at a time)\n")
    print(format_table(rows))
    print(transition_summary(rows))
    from .study import loading_words

    print(loading_words(out, scene))
    from .rheology import figures

    figs = figures(out, rows, log=print)
    print(f"\ntable: {out / 'rheology.csv'} (and rheology.json)")
    for f in figs:
        print(f"figure: {f}")
    verdict = measured_enough(rows)
    print(verdict)
    return 0 if res.returncode == 0 and not verdict.startswith("NOTHING") else 1


def measured_enough(rows) -> str:
    """What the demo measured, in one line; starts with NOTHING (and the demo
    fails) when no G and no eta was resolved at any level."""
    from .probes import RESOLVED
    from .rheology import transition

    n_G = sum(r.G.status == RESOLVED for r in rows)
    n_eta = sum(r.eta.status == RESOLVED for r in rows)
    if n_G == 0 and n_eta == 0:
        return (
            f"NOTHING MEASURED: none of the {len(rows)} probed levels has a resolved G or eta "
            "(see the reasons in rheology.json)"
        )
    tr = transition(rows)
    text = f"measured: resolved G at {n_G} and resolved eta at {n_eta} of {len(rows)} levels"
    if tr.get("found"):
        G_part = (
            "G not resolved on both sides"
            if tr["G_orders"] is None
            else f"G on both sides: {tr['G_orders']:+.2f} orders"
        )
        text += f"; eta drop {'>= ' if tr['orders_is_lower_bound'] else ''}{tr['orders']:.2f} orders ({G_part})"

    else:
        text += f"; no transition measured ({tr['reason']})"
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="pyhidem demo", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", default=None, help="folder for the runs (default: demo-out/)")
    ap.add_argument("--size", default="demo", choices=["tiny", "demo"])
    ap.add_argument("--np", type=int, default=2, help="MPI ranks for the compression run")
    ap.add_argument("--set", action="append", default=[], metavar="name=value")
    ap.add_argument("--validation-only", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out) if args.out else Path("demo-out")
    out.mkdir(parents=True, exist_ok=True)
    print("pyhidem demo (units si)\n")
    ok = validation(out / "validation")
    if args.validation_only:
        return 0 if ok else 1
    rc = pipeline(out / f"sea-ice-{args.size}", args.size, args.np, args.set)
    print("\ndemo", "OK" if ok and rc == 0 else "FAILED")
    return 0 if ok and rc == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
