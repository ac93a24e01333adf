"""The sensor's quantiser in calibration's measurement model.

An ECU reads its sensors through an ADC: the reading is Q(y + n), the true value y plus Gaussian
noise n (sd ``sigma``) rounded to the ADC's ``step`` (the truck plant: 12 bits over the 25 mm
stroke, pressure in 10 mbar steps). When the noise is small against the step (the truck's
pressure: 200 Pa against 1000 Pa), the reading's mean is not y: at rest a pressure between two
levels reads as the nearer one for seconds. Compared with y itself, such a rest leaves a
residual of up to half a step that is the same on every sample, which a least-squares fit
absorbs into the parameters (tuning clutch 3009, stage C without restarts: the truth's cost
exceeded the solution's by 1474, where the noise alone explains about 7; with the ECU's
quantisation taken out of the simulated sensors, by 5).

The model here compares a reading with its expectation instead:

    E[Q(y + n)] = y - (step / pi) sum_m (-1)^(m+1) exp(-2 pi^2 m^2 sigma^2 / step^2) sin(2 pi m y / step) / m

(the sawtooth y - Q(y) as a Fourier series, each term damped by the noise's characteristic
function), and takes a rest's value as the maximum-likelihood level under it instead of the
samples' mean. A reading with no step, or noise above 0.84 of a step (the bias is then below a
millionth of a step), is left as it is. (The truck's position, 5 um of noise under 6.1 um steps,
is 0.82 of a step: a bias below 6e-7 of a step if modelled; from a CAN log no step is found at
all, its levels re-encoded at 0.5 um being 6.0 or 6.5 um apart.)
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

# sigma / step below this is taken as this: the expectation tends to the staircase Q itself,
# whose derivative is zero almost everywhere, and a fit would stall on it.
MIN_RATIO = 0.1
# Above this sigma / step the quantiser's bias is below 1e-6 of a step (its first term's damping
# exp(-2 pi^2 r^2) < 1e-6): no model.
MAX_RATIO = math.sqrt(math.log(1e6) / (2.0 * math.pi ** 2))
# A step is accepted when at least this share of the nonzero differences of quiet readings are
# whole multiples of it (within 5 % of a step).
MULTIPLE_SHARE = 0.99


@dataclass(frozen=True)
class Quantiser:
    """One channel's ADC: ``step`` (SI) and the noise before it, ``sigma`` (SI)."""
    step: float
    sigma: float

    @property
    def ratio(self) -> float:
        return min(max(self.sigma / self.step, MIN_RATIO), MAX_RATIO)


def detect_step(diffs: np.ndarray) -> Optional[float]:
    """The quantisation step of a channel from differences of consecutive quiet readings, or
    None: the smallest nonzero difference, when (almost) every nonzero difference is a whole
    multiple of it. (A continuous reading re-encoded at the log's resolution passes this test
    too; its noise is then many steps and the model below is the identity. One stray difference
    smaller than the step makes it the step, which also turns the model off.)"""
    d = np.abs(np.asarray(diffs, float))
    d = d[np.isfinite(d) & (d > 0)]
    if d.size < 20:
        return None
    step = float(np.min(d))
    k = d / step
    if np.mean(np.abs(k - np.round(k)) < 0.05) < MULTIPLE_SHARE:
        return None
    return step


def _level_probabilities(offset: np.ndarray, ratio: float, levels: np.ndarray) -> np.ndarray:
    """P(reading = level c | true value offset) in steps, for each offset (rows) and c (columns)."""
    from scipy.special import ndtr
    o = offset[:, None]
    hi, lo = (levels[None, :] + 0.5 - o) / ratio, (levels[None, :] - 0.5 - o) / ratio
    # Above the offset both CDFs are near 1 and their difference cancels to 0: take the upper
    # tails there instead, so that a level k above is as probable as the level k below.
    p = np.where(lo > 0.0, ndtr(-lo) - ndtr(-hi), ndtr(hi) - ndtr(lo))
    return np.clip(p, 1e-300, 1.0)


_LEVELS = np.arange(-4, 5, dtype=float)
_OFFSETS = np.linspace(-1.0, 1.0, 401)


def _rest_counts(samples: np.ndarray, step: float):
    k = np.round(np.asarray(samples, float) / step)
    k = k[np.isfinite(k)]
    vals, n = np.unique(k, return_counts=True)   # not a bincount over the whole span
    mode = float(vals[int(np.argmax(n))])
    c = np.clip(k - mode, _LEVELS[0], _LEVELS[-1]).astype(int) - int(_LEVELS[0])
    return mode, np.bincount(c, minlength=len(_LEVELS)).astype(float)


def estimate_sigma(rests: Sequence[np.ndarray], step: float) -> float:
    """The noise before the quantiser (SI) by maximum likelihood over rests (each an array of the
    readings of one constant true value), on a grid of sigma / step from MIN_RATIO to MAX_RATIO.
    Each rest's offset from its level is integrated out over a uniform prior, not profiled: the
    likeliest offset of each of many short rests makes the noise look smaller than it is (on
    simulated sets of 150 rests of 60 readings at sigma / step 0.2, seeds 0-3: 0.92-0.97 of it
    profiled, 1.02 integrated out)."""
    from scipy.special import logsumexp
    counts = [_rest_counts(r, step)[1] for r in rests if np.sum(np.isfinite(r)) >= 5]
    if not counts:
        return MAX_RATIO * step
    C = np.array(counts)                                   # rests x levels
    best, best_ll = MAX_RATIO, -math.inf
    for ratio in np.geomspace(MIN_RATIO, MAX_RATIO, 46):
        L = np.log(_level_probabilities(_OFFSETS, ratio, _LEVELS))   # offsets x levels
        ll = float(np.sum(logsumexp(C @ L.T, axis=1)))    # each rest's offset integrated out
        if ll > best_ll:
            best, best_ll = float(ratio), ll
    return best * step


def rest_value(samples: np.ndarray, q: Quantiser) -> float:
    """The true value of a rest's readings (SI) by maximum likelihood under the quantiser."""
    mode, counts = _rest_counts(samples, q.step)
    L = np.log(_level_probabilities(_OFFSETS, q.ratio, _LEVELS))
    return float((mode + _OFFSETS[int(np.argmax(L @ counts))]) * q.step)


def expected_reading(y: np.ndarray, q: Optional[Quantiser]) -> np.ndarray:
    """E[Q(y + n)] for true values y (SI); y itself when there is no quantiser to model."""
    if q is None:
        return y
    r = q.ratio
    if r >= MAX_RATIO:
        return y
    out = np.array(y, float, copy=True)
    w = 2.0 * math.pi / q.step
    m = 1
    while True:
        damp = math.exp(-2.0 * math.pi ** 2 * m * m * r * r)
        if damp < 1e-7:
            break
        out -= (q.step / (math.pi * m)) * (1.0 if m % 2 else -1.0) * damp * np.sin(w * m * y)
        m += 1
    return out
