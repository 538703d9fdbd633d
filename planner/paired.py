"""Is one checkpoint better than another? A paired comparison on the same samples.

Two planners scored on the same samples give per-sample differences ``d_j = b_j - a_j`` (of
PA, or of success). Their mean estimates how much ``b`` beats ``a``; the percentile bootstrap
over samples (``scipy.stats.bootstrap``: resample the ``d_j`` with replacement, take the mean,
read the ``(1 - level) / 2`` and ``(1 + level) / 2`` quantiles) says how sure that is. Pairing
removes the samples' own difficulty, which dominates the spread of either planner's scores:
on 96 validation samples a 1-point PA difference can be clear paired and lost unpaired.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np
from scipy.stats import bootstrap


class PairedDifference(NamedTuple):
    mean: float  # mean of second - first over the samples
    low: float  # the bootstrap interval's bounds
    high: float


def paired_difference(
    first: np.ndarray, second: np.ndarray, level: float = 0.95, resamples: int = 10_000,
    seed: int = 0,
) -> PairedDifference:  # fmt: skip
    """Mean of ``second - first`` (per-sample scores of two planners on the same samples) and
    its percentile bootstrap interval at ``level`` (seeded: the same inputs give the same
    interval)."""
    first, second = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    if first.ndim != 1 or first.shape != second.shape or len(first) < 2:
        raise ValueError(
            f"scores of shapes {first.shape} and {second.shape}: expected two equal-length "
            f"vectors of at least 2 paired samples"
        )
    if not 0 < level < 1:
        raise ValueError(f"level={level!r}: expected a confidence level in (0, 1)")
    differences = second - first
    with warnings.catch_warnings():  # all differences equal: the interval is that value
        warnings.simplefilter("ignore", RuntimeWarning)
        result = bootstrap((differences,), np.mean, n_resamples=resamples,
                           confidence_level=level, method="percentile",
                           rng=np.random.default_rng(seed))  # fmt: skip
    interval = result.confidence_interval
    return PairedDifference(float(differences.mean()), float(interval.low), float(interval.high))
