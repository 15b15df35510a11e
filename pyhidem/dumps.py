"""Readers for what a pyhidem run writes: atom dumps, the beam break log, thermo.

All quantities are SI (``units si`` in the decks): m, s, m/s.

Per-atom dumps
--------------
The decks write one text file per dumped step::

    dump atoms all custom N dumps/atoms.*.txt id mol x y z vx vy vz c_nb
    dump_modify atoms sort id format float %.9g

:func:`read_dump` reads one snapshot of such a file into a :class:`DumpFrame`
(step, box, a dict of column arrays) with a numpy parser; :func:`iter_dumps`
walks a folder, glob pattern or list of files in step order, and
:func:`dump_files` lists them. Any ``custom`` column set is read; ``id``,
``mol``, ``type``, image flags and ``c_nb`` come back as int64, the rest as
float64. Files holding several snapshots (a dump file name without ``*``) are
read snapshot by snapshot. Orthogonal and restricted-triclinic boxes
(``ITEM: BOX BOUNDS xy xz yz ..``) are read; optional ``ITEM: TIME`` /
``ITEM: UNITS`` items (``dump_modify time/units yes``) are kept.

MDAnalysis
~~~~~~~~~~
:func:`mdanalysis_universe` opens the same files with MDAnalysis's
``LAMMPSDUMP`` reader (``additional_columns`` carries ``mol`` and ``c_nb``
into ``ts.data``), for users of MDAnalysis tooling; :func:`read_dump_mdanalysis`
returns a :class:`DumpFrame` through it. What that reader does, measured with
MDAnalysis 2.11 on our dumps, and why the numpy reader is the default:

* it picks ``x y z`` (then ``xs``, ``xu``, ``xsu``) and *translates the
  positions by the box origin* (``xlo ylo zlo`` subtracted). Our decks use
  shrink-wrapped boundaries (``boundary m m m``), so the origin moves from
  frame to frame and ``ts.positions`` of two frames are not comparable, and
  the waterline ``z = 0`` is lost. :func:`read_dump_mdanalysis` adds the origin
  back (read from the file's header).
* positions are float32: about 1 mm resolution at 10 km from the origin,
  too coarse for strain over a short window in a large domain.
* no unit conversion happens (the reader has no units), so values are the
  file's SI numbers, but ``ts.time`` is ``step x 1 ps`` (no ``dt`` in a dump):
  use ``ts.data['step']`` and the run's time step.
* the topology comes from the first dump: masses guessed 1, types 1; the atom
  count must not change between frames (true here: ``boundary m`` loses none).
* it parses atom lines one at a time in Python: slow for 10^6 atoms.

Break log
---------
:func:`read_break_log` reads the text file of ``bond_style hidem/beam log FILE``
(one row per broken beam; columns :data:`BREAK_COLUMNS`) into a numpy
structured array with dtype :data:`BREAK_DTYPE`.

Thermo
------
:func:`read_thermo` / :func:`parse_thermo` return the thermo blocks of a
LAMMPS log (one per ``run``) as dicts of column arrays; :func:`merge_thermo`
joins the blocks of a multi-run deck into one table.

Intact bonds
------------
:func:`intact_mask` / :func:`intact_bonds` / :func:`bonds_at`: the bond list of
the data file minus the beams the break log reports broken up to a step or a
time.
"""

from __future__ import annotations

import glob as _glob
import itertools
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Iterator, Sequence, Union

import numpy as np

__all__ = [
    "DumpFrame",
    "read_dump",
    "iter_dump_file",
    "dump_files",
    "iter_dumps",
    "read_dumps",
    "dump_step",
    "mdanalysis_universe",
    "read_dump_mdanalysis",
    "BREAK_COLUMNS",
    "BREAK_DTYPE",
    "read_break_log",
    "ThermoParser",
    "parse_thermo",
    "read_thermo",
    "merge_thermo",
    "intact_mask",
    "intact_bonds",
    "bonds_at",
]

PathLike = Union[str, "os.PathLike[str]"]

#: dump columns read as int64 (others float64)
INT_COLUMNS = frozenset({"id", "mol", "type", "proc", "procp1", "ix", "iy", "iz", "c_nb"})

_COORD_SETS = (("x", "y", "z"), ("xu", "yu", "zu"), ("xs", "ys", "zs"), ("xsu", "ysu", "zsu"))


# --------------------------------------------------------------------------- dumps
@dataclass
class DumpFrame:
    """One snapshot of a LAMMPS text dump.

    Attributes
    ----------
    step : int
        Time step number (``ITEM: TIMESTEP``).
    box : (3, 2) ndarray
        ``[[xlo, xhi], [ylo, yhi], [zlo, zhi]]`` as written, m. For a
        triclinic box these are LAMMPS's *bounding* box values.
    columns : dict of str to ndarray
        One array per ``ITEM: ATOMS`` column, in file order (sorted by ``id``
        when read with ``sort=True``).
    tilt : (3,) ndarray or None
        ``xy xz yz`` tilt factors of a triclinic box, m; None if orthogonal.
    boundary : tuple of str
        Boundary flags of the ``BOX BOUNDS`` line (``('mm', 'mm', 'mm')``).
    time : float or None
        Simulated time of ``ITEM: TIME`` if the dump has it, s.
    units : str or None
        ``ITEM: UNITS`` if present.
    path : Path or None
        File the frame came from.
    """

    step: int
    box: np.ndarray
    columns: dict
    tilt: np.ndarray | None = None
    boundary: tuple = ()
    time: float | None = None
    units: str | None = None
    path: Path | None = None

    @property
    def n_atoms(self) -> int:
        """Number of atoms in the snapshot."""
        if not self.columns:
            return 0
        return int(len(next(iter(self.columns.values()))))

    @property
    def names(self) -> list[str]:
        """Column names, in file order."""
        return list(self.columns)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.columns[name]
        except KeyError:
            raise KeyError(f"dump column {name!r} not in {self.names}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    @property
    def ids(self) -> np.ndarray:
        """Atom ids (int64)."""
        return self["id"]

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) positions, m, float64.

        Ordinary ``x y z`` if present, else unwrapped ``xu yu zu``, else
        scaled ``xs ys zs`` / ``xsu ysu zsu`` converted with the box.
        """
        cols = self.columns
        for names in _COORD_SETS:
            if all(n in cols for n in names):
                r = np.column_stack([np.asarray(cols[n], dtype=np.float64) for n in names])
                if names[0].startswith("xs"):
                    r = _unscale(r, self.box, self.tilt)
                return r
        raise KeyError(f"no coordinate columns (x y z, xu yu zu, xs ys zs, xsu ysu zsu) in {self.names}")

    @property
    def velocities(self) -> np.ndarray:
        """(N, 3) velocities ``vx vy vz``, m/s."""
        return np.column_stack([self[n] for n in ("vx", "vy", "vz")]).astype(np.float64)

    def time_s(self, dt: float) -> float:
        """Simulated time ``step * dt`` (s) for a time step ``dt`` (s).

        Use this when the dump has no ``ITEM: TIME`` (pyhidem decks count
        time from the step number, so this equals the thermo ``v_simt``).
        """
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be a positive time step in s, got {dt!r}")
        return self.step * float(dt)


def _unscale(s: np.ndarray, box: np.ndarray, tilt) -> np.ndarray:
    """Scaled (fractional) coordinates to m."""
    xy, xz, yz = (0.0, 0.0, 0.0) if tilt is None else (float(t) for t in tilt)
    # LAMMPS writes bounding-box bounds for triclinic boxes; recover lo/hi
    xlo = box[0, 0] - min(0.0, xy, xz, xy + xz)
    xhi = box[0, 1] - max(0.0, xy, xz, xy + xz)
    ylo = box[1, 0] - min(0.0, yz)
    yhi = box[1, 1] - max(0.0, yz)
    zlo, zhi = box[2]
    lx, ly, lz = xhi - xlo, yhi - ylo, zhi - zlo
    out = np.empty_like(s)
    out[:, 0] = xlo + s[:, 0] * lx + s[:, 1] * xy + s[:, 2] * xz
    out[:, 1] = ylo + s[:, 1] * ly + s[:, 2] * yz
    out[:, 2] = zlo + s[:, 2] * lz
    return out


def _check_path(path, name: str = "path") -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"{name} must be a file path, got {type(path).__name__}")
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"{name}: no such file {str(p)!r}")
    return p


def _read_header(fh, path) -> dict | None:
    """Read the ITEM lines of one snapshot up to and including ``ITEM: ATOMS``.

    Returns None at end of file.
    """
    hdr: dict = {}
    while True:
        line = fh.readline()
        if not line:
            if hdr:
                raise ValueError(f"{path}: dump ends inside a snapshot header")
            return None
        s = line.strip()
        if not s:
            continue
        if not s.startswith("ITEM:"):
            raise ValueError(f"{path}: expected an 'ITEM:' line, got {s[:60]!r}")
        item = s[5:].strip()
        if item == "TIMESTEP":
            hdr["step"] = int(fh.readline().split()[0])
        elif item == "NUMBER OF ATOMS":
            hdr["n"] = int(fh.readline().split()[0])
        elif item == "TIME":
            hdr["time"] = float(fh.readline().split()[0])
        elif item == "UNITS":
            hdr["units"] = fh.readline().strip()
        elif item.startswith("BOX BOUNDS"):
            flags = item.split()[2:]
            if "abc" in flags or "origin" in flags:
                raise ValueError(f"{path}: general triclinic boxes ('BOX BOUNDS abc origin') are not supported")
            rows = [[float(v) for v in fh.readline().split()] for _ in range(3)]
            if flags[:3] == ["xy", "xz", "yz"]:
                if any(len(r) != 3 for r in rows):
                    raise ValueError(f"{path}: triclinic BOX BOUNDS lines need 3 numbers")
                hdr["tilt"] = np.array([r[2] for r in rows])
                flags = flags[3:]
            hdr["box"] = np.array([r[:2] for r in rows], dtype=np.float64)
            hdr["boundary"] = tuple(flags)
        elif item.startswith("ATOMS"):
            hdr["names"] = item.split()[1:]
            for key, label in (("step", "TIMESTEP"), ("n", "NUMBER OF ATOMS"), ("box", "BOX BOUNDS")):
                if key not in hdr:
                    raise ValueError(f"{path}: snapshot header lacks ITEM: {label}")
            return hdr
        else:
            raise ValueError(f"{path}: unknown dump item {item!r}")


def _read_frame(fh, path, sort: bool, columns) -> DumpFrame | None:
    hdr = _read_header(fh, path)
    if hdr is None:
        return None
    names, n = hdr["names"], hdr["n"]
    lines = list(itertools.islice(fh, n))
    if len(lines) != n:
        raise ValueError(f"{path}: step {hdr['step']}: {len(lines)} atom lines, NUMBER OF ATOMS says {n}")
    if n:
        try:
            data = np.loadtxt(lines, dtype=np.float64, ndmin=2)
        except ValueError as exc:
            raise ValueError(f"{path}: step {hdr['step']}: bad atom line ({exc})") from None
        if data.shape[1] != len(names):
            raise ValueError(
                f"{path}: step {hdr['step']}: atom lines have {data.shape[1]} "
                f"numbers, header names {len(names)} columns {names}"
            )
    else:
        data = np.zeros((0, len(names)))
    if columns is not None:
        missing = [c for c in columns if c not in names]
        if missing:
            raise ValueError(f"columns: {missing} not in the dump's columns {names} ({path})")
    keep = names if columns is None else [c for c in names if c in columns or c == "id"]
    cols = {}
    for k, name in enumerate(names):
        if name not in keep:
            continue
        a = data[:, k]
        cols[name] = np.rint(a).astype(np.int64) if name in INT_COLUMNS else a.copy()
    if sort and "id" in cols and n > 1 and np.any(np.diff(cols["id"]) < 0):
        order = np.argsort(cols["id"], kind="stable")
        cols = {k: v[order] for k, v in cols.items()}
    return DumpFrame(
        step=hdr["step"],
        box=hdr["box"],
        columns=cols,
        tilt=hdr.get("tilt"),
        boundary=hdr.get("boundary", ()),
        time=hdr.get("time"),
        units=hdr.get("units"),
        path=Path(path),
    )


def iter_dump_file(path: PathLike, *, sort: bool = True, columns: Sequence[str] | None = None) -> Iterator[DumpFrame]:
    """Yield the snapshots of one dump file, in file order.

    Parameters
    ----------
    path : str or Path
        A LAMMPS text dump (``dump ... custom``/``atom``).
    sort : bool
        Sort each snapshot's rows by ``id`` (a no-op for ``dump_modify sort id``).
    columns : sequence of str, optional
        Keep only these columns (``id`` is always kept).

    Yields
    ------
    DumpFrame
    """
    p = _check_path(path)
    with open(p) as fh:
        while True:
            fr = _read_frame(fh, p, sort, columns)
            if fr is None:
                return
            yield fr


def read_dump(path: PathLike, frame: int = 0, *, sort: bool = True, columns: Sequence[str] | None = None) -> DumpFrame:
    """Read one snapshot of a LAMMPS text dump with the numpy reader.

    Parameters
    ----------
    path : str or Path
        Dump file (one snapshot per file with ``dumps/atoms.*.txt``).
    frame : int
        Which snapshot of the file (0 first, -1 last).
    sort : bool
        Sort rows by atom id.
    columns : sequence of str, optional
        Keep only these columns (``id`` always kept).

    Returns
    -------
    DumpFrame
        Positions in m, velocities in m/s.

    Raises
    ------
    ValueError
        If the file is missing, malformed, or has no snapshot ``frame``.
    """
    if not isinstance(frame, (int, np.integer)):
        raise ValueError(f"frame must be an int, got {frame!r}")
    if frame >= 0:
        for k, fr in enumerate(iter_dump_file(path, sort=sort, columns=columns)):
            if k == frame:
                return fr
        raise ValueError(f"frame={frame}: {path} holds fewer snapshots")
    frames = list(iter_dump_file(path, sort=sort, columns=columns))
    if -frame > len(frames):
        raise ValueError(f"frame={frame}: {path} holds {len(frames)} snapshots")
    return frames[frame]


def dump_step(path: PathLike) -> int:
    """Step number of the first snapshot of a dump file (reads two lines)."""
    p = _check_path(path)
    with open(p) as fh:
        first = fh.readline().strip()
        if first != "ITEM: TIMESTEP":
            raise ValueError(f"{p}: not a LAMMPS text dump (first line {first[:40]!r})")
        return int(fh.readline().split()[0])


def dump_files(source, pattern: str = "atoms.*.txt") -> list[Path]:
    """Dump files of a run, sorted by step.

    Parameters
    ----------
    source : str, Path or iterable of paths
        A glob pattern (``"run/dumps/atoms.*.txt"``), a folder (searched for
        ``pattern``; a run folder's ``dumps/`` subfolder is used if it has
        one), a single file, or a sequence of files.
    pattern : str
        File pattern inside a folder.

    Returns
    -------
    list of Path
        Sorted by the step in each file's first ``ITEM: TIMESTEP``.

    Raises
    ------
    ValueError
        If nothing matches.
    """
    if isinstance(source, (str, os.PathLike)):
        s = str(source)
        p = Path(s)
        if p.is_dir():
            if (p / "dumps").is_dir() and not list(p.glob(pattern)):
                p = p / "dumps"
            files = sorted(p.glob(pattern))
        elif p.is_file():
            files = [p]
        elif _glob.has_magic(s):
            files = [Path(f) for f in _glob.glob(s)]
        else:
            raise ValueError(f"source: {s!r} is neither a file, a folder nor a glob pattern that matches anything")
    else:
        try:
            files = [Path(f) for f in source]
        except TypeError:
            raise ValueError(
                f"source must be a path, glob pattern or list of paths, got {type(source).__name__}"
            ) from None
    if not files:
        raise ValueError(f"source: no dump files found in {source!r} (pattern {pattern!r})")
    steps = [dump_step(f) for f in files]
    order = np.argsort(steps, kind="stable")
    return [files[i] for i in order]


def iter_dumps(
    source,
    *,
    pattern: str = "atoms.*.txt",
    sort: bool = True,
    columns: Sequence[str] | None = None,
    steps: Iterable[int] | None = None,
) -> Iterator[DumpFrame]:
    """Yield the snapshots of a run's dump files in step order.

    Parameters
    ----------
    source : str, Path or iterable of paths
        See :func:`dump_files`.
    pattern : str
        File pattern when ``source`` is a folder.
    sort : bool
        Sort each snapshot by atom id.
    columns : sequence of str, optional
        Keep only these columns.
    steps : iterable of int, optional
        Yield only snapshots at these steps (files whose first step is not
        listed are not opened).

    Yields
    ------
    DumpFrame
    """
    want = None if steps is None else {int(s) for s in steps}
    files = dump_files(source, pattern)
    for f in files:
        if want is not None and dump_step(f) not in want:
            # a multi-snapshot file may still hold a wanted step later on
            with open(f) as fh:
                if sum(1 for line in fh if line.startswith("ITEM: TIMESTEP")) == 1:
                    continue
        for fr in iter_dump_file(f, sort=sort, columns=columns):
            if want is None or fr.step in want:
                yield fr


def read_dumps(source, **kwargs) -> list[DumpFrame]:
    """All snapshots of :func:`iter_dumps` as a list."""
    return list(iter_dumps(source, **kwargs))


def mdanalysis_universe(source, pattern: str = "atoms.*.txt", additional_columns=True, **kwargs):
    """An MDAnalysis ``Universe`` over a run's dump files (format ``LAMMPSDUMP``).

    Parameters
    ----------
    source : str, Path or iterable of paths
        See :func:`dump_files`; files are chained in step order.
    pattern : str
        File pattern when ``source`` is a folder.
    additional_columns : True or list of str
        Extra columns to keep in ``ts.data`` (True: all of ``mol``, ``c_nb`` ...).
    **kwargs
        Passed to ``MDAnalysis.Universe``.

    Returns
    -------
    MDAnalysis.Universe
        ``ts.positions`` are float32 and relative to each frame's box origin
        (see the module notes); ``ts.data['step']`` is the step.
    """
    import MDAnalysis as mda

    files = [str(f) for f in dump_files(source, pattern)]
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Guessed all Masses", category=UserWarning)
        warnings.filterwarnings("ignore", message="Set all atom types", category=UserWarning)
        warnings.filterwarnings("ignore", message="Reader has no dt", category=UserWarning)
        return mda.Universe(
            files[0],
            files if len(files) > 1 else files[0],
            topology_format="LAMMPSDUMP",
            format="LAMMPSDUMP",
            additional_columns=additional_columns,
            **kwargs,
        )


def read_dump_mdanalysis(path: PathLike, frame: int = 0) -> DumpFrame:
    """Read one snapshot through MDAnalysis's ``LAMMPSDUMP`` reader.

    The result has the same layout as :func:`read_dump`: positions shifted
    back by the box origin MDAnalysis removes, columns ``id``, ``x y z``
    (float32 precision), ``vx vy vz`` when present, and the additional
    columns. Orthogonal boxes only.

    Parameters
    ----------
    path : str or Path
    frame : int
        Snapshot index in the file.

    Returns
    -------
    DumpFrame
    """
    p = _check_path(path)
    # the header of that snapshot (box origin, names) from our own parser
    with open(p) as fh:
        for k in itertools.count():
            hdr = _read_header(fh, p)
            if hdr is None:
                raise ValueError(f"frame={frame}: {p} holds {k} snapshots")
            if k == frame:
                break
            for _ in range(hdr["n"]):
                fh.readline()
    if hdr.get("tilt") is not None:
        raise ValueError(f"{p}: read_dump_mdanalysis handles orthogonal boxes only")
    u = mdanalysis_universe(p, additional_columns=True)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Reader has no dt", category=UserWarning)
        ts = u.trajectory[frame]
    pos = ts.positions.astype(np.float64) + hdr["box"][:, 0]
    cols: dict = {"id": np.sort(u.atoms.ids.astype(np.int64))}
    for ax, name in enumerate(("x", "y", "z")):
        cols[name] = pos[:, ax]
    if ts.has_velocities:
        for ax, name in enumerate(("vx", "vy", "vz")):
            cols[name] = ts.velocities[:, ax].astype(np.float64)
    for name, val in ts.data.items():
        if name in ("step", "time", "dt"):
            continue
        a = np.asarray(val)
        cols[name] = np.rint(a).astype(np.int64) if name in INT_COLUMNS else a.astype(np.float64)
    # file order of the names
    order = [n for n in hdr["names"] if n in cols] + [n for n in cols if n not in hdr["names"]]
    cols = {n: cols[n] for n in order}
    return DumpFrame(
        step=int(ts.data["step"]),
        box=hdr["box"],
        columns=cols,
        boundary=hdr.get("boundary", ()),
        time=hdr.get("time"),
        units=hdr.get("units"),
        path=p,
    )


# --------------------------------------------------------------------------- break log
#: columns of the ``bond_style hidem/beam log`` file, in order
BREAK_COLUMNS = (
    "step",
    "time",
    "tag_lo",
    "tag_hi",
    "x",
    "y",
    "z",
    "strain",
    "dtheta_rad",
    "tension_term",
    "rotation_term",
    "type",
    "dominant",
)

#: dtype of :func:`read_break_log`: step, atom ids and bond type int64; time in
#: s; x y z (where the beam broke) in m; strain (axial, elongation positive) and
#: the fracture terms dimensionless (over eps_c L0); dtheta_rad in rad;
#: dominant 't' (tension) or 'r' (rotation)
BREAK_DTYPE = np.dtype(
    [
        ("step", np.int64),
        ("time", np.float64),
        ("tag_lo", np.int64),
        ("tag_hi", np.int64),
        ("x", np.float64),
        ("y", np.float64),
        ("z", np.float64),
        ("strain", np.float64),
        ("dtheta_rad", np.float64),
        ("tension_term", np.float64),
        ("rotation_term", np.float64),
        ("type", np.int64),
        ("dominant", "U1"),
    ]
)


def read_break_log(path: PathLike) -> np.ndarray:
    """Read a ``bond_style hidem/beam log FILE`` break log.

    Parameters
    ----------
    path : str or Path
        Text file; lines starting with ``#`` are comments. If a comment names
        the columns (``# step time tag_lo ...``) it must match
        :data:`BREAK_COLUMNS`.

    Returns
    -------
    ndarray, dtype :data:`BREAK_DTYPE`
        One record per broken beam, in file order (time in s, x y z in m).
        Empty (shape (0,)) when no beam broke.

    Raises
    ------
    ValueError
        Missing file, a different column header, or a row without 13 fields.
    """
    p = _check_path(path)
    rows = []
    with open(p) as fh:
        for lineno, line in enumerate(fh, 1):
            s = line.strip()
            if not s:
                continue
            if s.startswith("#"):
                tok = s[1:].split()
                if tok[:1] == ["step"] and tuple(tok) != BREAK_COLUMNS:
                    raise ValueError(
                        f"{p}:{lineno}: break-log columns {tok} differ from the expected {list(BREAK_COLUMNS)}"
                    )
                continue
            if len(s.split()) != len(BREAK_COLUMNS):
                raise ValueError(
                    f"{p}:{lineno}: {len(s.split())} fields, a break-log row "
                    f"has {len(BREAK_COLUMNS)} ({' '.join(BREAK_COLUMNS)})"
                )
            rows.append(s)
    if not rows:
        return np.zeros(0, dtype=BREAK_DTYPE)
    try:
        out = np.loadtxt(rows, dtype=BREAK_DTYPE, ndmin=1)
    except ValueError as exc:
        raise ValueError(f"{p}: bad break-log row ({exc})") from None
    bad = ~np.isin(out["dominant"], ["t", "r"])
    if bad.any():
        raise ValueError(f"{p}: 'dominant' must be 't' or 'r', got {out['dominant'][bad][0]!r}")
    return out


# --------------------------------------------------------------------------- thermo
_SKIP_PREFIXES = ("WARNING", "Fix halt condition", "For more information")


class ThermoParser:
    """Thermo rows of LAMMPS output, one line at a time: pyhidem's one reader
    of thermo output (:func:`parse_thermo` reads a log with it,
    :func:`pyhidem.runner.run` feeds it the screen output as it comes).

    The rules: a header is a line whose first word is the step column
    (``Step``) and whose last word is not a number; it names the columns and
    starts a block. A row is a line of one number per column. Inside a block,
    lines starting with ``WARNING``, ``Fix halt condition`` or ``For more
    information`` are skipped; any other line (``Loop time of ...``, an
    ``ERROR``, a blank line) ends the block. ``thermo_style multi`` and
    ``yaml`` are not read.

    Parameters
    ----------
    step_col : str
        Name of the step column (``Step`` is always recognised too).

    Attributes
    ----------
    columns : list of str or None
        The current block's header, None outside a block.
    blocks : int
        Headers seen so far.
    """

    def __init__(self, step_col: str = "Step"):
        self.step_col = step_col
        self.columns: list[str] | None = None
        self.blocks = 0

    def values(self, line: str) -> list[float] | None:
        """Feed one line; its numbers if it is a row of the current block,
        else None."""
        parts = line.split()
        if parts and parts[0] in (self.step_col, "Step") and not _is_number(parts[-1]):
            self.columns, self.blocks = parts, self.blocks + 1
            return None
        if self.columns is None or line.lstrip().startswith(_SKIP_PREFIXES):
            return None
        if len(parts) == len(self.columns):
            try:
                return [float(v) for v in parts]
            except ValueError:
                pass
        self.columns = None
        return None

    def feed(self, line: str) -> dict[str, float] | None:
        """Feed one line; a row (column name -> value) or None."""
        row = self.values(line)
        return None if row is None else dict(zip(self.columns, row))


def _is_number(word: str) -> bool:
    try:
        float(word)
    except ValueError:
        return False
    return True


def parse_thermo(text: str) -> list[dict[str, np.ndarray]]:
    """Thermo blocks of a LAMMPS log text, by the rules of :class:`ThermoParser`.

    Parameters
    ----------
    text : str
        Log contents.

    Returns
    -------
    list of dict of str to ndarray
        One dict per block, column name -> array (``Step`` int64, others
        float64; nan/inf kept). Units are those of the deck (SI for pyhidem).
    """
    if not isinstance(text, str):
        raise ValueError(f"text must be str, got {type(text).__name__}")
    parser = ThermoParser()
    found: list[tuple[list[str], list[list[float]]]] = []
    for line in text.splitlines():
        row = parser.values(line)
        if parser.blocks > len(found):
            found.append((parser.columns, []))
        if row is not None:
            found[-1][1].append(row)
    return [_thermo_block(cols, rows) for cols, rows in found]


def _thermo_block(cols: list[str], rows: list[list[float]]) -> dict[str, np.ndarray]:
    arr = np.array(rows, dtype=np.float64).reshape(-1, len(cols))
    block = {}
    for k, c in enumerate(cols):
        name, j = c, 2
        while name in block:  # repeated column names (rare) stay distinct
            name, j = f"{c}_{j}", j + 1
        block[name] = arr[:, k].astype(np.int64) if c == "Step" else arr[:, k].copy()
    return block


def read_thermo(path: PathLike) -> list[dict[str, np.ndarray]]:
    """Thermo blocks of a LAMMPS log file (see :func:`parse_thermo`)."""
    p = _check_path(path)
    return parse_thermo(p.read_text(errors="replace"))


def merge_thermo(blocks: Sequence[dict], columns: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """Join thermo blocks into one table.

    Blocks that hold all of ``columns`` are concatenated in order; a row whose
    ``Step`` is not larger than the last kept step (LAMMPS repeats the last
    row of a run as the first row of the next) is dropped.

    Parameters
    ----------
    blocks : sequence of dict
        From :func:`read_thermo`.
    columns : sequence of str, optional
        Columns wanted; default: those of the last block.

    Returns
    -------
    dict of str to ndarray
    """
    if not blocks:
        raise ValueError("blocks: no thermo blocks to merge")
    want = list(columns) if columns is not None else list(blocks[-1])
    if "Step" not in want:
        want = ["Step"] + want
    use = [b for b in blocks if all(c in b for c in want)]
    if not use:
        raise ValueError(f"columns: no thermo block has all of {want}")
    parts = {c: [] for c in want}
    last = None
    for b in use:
        keep = np.ones(len(b["Step"]), bool)
        if last is not None:
            keep &= b["Step"] > last
        # within a block steps increase; keep only the increasing part
        if keep.any():
            for c in want:
                parts[c].append(b[c][keep])
            last = b["Step"][keep][-1]
    return {c: np.concatenate(v) if v else np.zeros(0) for c, v in parts.items()}


# --------------------------------------------------------------------------- bonds
def _as_pairs(a, name: str) -> np.ndarray:
    arr = np.asarray(a)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must be an (M, 2) array of atom ids, got shape {arr.shape}")
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        if not np.all(arr == np.rint(arr)):
            raise ValueError(f"{name} must hold integer atom ids")
        arr = arr.astype(np.int64)
    return arr.astype(np.int64, copy=False)


def _pair_keys(pairs: np.ndarray, base: int) -> np.ndarray:
    lo = np.minimum(pairs[:, 0], pairs[:, 1])
    hi = np.maximum(pairs[:, 0], pairs[:, 1])
    return lo * base + hi


def intact_mask(bonds, breaks, step: int | None = None, time: float | None = None, strict: bool = False) -> np.ndarray:
    """Which bonds are intact: not in the break log up to ``step`` / ``time``.

    Parameters
    ----------
    bonds : (M, 2) array_like of int
        Atom-id pairs (1-based, as :func:`pyhidem.datafile.read_data` gives).
    breaks : structured ndarray or (K, 2) array_like of int
        From :func:`read_break_log` (fields ``step``, ``time``, ``tag_lo``,
        ``tag_hi``), or just broken id pairs (then ``step``/``time`` cannot
        be used).
    step : int, optional
        Count breaks with ``step <= step``.
    time : float, optional
        Count breaks with ``time <= time`` (s). At most one of step/time.
    strict : bool
        Raise if a counted break is not one of ``bonds``.

    Returns
    -------
    (M,) ndarray of bool
        True where the bond is intact. Pair order does not matter.
    """
    b = _as_pairs(bonds, "bonds")
    if step is not None and time is not None:
        raise ValueError("give step or time, not both")
    if isinstance(breaks, np.ndarray) and breaks.dtype.names is not None:
        for f in ("tag_lo", "tag_hi"):
            if f not in breaks.dtype.names:
                raise ValueError(f"breaks lacks the field {f!r}")
        sel = np.ones(len(breaks), bool)
        if step is not None:
            sel = breaks["step"] <= step
        elif time is not None:
            if not math.isfinite(time):
                raise ValueError(f"time must be finite (s), got {time!r}")
            sel = breaks["time"] <= time
        broken = np.column_stack([breaks["tag_lo"][sel], breaks["tag_hi"][sel]]).astype(np.int64)
    else:
        if step is not None or time is not None:
            raise ValueError("breaks: step/time need a break log with step and time fields")
        broken = _as_pairs(breaks, "breaks") if np.size(breaks) else np.zeros((0, 2), np.int64)
    if b.size and b.min() < 0:
        raise ValueError("bonds: atom ids must be >= 0")
    base = int(max(b.max() if b.size else 0, broken.max() if broken.size else 0)) + 1
    kb = _pair_keys(b, base)
    kx = _pair_keys(broken, base)
    if strict and kx.size:
        unknown = ~np.isin(kx, kb)
        if unknown.any():
            j = int(np.flatnonzero(unknown)[0])
            raise ValueError(
                f"breaks: {int(unknown.sum())} broken pairs are not in bonds "
                f"(first: {tuple(int(v) for v in broken[j])})"
            )
    return ~np.isin(kb, kx)


def intact_bonds(bonds, breaks, step: int | None = None, time: float | None = None, strict: bool = False) -> np.ndarray:
    """The intact bonds (rows of ``bonds``) after the breaks up to ``step``/``time``.

    See :func:`intact_mask` for the arguments. Returns an (M', 2) int64 array
    of atom-id pairs, in the order of ``bonds``.
    """
    b = _as_pairs(bonds, "bonds")
    return b[intact_mask(b, breaks, step=step, time=time, strict=strict)]


def bonds_at(
    data_path: PathLike, break_log: PathLike, step: int | None = None, time: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """All bonds of a data file and which are intact at ``step`` or ``time``.

    Parameters
    ----------
    data_path : str or Path
        The run's initial data file (``ice.data``).
    break_log : str or Path
        The run's ``breaks.txt``.
    step : int, optional
    time : float, optional
        Simulated time, s. Neither: after all logged breaks.

    Returns
    -------
    bonds : (M, 2) ndarray of int64
        Atom-id pairs of the data file.
    intact : (M,) ndarray of bool
    """
    from .datafile import read_data

    d = read_data(_check_path(data_path, "data_path"))
    br = read_break_log(_check_path(break_log, "break_log"))
    return d.bonds, intact_mask(d.bonds, br, step=step, time=time)
