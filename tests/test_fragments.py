"""Fragment statistics and readers on synthetic data with known answers.

Readers (dump, break log, thermo) on small files written here; every statistic
of pyhidem.fragments on synthetic data (power laws, exponentials, a 1/k random
field, hand-made bond graphs, affine displacement fields, known damage
patterns); figure3 and the maps as PNGs. One end-to-end test runs the tiny
sea-ice deck (about 2 s) and checks the readers on the real files.
"""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest
import scipy.stats as st

from pyhidem import dumps
from pyhidem import fragments as F
from pyhidem.runstats import run_statistics

# --------------------------------------------------------------------------- files


def _dump_text(step, ids, pos, vel, nb, mol=None, box=None, names="id mol x y z vx vy vz c_nb"):
    n = len(ids)
    mol = np.ones(n, int) if mol is None else mol
    box = np.array([[-1.0, 11.0], [-2.0, 12.0], [-15.0, 3.0]]) if box is None else box
    out = ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(n), "ITEM: BOX BOUNDS mm mm mm"]
    out += [f"{lo:.16e} {hi:.16e}" for lo, hi in box]
    out.append("ITEM: ATOMS " + names)
    for i in range(n):
        out.append(
            f"{ids[i]} {mol[i]} "
            + " ".join(f"{v:.9g}" for v in pos[i])
            + " "
            + " ".join(f"{v:.9g}" for v in vel[i])
            + f" {nb[i]}"
        )
    return "\n".join(out) + "\n"


@pytest.fixture
def dump_dir(tmp_path):
    rng = np.random.default_rng(3)
    d = tmp_path / "dumps"
    d.mkdir()
    n = 7
    frames = {}
    for step in (0, 200, 1000):  # "1000" sorts before "200" as text
        ids = np.arange(1, n + 1)
        pos = rng.uniform(-1, 10, (n, 3)) + [0, 0, -10]
        vel = rng.normal(0, 0.1, (n, 3))
        nb = rng.integers(0, 13, n)
        perm = rng.permutation(n) if step == 200 else np.arange(n)  # one file unsorted
        (d / f"atoms.{step}.txt").write_text(_dump_text(step, ids[perm], pos[perm], vel[perm], nb[perm]))
        frames[step] = (ids, pos, vel, nb)
    return d, frames


def test_dump_reader_sorts_files_by_step_and_rows_by_id(dump_dir):
    d, frames = dump_dir
    files = dumps.dump_files(d)
    assert [f.name for f in files] == ["atoms.0.txt", "atoms.200.txt", "atoms.1000.txt"]
    got = dumps.read_dumps(d)
    assert [fr.step for fr in got] == [0, 200, 1000]
    for fr in got:
        ids, pos, vel, nb = frames[fr.step]
        assert fr.names == ["id", "mol", "x", "y", "z", "vx", "vy", "vz", "c_nb"]
        assert fr.n_atoms == 7 and fr.boundary == ("mm", "mm", "mm")
        assert fr.ids.dtype == np.int64 and fr["c_nb"].dtype == np.int64
        np.testing.assert_array_equal(fr.ids, ids)
        np.testing.assert_allclose(fr.positions, pos, rtol=1e-8)
        np.testing.assert_allclose(fr.velocities, vel, rtol=1e-8, atol=1e-12)
        np.testing.assert_array_equal(fr["c_nb"], nb)
        np.testing.assert_allclose(fr.box, [[-1, 11], [-2, 12], [-15, 3]])
    # same through a glob pattern, a list, a steps filter; time from dt
    assert [fr.step for fr in dumps.iter_dumps(str(d / "atoms.*.txt"), steps=[200])] == [200]
    assert [fr.step for fr in dumps.iter_dumps(list(reversed(files)))] == [0, 200, 1000]
    assert got[1].time_s(0.5) == 100.0
    # only some columns
    fr = dumps.read_dump(files[0], columns=["x", "y", "z"])
    assert fr.names == ["id", "x", "y", "z"]


def test_dump_reader_multi_snapshot_triclinic_scaled(tmp_path):
    p = tmp_path / "traj.dump"
    txt = ""
    for step, shift in ((5, 0.0), (10, 1.0)):
        txt += (
            "ITEM: TIMESTEP\n{0}\nITEM: TIME\n{1}\nITEM: NUMBER OF ATOMS\n2\n"
            "ITEM: BOX BOUNDS xy xz yz pp pp ff\n0 12 2\n0 10 0\n0 5 0\n"
            "ITEM: ATOMS id type xs ys zs\n2 1 0.5 0.5 0.5\n1 1 0 {2} 0\n"
        ).format(step, step * 0.1, 0.1 * shift)
    p.write_text(txt)
    frames = list(dumps.iter_dump_file(p))
    assert [f.step for f in frames] == [5, 10]
    assert frames[1].time == pytest.approx(1.0)
    np.testing.assert_allclose(frames[0].tilt, [2, 0, 0])
    # bounding box xlo=0, xhi=12 with xy=2 -> lx=10; x = xlo + xs lx + ys xy
    np.testing.assert_allclose(frames[0].positions, [[0, 0, 0], [6, 5, 2.5]])
    np.testing.assert_allclose(frames[1].positions[0], [0.2, 1.0, 0.0])
    assert dumps.read_dump(p, frame=-1).step == 10
    with pytest.raises(ValueError, match="frame=2"):
        dumps.read_dump(p, frame=2)


def test_dump_reader_errors(tmp_path, dump_dir):
    d, _ = dump_dir
    good = (d / "atoms.0.txt").read_text().splitlines()
    bad = tmp_path / "short.txt"
    bad.write_text("\n".join(good[:-2]) + "\n")
    with pytest.raises(ValueError, match="atom lines"):
        dumps.read_dump(bad)
    with pytest.raises(ValueError, match="path: no such file"):
        dumps.read_dump(tmp_path / "missing.txt")
    with pytest.raises(ValueError, match="source: no dump files"):
        dumps.dump_files(tmp_path / "empty_dir_does_not_exist_*.txt")
    with pytest.raises(ValueError, match="columns"):
        dumps.read_dump(d / "atoms.0.txt", columns=["fx"])


@pytest.mark.filterwarnings("ignore:Reader has no dt information")
def test_mdanalysis_reader_agrees_with_numpy_reader(dump_dir):
    pytest.importorskip("MDAnalysis")
    d, frames = dump_dir
    f = d / "atoms.200.txt"
    a = dumps.read_dump(f)
    b = dumps.read_dump_mdanalysis(f)
    assert b.step == 200 and b.names == a.names
    # MDAnalysis translates by the box origin and stores float32: we add the origin back
    np.testing.assert_allclose(b.positions, a.positions, atol=5e-6)
    np.testing.assert_allclose(b.velocities, a.velocities, atol=1e-7)
    np.testing.assert_array_equal(b["c_nb"], a["c_nb"])
    np.testing.assert_array_equal(b.ids, a.ids)
    u = dumps.mdanalysis_universe(d)
    assert len(u.trajectory) == 3
    assert [int(ts.data["step"]) for ts in u.trajectory] == [0, 200, 1000]


BREAK_HEADER = (
    "# hidem/beam break log (SI when units si)\n"
    "# step time tag_lo tag_hi x y z strain dtheta_rad tension_term rotation_term "
    "type dominant\n"
)


def test_break_log_reader(tmp_path):
    p = tmp_path / "breaks.txt"
    p.write_text(
        BREAK_HEADER + "609 0.2752806286 1 146 1.4002 0.7135 -7.4468 1.411161e-04 3.472956e-04 "
        "7.055804e-01 2.989717e-01 1 t\n"
        + "# a comment in the middle\n"
        + "623 0.2816089189 9 17 22.61 1.43 -8.16 -1.3e-04 1.15e-03 0 1.009 1 r\n"
    )
    br = dumps.read_break_log(p)
    assert br.dtype == dumps.BREAK_DTYPE and br.shape == (2,)
    assert br["step"].tolist() == [609, 623] and br["tag_hi"].tolist() == [146, 17]
    assert br["dominant"].tolist() == ["t", "r"]
    assert br["time"][1] == pytest.approx(0.2816089189)
    assert br["dtheta_rad"][0] == pytest.approx(3.472956e-04)
    # header only -> empty
    e = tmp_path / "empty.txt"
    e.write_text(BREAK_HEADER)
    assert dumps.read_break_log(e).shape == (0,)
    bad = tmp_path / "bad.txt"
    bad.write_text(BREAK_HEADER + "1 0.1 1 2 0 0 0\n")
    with pytest.raises(ValueError, match=r"bad.txt:3: 7 fields"):
        dumps.read_break_log(bad)
    other = tmp_path / "other.txt"
    other.write_text("# step time tag_lo tag_hi x y z\n")
    with pytest.raises(ValueError, match="columns"):
        dumps.read_break_log(other)


LOG = """LAMMPS (22 Jul 2025)
Per MPI rank memory allocation (min/avg/max) = 24.64 | 24.64 | 24.64 Mbytes
   Step          Temp          E_pair
         0   0              0
       424   2.8896893e+21  0
Loop time of 0.111597 on 1 procs for 424 steps with 1012 atoms

   Step         v_simt         v_damage
       424  0.19  1
WARNING: Bond/angle/dihedral extent > half of periodic box length (src/domain.cpp:1000)
       429  0.20  0.99
Fix halt condition for fix-id halt met on step 442 with value 0.92
       442  0.21  0.92
Loop time of 0.006 on 1 procs for 18 steps with 1012 atoms
   Step         v_simt         v_damage
       442  0.21  0.92
       455  0.22  -nan
ERROR: something
"""


def test_thermo_reader_skips_warnings_and_halt_lines(tmp_path):
    p = tmp_path / "log.lammps"
    p.write_text(LOG)
    blocks = dumps.read_thermo(p)
    assert len(blocks) == 3
    assert list(blocks[0]) == ["Step", "Temp", "E_pair"]
    assert blocks[0]["Step"].dtype == np.int64
    assert blocks[1]["Step"].tolist() == [424, 429, 442]
    np.testing.assert_allclose(blocks[1]["v_damage"], [1, 0.99, 0.92])
    assert math.isnan(blocks[2]["v_damage"][1])
    m = dumps.merge_thermo(blocks, ["v_simt", "v_damage"])
    assert m["Step"].tolist() == [424, 429, 442, 455]  # repeated 442 dropped
    with pytest.raises(ValueError, match="columns"):
        dumps.merge_thermo(blocks, ["v_nothing"])


def test_intact_bonds_from_break_log():
    bonds = np.array([[1, 2], [2, 3], [3, 4], [4, 5], [1, 5]])
    br = np.zeros(3, dtype=dumps.BREAK_DTYPE)
    br["step"] = [10, 20, 30]
    br["time"] = [0.1, 0.2, 0.3]
    br["tag_lo"], br["tag_hi"] = [2, 3, 1], [3, 4, 5]  # also in the other order below
    br["tag_lo"][1], br["tag_hi"][1] = 4, 3
    assert dumps.intact_mask(bonds, br, step=9).tolist() == [True] * 5
    assert dumps.intact_mask(bonds, br, step=20).tolist() == [True, False, False, True, True]
    assert dumps.intact_mask(bonds, br, time=0.25).tolist() == [True, False, False, True, True]
    np.testing.assert_array_equal(dumps.intact_bonds(bonds, br), [[1, 2], [4, 5]])
    np.testing.assert_array_equal(dumps.intact_bonds(bonds, [[5, 4]]), bonds[:3].tolist() + [[1, 5]])
    with pytest.raises(ValueError, match="not both"):
        dumps.intact_mask(bonds, br, step=1, time=1.0)
    with pytest.raises(ValueError, match="bonds must be an"):
        dumps.intact_mask(bonds[:, 0], br)
    with pytest.raises(ValueError, match="not in bonds"):
        dumps.intact_mask(bonds, [[7, 8]], strict=True)


def test_bonds_at_with_a_data_file(tmp_path):
    from pyhidem.datafile import write_data
    from pyhidem.lattice import Slab

    body = Slab(lx=6.0, ly=6.0, thickness=2.9, d0=1.0).build()
    write_data(tmp_path / "ice.data", body)
    from pyhidem.datafile import read_data

    d = read_data(tmp_path / "ice.data")
    br = np.zeros(4, dtype=dumps.BREAK_DTYPE)
    br["step"] = [1, 2, 3, 4]
    br["tag_lo"], br["tag_hi"] = d.bonds[:4, 1], d.bonds[:4, 0]
    br["dominant"] = "t"
    lines = [" ".join(str(v) for v in r.tolist()) for r in br]
    (tmp_path / "breaks.txt").write_text(BREAK_HEADER + "\n".join(lines) + "\n")
    bonds, ok = dumps.bonds_at(tmp_path / "ice.data", tmp_path / "breaks.txt", step=2)
    np.testing.assert_array_equal(bonds, d.bonds)
    assert ok.sum() == len(bonds) - 2 and not ok[:2].any() and ok[2:].all()


# --------------------------------------------------------------------------- fragments
def test_connected_components_of_a_hand_made_graph():
    ids = np.array([20, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10])  # 20 and 10 have no bond
    bonds = np.array(
        [
            [1, 2],
            [2, 3],
            [3, 1],  # triangle: 3
            [4, 5],
            [6, 5],
            [6, 7],
            [7, 4],  # ring: 4
            [8, 9],
        ]
    )  # pair: 2
    sizes = F.fragment_sizes(bonds, ids)
    assert sizes.tolist() == [4, 3, 2, 1, 1]
    labels, n = F.fragment_labels(bonds, ids)
    assert n == 5
    lab = dict(zip(ids.tolist(), labels.tolist()))
    assert lab[1] == lab[2] == lab[3] != lab[4] == lab[5] == lab[6] == lab[7]
    assert len({lab[20], lab[10], lab[8], lab[1], lab[4]}) == 5
    assert F.fragment_sizes(np.zeros((0, 2), int), 4).tolist() == [1, 1, 1, 1]
    with pytest.raises(ValueError, match="atom id 99 is not in ids"):
        F.fragment_sizes([[1, 99]], ids)
    # area: count x FCC volume per particle / thickness
    assert F.fragment_area([2], d0=2.0, thickness=10.0)[0] == pytest.approx(2 * 8 / math.sqrt(2) / 10)
    with pytest.raises(ValueError, match="thickness"):
        F.fragment_area([2], d0=2.0, thickness=0)


def test_cut_lattice_falls_into_two_fragments():
    nx, ny = 10, 10
    ids = np.arange(1, nx * ny + 1).reshape(ny, nx)
    right = np.column_stack([ids[:, :-1].ravel(), ids[:, 1:].ravel()])
    up = np.column_stack([ids[:-1, :].ravel(), ids[1:, :].ravel()])
    bonds = np.vstack([right, up])
    x = (np.arange(nx * ny) % nx) + 1  # x of atom id (1-based column)
    crossing = (x[bonds[:, 0] - 1] == 4) & (x[bonds[:, 1] - 1] == 5)
    br = np.zeros(crossing.sum(), dumps.BREAK_DTYPE)
    br["tag_lo"], br["tag_hi"] = bonds[crossing].T
    intact = dumps.intact_bonds(bonds, br)
    assert F.fragment_sizes(intact, nx * ny).tolist() == [60, 40]


# --------------------------------------------------------------------------- fits
def test_power_law_exponent_recovered_continuous_and_discrete():
    rng = np.random.default_rng(2024)
    x = (1.0 - rng.random(5000)) ** (-1.0 / 1.2)  # pdf ~ x^-2.2, x >= 1
    f = F.fit_power_law(x)
    assert abs(f.alpha - 2.2) < 0.1 and f.sigma < 0.05
    assert f.xmin < 3 and f.n_tail > 2000
    # a steep tail is not capped at 3 (powerlaw 2.0's default bound)
    y = 2.0 * (1.0 - rng.random(5000)) ** (-1.0 / 2.5)  # alpha = 3.5
    assert abs(F.fit_power_law(y).alpha - 3.5) < 0.1
    # discrete sizes (Zipf, p(s) ~ s^-2.2)
    s = st.zipf.rvs(2.2, size=5000, random_state=rng)
    fd = F.fit_power_law(s, discrete=True, unit="particles")
    assert abs(fd.alpha - 2.2) < 0.1 and fd.discrete and fd.unit == "particles"
    # large continuous sample: quantile scan for x_min
    z = 0.01 * (1.0 - rng.random(60000)) ** (-1.0 / 1.4)  # alpha = 2.4
    fz = F.fit_power_law(z)
    assert abs(fz.alpha - 2.4) < 0.05 and fz.xmin < 0.03
    # fixed x_min
    assert F.fit_power_law(x, xmin=1.0).xmin == 1.0


def test_power_law_tail_above_a_lognormal_body_and_the_lognormal_comparison():
    rng = np.random.default_rng(5)
    body = rng.lognormal(0.0, 0.4, 4000)
    tail = 4.0 * (1.0 - rng.random(4000)) ** (-1.0 / 1.2)  # alpha 2.2 above x = 4
    f = F.fit_power_law(np.concatenate([body, tail]))
    assert abs(f.alpha - 2.2) < 0.1 and 2.5 < f.xmin < 8
    # pure lognormal over a wide range: the comparison prefers the lognormal
    ln = rng.lognormal(0.0, 1.0, 5000)
    g = F.fit_power_law(ln, xmin=0.5)
    assert g.R_lognormal < 0 and g.p_lognormal < 0.05
    # pure power law: no significant preference for the lognormal
    x = (1.0 - rng.random(5000)) ** (-1.0 / 1.2)
    h = F.fit_power_law(x, xmin=1.0)
    assert h.R_lognormal > 0 or h.p_lognormal > 0.1


def test_power_law_pdf_overlays_the_histogram():
    rng = np.random.default_rng(11)
    x = (1.0 - rng.random(20000)) ** (-1.0 / 1.2)
    h = F.log_binned_pdf(x, n_bins=25)
    assert np.sum(h.pdf * np.diff(h.edges)) == pytest.approx(1.0)
    f = F.fit_power_law(x, xmin=1.0)
    mid = h.counts > 200
    np.testing.assert_allclose(f.pdf(h.centres[mid]), h.pdf[mid], rtol=0.15)
    s = st.zipf.rvs(2.2, size=20000, random_state=rng)
    hd = F.log_binned_pdf(s, discrete=True)
    assert np.sum(hd.pdf * np.diff(hd.edges)) == pytest.approx(1.0)
    fd = F.fit_power_law(s, discrete=True, xmin=1)
    assert fd.pdf(np.array([1.0]))[0] == pytest.approx(hd.pdf[0], rel=0.05)
    with pytest.raises(ValueError, match="data: 3 positive"):
        F.fit_power_law([1.0, 2.0, 3.0, -1.0])


def test_exponential_h0_recovered():
    rng = np.random.default_rng(8)
    h = 0.5 + rng.exponential(2.25, 4000)
    e = F.fit_exponential(h, threshold=0.5)
    assert e.h0 == pytest.approx(2.25, rel=0.03)
    assert e.sigma == pytest.approx(e.h0 / math.sqrt(4000))
    # a threshold inside the data uses only the tail (memorylessness: same h0)
    e2 = F.fit_exponential(h, threshold=3.0)
    assert e2.h0 == pytest.approx(2.25, rel=0.05) and e2.n < 4000
    hb = F.binned_pdf(h, bins=30)
    np.testing.assert_allclose(e.pdf(hb.centres[:8]), hb.pdf[:8], rtol=0.15)
    with pytest.raises(ValueError, match="threshold"):
        F.fit_exponential(h, threshold=1e6)


# --------------------------------------------------------------------------- keels
def _level_ice_with_keels(rng, keels):
    """Level ice (bottom at -9 m) on a 2 m grid of columns; keel columns deeper."""
    d0 = 2.0
    xs = np.arange(0.5, 40, 2.0)
    ys = np.arange(0.5, 20, 2.0)
    X, Y = np.meshgrid(xs, ys)
    cols = [np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, z)]) for z in (-8.0, -6.0, -4.0, -2.0, 0.0)]
    pos = np.vstack(cols)  # bottom layer z = -8, r = 1 -> draft 9 m
    extra = []
    for (ix, iy), h in keels.items():
        extra.append([xs[ix], ys[iy], -8.0 - h])
    pos = np.vstack([pos, extra])
    pos[:, :2] += rng.uniform(-0.3, 0.3, (len(pos), 2))
    return pos, d0


def test_keel_depths_from_particle_bottoms():
    rng = np.random.default_rng(1)
    keels = {(3, 2): 1.5, (4, 2): 3.0, (5, 2): 1.0, (12, 7): 4.0, (18, 0): 0.7}
    pos, d0 = _level_ice_with_keels(rng, keels)
    grid = F.Grid2D(0.0, 0.0, 2.0, 2.0, 20, 10)
    draft = F.ice_draft_map(pos, d0 / 2, grid)
    assert draft.shape == (10, 20)
    assert np.nanmedian(draft) == pytest.approx(9.0)
    h = F.keel_depths(draft)  # level draft = median = 9 m
    np.testing.assert_allclose(np.sort(h), sorted(keels.values()))
    # along x-profiles: the 1.5-3.0-1.0 ridge is one keel (3 m); 4 m and 0.7 m stand alone
    hp = F.keel_depths(draft, level_draft=9.0, method="peaks", axis="x")
    np.testing.assert_allclose(np.sort(hp), [0.7, 3.0, 4.0])
    assert F.keel_depths(draft, level_draft=9.0, threshold=1.2).size == 3
    # empty cells are NaN
    big = F.Grid2D(0.0, 0.0, 2.0, 2.0, 25, 10)
    assert np.isnan(F.ice_draft_map(pos, d0 / 2, big)[:, 21:]).all()
    with pytest.raises(ValueError, match="method"):
        F.keel_depths(draft, method="ridges")
    with pytest.raises(ValueError, match="positions must be an"):
        F.ice_draft_map(pos[:, :2], 1.0, grid)


def test_keel_pipeline_recovers_an_exponential_keel_population():
    rng = np.random.default_rng(4)
    n = 3000
    hs = rng.exponential(2.25, n)
    # one particle per cell at the level bottom, keels as deeper particles in other cells
    grid = F.Grid2D(0.0, 0.0, 1.0, 1.0, 100, 60)
    xy = np.column_stack([grid.x_centres[np.arange(grid.size) % 100], grid.y_centres[np.arange(grid.size) // 100]])
    z = np.full(grid.size, -4.0)
    z[:n] -= hs
    draft = F.ice_draft_map(np.column_stack([xy, z]), 0.5, grid)
    h = F.keel_depths(draft, level_draft=4.5, threshold=0.5)
    e = F.fit_exponential(h, threshold=0.5)
    assert e.h0 == pytest.approx(2.25, rel=0.05)


# --------------------------------------------------------------------------- strain
def test_affine_displacement_gives_the_strain_in_every_cell():
    rng = np.random.default_rng(9)
    X = rng.uniform(0, 1000, (6000, 3))
    H = np.array([[1.0e-3, 2.0e-3], [-5.0e-4, -1.5e-3]])
    X1 = X.copy()
    X1[:, :2] += X[:, :2] @ H.T + [3.0, -4.0]
    s = F.cell_strain(X, X1, 100.0, measure="small")
    assert s.exx.shape == (10, 10) and s.count.min() >= 20
    np.testing.assert_allclose(s.exx, 1.0e-3, atol=1e-12)
    np.testing.assert_allclose(s.eyy, -1.5e-3, atol=1e-12)
    np.testing.assert_allclose(s.exy, 0.75e-3, atol=1e-12)
    np.testing.assert_allclose(s.rotation, -1.25e-3, atol=1e-12)
    np.testing.assert_allclose(s.shear, math.hypot(1.25e-3, 0.75e-3), atol=1e-12)
    np.testing.assert_allclose(s.dilatation, -0.5e-3, atol=1e-12)
    vals = F.strain_changes(s)
    assert vals.size == 100 and np.allclose(vals, math.hypot(1.25e-3, 0.75e-3))


def test_green_strain_ignores_rigid_rotation():
    rng = np.random.default_rng(10)
    X = rng.uniform(0, 500, (3000, 2))
    th = 0.3
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    U = np.array([[1.01, 0.02], [0.0, 0.99]])
    Fm = R @ U
    s = F.cell_strain(X, X @ Fm.T + 7.0, F.Grid2D(0, 0, 100, 100, 5, 5))
    E = 0.5 * (Fm.T @ Fm - np.eye(2))
    np.testing.assert_allclose(s.exx, E[0, 0], atol=1e-12)
    np.testing.assert_allclose(s.eyy, E[1, 1], atol=1e-12)
    np.testing.assert_allclose(s.exy, E[0, 1], atol=1e-12)
    np.testing.assert_allclose(s.rotation, math.atan2(Fm[1, 0] - Fm[0, 1], Fm[0, 0] + Fm[1, 1]), atol=1e-12)
    # pure rotation: zero Green strain, not zero small strain
    r = F.cell_strain(X, X @ R.T, 100.0)
    assert np.nanmax(np.abs(r.shear)) < 1e-12 and np.nanmax(np.abs(r.dilatation)) < 1e-12
    assert np.nanmin(np.abs(F.cell_strain(X, X @ R.T, 100.0, measure="small").dilatation)) > 0.08


def test_strain_cells_without_a_fit_are_nan():
    # cell 0: 2 particles; cell 1: collinear particles; cell 2: fine
    X = np.array([[0.2, 0.2], [0.8, 0.7], [1.1, 0.5], [1.5, 0.5], [1.9, 0.5], [2.1, 0.1], [2.9, 0.2], [2.5, 0.9]])
    s = F.cell_strain(X, X * 1.01, F.Grid2D(0, 0, 1, 1, 3, 1))
    assert np.isnan(s.exx[0, 0]) and np.isnan(s.exx[0, 1])
    assert s.exx[0, 2] == pytest.approx(0.01 + 0.5 * 0.01**2)
    assert s.count.tolist() == [[2, 3, 3]]
    with pytest.raises(ValueError, match="same shape"):
        F.cell_strain(X, X[:3], 1.0)
    with pytest.raises(ValueError, match="measure"):
        F.cell_strain(X, X, 1.0, measure="log")


def test_strain_change_power_law_tail():
    rng = np.random.default_rng(12)
    # cells with power-law distributed shear-strain increments (alpha 2.4)
    g = F.Grid2D(0, 0, 10, 10, 70, 70)
    amp = 1e-4 * (1.0 - rng.random(g.size)) ** (-1.0 / 1.4)
    X = np.column_stack(
        [np.repeat(g.x_centres[None, :], 70, 0).ravel(), np.repeat(g.y_centres[:, None], 70, 1).ravel()]
    )
    pts, moved = [], []
    for dx, dy in ((-3, -3), (3, -3), (0, 3), (-2, 1)):
        p = X + [dx, dy]
        pts.append(p)
        moved.append(p + np.column_stack([amp * dy, amp * dx]))  # pure shear exy = amp
    s = F.cell_strain(np.vstack(pts), np.vstack(moved), g, measure="small")
    np.testing.assert_allclose(s.shear.ravel(), amp, rtol=1e-9)
    f = F.fit_power_law(F.strain_changes(s))
    assert abs(f.alpha - 2.4) < 0.1


# --------------------------------------------------------------------------- spectrum
def _one_over_k_field(n, dx, rng):
    w = rng.standard_normal((n, n))
    k = 2 * np.pi * np.fft.fftfreq(n, dx)
    K = np.hypot(k[:, None], k[None, :])
    K[0, 0] = np.inf
    return np.real(np.fft.ifft2(np.fft.fft2(w) * K**-0.5))


def test_spectrum_of_a_one_over_k_field():
    rng = np.random.default_rng(21)
    f = _one_over_k_field(512, 5.0, rng)
    k, P = F.radial_power_spectrum(f, 5.0)
    fit = F.fit_spectrum_slope(k, P)
    assert abs(fit.slope + 1.0) < 0.1
    assert fit.kmin == pytest.approx(4 * k.min()) and fit.kmax == pytest.approx(0.5 * k.max())
    # linear rings give the same slope
    kl, Pl = F.radial_power_spectrum(f, 5.0, bins="linear")
    assert abs(F.fit_spectrum_slope(kl, Pl).slope + 1.0) < 0.1
    assert k.max() <= math.pi / 5.0 + 1e-12


def test_spectrum_normalisation_on_white_noise():
    rng = np.random.default_rng(22)
    sigma, dx = 3.0, 2.0
    f = rng.normal(0.0, sigma, (256, 256))
    # flat at sigma^2 dx dy (rings of width dk: most hold many wavevectors)
    kl, Pl = F.radial_power_spectrum(f, dx, bins="linear")
    assert np.mean(Pl) == pytest.approx(sigma**2 * dx * dx, rel=0.03)
    # Parseval: the periodogram averages to the variance times the cell area
    kw, Pw = F.radial_power_spectrum(f, dx, window="hann", bins="linear")
    assert np.mean(Pw) == pytest.approx(sigma**2 * dx * dx, rel=0.05)
    k, P = F.radial_power_spectrum(f, dx)
    assert np.median(P) == pytest.approx(sigma**2 * dx * dx, rel=0.05)
    assert abs(F.fit_spectrum_slope(k, P).slope) < 0.1


def test_straight_cracks_give_one_over_k():
    rng = np.random.default_rng(23)
    g = F.Grid2D(0, 0, 10.0, 10.0, 256, 256)
    segs = []
    for _ in range(80):
        x0, y0 = rng.random(2) * 2560
        th = rng.random() * np.pi
        t = np.arange(0, rng.uniform(300, 1300), 2.0)
        segs.append(np.column_stack([(x0 + t * np.cos(th)) % 2560, (y0 + t * np.sin(th)) % 2560]))
    p = np.vstack(segs)
    dens = F.density_map(p[:, 0], p[:, 1], g)
    assert dens.sum() * g.cell_area == pytest.approx(len(p))
    k, P = F.radial_power_spectrum(dens, g.dx)
    assert abs(F.fit_spectrum_slope(k, P).slope + 1.0) < 0.15


# --------------------------------------------------------------------------- damage
def test_damage_map_of_a_checkerboard():
    nx = ny = 16
    ids = np.arange(1, nx * ny + 1)
    xy = np.column_stack([np.tile(np.arange(nx), ny), np.repeat(np.arange(ny), nx)]).astype(float)
    grid_ids = ids.reshape(ny, nx)
    bonds = np.vstack(
        [
            np.column_stack([grid_ids[:, :-1].ravel(), grid_ids[:, 1:].ravel()]),
            np.column_stack([grid_ids[:-1, :].ravel(), grid_ids[1:, :].ravel()]),
        ]
    )
    grid = F.Grid2D(-0.25, -0.25, 4.0, 4.0, 5, 4)  # last column beyond the ice
    mid = F.bond_midpoints(xy, ids, bonds)
    c = grid.cell_index(mid)
    ix, iy = c % grid.nx, c // grid.nx
    intact = (ix + iy) % 2 == 0
    # and half of the bonds of cell (iy=3, ix=1), an intact one
    special = np.flatnonzero(c == 3 * grid.nx + 1)
    intact[special[::2]] = False
    d = F.damage_map(xy, ids, bonds, intact, grid)
    expect = ((np.arange(5)[None, :] + np.arange(4)[:, None]) % 2 == 0).astype(float)
    expect[:, 4] = np.nan
    n_sp = special.size
    expect[3, 1] = (n_sp - len(special[::2])) / n_sp
    np.testing.assert_allclose(d, expect)
    with pytest.raises(ValueError, match="intact must be"):
        F.damage_map(xy, ids, bonds, intact[:-1], grid)


def test_grid_validation_and_indexing():
    g = F.Grid2D.covering(np.array([[0.0, 0.0], [10.0, 5.0]]), 2.5)
    assert g.shape == (3, 5)
    assert g.cell_index(np.array([[0.0, 0.0], [10.0, 5.0], [-1, 0], [np.nan, 1]])).tolist() == [0, 14, -1, -1]
    with pytest.raises(ValueError, match="dx"):
        F.Grid2D(0, 0, 0.0, 1.0, 2, 2)
    with pytest.raises(ValueError, match="cell"):
        F.Grid2D.from_bounds(0, 1, 0, 1, -1.0)


# --------------------------------------------------------------------------- figures
def _synthetic_statistics(rng):
    sizes = st.zipf.rvs(2.2, size=3000, random_state=rng)
    keels = rng.exponential(2.25, 800)
    dstrain = 1e-4 * (1.0 - rng.random(3000)) ** (-1.0 / 1.4)
    k, P = F.radial_power_spectrum(_one_over_k_field(128, 10.0, rng), 10.0)
    return sizes, keels, dstrain, (k, P)


def test_figure3_writes_a_png_with_the_fits(tmp_path):
    import matplotlib.image as mpimg

    from pyhidem.figures import figure3

    rng = np.random.default_rng(31)
    sizes, keels, dstrain, spec = _synthetic_statistics(rng)
    out = tmp_path / "fig3.png"
    fig = figure3(out, sizes=sizes, keels=keels, dstrain=dstrain, spectrum=spec, window_s=30.0, dpi=80)
    assert out.stat().st_size > 10_000
    img = mpimg.imread(out)
    w, h = fig.get_size_inches() * 80
    assert img.shape[:2] == (round(h), round(w)) and img.shape[2] in (3, 4)
    assert img[..., :3].std() > 0.05  # not a blank canvas
    # the panels' fits are the library's fits of the same data
    assert fig.fits["size"].alpha == pytest.approx(F.fit_power_law(sizes, discrete=True).alpha)
    assert abs(fig.fits["size"].alpha - 2.2) < 0.1
    assert fig.fits["keel"].h0 == pytest.approx(F.fit_exponential(keels).h0)
    assert abs(fig.fits["strain"].alpha - 2.4) < 0.1
    assert fig.fits["spectrum"].slope == pytest.approx(F.fit_spectrum_slope(*spec).slope)
    labels = [ax.get_xlabel() for ax in fig.axes]
    assert any("(particles)" in s for s in labels) and any("(m)" in s for s in labels)
    assert any("rad/m" in s for s in labels)
    assert all(ax.get_xscale() == "log" for ax in (fig.axes[0], fig.axes[2], fig.axes[3]))
    # panels without data still make a figure
    fig2 = figure3(tmp_path / "empty.png", sizes=sizes, size_unit="m2", dpi=50)
    assert fig2.fits["keel"] is None and (tmp_path / "empty.png").is_file()
    with pytest.raises(ValueError, match="size_unit"):
        figure3(None, sizes=sizes, size_unit="km")


def test_map_figures(tmp_path):
    import matplotlib.image as mpimg

    from pyhidem.figures import damage_map_figure, strain_map_figure

    rng = np.random.default_rng(32)
    g = F.Grid2D(0, 0, 10, 10, 20, 15)
    X = rng.uniform(0, [200, 150], (6000, 2))
    X1 = X + np.column_stack([1e-3 * np.tanh((X[:, 0] - X[:, 1]) / 10.0), np.zeros(len(X))])
    s = F.cell_strain(X, X1, g)
    strain_map_figure(s, tmp_path / "strain.png", window_s=30.0, dpi=60)
    strain_map_figure(s, tmp_path / "exy.png", quantity="exy", dpi=60)
    dm = rng.random(g.shape)
    damage_map_figure(dm, g, tmp_path / "damage.png", dpi=60)
    for name in ("strain.png", "exy.png", "damage.png"):
        assert mpimg.imread(tmp_path / name).shape[0] > 100
    with pytest.raises(ValueError, match="dmap has shape"):
        damage_map_figure(dm[:-1], g)


# --------------------------------------------------------------------------- a real run
def _pyhidem(*args: str, timeout: float) -> None:
    """The ``pyhidem`` command of this source tree (``python -m pyhidem.cli``);
    a failure fails the test with the command's output, it is never a skip."""
    from conftest import cli_command, source_env

    proc = subprocess.run(cli_command(*args), capture_output=True, text=True, timeout=timeout, env=source_env())
    if proc.returncode != 0:
        pytest.fail(
            f"pyhidem {' '.join(args)} failed (exit status {proc.returncode}):\n"
            f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
        )


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("tiny")
    run = d / "run"
    _pyhidem("deck", "sea-ice", "--size", "tiny", "--out", str(run), "--set", "dump_every=200", timeout=120)
    _pyhidem("run", str(run), "--quiet", timeout=300)
    return run


def test_readers_on_a_real_tiny_run(tiny_run, tmp_path):
    from pyhidem.datafile import read_data
    from pyhidem.figures import figure3

    frames = dumps.read_dumps(tiny_run)
    steps = [f.step for f in frames]
    assert steps == sorted(steps) and all(s % 200 == 0 for s in steps) and len(steps) >= 5
    data = read_data(tiny_run / "ice.data")
    for fr in frames:
        assert fr.names == ["id", "mol", "x", "y", "z", "vx", "vy", "vz", "c_nb"]
        np.testing.assert_array_equal(fr.ids, data.ids)
    br = dumps.read_break_log(tiny_run / "breaks.txt")
    assert len(br) > 0 and np.all(np.diff(br["step"]) >= 0)
    merged = dumps.merge_thermo(dumps.read_thermo(tiny_run / "log.lammps"), ["v_simt", "v_damage", "f_hidem_beam[1]"])
    # the damage the thermo reports equals bonds minus the logged breaks at that step
    for i in np.linspace(0, len(merged["Step"]) - 1, 6).astype(int):
        ok = dumps.intact_mask(data.bonds, br, step=int(merged["Step"][i]))
        d = ok.sum() / (len(ok) + data.n_bonds_left_out)
        assert d == pytest.approx(merged["v_damage"][i], abs=1e-9)
        assert (~ok).sum() == merged["f_hidem_beam[1]"][i]
    # c_nb (bonds per atom) of a dump equals the count from the intact list
    fr = frames[1]
    ok = dumps.intact_mask(data.bonds, br, step=fr.step)
    nb = np.bincount(data.bonds[ok].ravel(), minlength=data.ids.max() + 1)[fr.ids]
    np.testing.assert_array_equal(nb, fr["c_nb"])
    st_ = run_statistics(tiny_run, step=fr.step)
    assert st_.sizes.sum() == len(data.ids)
    assert st_.damage == pytest.approx(ok.sum() / (len(ok) + data.n_bonds_left_out))
    row = np.flatnonzero(merged["Step"] <= fr.step)[-1]
    if merged["Step"][row] == fr.step:
        assert st_.damage == pytest.approx(merged["v_damage"][row], abs=1e-9)
    fig = figure3(
        tmp_path / "fig3.png", sizes=st_.sizes, keels=st_.keels, dstrain=st_.dstrain, spectrum=(st_.k, st_.P), dpi=50
    )
    assert (tmp_path / "fig3.png").stat().st_size > 10_000 and len(fig.axes) == 4
