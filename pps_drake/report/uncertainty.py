"""How sure a rate is: a 95 % binomial interval for k successes in n trials, and where the paper's figure
falls against it.

The paper reports one run of 40 trials per evaluation, and so does a run here: a rate of 40 trials is
known to about ±15 points. Wilson's score interval (scipy) stays inside [0, 1] and keeps its coverage near
0 and 1, where most of our grasp rates lie.
"""
from __future__ import annotations

from scipy.stats import binomtest

CONFIDENCE = 0.95


def count_of(rate: float, trials: int) -> int:
    """The number of successes behind a rate of `trials` trials (rates are stored as fractions)."""
    return int(round(rate * trials))


def binomial_interval(successes: int, trials: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson's score interval for `successes` of `trials`; (0, 1) when there are no trials."""
    if trials <= 0:
        return 0.0, 1.0
    ci = binomtest(int(successes), int(trials)).proportion_ci(confidence_level=confidence, method="wilson")
    return max(0.0, float(ci.low)), min(1.0, float(ci.high))


def against(paper: float | None, interval: tuple[float, float]) -> str:
    """Where the paper's figure lies: 'inside' our interval, 'above' it or 'below' it ('' without one)."""
    if paper is None:
        return ""
    low, high = interval
    return "above" if paper > high + 1e-12 else "below" if paper < low - 1e-12 else "inside"


def rate_cell(rate: float | None, trials: int) -> str:
    """'42.5 % [28.5, 57.8]': the rate with its 95 % interval, in percent."""
    if rate is None:
        return "n/a"
    low, high = binomial_interval(count_of(rate, trials), trials)
    return f"{rate:.1%} [{100 * low:.1f}, {100 * high:.1f}]"
