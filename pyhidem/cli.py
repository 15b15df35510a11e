"""The ``pyhidem`` console script.

::

    pyhidem deck <preset> --size <tiny|demo|paper> --out DIR [--set name=value ...]
    pyhidem deck rubble --engine <lammps|liggghts> --size <tiny|demo> --out DIR
    pyhidem run DIR [--np N] [--launcher "mpiexec" | "srun"]
    pyhidem probe DIR [--np N] [--jobs J]  # G and eta probes from every checkpoint
    pyhidem analyze DIR             # rheology.csv / rheology.json
    pyhidem slurm DIR --ntasks N    # a SLURM batch script
    pyhidem presets
    pyhidem plugin
    pyhidem demo
"""
from __future__ import annotations

import argparse
import sys

from . import __version__


def _cmd_deck(args) -> int:
    from .deck import estimate, write_scene
    from .scene import ParameterError, preset

    if args.preset == "rubble":
        return _cmd_deck_rubble(args)
    if args.engine != "lammps":
        print(f"pyhidem deck: --engine {args.engine}: only the rubble scene runs on LIGGGHTS "
              f"(the {args.preset} scene needs bond_style hidem/beam, a LAMMPS plugin; see docs/engines.md)",
              file=sys.stderr)
        return 2
    try:
        scene = preset(args.preset, args.size).with_settings(args.set or [])
    except ParameterError as exc:
        print(f"pyhidem deck: {exc}", file=sys.stderr)
        return 2
    est = estimate(scene)
    print(f"{scene.preset} / {scene.size}: about {est['particles']:,} particles, {est['bonds']:,} beams, "
          f"{est['steps']:,} steps of {est['dt_s']:.3g} s ({est['simulated_s']:.3g} s simulated)")
    print(f"  time step: {est['dt_reason']}")
    print(f"  estimated cost: {est['core_hours']:.3g} core-hours at 1e6 atom-steps per core-second; "
          f"data file about {est['data_file_GB']:.3g} GB")
    if est["particles"] > 5_000_000 and not args.yes:
        print("  this is a cluster run: add --yes to build and write it "
              f"(needs about {est['memory_GB']:.3g} GB of memory here)")
        return 0
    info = write_scene(scene, args.out)
    print(f"wrote {info.deck} ({info.n_atoms:,} particles, {info.n_bonds:,} beams, "
          f"{info.total_steps:,} steps); run it with: pyhidem run {args.out}  "
          f"or  cd {args.out} && lmp -in {info.deck.name}")
    return 0


def _cmd_deck_rubble(args) -> int:
    from .rubble import rubble_preset, write_rubble
    from .scene import ParameterError

    try:
        rubble = rubble_preset(args.size).with_settings(args.set or [])
        info = write_rubble(rubble, args.out, engine=args.engine)
    except (ParameterError, ValueError) as exc:
        print(f"pyhidem deck: {exc}", file=sys.stderr)
        return 2
    exe = "lmp" if args.engine == "lammps" else "liggghts"
    print(f"rubble / {rubble.size} for {args.engine}: {info.n_fragments:,} fragments of "
          f"{rubble.d_min:g} to {rubble.d_max:g} m, time step {info.dt:.3g} s ({info.dt_reason})")
    for tag, deck in info.decks.items():
        print(f"  {deck}: strain rate {info.rates[tag]:g} 1/s, {info.steps[tag]:,} steps; "
              f"run it with: cd {args.out} && {exe} -in {deck.name}")
    return 0


def _cmd_run(args) -> int:
    from .run import LammpsError
    from .runner import run
    try:
        result = run(args.dir, np=args.np, launcher=args.launcher, progress=not args.quiet,
                     resume=not args.fresh)
    except LammpsError as exc:
        print(f"pyhidem run: {exc}", file=sys.stderr)
        return 1
    print(f"done: {result.steps_done} steps in {result.wall_s:.1f} s; log {result.log_path}")
    return 0


def _cmd_probe(args) -> int:
    from .rheology import run_probes
    from .run import LammpsError
    try:
        logs = run_probes(args.dir, np=args.np, levels=args.level or None, jobs=args.jobs,
                          progress=(None if args.quiet else lambda m: print(m, flush=True)))
    except LammpsError as exc:
        print(f"pyhidem probe: {exc}", file=sys.stderr)
        return 1
    print(f"{len(logs)} probe logs in {args.dir}/probes")
    return 0


def _cmd_analyze(args) -> int:
    from .rheology import analyze, figures, format_table, transition_summary
    try:
        rows = analyze(args.dir)
    except (FileNotFoundError, ValueError) as exc:
        print(f"pyhidem analyze: {exc}", file=sys.stderr)
        return 1
    print(format_table(rows))
    print(transition_summary(rows))
    print(f"wrote {args.dir}/rheology.csv and rheology.json")
    if not args.no_figures:
        for path in figures(args.dir, rows, log=lambda m: print(m)):
            print(f"figure: {path}")
    return 0


def _cmd_slurm(args) -> int:
    from .runner import write_slurm
    path = write_slurm(args.dir, args.ntasks, time=args.time, partition=args.partition,
                       account=args.account)
    print(f"wrote {path}; submit it from {args.dir} with: sbatch {path.name}")
    return 0


def _cmd_presets(args) -> int:
    from .scene import PRESETS, preset
    for name, sizes in PRESETS.items():
        for size in sizes:
            s = preset(name, size)
            print(f"{name:9s} {size:5s}  {s.lx:g} x {s.ly:g} m, {s.thickness:g} m thick, d0 = {s.d0:g} m, "
                  f"strain rate {s.strain_rate:g} 1/s to {s.strain_max:g}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="pyhidem",
                                 description="First-principles ice fracture in stock LAMMPS (SI units).")
    ap.add_argument("--version", action="version", version=f"pyhidem {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="command")

    d = sub.add_parser("deck", help="build a scene and write its data file and decks")
    d.add_argument("preset", help="sea-ice, ice-shelf, or rubble (beam-free fragments, LAMMPS or LIGGGHTS)")
    d.add_argument("--size", default="tiny", choices=["tiny", "demo", "paper"])
    d.add_argument("--out", required=True,
                   help="folder to write (DIR/in.lammps, or DIR/in.liggghts, is the main deck)")
    d.add_argument("--engine", default="lammps", choices=["lammps", "liggghts"],
                   help="engine the decks are written for (liggghts: the rubble scene only)")
    d.add_argument("--set", action="append", metavar="name=value",
                   help="override a scene parameter (repeatable), e.g. --set strain_rate=0.005")
    d.add_argument("--yes", action="store_true", help="build even a cluster-size scene here")
    d.set_defaults(func=_cmd_deck)

    r = sub.add_parser("run", help="run DIR/in.lammps with lmp (resuming from its last restart)")
    r.add_argument("dir")
    r.add_argument("--np", type=int, default=1, help="MPI ranks")
    r.add_argument("--launcher", default="mpiexec", help='"mpiexec" (default) or "srun ..."')
    r.add_argument("--fresh", action="store_true", help="start over even if restart files exist")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_run)

    p = sub.add_parser("probe", help="run the G and eta probes from every checkpoint of a run")
    p.add_argument("dir")
    p.add_argument("--np", type=int, default=1, help="MPI ranks per probe")
    p.add_argument("--jobs", type=int, default=1, help="probes run at the same time (default 1)")
    p.add_argument("--level", action="append", help="only this checkpoint, e.g. d0.9 (repeatable)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_probe)

    a = sub.add_parser("analyze", help="G(d), eta(d), tau(d) from the probes: rheology.csv/json")
    a.add_argument("dir")
    a.add_argument("--no-figures", action="store_true", help="only the table")
    a.set_defaults(func=_cmd_analyze)

    b = sub.add_parser("slurm", help="write a SLURM batch script (DIR/job.slurm) for a run")
    b.add_argument("dir")
    b.add_argument("--ntasks", type=int, required=True)
    b.add_argument("--time", default="24:00:00")
    b.add_argument("--partition")
    b.add_argument("--account")
    b.set_defaults(func=_cmd_slurm)

    sub.add_parser("presets", help="list the presets and sizes").set_defaults(func=_cmd_presets)
    sub.add_parser("plugin", help="print the folder of the LAMMPS plugin (for LAMMPS_PLUGIN_PATH)")
    sub.add_parser("demo", help="run the demo scene and print what it measured", add_help=False)

    args, rest = ap.parse_known_args(argv)
    if args.command == "plugin":
        from .engine import plugin_dir
        print(plugin_dir())
        return 0
    if args.command == "demo":
        from .demo import main as demo_main
        return demo_main(rest)
    if rest:
        ap.error(f"unrecognised arguments: {' '.join(rest)}")
    if args.command is None:
        ap.print_help()
        return 0
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
