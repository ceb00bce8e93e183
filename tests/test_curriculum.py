"""Flatness rules: Spearman and Kalman p_switch, the filter against statsmodels, configs."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import integrate, stats

from agileflight.config import ConfigError
from agileflight.curriculum.flatness import (
    KalmanFlatness,
    NeverSwitch,
    RandomSwitch,
    SpearmanFlatness,
    make_rule,
    spearman_rho,
    switching_config,
)


def feed(rule, values):
    return np.array([rule.update(v) for v in values])


# -- Spearman -------------------------------------------------------------------------------
def test_spearman_monotone_streams_give_rho_one():
    up = SpearmanFlatness()
    p = feed(up, np.linspace(-3.0, 50.0, 600) ** 3)  # monotone, not linear: ranks only
    assert up.rho == pytest.approx(1.0)
    assert p[-1] == pytest.approx(1.0 / 1001.0)
    down = SpearmanFlatness()
    feed(down, -np.arange(600.0))
    assert down.rho == pytest.approx(-1.0)
    assert down.p_switch == pytest.approx(1.0 / 1001.0)


def test_spearman_min_length_is_the_window_by_default():
    rule = SpearmanFlatness()
    p = feed(rule, np.zeros(600))
    assert np.all(p[:599] == 0.0)
    assert p[599] == 1.0  # a constant window is perfectly flat: rho = 0
    short = SpearmanFlatness(window=600, min_length=10)
    p = feed(short, np.arange(20.0))
    assert np.all(p[:9] == 0.0) and p[9] == pytest.approx(1.0 / 1001.0)


def test_spearman_flat_noisy_stream_matches_the_null_distribution():
    # Under no trend rho ~ N(0, 1/(l-1)); E[1/(1+alpha rho^2)] = 0.5745 for l=600, alpha=1000.
    sd = 1.0 / math.sqrt(599)
    expected = integrate.quad(lambda r: stats.norm.pdf(r, 0, sd) / (1 + 1000 * r * r), -1, 1)[0]
    assert expected == pytest.approx(0.5745, abs=1e-4)
    rng = np.random.default_rng(1)
    ps = []
    for _ in range(300):  # independent windows
        rule = SpearmanFlatness()
        feed(rule, 40.0 + 5.0 * rng.normal(size=600))
        ps.append(rule.p_switch)
    assert np.mean(ps) == pytest.approx(expected, abs=0.06)  # ~3.5 standard errors


def test_spearman_noisy_trend_gives_low_p_and_the_window_slides():
    rng = np.random.default_rng(2)
    rule = SpearmanFlatness()
    steep = 0.01 * np.arange(600) + rng.normal(size=600)  # 6 noise sd over the window
    feed(rule, steep)
    assert rule.rho > 0.8 and rule.p_switch < 2e-3
    flat = 6.0 + rng.normal(size=600)
    feed(rule, flat)  # the ramp has left the window: only the last 600 values count
    assert rule.rho == pytest.approx(stats.spearmanr(np.arange(600), flat).statistic, abs=1e-12)
    assert rule.p_switch == pytest.approx(1.0 / (1.0 + 1000.0 * rule.rho**2))
    assert spearman_rho([3.0, 3.0, 3.0]) == 0.0 and spearman_rho([1.0]) == 0.0


# -- Kalman: the filter against statsmodels ------------------------------------------------------
def _statsmodels_filter(y, sigma_obs, sigma_level, sigma_trend, prior_mean, prior_var, dt=1.0):
    from statsmodels.tsa.statespace.structural import UnobservedComponents

    mod = UnobservedComponents(y, level="lltrend")
    assert mod.param_names == ["sigma2.irregular", "sigma2.level", "sigma2.trend"]
    mod.ssm.initialize_known(np.asarray(prior_mean, dtype=float), prior_var * np.eye(2))
    mod.ssm["transition", 0, 1] = dt
    mod.ssm.tolerance = 0.0  # else statsmodels freezes P at its steady state (~1e-4 off here)
    res = mod.filter([sigma_obs**2, sigma_level**2, sigma_trend**2])
    return res.filtered_state, res.filtered_state_cov


@pytest.mark.parametrize("sig,dt", [((1.0, 1e-2, 3e-4), 1.0), ((2.5, 0.3, 0.05), 1.0), ((1.0, 0.1, 0.01), 2.0)])
def test_kalman_filter_matches_statsmodels(sig, dt):
    sigma_obs, sigma_level, sigma_trend = sig
    rng = np.random.default_rng(3)
    n = 400
    y = 20.0 + np.cumsum(np.cumsum(rng.normal(0, 0.02, n))) + 0.05 * np.arange(n) + rng.normal(0, 2.0, n)
    rule = KalmanFlatness(sigma_level, sigma_trend, sigma_obs, dt=dt, min_length=0, normalize=False,
                          prior_var=1e6)
    means, covs = [], []
    for v in y:
        rule.update(v)
        means.append(list(rule.x))
        covs.append(list(rule.P))
    means, covs = np.array(means), np.array(covs)
    fs, fc = _statsmodels_filter(y, sigma_obs, sigma_level, sigma_trend, [y[0], 0.0], 1e6, dt)
    # filtered trend and its variance, every step, to 1e-6 (relative; absolute below 1e-6)
    np.testing.assert_allclose(means[:, 1], fs[1], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(covs[:, 2], fc[1, 1], rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(means[:, 0], fs[0], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(covs[:, 0], fc[0, 0], rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(covs[:, 1], fc[0, 1], rtol=1e-6, atol=1e-12)
    assert rule.trend == pytest.approx(fs[1, -1], rel=1e-6)
    assert rule.trend_std == pytest.approx(math.sqrt(fc[1, 1, -1]), rel=1e-6)


def test_kalman_probability_is_the_posterior_mass_of_the_trend():
    rng = np.random.default_rng(4)
    rule = KalmanFlatness(min_length=0, normalize=False, epsilon=0.05)
    for v in 0.03 * np.arange(300) + rng.normal(size=300):
        p = rule.update(v)
    mu, sd = rule.trend, rule.trend_std
    assert p == pytest.approx(stats.norm.cdf((0.05 - mu) / sd) - stats.norm.cdf((-0.05 - mu) / sd), abs=1e-12)


# -- Kalman: p_switch behaviour (default, normalised) ---------------------------------------------
def test_kalman_flat_stream_p_near_one_and_steep_near_zero():
    rng = np.random.default_rng(5)
    flat = KalmanFlatness()
    p = feed(flat, 40.0 + 5.0 * rng.normal(size=2000))
    assert np.all(p[:599] == 0.0) and p[599] > 0.0  # min_length 600
    assert p[600:].mean() > 0.99 and p[600:].min() > 0.9
    assert flat.scale == pytest.approx(5.0, rel=0.2)  # noise scale estimate
    steep = KalmanFlatness()
    p = feed(steep, 40.0 + 0.5 * np.arange(2000) + 5.0 * rng.normal(size=2000))  # 0.1 sd / iteration
    assert p[600:].max() < 1e-6
    const = KalmanFlatness()  # no noise at all: as flat as the filter's memory allows
    assert feed(const, np.full(600, 7.0))[-1] > 0.999


def test_kalman_trend_of_epsilon_is_a_coin_flip_and_flat_after_ramp_is_found():
    rng = np.random.default_rng(6)
    at_eps = KalmanFlatness()
    p = feed(at_eps, 0.01 * np.arange(3000) + rng.normal(size=3000))  # trend = epsilon * noise sd
    assert 0.3 < p[600:].mean() < 0.7
    ramp = KalmanFlatness(min_length=0)
    y = np.concatenate([0.05 * np.arange(1000), np.full(1000, 50.0)]) + rng.normal(size=2000)
    p = feed(ramp, y)
    assert p[300:1000].max() < 1e-3  # on the ramp (5 epsilon): no switching
    first_flat = int(np.argmax(p[1000:] > 0.5))
    assert 20 < first_flat < 300  # plateau detected within 300 iterations


def test_kalman_normalised_p_does_not_depend_on_the_reward_scale():
    rng = np.random.default_rng(7)
    y = np.concatenate([0.02 * np.arange(500), np.full(500, 10.0)]) + rng.normal(size=1000)
    a, b = KalmanFlatness(min_length=0), KalmanFlatness(min_length=0)
    np.testing.assert_allclose(feed(a, y), feed(b, 250.0 * y - 30.0), atol=1e-9)
    assert b.trend == pytest.approx(250.0 * a.trend, rel=1e-9)


def test_kalman_is_constant_size_per_value():
    rule = KalmanFlatness(min_length=0)
    feed(rule, np.random.default_rng(8).normal(size=100))
    size = len(json.dumps(rule.state_dict()))
    feed(rule, np.random.default_rng(9).normal(size=5000))
    assert len(json.dumps(rule.state_dict())) <= size + 20  # digits only


# -- random, never, reset, state -----------------------------------------------------------------
def test_random_and_never():
    r = RandomSwitch(0.25)
    assert np.all(feed(r, np.arange(10.0)) == 0.25)
    assert np.all(feed(RandomSwitch(0.25, min_length=5), np.arange(10.0))[:4] == 0.0)
    assert np.all(feed(NeverSwitch(), np.random.default_rng(0).normal(size=100)) == 0.0)
    with pytest.raises(ValueError):
        RandomSwitch(1.5)
    with pytest.raises(ValueError):
        r.update(float("nan"))


@pytest.mark.parametrize("make", [
    lambda: SpearmanFlatness(window=50),
    lambda: KalmanFlatness(min_length=20),
    lambda: KalmanFlatness(min_length=0, normalize=False),
    lambda: RandomSwitch(0.3),
    NeverSwitch,
])
def test_state_dict_round_trip_and_reset(make):
    rng = np.random.default_rng(10)
    y = 0.02 * np.arange(300) + rng.normal(size=300)
    a = make()
    feed(a, y[:5])  # inside the Kalman warm-up buffer
    b = make()
    b.load_state_dict(json.loads(json.dumps(a.state_dict())))
    np.testing.assert_array_equal(feed(a, y[5:150]), feed(b, y[5:150]))
    c = make()
    c.load_state_dict(json.loads(json.dumps(a.state_dict())))
    np.testing.assert_array_equal(feed(a, y[150:]), feed(c, y[150:]))
    assert a.state_dict() == c.state_dict()
    a.reset()
    assert a.length == 0 and a.p_switch == 0.0
    assert a.state_dict() == make().state_dict()  # a reset rule is a fresh rule
    with pytest.raises(ValueError):
        (KalmanFlatness() if a.kind != "kalman" else SpearmanFlatness()).load_state_dict(a.state_dict())


# -- config --------------------------------------------------------------------------------------
def test_switching_config_and_make_rule():
    cfg = switching_config({})
    assert cfg.rule == "kalman" and cfg.seed == 0
    k = make_rule(cfg)
    assert isinstance(k, KalmanFlatness)
    assert (k.min_length, k.epsilon, k.q_trend, k.q_level, k.r_obs, k.normalize) == (600, 1e-2, pytest.approx(9e-8), pytest.approx(1e-4), 1.0, True)
    s = make_rule(switching_config({"rule": "spearman", "spearman": {"window": 100, "alpha": 10}}))
    assert isinstance(s, SpearmanFlatness) and (s.window, s.alpha, s.min_length) == (100, 10.0, 100)
    r = make_rule(switching_config({"rule": "random", "random": {"p": 0.01}}))
    assert isinstance(r, RandomSwitch) and (r.p, r.min_length) == (0.01, 0)
    n = make_rule(switching_config({"rule": "never", "min_length": 3}))
    assert isinstance(n, NeverSwitch) and n.min_length == 3
    assert make_rule(switching_config({"rule": "kalman", "min_length": 50})).min_length == 50
    with pytest.raises(ConfigError, match="kalman.epsilonn"):
        switching_config({"kalman": {"epsilonn": 1.0}})
    with pytest.raises(ConfigError, match="rule"):
        switching_config({"rule": "sometimes"})
    with pytest.raises(ConfigError, match="spearman.window"):
        switching_config({"spearman": {"window": 1}})
    with pytest.raises(ConfigError, match="min_length"):
        switching_config({"min_length": "soon"})
