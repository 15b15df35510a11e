"""The ``pyhidem`` console script.

::

    pyhidem deck <preset> --size <tiny|demo|paper> --out DIR [--set name=value ...] [--replace]
    pyhidem deck rubble --engine <lammps|liggghts> --size <tiny|demo> --out DIR
    pyhidem run DIR [--np N] [--launcher "mpiexec" | "srun"] [--fresh] [--quiet]
    pyhidem probe DIR [--np N] [--jobs J] [--from restart|data] [--lmp CMD] [--launcher L]
                                    # G and eta probes from every checkpoint
    pyhidem datafiles DIR [--level X] [--lmp CMD]  # the checkpoints as data files (any LAMMPS reads them)
    pyhidem analyze DIR             # rheology.csv / rheology.json
    pyhidem slurm DIR --ntasks N    # a SLURM batch script
    pyhidem presets                 # the presets, sizes and every --set parameter
    pyhidem plugin
    pyhidem demo

A bad argument or a folder that cannot be used ends with one line on stderr
(``pyhidem <command>: ...``) and exit status 2; a LAMMPS error with its ERROR
line and status 1; Ctrl-C with one line (for ``run``: where to resume) and
status 130.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path

from . import __version__

#: scene fields set by the command line's own arguments, not by --set
_NOT_SETTABLE = {"preset": "the preset is the first argument (pyhidem deck sea-ice ...)", "size": "the size is --size"}


class _Usage(Exception):
    """A bad command-line value: one line, exit status 2."""


def _err(cmd: str, msg) -> None:
    """``pyhidem CMD: message`` on stderr: one line, but a LAMMPS error keeps its
    ERROR and ``Last input line`` lines."""
    from .launch import LammpsError

    text = str(msg) if isinstance(msg, LammpsError) else " ".join(str(msg).split())
    print(f"pyhidem {cmd}: {text}", file=sys.stderr)


def _warn(cmd: str, msg: str) -> None:
    print(f"pyhidem {cmd}: warning: {msg}", file=sys.stderr)


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _positive(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise _Usage(f"{name} must be an integer >= 1, got {value}")
    return value


def _local_launcher(launcher: str | None) -> bool:
    word = (launcher or "").split()
    return not word or os.path.basename(word[0]) in ("mpiexec", "mpirun", "mpiexec.hydra")


def _check_ranks(cmd: str, ranks: int, what: str, launcher: str | None = "mpiexec") -> None:
    cores = _cores()
    if ranks > cores and _local_launcher(launcher):
        _warn(cmd, f"{what} is more than the {cores} cores here: the ranks share cores and run slower than on fewer")


def _settings(cmd: str, items) -> list[str]:
    """The --set items, with the fields set by other arguments refused."""
    for item in items or []:
        name = item.split("=", 1)[0].strip()
        if name in _NOT_SETTABLE:
            raise _Usage(f"--set {item}: {name} cannot be set with --set ({_NOT_SETTABLE[name]})")
    return list(items or [])


def _show_warnings(cmd: str, caught) -> None:
    """Each caught warning once, as one line (a scene warns each time a copy is made)."""
    seen = set()
    for w in caught:
        text = " ".join(str(w.message).split())
        if text not in seen:
            seen.add(text)
            _warn(cmd, text)
    caught.clear()


def _cmd_deck(args) -> int:
    from .deck import estimate, write_scene
    from .folder import FolderError
    from .scene import ParameterError, preset
    from .timestep import choose_timestep

    if args.preset == "rubble":
        return _cmd_deck_rubble(args)
    if args.engine != "lammps":
        _err(
            "deck",
            f"--engine {args.engine}: only the rubble scene runs on LIGGGHTS "
            f"(the {args.preset} scene needs bond_style hidem/beam, a LAMMPS plugin; "
            "see docs/engines.md)",
        )
        return 2
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            scene = preset(args.preset, args.size).with_settings(_settings("deck", args.set))
        except (ParameterError, _Usage) as exc:
            _show_warnings("deck", caught)
            _err("deck", exc)
            return 2
    _show_warnings("deck", caught)
    est = estimate(scene)
    print(
        f"{scene.preset} / {scene.size}: about {est['particles']:,} particles, {est['bonds']:,} beams, "
        f"{est['steps']:,} steps of {est['dt_s']:.3g} s ({est['simulated_s']:.3g} s simulated)"
    )
    print(f"  time step: {est['dt_reason']}")
    if scene.dt is not None:
        _, bounds, _ = choose_timestep(scene)
        mode = min(bounds, key=bounds.get)
        if scene.dt > bounds[mode]:
            _warn(
                "deck",
                f"dt = {scene.dt:g} s is {scene.dt / bounds[mode]:.2f} x the stability "
                f"bound 2/omega = {bounds[mode]:.3g} s ({mode}): the run will be unstable "
                f"(beams break by themselves); leave dt out for {scene.safety:g} x the bound",
            )
    print(
        f"  estimated cost: {est['core_hours']:.3g} core-hours at {est['atom_steps_per_core_s']:.3g} atom-steps "
        f"per core-second ({est['cost_source']}); memory about {est['memory_GB']:.3g} GB, data file about "
        f"{est['data_file_GB']:.3g} GB"
    )
    if est["particles"] > 5_000_000 and not args.yes:
        print(
            "  this is a cluster run: add --yes to build and write it "
            f"(needs about {est['memory_GB']:.3g} GB of memory here)"
        )
        return 0
    from .folder import RunFolder, summarize

    old = RunFolder(args.out).results() if args.replace and os.path.isdir(args.out) else []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            info = write_scene(scene, args.out, replace=args.replace)
        except (FolderError, ParameterError) as exc:
            _show_warnings("deck", caught)
            _err("deck", exc)
            return 2
        except OSError as exc:
            _show_warnings("deck", caught)
            _err("deck", f"--out {args.out}: {exc.strerror or exc}" + (f" ({exc.filename})" if exc.filename else ""))
            return 2
    _show_warnings("deck", caught)
    if old:
        print(f"--replace: deleted the earlier run's results ({summarize(info.folder, old)})")
    print(
        f"wrote {info.deck} ({info.n_atoms:,} particles, {info.n_bonds:,} beams, "
        f"{info.total_steps:,} steps); run it with: pyhidem run {args.out}  "
        f"or  cd {args.out} && lmp -in {info.deck.name}"
    )
    return 0


def _cmd_deck_rubble(args) -> int:
    from pathlib import Path

    from .rubble import rubble_preset, write_rubble
    from .scene import ParameterError

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        _err("deck", f"--out {out}: is a file, not a folder")
        return 2
    try:
        rubble = rubble_preset(args.size).with_settings(_settings("deck", args.set))
        info = write_rubble(rubble, args.out, engine=args.engine)
    except (ParameterError, ValueError, _Usage) as exc:
        _err("deck", exc)
        return 2
    except OSError as exc:
        _err("deck", f"--out {args.out}: {exc.strerror or exc}" + (f" ({exc.filename})" if exc.filename else ""))
        return 2
    exe = "lmp" if args.engine == "lammps" else "liggghts"
    print(
        f"rubble / {rubble.size} for {args.engine}: {info.n_fragments:,} fragments of "
        f"{rubble.d_min:g} to {rubble.d_max:g} m, time step {info.dt:.3g} s ({info.dt_reason})"
    )
    for tag, deck in info.decks.items():
        print(
            f"  {deck}: strain rate {info.rates[tag]:g} 1/s, {info.steps[tag]:,} steps; "
            f"run it with: cd {args.out} && {exe} -in {deck.name}"
        )
    return 0


def _resume_hint(dir) -> str:
    from .runner import find_restart, read_run_json

    try:
        cfg = read_run_json(dir)
        restart = find_restart(dir, cfg["restart_glob"])
    except (OSError, ValueError):
        restart = None
    where = f" from {os.path.relpath(restart, dir)}" if restart is not None else ""
    return f"resume with: pyhidem run {dir}{where}"


def _cmd_run(args) -> int:
    from .launch import LammpsError
    from .runner import run

    _positive("--np", args.np)
    _check_ranks("run", args.np, f"--np {args.np}", args.launcher)
    say = None if args.quiet else (lambda m: print(f"pyhidem run: {m}", file=sys.stderr))
    try:
        result = run(
            args.dir,
            np=args.np,
            launcher=args.launcher,
            progress=None if args.quiet else True,
            resume=not args.fresh,
            log=say,
        )
    except LammpsError as exc:
        _err("run", exc)
        return 1
    except KeyboardInterrupt:
        print(f"\npyhidem run: interrupted; LAMMPS stopped; {_resume_hint(args.dir)}", file=sys.stderr)
        return 130
    for w in result.warnings:
        _warn("run", w)
    if not args.quiet:
        print(f"done: {result.steps_done} steps in {result.wall_s:.1f} s; log {result.log_path}")
    return 0


def _add_engine_arguments(p) -> None:
    """--lmp and --launcher: which LAMMPS runs, under which MPI launcher."""
    p.add_argument("--lmp", help='the LAMMPS to run (words allowed, e.g. "/opt/lammps/bin/lmp"); default the wheel\'s')
    p.add_argument(
        "--launcher",
        default="mpiexec",
        help='MPI launcher for --np > 1: "mpiexec" (the wheel\'s), a path, '
        '"mpirun.openmpi --allow-run-as-root", "srun ..."',
    )


def _cmd_probe(args) -> int:
    import signal

    from .folder import RunFolder, held_lock
    from .launch import LammpsError
    from .rheology import run_probes

    _positive("--np", args.np)
    _positive("--jobs", args.jobs)
    _check_ranks("probe", args.np * args.jobs, f"--np {args.np} x --jobs {args.jobs}", args.launcher)
    if not os.path.isdir(args.dir):
        raise _Usage(f"{args.dir} is not a folder")
    folder = RunFolder(args.dir)
    if not folder.run_json.is_file():
        raise _Usage(f"{args.dir} has no run.json (not a folder written by pyhidem deck)")

    def stop(signum, frame):
        # the probes run in threads: end their LAMMPS groups so that they return
        lock = held_lock(args.dir)
        if lock is not None:
            lock.stop()  # and no queued probe starts
        raise KeyboardInterrupt

    try:
        with folder.lock("probe", log=lambda m: print(m, file=sys.stderr)):
            old = signal.signal(signal.SIGINT, stop) if _main_thread() else None
            try:
                logs = run_probes(
                    args.dir,
                    np=args.np,
                    levels=args.level or None,
                    jobs=args.jobs,
                    progress=(None if args.quiet else lambda m: print(m, flush=True)),
                    source=args.source,
                    lmp=args.lmp,
                    launcher=args.launcher,
                )
            finally:
                if old is not None:
                    signal.signal(signal.SIGINT, old)
    except LammpsError as exc:
        _err("probe", exc)
        return 1
    except KeyboardInterrupt:
        print(
            f"\npyhidem probe: interrupted; the probes stopped (complete logs are kept; "
            f"run pyhidem probe {args.dir} again for the rest)",
            file=sys.stderr,
        )
        return 130
    except (FileNotFoundError, RuntimeError, ValueError) as exc:
        _err("probe", exc)
        return 1
    if not logs:
        _err(
            "probe",
            f"nothing to do: no checkpoint to probe in {args.dir}"
            + (f" for --level {' '.join(args.level)}" if args.level else ""),
        )
        return 1
    if not args.quiet:
        print(f"{len(logs)} probe logs in {args.dir}/probes")
    return 0


def _cmd_datafiles(args) -> int:
    from .folder import RunFolder
    from .launch import LammpsError
    from .portable import write_data_checkpoints

    _positive("--np", args.np)
    if not os.path.isdir(args.dir):
        raise _Usage(f"{args.dir} is not a folder")
    folder = RunFolder(args.dir)
    if not folder.run_json.is_file():
        raise _Usage(f"{args.dir} has no run.json (not a folder written by pyhidem deck)")
    try:
        with folder.lock("datafiles", log=lambda m: print(m, file=sys.stderr)):
            starts = write_data_checkpoints(
                args.dir,
                levels=args.level or None,
                np=args.np,
                lmp=args.lmp,
                launcher=args.launcher,
                progress=(None if args.quiet else lambda m: print(m, flush=True)),
            )
    except (LammpsError, FileNotFoundError, ValueError) as exc:
        _err("datafiles", exc)
        return 1
    if not args.quiet:
        print(
            f"{len(starts)} data checkpoints in {args.dir}/checkpoints (ckpt.*.data, with ckpt.*.start.lammps); "
            f"probe from them with: pyhidem probe {args.dir} --from data [--lmp CMD]"
        )
    return 0


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _loading_line(folder: Path) -> str:
    """The run's loading line, as `pyhidem demo` prints it (the peak, the
    collapse's energy ratio, the rubble's stress after it), or why not."""
    from .folder import read_scene_json
    from .study import loading_words

    try:
        return loading_words(folder, read_scene_json(folder / "scene.json"))
    except (OSError, KeyError, ValueError) as exc:
        return f"loading: not read from the run's thermo ({type(exc).__name__}: {exc})"


def _cmd_analyze(args) -> int:
    from .rheology import analyze, figures, format_table, transition_summary

    try:
        rows = analyze(args.dir)
    except (FileNotFoundError, ValueError) as exc:
        _err("analyze", exc)
        return 1
    print(format_table(rows))
    print(transition_summary(rows))
    print(_loading_line(Path(args.dir)))
    print(f"wrote {args.dir}/rheology.csv and rheology.json")
    if not args.no_figures:
        for path in figures(args.dir, rows, log=lambda m: print(m)):
            print(f"figure: {path}")
    return 0


def _cmd_study(args) -> int:
    from .study import rewrite_report, run_study

    if args.report:
        if not args.results:
            _err("study", "--report rewrites a kept study's report: give its folder with --results")
            return 2
        try:
            print(f"wrote {rewrite_report(args.results)} from {args.results}/summary.json (nothing run)")
        except FileNotFoundError as exc:
            _err("study", exc)
            return 2
        return 0
    out = args.out or f"runs/{args.name}"
    try:
        run_study(
            args.name,
            out,
            np_=args.np,
            jobs=args.jobs,
            yes=args.yes,
            members=args.member,
            cost_only=args.cost,
            results=args.results,
            reanalyze=args.reanalyze,
        )
    except PermissionError as exc:
        _err("study", exc)
        return 2
    if not args.cost:
        print(f"wrote {out}/summary.json and {out}/reproduction.md")
    return 0


def _cmd_export(args) -> int:
    from .export import export, write_fields

    if not args.to and not args.fields:
        raise _Usage("say what to write: --to json|nextsim|nextsimdg|table and/or --fields netcdf")
    for to in args.to or []:
        print(f"wrote {export(args.dir, to)}")
    if args.fields:
        print(f"wrote {write_fields(args.dir)}")
    return 0


def _cmd_slurm(args) -> int:
    from .slurm import write_slurm

    path = write_slurm(args.dir, args.ntasks, time=args.time, partition=args.partition, account=args.account)
    print(f"wrote {path}; submit it from {args.dir} with: sbatch {path.name}")
    return 0


def _value(v) -> str:
    if isinstance(v, tuple):
        return ",".join(f"{x:g}" for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def presets_text() -> str:
    """What ``pyhidem presets`` prints: every preset and size (footprint,
    thickness, d0, loading), then every parameter ``--set`` takes, with its
    type, its default and the presets that change it."""
    import dataclasses

    from .scene import PRESETS, Scene, preset

    lines = ["presets (pyhidem deck PRESET --size SIZE):"]
    for name, sizes in PRESETS.items():
        for size in sizes:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # (a listing, not a scene to run)
                s = preset(name, size)
            thick = (
                f"{s.thickness:g} m thick"
                if s.thickness_max is None
                else f"{s.thickness:g} to {s.thickness_max:g} m thick"
            )
            lines.append(
                f"  {name:9s} {size:5s}  {s.lx:g} x {s.ly:g} m, {thick}, d0 = {s.d0:g} m, "
                f"strain rate {s.strain_rate:g} 1/s to {s.strain_max:g}"
            )
    lines.append("  rubble    tiny, demo  beam-free ice fragments (pyhidem deck rubble --engine lammps|liggghts)")
    lines += [
        "",
        "parameters (pyhidem deck ... --set name=value; SI units; see pyhidem.scene.Scene):",
        f"  {'name':24s} {'type':14s} {'default':16s} set by the presets",
    ]
    for f in dataclasses.fields(Scene):
        if f.name in _NOT_SETTABLE:
            continue
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        by = []
        for name, sizes in PRESETS.items():
            for size, vals in sizes.items():
                if f.name in vals:
                    by.append(f"{name}/{size} {_value(vals[f.name])}")
        typ = str(f.type).replace("typing.", "")
        lines.append(f"  {f.name:24s} {typ:14s} {_value(default):16s} {'; '.join(by)}".rstrip())
    return "\n".join(lines)


def _cmd_presets(args) -> int:
    print(presets_text())
    return 0


def _add_study_parser(sub) -> None:
    """``pyhidem study NAME``: a named series of scenes (pyhidem.study)."""
    s = sub.add_parser("study", help="run a named series of scenes end to end and report it against the paper")
    s.add_argument(
        "name", help="sea-ice-rate, sea-ice-size, sea-ice-size-demo-rate, ice-shelf-rate, tiny (pyhidem.study.STUDIES)"
    )
    s.add_argument("--out", help="folder of the study (default runs/NAME); a member per subfolder")
    s.add_argument("--np", type=int, default=2, help="MPI ranks of a run, and cores the cost is counted on")
    s.add_argument("--jobs", type=int, default=2, help="probes run at the same time (one rank each)")
    s.add_argument("--member", action="append", help="only this member, e.g. L050 (repeatable)")
    s.add_argument("--yes", action="store_true", help="run even when it takes more than an hour")
    s.add_argument("--cost", action="store_true", help="print the cost and stop")
    s.add_argument(
        "--reanalyze",
        action="store_true",
        help="analyse the members already probed again (after an update of pyhidem's analysis; nothing is rerun)",
    )
    s.add_argument(
        "--results",
        help="also copy the summary and result files here (e.g. docs/reproduction/NAME) "
        "and write the report beside it (NAME.md)",
    )
    s.add_argument(
        "--report",
        action="store_true",
        help="run nothing: rewrite the report of the study kept in --results from its summary.json, "
        "each member's caveats taken afresh from its scene.json",
    )
    s.set_defaults(func=_cmd_study)


def _add_export_parser(sub) -> None:
    """``pyhidem export DIR``: parameters for continuum models, netCDF fields (pyhidem.export)."""
    x = sub.add_parser("export", help="the rheology as continuum models take it: DIR/export/")
    x.add_argument("dir")
    x.add_argument(
        "--to",
        action="append",
        choices=["json", "nextsim", "nextsimdg", "table"],
        help="parameters file to write (repeatable)",
    )
    x.add_argument("--fields", choices=["netcdf"], help="damage, strain and broken-beam maps of every dump")
    x.set_defaults(func=_cmd_export)


def _add_probe_parsers(sub) -> None:
    """``pyhidem probe`` and ``pyhidem datafiles`` (the checkpoints it can start from)."""
    p = sub.add_parser("probe", help="run the G and eta probes from every checkpoint of a run")
    p.add_argument("dir")
    p.add_argument("--np", type=int, default=1, help="MPI ranks per probe")
    p.add_argument("--jobs", type=int, default=1, help="probes run at the same time (default 1)")
    p.add_argument("--level", action="append", help="only this checkpoint, e.g. d0.9 (repeatable)")
    p.add_argument(
        "--from",
        dest="source",
        choices=("restart", "data"),
        default="restart",
        help="start from the restart checkpoints (default) or from their data files (pyhidem datafiles)",
    )
    _add_engine_arguments(p)
    p.add_argument("--quiet", action="store_true", help="print nothing but warnings and errors")
    p.set_defaults(func=_cmd_probe)

    f = sub.add_parser(
        "datafiles",
        help="write the checkpoints of a run as LAMMPS data files with the beam state, "
        "which any LAMMPS version reads (pyhidem probe --from data)",
    )
    f.add_argument("dir")
    f.add_argument("--np", type=int, default=1, help="MPI ranks")
    f.add_argument("--level", action="append", help="only this checkpoint, e.g. d0.9 (repeatable)")
    _add_engine_arguments(f)
    f.add_argument("--quiet", action="store_true", help="print nothing but warnings and errors")
    f.set_defaults(func=_cmd_datafiles)


def build_parser() -> argparse.ArgumentParser:
    """The ``pyhidem`` command line: one subcommand per step (deck, run,
    probe, analyze) and the helpers around them."""
    ap = argparse.ArgumentParser(
        prog="pyhidem", description="First-principles ice fracture in stock LAMMPS (SI units)."
    )
    ap.add_argument("--version", action="version", version=f"pyhidem {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="command")

    d = sub.add_parser("deck", help="build a scene and write its data file and decks")
    d.add_argument("preset", help="sea-ice, ice-shelf, or rubble (beam-free fragments, LAMMPS or LIGGGHTS)")
    d.add_argument("--size", default="tiny", choices=["tiny", "demo", "paper"])
    d.add_argument("--out", required=True, help="folder to write (DIR/in.lammps, or DIR/in.liggghts, is the main deck)")
    d.add_argument(
        "--engine",
        default="lammps",
        choices=["lammps", "liggghts"],
        help="engine the decks are written for (liggghts: the rubble scene only)",
    )
    d.add_argument(
        "--set",
        action="append",
        metavar="name=value",
        help="override a scene parameter (repeatable), e.g. --set strain_rate=0.005; pyhidem presets lists them",
    )
    d.add_argument(
        "--replace",
        action="store_true",
        help="delete the results of an earlier run in --out (restarts, checkpoints, "
        "probes, logs, rheology.*) instead of refusing",
    )
    d.add_argument("--yes", action="store_true", help="build even a cluster-size scene here")
    d.set_defaults(func=_cmd_deck)

    r = sub.add_parser("run", help="run DIR/in.lammps with lmp (resuming from its last restart)")
    r.add_argument("dir")
    r.add_argument("--np", type=int, default=1, help="MPI ranks")
    r.add_argument("--launcher", default="mpiexec", help='"mpiexec" (default) or "srun ..."')
    r.add_argument(
        "--fresh",
        action="store_true",
        help="start over even if restart files exist (deletes the earlier run's results)",
    )
    r.add_argument("--quiet", action="store_true", help="print nothing but warnings and errors")
    r.set_defaults(func=_cmd_run)

    _add_probe_parsers(sub)

    a = sub.add_parser("analyze", help="G(d), eta(d), tau(d) from the probes: rheology.csv/json")
    a.add_argument("dir")
    a.add_argument("--no-figures", action="store_true", help="only the table")
    a.set_defaults(func=_cmd_analyze)

    _add_study_parser(sub)

    _add_export_parser(sub)

    b = sub.add_parser("slurm", help="write a SLURM batch script (DIR/job.slurm) for a run")
    b.add_argument("dir")
    b.add_argument("--ntasks", type=int, required=True)
    b.add_argument("--time", default="24:00:00")
    b.add_argument("--partition")
    b.add_argument("--account")
    b.set_defaults(func=_cmd_slurm)

    sub.add_parser("presets", help="list the presets, sizes and the parameters --set takes").set_defaults(
        func=_cmd_presets
    )
    sub.add_parser("plugin", help="print the folder of the LAMMPS plugin (for LAMMPS_PLUGIN_PATH)")
    sub.add_parser("demo", help="run the demo scene and print what it measured", add_help=False)
    return ap


def main(argv=None) -> int:
    ap = build_parser()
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
    try:
        return args.func(args)
    except _Usage as exc:
        _err(args.command, exc)
        return 2
    except KeyboardInterrupt:
        print(f"\npyhidem {args.command}: interrupted", file=sys.stderr)
        return 130
    except (ValueError, FileNotFoundError, PermissionError, NotADirectoryError) as exc:
        # a bad argument or folder (the library's own checks): one line, no
        # traceback (PYHIDEM_TRACEBACK=1 shows it)
        if os.environ.get("PYHIDEM_TRACEBACK"):
            raise
        _err(args.command, exc)
        return 2


if __name__ == "__main__":
    sys.exit(main())
