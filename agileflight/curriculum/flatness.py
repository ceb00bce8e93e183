"""Reward-flatness tests: one task's stream of cumulative rollout rewards -> p_switch.

The paper (appendix "Adaptive Task Switching") switches a task with probability p_switch
once its reward curve has flattened. Every rule here sees one value per policy iteration
(`update(value)`) and answers the current p_switch in [0, 1]:

- `SpearmanFlatness`: rho = Spearman(last `window` values, their iteration numbers),
  p = 1 / (1 + alpha * rho^2).
- `KalmanFlatness`: a local-linear-trend Kalman filter (level, trend), p = Pr(|trend| <= eps)
  under the trend's Gaussian posterior. O(1) per value.
- `RandomSwitch`: a fixed p (ablation: switching that ignores progress).
- `NeverSwitch`: p = 0 (ablation and the single-track baseline).

How a stream starts: a rule counts the values since its last reset (`length`) and answers
p = 0 until `length >= min_length`. The default min_length is 600 for Spearman (its window:
a partial window is not the paper's statistic) and Kalman (the paper's ~3000 switches over
~20,800 iterations x 96 environments mean ~670 iterations per task), and 0 for random.

What a switch resets: everything the rule holds (`reset()`): the stream, the window, the
filter and its scale estimate, the length. A new track starts a new stream; nothing of the
old track's rewards carries over, because reward scales differ between tracks.

Every rule's `state_dict()` is plain JSON data; `load_state_dict()` restores it exactly.
"""
from __future__ import annotations

import math
import warnings
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import stats
from scipy.special import ndtr

from agileflight.config import from_dict, require

__all__ = [
    "FlatnessRule",
    "SpearmanFlatness",
    "KalmanFlatness",
    "RandomSwitch",
    "NeverSwitch",
    "SpearmanConfig",
    "KalmanConfig",
    "RandomConfig",
    "SwitchingConfig",
    "RULES",
    "make_rule",
    "rule_factory",
    "switching_config",
]

# Defaults, with the reason for each in docs/switching.md.
DEFAULT_MIN_LENGTH = 600
SPEARMAN_WINDOW = 600
SPEARMAN_ALPHA = 1000.0
KALMAN_EPSILON = 1e-2
KALMAN_SIGMA_OBS = 1.0
KALMAN_SIGMA_LEVEL = 1e-2
KALMAN_SIGMA_TREND = 3e-4
KALMAN_PRIOR_VAR = 1e6
KALMAN_SCALE_HORIZON = 100
KALMAN_SCALE_WARMUP = 10
KALMAN_SCALE_FLOOR = 1e-9
RANDOM_P = 1.5e-3


def _finite(value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"reward value must be finite, got {value!r}")
    return v


class FlatnessRule:
    """Common interface: update(value) -> p_switch; p is 0 until `min_length` values."""

    kind: str = ""

    def __init__(self, min_length: int = 0) -> None:
        if min_length < 0:
            raise ValueError(f"min_length must be >= 0, got {min_length}")
        self.min_length = int(min_length)
        self.length = 0
        self._p = 0.0

    @property
    def p_switch(self) -> float:
        """The p_switch answered by the last update (0 before min_length and after reset)."""
        return self._p

    @property
    def trend(self) -> float | None:
        """The rule's current trend statistic, for status (None where it has none)."""
        return None

    def update(self, value: float) -> float:
        v = _finite(value)
        self.length += 1
        p = self._observe(v)
        self._p = float(min(1.0, max(0.0, p))) if self.length >= self.min_length else 0.0
        return self._p

    def reset(self) -> None:
        """Forget the stream (called when the slot switches to a new track)."""
        self.length = 0
        self._p = 0.0
        self._reset()

    def state_dict(self) -> dict:
        return {"kind": self.kind, "length": self.length, "p": self._p, **self._state()}

    def load_state_dict(self, state: dict) -> None:
        if state.get("kind") != self.kind:
            raise ValueError(f"state is for rule {state.get('kind')!r}, this rule is {self.kind!r}")
        self.length = int(state["length"])
        self._p = float(state["p"])
        self._load(state)

    # subclasses
    def _observe(self, value: float) -> float:
        raise NotImplementedError

    def _reset(self) -> None:
        pass

    def _state(self) -> dict:
        return {}

    def _load(self, state: dict) -> None:
        pass


class SpearmanFlatness(FlatnessRule):
    """p = 1 / (1 + alpha rho^2), rho = Spearman(last `window` values, iteration numbers).

    Scale-free by construction (ranks). A constant window has no defined rho; it is as flat
    as a stream gets, so rho = 0 and p = 1 there.
    """

    kind = "spearman"

    def __init__(self, window: int = SPEARMAN_WINDOW, alpha: float = SPEARMAN_ALPHA,
                 min_length: int | None = None) -> None:
        if window < 2:
            raise ValueError(f"window must be >= 2, got {window}")
        if not alpha > 0:
            raise ValueError(f"alpha must be > 0, got {alpha}")
        super().__init__(window if min_length is None else min_length)
        self.window = int(window)
        self.alpha = float(alpha)
        self._values: deque[float] = deque(maxlen=self.window)
        self._rho = 0.0

    @property
    def rho(self) -> float:
        return self._rho

    @property
    def trend(self) -> float | None:
        return self._rho

    def _observe(self, value: float) -> float:
        self._values.append(value)
        if self.length < self.min_length:
            return 0.0  # the statistic is not needed yet; skip the O(window log window) work
        self._rho = spearman_rho(self._values)
        return 1.0 / (1.0 + self.alpha * self._rho * self._rho)

    def _reset(self) -> None:
        self._values.clear()
        self._rho = 0.0

    def _state(self) -> dict:
        return {"values": list(self._values), "rho": self._rho}

    def _load(self, state: dict) -> None:
        self._values = deque((float(v) for v in state["values"]), maxlen=self.window)
        self._rho = float(state["rho"])


def spearman_rho(values) -> float:
    """Spearman's rho of `values` against their order (0 for fewer than 2 or constant values)."""
    y = np.asarray(values, dtype=np.float64)
    if len(y) < 2 or np.all(y == y[0]):
        return 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rho = stats.spearmanr(np.arange(len(y)), y).statistic
    return float(rho) if math.isfinite(rho) else 0.0


class KalmanFlatness(FlatnessRule):
    """Local-linear-trend Kalman filter; p = Pr(|trend| <= epsilon) under its posterior.

    Model (paper appendix "Kalman Switching Method"), per value R_i:
        level_{i+1} = level_i + dt * trend_i + w_level,   w_level ~ N(0, sigma_level^2)
        trend_{i+1} = trend_i + w_trend,                  w_trend ~ N(0, sigma_trend^2)
        R_i         = level_i + v,                        v       ~ N(0, sigma_obs^2)
    The sigma_* are standard deviations. The prior for the first value is
    N([first value or prior_level, prior_trend], prior_var * I): nearly diffuse.

    Units. With `normalize=False` the sigmas and epsilon are in reward units (the plain
    filter; this is what is checked against statsmodels). With `normalize=True` (default)
    they are in units of the stream's noise scale s, so epsilon = 1e-2 means "the trend moves
    the reward by less than one noise standard deviation per 100 iterations", whatever the
    track's reward scale. s is estimated from first differences, s = sqrt(pi)/2 * mean|dR|
    (for Gaussian noise E|dR| = 2 s / sqrt(pi)); a running mean over the first
    `scale_horizon` differences, then an exponential average with that horizon. The filter
    stays in reward units and uses noise variances s_i^2 * sigma^2 at value i (a
    time-varying-noise Kalman filter, so a changing s never fakes a trend). The first
    `scale_warmup` values are buffered until s has an estimate, then filtered at once.
    """

    kind = "kalman"

    def __init__(self, sigma_level: float = KALMAN_SIGMA_LEVEL, sigma_trend: float = KALMAN_SIGMA_TREND,
                 sigma_obs: float = KALMAN_SIGMA_OBS, dt: float = 1.0, epsilon: float = KALMAN_EPSILON,
                 min_length: int | None = None, normalize: bool = True,
                 scale_horizon: int = KALMAN_SCALE_HORIZON, scale_warmup: int = KALMAN_SCALE_WARMUP,
                 prior_var: float = KALMAN_PRIOR_VAR, prior_level: float | None = None,
                 prior_trend: float = 0.0) -> None:
        super().__init__(DEFAULT_MIN_LENGTH if min_length is None else min_length)
        if not (sigma_level >= 0 and sigma_trend >= 0 and sigma_obs > 0):
            raise ValueError("sigma_level and sigma_trend must be >= 0 and sigma_obs > 0")
        if not (dt > 0 and epsilon >= 0 and prior_var > 0):
            raise ValueError("dt and prior_var must be > 0 and epsilon >= 0")
        if scale_horizon < 1 or scale_warmup < 2:
            raise ValueError("scale_horizon must be >= 1 and scale_warmup >= 2")
        self.q_level = float(sigma_level) ** 2
        self.q_trend = float(sigma_trend) ** 2
        self.r_obs = float(sigma_obs) ** 2
        self.dt = float(dt)
        self.epsilon = float(epsilon)
        self.normalize = bool(normalize)
        self.scale_horizon = int(scale_horizon)
        self.scale_warmup = int(scale_warmup) if normalize else 0
        self.prior_var = float(prior_var)
        self.prior_level = None if prior_level is None else float(prior_level)
        self.prior_trend = float(prior_trend)
        self._reset()

    def _reset(self) -> None:
        self.x = [0.0, 0.0]            # posterior mean: level, trend
        self.P = [0.0, 0.0, 0.0]       # posterior covariance: p00, p01, p11
        self.filtered = 0              # values the filter has taken in
        self.scale = 1.0               # noise scale s (stays 1 without normalize)
        self._abs_diff = 0.0           # running mean of |dR|
        self._diffs = 0
        self._last: float | None = None
        self._buffer: list[float] = []

    # -- the filter ---------------------------------------------------------------------
    def _filter_step(self, y: float) -> None:
        s2 = self.scale * self.scale
        if self.filtered == 0:
            level = y if self.prior_level is None else self.prior_level
            self.x = [level, self.prior_trend]
            self.P = [self.prior_var * s2, 0.0, self.prior_var * s2]
        else:  # predict: x <- F x, P <- F P F' + Q
            l, b = self.x
            p00, p01, p11 = self.P
            dt = self.dt
            self.x = [l + dt * b, b]
            self.P = [p00 + 2.0 * dt * p01 + dt * dt * p11 + self.q_level * s2,
                      p01 + dt * p11,
                      p11 + self.q_trend * s2]
        # update with y = level + v
        l, b = self.x
        p00, p01, p11 = self.P
        r = self.r_obs * s2
        S = p00 + r
        k0, k1 = p00 / S, p01 / S
        v = y - l
        self.x = [l + k0 * v, b + k1 * v]
        self.P = [p00 * r / S, p01 * r / S, max(p11 - k1 * p01, 0.0)]
        self.filtered += 1

    def _update_scale(self, y: float) -> None:
        if self._last is not None:
            self._diffs += 1
            w = max(1.0 / self._diffs, 1.0 / self.scale_horizon)
            self._abs_diff += w * (abs(y - self._last) - self._abs_diff)
            self.scale = max(0.5 * math.sqrt(math.pi) * self._abs_diff,
                             KALMAN_SCALE_FLOOR * max(1.0, abs(y)))
        self._last = y

    def _observe(self, value: float) -> float:
        if not self.normalize:
            self._filter_step(value)
        elif self.filtered == 0:
            self._update_scale(value)
            self._buffer.append(value)
            if len(self._buffer) < self.scale_warmup:
                return 0.0
            for y in self._buffer:  # s is now estimated from the whole warm-up
                self._filter_step(y)
            self._buffer = []
        else:
            self._update_scale(value)
            self._filter_step(value)
        return self.probability()

    # -- read-outs ------------------------------------------------------------------------
    @property
    def trend(self) -> float | None:
        """Posterior mean of the trend (reward units per dt); None before the filter runs."""
        return self.x[1] if self.filtered else None

    @property
    def trend_std(self) -> float | None:
        return math.sqrt(self.P[2]) if self.filtered else None

    @property
    def tolerance(self) -> float:
        """epsilon in reward units (epsilon * s with normalize)."""
        return self.epsilon * self.scale

    def probability(self) -> float:
        """Pr(|trend| <= epsilon) = Phi((eps - mu) / sd) - Phi((-eps - mu) / sd)."""
        if not self.filtered:
            return 0.0
        mu, eps = self.x[1], self.tolerance
        sd = math.sqrt(self.P[2])
        if sd <= 0.0:
            return 1.0 if abs(mu) <= eps else 0.0
        return float(ndtr((eps - mu) / sd) - ndtr((-eps - mu) / sd))

    def _state(self) -> dict:
        return {"x": list(self.x), "P": list(self.P), "filtered": self.filtered,
                "scale": self.scale, "abs_diff": self._abs_diff, "diffs": self._diffs,
                "last": self._last, "buffer": list(self._buffer)}

    def _load(self, state: dict) -> None:
        self.x = [float(v) for v in state["x"]]
        self.P = [float(v) for v in state["P"]]
        self.filtered = int(state["filtered"])
        self.scale = float(state["scale"])
        self._abs_diff = float(state["abs_diff"])
        self._diffs = int(state["diffs"])
        self._last = None if state["last"] is None else float(state["last"])
        self._buffer = [float(v) for v in state["buffer"]]


class RandomSwitch(FlatnessRule):
    """A fixed p_switch that ignores the rewards: the paper's random-switching ablation."""

    kind = "random"

    def __init__(self, p: float = RANDOM_P, min_length: int | None = None) -> None:
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"p must be in [0, 1], got {p}")
        super().__init__(0 if min_length is None else min_length)
        self.p = float(p)

    def _observe(self, value: float) -> float:
        return self.p


class NeverSwitch(FlatnessRule):
    """p_switch = 0 always: no-switching ablation and single-track training."""

    kind = "never"

    def __init__(self, min_length: int | None = None) -> None:
        super().__init__(0 if min_length is None else min_length)

    def _observe(self, value: float) -> float:
        return 0.0


# -- configuration ---------------------------------------------------------------------------
@dataclass
class SpearmanConfig:
    window: int = SPEARMAN_WINDOW      # l: values in the sliding window
    alpha: float = SPEARMAN_ALPHA      # sensitivity of p = 1 / (1 + alpha rho^2)

    def __post_init__(self) -> None:
        require(self.window >= 2, "spearman.window", "must be >= 2")
        require(self.alpha > 0, "spearman.alpha", "must be > 0")


@dataclass
class KalmanConfig:
    sigma_level: float = KALMAN_SIGMA_LEVEL    # process noise std of the level
    sigma_trend: float = KALMAN_SIGMA_TREND    # process noise std of the trend
    sigma_obs: float = KALMAN_SIGMA_OBS        # observation noise std
    dt: float = 1.0                            # time between values (iterations)
    epsilon: float = KALMAN_EPSILON            # |trend| <= epsilon counts as flat
    normalize: bool = True                     # sigmas and epsilon in noise-scale units
    scale_horizon: int = KALMAN_SCALE_HORIZON  # values averaged by the noise-scale estimate
    scale_warmup: int = KALMAN_SCALE_WARMUP    # values buffered before the filter starts
    prior_var: float = KALMAN_PRIOR_VAR        # prior variance of level and trend (x s^2)

    def __post_init__(self) -> None:
        require(self.sigma_level >= 0, "kalman.sigma_level", "must be >= 0")
        require(self.sigma_trend >= 0, "kalman.sigma_trend", "must be >= 0")
        require(self.sigma_obs > 0, "kalman.sigma_obs", "must be > 0")
        require(self.dt > 0, "kalman.dt", "must be > 0")
        require(self.epsilon >= 0, "kalman.epsilon", "must be >= 0")
        require(self.scale_horizon >= 1, "kalman.scale_horizon", "must be >= 1")
        require(self.scale_warmup >= 2, "kalman.scale_warmup", "must be >= 2")
        require(self.prior_var > 0, "kalman.prior_var", "must be > 0")


@dataclass
class RandomConfig:
    p: float = RANDOM_P                        # fixed p_switch per iteration

    def __post_init__(self) -> None:
        require(0.0 <= self.p <= 1.0, "random.p", "must be in [0, 1]")


RULES = ("kalman", "spearman", "random", "never")


@dataclass
class SwitchingConfig:
    """Which switching rule a task set runs, with its parameters.

    min_length: values on a track before it may switch; None takes the rule's default
    (600 for kalman and spearman, 0 for random). seed: the Bernoulli draws of the task set.
    """

    rule: str = "kalman"
    min_length: int | None = None
    seed: int = 0
    spearman: SpearmanConfig = field(default_factory=SpearmanConfig)
    kalman: KalmanConfig = field(default_factory=KalmanConfig)
    random: RandomConfig = field(default_factory=RandomConfig)

    def __post_init__(self) -> None:
        require(self.rule in RULES, "rule", f"must be one of {', '.join(RULES)}, got {self.rule!r}")
        require(self.min_length is None or self.min_length >= 0, "min_length", "must be >= 0")


def switching_config(data: dict[str, Any] | None = None) -> SwitchingConfig:
    """SwitchingConfig from a mapping (strict: unknown keys and bad types are ConfigErrors)."""
    return from_dict(SwitchingConfig, data or {})


def make_rule(cfg: SwitchingConfig) -> FlatnessRule:
    """A fresh rule for one slot, as `cfg` says."""
    if cfg.rule == "spearman":
        return SpearmanFlatness(cfg.spearman.window, cfg.spearman.alpha, min_length=cfg.min_length)
    if cfg.rule == "kalman":
        k = cfg.kalman
        return KalmanFlatness(k.sigma_level, k.sigma_trend, k.sigma_obs, dt=k.dt, epsilon=k.epsilon,
                              min_length=cfg.min_length, normalize=k.normalize,
                              scale_horizon=k.scale_horizon, scale_warmup=k.scale_warmup,
                              prior_var=k.prior_var)
    if cfg.rule == "random":
        return RandomSwitch(cfg.random.p, min_length=cfg.min_length)
    if cfg.rule == "never":
        return NeverSwitch(min_length=cfg.min_length)
    raise ValueError(f"unknown switching rule {cfg.rule!r}")


def rule_factory(cfg: SwitchingConfig):
    """A zero-argument callable making fresh rules, for TaskSet."""
    return lambda: make_rule(cfg)
