"""Does fracture converge with the time step (or with the loading rate, or
any scene parameter)? A sweep of one parameter (``--vary``, default
``safety``: the fraction of the beams' Verlet bound the time step is) over
several realisations (``seed``: the lattice perturbation and the porosity) of
one compression scene, each loaded to ``--strain-max`` without probes;
``--set name=value`` fixes other parameters (``floating=false``: no gravity
and buoyancy).

Per run (1 rank each, ``--jobs`` at a time; with ``--resume`` a folder whose
log ends with the deck's DONE line is read, not rerun): eps_y at the first break (from
the break log, interpolated on the thermo's time), eps_y when 1 % of the
beams have broken, the peak sigma_y (Pa), eps_y and d at the peak, eps_y where
d has fallen 0.1 below its value at the peak (the avalanche), d at the end and
the share of the footprint that keeps half its beams (``area_kept``: 1 - l/L for a
band of width l, about 0 crushed everywhere), ``B`` (the elastic energy at the
peak over the energy of breaking every intact beam:
:func:`pyhidem.study.run_energy_ratio`; where the ice failed);
and, before that, the slopes over eps_y 1e-4..4e-4 (:data:`pyhidem.rheology.ELASTIC_EPS`) of
sigma_y (``E_y``, Pa: the stiffness under the scene's confinement, sigma_x ~ const)
and of -eps_x (``nu_yx``, the lateral strain ratio).

Per value: the mean and the standard error over the seeds; per seed, the
difference from the smallest value's run of the same seed (the first, for words). Realisations of
one scene differ (the avalanche's end is chaotic), so a difference between
values is a result only where it exceeds both standard errors.

    python bench/bench_fracture_dt.py --size demo --seeds 1 2 3 4 5 6 \
        --values 0.7 0.35 0.175 --strain-max 0.004 --out bench/fracture_dt_demo.md
    python bench/bench_fracture_dt.py --size demo --seeds 1 2 3 --vary strain_rate \
        --values 2e-4 5e-5 --set floating=false --strain-max 0.004 --out bench/fracture_rate_dry.md
    python bench/bench_fracture_dt.py --size demo --seeds 1 2 --vary lattice_orientation \
        --values cube diagonal --strain-max 0.008 --out bench/fracture_orientation_demo.md
    python bench/bench_fracture_dt.py --size demo --seeds 1 2 --vary L \
        --values 50 100 200 --strain-max 0.006 --out bench/fracture_size_demo.md

(35 minutes on 2 cores for the first; its table is kept in
bench/fracture_dt_demo.md). ``make bench`` runs the tiny scene to its first
breaks (seconds). Writes bench/out/fracture_dt.md (and .json) unless told
otherwise.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchutil import cpu_model, write_report  # noqa: E402

from pyhidem.deck import write_scene  # noqa: E402
from pyhidem.dumps import merge_thermo, read_break_log, read_thermo  # noqa: E402
from pyhidem.launch import run_deck  # noqa: E402
from pyhidem.rheology import ELASTIC_EPS, loading_modulus, loading_peak  # noqa: E402
from pyhidem.scene import preset  # noqa: E402
from pyhidem.study import run_energy_ratio  # noqa: E402

COLUMNS = ("v_simt", "v_sigy", "v_epsy", "v_damage", "v_epsx")
METRICS = (
    "E_y",
    "nu_yx",
    "eps_first",
    "eps_1pct",
    "peak_Pa",
    "eps_peak",
    "d_peak",
    "eps_avalanche",
    "d_end",
    "area_kept",
    "B",
)
#: area_kept's cells (m) and the share of its beams a cell must keep to count
KEPT_CELL, KEPT_SHARE = 4.0, 0.5


def _tag(args) -> str:
    """The fixed --set items as part of a folder name."""
    return "".join("-" + item.replace("=", "") for item in args.set)


def _value(text: str) -> float | str:
    """A --values item: a number, or a word (``cube``) for a parameter that takes one."""
    try:
        return float(text)
    except ValueError:
        return text


def _name(value: float | str) -> str:
    return f"{value:g}" if isinstance(value, float) else value


def _reference(values: list) -> float | str:
    """The value the others are paired against: the smallest number, or the first word."""
    return min(values) if all(isinstance(v, float) for v in values) else values[0]


def _settings(vary: str, value: float | str) -> list[str]:
    """The ``name=value`` settings of one value of the swept parameter (``L``: both lx and ly)."""
    text = repr(value) if isinstance(value, float) else value
    return [f"lx={text}", f"ly={text}"] if vary == "L" else [f"{vary}={text}"]


def run_one(args, value: float | str, seed: int) -> dict:
    """Run (or read back) one member of the sweep; its metrics."""
    folder = Path(args.work) / f"{args.preset}-{args.size}{_tag(args)}-{args.vary}{_name(value)}-seed{seed}"
    scene = preset(args.preset, args.size, seed=seed, strain_max=args.strain_max, checkpoints=(0.01,))
    scene = scene.with_settings([*args.set, *_settings(args.vary, value)])
    log = folder / "log.lammps"
    if not (args.resume and log.exists() and "\nDONE step" in log.read_text()):
        info = write_scene(scene, folder, replace=True)
        run_deck(None, folder)
        dt = info.dt
    else:
        dt = json.loads((folder / "run.json").read_text())["dt_s"]
    out = metrics(folder)
    out.update(value=value, seed=seed, dt=dt)
    return out


def metrics(folder: Path) -> dict:
    """The sweep's measures of one run folder (see the module's docstring)."""
    blocks = [b for b in read_thermo(folder / "log.lammps") if all(c in b for c in COLUMNS)]
    th = merge_thermo(blocks, COLUMNS)
    t, s, e, d, ex = (th[c] for c in COLUMNS)
    breaks = read_break_log(folder / "breaks.txt")
    ip = int(np.argmax(s))
    d0 = d[0]
    out = dict(peak_Pa=float(s[ip]), eps_peak=float(e[ip]), d_peak=float(d[ip]), d_end=float(d[-1]))
    out["E_y"] = loading_modulus(e, s, before=ip)
    out["nu_yx"] = -loading_modulus(e, ex, before=ip)
    out["eps_first"] = float(np.interp(breaks["time"][0], t, e)) if len(breaks) else float("nan")
    below = np.nonzero(d < 0.99 * d0)[0]
    out["eps_1pct"] = float(e[below[0]]) if len(below) else float("nan")
    after = np.nonzero((np.arange(len(d)) > ip) & (d < d[ip] - 0.1))[0]
    out["eps_avalanche"] = float(e[after[0]]) if len(after) else float("nan")
    out["area_kept"] = area_kept(folder, breaks)
    # B where the ice failed before the loading stopped (no collapse to compare otherwise)
    b = None if loading_peak(s)[1] else run_energy_ratio(folder, {"v_epsy": e, "v_sigy": s, "v_damage": d}, ip)
    out["B"] = float("nan") if b is None else b
    return out


def area_kept(folder: Path, breaks) -> float:
    """The share of the slab's footprint (cells of :data:`KEPT_CELL` m over the
    particles' starting positions) that keeps at least :data:`KEPT_SHARE` of its
    beams at the end: 1 - l/L for a band of width l across a slab of width L,
    about 0 for a slab crushed everywhere."""
    from pyhidem.datafile import read_data
    from pyhidem.dumps import intact_mask
    from pyhidem.fragments import Grid2D, damage_map

    data = read_data(folder / "ice.data")
    grid = Grid2D.covering(data.positions, KEPT_CELL)
    local = damage_map(data.positions, data.ids, data.bonds, intact_mask(data.bonds, breaks), grid)
    local = local[np.isfinite(local)]
    return float((local >= KEPT_SHARE).mean())


def _mean_se(row: dict, name: str, values) -> None:
    """row[name], row[name_se], row[name_n]: the mean, standard error and
    count of the finite ``values``."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    row[name] = float(v.mean()) if len(v) else float("nan")
    row[name + "_se"] = float(v.std(ddof=1) / np.sqrt(len(v))) if len(v) > 1 else float("nan")
    row[name + "_n"] = len(v)


def summarise(rows: list[dict], values: list[float]) -> list[dict]:
    """Mean and standard error of each metric per value (NaN-aware)."""
    out = []
    for v in values:
        sel = [r for r in rows if r["value"] == v]
        row = dict(value=v, n=len(sel), dt=sel[0]["dt"] if sel else float("nan"))
        for m in METRICS:
            _mean_se(row, m, [r[m] for r in sel])
        out.append(row)
    return out


def paired(rows: list[dict], values: list) -> list[dict]:
    """Per value, the mean and standard error over the seeds of each metric's
    difference from the :func:`_reference` value's run of the same seed."""
    ref = {r["seed"]: r for r in rows if r["value"] == _reference(values)}
    out = []
    for v in values:
        row = dict(value=v)
        for m in METRICS:
            _mean_se(row, m, [r[m] - ref[r["seed"]][m] for r in rows if r["value"] == v and r["seed"] in ref])
        out.append(row)
    return out


def _fmt(v: float | str, se: float | None = None) -> str:
    if isinstance(v, str):
        return v
    if not np.isfinite(v):
        return "-"
    return f"{v:.4g}" if se is None or not np.isfinite(se) else f"{v:.4g} ± {se:.2g}"


#: what the varied parameter means, for the report's header
MEANING = {
    "safety": "the time step over the beams' Verlet bound (pyhidem's default 0.7)",
    "strain_rate": "the loading rate (1/s)",
    "L": "the slab's footprint L x L (m; lx = ly = L, the thickness and d0 the preset's)",
    "lattice_orientation": "the FCC lattice's axes (cube: along x, y, z; diagonal: turned 45 degrees about z)",
}


def report(args, rows: list[dict], summary: list[dict]) -> str:
    v = args.vary
    fixed = f", with {', '.join(args.set)}" if args.set else ""
    head = (
        f"## Fracture against {v} ({args.preset} `{args.size}`{fixed}, loaded to eps_y = {args.strain_max:g})\n\n"
        f"{datetime.date.today().isoformat()}, {cpu_model()}, 1 rank per run, {args.jobs} at a time. "
        f"{v} = {MEANING.get(v, 'the scene parameter varied')}; seed = the "
        "realisation (lattice perturbation, porosity). E_y, nu_yx: the slopes of sigma_y (Pa) and -eps_x "
        f"against eps_y over {ELASTIC_EPS[0]:g}-{ELASTIC_EPS[1]:g}; eps_first: eps_y at the first break; eps_1pct: "
        "1 % of the beams broken; peak sigma_y (Pa); eps_peak, d_peak at the peak; eps_avalanche: d 0.1 "
        f"below d_peak; d_end at the end; area_kept: the share of {KEPT_CELL:g} m cells (starting positions) "
        f"keeping {KEPT_SHARE:g} of their beams at the end; B: the elastic energy at the peak (sigma_peak^2 / 2 E_y "
        "over the ice's volume, a lower bound) over the energy of breaking every intact beam in tension, "
        "where the ice failed before the loading stopped.\n\n"
    )
    cols = ("seed", "dt") + METRICS
    lines = ["| " + " | ".join((v,) + cols) + " |", "|" + "---|" * (len(cols) + 1)]
    order = [s["value"] for s in summary]
    for r in sorted(rows, key=lambda r: (r["seed"], order.index(r["value"]))):
        lines.append("| " + " | ".join(_fmt(r[c]) for c in ("value",) + cols) + " |")
    lines += ["", "Mean ± standard error over the seeds (n = runs with a value):", ""]
    scols = ("n", "dt") + METRICS
    lines += ["| " + " | ".join((v,) + scols) + " |", "|" + "---|" * (len(scols) + 1)]
    for s in summary:
        cells = [_fmt(s["value"]), str(s["n"]), _fmt(s["dt"])]
        cells += [_fmt(s[m], s[m + "_se"]) + (f" (n={s[m + '_n']})" if s[m + "_n"] < s["n"] else "") for m in METRICS]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Paired by seed: the difference from {v} {_name(_reference(order))}, mean ± standard error:",
        "",
    ]
    lines += ["| " + " | ".join((v,) + METRICS) + " |", "|" + "---|" * (len(METRICS) + 1)]
    for p in paired(rows, [s["value"] for s in summary]):
        lines.append("| " + " | ".join([_fmt(p["value"])] + [_fmt(p[m], p[m + "_se"]) for m in METRICS]) + " |")
    return head + "\n".join(lines) + "\n"


#: the study's footprint (m), where the size trend is extrapolated to
PAPER_L = 10_000.0


def size_trend(rows: list[dict], to: float = PAPER_L) -> str:
    """For a sweep of ``L``: power laws of the peak stress and of B against L
    (least squares in log-log over every run, each seed a point), each with
    its slope's standard error and its value extrapolated to ``to`` m (an
    extrapolation over decades from a few sizes: its 1-sigma range is given,
    and it is no measurement). d_peak is not extrapolated: it is bounded by
    the lattice (2/3 of the intact beams once the family of beams with no y
    component has broken, bench/FINDINGS.md), not a power of L."""
    L = np.array([r["value"] for r in rows], float)
    lines = [
        "",
        f"Size trend (every run a point; slope ± standard error; extrapolated to L = {to:g} m, "
        "1-sigma range from the slope's and intercept's covariance):",
        "",
        f"| quantity | law | slope | at L = {to:g} m | 1-sigma range |",
        "|---|---|---|---|---|",
    ]
    for name in ("peak_Pa", "B"):
        y = np.array([r[name] for r in rows], float)
        ok = np.isfinite(y) & (y > 0)
        if ok.sum() < 4 or len(set(L[ok])) < 2:
            lines.append(f"| {name} | {name} ~ L^b | too few points ({ok.sum()}) | - | - |")
            continue
        x = np.log(L[ok])
        (b, a), cov = np.polyfit(x, np.log(y[ok]), 1, cov=True)
        xt = np.log(to)
        mean = a + b * xt
        sd = float(np.sqrt(cov[1, 1] + xt * xt * cov[0, 0] + 2 * xt * cov[0, 1]))
        lines.append(
            f"| {name} | {name} ~ L^b | {b:.3g} ± {np.sqrt(cov[0, 0]):.2g} | {np.exp(mean):.3g} | "
            f"{np.exp(mean - sd):.3g} - {np.exp(mean + sd):.3g} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="sea-ice")
    ap.add_argument("--size", default="demo")
    ap.add_argument("--strain-max", type=float, default=0.004)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument(
        "--vary", default="safety", help="the scene parameter swept (a field of Scene, or L: the footprint L x L)"
    )
    ap.add_argument(
        "--values", type=_value, nargs="+", default=[0.7, 0.35, 0.175], help="numbers, or words (cube diagonal)"
    )
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="fixed scene parameters")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--resume", action="store_true", help="read the runs already done in --work instead of rerunning")
    ap.add_argument("--work", default=str(HERE / "out" / "fracture_dt"))
    ap.add_argument("--out", default=str(HERE / "out" / "fracture_dt.md"))
    args = ap.parse_args(argv)
    todo = [(v, seed) for seed in args.seeds for v in args.values]
    with ThreadPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(lambda job: run_one(args, *job), todo))
    numeric = all(isinstance(v, float) for v in args.values)
    summary = summarise(rows, sorted(args.values, reverse=True) if numeric else list(args.values))
    text = report(args, rows, summary)
    if args.vary == "L":
        text += size_trend(rows)
    write_report(args.out, text)
    Path(args.out).with_suffix(".json").write_text(json.dumps(dict(rows=rows, summary=summary), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
