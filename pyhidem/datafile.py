"""LAMMPS data files for FCC ice bodies (``atom_style bpm/sphere``).

:func:`write_data` writes an :class:`~pyhidem.lattice.IceBody` with an
``Atoms # bpm/sphere`` section (columns ``id mol type diameter density x y z``)
and a ``Bonds`` section (``id type atom1 atom2``); :func:`read_data` reads such
a file back into numpy arrays.

What goes in, and what does not
-------------------------------
* ``density`` is the *effective* density ``rho * 6/(pi sqrt2)``: LAMMPS sets a
  bpm/sphere particle's mass to ``density * pi/6 * diameter**3``, which then
  equals ``rho * d0**3/sqrt2``, the bulk mass each FCC particle stands for.
* Bonds broken from the start (porosity) are left out: ``read_data`` rejects
  bond type 0. Their number is written in the title line
  (``bonds_left_out=K bonds_full=M``) and returned as
  :attr:`DataFileInfo.n_bonds_left_out`, so damage can be counted against the
  full lattice.
* No ``Masses`` (bpm/sphere has per-particle masses), no ``Bond Coeffs`` (the
  deck sets them), no velocities (zero) and no orientations (LAMMPS data files
  hold none; quaternions are identity after ``read_data``).

Bonds per atom
--------------
``read_data`` counts the bonds of each atom in a first pass over the Bonds
section and sizes its per-atom bond arrays to the largest count (12 for FCC
with ``newton_bond off``, where both atoms store each bond; with
``newton_bond on`` an atom stores the bonds it is listed first in, also at
most 12). Nothing is needed for reading; ``extra_bond_per_atom`` and
``extra_special_per_atom`` write the header lines ``N extra bond per atom`` /
``N extra special per atom`` that reserve room for bonds created later in the
run (``create_bonds``, ``fix bond/create``).

Special lists: with LAMMPS's default weights ``read_data`` also builds 1-3 and
1-4 lists, which for a 12-bonded lattice are long (146 special neighbours per
interior atom, measured on a 15 x 15 x 10 m slab). ``special_bonds lj 0 1 1 coul 1 1 1`` (BPM's setting) before
``read_data`` leaves only the 1-2 list (12 per atom); ``lj 0 1 1`` alone does
not, as the coul weights stay 0.

Files written by LAMMPS: :func:`read_data` also reads what ``write_data``
writes in a run with ``bond_style hidem/beam`` -- the plugin's ``HidemBeams``
section (every beam, intact and broken, with its rest length and end frames)
and its header lines (:attr:`DataFile.beams`, :attr:`DataFile.breaks`).
:mod:`pyhidem.portable` turns a run's restart checkpoints into such files.

Ghost atoms: on more than one MPI rank the ghost cutoff (pair cutoff, or
``comm_modify cutoff``) must exceed the longest bond, about 1.2 d0 with the
largest perturbation; a deck with no pair style fails with "Bond atoms ...
missing" otherwise.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .lattice import IceBody

__all__ = ["DataFileInfo", "DataFile", "write_data", "read_data", "box_bounds"]

_CHUNK = 200_000


@dataclass
class DataFileInfo:
    """What :func:`write_data` wrote.

    Attributes
    ----------
    path : Path
    n_atoms, n_bonds : int
        Counts in the file.
    n_bonds_left_out : int
        Bonds broken from the start (not in the file).
    n_bonds_full : int
        ``n_bonds + n_bonds_left_out``.
    box : (3, 2) ndarray
        ``xlo xhi``, ``ylo yhi``, ``zlo zhi``, m.
    max_bonds_per_atom : int
        Largest number of (intact) bonds of one atom: what LAMMPS allocates per
        atom with ``newton_bond off``.
    extra_bond_per_atom, extra_special_per_atom : int
        The header's reserve for bonds created later (0: line not written).
    """

    path: Path
    n_atoms: int
    n_bonds: int
    n_bonds_left_out: int
    n_bonds_full: int
    box: np.ndarray
    max_bonds_per_atom: int
    extra_bond_per_atom: int = 0
    extra_special_per_atom: int = 0


@dataclass
class DataFile:
    """A data file read by :func:`read_data`.

    Attributes
    ----------
    title : str
        The first line.
    meta : dict
        ``key=value`` pairs of the title line (pyhidem writes ``d0``, ``rho``,
        ``bonds_full``, ``bonds_left_out`` ...), values as int/float/str.
    header : dict
        Header counts (``atoms``, ``bonds``, ``atom types``, ``bond types``,
        ``extra bond per atom`` ...).
    box : (3, 2) ndarray
    ids, mol, types : ndarray of int64
    diameter, density : ndarray
    positions : (N, 3) ndarray
    bond_ids, bond_types : ndarray of int64
    bonds : (M, 2) ndarray of int64
        Atom ids (1-based, as in the file).
    timestep : int or None
        The step of a file LAMMPS's ``write_data`` wrote (its first line).
    beams : (K, 2) ndarray of int64
        The beams of the plugin's ``HidemBeams`` section (atom1, the atom that
        stores the bond, and atom2), intact and broken; empty without it.
    beam_types : (K,) ndarray of int64
        Their bond types, 0 for a broken beam.
    rest_length : (K,) ndarray
        Their rest lengths L0 (m with ``units si``; 0: not formed yet).
    frames : (K, 2, 4) ndarray
        The reference frame of each beam at atom1's and at atom2's end, as unit
        quaternions (w, x, y, z) in the space frame; identity for broken beams.
    breaks : tuple of int or None
        Breaks so far (all, tension-dominated, rotation-dominated), from the
        ``hidem/beam breaks`` header line.
    """

    title: str
    meta: dict
    header: dict
    box: np.ndarray
    ids: np.ndarray
    mol: np.ndarray
    types: np.ndarray
    diameter: np.ndarray
    density: np.ndarray
    positions: np.ndarray
    bond_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    bond_types: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    bonds: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    timestep: int | None = None
    beams: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    beam_types: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    rest_length: np.ndarray = field(default_factory=lambda: np.zeros(0))
    frames: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 4)))
    breaks: tuple[int, int, int] | None = None

    @property
    def mass(self) -> np.ndarray:
        """Per-atom mass as LAMMPS computes it, ``density * pi/6 * diameter**3``."""
        return self.density * (math.pi / 6.0) * self.diameter**3

    @property
    def n_bonds_left_out(self) -> int:
        return int(self.meta.get("bonds_left_out", 0))


def box_bounds(body: IceBody, margin=None) -> np.ndarray:
    """Box around a body: its bulk bounds and all sphere surfaces, plus a margin.

    Parameters
    ----------
    body : IceBody
    margin : None, float, (3,) or (3, 2) array_like
        Space added outside, m: one value for all sides, one per axis, or one
        per side (``[[xlo, xhi], [ylo, yhi], [zlo, zhi]]`` margins). Default:
        ``d0`` on every side. Must be >= 0.

    Returns
    -------
    (3, 2) ndarray
    """
    m = body.d0 if margin is None else margin
    m = np.asarray(m, dtype=np.float64)
    if m.ndim == 0:
        m = np.full((3, 2), float(m))
    elif m.shape == (3,):
        m = np.repeat(m[:, None], 2, axis=1)
    elif m.shape != (3, 2):
        raise ValueError(f"margin must be a number, 3 numbers or a (3, 2) array, got shape {m.shape}")
    if not (np.all(np.isfinite(m)) and np.all(m >= 0.0)):
        raise ValueError(f"margin must be finite and >= 0 m, got {margin!r}")
    r = 0.5 * body.d0
    lo = np.minimum(body.bounds[:, 0], body.positions.min(axis=0) - r)
    hi = np.maximum(body.bounds[:, 1], body.positions.max(axis=0) + r)
    return np.column_stack([lo - m[:, 0], hi + m[:, 1]])


def _fmt_float(v: float) -> str:
    return repr(float(v))


def _title(body: IceBody, title: str | None) -> str:
    from . import __version__

    meta = {
        "kind": body.info.get("kind", "body"),
        "d0": _fmt_float(body.d0),
        "rho": _fmt_float(body.rho),
        "rho_eff": _fmt_float(body.density_eff),
        "particle_mass": _fmt_float(body.particle_mass),
        "bonds_full": body.n_bonds_full,
        "bonds_left_out": body.n_bonds_broken,
        "porosity": _fmt_float(body.info.get("porosity", 0.0)),
        "perturbation": _fmt_float(body.info.get("perturbation", 0.0)),
        "seed": body.info.get("seed", 0),
        # particles the porosity cut loose from the body, left out (pyhidem.lattice)
        "particles_detached": body.info.get("particles_detached", 0),
    }
    head = title.replace("\n", " ").strip() if title else f"pyhidem {__version__} FCC ice, atom_style bpm/sphere"
    return head + " | " + " ".join(f"{k}={v}" for k, v in meta.items())


def write_data(
    path,
    body: IceBody,
    *,
    margin=None,
    box=None,
    mol=1,
    atom_type: int = 1,
    bond_type: int = 1,
    n_atom_types: int | None = None,
    n_bond_types: int | None = None,
    extra_bond_per_atom: int = 0,
    extra_special_per_atom: int = 0,
    title: str | None = None,
    chunk: int = _CHUNK,
    diameter: float | None = None,
) -> DataFileInfo:
    """Write ``body`` as a LAMMPS data file for ``atom_style bpm/sphere``.

    Parameters
    ----------
    path : str or Path
    body : IceBody
        From :meth:`pyhidem.lattice.Slab.build` or
        :meth:`pyhidem.lattice.RasterBody.build`.
    margin : None, float, (3,) or (3, 2) array_like
        Space between the ice and the box so that the ice can move, m (see
        :func:`box_bounds`; default d0). Ignored when ``box`` is given.
    box : (3, 2) array_like or None
        Explicit box bounds; every particle centre must lie inside.
    mol : int or (N,) array_like
        Molecule id(s) (bpm/sphere's ``mol`` column; e.g. a body id).
    atom_type : int
        Type of every atom, >= 1.
    bond_type : int or (n_bonds,) array_like of int
        Type of every bond, or one per bond (e.g. strength classes), >= 1.
    n_atom_types, n_bond_types : int or None
        Numbers of types in the header (default: ``atom_type``, ``bond_type``);
        more room for types the deck adds later.
    extra_bond_per_atom, extra_special_per_atom : int
        Written as ``N extra bond per atom`` / ``N extra special per atom``
        when > 0 (room for bonds created after ``read_data``; not needed for
        the bonds in the file, see the module notes).
    title : str or None
        Start of the first line; pyhidem's ``key=value`` record follows it.
    chunk : int
        Lines formatted per write.
    diameter : float or None
        Sphere diameter written for every particle, m (default ``d0``): the
        radius contacts and buoyancy see. A perturbed lattice has nearest pairs
        closer than d0; a diameter of ``d0 (1 - 2 perturbation)`` keeps them
        from touching at the start. The density column is set so that the mass
        stays ``rho d0^3/sqrt(2)`` whatever the diameter.

    Returns
    -------
    DataFileInfo
    """
    path = Path(path)
    if not isinstance(body, IceBody):
        raise TypeError(f"body must be an IceBody, got {type(body).__name__}")
    bond_type_arr, n_atom_types, n_bond_types = _check_types(body, atom_type, bond_type, n_atom_types, n_bond_types)
    _check_counts(extra_bond_per_atom, extra_special_per_atom, chunk)
    chunk = int(chunk)
    pos = np.ascontiguousarray(body.positions, dtype=np.float64)
    n = pos.shape[0]
    bx = _data_box(body, pos, margin, box)
    mol_arr, mol_const = _mol_column(mol, n)
    bonds = np.asarray(body.bonds, dtype=np.int64)
    nb = bonds.shape[0]
    max_bpa = int(np.bincount(bonds.ravel(), minlength=n).max()) if nb else 0
    diam, dens = _sphere_columns(body, diameter)
    head = _header_lines(
        body, title, n, nb, n_atom_types, n_bond_types, extra_bond_per_atom, extra_special_per_atom, bx
    )
    with open(path, "w", buffering=1 << 22) as f:
        f.write("\n".join(head))
        _write_atoms(f, pos, mol_arr, mol_const, atom_type, diam, dens, chunk)
        if nb:
            _write_bonds(f, bonds, bond_type, bond_type_arr, chunk)
    return DataFileInfo(
        path=path,
        n_atoms=n,
        n_bonds=nb,
        n_bonds_left_out=body.n_bonds_broken,
        n_bonds_full=body.n_bonds_full,
        box=bx,
        max_bonds_per_atom=max_bpa,
        extra_bond_per_atom=int(extra_bond_per_atom),
        extra_special_per_atom=int(extra_special_per_atom),
    )


def _check_types(body: IceBody, atom_type, bond_type, n_atom_types, n_bond_types):
    """Check the types; return (per-bond types or None, n_atom_types, n_bond_types)."""
    bond_type_arr = None
    if np.ndim(bond_type) == 1:
        bond_type_arr = np.asarray(bond_type)
        if (
            bond_type_arr.shape != (len(body.bonds),)
            or not np.issubdtype(bond_type_arr.dtype, np.integer)
            or (bond_type_arr.size and bond_type_arr.min() < 1)
        ):
            raise ValueError(
                f"bond_type must be one integer >= 1 or one per bond ({len(body.bonds)}), "
                f"got an array of shape {bond_type_arr.shape} and dtype {bond_type_arr.dtype}"
            )
        bond_type_max = int(bond_type_arr.max()) if bond_type_arr.size else 1
    else:
        bond_type_max = bond_type
    for name, v in (("atom_type", atom_type), ("bond_type", bond_type_max)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
    n_atom_types = atom_type if n_atom_types is None else n_atom_types
    n_bond_types = bond_type_max if n_bond_types is None else n_bond_types
    if n_atom_types < atom_type:
        raise ValueError(f"n_atom_types must be >= atom_type = {atom_type}, got {n_atom_types}")
    if n_bond_types < bond_type_max:
        raise ValueError(f"n_bond_types must be >= bond_type = {bond_type_max}, got {n_bond_types}")
    return bond_type_arr, n_atom_types, n_bond_types


def _check_counts(extra_bond_per_atom, extra_special_per_atom, chunk) -> None:
    """Check the header's extra-per-atom reserves (>= 0) and the chunk size (>= 1)."""
    for name, v in (("extra_bond_per_atom", extra_bond_per_atom), ("extra_special_per_atom", extra_special_per_atom)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise ValueError(f"{name} must be an integer >= 0, got {v!r}")
    if int(chunk) < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk!r}")


def _data_box(body: IceBody, pos: np.ndarray, margin, box) -> np.ndarray:
    """The (3, 2) box: :func:`box_bounds` of ``margin``, or ``box`` checked to hold all centres."""
    if box is None:
        return box_bounds(body, margin)
    bx = np.asarray(box, dtype=np.float64)
    if bx.shape != (3, 2) or not np.all(np.isfinite(bx)) or np.any(bx[:, 1] <= bx[:, 0]):
        raise ValueError(f"box must be finite [[xlo, xhi], [ylo, yhi], [zlo, zhi]] with lo < hi, got {box!r}")
    outside = np.any((pos < bx[:, 0]) | (pos >= bx[:, 1]), axis=1)
    if outside.any():
        raise ValueError(
            f"box must contain every particle centre: {int(outside.sum())} of {pos.shape[0]} are outside {bx.tolist()}"
        )
    return bx


def _mol_column(mol, n: int):
    """The molecule ids as (per-particle array, None) or (None, one integer for all)."""
    mol_arr = np.asarray(mol)
    if mol_arr.ndim == 0:
        return None, int(mol)
    if mol_arr.shape != (n,):
        raise ValueError(f"mol must be one integer or one per particle ({n}), got shape {mol_arr.shape}")
    return mol_arr, None


def _sphere_columns(body: IceBody, diameter):
    """The diameter and density columns as text; the density keeps the mass ``rho d0^3/sqrt(2)``."""
    if diameter is None:
        diameter = body.d0
    if not (np.isfinite(diameter) and 0.0 < diameter <= 1.5 * body.d0):
        raise ValueError(f"diameter must be in (0, 1.5 d0] = (0, {1.5 * body.d0}], got {diameter!r}")
    diam = _fmt_float(float(diameter))
    dens = _fmt_float(body.particle_mass / (math.pi / 6.0 * float(diameter) ** 3))
    return diam, dens


def _header_lines(
    body: IceBody,
    title,
    n: int,
    nb: int,
    n_atom_types,
    n_bond_types,
    extra_bond_per_atom,
    extra_special_per_atom,
    bx: np.ndarray,
) -> list[str]:
    """Title, counts, box and the ``Atoms`` keyword: the lines before the first atom."""
    lines = [
        _title(body, title),
        "",
        f"{n} atoms",
        f"{n_atom_types} atom types",
        f"{nb} bonds",
        f"{n_bond_types} bond types",
    ]
    if extra_bond_per_atom:
        lines.append(f"{int(extra_bond_per_atom)} extra bond per atom")
    if extra_special_per_atom:
        lines.append(f"{int(extra_special_per_atom)} extra special per atom")
    lines.append("")
    for (lo, hi), ax in zip(bx, "xyz"):
        lines.append(f"{float(lo)!r} {float(hi)!r} {ax}lo {ax}hi")
    lines += ["", "Atoms # bpm/sphere", "", ""]
    return lines


def _write_atoms(f, pos: np.ndarray, mol_arr, mol_const, atom_type, diam: str, dens: str, chunk: int) -> None:
    """Write the ``Atoms`` rows ``id mol type diameter density x y z``, ``chunk`` rows per write."""
    n = pos.shape[0]
    ids = np.arange(1, n + 1, dtype=np.float64)
    for s in range(0, n, chunk):
        e = min(n, s + chunk)
        m = e - s
        if mol_arr is None:
            # "%d" of a float prints the integer; "%r" is the shortest
            # round-trip repr of a double
            fmt = f"%d {mol_const} {atom_type} {diam} {dens} %r %r %r\n" * m
            vals = np.column_stack([ids[s:e], pos[s:e]])
        else:
            fmt = f"%d %d {atom_type} {diam} {dens} %r %r %r\n" * m
            vals = np.column_stack([ids[s:e], mol_arr[s:e].astype(np.float64), pos[s:e]])
        f.write(fmt % tuple(vals.ravel().tolist()))


def _write_bonds(f, bonds: np.ndarray, bond_type, bond_type_arr, chunk: int) -> None:
    """Write the ``Bonds`` section (``id type atom1 atom2``, 1-based), ``chunk`` rows per write."""
    nb = bonds.shape[0]
    f.write("\nBonds\n\n")
    for s in range(0, nb, chunk):
        e = min(nb, s + chunk)
        m = e - s
        if bond_type_arr is None:
            vals = np.empty((m, 3), np.int64)
            vals[:, 0] = np.arange(s + 1, e + 1)
            vals[:, 1:] = bonds[s:e] + 1
            f.write((f"%d {bond_type} %d %d\n" * m) % tuple(vals.ravel().tolist()))
        else:
            vals = np.empty((m, 4), np.int64)
            vals[:, 0] = np.arange(s + 1, e + 1)
            vals[:, 1] = bond_type_arr[s:e]
            vals[:, 2:] = bonds[s:e] + 1
            f.write(("%d %d %d %d\n" * m) % tuple(vals.ravel().tolist()))


# --------------------------------------------------------------------------
# reading

_HEADER_KEYS = (
    "atoms",
    "bonds",
    "angles",
    "dihedrals",
    "impropers",
    "atom types",
    "bond types",
    "angle types",
    "dihedral types",
    "improper types",
    "extra bond per atom",
    "extra angle per atom",
    "extra dihedral per atom",
    "extra improper per atom",
    "extra special per atom",
    "ellipsoids",
    "lines",
    "triangles",
    "bodies",
    "hidem/beam beams",
)
_SECTIONS = (
    "Atoms",
    "Velocities",
    "Masses",
    "Bonds",
    "Angles",
    "Dihedrals",
    "Impropers",
    "Pair Coeffs",
    "PairIJ Coeffs",
    "Bond Coeffs",
    "Angle Coeffs",
    "Dihedral Coeffs",
    "Improper Coeffs",
    "BondBond Coeffs",
    "BondAngle Coeffs",
    "MiddleBondTorsion Coeffs",
    "EndBondTorsion Coeffs",
    "AngleTorsion Coeffs",
    "AngleAngleTorsion Coeffs",
    "BondBond13 Coeffs",
    "AngleAngle Coeffs",
    "Ellipsoids",
    "Lines",
    "Triangles",
    "Bodies",
    "HidemBeams",
)


def _parse_value(v: str):
    for t in (int, float):
        try:
            return t(v)
        except ValueError:
            pass
    return v


def _numbers(text: str, ncol: int, dtype) -> np.ndarray:
    if "#" in text:
        text = "\n".join(line.split("#", 1)[0] for line in text.splitlines())
    arr = np.fromstring(text, dtype=dtype, sep=" ")
    if arr.size % ncol:
        raise ValueError(f"section has {arr.size} numbers, not a multiple of {ncol} columns")
    return arr.reshape(-1, ncol)


def read_data(path) -> DataFile:
    """Read a bpm/sphere data file (as written by :func:`write_data`).

    Reads the title, header counts, box, ``Atoms`` (``id mol type diameter
    density x y z``, optional image flags ignored) and ``Bonds``; other
    sections are skipped. Atoms and bonds are returned in file order.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    DataFile
    """
    text = Path(path).read_text()
    # split at section keywords standing alone on a line (optionally "# style")
    names = "|".join(re.escape(s) for s in _SECTIONS)
    parts = re.split(rf"^[ \t]*({names})[ \t]*(?:#[^\n]*)?$", text, flags=re.M)
    head, sections = parts[0], dict(zip(parts[1::2], parts[2::2]))
    title, _, rest = head.partition("\n")
    meta = {k: _parse_value(v) for k, v in re.findall(r"(\w+)=(\S+)", title)}
    header, box, breaks = {}, np.zeros((3, 2)), None
    step = re.search(r"\btimestep = (\d+)", title)
    for line in rest.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        tok = line.split()
        if tok[3:] == ["hidem/beam", "breaks"]:
            breaks = tuple(int(t) for t in tok[:3])
            continue
        for ax, axis in enumerate("xyz"):
            if tok[2:4] == [f"{axis}lo", f"{axis}hi"]:
                box[ax] = float(tok[0]), float(tok[1])
                break
        else:
            key = " ".join(tok[1:])
            if key in _HEADER_KEYS:
                header[key] = int(tok[0])
    n = header.get("atoms", 0)
    atoms = np.zeros((0, 8))
    if n:
        if "Atoms" not in sections:
            raise ValueError(f"{path}: header says {n} atoms but there is no Atoms section")
        body = sections["Atoms"].strip()
        ncol = len(body.split("\n", 1)[0].split("#", 1)[0].split())
        if ncol not in (8, 11):
            raise ValueError(
                f"{path}: Atoms lines have {ncol} columns; bpm/sphere has "
                f"8 (id mol type diameter density x y z) or 11 (with images)"
            )
        atoms = _numbers(body, ncol, np.float64)[:, :8]
        if atoms.shape[0] != n:
            raise ValueError(f"{path}: {atoms.shape[0]} Atoms lines, header says {n}")
    out = DataFile(
        title=title.strip(),
        meta=meta,
        header=header,
        box=box,
        ids=atoms[:, 0].astype(np.int64),
        mol=atoms[:, 1].astype(np.int64),
        types=atoms[:, 2].astype(np.int64),
        diameter=atoms[:, 3].copy(),
        density=atoms[:, 4].copy(),
        positions=atoms[:, 5:8].copy(),
    )
    nb = header.get("bonds", 0)
    if nb:
        if "Bonds" not in sections:
            raise ValueError(f"{path}: header says {nb} bonds but there is no Bonds section")
        b = _numbers(sections["Bonds"].strip(), 4, np.int64)
        if b.shape[0] != nb:
            raise ValueError(f"{path}: {b.shape[0]} Bonds lines, header says {nb}")
        out.bond_ids, out.bond_types, out.bonds = b[:, 0].copy(), b[:, 1].copy(), b[:, 2:4].copy()
    out.timestep = int(step.group(1)) if step else None
    out.breaks = breaks
    _read_beams(out, header, sections, path)
    return out


def _read_beams(out: DataFile, header: dict, sections: dict, path) -> None:
    """The plugin's ``HidemBeams`` section (written by LAMMPS's ``write_data``
    with bond_style hidem/beam, see its doc page) into ``out``."""
    nb = header.get("hidem/beam beams", 0)
    if not nb:
        return
    if "HidemBeams" not in sections:
        raise ValueError(f"{path}: header says {nb} hidem/beam beams but there is no HidemBeams section")
    b = _numbers(sections["HidemBeams"].strip(), 12, np.float64)
    if b.shape[0] != nb:
        raise ValueError(f"{path}: {b.shape[0]} HidemBeams lines, header says {nb}")
    out.beams = b[:, 0:2].astype(np.int64)
    out.beam_types = b[:, 2].astype(np.int64)
    out.rest_length = b[:, 3].copy()
    out.frames = b[:, 4:12].reshape(-1, 2, 4).copy()
