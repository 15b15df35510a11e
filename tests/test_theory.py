"""Tests of pyhidem.theory: eqs. (1)-(3), the sequence model, the laws and their fits.

Recovery tests build curves with known parameters, multiply them by lognormal
noise of 5 % (fixed seeds) and check the fitted values against stated
tolerances and against their own standard errors.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from pyhidem import theory as T
from pyhidem.figures import figure4
from pyhidem.theory import DomainError, FitError, InsufficientDataError, TheoryError

ETA0, G0, D_FRAC, X_SEA = 1e15, 1e9, 0.74, 0.02
NOISE = 0.05


def noisy(S, seed, noise=NOISE):
    rng = np.random.default_rng(seed)
    return np.asarray(S) * np.exp(noise * rng.standard_normal(np.shape(S)))


def run_damage(d_frac, x, d_b_min, n_intact=15, n_drop=10, n_post=15, d_low=0.4):
    """Damage levels of a synthetic run: intact, the drop resolved in log of
    the distance to its bottom d_end, and the post-fragmentation tail."""
    d_end = T.sequence_end(d_frac, x, d_b_min)
    drop = d_end + np.geomspace(max(1e-7, 10 * x * d_b_min), 0.8 * (d_frac - d_end), n_drop)
    return np.concatenate([np.linspace(1.0, d_frac + 0.005, n_intact), drop, np.linspace(d_end - 0.005, d_low, n_post)])


# ----------------------------------------------------------------------------- eqs 1-3
class TestSeriesCoupling:
    dd = np.linspace(0.05, 1.0, 9)[:, None]
    db = np.linspace(0.0, 1.0, 11)[None, :]

    def test_no_band_gives_diffuse(self):
        S = T.series_coupling(self.dd, self.db, 0.0, ETA0)
        np.testing.assert_allclose(S, np.broadcast_to(ETA0 * self.dd, S.shape), rtol=1e-15)

    def test_all_band_gives_band(self):
        S = T.series_coupling(self.dd, self.db, 1.0, ETA0)
        np.testing.assert_allclose(S, np.broadcast_to(ETA0 * self.db, S.shape), rtol=1e-15)

    @pytest.mark.parametrize("x", [0.0, 0.02, 0.3, 1.0])
    def test_equal_damage_gives_mean_field(self, x):
        d = np.linspace(0.0, 1.0, 21)
        np.testing.assert_allclose(T.series_coupling(d, d, x, G0), G0 * d, rtol=1e-14)

    def test_matches_literal_eq1(self):
        rng = np.random.default_rng(0)
        dd, db, x = rng.uniform(0.01, 1, 50), rng.uniform(0.01, 1, 50), rng.uniform(0, 1, 50)
        Sd, Sb = ETA0 * dd, ETA0 * db
        literal = Sb / (x + (Sb / Sd) * (1 - x))
        np.testing.assert_allclose(T.effective_modulus(Sd, Sb, x), literal, rtol=1e-13)
        np.testing.assert_allclose(T.series_coupling(dd, db, x, ETA0), literal, rtol=1e-13)

    def test_broken_band_gives_zero_without_warnings(self):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with np.errstate(all="raise"):
                S = T.series_coupling(0.7, np.zeros(4), np.array([1e-6, 0.02, 0.5, 1.0]), ETA0)
                assert np.all(S == 0.0)
                # no band and a broken "band": diffuse value (l/L = 0 means no band)
                assert T.series_coupling(0.7, 0.0, 0.0, ETA0) == pytest.approx(0.7 * ETA0)
                # everything broken
                assert T.series_coupling(0.0, 0.0, 0.3, ETA0) == 0.0
                assert T.effective_modulus(0.0, 5.0, 0.5) == 0.0
                assert T.effective_modulus(0.0, 5.0, 1.0) == 5.0

    def test_spanning_crack_limit(self):
        # l -> 0+ with S_b = 0: S = 0 for any finite band, S_d only at exactly 0
        x = np.geomspace(1e-12, 1e-1, 12)
        assert np.all(T.series_coupling(0.9, 0.0, x) == 0.0)

    def test_series_is_below_both_and_scalar_out(self):
        S = T.series_coupling(0.8, 0.3, 0.2, 2.0)
        assert isinstance(S, float)
        assert 2.0 * 0.3 < S < 2.0 * 0.8

    @pytest.mark.parametrize(
        "args", [(0.5, 0.5, 1.2), (0.5, 0.5, -0.1), (1.1, 0.5, 0.1), (0.5, -0.2, 0.1), (np.nan, 0.5, 0.1)]
    )
    def test_domain_errors(self, args):
        with pytest.raises(DomainError):
            T.series_coupling(*args)
        assert issubclass(DomainError, ValueError) and issubclass(DomainError, TheoryError)

    def test_negative_modulus(self):
        with pytest.raises(DomainError, match="S0"):
            T.series_coupling(0.5, 0.5, 0.1, -1.0)
        with pytest.raises(DomainError, match="S_b"):
            T.effective_modulus(1.0, -1.0, 0.5)


class TestMeanDamage:
    def test_limits(self):
        dd, db = np.array([0.9, 0.5, 0.2]), np.array([0.1, 0.4, 0.0])
        np.testing.assert_allclose(T.mean_damage(dd, db, 0.0), dd)
        np.testing.assert_allclose(T.mean_damage(dd, db, 1.0), db)
        np.testing.assert_allclose(T.mean_damage(dd, dd, 0.37), dd)
        assert T.mean_damage(0.74, 0.0, 0.02) == pytest.approx(0.74 * 0.98)

    def test_band_damage_inverts(self):
        db = np.linspace(0, 0.74, 9)
        d = T.mean_damage(0.74, db, 0.02)
        np.testing.assert_allclose(T.band_damage(d, 0.74, 0.02), db, atol=1e-12)

    def test_band_damage_errors(self):
        with pytest.raises(DomainError, match="l_over_L > 0"):
            T.band_damage(0.5, 0.5, 0.0)
        with pytest.raises(DomainError, match="not reachable"):
            T.band_damage(0.3, 0.74, 0.02)  # would need d_b < 0
        with pytest.raises(DomainError):
            T.mean_damage(0.5, 0.5, 2.0)


# ----------------------------------------------------------------------------- sequence
class TestSequence:
    def test_state_satisfies_eq3_and_branches(self):
        d = np.linspace(0.0, 1.0, 2001)
        for x, dbm in [(0.02, 0.0), (0.02, 1e-3), (0.3, 0.1), (0.0, 0.0), (1.0, 0.0)]:
            d_d, d_b, br = T.sequence_state(d, D_FRAC, x, dbm)
            np.testing.assert_allclose(T.mean_damage(d_d, d_b, x), d, atol=1e-12)
            d_end = T.sequence_end(D_FRAC, x, dbm)
            assert np.all(br[d >= D_FRAC] == T.BRANCH_INTACT)
            assert np.all(br[(d < D_FRAC) & (d >= d_end)] == T.BRANCH_BAND)
            assert np.all(br[d < d_end] == T.BRANCH_POST)
            band = br == T.BRANCH_BAND
            if x > 0:
                assert np.all(d_d[band] == D_FRAC)  # the diffuse damage stops

    def test_curve_branches_and_continuity(self):
        x, dbm, c = 0.02, 1e-5, 8.0
        d_end = T.sequence_end(D_FRAC, x, dbm)
        d = np.linspace(0.3, 1.0, 5001)
        S = T.sequence_curve(d, ETA0, D_FRAC, x, dbm, c)
        np.testing.assert_allclose(S[d >= D_FRAC], ETA0 * d[d >= D_FRAC], rtol=1e-14)
        assert np.all(np.diff(S) >= 0)  # S falls as d falls, everywhere
        eps = 1e-14  # the band branch is steep: dS/dd ~ S0/(l/L)^2 at d_end
        for dj in (D_FRAC, d_end):
            lo, hi = T.sequence_curve(np.array([dj - eps, dj + eps]), ETA0, D_FRAC, x, dbm, c)
            assert lo == pytest.approx(hi, rel=1e-6)
        post = d < d_end
        slope = np.polyfit(d[post], np.log(S[post]), 1)[0]
        assert slope == pytest.approx(c, rel=1e-9)

    def test_continuation_without_c(self):
        d = np.linspace(0.3, 0.7, 50)
        assert np.all(T.sequence_curve(d, ETA0, D_FRAC, 0.02, 0.0) == 0.0)
        S = T.sequence_curve(d, ETA0, D_FRAC, 0.02, 1e-4)
        # band held at d_b_min, the diffuse damage falls again (eq. 3):
        d_d = (d - 0.02 * 1e-4) / 0.98
        np.testing.assert_allclose(S, ETA0 / (0.02 / 1e-4 + 0.98 / d_d), rtol=1e-12)
        # ... nearly flat at about eta0 d_b_min / (l/L)
        np.testing.assert_allclose(S, ETA0 * 1e-4 / 0.02, rtol=0.02)
        # no band at all: the mean field S0 d throughout
        np.testing.assert_allclose(T.sequence_curve(d, ETA0, D_FRAC, 0.0), ETA0 * d)

    def test_drop_width_is_small_for_thin_bands(self):
        for x in (0.005, 0.02, 0.1):
            assert D_FRAC - T.sequence_end(D_FRAC, x, 0.0) == pytest.approx(x * D_FRAC)

    def test_sequence_errors(self):
        with pytest.raises(DomainError):
            T.sequence_curve(0.5, ETA0, 1.5, 0.02)
        with pytest.raises(DomainError):
            T.sequence_curve(0.5, ETA0, 0.7, -0.02)
        with pytest.raises(DomainError):
            T.sequence_curve(1.5, ETA0, 0.7, 0.02)
        with pytest.raises(DomainError):
            T.sequence_curve(0.5, -ETA0, 0.7, 0.02)


class TestPaperNumbers:
    """eta0 = 1e15 Pa s, d_frac = 0.74, l/L = 0.02: a drop of ~5 decades."""

    def test_band_damage_for_five_decades(self):
        db = T.band_damage_for_drop(5.0, D_FRAC, X_SEA)
        assert db == pytest.approx(X_SEA * D_FRAC / (1e5 - 1 + X_SEA), rel=1e-12)
        assert 1.4e-7 < db < 1.6e-7  # the band is all but completely broken
        assert T.drop_orders(db, D_FRAC, X_SEA) == pytest.approx(5.0, abs=1e-9)
        d_end = T.sequence_end(D_FRAC, X_SEA, db)
        assert d_end == pytest.approx(0.7252, abs=1e-4)
        eta_hi, eta_lo = T.sequence_curve(np.array([D_FRAC, d_end]), ETA0, D_FRAC, X_SEA, db)
        assert eta_hi == pytest.approx(7.4e14)
        assert eta_lo == pytest.approx(7.4e9, rel=1e-6)
        # "almost discontinuous": 5 decades over Delta d = 0.0148 (> 300 decades per unit d)
        assert 5.0 / (D_FRAC - d_end) > 300

    def test_model_can_reach_and_exceed(self):
        db = np.geomspace(1e-12, D_FRAC, 200)
        orders = T.drop_orders(db, D_FRAC, X_SEA)
        assert np.all(np.diff(orders) < 0)  # deeper for a more broken band
        assert orders[0] > 5.0 and orders[-1] == pytest.approx(0.0, abs=1e-12)
        assert T.drop_orders(0.0, D_FRAC, X_SEA) == math.inf
        # the thin band bounds the drop for a given band damage: l/L = 0 gives none
        assert T.drop_orders(1e-7, D_FRAC, 0.0) == 0.0
        with pytest.raises(DomainError, match="needs a band"):
            T.band_damage_for_drop(5.0, D_FRAC, 0.0)
        with pytest.raises(DomainError):
            T.band_damage_for_drop(-1.0, D_FRAC, X_SEA)


# ----------------------------------------------------------------------------- laws
def test_laws():
    d = np.array([0.5, 0.7, 0.74, 0.8])
    pl = T.critical_power_law(d, 2.0, 0.74, 3.0)
    assert pl[0] == pytest.approx(2.0 * 0.24**-3) and np.isnan(pl[2]) and np.isnan(pl[3])
    np.testing.assert_allclose(T.exponential_law(d, 3.0, 5.0), 3.0 * np.exp(5.0 * d))
    np.testing.assert_allclose(T.maxwell_viscosity(d, ETA0, 4.0), ETA0 * d**4)


# ----------------------------------------------------------------------------- fits
SEQ_CASES = {
    # sea ice: thin band, five-decade drop
    "sea-ice": dict(
        S0=ETA0, d_frac=D_FRAC, l_over_L=X_SEA, d_b_min=float(T.band_damage_for_drop(5.0, D_FRAC, X_SEA)), c=8.0
    ),
    # shelf-like: wider band, shallower drop, later transition
    "wide-band": dict(S0=ETA0, d_frac=0.6, l_over_L=0.1, d_b_min=1e-4, c=5.0),
}
# tolerances: relative for S0, l/L, c; absolute for d_frac (damage) and drop (decades)
SEQ_TOL = dict(S0=0.03, l_over_L=0.12, c=0.12, d_frac=0.008, drop_orders=0.05)


@pytest.mark.parametrize("case", list(SEQ_CASES))
@pytest.mark.parametrize("seed", [1, 2])
def test_fit_sequence_recovers(case, seed):
    true = SEQ_CASES[case]
    d = run_damage(true["d_frac"], true["l_over_L"], true["d_b_min"])
    eta = noisy(T.sequence_curve(d, **true), seed)
    fit = T.fit_sequence(d, eta)
    true_drop = T.drop_orders(true["d_b_min"], true["d_frac"], true["l_over_L"])
    for name, truth in [
        ("S0", true["S0"]),
        ("l_over_L", true["l_over_L"]),
        ("c", true["c"]),
        ("d_frac", true["d_frac"]),
        ("drop_orders", true_drop),
    ]:
        est = getattr(fit, name)
        err = abs(est.value - truth) / (abs(truth) if name in ("S0", "l_over_L", "c") else 1.0)
        assert err < SEQ_TOL[name], f"{name}: {est} vs {truth}"
        assert abs(est.value - truth) < 4.0 * est.stderr, f"{name}: {est} vs {truth}"
    assert fit.S0.units == "Pa s" and fit.d_frac.units == "1"
    assert fit.n_in_drop >= 2
    lo, hi = fit.l_over_L_interval
    assert lo <= true["l_over_L"] <= hi and hi / lo < 1.5
    lo, hi = fit.d_frac_interval
    assert lo <= true["d_frac"] <= hi
    assert fit.rms_log10 < 2 * NOISE / math.log(10)
    # the fitted curve goes through the data
    np.testing.assert_allclose(np.log10(fit.curve(d)), np.log10(eta), atol=5 * NOISE)


@pytest.mark.parametrize("step", [0.02, 0.005])
def test_fit_sequence_unresolved_drop_is_flagged(step):
    # checkpoints every `step` in d: the whole drop (0.0148 wide) falls between two
    # samples or touches one; the local covariance of l/L means nothing then
    true = SEQ_CASES["sea-ice"]
    d = np.arange(1.0, 0.39, -step)
    eta = noisy(T.sequence_curve(d, **true), 0)
    fit = T.fit_sequence(d, eta)
    assert fit.n_in_drop < 2
    lo, hi = fit.l_over_L_interval
    assert lo <= X_SEA <= hi and hi / lo > 10  # only bounded, and it says so
    lo, hi = fit.d_frac_interval
    assert lo <= D_FRAC <= hi
    assert fit.drop_orders.value == pytest.approx(5.0, abs=0.1)  # the depth is measured
    assert fit.c.value == pytest.approx(8.0, rel=0.05)


def test_fit_sequence_with_sigma_and_bootstrap():
    true = SEQ_CASES["wide-band"]
    d = run_damage(true["d_frac"], true["l_over_L"], true["d_b_min"])
    eta = noisy(T.sequence_curve(d, **true), 7)
    cov = T.fit_sequence(d, eta, sigma=NOISE * eta, n_profile=0)
    boot = T.fit_sequence(d, eta, n_boot=40, seed=3, n_profile=0)
    assert math.isnan(boot.l_over_L_interval[0])  # scan skipped
    assert cov.stderr_method == "covariance" and boot.stderr_method.startswith("bootstrap(")
    assert abs(cov.l_over_L.value - 0.1) < 4 * cov.l_over_L.stderr
    # the two error estimates agree within a factor of a few
    ratio = boot.l_over_L.stderr / cov.l_over_L.stderr
    assert 0.2 < ratio < 5.0


def test_fit_sequence_excludes_bad_points_and_needs_enough():
    true = SEQ_CASES["wide-band"]
    d = run_damage(true["d_frac"], true["l_over_L"], true["d_b_min"])
    eta = noisy(T.sequence_curve(d, **true), 4)
    eta[[0, 5]] = [np.nan, -1.0]
    fit = T.fit_sequence(d, eta, n_profile=0)
    assert fit.n_excluded == 2 and fit.n_points == d.size - 2
    with pytest.raises(InsufficientDataError, match="need at least 7"):
        T.fit_sequence(d[:6], eta[1:7])
    with pytest.raises(DomainError, match=r"\[0, 1\]"):
        T.fit_sequence(np.append(d, 1.3), np.append(eta, 1e14))
    with pytest.raises(DomainError, match="same length"):
        T.fit_sequence(d, eta[:-1])
    assert issubclass(InsufficientDataError, ValueError)
    assert issubclass(FitError, RuntimeError)


@pytest.mark.parametrize("fit_d_frac,tol", [(False, 0.08), (True, 0.3)])
def test_fit_critical_recovers_gamma(fit_d_frac, tol):
    gamma, A = 3.0, 1e6
    d = D_FRAC - np.geomspace(2e-3, 0.15, 25)
    eta = noisy(T.critical_power_law(d, A, D_FRAC, gamma), 11)
    start = D_FRAC + 0.003 if fit_d_frac else D_FRAC
    fit = T.fit_critical(
        np.append(d, [0.8, 0.9]), np.append(eta, [8e14, 9e14]), start, window=(0.0, 0.2), fit_d_frac=fit_d_frac
    )
    assert fit.n_points == 25 and fit.n_excluded == 2  # the intact side is not used
    assert abs(fit.gamma.value - gamma) < tol
    assert abs(fit.gamma.value - gamma) < 4 * fit.gamma.stderr
    if fit_d_frac:
        assert abs(fit.d_frac.value - D_FRAC) < 2e-3
    else:
        assert fit.d_frac.stderr == 0.0
    with pytest.raises(InsufficientDataError):
        T.fit_critical(d, eta, D_FRAC, window=(0.0, 1e-3))
    with pytest.raises(DomainError):
        T.fit_critical(d, eta, D_FRAC, window=(0.2, 0.1))


def test_fit_decay_recovers_c():
    d = np.linspace(0.4, 0.72, 20)
    G = noisy(T.exponential_law(d, 2e6, 8.0), 5)
    fit = T.fit_decay(np.append(d, 0.9), np.append(G, 9e8), d_max=0.725)
    assert fit.n_points == 20 and fit.c.units == "1" and fit.A.units == "Pa"
    assert fit.c.value == pytest.approx(8.0, rel=0.03)
    assert abs(fit.c.value - 8.0) < 4 * fit.c.stderr
    with pytest.raises(InsufficientDataError, match="need at least 3"):
        T.fit_decay(d[:2], G[:2], d_max=1.0)


def test_fit_maxwell_recovers_alpha():
    d = np.linspace(0.3, 1.0, 30)
    eta = noisy(T.maxwell_viscosity(d, ETA0, 4.0), 6)
    fit = T.fit_maxwell(d, eta)
    assert fit.alpha.value == pytest.approx(4.0, abs=0.1)
    assert fit.eta0.value == pytest.approx(ETA0, rel=0.05)
    assert abs(fit.alpha.value - 4.0) < 4 * fit.alpha.stderr
    with pytest.raises(InsufficientDataError):
        T.fit_maxwell([0.0, 0.5], [1.0, 2.0])


def test_fit_intact():
    d = np.linspace(0.75, 1.0, 12)
    fit = T.fit_intact(np.append(d, 0.5), noisy(np.append(G0 * d, 1e7), 8), d_min=0.74)
    assert fit.S0.value == pytest.approx(G0, rel=0.03) and fit.n_points == 12


class TestAlphaFromSequence:
    def test_no_band_is_linear(self):
        assert T.alpha_from_sequence(0.0, D_FRAC, 1e-4) == pytest.approx(1.0, abs=1e-9)
        assert T.alpha_from_sequence(1.0, D_FRAC, 1e-4) == pytest.approx(1.0, abs=1e-9)

    def test_grows_with_band_width_at_fixed_band_damage(self):
        x = np.array([0.003, 0.01, 0.02, 0.05, 0.1])
        a = T.alpha_from_sequence(x, D_FRAC, 1e-4, d_min=0.5)
        assert np.all(np.diff(a) > 0)
        assert 5 < a[0] < a[-1] < 20

    def test_falls_with_band_width_at_fixed_drop(self):
        x = np.array([0.02, 0.1, 0.2])
        a = [T.alpha_from_sequence(xi, D_FRAC, T.band_damage_for_drop(5.0, D_FRAC, xi), d_min=0.5) for xi in x]
        assert np.all(np.diff(a) < 0)

    def test_matches_fit_maxwell_on_the_curve(self):
        d = np.linspace(0.5, 1.0, 400)
        eta = T.sequence_curve(d, ETA0, D_FRAC, 0.05, 1e-4)
        assert T.fit_maxwell(d, eta).alpha.value == pytest.approx(
            T.alpha_from_sequence(0.05, D_FRAC, 1e-4, d_min=0.5), rel=1e-6
        )

    def test_errors(self):
        with pytest.raises(DomainError):
            T.alpha_from_sequence(0.02, D_FRAC, 1e-4, d_min=0.8)
        with pytest.raises(DomainError):
            T.alpha_from_sequence(0.02, D_FRAC, 0.0)


# ----------------------------------------------------------------------------- whole run
@pytest.fixture(scope="module")
def sea_ice_run():
    """eta from the sea-ice sequence, G with only a 0.3-decade step, both
    decaying as exp(8 d) afterwards: tau_post = 10**(-5 + 0.3) * eta0/G0 s."""
    true = SEQ_CASES["sea-ice"]
    d = run_damage(true["d_frac"], true["l_over_L"], true["d_b_min"])
    eta = noisy(T.sequence_curve(d, **true), 21)
    dbG = float(T.band_damage_for_drop(0.3, D_FRAC, X_SEA))
    G = noisy(T.sequence_curve(d, G0, D_FRAC, X_SEA, dbG, 8.0), 22)
    return d, G, eta, T.fit_run(d, G, eta)


def test_fit_run(sea_ice_run, tmp_path):
    d, G, eta, fit = sea_ice_run
    assert fit.eta_sequence.l_over_L.value == pytest.approx(X_SEA, rel=0.12)
    assert fit.eta_sequence.d_frac.value == pytest.approx(D_FRAC, abs=0.008)
    assert fit.G_sequence.drop_orders.value == pytest.approx(0.3, abs=0.05)
    for part in (fit.eta_sequence, fit.G_sequence):
        assert all(
            math.isfinite(getattr(part, k).stderr) for k in ("S0", "d_frac", "l_over_L", "d_b_min", "c", "drop_orders")
        )
    assert fit.eta_exponential.c.value == pytest.approx(8.0, rel=0.1)
    assert fit.G_exponential.c.value == pytest.approx(8.0, rel=0.1)
    assert fit.G_intact.S0.value == pytest.approx(G0, rel=0.03)
    assert fit.eta_intact.S0.value == pytest.approx(ETA0, rel=0.03)
    tau_post = 10 ** (-5 + 0.3) * ETA0 / G0
    assert fit.tau_post.value == pytest.approx(tau_post, rel=0.05) and fit.tau_post.units == "s"
    assert fit.tau_intact.value == pytest.approx(ETA0 / G0, rel=0.05)
    assert fit.alpha.alpha.value > 7  # a 5-decade drop is far steeper than MEB's alpha
    assert fit.alpha_implied.value == pytest.approx(fit.alpha.alpha.value, rel=0.1)
    # JSON: valid (no NaN), round trip of the numbers
    text = fit.to_json(tmp_path / "fit.json")
    back = json.loads((tmp_path / "fit.json").read_text())
    assert json.loads(text) == back
    assert back["eta_sequence"]["l_over_L"]["units"] == "1"
    assert back["eta_sequence"]["S0"]["units"] == "Pa s"
    assert back["eta_sequence"]["d_frac"]["value"] == pytest.approx(fit.eta_sequence.d_frac.value)
    assert back["alpha_implied"]["stderr"] is None


def test_fit_run_notes_missing_parts():
    d = np.linspace(1.0, 0.8, 10)  # intact only: no tail, no tau_post
    fit = T.fit_run(d, G0 * d, ETA0 * d, fit_G_sequence=False)
    assert fit.G_exponential is None and "G_exponential" in fit.notes
    assert fit.tau_post is None and "tau_post" in fit.notes
    json.loads(fit.to_json())


def test_figure4_png(sea_ice_run, tmp_path):
    d, G, eta, fit = sea_ice_run
    path = figure4(d, G, eta, fit, tmp_path / "sub" / "fig4.png", title="synthetic", dpi=100)
    raw = path.read_bytes()
    assert raw[:8] == b"\x89PNG\r\n\x1a\n" and len(raw) > 20_000
    import matplotlib.image as mpimg

    img = mpimg.imread(path)
    assert img.shape[0] > img.shape[1] > 500  # three stacked panels
    two = figure4(d, G, eta, fit, tmp_path / "two.png", relaxation_panel=False, dpi=100)
    assert mpimg.imread(two).shape[0] < img.shape[0]


def test_figure4_draws_points_alone_when_too_few_to_fit(tmp_path):
    """Four probed levels are too few for the sequence fit: figure4 still draws
    the points (no curves) instead of failing."""
    import numpy as np

    d = np.array([0.88, 0.70, 0.52, 0.29])
    path = figure4(d, 1e9 * d, 1e15 * d, None, tmp_path / "f4.png")
    assert path.stat().st_size > 10_000
