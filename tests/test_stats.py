"""Statistics against hand-computed values: IQM and its stratified bootstrap, t-intervals, block
means, smoothing, convergence speed on synthetic curves with a known answer, reductions, Welch's
test."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uuvrl.experiments.stats import (
    block_means,
    convergence_episode,
    curve_interval,
    curve_iqm,
    iqm,
    iqm_interval,
    reduction,
    seed_iqm,
    smooth,
    stratified_resample,
    t_interval,
    welch_test,
)

T975 = {1: 12.706204736174698, 4: 2.7764451051977987, 9: 2.2621571627409915}
"""Student-t 97.5 % quantiles for 1, 4 and 9 degrees of freedom (printed tables)."""


def test_t_interval_on_known_data() -> None:
    iv = t_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    sd = math.sqrt(2.5)  # sample standard deviation of 1..5
    half = T975[4] * sd / math.sqrt(5)
    assert iv.mean == 3.0 and iv.n == 5
    assert iv.low == pytest.approx(3.0 - half, rel=1e-9) and iv.high == pytest.approx(3.0 + half, rel=1e-9)
    assert iv.half_width == pytest.approx(1.9632, abs=1e-4)
    two = t_interval([0.0, 2.0])
    assert two.half_width == pytest.approx(T975[1] * math.sqrt(2) / math.sqrt(2))
    assert t_interval([0.0, 2.0], confidence=0.5).half_width == pytest.approx(1.0)  # t(0.75, 1) = 1


def test_t_interval_edge_cases() -> None:
    one = t_interval([4.2])
    assert one.mean == 4.2 and math.isnan(one.half_width) and one.fmt() == "4.2 (n=1)"
    nan_dropped = t_interval([1.0, np.nan, 3.0])
    assert nan_dropped.n == 2 and nan_dropped.mean == 2.0
    assert t_interval([]).n == 0 and t_interval([]).fmt() == "n/a"
    with pytest.raises(ValueError, match="confidence must be in"):
        t_interval([1, 2], confidence=95)


def test_coverage_of_the_interval_is_near_nominal() -> None:
    rng = np.random.default_rng(0)
    hits = sum(t_interval(rng.normal(1.0, 2.0, 5)).contains(1.0) for _ in range(4000))
    assert 0.93 < hits / 4000 < 0.97


def test_curve_interval_is_the_per_episode_t_interval() -> None:
    rng = np.random.default_rng(1)
    curves = [rng.normal(size=12) for _ in range(10)]
    curves.append(rng.normal(size=15))  # longer curves are cut to the shortest
    mean, half = curve_interval(curves)
    assert mean.shape == (12,)
    for k in (0, 5, 11):
        iv = t_interval([c[k] for c in curves])
        assert mean[k] == pytest.approx(iv.mean) and half[k] == pytest.approx(iv.half_width)
    _, h1 = curve_interval([curves[0]])
    assert np.isnan(h1).all()


def test_block_means_and_smoothing() -> None:
    y = np.arange(1.0, 11.0)
    np.testing.assert_allclose(block_means(y, 3), [2.0, 5.0, 8.0])  # the partial block is dropped
    np.testing.assert_allclose(block_means(y, 10), [5.5])
    assert block_means(y, 11).size == 0
    np.testing.assert_allclose(smooth([2.0, 4.0, 6.0, 8.0], 2), [2.0, 3.0, 5.0, 7.0])
    np.testing.assert_allclose(smooth(y, 1), y)
    with pytest.raises(ValueError, match="block must be >= 1"):
        block_means(y, 0)


def test_convergence_of_a_step_is_the_step() -> None:
    y = np.r_[np.full(20, -10.0), np.full(30, -1.0)]
    assert convergence_episode(y, window=1) == 21
    # with a 5-episode trailing mean the 90 % level (-1.9) is crossed once 5 episodes are past
    # the step: mean of [-10, -1, -1, -1, -1] = -2.8, of the next window -1
    assert convergence_episode(y, window=5) == 25
    assert convergence_episode(-y, window=1) == 21  # a falling curve (a loss) works the same


def test_convergence_of_exponential_curves_matches_the_analytic_episode() -> None:
    k = np.arange(400)
    for tau in (10.0, 20.0, 40.0):
        y = -100.0 * np.exp(-k / tau)  # from -100 towards 0
        first, final = y[0], y[-1]
        level = first + 0.9 * (final - first)
        expected = int(np.ceil(-tau * np.log(level / -100.0))) + 1
        assert convergence_episode(y, 0.9, window=1) == expected
    fast = convergence_episode(-100.0 * np.exp(-k / 15.0), window=1)
    slow = convergence_episode(-100.0 * np.exp(-k / 30.0), window=1)
    assert slow / fast == pytest.approx(2.0, rel=0.05)  # twice the time constant: twice as slow


def test_convergence_on_noisy_curves_is_close_to_the_clean_one() -> None:
    rng = np.random.default_rng(3)
    k = np.arange(300)
    clean = -50.0 * np.exp(-k / 20.0)
    ref = convergence_episode(clean, window=10)
    assert ref is not None and 40 <= ref <= 60  # ~47 for window 1, plus the trailing mean's lag
    found = [convergence_episode(clean + rng.normal(0, 2.0, k.size), window=10) for _ in range(20)]
    assert all(f is not None and abs(f - ref) <= 10 for f in found), (ref, found)


def test_convergence_edge_cases() -> None:
    assert convergence_episode(np.ones(20), window=5) == 1
    assert convergence_episode([1.0, 2.0], window=5) is None
    with pytest.raises(ValueError, match="fraction must be in"):
        convergence_episode(np.ones(20), fraction=1.5)


def test_reduction_and_welch() -> None:
    assert reduction(0.1, 0.4) == pytest.approx(0.75)
    assert reduction(0.6, 0.4) == pytest.approx(-0.5)
    assert math.isnan(reduction(1.0, 0.0))
    a = [1.0, 2.0, 3.0, 4.0, 5.0]
    assert welch_test(a, a) == pytest.approx(1.0)
    assert welch_test(a, [11.0, 12.0, 13.0, 14.0, 15.0]) < 1e-4
    assert math.isnan(welch_test([1.0], a))
    # hand value: means 3 and 5, variances 2.5 and 2.5, n = 5: t = -2, df = 8, p = 0.0805
    assert welch_test(a, [3.0, 4.0, 5.0, 6.0, 7.0]) == pytest.approx(0.08051623795726, rel=1e-6)


def test_iqm_of_five_bimodal_seeds_is_the_mean_of_the_middle_three() -> None:
    seeds = [4.6, 0.14, 8.3, 0.20, 0.19]  # 3 good seeds, 2 diverged
    # sorted 0.14, 0.19, 0.20, 4.6, 8.3: one value cut from each end, mean of 0.19, 0.20, 4.6
    assert iqm(seeds) == pytest.approx((0.19 + 0.20 + 4.6) / 3)
    assert iqm(np.arange(1.0, 9.0)) == pytest.approx(4.5)  # 8 values: mean of 3, 4, 5, 6
    assert iqm([0.5, 0.1, 0.3, 0.2]) == pytest.approx(0.25)  # 4 values: mean of 0.2, 0.3
    rliable_metrics = pytest.importorskip("rliable.metrics")
    x = np.array([[1.0, 5.0], [2.0, 6.0], [3.0, 9.0], [4.0, 30.0], [0.5, 7.0]])
    assert iqm(x) == pytest.approx(float(rliable_metrics.aggregate_iqm(x)))


def test_seed_iqm_keeps_the_values_and_brackets_the_iqm() -> None:
    seeds = [4.6, 0.14, 8.3, 0.20, 0.19]
    iv = seed_iqm(seeds)
    assert iv.values == tuple(seeds) and iv.n == 5
    assert iv.iqm == pytest.approx(1.6633333, rel=1e-6)
    assert 0.14 <= iv.low <= iv.iqm <= iv.high <= 8.3
    assert seed_iqm(seeds) == iv  # seeded: the same interval each time
    assert iv.to_dict()["values"] == seeds
    # two values 0 and 1: resampled means are 0, 0.5, 1 with probability 1/4, 1/2, 1/4, so the
    # 2.5 % and 97.5 % percentiles are 0 and 1
    two = seed_iqm([0.0, 1.0])
    assert (two.iqm, two.low, two.high) == (0.5, 0.0, 1.0)
    assert seed_iqm([2.0, 2.0, 2.0]).fmt() == "2 [2, 2]"
    one = seed_iqm([1.0, math.nan])
    assert one.n == 1 and one.fmt(unit="m") == "1 m (n=1)" and math.isnan(one.low)
    assert seed_iqm([]).fmt() == "n/a"


def test_stratified_bootstrap_resamples_within_each_scenario() -> None:
    x = np.array([[1.0, 10.0], [2.0, 20.0], [3.0, 30.0]])
    boot = stratified_resample(x, 50, np.random.default_rng(0))
    assert boot.shape == (50, 3, 2)
    assert set(np.unique(boot[:, :, 0])) <= {1.0, 2.0, 3.0}
    assert set(np.unique(boot[:, :, 1])) <= {10.0, 20.0, 30.0}
    m, lo, hi = iqm_interval(x, reps=500)
    assert m == pytest.approx(iqm(x)) and lo <= m <= hi
    assert iqm_interval(np.ones((4, 3))) == (1.0, 1.0, 1.0)


def test_curve_iqm_is_the_iqm_per_episode() -> None:
    curves = [np.array([1.0, 10.0, 0.0]), np.array([2.0, 20.0, 0.0]), np.array([3.0, 30.0, 0.0]),
              np.array([100.0, 40.0, 0.0, 5.0])]  # cut to the shortest
    mid, lo, hi = curve_iqm(curves, reps=300)
    np.testing.assert_allclose(mid, [2.5, 25.0, 0.0])
    assert np.all(lo <= mid) and np.all(mid <= hi) and lo[2] == hi[2] == 0.0
    m1, l1, _ = curve_iqm([curves[0]])
    np.testing.assert_allclose(m1, curves[0])
    assert np.isnan(l1).all()
