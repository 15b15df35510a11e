"""The collapse's energy against what it leaves: every collapse of the sweeps
kept by ``bench_fracture_dt.py`` (their ``.json`` next to their ``.md``), with B,
the elastic energy at the peak over the energy of breaking every intact beam
(:func:`pyhidem.rheology.collapse_energy_ratio`), computed from each row's peak
sigma_y, E_y and d_peak, and the share of the beams (d_end / d_peak) and of the
footprint (area_kept) the collapse left. A collapse: d fell 0.1 below d_peak
after the peak (the row's eps_avalanche). Rows without E_y (sweeps kept before
it was measured) are left out. Runs nothing (seconds).

    python bench/bench_collapse_energy.py bench/fracture_*_demo.json --out bench/collapse_energy_demo.md

The sweeps must be of the sea-ice ``demo`` scene (B takes its particle and beam
counts from the preset's lattice, at the row's L x L in a sweep of L; porosity
does not change them).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from pyhidem.deck import _build_body  # noqa: E402
from pyhidem.rheology import collapse_energy_ratio  # noqa: E402
from pyhidem.scene import preset  # noqa: E402

#: d_end / d_peak below which a collapse is called pulverised
PULVERISED = 0.1
#: the share of the footprint's cells kept (area_kept) below which a collapse that was not
#: pulverised is called crushed (a few floes) rather than fragments
CRUSHED = 0.1


def verdict(left: float, area_kept: float) -> str:
    """pulverised (d_end / d_peak < PULVERISED), crushed (more beams kept, but
    under CRUSHED of the footprint) or fragments."""
    if left < PULVERISED:
        return "pulverised"
    return "crushed" if area_kept < CRUSHED else "fragments"


def sweep_settings(md: Path) -> tuple[str, str]:
    """(the parameter varied, the settings fixed) from a sweep's report header."""
    head = md.read_text().splitlines()[0] if md.exists() else ""
    m = re.match(r"## Fracture against (\S+) \((.*), loaded to", head)
    if not m:
        return md.stem, ""
    fixed = m.group(2).split(", with ", 1)
    return m.group(1), fixed[1] if len(fixed) > 1 else ""


@functools.lru_cache(maxsize=None)
def _scene(L: float | None = None):
    """(scene, particles, lattice beams) of the sea-ice demo scene, widened to L x L if given."""
    scene = preset("sea-ice", "demo")
    if L is not None:
        scene = scene.replace(lx=float(L), ly=float(L))
    body = _build_body(scene).body
    return scene, body.n_particles, body.n_bonds_full


def collapses(paths: list[Path]) -> list[dict]:
    """One row per collapse in the sweeps' JSON files, with B (a sweep of L,
    ``bench_fracture_dt.py --vary L``, at each row's own footprint)."""
    out = []
    for path in paths:
        vary, fixed = sweep_settings(path.with_suffix(".md"))
        rows = json.loads(path.read_text())
        for r in rows["rows"] if isinstance(rows, dict) else rows:
            if not math.isfinite(r.get("eps_avalanche", float("nan"))) or not math.isfinite(r.get("E_y", float("nan"))):
                continue
            scene, n_atoms, n_lattice = _scene(r["value"] if vary == "L" else None)
            b = collapse_energy_ratio(scene, r["peak_Pa"], r["E_y"], r["d_peak"], n_atoms, n_lattice)
            left = r["d_end"] / r["d_peak"]
            kept = r.get("area_kept", float("nan"))
            out.append(
                dict(
                    sweep=f"{vary} = {r['value']}" + (f" ({fixed})" if fixed else ""),
                    seed=r["seed"],
                    peak_Pa=r["peak_Pa"],
                    eps_peak=r["eps_peak"],
                    B=b,
                    left=left,
                    area_kept=kept,
                    verdict=verdict(left, kept),
                )
            )
    return sorted(_same_runs_once(out), key=lambda r: r["B"])


def _same_runs_once(rows: list[dict]) -> list[dict]:
    """One row per run: sweeps that share their reference scene (the preset's
    demo at seed k) ran it again to the same peak; their names are joined."""
    seen: dict[tuple, dict] = {}
    for r in rows:
        key = (r["seed"], r["peak_Pa"], r["eps_peak"])
        if key in seen:
            seen[key]["sweep"] += f"; {r['sweep']}"
        else:
            seen[key] = r
    return list(seen.values())


def table(rows: list[dict]) -> str:
    lines = [
        "| run | seed | peak sigma_y (Pa) | eps_y at the peak | B | d_end / d_peak | area_kept | what it left |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['sweep']} | {r['seed']} | {r['peak_Pa']:.3g} | {r['eps_peak']:.3g} | {r['B']:.3g} "
            f"| {r['left']:.3f} | {r['area_kept']:.2f} | {r['verdict']} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweeps", nargs="+", type=Path, help="bench_fracture_dt.py JSON files")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    text = table(collapses(args.sweeps))
    print(text, end="")
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
