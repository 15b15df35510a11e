"""Run time against error: G and eta of the sea-ice ``tiny`` preset, a floating
slab's draft and the cantilever's tip deflection, each against a converged
reference, as a function of cost.

G and eta (pre-fracture): the scene is loaded to eps_y = 1e-4 (no beam breaks;
the first break of the full run comes at eps_y = 5.7e-4), its final restart is
the checkpoint, and the probes of ``pyhidem.rheology`` run from it
(:mod:`pyhidem.probes`: G from an unloading ramp; eta from rate-controlled slow loading,
here over a strain of 1e-4, at two rates). One knob changes at a time from
pyhidem's defaults: the time-step safety factor (fraction of the Verlet
bound), the loading rate (the probes' rates follow it), the probes' hold
length, the beam damping, the particle size d0. The reference: safety 0.1,
loading 4x slower, holds 4x longer (20 transits), d0 as the preset (2 m);
d0 = 1 m (8x the particles) is reported against the same reference (a
discretisation difference, not a numerical error). Cost: atom-steps of all the
runs of one measurement (settle, load, three probes), and their wall time.

Floating slab (``pyhidem.validation.FloatingSlab``) and cantilever
(``Cantilever``): the safety factor; reference = the analytic answer.

The Pareto front (no other point both cheaper and more accurate) is marked;
``dt=0.0001`` is the same scene at HiDEM's fixed 1e-4 s step. The defaults are
checked against the acceptance rule: G within 1 % of the reference and eta
within a factor ETA_FACTOR, at the lowest cost that achieves it. Writes bench/out/pareto.md, .png and .json.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchutil import cpu_model, write_report  # noqa: E402

from pyhidem.deck import write_scene  # noqa: E402
from pyhidem.launch import run_deck  # noqa: E402
from pyhidem.rheology import analyze, run_probes  # noqa: E402
from pyhidem.scene import preset  # noqa: E402
from pyhidem.validation import Cantilever, FloatingSlab  # noqa: E402

_LOOP = re.compile(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms")
G_TOL = 0.01  # G within 1 % of the reference
ETA_FACTOR = 2.0  # eta within a factor 2 of the reference
PRE = dict(strain_max=1e-4)
REFERENCE = dict(safety=0.1, strain_rate=0.005, probe_G_transits=30.0)
# the tiny preset's own values of the parameters varied here
DEFAULT = {
    k: getattr(preset("sea-ice", "tiny"), k)
    for k in ("safety", "strain_rate", "probe_G_transits", "beam_damping", "d0")
}
VARIANTS = (
    [("safety", v) for v in (0.1, 0.25, 0.5, 0.9)]
    + [("strain_rate", v) for v in (0.005, 0.01, 0.04)]
    + [("probe_G_transits", v) for v in (4.0, 6.0, 20.0)]
    + [("beam_damping", v) for v in (0.02, 0.05, 0.2, 0.5)]
    + [("d0", 1.0)]
    + [("dt", 1.0e-4)]
)  # HiDEM's fixed step, the same physics


def atom_steps(out: str) -> float:
    return sum(float(m.group(3)) * float(m.group(4)) for m in _LOOP.finditer(out))


def measure(label: str, overrides: dict, work: Path) -> dict:
    """Pre-fracture G and eta of the tiny preset with ``overrides``: the run's
    final restart becomes checkpoint ``d1``, and the probes of
    :func:`pyhidem.rheology.run_probes` / :func:`~pyhidem.rheology.analyze`
    measure it."""
    scene = preset("sea-ice", "tiny", **{**PRE, **overrides})
    folder = work / label
    info = write_scene(scene, folder)
    t0 = time.perf_counter()
    cost = atom_steps(run_deck(None, folder, np=1))
    shutil.copy(folder / "checkpoints" / "final.restart", folder / "checkpoints" / "ckpt.d1.restart")
    for log in run_probes(folder, np=1, levels=["d1"], progress=None):
        cost += atom_steps(Path(log).read_text())
    wall = time.perf_counter() - t0
    r = analyze(folder, fit=False)[0]
    return {
        "label": label,
        "overrides": overrides,
        "dt_s": info.dt,
        "n_atoms": info.n_atoms,
        "atom_steps": cost,
        "wall_s": wall,
        "G_Pa": r.G_Pa,
        "eta_Pa_s": r.eta_Pa_s,
        "eta_resolved": bool(getattr(r, "eta_resolved", True)),
        "d_end": r.d_end,
    }


DAMAGED_REF = dict(safety=0.1)
DAMAGED_VARIANTS = [("default", {}), ("safety=0.25", dict(safety=0.25)), ("safety=0.5", dict(safety=0.5))]


def measure_damaged(label: str, overrides: dict, work: Path) -> dict:
    """The whole tiny protocol (loading to fracture, probes from every
    checkpoint): G and eta per checkpoint level, and the cost."""
    scene = preset("sea-ice", "tiny", **overrides)
    folder = work / ("damaged-" + label)
    info = write_scene(scene, folder)
    t0 = time.perf_counter()
    cost = atom_steps(run_deck(None, folder, np=1))
    for log in run_probes(folder, np=1, progress=None):
        cost += atom_steps(Path(log).read_text())
    wall = time.perf_counter() - t0
    levels = {
        r.level: {
            "d": r.d,
            "G_Pa": r.G_Pa,
            "eta_Pa_s": r.eta_Pa_s,
            "eta_resolved": bool(getattr(r, "eta_resolved", True)),
        }
        for r in analyze(folder, fit=False)
    }
    return {"label": label, "dt_s": info.dt, "atom_steps": cost, "wall_s": wall, "levels": levels}


def pareto(points: list[tuple[float, float]]) -> list[bool]:
    """True where no other point is at most as costly and at most as wrong, one strictly."""
    out = []
    for i, (c, e) in enumerate(points):
        out.append(not any((c2 <= c and e2 <= e and (c2 < c or e2 < e)) for j, (c2, e2) in enumerate(points) if j != i))
    return out


def validation_runs(work: Path) -> list[dict]:
    rows = []
    for s in (0.05, 0.1, 0.25, 0.5, 0.9):
        c = Cantilever(safety=s)
        t0 = time.perf_counter()
        out = run_deck(c.deck(), work / f"cant{s}")
        got = float(re.search(r"TIP_DEFLECTION_M (\S+)", out).group(1))
        rows.append(
            {
                "case": "cantilever",
                "safety": s,
                "default": s == Cantilever().safety,
                "atom_steps": atom_steps(out),
                "wall_s": time.perf_counter() - t0,
                "value": got,
                "reference": c.expected(),
                "err": abs(got / c.expected() - 1),
            }
        )
    for s in (0.1, 0.25, 0.5, 0.9):
        f = FloatingSlab(safety=s)
        deck, expected = f.write(work / f"slab{s}")
        t0 = time.perf_counter()
        out = run_deck(deck, work / f"slab{s}")
        got = float(re.search(r"DRAFT_M (\S+)", out).group(1))
        rows.append(
            {
                "case": "floating slab draft",
                "safety": s,
                "default": s == FloatingSlab().safety,
                "atom_steps": atom_steps(out),
                "wall_s": time.perf_counter() - t0,
                "value": got,
                "reference": expected,
                "err": abs(got / expected - 1),
            }
        )
    for case in {r["case"] for r in rows}:
        sub = [r for r in rows if r["case"] == case]
        for r, front in zip(sub, pareto([(r["atom_steps"], r["err"]) for r in sub])):
            r["front"] = front
    return rows


def plot(rows, ref, vrows, path: Path, dref=None, drows=()) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    for a, key, name in ((ax[0], "G_err", "G"),):
        for r in rows:
            mark = "*" if r["label"] == "default" else ("s" if r["front_" + name] else "o")
            a.loglog(
                r["atom_steps"],
                max(r[key], 1e-6),
                mark,
                ms=12 if mark == "*" else 7,
                color="C3" if r["front_" + name] else "C0",
            )
            a.annotate(r["label"], (r["atom_steps"], max(r[key], 1e-6)), fontsize=7)
        a.axvline(ref["atom_steps"], ls=":", color="k", label="reference cost")
        a.set(
            xlabel="cost (atom-steps)",
            ylabel=f"relative error of {name} (1)",
            title=f"sea-ice tiny, pre-fracture {name} (red: Pareto front, *: default)",
        )
        a.legend(fontsize=8)
    # eta after fracture (the pre-fracture creep is below resolution): worst factor over the checkpoints
    if dref is not None:
        for r in [dict(dref, label="reference", worst_eta_factor=1.0)] + list(drows):
            f = r.get("worst_eta_factor")
            if f is None:
                qs = [
                    r["levels"][k]["eta_Pa_s"] / dref["levels"][k]["eta_Pa_s"]
                    for k in dref["levels"]
                    if k in r["levels"]
                ]
                f = max(max(q, 1 / q) for q in qs) if qs and min(qs) > 0 else float("nan")
            ax[1].semilogx(
                r["atom_steps"], f, "*" if r["label"] == "default" else "o", ms=12 if r["label"] == "default" else 7
            )
            ax[1].annotate(r["label"], (r["atom_steps"], f), fontsize=8)
        ax[1].axhline(ETA_FACTOR, ls="--", color="C3", label=f"stated factor {ETA_FACTOR:g}")
        ax[1].set(
            xlabel="cost (atom-steps)",
            ylabel="worst eta / eta_ref factor over checkpoints (1)",
            title="sea-ice tiny, eta after fracture (*: default)",
        )
        ax[1].legend(fontsize=8)
    for case, m in (("cantilever", "o-"), ("floating slab draft", "s-")):
        sub = [r for r in vrows if r["case"] == case]
        ax[2].loglog([r["atom_steps"] for r in sub], [max(r["err"], 1e-9) for r in sub], m, label=case)
        for r in sub:
            ax[2].annotate(
                f"{r['safety']:g}" + (" (default)" if r["default"] else ""),
                (r["atom_steps"], max(r["err"], 1e-9)),
                fontsize=7,
            )
    ax[2].set(
        xlabel="cost (atom-steps)",
        ylabel="relative error against analytic (1)",
        title="validation scenes: time-step safety factor",
    )
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(HERE / "out" / "pareto.md"))
    ap.add_argument("--replot", action="store_true", help="only redraw the plot from the .json of a run")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.replot:
        d = json.loads(out.with_suffix(".json").read_text())
        plot(d["rows"], d["reference"], d["validation"], out.with_suffix(".png"), d["damaged_reference"], d["damaged"])
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        ref = measure("reference", REFERENCE, work)
        print(f"reference: G {ref['G_Pa']:.6g} Pa eta {ref['eta_Pa_s']:.4g} Pa s", flush=True)
        rows = [measure("default", {}, work)]
        for name, v in VARIANTS:
            rows.append(measure(f"{name}={v:g}", {name: v}, work))
            print(f"{rows[-1]['label']}: G {rows[-1]['G_Pa']:.6g} eta {rows[-1]['eta_Pa_s']:.4g}", flush=True)
        vrows = validation_runs(work)
        dref = measure_damaged("reference", DAMAGED_REF, work)
        drows = [measure_damaged(lbl, ov, work) for lbl, ov in DAMAGED_VARIANTS]
    for r in rows:
        r["G_err"] = abs(r["G_Pa"] / ref["G_Pa"] - 1)
        q = r["eta_Pa_s"] / ref["eta_Pa_s"]
        r["eta_ratio"] = q
        # eta counts only where both creep probes resolved it (else a lower bound)
        r["eta_valid"] = r["eta_resolved"] and ref["eta_resolved"] and q > 0
        r["eta_factor"] = max(q, 1 / q) if r["eta_valid"] else None
        r["eta_err"] = abs(q - 1) if r["eta_valid"] else float("inf")
    for name, key in (("G", "G_err"), ("eta", "eta_err")):
        for r, f in zip(rows, pareto([(r["atom_steps"], r[key]) for r in rows])):
            r["front_" + name] = f
    eta_rule = ref["eta_resolved"]
    ok = [
        r
        for r in rows
        if r["G_err"] <= G_TOL
        and r["d_end"] > 0.999
        and (not eta_rule or (r["eta_factor"] is not None and r["eta_factor"] <= ETA_FACTOR))
    ]
    cheapest = min(ok, key=lambda r: r["atom_steps"]) if ok else None
    default = rows[0]
    out.with_suffix(".json").write_text(
        json.dumps(
            {"reference": ref, "rows": rows, "validation": vrows, "damaged_reference": dref, "damaged": drows}, indent=1
        )
        + "\n"
    )

    lines = [
        "## Run time against error (Pareto front)",
        "",
        f"{platform.node()}, {cpu_model()}, {os.cpu_count()} cores, LAMMPS 22Jul2025 (PyPI wheel), "
        f"{datetime.date.today().isoformat()}, 1 rank. Plot: `bench/out/pareto.png` (make bench copies it to bench/pareto.png).",  # noqa: E501
        "",
        "### G and eta of the sea-ice `tiny` preset (pre-fracture, probes of `pyhidem.rheology`)",
        "",
        f"Loaded to eps_y = {PRE['strain_max']:g}, probes (`pyhidem.rheology.run_probes`, `analyze`) from "
        f"the final restart. Reference: safety {REFERENCE['safety']}, strain rate "
        f"{REFERENCE['strain_rate']} 1/s, G ramps of {REFERENCE['probe_G_transits']:g} transits: "
        f"G = {ref['G_Pa']:.6g} Pa, eta = {ref['eta_Pa_s']:.4g} Pa s"
        f"{'' if ref['eta_resolved'] else ' (creep not resolved: a lower bound, so eta is not judged)'}, cost {ref['atom_steps']:.3g} "  # noqa: E501
        f"atom-steps ({ref['wall_s']:.1f} s). Defaults: safety {DEFAULT['safety']:g}, strain rate "
        f"{DEFAULT['strain_rate']:g} 1/s, G ramps {DEFAULT['probe_G_transits']:g} transits, beam damping "
        f"{DEFAULT['beam_damping']:g}, d0 = {DEFAULT['d0']:g} m. Acceptance: G within "
        f"{G_TOL:.0%}, eta within a factor {ETA_FACTOR:g}, no beam broken.",
        "",
        "| variant | dt (s) | particles | cost (atom-steps) | wall (s) | G (Pa) | G error | eta (Pa s) "
        "| eta / reference | d at the end | on the G front | on the eta front | accepted |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: r["atom_steps"]):
        acc = r in ok
        lines.append(
            f"| {r['label']} | {r['dt_s']:.3e} | {r['n_atoms']} | {r['atom_steps']:.3g} | "
            f"{r['wall_s']:.1f} | {r['G_Pa']:.5g} | {r['G_err']:.2%} | {r['eta_Pa_s']:.3g} | "
            f"{r['eta_ratio']:.3g}{'' if r['eta_resolved'] else ' (lower bound)'} | {r['d_end']:.4f} | "
            f"{'yes' if r['front_G'] else ''} | {'yes' if r['front_eta'] else ''} | "
            f"{'yes' if acc else ''} |"
        )
    lines.append("")
    if cheapest is None:
        lines.append("- no variant meets the acceptance rule (G within 1 % and eta within the factor)")
    else:
        lines.append(
            f"- cheapest accepted variant: **{cheapest['label']}** ({cheapest['atom_steps']:.3g} atom-steps); "
            f"the defaults: {default['atom_steps']:.3g} atom-steps, G error {default['G_err']:.2%}, "
            f"eta {default['eta_ratio']:.3g} x the reference -> "
            + (
                "the defaults are the cheapest accepted point"
                if cheapest is default
                else (
                    "the defaults are accepted but not the cheapest"
                    if default in ok
                    else "the defaults are NOT accepted"
                )
            )
        )
    SAFE = 0.7  # half of the measured stability limit (1.4 x the bound, bench_timestep.py)

    def safety_of(r):
        return r["overrides"].get("safety", DEFAULT["safety"])

    safe_ok = [r for r in ok if safety_of(r) <= SAFE]
    if safe_ok:
        c2 = min(safe_ok, key=lambda r: r["atom_steps"])
        lines.append(
            f"- cheapest accepted variant that keeps the step at most half the measured stability limit "
            f"(safety <= {SAFE}): **{c2['label']}**, {default['atom_steps'] / c2['atom_steps']:.2f}x "
            "cheaper than the defaults"
        )
    front = (
        f"- defaults on the Pareto front of all variants: G {'yes' if default['front_G'] else 'no'}, "
        f"eta {'yes' if default['front_eta'] else 'no'}"
    )
    if not default["front_G"]:
        beaten_by = [
            r["label"]
            + ("" if r["d_end"] > 0.999 else " (breaks beams)")
            + (" (step above half the stability limit)" if safety_of(r) > SAFE else "")
            for r in rows
            if r is not default and r["atom_steps"] < default["atom_steps"] and r["G_err"] <= default["G_err"]
        ]
        front += f" (cheaper with a smaller G error: {', '.join(beaten_by)})"
    lines.append(front)
    adm = [r for r in rows if r["d_end"] > 0.999 and safety_of(r) <= SAFE]
    adm_front = dict(zip((id(r) for r in adm), pareto([(r["atom_steps"], r["G_err"]) for r in adm])))
    lines.append(
        "- defaults on the G front of the variants that break no beam and keep the step at most half "
        f"the measured stability limit: {'yes' if adm_front.get(id(default)) else 'no'}"
    )
    lv = [k for k in sorted(dref["levels"], key=lambda k: -float(k[1:])) if all(k in r["levels"] for r in drows)]
    lines += [
        "",
        "### eta (and G) after fracture: the whole `tiny` protocol, probes at every checkpoint",
        "",
        f"Reference: safety {DAMAGED_REF['safety']} ({dref['atom_steps']:.3g} atom-steps, "
        f"{dref['wall_s']:.0f} s). The fracture path itself depends on the step (which beam breaks "
        "first), so these ratios mix numerical error with the scatter of the fracture.",
        "",
        "| variant | dt (s) | cost (atom-steps) | wall (s) | "
        + " | ".join(f"{k}: d, G/ref, eta/ref" for k in lv)
        + " | worst eta factor |",
        "|---|---|---|---|" + "---|" * (len(lv) + 1),
    ]
    for r in [dict(dref, label="reference")] + drows:
        cells, worst = [], 1.0
        for k in lv:
            a, b = r["levels"][k], dref["levels"][k]
            q = a["eta_Pa_s"] / b["eta_Pa_s"]
            ok_eta = a["eta_resolved"] and b["eta_resolved"] and q > 0
            worst = max(worst, max(q, 1 / q) if ok_eta else float("inf"))
            cells.append(f"{a['d']:.3f}, {a['G_Pa'] / b['G_Pa']:.3f}, {q:.3f}{'' if ok_eta else ' (unresolved)'}")
        r["worst_eta_factor"] = worst
        lines.append(
            f"| {r['label']} | {r['dt_s']:.3e} | {r['atom_steps']:.3g} | {r['wall_s']:.0f} | "
            + " | ".join(cells)
            + f" | {worst:.3g} |"
        )
    d_def = drows[0]
    lines.append("")
    lines.append(
        f"- eta after fracture, defaults against the reference: worst factor {d_def['worst_eta_factor']:.3g} "
        f"over the checkpoints ({'within' if d_def['worst_eta_factor'] <= ETA_FACTOR else 'NOT within'} "
        f"the stated factor {ETA_FACTOR:g})"
    )
    lines += [
        "",
        "### Validation scenes: error against the analytic answer",
        "",
        "| scene | safety | cost (atom-steps) | wall (s) | value (m) | analytic (m) | rel. error | default | on the front |",  # noqa: E501
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in vrows:
        lines.append(
            f"| {r['case']} | {r['safety']:g} | {r['atom_steps']:.3g} | {r['wall_s']:.2f} | "
            f"{r['value']:.9g} | {r['reference']:.9g} | {r['err']:.2e} | "
            f"{'yes' if r['default'] else ''} | {'yes' if r['front'] else ''} |"
        )
    plot(rows, ref, vrows, out.with_suffix(".png"), dref, drows)
    write_report(out, "\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
