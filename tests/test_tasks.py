"""Tasks 1 and 2: rewards against hand-computed values of eq. 27 and 30, references, starts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uuvrl.tasks import DepthAttitudeTask, DepthTrackingTask, get_task

LIMIT = np.full(4, 60.0)


def rows(*values: float) -> np.ndarray:
    return np.array([values], dtype=np.float64)


def check_terms_sum(out) -> None:  # type: ignore[no-untyped-def]
    total = sum(out.terms.values())
    np.testing.assert_allclose(total, out.reward, rtol=0, atol=1e-12)


# -- task 1, eq. 27 -------------------------------------------------------------------------------
def test_task1_case1_near_target_hand_value() -> None:
    task = DepthAttitudeTask()
    # d = (0.02, 0.005, 0.008): inside (0.05, 0.01, 0.01)
    x = rows(5.02, 0.005, -0.008, 0.1, -0.2, 0.05)
    f = rows(10.0, -20.0, 30.0, 0.0)
    out = task.reward(x, np.zeros(1), rows(5.0, 0.0, 0.0), f, np.zeros((1, 4)), LIMIT)
    # -0.01 * 60 - 0.1 * (0.01 + 0.04 + 0.0025) - 0.001 * sqrt(100 + 400 + 900)
    expected = -0.6 - 0.00525 - 0.001 * 37.416573867739416
    assert out.reward[0] == pytest.approx(expected, abs=1e-12)
    assert out.case[0] == 1
    assert out.terms["tracking"][0] == 0.0
    assert out.terms["thrust"][0] == pytest.approx(-0.6)
    assert out.terms["velocity"][0] == pytest.approx(-0.00525)
    assert not out.terminal[0]
    check_terms_sum(out)


def test_task1_case2_far_is_minus_100_and_terminal() -> None:
    task = DepthAttitudeTask()
    # the paper's test start: d = (4.8, 1.0, 1.0)
    x = rows(0.2, 1.0, -1.0, 0.3, 0.1, 0.1)
    f = rows(60.0, 60.0, 60.0, 60.0)
    out = task.reward(x, np.zeros(1), rows(5.0, 0.0, 0.0), f, np.zeros((1, 4)), LIMIT)
    assert out.reward[0] == -100.0
    assert out.terms["terminal"][0] == -100.0
    assert out.terminal[0] and out.case[0] == 2
    check_terms_sum(out)
    # exactly on the thresholds (4.5, 0.2, 0.2) is still case 2 (">=")
    edge = task.reward(rows(0.5, 0.2, -0.2, 0, 0, 0), np.zeros(1), rows(5.0, 0.0, 0.0), f,
                       f, LIMIT)
    assert edge.case[0] == 2 and edge.reward[0] == -100.0
    # all three must hold: a small roll error leaves case 2
    not_far = task.reward(rows(0.2, 0.1, -1.0, 0, 0, 0), np.zeros(1), rows(5.0, 0.0, 0.0), f,
                          f, LIMIT)
    assert not_far.case[0] == 3 and not not_far.terminal[0]


def test_task1_otherwise_hand_value() -> None:
    task = DepthAttitudeTask()
    x = rows(4.0, 0.1, -0.3, 0.2, 0.0, -0.1)
    goal = rows(5.0, 0.0, 0.1)
    f = rows(60.0, 60.0, 60.0, 60.0)
    prev = rows(60.0, 60.0, 0.0, 0.0)
    out = task.reward(x, np.zeros(1), goal, f, prev, LIMIT)
    # e = (-1, 0.1, -0.4): 1.5 * 1 + 5 * 0.01 + 5 * 0.16 = 2.35
    # sum|F| = 240 -> 2.4; w^2+p^2+q^2 = 0.05 -> 0.005; ||dF|| = sqrt(2 * 3600) = 84.8528...
    expected = -2.35 - 2.4 - 0.005 - 0.001 * 84.8528137423857
    assert out.reward[0] == pytest.approx(expected, abs=1e-12)
    assert out.terms["tracking"][0] == pytest.approx(-2.35, abs=1e-12)
    assert out.terms["smoothness"][0] == pytest.approx(-0.0848528137423857, abs=1e-12)
    assert out.case[0] == 3
    check_terms_sum(out)


def test_task1_absolute_tracking_error_hand_value() -> None:
    """``tracking_error="absolute"``: the third case prices Lambda . |e|; cases 1 and 2 as before."""
    task = DepthAttitudeTask(tracking_error="absolute")
    x = rows(4.0, 0.1, -0.3, 0.2, 0.0, -0.1)
    goal = rows(5.0, 0.0, 0.1)
    f = rows(60.0, 60.0, 60.0, 60.0)
    prev = rows(60.0, 60.0, 0.0, 0.0)
    out = task.reward(x, np.zeros(1), goal, f, prev, LIMIT)
    # |e| = (1, 0.1, 0.4): 1.5 * 1 + 5 * 0.1 + 5 * 0.4 = 4.0 (squared: 2.35)
    assert out.terms["tracking"][0] == pytest.approx(-4.0, abs=1e-12)
    assert out.reward[0] == pytest.approx(-4.0 - 2.4 - 0.005 - 0.001 * 84.8528137423857, abs=1e-12)
    small = task.reward(rows(5.0, 0.02, 0.0, 0, 0, 0), np.zeros(1), rows(5.0, 0.0, 0.0),
                        np.zeros((1, 4)), np.zeros((1, 4)), LIMIT)
    assert small.case[0] == 3 and small.reward[0] == pytest.approx(-5 * 0.02, abs=1e-15)
    far = task.reward(rows(0.2, 1.0, -1.0, 0, 0, 0), np.zeros(1), rows(5.0, 0.0, 0.0), f, f, LIMIT)
    assert far.reward[0] == -100.0 and far.case[0] == 2
    with pytest.raises(ValueError, match=r"tracking_error 'cubic' is not one of \['squared', 'absolute'\]"):
        DepthAttitudeTask(tracking_error="cubic")


def test_task1_case1_needs_every_error_small() -> None:
    task = DepthAttitudeTask()
    f = np.zeros((1, 4))
    # roll error 0.011 > 0.01: the quadratic case applies, -5 * 0.011^2
    out = task.reward(rows(5.0, 0.011, 0.0, 0, 0, 0), np.zeros(1), rows(5.0, 0.0, 0.0), f, f, LIMIT)
    assert out.case[0] == 3
    assert out.reward[0] == pytest.approx(-5 * 0.011**2, abs=1e-15)


def test_task1_normalised_thrust_unit() -> None:
    task = DepthAttitudeTask(thrust_unit="normalised")
    x = rows(5.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    f = rows(30.0, 30.0, -30.0, 0.0)
    out = task.reward(x, np.zeros(1), rows(5.0, 0.0, 0.0), f, np.zeros((1, 4)), LIMIT)
    # F / 60 = (0.5, 0.5, -0.5, 0): sum 1.5 -> 0.015; norm sqrt(0.75) = 0.8660254
    assert out.reward[0] == pytest.approx(-0.015 - 0.001 * 0.8660254037844386, abs=1e-12)


def test_task1_batch_mixes_cases_rowwise() -> None:
    task = DepthAttitudeTask()
    x = np.array([[5.0, 0, 0, 0, 0, 0], [0.2, 1.0, -1.0, 0, 0, 0], [4.0, 0, 0, 0, 0, 0]])
    f = np.zeros((3, 4))
    out = task.reward(x, np.zeros(3), np.tile([5.0, 0.0, 0.0], (3, 1)), f, f, LIMIT)
    np.testing.assert_array_equal(out.case, [1, 2, 3])
    np.testing.assert_allclose(out.reward, [0.0, -100.0, -1.5])


def test_pitch_past_limit_is_invalid_with_terminal_reward() -> None:
    task = DepthAttitudeTask()
    f = np.zeros((1, 4))
    out = task.reward(rows(5.0, 0.0, 1.5, 0, 0, 0), np.zeros(1), rows(5.0, 0.0, 0.0), f, f, LIMIT)
    assert out.invalid[0] and out.reward[0] == -100.0 and out.terms["tracking"][0] == 0.0
    check_terms_sum(out)


def test_task1_observation_sets() -> None:
    task = DepthAttitudeTask()
    x = rows(1.0, 0.2, -0.1, 0.3, 0.4, 0.5)
    goal = rows(3.0, 0.05, 0.1)
    t = np.zeros(1)
    np.testing.assert_allclose(task.observe(x, t, goal, "errors"),
                               [[-2.0, 0.15, -0.2, 0.3, 0.4, 0.5]])
    np.testing.assert_allclose(task.observe(x, t, goal, "paper"), x)
    np.testing.assert_allclose(task.observe(x, t, goal, "errors+target"),
                               [[-2.0, 0.15, -0.2, 0.3, 0.4, 0.5, 3.0, 0.05, 0.1]])
    with pytest.raises(ValueError, match=r"'observation'.*errors\+target"):
        task.observe(x, t, goal, "raw")


def test_task1_random_and_paper_starts() -> None:
    task = DepthAttitudeTask()
    ep = task.sample_episode(np.random.default_rng(0), 2000, "random")
    z, ang = ep.task_state[:, 0], ep.task_state[:, 1:3]
    assert z.min() >= 0.0 and z.max() <= 5.0 and z.max() - z.min() > 4.9
    assert ang.min() >= -1.0 and ang.max() <= 1.0 and ang.max() - ang.min() > 1.9
    np.testing.assert_array_equal(ep.task_state[:, 3:], 0.0)
    assert ep.goal[:, 0].min() >= 0.0 and ep.goal[:, 0].max() <= 5.0
    assert np.abs(ep.goal[:, 1:]).max() <= 0.2
    paper = task.sample_episode(np.random.default_rng(0), 2, "paper")
    np.testing.assert_array_equal(paper.task_state, [[0.2, 1.0, -1.0, 0, 0, 0]] * 2)
    np.testing.assert_array_equal(paper.goal, [[5.0, 0.0, 0.0]] * 2)
    assert task.default_early_termination("random") and not task.default_early_termination("paper")


# -- task 2, eq. 29-30 ----------------------------------------------------------------------------
def test_task2_reference_eq29() -> None:
    task = DepthTrackingTask()
    t = np.array([0.0, 30 * math.asin(0.25), 15 * math.pi, 45 * math.pi])
    ref = task.reference(t, np.zeros((4, 1)))[:, 0]
    # 2 sin(.) + 2 = 2.0, 2.5, 4 -> clipped 2.75, 0 -> clipped 1.25
    np.testing.assert_allclose(ref, [2.0, 2.5, 2.75, 1.25], atol=1e-12)
    # the goal is an offset into the reference
    np.testing.assert_allclose(task.reference(np.zeros(1), np.array([[30 * math.asin(0.25)]])),
                               [[2.5]], atol=1e-12)


def test_task2_near_case_hand_value() -> None:
    task = DepthTrackingTask()
    # ref(0) = 2, z = 2.3 -> e = -0.3
    out = task.reward(rows(2.3, 0, 0, 0.2, 0, 0), np.zeros(1), np.zeros((1, 1)),
                      rows(10.0, 10.0, 10.0, 10.0), np.zeros((1, 4)), LIMIT)
    # -5 * 0.3 - 0.1 * 0.04 - 0.01 * 40 - 4e-4 * 20
    assert out.reward[0] == pytest.approx(-1.5 - 0.004 - 0.4 - 0.008, abs=1e-12)
    assert out.case[0] == 1
    check_terms_sum(out)


def test_task2_middle_case_hand_value() -> None:
    task = DepthTrackingTask()
    f = rows(-60.0, 60.0, -60.0, 60.0)
    # z = 0, ref = 2 -> e = 2: -5 * 4 - 0.1 * 0.25 - 0.01 * 240 - 0 (no change of thrust)
    out = task.reward(rows(0.0, 0, 0, -0.5, 0, 0), np.zeros(1), np.zeros((1, 1)), f, f, LIMIT)
    assert out.reward[0] == pytest.approx(-20.0 - 0.025 - 2.4, abs=1e-12)
    assert out.case[0] == 3 and not out.terminal[0]
    check_terms_sum(out)


def test_task2_far_case_is_minus_50() -> None:
    task = DepthTrackingTask()
    f = rows(60.0, 60.0, 60.0, 60.0)
    out = task.reward(rows(5.5, 0, 0, 1.0, 0, 0), np.zeros(1), np.zeros((1, 1)), f,
                      np.zeros((1, 4)), LIMIT)  # e = -3.5 exactly
    assert out.reward[0] == -50.0 and out.terminal[0] and out.case[0] == 2
    check_terms_sum(out)


def test_task2_observations_and_starts() -> None:
    task = DepthTrackingTask()
    x = rows(2.5, 0.1, -0.2, 0.3, 0.4, 0.5)
    np.testing.assert_allclose(task.observe(x, np.zeros(1), np.zeros((1, 1)), "paper"), [[0.5, 0.3]])
    np.testing.assert_allclose(task.observe(x, np.zeros(1), np.zeros((1, 1)), "tracking"),
                               [[0.5, 0.3, 0.1, -0.2, 0.4, 0.5]])
    paper = task.sample_episode(np.random.default_rng(1), 1, "paper")
    np.testing.assert_array_equal(paper.task_state, [[2.0, 0, 0, 0, 0, 0]])
    np.testing.assert_array_equal(paper.goal, [[0.0]])
    ep = task.sample_episode(np.random.default_rng(1), 1000, "random")
    assert ep.task_state[:, 0].min() >= 1.0 and ep.task_state[:, 0].max() <= 3.0
    assert ep.goal.min() >= 0.0 and ep.goal.max() <= 60 * math.pi and ep.goal.max() > 150
    assert task.default_dt == 0.5 and task.default_max_steps == 600


def test_task_registry_and_params_errors() -> None:
    assert isinstance(get_task("depth-tracking"), DepthTrackingTask)
    assert get_task("depth-attitude", {"terminal_reward": -10.0}).terminal_reward == -10.0
    with pytest.raises(ValueError, match=r"'task'.*depth-attitude"):
        get_task("hover")
    with pytest.raises(ValueError, match=r"unknown task_params \['nope'\]"):
        get_task("depth-attitude", {"nope": 1})
    with pytest.raises(ValueError, match="thrust_unit"):
        DepthAttitudeTask(thrust_unit="kgf")
    with pytest.raises(ValueError, match="'target' is not used"):
        DepthTrackingTask().goal_from_target([1.0, 0, 0], 1)


def test_batched_reward_equals_row_by_row_and_reads_states_by_index() -> None:
    """One compiled reward per task: a batch is its rows, and the env's index form (a 12-state
    vehicle's rows read through task-state indices) gives the same numbers."""
    rng = np.random.default_rng(8)
    n = 40
    for task in (DepthAttitudeTask(far_tolerance=(1.0, 0.1, 0.1)), DepthTrackingTask(far_m=1.5)):
        x = rng.uniform(-1.0, 1.0, size=(n, 6))
        x[:, 0] += 2.0
        x[0, 2] = 1.6  # past the pitch limit: invalid
        goal = rng.uniform(0.0, 1.0, size=(n, task.goal_dim))
        t = rng.uniform(0.0, 50.0, size=n)
        f, f_prev = rng.uniform(-60.0, 60.0, size=(2, n, 4))
        out = task.reward(x, t, goal, f, f_prev, LIMIT)
        assert set(out.case) >= {0, 3}
        for i in range(0, n, 7):
            row = task.reward(x[i:i + 1], t[i:i + 1], goal[i:i + 1], f[i:i + 1], f_prev[i:i + 1], LIMIT)
            assert row.reward[0] == out.reward[i] and row.case[0] == out.case[i]
        idx = np.array([2, 3, 4, 8, 9, 10], dtype=np.intp)  # z, phi, theta, w, p, q of a 12-state
        wide = np.zeros((n, 12))
        wide[:, idx] = x
        terms, reward, case = np.empty((5, n)), np.empty(n), np.empty(n, np.int8)
        task.reward_into(wide, idx, t, goal, f, f_prev, LIMIT, terms, reward, case)
        np.testing.assert_array_equal(reward, out.reward)
        np.testing.assert_array_equal(case, out.case)
        np.testing.assert_array_equal(terms, np.stack(list(out.terms.values())))


def test_reward_input_shapes_and_settings_are_checked() -> None:
    task = DepthAttitudeTask()
    with pytest.raises(ValueError, match=r"task_state must have shape \(n, 6\)"):
        task.reward(np.zeros((1, 5)), np.zeros(1), np.zeros((1, 3)), np.zeros((1, 4)),
                    np.zeros((1, 4)), LIMIT)
    with pytest.raises(ValueError, match=r"goal must have shape \(2, 3\)"):
        task.reward(np.zeros((2, 6)), np.zeros(2), np.zeros((1, 3)), np.zeros((2, 4)),
                    np.zeros((2, 4)), LIMIT)
    with pytest.raises(ValueError, match=r"prev_thrust_n must have shape \(1, 4\)"):
        task.reward(np.zeros((1, 6)), np.zeros(1), np.zeros((1, 3)), np.zeros((1, 4)),
                    np.zeros((1, 3)), LIMIT)
    with pytest.raises(ValueError, match="tracking_weights needs 3 values"):
        DepthAttitudeTask(tracking_weights=(1.0, 2.0))  # type: ignore[arg-type]
