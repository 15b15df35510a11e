#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-2.0-or-later
"""Benchmark: ``fix buoyancy`` against the upstream recipe (``fix addforce`` with
atom-style variables and ``ternary()``), side by side in one LAMMPS instance.

A 16 000-particle FCC slab (40 x 25 x 4 unit cells, 8 atomic layers, d0 = 1 m)
floats across the water level. Two cases, each with the equivalent recipe:

* ``buoyancy``       : the spherical-cap force and its energy;
* ``buoyancy+drag``  : plus linear + quadratic water drag relative to a current
  (rotational drag off, the recipe cannot apply torques).

Per case the script (1) checks that the fix and the recipe give the same
per-atom forces to 1e-12 relative, (2) times ``run N`` with ``fix nve/sphere``
and ``fix gravity`` for: nothing else (base), the fix, the recipe with energy,
the recipe without energy, interleaved over several rounds (median), and
(3) writes a markdown table to bench/out/buoyancy.md.

The cost of a force is its run time minus the base run time ("force-only");
the "Modify" section of LAMMPS's timer gives the same picture and is reported.

Usage:  HIDEM_PLUGIN_DIR=build/dev .venv/bin/python bench/bench_buoyancy.py [--steps N] [--rounds R]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import os
import platform
import re
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np
from benchutil import cpu_model, write_report  # noqa: E402  (bench/ is on sys.path)

RHO_W, RHO_I, G = 1025.0, 900.0, 9.81
D0 = 1.0
NX, NY, NZ = 40, 25, 4  # FCC unit cells: 4*40*25*4 = 16 000 particles
Z_W = 0.0
C_LIN, C_D, CUR = 500.0, 0.8, (0.3, -0.1)


def slab_commands():
    a = D0 * math.sqrt(2.0)
    rho_set = RHO_I * (D0**3 / math.sqrt(2.0)) / (math.pi / 6.0 * D0**3)  # V = m/rho_i = d0^3/sqrt2
    H = 2 * NZ * a / 2
    z_bottom = -RHO_I / RHO_W * H + a / 4  # float near equilibrium
    return f"""
units si
atom_style sphere
atom_modify map array
boundary p p f
lattice fcc {a!r}
region box block 0 {NX} 0 {NY} -10 10
region ice block 0 {NX} 0 {NY} 0 {NZ - 0.01}
create_box 1 box
create_atoms 1 region ice
set type 1 diameter {D0}
set type 1 density {rho_set!r}
displace_atoms all move 0 0 {z_bottom!r} units box
velocity all set 0.01 0.02 -0.03 units box
pair_style zero {1.2 * D0}
pair_coeff * *
neighbor {0.2 * D0} bin
fix nve all nve/sphere
fix g all gravity {G} vector 0 0 -1
timestep 1e-4
thermo 0
"""


def fix_line(drag: bool) -> str:
    s = f"fix bf all buoyancy {RHO_W} {RHO_I} {Z_W} {G}"
    if drag:
        s += f" linear {C_LIN} quadratic {C_D} current {CUR[0]} {CUR[1]} rotation 0"
    return s + "\nfix_modify bf energy yes\n"


def recipe_lines(drag: bool, energy: bool) -> str:
    c = RHO_W * G / RHO_I
    lines = [
        f"variable bh atom {Z_W!r}-z+radius",
        "variable bs atom ternary(v_bh<=0.0,0.0,ternary(v_bh>=2.0*radius,1.0,v_bh/(2.0*radius)))",
        "variable bfr atom v_bs*v_bs*(3.0-2.0*v_bs)",
    ]
    fz = f"{c!r}*mass*v_bfr"
    if drag:
        lines += [
            f"variable bux atom vx-{CUR[0]!r}",
            f"variable buy atom vy-{CUR[1]!r}",
            f"variable bk atom v_bfr*PI*radius*radius*({C_LIN!r}+{0.5 * RHO_W * C_D!r}*sqrt(v_bux*v_bux+v_buy*v_buy+vz*vz))",  # noqa: E501
            "variable bfx atom -v_bk*v_bux",
            "variable bfy atom -v_bk*v_buy",
            f"variable bfz atom {fz}-v_bk*vz",
        ]
        fxyz = "v_bfx v_bfy v_bfz"
    else:
        lines.append(f"variable bfz atom {fz}")
        fxyz = "0.0 0.0 v_bfz"
    fix = f"fix af all addforce {fxyz}"
    if energy:
        lines.append(
            "variable bu atom ternary(v_bh<=0.0,0.0,ternary(v_bh>=2.0*radius,"
            f"{c!r}*mass*(v_bh-radius),{c!r}*mass*2.0*radius*(v_bs*v_bs*v_bs*(1.0-0.5*v_bs))))"
        )
        fix += " energy v_bu\nfix_modify af energy yes"
    return "\n".join(lines) + "\n" + fix + "\n"


def clear_recipe() -> str:
    names = ["bh", "bs", "bfr", "bux", "buy", "bk", "bfx", "bfy", "bfz", "bu"]
    return "unfix af\n" + "".join(f"variable {n} delete\n" for n in names)


def load_lammps():
    """The ``lammps`` class, with the MPI library of the mpich wheel pre-loaded."""
    try:
        from pyhidem.engine import load_lammps as _load

        return _load()
    except ImportError:
        import ctypes
        import glob

        for lib in glob.glob(os.path.join(sys.prefix, "lib", "libmpi.so.12*")):
            ctypes.CDLL(lib, mode=ctypes.RTLD_GLOBAL)
            break
        from lammps import lammps

        return lammps


def forces_by_id(lmp):
    n = lmp.extract_global("nlocal")
    ids = np.array(lmp.numpy.extract_atom("id")[:n])
    f = np.array(lmp.numpy.extract_atom("f")[:n], copy=True)
    return f[np.argsort(ids)]


def parse_runs(log_text):
    """(loop time, Modify time) of every run in a LAMMPS log, in order."""
    out = []
    for blk in re.split(r"^Loop time of ", log_text, flags=re.M)[1:]:
        loop = float(blk.split()[0])
        m = re.search(r"^Modify\s*\|\s*([0-9.eE+-]+)", blk, re.M)
        out.append((loop, float(m.group(1)) if m else float("nan")))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=300, help="steps per timed run")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (median taken)")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "out" / "buoyancy.md"))
    ap.add_argument(
        "--plugin-dir",
        default=os.environ.get("HIDEM_PLUGIN_DIR"),
        help="folder with hidemplugin.so (default: $HIDEM_PLUGIN_DIR, else the installed one)",
    )
    args = ap.parse_args(argv)

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    lammps = load_lammps()
    if args.plugin_dir:
        # `import lammps` puts the installed plugin's folder first on LAMMPS_PLUGIN_PATH,
        # and LAMMPS keeps the first plugin of a name it loads: put ours in front after it
        rest = [p for p in os.environ.get("LAMMPS_PLUGIN_PATH", "").split(":") if p and p != args.plugin_dir]
        os.environ["LAMMPS_PLUGIN_PATH"] = ":".join([args.plugin_dir] + rest)

    tmp = Path(tempfile.mkdtemp(prefix="bench_buoyancy_"))
    logfile = tmp / "log.lammps"
    lmp = lammps(cmdargs=["-screen", "none", "-log", str(logfile), "-nocite"])
    lmp.commands_string(slab_commands())
    natoms = lmp.get_natoms()
    version = lmp.version()
    nprocs = lmp.extract_setting("world_size")
    steps = args.steps

    variants = ["base", "fix", "recipe+energy", "recipe"]

    def install(case_drag, variant):
        if variant == "fix":
            lmp.commands_string(fix_line(case_drag))
        elif variant.startswith("recipe"):
            lmp.commands_string(recipe_lines(case_drag, energy=variant == "recipe+energy"))

    def uninstall(variant):
        if variant == "fix":
            lmp.command("unfix bf")
        elif variant.startswith("recipe"):
            lmp.commands_string(clear_recipe())

    results = {}
    checks = {}
    order = []  # (case, variant) of each timed run, in log order
    for case, drag in (("buoyancy", False), ("buoyancy+drag", True)):
        # --- agreement of the forces (same positions and velocities) -------------------
        lmp.commands_string(fix_line(drag) + "run 0 post no")
        f_fix = forces_by_id(lmp)
        e_fix = lmp.extract_fix("bf", 0, 0)
        lmp.command("unfix bf")
        lmp.commands_string(recipe_lines(drag, energy=True) + "run 0 post no")
        f_rec = forces_by_id(lmp)
        e_rec = lmp.extract_fix("af", 0, 0)
        lmp.commands_string(clear_recipe())
        lmp.command("run 0 post no")
        f_base = forces_by_id(lmp)
        # compare the added force (total minus gravity) and the total
        add_fix, add_rec = f_fix - f_base, f_rec - f_base
        err_add = float(np.max(np.abs(add_fix - add_rec)) / np.max(np.abs(add_rec)))
        err_tot = float(np.max(np.abs(f_fix - f_rec) / np.maximum(np.abs(f_rec), 1e-300)))
        err_e = abs(e_fix - e_rec) / abs(e_rec)
        checks[case] = (err_add, err_tot, err_e)

        # --- timing, interleaved -------------------------------------------------------
        for r in range(args.rounds):
            for variant in variants:
                install(drag, variant)
                lmp.command(f"run {steps}")
                order.append((case, variant))
                uninstall(variant)
    lmp.close()

    runs = parse_runs(logfile.read_text())
    # drop the 'run 0' checks: they come first in each case
    timed = []
    i = 0
    for case in ("buoyancy", "buoyancy+drag"):
        i += 3
        n = args.rounds * len(variants)
        timed += runs[i : i + n]
        i += n
    assert len(timed) == len(order), (len(timed), len(order))
    for (case, variant), (loop, modify) in zip(order, timed):
        results.setdefault((case, variant), []).append((loop / steps, modify / steps))

    med = {k: (statistics.median(a for a, _ in v), statistics.median(b for _, b in v)) for k, v in results.items()}

    lines = []
    lines.append("# fix buoyancy vs fix addforce + atom-style variables\n")
    lines.append(f"- date: {_dt.datetime.now().astimezone().isoformat(timespec='seconds')}")
    lines.append(f"- machine: {platform.node()}, {cpu_model()}, {os.cpu_count()} cores, {platform.platform()}")
    lines.append(
        f"- LAMMPS: version {version} (Python module {sys.modules['lammps'].__version__}), "
        f"{nprocs} MPI rank(s), OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}"
    )
    lines.append(f"- plugin: {args.plugin_dir or 'installed pyhidem_lammps'}")
    lines.append(
        f"- system: FCC slab {NX}x{NY}x{NZ} cells, {natoms} particles, d0 = {D0} m, "
        f"rho_w = {RHO_W}, rho_i = {RHO_I}, z_w = {Z_W}; fix nve/sphere + fix gravity in every run"
    )
    lines.append(
        f"- timing: {args.rounds} interleaved rounds of `run {steps}` per variant, median; "
        "force-only = variant minus base\n"
    )
    lines.append(
        "| case | max rel. diff of the added force | max rel. diff per component of the total force | rel. diff of the energy |"  # noqa: E501
    )
    lines.append("|---|---|---|---|")
    for case, (ea, et, ee) in checks.items():
        lines.append(f"| {case} | {ea:.2e} | {et:.2e} | {ee:.2e} |")
    lines.append("")
    lines.append(
        "| case | variant | step (ms) | Modify (ms/step) | force-only (ms/step) | ns / particle | recipe / fix (force-only) | recipe / fix (whole step) |"  # noqa: E501
    )
    lines.append("|---|---|---|---|---|---|---|---|")
    ok = True
    summary = {}
    for case in ("buoyancy", "buoyancy+drag"):
        base = med[(case, "base")][0]
        t_fix = med[(case, "fix")][0] - base
        for variant in variants:
            step, modify = med[(case, variant)]
            only = step - base
            if variant == "base":
                lines.append(f"| {case} | {variant} | {1e3 * step:.4f} | {1e3 * modify:.4f} | - | - | - | - |")
                continue
            ratio_only = only / t_fix if variant != "fix" else 1.0
            ratio_step = step / med[(case, "fix")][0]
            lines.append(
                f"| {case} | {variant} | {1e3 * step:.4f} | {1e3 * modify:.4f} | {1e3 * only:.4f} | "
                f"{1e9 * only / natoms:.1f} | {ratio_only:.1f} | {ratio_step:.2f} |"
            )
            if variant == "recipe":
                summary[case] = (ratio_only, ratio_step)
        if checks[case][0] > 1e-12:
            ok = False
    lines.append("")
    for case, (ro, rs) in summary.items():
        lines.append(
            f"- {case}: the minimal recipe (force only, no energy) costs {ro:.1f}x the fix "
            f"per step (force-only), {rs:.2f}x for the whole step."
        )
        if ro < 5.0:
            ok = False
    lines.append(f"- requirement (forces agree to 1e-12, >= 5x cheaper): {'met' if ok else 'NOT met'}")
    text = "\n".join(lines) + "\n"
    write_report(args.out, text)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
