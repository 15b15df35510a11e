#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""Benchmark: building FCC ice bodies and writing their LAMMPS data files.

Two bodies of about ``--particles`` particles (default one million):

* ``slab``   : sea ice, 10 m thick, d0 = 1 m, perturbation 0.05 d0, porosity 0.1;
* ``raster`` : an ice shelf 100-200 m thick (a sloping, undulating surface and
  base on a 2-km-step raster), d0 = 5 m, perturbation 0.05 d0, porosity 0.1.

For each the script times (wall clock, one process):

* ``build``     : ``Slab.build()`` / ``RasterBody.build()`` (lattice, perturbation,
  KD-tree bonds, porosity); ``bonds`` is the KD-tree search alone, timed again
  on the built positions;
* ``write``     : :func:`pyhidem.datafile.write_data`;
* ``read (py)`` : :func:`pyhidem.datafile.read_data`;
* ``read (lmp)``: with ``--lammps``, LAMMPS ``read_data`` of the file (the
  ``read_data CPU`` line of a serial ``lmp``),

and checks the requirement "one million particles and their bonds built and
written in under a minute". The markdown table goes to bench/out/lattice.md.

Usage:  .venv/bin/python bench/bench_lattice.py [--particles N] [--lammps] [--keep DIR]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from benchutil import cpu_model, write_report  # noqa: E402  (bench/ is on sys.path)

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pyhidem.datafile import read_data, write_data  # noqa: E402
from pyhidem.lattice import SQRT2, RasterBody, Slab, fcc_bonds  # noqa: E402

LIMIT_S = 60.0


def make_slab(n: int) -> Slab:
    d0, t = 1.0, 10.0
    # particles = (L/h)^2 * (t/h) / 2 with h = d0/sqrt2
    h = d0 / SQRT2
    side = h * math.sqrt(2.0 * n / round(t / h))
    return Slab(lx=side, ly=side, thickness=t, d0=d0, perturbation=0.05, porosity=0.1, seed=1)


def make_raster(n: int) -> RasterBody:
    d0 = 5.0
    h = d0 / SQRT2
    mean_t = 150.0
    side = h * math.sqrt(2.0 * n / (mean_t / h))
    dx = side / 40.0
    x = np.arange(41) * dx
    X, Y = np.meshgrid(x, x)
    thick = 100.0 + 100.0 * X / side + 10.0 * np.sin(2 * np.pi * Y / side) * (X / side)
    thick -= thick.mean() - mean_t
    base = -0.9 * thick
    surface = base + thick
    return RasterBody(surface, base, dx=dx, d0=d0, perturbation=0.05, porosity=0.1, seed=1)


def lammps_read(path: Path) -> tuple[float, int, int]:
    deck = f"""units si
atom_style bpm/sphere
boundary f f f
newton on off
special_bonds lj 0 1 1 coul 1 1 1
read_data {path.name}
"""
    (path.parent / "in.read").write_text(deck)
    lmp = Path(sys.executable).parent / "lmp"
    env = dict(os.environ, OMP_NUM_THREADS="1")
    t = time.perf_counter()
    p = subprocess.run(
        [str(lmp), "-in", "in.read", "-log", "none"], cwd=path.parent, capture_output=True, text=True, env=env
    )
    wall = time.perf_counter() - t
    if p.returncode:
        raise RuntimeError(p.stdout[-2000:] + p.stderr[-2000:])
    m = re.search(r"read_data CPU = ([0-9.eE+-]+)", p.stdout)
    na = int(re.search(r"^\s+(\d+) atoms$", p.stdout, re.M).group(1))
    nb = int(re.search(r"^\s+(\d+) bonds$", p.stdout, re.M).group(1))
    return (float(m.group(1)) if m else wall), na, nb


def run_case(name: str, geom, workdir: Path, with_lammps: bool) -> dict:
    t0 = time.perf_counter()
    body = geom.build()
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    fcc_bonds(body.positions, body.d0)
    t_bonds = time.perf_counter() - t0
    path = workdir / f"{name}.data"
    t0 = time.perf_counter()
    info = write_data(path, body)
    t_write = time.perf_counter() - t0
    t0 = time.perf_counter()
    back = read_data(path)
    t_read = time.perf_counter() - t0
    assert back.positions.shape[0] == body.n_particles and back.bonds.shape[0] == body.n_bonds
    assert np.array_equal(back.positions, body.positions)
    res = dict(
        name=name,
        n=body.n_particles,
        bonds=body.n_bonds,
        left_out=info.n_bonds_left_out,
        build=t_build,
        bonds_t=t_bonds,
        write=t_write,
        read=t_read,
        size=path.stat().st_size,
        lmp=None,
    )
    if with_lammps:
        t_lmp, na, nb = lammps_read(path)
        assert (na, nb) == (body.n_particles, body.n_bonds), (na, nb)
        res["lmp"] = t_lmp
    path.unlink()
    print(f"{name}: {res}", flush=True)
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=float, default=1e6, help="particles per body")
    ap.add_argument("--lammps", action="store_true", help="also time LAMMPS read_data")
    ap.add_argument("--keep", default=None, help="folder for the data files (default: a temp dir)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "out" / "lattice.md"))
    args = ap.parse_args(argv)
    n = int(args.particles)

    with tempfile.TemporaryDirectory() as tmp:
        work = Path(args.keep or tmp)
        work.mkdir(parents=True, exist_ok=True)
        results = [
            run_case("slab", make_slab(n), work, args.lammps),
            run_case("raster", make_raster(n), work, args.lammps),
        ]

    lines = [
        "# FCC ice bodies: build and data-file write\n",
        f"- date: {_dt.datetime.now().astimezone().isoformat(timespec='seconds')}",
        f"- machine: {platform.node()}, {cpu_model()}, {os.cpu_count()} cores, {platform.platform()}",
        f"- python {platform.python_version()}, numpy {np.__version__}, "
        f"scipy {__import__('scipy').__version__}; one process, wall clock",
        "- slab: sea ice 10 m thick, d0 = 1 m; raster: ice shelf 100-200 m thick, d0 = 5 m; "
        "both with perturbation 0.05 d0 and porosity 0.1",
        "- build = lattice + perturbation + KD-tree bonds + porosity (bonds: the KD-tree "
        "search alone); write = `write_data` (atom_style bpm/sphere, Bonds section); "
        "read (py) = `read_data`; read (lmp) = LAMMPS `read_data CPU`, serial\n",
        "| body | particles | bonds written | bonds left out | build (s) | of which bonds (s) "
        "| write (s) | build + write (s) | file (MB) | read (py) (s) | read (lmp) (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    ok = True
    for r in results:
        total = r["build"] + r["write"]
        # the requirement is for one million particles: scale linearly
        ok &= total * 1e6 / r["n"] < LIMIT_S
        lmp = f"{r['lmp']:.2f}" if r["lmp"] is not None else "-"
        lines.append(
            f"| {r['name']} | {r['n']} | {r['bonds']} | {r['left_out']} | "
            f"{r['build']:.2f} | {r['bonds_t']:.2f} | {r['write']:.2f} | {total:.2f} | "
            f"{r['size'] / 1e6:.0f} | {r['read']:.2f} | {lmp} |"
        )
    lines.append("")
    lines.append(
        f"- requirement (1e6 particles and their bonds built and written in < "
        f"{LIMIT_S:.0f} s): {'met' if ok else 'NOT met'}"
    )
    text = "\n".join(lines) + "\n"
    write_report(args.out, text)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
