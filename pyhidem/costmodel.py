"""The measured cost model: whole-scene throughput and memory per particle.

``make bench`` (bench/bench_scaling.py) measures, on the compression scene of
the sea-ice preset at several sizes and on 1 and 2 ranks, the atom-steps per
core-second (LAMMPS's loop time of a short loading run times the ranks: set-up
and data-file reading outside it) and the memory per particle LAMMPS reports,
and writes them to
``pyhidem/cost_model.json``. :func:`throughput` and :func:`memory_per_particle`
interpolate that table in log(particles) (nearest end beyond it); the study
command and ``pyhidem deck`` estimate their costs with them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

__all__ = ["COST_MODEL", "load", "throughput", "memory_per_particle", "describe", "outside"]

#: the measured table, written by bench/bench_scaling.py
COST_MODEL = Path(__file__).with_name("cost_model.json")


def load(path=None) -> dict:
    """The cost model's table: ``{"rows": [{"particles", "ranks",
    "atom_steps_per_core_s", "bytes_per_particle"}, ...], "measured": ...}``."""
    p = Path(path) if path is not None else COST_MODEL
    data = json.loads(p.read_text())
    if not data.get("rows"):
        raise ValueError(f"{p}: no measured rows")
    return data


def _interp(rows: list[dict], n: float, key: str) -> float:
    pts = sorted((r["particles"], r[key]) for r in rows)
    if n <= pts[0][0]:
        return float(pts[0][1])
    if n >= pts[-1][0]:
        return float(pts[-1][1])
    for (n0, v0), (n1, v1) in zip(pts, pts[1:]):
        if n0 <= n <= n1:
            w = (math.log(n) - math.log(n0)) / (math.log(n1) - math.log(n0))
            return float(math.exp((1 - w) * math.log(v0) + w * math.log(v1)))
    raise AssertionError("unreachable")


def _rows(ranks: int, data: dict) -> list[dict]:
    have = sorted({r["ranks"] for r in data["rows"]})
    use = max([k for k in have if k <= ranks] or have[:1])
    return [r for r in data["rows"] if r["ranks"] == use]


def throughput(particles: float, ranks: int = 1, data: dict | None = None) -> float:
    """Atom-steps per core-second of the whole compression scene at
    ``particles`` on ``ranks`` (the measured rank count at or below it)."""
    data = load() if data is None else data
    return _interp(_rows(ranks, data), particles, "atom_steps_per_core_s")


def memory_per_particle(particles: float, ranks: int = 1, data: dict | None = None) -> float:
    """Bytes per particle LAMMPS allocates (all ranks together)."""
    data = load() if data is None else data
    return _interp(_rows(ranks, data), particles, "bytes_per_particle")


def describe(data: dict | None = None) -> str:
    """One line saying where the numbers come from."""
    data = load() if data is None else data
    sizes = sorted({r["particles"] for r in data["rows"]})
    return (
        f"measured by bench/bench_scaling.py on {data.get('measured', '?')} at "
        f"{', '.join(f'{n:,}' for n in sizes)} particles"
    )


def outside(particles: float, data: dict | None = None) -> str | None:
    """Why an estimate at ``particles`` is an extrapolation (beyond the
    measured sizes: the throughput there is the nearest measurement's, most
    likely optimistic above it, as the beams' data leave the cache), or None."""
    data = load() if data is None else data
    sizes = [r["particles"] for r in data["rows"]]
    if particles > 1.5 * max(sizes):
        return (
            f"extrapolated: {particles:,.0f} particles is beyond the largest measured size "
            f"({max(sizes):,}); the throughput there is likely lower"
        )
    if particles < min(sizes) / 1.5:
        return f"extrapolated: {particles:,.0f} particles is below the smallest measured size ({min(sizes):,})"
    return None
