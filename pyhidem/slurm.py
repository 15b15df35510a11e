"""A SLURM batch script for a run folder: ``pyhidem slurm DIR``.

``job.slurm`` does on a cluster what :func:`pyhidem.runner.run` does here: a
fresh start from ``in.lammps``, or, when the folder holds restart files, a
resume through the resume deck after the same checks and cut-backs, so that
resubmitting a job that ran out of time continues it.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path
from typing import Iterable

from .runner import DECK, LOG, RUN_JSON, _check_dir, _glob_static_dir, read_run_json

__all__ = ["write_slurm"]


def _slurm_cut_back(break_log: str | None) -> list[str]:
    """Bash lines of job.slurm's resume branch that do what :func:`pyhidem.runner.run` does
    before a resume: refuse a restart of another scene (``restart/SCENE``
    against run.json's ``scene_hash``) and cut the outputs the restart has not
    seen back to its step (break-log and energy-tally rows, later dumps and
    checkpoints; :func:`pyhidem.folder.cut_back`)."""
    lines = [
        "    # the restart must belong to this folder's scene",
        "    if [ -f restart/SCENE ] && [ -f run.json ]; then",
        "        want=$(grep -o '\"scene_hash\": *\"[0-9a-f]*\"' run.json | grep -o '[0-9a-f]\\{16\\}' || true)",
        "        have=$(cat restart/SCENE)",
        '        if [ -n "$want" ] && [ "$want" != "$have" ]; then',
        '            echo "job.slurm: $restart was written by another scene ($have; run.json: $want)" >&2',
        "            exit 1",
        "        fi",
        "    fi",
        "    # cut what the restart has not seen back to its step",
    ]
    if break_log:
        q = shlex.quote(break_log)
        lines += [
            f"    if [ -f {q} ]; then",
            f"        awk -v s=\"$restart_step\" '/^#/ || $1 <= s' {q} > {q}.tmp && mv {q}.tmp {q}",
            "    fi",
        ]
    lines += [
        "    # (an energy tally set aside by a resume that was killed: joined first)",
        "    if [ -f .energy.txt.before ] && [ -f energy.txt ]; then",
        "        last=$(awk '!/^#/ {s = $1} END {print s + 0}' .energy.txt.before)",
        "        awk -v s=\"$last\" '!/^#/ && $1 > s' energy.txt >> .energy.txt.before",
        "        mv .energy.txt.before energy.txt",
        "    fi",
        "    if [ -f energy.txt ]; then",
        "        awk -v s=\"$restart_step\" '/^#/ || $1 <= s' energy.txt > .energy.txt.before && rm energy.txt",
        "    fi",
        "    if [ -d dumps ]; then",
        "        for f in dumps/*; do",
        '            m=$(basename "$f" | grep -o "[0-9][0-9]*" | tail -n 1 || true)',
        '            if [ -n "$m" ] && [ "$((10#$m))" -gt "$restart_step" ]; then rm -f "$f"; fi',
        "        done",
        "    fi",
        "    if [ -d checkpoints ]; then",
        '        find checkpoints -name "*.restart" -newer "$restart" -delete',
        "    fi",
    ]
    return lines


_TIME_RE = re.compile(r"^(\d+-\d{1,2}(:\d{2}){0,2}|\d+(:\d{2}){0,2})$")
_SAFE_GLOB_RE = re.compile(r"^[A-Za-z0-9_./*?\[\]-]+$")


def _sbatch_value(name: str, value) -> str:
    s = str(value)
    if not s or any(c in s for c in "\n\r") or s != s.strip():
        raise ValueError(f"{name} must be a one-line value without surrounding spaces, got {value!r}")
    return s


def write_slurm(
    dir,
    ntasks: int,
    time: str = "24:00:00",
    partition: str | None = None,
    account: str | None = None,
    job_name: str | None = None,
    modules: Iterable[str] = (),
    lmp: str = "lmp",
    extra_sbatch: Iterable[str] = (),
) -> Path:
    """Write a SLURM batch script ``DIR/job.slurm`` that runs the folder.

    The script runs ``srun lmp -in in.lammps -log log.lammps``; when the
    folder holds restart files (run.json's ``restart_glob``) and the resume
    deck, it runs ``srun lmp -in in.resume.lammps -var restart_file <newest>``
    instead (the newest by the last number in the file name), keeping the
    previous log as ``log.lammps.K``, so resubmitting a job that ran out of
    time continues it. Before a resume it does what :func:`pyhidem.runner.run` does: it
    refuses a restart of another scene (``restart/SCENE`` against run.json's
    ``scene_hash``) and cuts the break log, energy tally, dumps and
    checkpoints back to the restart's step (with awk; checkpoints by their
    time, newer than the restart file).  Submit it from the run folder: ``cd DIR && sbatch
    job.slurm``.  Nothing is printed.

    Parameters
    ----------
    dir : str or os.PathLike
        Run folder holding ``in.lammps``.
    ntasks : int
        MPI ranks (``#SBATCH --ntasks``).
    time : str
        Wall-time limit in a SLURM format (``MM``, ``HH:MM:SS``, ``D-HH:MM``...).
    partition, account, job_name : str or None
        ``--partition``, ``--account``, ``--job-name`` (default: the folder's name).
    modules : iterable of str
        Environment modules to ``module load`` first.
    lmp : str
        LAMMPS executable on the cluster (words allowed, e.g. ``"lmp -sf omp"``).
    extra_sbatch : iterable of str
        More sbatch options, e.g. ``"--mem=8G"`` (a leading ``#SBATCH`` is
        allowed).

    Returns
    -------
    pathlib.Path
        The script, ``DIR/job.slurm``.

    Raises
    ------
    ValueError
        For a bad argument (``ntasks < 1``, a malformed ``time``, ``dir``
        without ``in.lammps``, a multi-line option...).
    """
    d = _check_dir(dir)
    if isinstance(ntasks, bool) or not isinstance(ntasks, int) or ntasks < 1:
        raise ValueError(f"ntasks must be an integer >= 1, got {ntasks!r}")
    if not isinstance(time, str) or not _TIME_RE.match(time.strip()):
        raise ValueError(f"time must be a SLURM time limit such as '24:00:00' or '2-00:00:00', got {time!r}")
    if isinstance(modules, str):
        modules = [modules]
    if isinstance(extra_sbatch, str):
        extra_sbatch = [extra_sbatch]
    if not isinstance(lmp, str) or not shlex.split(lmp):
        raise ValueError(f"lmp must name an executable, got {lmp!r}")
    restart_glob, resume_deck, break_log = _folder_names(d)
    name = job_name if job_name is not None else d.name
    sb = _sbatch_lines(name, ntasks, time.strip(), partition, account, extra_sbatch)
    mods = [f"module load {shlex.quote(_sbatch_value('modules', m))}" for m in modules]
    lmp_q = " ".join(shlex.quote(w) for w in shlex.split(lmp))
    lines = [
        "#!/bin/bash",
        *sb,
        "",
        *_preamble(d.name, mods, _glob_static_dir(restart_glob)),
        *_newest_restart(restart_glob),
        *_launch(lmp_q, resume_deck, break_log),
    ]
    path = d / "job.slurm"
    path.write_text("\n".join(lines))
    return path


def _folder_names(d: Path) -> tuple[str, str, str | None]:
    """run.json's restart glob, resume deck and break log, checked safe to
    put in a bash script."""
    cfg = read_run_json(d)
    restart_glob, resume_deck = cfg["restart_glob"], cfg["resume_deck"]
    break_log = cfg.get("break_log") if isinstance(cfg.get("break_log"), str) else None
    if break_log is not None and not _SAFE_GLOB_RE.match(break_log):
        raise ValueError(f"break_log {break_log!r} in {d / RUN_JSON} has characters the batch script cannot use safely")
    if not _SAFE_GLOB_RE.match(restart_glob):
        raise ValueError(
            f"restart_glob {restart_glob!r} in {d / RUN_JSON} has characters the batch script cannot glob safely"
        )
    return restart_glob, resume_deck, break_log


def _sbatch_lines(
    name: str, ntasks: int, time: str, partition: str | None, account: str | None, extra_sbatch: Iterable[str]
) -> list[str]:
    """The ``#SBATCH`` lines."""
    sb = [
        f"#SBATCH --job-name={_sbatch_value('job_name', name)}",
        f"#SBATCH --ntasks={ntasks}",
        f"#SBATCH --time={time}",
        "#SBATCH --output=slurm-%j.out",
    ]
    if partition is not None:
        sb.append(f"#SBATCH --partition={_sbatch_value('partition', partition)}")
    if account is not None:
        sb.append(f"#SBATCH --account={_sbatch_value('account', account)}")
    for opt in extra_sbatch:
        o = _sbatch_value("extra_sbatch", opt)
        if o.startswith("#SBATCH"):
            o = o[len("#SBATCH") :].strip()
        if not o.startswith("-"):
            raise ValueError(f"extra_sbatch entries must be sbatch options like '--mem=8G', got {opt!r}")
        sb.append(f"#SBATCH {o}")
    return sb


def _preamble(folder_name: str, mods: list[str], static: str) -> list[str]:
    """The script's checks and environment before the run."""
    q_deck = shlex.quote(DECK)
    lines = [
        f"# written by pyhidem for {folder_name}; submit from the run folder:",
        "#   cd <run folder> && sbatch job.slurm",
        "# resubmitting after a time-out resumes from the newest restart file",
        "set -euo pipefail",
        "",
        f"if [ ! -f {q_deck} ]; then",
        f'    echo "job.slurm: no {DECK} here ($PWD): submit from the run folder" >&2',
        "    exit 1",
        "fi",
        *mods,
        'export OMP_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"',
    ]
    if static:
        lines.append(f"mkdir -p {shlex.quote(static)}")
    return lines


def _newest_restart(restart_glob: str) -> list[str]:
    """Bash lines setting ``restart`` and ``restart_step`` to the restart
    file with the largest step number in its name (none: ``""`` and -1)."""
    return [
        "",
        "# newest restart file: the largest step number in its name",
        'restart=""',
        "restart_step=-1",
        f"for f in {restart_glob}; do",
        '    [ -f "$f" ] || continue',
        '    n=$(basename "$f" | grep -o "[0-9][0-9]*" | tail -n 1 || true)',
        "    n=$((10#${n:-0}))",
        '    if [ "$n" -gt "$restart_step" ]; then',
        '        restart="$f"',
        '        restart_step="$n"',
        "    fi",
        "done",
        "",
    ]


def _launch(lmp_q: str, resume_deck: str, break_log: str | None) -> list[str]:
    """The resume branch (log kept, checks and cut-backs, resume deck) and
    the fresh start."""
    q_deck, q_resume, q_log = (shlex.quote(x) for x in (DECK, resume_deck, LOG))
    return [
        f'if [ -n "$restart" ] && [ -f {q_resume} ]; then',
        f"    if [ -f {q_log} ]; then",
        "        k=1",
        f"        while [ -e {q_log}.$k ]; do k=$((k + 1)); done",
        f"        mv {q_log} {q_log}.$k",
        "    fi",
        '    echo "resuming from $restart"',
        *_slurm_cut_back(break_log),
        "    rc=0",
        f'    srun {lmp_q} -in {q_resume} -log {q_log} -var restart_file "$restart" || rc=$?',
        "    # the resumed deck wrote its energy tally anew: join the part before",
        "    if [ -f .energy.txt.before ]; then",
        "        if [ -f energy.txt ]; then awk -v s=\"$restart_step\" '!/^#/ && $1 > s' energy.txt "
        ">> .energy.txt.before; fi",
        "        mv .energy.txt.before energy.txt",
        "    fi",
        '    exit "$rc"',
        "else",
        f"    srun {lmp_q} -in {q_deck} -log {q_log}",
        "fi",
        "",
    ]
