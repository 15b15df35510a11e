"""The finite-size trend (pyhidem.trend) against scipy's linear regression."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from pyhidem import study as S
from pyhidem.trend import PAPER_L_M, fit_size_trend

L = np.array([50.0, 100.0, 200.0, 400.0])


def test_slope_and_extrapolation_errors_are_scipys_linear_regression():
    """Four sizes with scatter: slope, its standard error, and the error of the
    line at 10 km (intercept and slope covariance) equal scipy.stats.linregress's
    to 1e-10 relative."""
    y = np.array([0.785, 0.77, 0.768, 0.751])
    t = fit_size_trend("d_frac", L, y, paper=0.74, limits=(0.0, 1.0))
    x = np.log10(L)
    r = stats.linregress(x, y)
    assert t.status == "fitted" and t.dof == 2
    assert t.slope_per_decade == pytest.approx(r.slope, rel=1e-10)
    assert t.slope_err == pytest.approx(r.stderr, rel=1e-10)
    xp = math.log10(PAPER_L_M)
    assert t.at_paper_L == pytest.approx(r.intercept + r.slope * xp, rel=1e-10)
    # var(a + b xp) = var(a) + xp^2 var(b) + 2 xp cov(a, b), cov(a, b) = -mean(x) var(b)
    var = r.intercept_stderr**2 + xp**2 * r.stderr**2 - 2 * xp * x.mean() * r.stderr**2
    assert t.at_paper_L_err == pytest.approx(math.sqrt(var), rel=1e-10)
    assert t.toward_paper is True
    assert "leaves the quantity's range" not in t.reason


def test_two_sizes_give_a_direction_without_uncertainty():
    t = fit_size_trend("d_frac", [50, 100], [0.8, 0.7], paper=0.74)
    assert t.status == "two sizes" and math.isnan(t.at_paper_L_err) and math.isnan(t.slope_err)
    assert t.slope_per_decade == pytest.approx(-0.1 / math.log10(2))
    assert "no uncertainty" in t.reason and t.toward_paper is True


def test_a_bound_at_any_size_is_not_extrapolated():
    t = fit_size_trend("drop", L, [1.8, 2.0, 2.3, 2.1], bounds=[True, False, False, False], paper=5.0)
    assert t.status == "bounds" and math.isnan(t.at_paper_L) and "L = 50 m" in t.reason


def test_an_extrapolation_outside_the_range_is_said_not_to_hold():
    t = fit_size_trend("d_frac", L, [0.9, 0.7, 0.52, 0.29], limits=(0.0, 1.0))
    assert t.at_paper_L < 0 and "cannot hold that far" in t.reason


def test_one_size_or_missing_values_give_no_trend_and_bad_widths_are_errors():
    t = fit_size_trend("d_frac", [50, 100], [0.8, float("nan")])
    assert t.status == "too few" and t.values == [0.8]
    with pytest.raises(ValueError, match="width > 0"):
        fit_size_trend("d_frac", [0, 100], [0.8, 0.7])
    with pytest.raises(ValueError, match="each L once"):
        fit_size_trend("d_frac", [50, 50], [0.8, 0.7])
    with pytest.raises(ValueError, match="same length"):
        fit_size_trend("d_frac", [50, 100], [0.8])


def test_the_report_carries_the_trend_of_a_size_series():
    """The committed sea-ice-rate member, and a copy of it at 100 m whose d_frac
    is 0.02 nearer the paper's: the report's trend rows say two sizes moving
    toward the paper, a drop of bounds is not extrapolated, and the band width
    is said not to be measured."""
    (m,) = json.loads((Path(__file__).parents[1] / "docs/reproduction/sea-ice-rate/summary.json").read_text())[
        "members"
    ]
    m2 = json.loads(json.dumps(m))
    toward = 0.02 if m["d_frac_rel"] < S.PAPER["d_frac"][0] else -0.02
    m2.update(L_m=100.0, member="L100", d_frac_rel=m["d_frac_rel"] + toward)
    trends = S.size_trends([m, m2], S.PAPER)
    assert trends["d_frac"]["status"] == "two sizes" and trends["d_frac"]["toward_paper"] is True
    assert trends["eta_drop_orders"]["status"] == "bounds"
    text = "\n".join(S._size_trend([m, m2], trends))
    assert "| d_frac (relative to the intact beams) |" in text and "two sizes" in text
    assert "shear-band width | - | - | - | - | not measured" in text
    json.dumps(trends)  # the summary's trend is JSON (no nan: None)
    assert "NaN" not in json.dumps(trends)
