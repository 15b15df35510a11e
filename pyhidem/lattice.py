"""FCC particle ice bodies and their nearest-neighbour bonds (SI units).

A body is a set of equal spheres of diameter ``d0`` on a face-centred cubic
lattice whose nearest-neighbour distance is ``d0`` (cubic lattice constant
``a = sqrt(2) d0``), with the cube axes along x, y (horizontal) and z
(vertical). Every nearest-neighbour pair is joined by a bond; each interior
particle has 12.

Volume and mass
---------------
The lattice is built on a grid of cubic cells of side ``h = a/2 = d0/sqrt(2)``;
a site sits at the centre of every cell ``(i, j, k)`` with ``i + j + k`` even,
so each particle stands for two cells, ``2 h^3 = d0^3/sqrt(2)``. A body's bulk
volume is ``n_particles * d0^3/sqrt(2)`` and its mass ``rho`` times that: each
particle's mass is ``rho * d0^3/sqrt(2)`` (not the sphere volume, which is
26 % smaller). For a slab the cells tile the box exactly, so its base is at
``z_offset`` and its top at ``z_offset + n_layers * h``; sphere surfaces stand
out of it by ``d0/2 - h/2 = 0.146 d0``.

A slab may also be laid ``orientation="diagonal"``: the same lattice turned
45 degrees about z (x along the cube's [110], y along [1-10]). Its layers are
then square grids of side ``d0``, alternately shifted by half a diagonal, so
each particle has 2 neighbours along x, 2 along y and 8 in the layers above and
below (in the ``cube`` orientation 4 neighbours have no y component at all, 4
no x and 4 no z). A grid of cells ``d0/2 x d0/2 x h`` holds a site in every cell
``(u, v, k)`` with ``u, v, k`` all even or all odd: one cell in four, the same
``d0^3/sqrt(2)`` per particle (to within ``(nx + ny + n_layers)/4`` particles
in a slab, whose cell counts along x and y are odd).

Two bodies:

* :class:`Slab` -- a rectangular slab (sea ice);
* :class:`RasterBody` -- a body of varying thickness between a base and a
  surface elevation given on a regular x/y grid (ice shelf).

Both take a random ``perturbation`` of positions and a ``porosity``, the
fraction of bonds broken from the start (HiDEM's way of seeding diffuse
damage). ``build()`` returns an :class:`IceBody` with positions, intact bonds
and the count of bonds left out, which :func:`pyhidem.datafile.write_data`
writes as a LAMMPS data file.

Example
-------
>>> from pyhidem.lattice import Slab
>>> body = Slab(lx=20.0, ly=10.0, thickness=3.0, d0=1.0).build()
>>> body.n_particles, body.n_bonds
(784, 3630)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.interpolate import RegularGridInterpolator
from scipy.spatial import cKDTree

__all__ = [
    "SQRT2",
    "MAX_PERTURBATION",
    "BOND_CUTOFF",
    "particle_volume",
    "effective_density",
    "IceBody",
    "ORIENTATIONS",
    "Slab",
    "RasterBody",
    "fcc_bonds",
    "perturb",
    "break_bonds",
    "connected_body",
]

SQRT2 = math.sqrt(2.0)

#: Largest allowed ``perturbation`` (fraction of d0, exclusive): with every
#: particle moved by at most ``p d0`` a nearest pair is at most ``(1 + 2p) d0``
#: apart and a second-nearest pair at least ``(sqrt2 - 2p) d0``; the two ranges
#: stay apart only while ``p < (sqrt2 - 1)/4``.
MAX_PERTURBATION = (SQRT2 - 1.0) / 4.0

#: Bond search radius as a fraction of d0: midway between the nearest (1) and
#: the second-nearest (sqrt 2) neighbour distance, so that it separates the two
#: for every allowed perturbation.
BOND_CUTOFF = (1.0 + SQRT2) / 2.0

#: how a :class:`Slab`'s lattice is laid: ``cube`` (the cube axes along x, y, z) or
#: ``diagonal`` (turned 45 degrees about z: nearest neighbours along x and y)
ORIENTATIONS = ("cube", "diagonal")


def particle_volume(d0: float) -> float:
    """Bulk volume one FCC particle stands for, ``d0**3 / sqrt(2)`` (m^3)."""
    return d0**3 / SQRT2


def effective_density(rho: float) -> float:
    """Density to give a sphere so its mass is ``rho * d0**3/sqrt(2)``.

    LAMMPS computes a bpm/sphere particle's mass as ``density * pi/6 * d0**3``;
    the effective density is ``rho * (d0**3/sqrt2) / (pi d0**3/6)
    = rho * 6/(pi sqrt2)`` (about 1.35 rho), independent of d0.
    """
    return rho * 6.0 / (math.pi * SQRT2)


# --------------------------------------------------------------------------
# validation helpers


def _check_positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def _check_finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _check_common(obj) -> None:
    obj.d0 = _check_positive("d0", obj.d0)
    obj.rho = _check_positive("rho", obj.rho)
    p = _check_finite("perturbation", obj.perturbation)
    if not (0.0 <= p < MAX_PERTURBATION):
        raise ValueError(
            f"perturbation must be in [0, {MAX_PERTURBATION:.6f}) (fraction of d0; larger "
            f"displacements mix nearest and second-nearest neighbours, so the 12-neighbour "
            f"bonding is no longer defined), got {obj.perturbation!r}"
        )
    obj.perturbation = p
    q = _check_finite("porosity", obj.porosity)
    if not (0.0 <= q < 1.0):
        raise ValueError(f"porosity must be in [0, 1) (fraction of bonds broken from the start), got {obj.porosity!r}")
    obj.porosity = q
    if isinstance(obj.seed, bool) or not isinstance(obj.seed, (int, np.integer)) or obj.seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {obj.seed!r}")


# --------------------------------------------------------------------------
# building blocks


def _columns_to_sites(ci: np.ndarray, cj: np.ndarray, klo: np.ndarray, khi: np.ndarray):
    """Cell indices ``(i, j, k)`` of the FCC sites in columns ``(ci, cj)`` with
    ``klo <= k < khi`` and ``i + j + k`` even. Vectorised over columns."""
    ci = np.asarray(ci, np.int64)
    cj = np.asarray(cj, np.int64)
    klo = np.asarray(klo, np.int64)
    khi = np.maximum(np.asarray(khi, np.int64), klo)
    # first k >= klo of the right parity
    kfirst = klo + ((ci + cj + klo) & 1)
    count = np.maximum((khi - kfirst + 1) // 2, 0)
    total = int(count.sum())
    col = np.repeat(np.arange(ci.size), count)
    start = np.cumsum(count) - count
    rank = np.arange(total, dtype=np.int64) - np.repeat(start, count)
    k = kfirst[col] + 2 * rank
    return ci[col], cj[col], k


def fcc_bonds(positions: np.ndarray, d0: float) -> np.ndarray:
    """Nearest-neighbour pairs of an FCC set of points.

    Parameters
    ----------
    positions : (N, 3) ndarray
        Particle centres, m (perturbed or not, within :data:`MAX_PERTURBATION`).
    d0 : float
        Nearest-neighbour distance of the unperturbed lattice, m.

    Returns
    -------
    (M, 2) ndarray of int64
        Pairs ``(i, j)`` with ``i < j``, 0-based indices into ``positions``,
        sorted by ``i`` then ``j``; found with :class:`scipy.spatial.cKDTree`
        within ``BOND_CUTOFF * d0``.
    """
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"positions must have shape (N, 3), got {pos.shape}")
    if pos.shape[0] < 2:
        return np.zeros((0, 2), np.int64)
    tree = cKDTree(pos, balanced_tree=False, compact_nodes=False)
    pairs = tree.query_pairs(BOND_CUTOFF * d0, output_type="ndarray").astype(np.int64)
    if pairs.size == 0:
        return np.zeros((0, 2), np.int64)
    pairs.sort(axis=1)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[order]


def perturb(positions: np.ndarray, amplitude: float, rng: np.random.Generator) -> np.ndarray:
    """Move every point by a random vector drawn uniformly from a ball of
    radius ``amplitude`` (m). Returns a new array."""
    pos = np.array(positions, dtype=np.float64, copy=True)
    if amplitude <= 0.0 or pos.shape[0] == 0:
        return pos
    n = pos.shape[0]
    direction = rng.standard_normal((n, 3))
    norm = np.linalg.norm(direction, axis=1)
    norm[norm == 0.0] = 1.0
    radius = amplitude * rng.random(n) ** (1.0 / 3.0)
    pos += direction * (radius / norm)[:, None]
    return pos


def break_bonds(bonds: np.ndarray, porosity: float, rng: np.random.Generator):
    """Split ``bonds`` into intact and broken ones.

    Exactly ``round(porosity * len(bonds))`` bonds, drawn at random without
    replacement, are broken.

    Returns
    -------
    intact, broken : ndarray
        Two (., 2) arrays; both keep the order of ``bonds``.
    """
    m = bonds.shape[0]
    n_broken = int(round(porosity * m))
    if n_broken == 0:
        return bonds, bonds[:0]
    mask = np.zeros(m, bool)
    mask[rng.choice(m, size=n_broken, replace=False)] = True
    return bonds[~mask], bonds[mask]


# --------------------------------------------------------------------------
# the result


@dataclass(eq=False)
class IceBody:
    """Particles and bonds of an FCC ice body, ready for a data file.

    Attributes
    ----------
    positions : (N, 3) ndarray
        Particle centres, m.
    bonds : (M, 2) ndarray of int64
        Intact bonds as 0-based particle index pairs ``i < j``.
    broken_bonds : (K, 2) ndarray of int64
        Bonds broken from the start (porosity); not written to data files.
    d0 : float
        Particle diameter = nearest-neighbour distance, m.
    rho : float
        Bulk ice density, kg/m^3.
    bounds : (3, 2) ndarray
        Lower/upper x, y, z of the bulk volume the body represents, m (the
        cells of the lattice; sphere surfaces stand out by up to 0.146 d0).
    info : dict
        The parameters the body was built from and derived numbers.
    """

    positions: np.ndarray
    bonds: np.ndarray
    broken_bonds: np.ndarray
    d0: float
    rho: float
    bounds: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def n_particles(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_bonds(self) -> int:
        """Intact bonds (the ones a data file holds)."""
        return int(self.bonds.shape[0])

    @property
    def n_bonds_broken(self) -> int:
        """Bonds broken from the start and left out of the data file."""
        return int(self.broken_bonds.shape[0])

    @property
    def n_bonds_full(self) -> int:
        """All nearest-neighbour bonds of the lattice, broken or not."""
        return self.n_bonds + self.n_bonds_broken

    @property
    def damage(self) -> float:
        """Fraction of bonds still intact, ``n_bonds / n_bonds_full`` (1 = intact)."""
        return self.n_bonds / self.n_bonds_full if self.n_bonds_full else 1.0

    @property
    def particle_mass(self) -> float:
        """``rho * d0**3/sqrt(2)``, kg."""
        return self.rho * particle_volume(self.d0)

    @property
    def density_eff(self) -> float:
        """The density to give LAMMPS's spheres (see :func:`effective_density`)."""
        return effective_density(self.rho)

    @property
    def volume(self) -> float:
        """Bulk volume, ``n_particles * d0**3/sqrt(2)``, m^3."""
        return self.n_particles * particle_volume(self.d0)

    @property
    def total_mass(self) -> float:
        return self.n_particles * self.particle_mass

    def bonds_per_particle(self, include_broken: bool = False) -> np.ndarray:
        """Number of bonds of each particle (intact ones unless ``include_broken``)."""
        b = self.bonds if not include_broken else np.concatenate([self.bonds, self.broken_bonds])
        return np.bincount(b.ravel(), minlength=self.n_particles)

    def connected(self) -> "IceBody":
        """The body without the particles its porosity cut loose: the largest
        set of particles its intact bonds hold together (:func:`connected_body`),
        renumbered, with the bonds among them; ``info["particles_detached"]``
        counts the particles left out."""
        keep = connected_body(self.n_particles, self.bonds)
        info = dict(self.info, particles_detached=int((~keep).sum()))
        if keep.all():
            return replace(self, info=info)
        new = np.cumsum(keep) - 1

        def among(b):
            return new[b[keep[b[:, 0]] & keep[b[:, 1]]]].astype(np.int64)

        return replace(
            self,
            positions=self.positions[keep],
            bonds=among(self.bonds),
            broken_bonds=among(self.broken_bonds),
            info=info,
        )


def connected_body(n: int, bonds: np.ndarray) -> np.ndarray:
    """The particles (a bool mask over ``n``) of the largest set that the
    ``bonds`` hold together; the rest are loose grains or clusters."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if len(bonds) == 0:
        return np.ones(n, bool)  # nothing holds any particle to another: no body to keep
    graph = coo_matrix((np.ones(len(bonds)), (bonds[:, 0], bonds[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    return label == np.bincount(label).argmax()


def _finish(positions, d0, rho, perturbation, porosity, seed, bounds, info):
    rng_perturb, rng_pores = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    pos = perturb(positions, perturbation * d0, rng_perturb)
    bonds = fcc_bonds(pos, d0)
    intact, broken = break_bonds(bonds, porosity, rng_pores)
    info = dict(info)
    info.update(perturbation=perturbation, porosity=porosity, seed=int(seed))
    return IceBody(
        positions=pos, bonds=intact, broken_bonds=broken, d0=d0, rho=rho, bounds=np.asarray(bounds, float), info=info
    )


# --------------------------------------------------------------------------
# bodies


@dataclass
class Slab:
    """A rectangular FCC slab (sea ice).

    The slab fills ``[x0, x0 + lx'] x [y0, y0 + ly'] x [z_offset, z_offset + t']``
    with ``lx' = nx h``, ``ly' = ny h``, ``t' = n_layers h`` (``h = d0/sqrt2``,
    ``nx = round(lx/h)`` etc., at least 2 each): the requested sizes rounded to
    whole lattice cells, so that volume and mass are exact (see
    :attr:`lx_eff` ...).

    Parameters
    ----------
    lx, ly : float
        Horizontal extent, m; each >= d0.
    thickness : float
        Vertical extent, m; >= d0 (two layers at least).
    d0 : float
        Particle diameter = nearest-neighbour distance, m; > 0.
    rho : float
        Bulk ice density, kg/m^3; > 0.
    perturbation : float
        Largest random displacement of a particle as a fraction of d0,
        in ``[0, MAX_PERTURBATION)`` = ``[0, 0.1036)``; displacements are
        uniform in a ball.
    porosity : float
        Fraction of bonds broken from the start, in ``[0, 1)``.
    seed : int
        Random seed for perturbation and porosity (>= 0).
    z_offset : float
        z of the slab's base, m (the deck writer floats it later).
    x0, y0 : float
        Lower x and y of the slab, m.
    orientation : {'cube', 'diagonal'}
        The lattice's axes (:data:`ORIENTATIONS`): ``cube`` along x, y, z
        (cells ``h`` wide in x and y); ``diagonal`` turned 45 degrees about z
        (cells ``d0/2`` wide, their counts rounded to odd numbers: then both x
        faces, and both y faces, hold the rows of the same layers, and the slab
        floats level; with even counts one face held the even layers, the other
        the odd ones, and it floated tilted by 0.01 rad. The sites fill the
        cells' box to within ``(nx + ny + n_layers)/4`` particles, 0.6 % of the
        demo scene's 4,228: the rows on the faces).
    """

    lx: float
    ly: float
    thickness: float
    d0: float
    rho: float = 917.0
    perturbation: float = 0.0
    porosity: float = 0.0
    seed: int = 0
    z_offset: float = 0.0
    x0: float = 0.0
    y0: float = 0.0
    orientation: str = "cube"

    def __post_init__(self):
        _check_common(self)
        if self.orientation not in ORIENTATIONS:
            raise ValueError(f"orientation must be one of {list(ORIENTATIONS)}, got {self.orientation!r}")
        for name in ("lx", "ly", "thickness"):
            v = _check_finite(name, getattr(self, name))
            if v < self.d0:
                raise ValueError(
                    f"{name} must be >= d0 = {self.d0!r} m (at least one particle across), got {getattr(self, name)!r}"
                )
            setattr(self, name, v)
        for name in ("z_offset", "x0", "y0"):
            setattr(self, name, _check_finite(name, getattr(self, name)))

    @property
    def h(self) -> float:
        """Cell side d0/sqrt(2), m (also the layer spacing)."""
        return self.d0 / SQRT2

    @property
    def cell_xy(self) -> float:
        """Horizontal cell side, m: ``h`` (cube) or ``d0/2`` (diagonal)."""
        return self.h if self.orientation == "cube" else 0.5 * self.d0

    @property
    def cells(self) -> tuple[int, int, int]:
        """Number of cells ``(nx, ny, n_layers)`` along x, y, z."""
        nz = max(2, int(round(self.thickness / self.h)))
        if self.orientation == "cube":
            nx, ny = (max(2, int(round(v / self.h))) for v in (self.lx, self.ly))
        else:
            nx, ny = (max(3, 2 * int(round((v / self.cell_xy - 1.0) / 2.0)) + 1) for v in (self.lx, self.ly))
        return nx, ny, nz

    @property
    def face_margin(self) -> float:
        """Depth from an x or y face, m, that holds the outer row of every layer:
        one row (half the row spacing ``h``, cube), or the two outer rows of cells
        ``d0/2`` apart, which take turns by layer (diagonal)."""
        return 0.5 * self.h if self.orientation == "cube" else 1.5 * self.cell_xy

    @property
    def n_layers(self) -> int:
        return self.cells[2]

    @property
    def lx_eff(self) -> float:
        return self.cells[0] * self.cell_xy

    @property
    def ly_eff(self) -> float:
        return self.cells[1] * self.cell_xy

    @property
    def thickness_eff(self) -> float:
        return self.cells[2] * self.h

    def build(self) -> IceBody:
        """Generate particles and bonds.

        Returns
        -------
        IceBody
        """
        nx, ny, nz = self.cells
        h, c = self.h, self.cell_xy
        if self.orientation == "cube":
            ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
            ii, jj = ii.ravel(), jj.ravel()
            i, j, k = _columns_to_sites(ii, jj, np.zeros_like(ii), np.full_like(ii, nz))
        else:
            i, j, k = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"))
            keep = ((i & 1) == (k & 1)) & ((j & 1) == (k & 1))
            i, j, k = i[keep], j[keep], k[keep]
        # sort by z, then y, then x (layers from the base up)
        order = np.lexsort((i, j, k))
        i, j, k = i[order], j[order], k[order]
        pos = np.column_stack([self.x0 + (i + 0.5) * c, self.y0 + (j + 0.5) * c, self.z_offset + (k + 0.5) * h])
        bounds = [[self.x0, self.x0 + nx * c], [self.y0, self.y0 + ny * c], [self.z_offset, self.z_offset + nz * h]]
        info = dict(
            kind="slab",
            orientation=self.orientation,
            lx=self.lx,
            ly=self.ly,
            thickness=self.thickness,
            cells=(nx, ny, nz),
            lx_eff=nx * c,
            ly_eff=ny * c,
            thickness_eff=nz * h,
            z_offset=self.z_offset,
        )
        return _finish(pos, self.d0, self.rho, self.perturbation, self.porosity, self.seed, bounds, info)


@dataclass(eq=False)
class RasterBody:
    """An FCC body between a base and a surface elevation raster (ice shelf).

    The elevations are given at grid nodes ``x = x0 + i dx``, ``y = y0 + j dy``
    (``surface[j, i]``, ``base[j, i]``) and interpolated bilinearly. The lattice
    is laid in columns of cells of side ``h = d0/sqrt2`` whose centres lie inside
    the grid; a cell is filled when its centre z is in ``[base, surface)`` at the
    column's centre, and every other cell of a column holds a particle, so a
    column's particle count times ``2 h`` follows the local thickness to within
    ``2 h``. NaN in either raster (or ``surface <= base``) means no ice.
    Particles left without any bond (where the ice is thinner than a lattice
    cell) are dropped.

    Parameters
    ----------
    surface, base : (ny, nx) array_like
        Upper and lower ice elevations at the grid nodes, m; same shape, at
        least 2 x 2; ``surface >= base`` where both are finite.
    dx : float
        Grid spacing along x, m; > 0.
    d0, rho, perturbation, porosity, seed :
        As for :class:`Slab`.
    x0, y0 : float
        Coordinates of node ``[0, 0]``, m.
    dy : float or None
        Grid spacing along y, m (default ``dx``).
    z_offset : float
        Added to every elevation, m.
    """

    surface: np.ndarray
    base: np.ndarray
    dx: float
    d0: float
    rho: float = 917.0
    perturbation: float = 0.0
    porosity: float = 0.0
    seed: int = 0
    x0: float = 0.0
    y0: float = 0.0
    dy: float | None = None
    z_offset: float = 0.0

    def __post_init__(self):
        _check_common(self)
        self.dx = _check_positive("dx", self.dx)
        self.dy = self.dx if self.dy is None else _check_positive("dy", self.dy)
        for name in ("x0", "y0", "z_offset"):
            setattr(self, name, _check_finite(name, getattr(self, name)))
        arrays = {}
        for name in ("surface", "base"):
            try:
                a = np.array(getattr(self, name), dtype=np.float64)
            except (TypeError, ValueError):
                raise TypeError(f"{name} must be a 2-D array of numbers") from None
            if a.ndim != 2 or a.shape[0] < 2 or a.shape[1] < 2:
                raise ValueError(f"{name} must be a 2-D array of shape (ny, nx) with ny, nx >= 2, got shape {a.shape}")
            if np.isinf(a).any():
                raise ValueError(f"{name} must not contain infinities (use NaN for no ice)")
            arrays[name] = a
        if arrays["surface"].shape != arrays["base"].shape:
            raise ValueError(
                f"surface and base must have the same shape, got {arrays['surface'].shape} and {arrays['base'].shape}"
            )
        self.surface, self.base = arrays["surface"], arrays["base"]
        thick = self.surface - self.base
        bad = np.isfinite(thick) & (thick < 0.0)
        if bad.any():
            j, i = np.argwhere(bad)[0]
            raise ValueError(
                f"surface must be >= base (thickness >= 0) wherever both are "
                f"given; at node [j={j}, i={i}] surface - base = {thick[j, i]!r} m "
                f"({int(bad.sum())} nodes)"
            )
        tmax = np.nanmax(thick) if np.isfinite(thick).any() else float("nan")
        if not (tmax >= self.d0):
            raise ValueError(f"the thickest ice (surface - base = {tmax!r} m) must be >= d0 = {self.d0!r} m")
        ny, nx = self.surface.shape
        for name, ext in (("x", (nx - 1) * self.dx), ("y", (ny - 1) * self.dy)):
            if ext < self.d0:
                raise ValueError(f"the raster's {name} extent ({ext!r} m) must be >= d0 = {self.d0!r} m")

    @property
    def h(self) -> float:
        return self.d0 / SQRT2

    @property
    def x_nodes(self) -> np.ndarray:
        return self.x0 + self.dx * np.arange(self.surface.shape[1])

    @property
    def y_nodes(self) -> np.ndarray:
        return self.y0 + self.dy * np.arange(self.surface.shape[0])

    def thickness_at(self, x, y) -> np.ndarray:
        """Bilinearly interpolated ``surface - base`` at points ``(x, y)`` (NaN: no ice)."""
        s, b = self.elevations_at(x, y)
        return s - b

    def elevations_at(self, x, y):
        """Bilinearly interpolated ``(surface, base)`` (with ``z_offset``) at ``(x, y)``."""
        pts = np.column_stack([np.ravel(y), np.ravel(x)])
        out = []
        for a in (self.surface, self.base):
            f = RegularGridInterpolator(
                (self.y_nodes, self.x_nodes), a, method="linear", bounds_error=False, fill_value=np.nan
            )
            out.append(f(pts).reshape(np.shape(x)) + self.z_offset)
        return out[0], out[1]

    def build(self) -> IceBody:
        """Generate particles and bonds.

        Returns
        -------
        IceBody
        """
        h = self.h
        xlo, ylo = self.x0, self.y0
        nxc = int(math.floor((self.x_nodes[-1] - xlo) / h + 1e-9))
        nyc = int(math.floor((self.y_nodes[-1] - ylo) / h + 1e-9))
        ii, jj = np.meshgrid(np.arange(nxc), np.arange(nyc), indexing="ij")
        ii, jj = ii.ravel(), jj.ravel()
        xc, yc = xlo + (ii + 0.5) * h, ylo + (jj + 0.5) * h
        s, b = self.elevations_at(xc, yc)
        ok = np.isfinite(s) & np.isfinite(b) & (s > b)
        ii, jj, s, b = ii[ok], jj[ok], s[ok], b[ok]
        zlo = float(np.min(b)) if b.size else 0.0
        # cell k spans [zlo + k h, zlo + (k+1) h]; filled if zlo + (k+0.5) h in [b, s)
        klo = np.ceil((b - zlo) / h - 0.5).astype(np.int64)
        khi = np.ceil((s - zlo) / h - 0.5).astype(np.int64)
        i, j, k = _columns_to_sites(ii, jj, klo, khi)
        order = np.lexsort((i, j, k))
        i, j, k = i[order], j[order], k[order]
        pos = np.column_stack([xlo + (i + 0.5) * h, ylo + (j + 0.5) * h, zlo + (k + 0.5) * h])
        # drop particles with no neighbour in the unperturbed lattice
        n_isolated = 0
        if pos.shape[0]:
            deg = np.bincount(fcc_bonds(pos, self.d0).ravel(), minlength=pos.shape[0])
            keep = deg > 0
            n_isolated = int((~keep).sum())
            pos = pos[keep]
        if pos.shape[0] == 0:
            raise ValueError("the raster holds no ice thick enough for bonded particles")
        zhi = float(np.max(pos[:, 2]) + 0.5 * h)
        bounds = [[xlo, xlo + nxc * h], [ylo, ylo + nyc * h], [float(np.min(pos[:, 2]) - 0.5 * h), zhi]]
        info = dict(
            kind="raster",
            dx=self.dx,
            dy=self.dy,
            shape=self.surface.shape,
            columns=(nxc, nyc),
            z_ref=zlo,
            n_isolated_dropped=n_isolated,
            z_offset=self.z_offset,
        )
        return _finish(pos, self.d0, self.rho, self.perturbation, self.porosity, self.seed, bounds, info)
