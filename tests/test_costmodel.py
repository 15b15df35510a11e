"""pyhidem.costmodel: the measured throughput and memory table, interpolated in
log(particles), and its use by the estimates."""

from __future__ import annotations

import math

import pytest

from pyhidem import costmodel
from pyhidem.deck import estimate
from pyhidem.scene import preset

TABLE = {
    "measured": "synthetic",
    "rows": [
        {"particles": 1e4, "ranks": 1, "atom_steps_per_core_s": 4e6, "bytes_per_particle": 4000.0},
        {"particles": 1e6, "ranks": 1, "atom_steps_per_core_s": 1e6, "bytes_per_particle": 1000.0},
        {"particles": 1e4, "ranks": 2, "atom_steps_per_core_s": 3e6, "bytes_per_particle": 5000.0},
    ],
}


def test_interpolation_is_exact_at_the_points_and_log_linear_between():
    assert costmodel.throughput(1e4, 1, TABLE) == pytest.approx(4e6)
    assert costmodel.throughput(1e6, 1, TABLE) == pytest.approx(1e6)
    # halfway in log(n): the geometric mean
    assert costmodel.throughput(1e5, 1, TABLE) == pytest.approx(math.sqrt(4e6 * 1e6))
    assert costmodel.memory_per_particle(1e5, 1, TABLE) == pytest.approx(2000.0)


def test_beyond_the_table_the_nearest_measurement_and_the_nearest_rank_count():
    assert costmodel.throughput(1e3, 1, TABLE) == pytest.approx(4e6)
    assert costmodel.throughput(1e8, 1, TABLE) == pytest.approx(1e6)
    assert costmodel.throughput(1e4, 8, TABLE) == pytest.approx(3e6)  # 2 ranks: the largest measured <= 8


def test_the_committed_model_is_measured_on_1_and_2_ranks_and_used_by_the_estimate():
    data = costmodel.load()
    assert {r["ranks"] for r in data["rows"]} >= {1, 2}
    assert all(r["atom_steps_per_core_s"] > 1e5 and r["bytes_per_particle"] > 100 for r in data["rows"])
    s = preset("sea-ice", "paper")
    est = estimate(s)
    assert est["atom_steps_per_core_s"] == pytest.approx(costmodel.throughput(est["particles"], 1))
    assert est["core_hours"] == pytest.approx(
        est["particles"] * est["steps"] / est["atom_steps_per_core_s"] / 3600.0, rel=1e-3
    )
    assert "bench_scaling" in est["cost_source"]


def test_an_estimate_beyond_the_measured_sizes_says_it_is_an_extrapolation():
    assert costmodel.outside(1e5, TABLE) is None
    assert "beyond the largest" in costmodel.outside(1e8, TABLE)
    assert "below the smallest" in costmodel.outside(10, TABLE)
