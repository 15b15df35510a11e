"""Checkpoints that travel: a run's restart checkpoints as LAMMPS data files.

LAMMPS's binary restart files are tied to the LAMMPS version and build that
wrote them. A data file is text, and with bond_style hidem/beam it carries the
beams' reference state and the broken beams (the plugin's ``HidemBeams``
section, see ``lammps-plugin/doc/bond_hidem_beam.rst``), so another LAMMPS
(another version, MPI, machine) continues from it with the forces of the
restart (1e-12 of the largest, measured) and the same later breaks.

:func:`write_data_checkpoints` converts the restart checkpoints of a run folder
(``checkpoints/ckpt.X.restart``, with the LAMMPS that wrote them) into
``checkpoints/ckpt.X.data`` and, next to each, ``ckpt.X.start.lammps``: the
commands that start a deck from it (the box, the bond style, ``read_data ...
add merge fix hidem_beam hidem/beam HidemBeams``, the step, the compression
deck's groups). :func:`data_checkpoints` lists those; ``pyhidem probe DIR
--from data`` runs the probes from them (:func:`data_deck` is a probe deck that
starts from one, with any LAMMPS).

What a data file does not hold (what the restart adds): fixes and their state
(the probe decks define theirs anew after ``read_restart`` too), and the
contact history of the granular pair style (tangential displacements start
again from zero: the probes of the tiny sea-ice run from its data files
measured the same stresses to 1e-9 at an intact level, and to 2.4e-5 (sigma_y)
and 1.4e-3 (sigma_x) at its last, broken one, where pieces slide on their
contacts; see tests/test_portable.py). The groups
travel as the molecule IDs of the data file (:data:`GROUP_BITS`).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

__all__ = [
    "GROUP_BITS",
    "write_data_checkpoints",
    "data_checkpoints",
    "start_block",
    "data_deck",
]

#: The compression deck's groups (decks/compression_begin.lammps) and the bit of
#: each in the molecule ID of a data checkpoint: mol = 1 plo + 2 phi + 4 exlo + 8 exhi.
GROUP_BITS = (("plo", 1), ("phi", 2), ("exlo", 4), ("exhi", 8))

_READ_RESTART = re.compile(r"^read_restart\s+\$\{ckpt\}\s*$", re.M)


def _head(deck_text: str, name: str) -> str:
    """The lines of a probe deck before its ``read_restart ${ckpt}`` (units,
    atom style, boundaries, newton, communication, special bonds)."""
    m = _READ_RESTART.search(deck_text)
    if m is None:
        raise ValueError(f"{name}: no 'read_restart ${{ckpt}}' line (not a probe deck of pyhidem?)")
    return deck_text[: m.start()]


def _probe_deck(folder: Path, run: dict) -> tuple[str, str]:
    """(name, text) of the run's first probe deck."""
    probes = run.get("probes") or {}
    if not probes:
        raise ValueError(f"{folder}: run.json names no probes")
    name = next(iter(probes.values()))["deck"]
    return name, (folder / name).read_text()


def _convert_deck(head: str) -> str:
    mask = "+".join(f"{bit}*gmask({g})" for g, bit in GROUP_BITS)
    return (
        "# pyhidem: a restart checkpoint written as a data file with the beam state\n"
        "# (pyhidem/portable.py): lmp -in DECK -var ckpt FILE.restart -var out FILE.data\n"
        + head
        + "read_restart    ${ckpt}\n"
        + "# the compression deck's groups travel as the molecule IDs: mol = "
        + " + ".join(f"{bit} {g}" for g, bit in GROUP_BITS)
        + "\n"
        + f"variable        pyhidem_groups atom {mask}\n"
        + "set             group all mol v_pyhidem_groups\n"
        + "write_data      ${out}\n"
        + 'print           "PYHIDEM DATA CHECKPOINT step $(step)"\n'
    )


def write_data_checkpoints(folder, levels=None, np: int = 1, lmp=None, launcher: str = "mpiexec", progress=print):
    """Write every restart checkpoint of the run in ``folder`` (or those named
    in ``levels``, e.g. ``["d0.9"]``) as ``checkpoints/ckpt.X.data`` and its
    start file ``ckpt.X.start.lammps``; return the start files.

    Run with the LAMMPS that can read the restart files (``lmp``, ``launcher``
    as :func:`pyhidem.launch.launch_command` takes them; default the wheel's).
    A data file newer than its restart file is kept.

    Raises
    ------
    FileNotFoundError
        If the folder has no restart checkpoints.
    ValueError
        If ``levels`` names a checkpoint the folder does not have.
    pyhidem.launch.LammpsError
        If LAMMPS fails (e.g. it cannot read the restart file).
    """
    from .folder import RunFolder
    from .launch import run_deck
    from .probes import checkpoints, select_levels

    rf = RunFolder(folder)
    run = rf.require_run()
    found = checkpoints(rf.path, rf.checkpoint_glob(run))
    if not found:
        raise FileNotFoundError(f"{rf.path}: no restart checkpoints (run `pyhidem run {rf.path}` first)")
    found = select_levels(found, levels, rf.path)
    name, text = _probe_deck(rf.path, run)
    deck_name = "checkpoint_data.lammps"
    (rf.path / deck_name).write_text(_convert_deck(_head(text, name)))
    starts = []
    for tag, restart in found:
        data = restart.with_suffix(".data")
        if not (data.is_file() and data.stat().st_mtime >= restart.stat().st_mtime):
            if progress:
                progress(f"data file from {restart.name}")
            part = data.with_name(data.name + ".part")
            run_deck(
                None,
                rf.path,
                np=np,
                name=deck_name,
                log=f"log.{data.name}",
                variables={"ckpt": restart.relative_to(rf.path), "out": part.relative_to(rf.path)},
                lmp=lmp,
                launcher=launcher,
            )
            part.replace(data)
            (rf.path / f"log.{data.name}").unlink(missing_ok=True)
        start = data.with_name(data.name[: -len(".data")] + ".start.lammps")
        start.write_text(start_block(data, rf.path))
        starts.append(start)
    return starts


def start_block(data_path, folder) -> str:
    """The commands that start a deck (run in ``folder``) from the data file:
    its box (so that read_data adds no box warning), room for every beam of an
    atom, the bond style (it makes the store fix the beam section goes to), the
    file, its step, and the groups of :data:`GROUP_BITS` from the molecule IDs."""
    from .datafile import read_data

    data_path = Path(data_path)
    d = read_data(data_path)
    if d.timestep is None:
        raise ValueError(f"{data_path}: no 'timestep = N' in its first line (not written by write_data?)")
    if len(d.beams) == 0 and d.header.get("bonds", 0):
        raise ValueError(f"{data_path}: no HidemBeams section (written with nofix, or without bond_style hidem/beam)")
    per_atom = np.bincount(d.beams.ravel()).max() if len(d.beams) else 0
    rel = Path(data_path).resolve().relative_to(Path(folder).resolve())
    box = " ".join(repr(float(v)) for v in d.box.ravel())
    lines = [
        f"# pyhidem: start from {rel} (step {d.timestep}; {d.title})",
        "# its box, room for the beams of its busiest atom (intact and broken), the bond style",
        "# (it makes the fix that read_data gives the HidemBeams section), the file, its step",
        f"region          pyhidem_box block {box} units box",
        f"create_box      {d.header.get('atom types', 1)} pyhidem_box bond/types {d.header.get('bond types', 1)} "
        f"extra/bond/per/atom {int(per_atom)}",
        "region          pyhidem_box delete",
        "bond_style      hidem/beam",
        f"read_data       {rel} add merge fix hidem_beam hidem/beam HidemBeams",
        f"reset_timestep  {d.timestep}",
        "# the compression deck's groups, from the molecule IDs: mol = "
        + " + ".join(f"{bit} {g}" for g, bit in GROUP_BITS),
    ]
    for g, bit in GROUP_BITS:
        lines += [f"variable        pyhidem_in atom floor(mol/{bit})%2", f"group           {g} variable pyhidem_in"]
    lines.append("variable        pyhidem_in delete")
    return "\n".join(lines) + "\n"


def data_checkpoints(folder) -> list[tuple[str, Path]]:
    """(level tag, start file) of every data checkpoint of a run folder (the
    start files :func:`write_data_checkpoints` wrote, whose data file is
    there), ordered as :func:`pyhidem.probes.checkpoints` orders the restart
    ones. The restart files need not be there (another machine)."""
    from .folder import RunFolder
    from .probes import level_order

    rf = RunFolder(folder)
    where = (rf.path / rf.checkpoint_glob(rf.require_run())).parent
    out = []
    for start in where.glob("ckpt.*.start.lammps"):
        tag = start.name[len("ckpt.") : -len(".start.lammps")]
        if re.fullmatch(r"[de][0-9.]+", tag) and start.with_name(f"ckpt.{tag}.data").is_file():
            out.append((tag, start))
    return sorted(out, key=lambda x: level_order(x[0]))


def data_deck(folder, name: str) -> str:
    """Write the probe deck ``name`` of the folder as one that starts from a
    data checkpoint (``-var ckpt checkpoints/ckpt.X.start.lammps``): its
    ``read_restart ${ckpt}`` becomes ``include ${ckpt}``. Returns the new deck's
    name (``name`` with ``.data`` before ``.lammps``)."""
    folder = Path(folder)
    text = (folder / name).read_text()
    _head(text, name)  # the line is there
    new = _READ_RESTART.sub("include         ${ckpt}", text, count=1)
    new = "# pyhidem: this probe starts from a data checkpoint (pyhidem/portable.py)\n" + new
    out = name[: -len(".lammps")] + ".data.lammps" if name.endswith(".lammps") else name + ".data"
    (folder / out).write_text(new)
    return out
