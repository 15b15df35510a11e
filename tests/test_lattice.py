"""pyhidem.lattice and pyhidem.datafile: FCC ice bodies, bonds, data files.

Round trips go through LAMMPS ``read_data`` (counts, bonds per atom, masses),
through :func:`pyhidem.datafile.read_data` and through MDAnalysis.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest
from conftest import lammps_error, run_lmp

from pyhidem.datafile import box_bounds, read_data, write_data
from pyhidem.lattice import (
    BOND_CUTOFF,
    MAX_PERTURBATION,
    SQRT2,
    IceBody,
    RasterBody,
    Slab,
    effective_density,
    fcc_bonds,
    particle_volume,
)

RHO = 917.0


def _interior(body: IceBody, layers: float = 1.0) -> np.ndarray:
    """Particles more than ``layers`` cells inside every face of the bulk bounds."""
    h = body.d0 / SQRT2
    lo, hi = body.bounds[:, 0] + layers * h, body.bounds[:, 1] - layers * h
    return np.all((body.positions > lo) & (body.positions < hi), axis=1)


# --------------------------------------------------------------------------
# the lattice


def test_slab_lattice_geometry_bonds_and_mass():
    s = Slab(lx=8.0, ly=6.0, thickness=4.0, d0=1.0)
    b = s.build()
    h = 1.0 / SQRT2
    nx, ny, nz = s.cells
    assert (nx, ny, nz) == (round(8 / h), round(6 / h), round(4 / h))
    # every other cell of the nx*ny*nz grid holds a particle
    assert b.n_particles in (nx * ny * nz // 2, (nx * ny * nz + 1) // 2)
    np.testing.assert_allclose(b.bounds, [[0, nx * h], [0, ny * h], [0, nz * h]], rtol=1e-14)
    # base at z = 0: the lowest centres sit half a cell up
    assert b.positions[:, 2].min() == pytest.approx(h / 2, rel=1e-14)
    # nearest-neighbour distance d0 for every bond
    d = np.linalg.norm(b.positions[b.bonds[:, 1]] - b.positions[b.bonds[:, 0]], axis=1)
    np.testing.assert_allclose(d, 1.0, rtol=1e-12)
    nb = b.bonds_per_particle()
    inner = _interior(b)
    assert inner.sum() > 20
    assert np.all(nb[inner] == 12)
    assert nb.max() == 12 and nb.min() >= 3
    assert b.n_bonds == nb.sum() // 2
    # mass: rho * d0^3/sqrt2 per particle; total = rho * bulk volume (within one particle)
    assert b.particle_mass == pytest.approx(RHO / SQRT2, rel=1e-15)
    bulk = s.lx_eff * s.ly_eff * s.thickness_eff
    assert abs(b.total_mass - RHO * bulk) <= b.particle_mass / 2 + 1e-9
    assert b.n_bonds_broken == 0 and b.damage == 1.0


def test_the_diagonal_slab_is_the_same_lattice_turned_45_degrees():
    """orientation='diagonal': every bond d0 long, 12 neighbours inside, the bonds
    along x, along y, or at (1/2, 1/2, 1/sqrt2) to the axes (and none of the cube's
    families with no y component), d0^3/sqrt2 of the cells' box per particle but for
    the faces' extra rows, and both faces of x (and of y) holding the same layers."""
    s = Slab(lx=12.0, ly=9.0, thickness=5.0, d0=1.0, orientation="diagonal")
    b = s.build()
    nx, ny, nz = s.cells
    assert (nx, ny, nz) == (25, 17, 7)  # odd counts of d0/2 cells nearest to 12 m and 9 m
    v = b.positions[b.bonds[:, 1]] - b.positions[b.bonds[:, 0]]
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, rtol=1e-12)
    fam = {tuple(r) for r in np.round(np.sort(np.abs(v), axis=1), 6)}
    assert fam == {(0.0, 0.0, 1.0), (0.5, 0.5, round(1 / SQRT2, 6))}
    in_layer = np.abs(v[:, 2]) < 1e-9
    assert np.all((np.abs(v[in_layer, 0]) < 1e-9) | (np.abs(v[in_layer, 1]) < 1e-9))
    nb = b.bonds_per_particle()
    inner = np.all((b.positions > b.bounds[:, 0] + 1.0) & (b.positions < b.bounds[:, 1] - 1.0), axis=1)
    assert inner.sum() > 20 and np.all(nb[inner] == 12)
    assert 0 <= b.n_particles - nx * ny * nz / 4 <= (nx + ny + nz) / 4 + 1e-9  # the faces' extra rows
    layer = np.rint(b.positions[:, 2] / s.h - 0.5).astype(int)
    for axis in (0, 1):
        lo = b.positions[:, axis] < b.positions[:, axis].min() + 1e-9
        hi = b.positions[:, axis] > b.positions[:, axis].max() - 1e-9
        assert set(layer[lo]) == set(layer[hi])
        both = b.positions[:, axis] < b.positions[:, axis].min() + s.face_margin
        assert set(layer[both]) == set(range(nz))  # the face margin takes a row of every layer
    with pytest.raises(ValueError, match="orientation must be one of"):
        Slab(lx=5.0, ly=5.0, thickness=2.0, d0=1.0, orientation="hcp")


def test_effective_density_gives_the_fcc_cell_mass():
    for d0 in (0.5, 1.0, 7.0):
        m = effective_density(RHO) * math.pi / 6 * d0**3
        assert m == pytest.approx(RHO * particle_volume(d0), rel=1e-14)
    assert effective_density(RHO) == pytest.approx(RHO * 6 / (math.pi * SQRT2))


def test_slab_offsets_and_layers():
    b = Slab(lx=5.0, ly=5.0, thickness=1.0, d0=1.0, z_offset=-3.0, x0=10.0, y0=-2.0).build()
    assert b.info["cells"][2] == 2  # thickness = d0: two layers
    assert b.bounds[2, 0] == -3.0 and b.bounds[0, 0] == 10.0 and b.bounds[1, 0] == -2.0
    assert np.all(b.bonds_per_particle() > 0)


def test_perturbation_keeps_the_12_neighbour_bonds():
    base = Slab(lx=6.0, ly=6.0, thickness=5.0, d0=2.0).build()
    p = 0.999 * MAX_PERTURBATION
    b = Slab(lx=6.0, ly=6.0, thickness=5.0, d0=2.0, perturbation=p, seed=3).build()
    disp = np.linalg.norm(b.positions - base.positions, axis=1)
    assert disp.max() <= p * 2.0 * (1 + 1e-12)
    assert disp.max() > 0.5 * p * 2.0
    np.testing.assert_array_equal(b.bonds, base.bonds)
    # the cutoff separates nearest and second-nearest distances
    assert 1.0 + 2 * p < BOND_CUTOFF < SQRT2 - 2 * p
    # same seed, same body; another seed, another one
    again = Slab(lx=6.0, ly=6.0, thickness=5.0, d0=2.0, perturbation=p, seed=3).build()
    np.testing.assert_array_equal(again.positions, b.positions)
    other = Slab(lx=6.0, ly=6.0, thickness=5.0, d0=2.0, perturbation=p, seed=4).build()
    assert not np.array_equal(other.positions, b.positions)


@pytest.mark.parametrize("porosity", [0.05, 0.3, 0.9])
def test_porosity_breaks_the_requested_fraction(porosity):
    full = Slab(lx=10.0, ly=10.0, thickness=4.0, d0=1.0).build()
    b = Slab(lx=10.0, ly=10.0, thickness=4.0, d0=1.0, porosity=porosity, seed=1).build()
    assert b.n_bonds_full == full.n_bonds
    # exactly round(porosity * full) bonds, i.e. within half a bond of the fraction
    assert b.n_bonds_broken == round(porosity * full.n_bonds)
    assert abs(b.n_bonds_broken / b.n_bonds_full - porosity) <= 0.5 / b.n_bonds_full
    assert b.damage == pytest.approx(1 - porosity, abs=1e-3)
    # intact + broken = the full set, no duplicates
    both = np.concatenate([b.bonds, b.broken_bonds])
    both = both[np.lexsort((both[:, 1], both[:, 0]))]
    np.testing.assert_array_equal(both, full.bonds)
    # spread over the body: every particle keeps about (1 - porosity) of its bonds
    kept = b.bonds_per_particle()[_interior(b)].mean()
    assert kept == pytest.approx(12 * (1 - porosity), rel=0.1)


def _components(n: int, bonds: np.ndarray) -> np.ndarray:
    """Component label of each particle by union-find (independent of scipy's)."""
    parent = np.arange(n)

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in bonds:
        parent[root(i)] = root(j)
    return np.array([root(i) for i in range(n)])


def test_connected_leaves_out_what_the_porosity_cut_loose():
    """At porosity 0.6 some particles keep no bond (or only bonds among a few): the
    connected body is the largest bonded set, every particle of it bonded and all of it
    one component, the rest counted; its bonds are the body's among those particles."""
    b = Slab(lx=10.0, ly=10.0, thickness=4.0, d0=1.0, porosity=0.6, seed=1).build()
    c = b.connected()
    label = _components(b.n_particles, b.bonds)
    sizes = np.bincount(label)
    assert c.info["particles_detached"] == b.n_particles - sizes.max() > 0
    assert c.n_particles == sizes.max()
    assert np.unique(_components(c.n_particles, c.bonds)).size == 1
    assert (c.bonds_per_particle() >= 1).all()
    # the same particles and the same bonds between them (by position)
    kept = label == np.argmax(sizes)
    np.testing.assert_array_equal(c.positions, b.positions[kept])
    for name in ("bonds", "broken_bonds"):
        old = getattr(b, name)
        among = old[kept[old[:, 0]] & kept[old[:, 1]]]
        np.testing.assert_array_equal(c.positions[getattr(c, name)], b.positions[among])
    # nothing is cut loose without porosity
    whole = Slab(lx=10.0, ly=10.0, thickness=4.0, d0=1.0).build()
    assert whole.connected().n_particles == whole.n_particles
    assert whole.connected().info["particles_detached"] == 0


def _raster(nan_corner=False):
    x = np.arange(9) * 5.0
    y = np.arange(7) * 5.0
    X, Y = np.meshgrid(x, y)  # [j, i]
    surface = 6.0 + 0.05 * X + 0.5 * np.sin(Y / 7.0)
    base = -20.0 - 0.3 * X + 0.2 * Y
    if nan_corner:
        surface[:2, :2] = np.nan
    return surface, base


def test_raster_body_follows_the_thickness():
    surface, base = _raster()
    d0 = 2.0
    r = RasterBody(surface, base, dx=5.0, d0=d0, rho=900.0)
    b = r.build()
    h = d0 / SQRT2
    # per column: particle count * 2h = local thickness within 2h
    col = np.round((b.positions[:, :2] - h / 2) / h).astype(int)
    keys, count = np.unique(col, axis=0, return_counts=True)
    xc, yc = (keys[:, 0] + 0.5) * h, (keys[:, 1] + 0.5) * h
    t = r.thickness_at(xc, yc)
    assert np.all(np.abs(count * 2 * h - t) <= 2 * h + 1e-9)
    # every column's particles lie between base and surface
    s_at, b_at = r.elevations_at(b.positions[:, 0], b.positions[:, 1])
    assert np.all(b.positions[:, 2] >= b_at - 1e-9) and np.all(b.positions[:, 2] < s_at)
    # bulk volume = integral of the thickness over the covered area (a few %)
    ncol = b.info["columns"]
    xg, yg = np.meshgrid((np.arange(ncol[0]) + 0.5) * h, (np.arange(ncol[1]) + 0.5) * h)
    v_raster = np.nansum(r.thickness_at(xg, yg)) * h * h
    assert b.volume == pytest.approx(v_raster, rel=0.02)
    assert b.total_mass == pytest.approx(900.0 * b.volume)
    inner = b.bonds_per_particle() == 12
    assert inner.mean() > 0.5


def test_raster_nan_means_no_ice_and_z_offset():
    surface, base = _raster(nan_corner=True)
    r = RasterBody(surface, base, dx=5.0, d0=2.0, z_offset=100.0)
    b = r.build()
    corner = (b.positions[:, 0] < 5.0) & (b.positions[:, 1] < 5.0)
    assert not corner.any()
    assert b.positions[:, 2].min() > 100.0 - 35.0


def test_raster_drops_unbonded_particles():
    x = np.arange(5) * 4.0
    X, _ = np.meshgrid(x, np.arange(5) * 4.0)
    surface = np.where(X > 8.0, 0.05, 6.0)  # a thin sliver beside a thick block
    base = np.zeros_like(surface)
    b = RasterBody(surface, base, dx=4.0, d0=1.0).build()
    assert np.all(b.bonds_per_particle() > 0)


def test_fcc_bonds_small_inputs():
    assert fcc_bonds(np.zeros((1, 3)), 1.0).shape == (0, 2)
    p = np.array([[0, 0, 0], [1, 0, 0], [3, 0, 0.0]])
    np.testing.assert_array_equal(fcc_bonds(p, 1.0), [[0, 1]])
    with pytest.raises(ValueError, match="shape"):
        fcc_bonds(np.zeros((4, 2)), 1.0)


# --------------------------------------------------------------------------
# validation


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(thickness=-1.0), r"thickness must be >= d0"),
        (dict(thickness=0.5), r"thickness must be >= d0"),
        (dict(lx=0.9), r"lx must be >= d0"),
        (dict(ly=float("nan")), r"ly must be finite"),
        (dict(d0=0.0), r"d0 must be a finite number > 0"),
        (dict(d0=-1.0), r"d0 must be a finite number > 0"),
        (dict(rho=0.0), r"rho must be a finite number > 0"),
        (dict(porosity=1.0), r"porosity must be in \[0, 1\)"),
        (dict(porosity=-0.1), r"porosity must be in \[0, 1\)"),
        (dict(perturbation=0.11), r"perturbation must be in \[0, 0.1035"),
        (dict(perturbation=-0.01), r"perturbation must be in \[0, 0.1035"),
        (dict(seed=-1), r"seed must be an integer >= 0"),
        (dict(seed=1.5), r"seed must be an integer >= 0"),
        (dict(z_offset=float("inf")), r"z_offset must be finite"),
        (dict(lx="wide"), r"lx must be a number"),
    ],
)
def test_slab_validation(kwargs, match):
    args = dict(lx=5.0, ly=5.0, thickness=2.0, d0=1.0)
    args.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=match):
        Slab(**args)


@pytest.mark.parametrize(
    "change, match",
    [
        (lambda s, b: (s, b[:, :-1]), r"surface and base must have the same shape"),
        (lambda s, b: (s[0], b[0]), r"surface must be a 2-D array"),
        (lambda s, b: (b - 1.0, b), r"surface must be >= base"),
        (lambda s, b: (b + 0.5, b), r"thickest ice .* must be >= d0"),
        (lambda s, b: (np.full_like(s, np.nan), b), r"thickest ice"),
        (lambda s, b: (np.where(s > 8, np.inf, s), b), r"surface must not contain infinities"),
        (lambda s, b: (s[:1], b[:1]), r"shape \(ny, nx\) with ny, nx >= 2"),
    ],
)
def test_raster_validation(change, match):
    s, b = change(*_raster())
    with pytest.raises(ValueError, match=match):
        RasterBody(s, b, dx=5.0, d0=2.0)


def test_raster_validation_spacing_and_extent():
    s, b = _raster()
    with pytest.raises(ValueError, match="dx must be a finite number > 0"):
        RasterBody(s, b, dx=0.0, d0=2.0)
    with pytest.raises(ValueError, match="dy must be a finite number > 0"):
        RasterBody(s, b, dx=1.0, dy=-1.0, d0=2.0)
    with pytest.raises(ValueError, match="x extent .* must be >= d0"):
        RasterBody(s, b, dx=0.1, dy=5.0, d0=2.0)
    with pytest.raises(ValueError, match=r"porosity must be in \[0, 1\)"):
        RasterBody(s, b, dx=5.0, d0=2.0, porosity=1.2)


def test_write_data_validation(tmp_path):
    b = Slab(lx=3.0, ly=3.0, thickness=2.0, d0=1.0).build()
    with pytest.raises(ValueError, match="margin must be finite and >= 0"):
        write_data(tmp_path / "a.data", b, margin=-1.0)
    with pytest.raises(ValueError, match="margin must be a number, 3 numbers or a"):
        write_data(tmp_path / "a.data", b, margin=[1.0, 2.0])
    with pytest.raises(ValueError, match="box must contain every particle centre"):
        write_data(tmp_path / "a.data", b, box=[[0, 1], [0, 1], [0, 1]])
    with pytest.raises(ValueError, match="box must be finite"):
        write_data(tmp_path / "a.data", b, box=[[0, 1], [0, 1]])
    with pytest.raises(ValueError, match="atom_type must be an integer >= 1"):
        write_data(tmp_path / "a.data", b, atom_type=0)
    with pytest.raises(ValueError, match="n_bond_types must be >= bond_type"):
        write_data(tmp_path / "a.data", b, bond_type=2, n_bond_types=1)
    with pytest.raises(ValueError, match="mol must be one integer or one per particle"):
        write_data(tmp_path / "a.data", b, mol=[1, 2])
    with pytest.raises(TypeError, match="body must be an IceBody"):
        write_data(tmp_path / "a.data", b.positions)


# --------------------------------------------------------------------------
# data files


def test_box_margin():
    b = Slab(lx=4.0, ly=3.0, thickness=2.0, d0=1.0, perturbation=0.05).build()
    box = box_bounds(b, margin=[[1, 2], [3, 4], [5, 6]])
    r = 0.5
    assert box[2, 0] == pytest.approx(min(0.0, b.positions[:, 2].min() - r) - 5)
    assert box[0, 1] == pytest.approx(max(b.bounds[0, 1], b.positions[:, 0].max() + r) + 2)
    np.testing.assert_allclose(box_bounds(b, 2.0), box_bounds(b, [2.0, 2.0, 2.0]))


def test_python_round_trip(tmp_path):
    b = Slab(lx=5.0, ly=4.0, thickness=3.0, d0=1.5, perturbation=0.05, porosity=0.2, seed=7).build()
    mol = np.arange(b.n_particles) % 3 + 1
    info = write_data(
        tmp_path / "s.data",
        b,
        margin=2.0,
        mol=mol,
        n_atom_types=2,
        extra_bond_per_atom=2,
        extra_special_per_atom=4,
        title="test slab",
    )
    assert (info.n_atoms, info.n_bonds) == (b.n_particles, b.n_bonds)
    assert info.n_bonds_left_out == b.n_bonds_broken > 0
    assert info.n_bonds_full == b.n_bonds_full
    assert info.max_bonds_per_atom == b.bonds_per_particle().max()
    d = read_data(tmp_path / "s.data")
    assert d.title.startswith("test slab |")
    assert d.meta["bonds_left_out"] == b.n_bonds_broken == d.n_bonds_left_out
    assert d.meta["bonds_full"] == b.n_bonds_full
    assert d.meta["d0"] == 1.5 and d.meta["rho"] == RHO and d.meta["kind"] == "slab"
    assert d.header == {
        "atoms": b.n_particles,
        "atom types": 2,
        "bonds": b.n_bonds,
        "bond types": 1,
        "extra bond per atom": 2,
        "extra special per atom": 4,
    }
    np.testing.assert_array_equal(d.box, info.box)
    np.testing.assert_array_equal(d.ids, np.arange(1, b.n_particles + 1))
    np.testing.assert_array_equal(d.mol, mol)
    assert np.all(d.types == 1)
    np.testing.assert_array_equal(d.positions, b.positions)  # repr: exact
    assert np.all(d.diameter == 1.5)
    np.testing.assert_allclose(d.mass, b.particle_mass, rtol=1e-14)
    np.testing.assert_array_equal(d.bonds, b.bonds + 1)
    np.testing.assert_array_equal(d.bond_ids, np.arange(1, b.n_bonds + 1))
    assert np.all(d.bond_types == 1)


def _lammps_deck(data: str, newton: str, dump: str, d0: float = 1.0) -> str:
    return f"""
units si
atom_style bpm/sphere
boundary f f f
newton on {newton}
special_bonds lj 0 1 1 coul 1 1 1
comm_modify cutoff {2.0 * d0}
read_data {data}
bond_style zero
bond_coeff *
compute nb all nbond/atom
compute m all property/atom mass
compute nbmax all reduce max c_nb
compute msum all reduce sum c_m
thermo_style custom step atoms bonds c_nbmax c_msum
thermo_modify format float %.17g
run 0
write_dump all custom {dump} id c_nb c_m x y z modify format float %.17g
"""


def _read_dump(path):
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS")) + 1
    a = np.array([line.split() for line in lines[start:]], dtype=float)
    return a[np.argsort(a[:, 0])]


@pytest.mark.parametrize("newton", ["off", "on"])
def test_lammps_read_data_round_trip(tmp_path, newton):
    intact = Slab(lx=6.0, ly=5.0, thickness=4.0, d0=1.0, perturbation=0.03, seed=2).build()
    porous = Slab(lx=6.0, ly=5.0, thickness=4.0, d0=1.0, perturbation=0.03, seed=2, porosity=0.25).build()
    for name, b in (("intact", intact), ("porous", porous)):
        write_data(tmp_path / f"{name}.data", b)
        proc = run_lmp(_lammps_deck(f"{name}.data", newton, f"{name}.dump"), tmp_path, name=f"in.{name}")
        out = proc.stdout
        assert lammps_error(out) is None
        assert re.search(rf"^\s+{b.n_particles} atoms$", out, re.M)
        assert re.search(rf"^\s+{b.n_bonds} bonds$", out, re.M)
        # read_data stores a bond on both atoms with newton_bond off, on its first
        # atom (atom1 of the Bonds row) with newton_bond on
        per_atom = b.bonds_per_particle().max() if newton == "off" else np.bincount(b.bonds[:, 0]).max()
        assert per_atom == (12 if newton == "off" else 6)
        assert re.search(rf"^\s+{per_atom} = max bonds/atom$", out, re.M), newton
        # special_bonds lj 0 1 1 coul 1 1 1: only the 1-2 list is built
        assert re.search(r"^\s+12 = max # of special neighbors$", out, re.M)
        row = re.search(r"^\s+0\s+(\d+)\s+(\d+)\s+(\S+)\s+(\S+)\s*$", out, re.M)
        assert int(row.group(1)) == b.n_particles and int(row.group(2)) == b.n_bonds
        assert float(row.group(4)) == pytest.approx(b.total_mass, rel=1e-12)
        dump = _read_dump(tmp_path / f"{name}.dump")
        np.testing.assert_array_equal(dump[:, 0], np.arange(1, b.n_particles + 1))
        nb = dump[:, 1].astype(int)
        # compute nbond/atom counts both ends: 12 per interior particle, and
        # per particle exactly the bonds the body has
        np.testing.assert_array_equal(nb, b.bonds_per_particle())
        if name == "intact":
            assert np.all(nb[_interior(b)] == 12)
            assert int(float(row.group(3))) == 12
        else:
            assert nb.sum() == 2 * (b.n_bonds_full - b.n_bonds_broken)
        np.testing.assert_allclose(dump[:, 2], RHO * 1.0 / SQRT2, rtol=1e-13)
        np.testing.assert_allclose(dump[:, 3:6], b.positions, rtol=0, atol=1e-12)


def test_lammps_reads_a_raster_body(tmp_path):
    s, base = _raster()
    b = RasterBody(s, base, dx=5.0, d0=3.0, porosity=0.1).build()
    write_data(tmp_path / "shelf.data", b, margin=[10.0, 10.0, 50.0])
    proc = run_lmp(_lammps_deck("shelf.data", "off", "shelf.dump", d0=3.0), tmp_path)
    assert re.search(rf"^\s+{b.n_particles} atoms$", proc.stdout, re.M)
    assert re.search(rf"^\s+{b.n_bonds} bonds$", proc.stdout, re.M)
    nb = _read_dump(tmp_path / "shelf.dump")[:, 1].astype(int)
    np.testing.assert_array_equal(nb, b.bonds_per_particle())


def test_mdanalysis_reads_the_data_file(tmp_path):
    mda = pytest.importorskip("MDAnalysis")
    b = Slab(lx=5.0, ly=4.0, thickness=3.0, d0=1.0, perturbation=0.05, porosity=0.1).build()
    info = write_data(tmp_path / "s.data", b)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u = mda.Universe(str(tmp_path / "s.data"), format="DATA", atom_style="id resid type diameter density x y z")
    assert u.atoms.n_atoms == b.n_particles
    assert len(u.bonds) == b.n_bonds
    order = np.argsort(u.atoms.ids)
    np.testing.assert_allclose(u.atoms.positions[order], b.positions, rtol=1e-6, atol=1e-6)
    ids = u.atoms.ids  # MDAnalysis indices -> LAMMPS ids - 1
    pairs = np.sort(ids[u.bonds.indices] - 1, axis=1)
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    np.testing.assert_array_equal(pairs, b.bonds)
    np.testing.assert_allclose(u.dimensions[:3], info.box[:, 1] - info.box[:, 0], rtol=1e-6)


@pytest.mark.mpi
def test_lammps_read_data_on_2_ranks(tmp_path):
    """The same counts and bonds per atom when 2 MPI ranks read the file."""
    b = Slab(lx=8.0, ly=5.0, thickness=3.0, d0=1.0, perturbation=0.03, porosity=0.1).build()
    write_data(tmp_path / "s.data", b)
    proc = run_lmp(_lammps_deck("s.data", "off", "s.dump"), tmp_path, np_=2)
    assert re.search(rf"^\s+{b.n_particles} atoms$", proc.stdout, re.M)
    assert re.search(rf"^\s+{b.n_bonds} bonds$", proc.stdout, re.M)
    dump = _read_dump(tmp_path / "s.dump")
    np.testing.assert_array_equal(dump[:, 1].astype(int), b.bonds_per_particle())
