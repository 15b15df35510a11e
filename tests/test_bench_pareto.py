"""The Pareto-front marking of bench/bench_pareto.py (no timing here)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))
from bench_pareto import pareto  # noqa: E402


def test_front_keeps_only_undominated_points():
    pts = [(1.0, 0.5), (2.0, 0.1), (3.0, 0.1), (1.5, 0.6), (4.0, 0.01), (1.0, 0.5)]
    front = pareto(pts)
    # (3, 0.1) is dominated by (2, 0.1); (1.5, 0.6) by (1, 0.5); equal points both stay
    assert front == [True, True, False, False, True, True]


def test_single_point_is_its_own_front():
    assert pareto([(5.0, 1.0)]) == [True]
