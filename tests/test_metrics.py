"""Episode metrics on synthetic signals with known answers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from uuvrl.experiments.metrics import episode_metrics, overshoot, settling_time, travel_direction
from uuvrl.rollout import EpisodeRecord


def make_record(t, z, z_ref, thrust=None, rewards=None, phi=None, phi_ref=None):
    """A task-shaped record from given signals (ODIN state names, 4 thrusters)."""
    n = len(t) - 1
    states = np.zeros((n + 1, 6))
    states[:, 0] = z
    names = ("z",)
    refs = [np.broadcast_to(z_ref, (n + 1,))]
    if phi is not None:
        states[:, 1] = phi
        names = ("z", "phi")
        refs.append(np.broadcast_to(phi_ref, (n + 1,)))
    thrust = np.zeros((n, 4)) if thrust is None else thrust
    return EpisodeRecord(
        t=np.asarray(t, float), states=states, references=np.stack(refs, axis=1),
        observations=np.zeros((n + 1, 2)), actions=thrust / 60.0, thrust_command_n=thrust,
        thrust_applied_n=thrust, rewards=np.zeros(n) if rewards is None else rewards,
        reward_terms={}, terminated=False, truncated=True,
        state_names=("z", "phi", "theta", "w", "p", "q"), reference_names=names,
        thruster_names=("F1", "F2", "F3", "F4"), action_names=("F1", "F2", "F3", "F4"), dt=t[1] - t[0],
    )


def damped_step(t, target=5.0, start=0.2, zeta=0.3, wn=0.5):
    """Second-order step response from ``start`` to ``target``."""
    wd = wn * math.sqrt(1 - zeta**2)
    phase = math.atan2(math.sqrt(1 - zeta**2), zeta)
    y = 1 - np.exp(-zeta * wn * t) * np.sin(wd * t + phase) / math.sqrt(1 - zeta**2)
    return start + (target - start) * y


def test_step_response_overshoot_and_settling_match_the_analytic_values():
    t = np.arange(0, 60.0 + 1e-9, 0.01)
    zeta, wn = 0.3, 0.5
    z = damped_step(t, zeta=zeta, wn=wn)
    m = episode_metrics(make_record(t, z, 5.0))["channels"]["z"]
    # peak overshoot of a 2nd-order system: exp(-pi zeta / sqrt(1 - zeta^2)) of the step
    expected = 4.8 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert m["overshoot"] == pytest.approx(expected, rel=1e-4)
    # settling: the last time |e| leaves the 0.05 m band, found on the exact envelope-crossing
    e = 5.0 - z
    outside = np.flatnonzero(np.abs(e) > 0.05)
    assert m["settling_time_s"] == pytest.approx(t[outside[-1] + 1])
    # and it is near the envelope estimate ln(4.8 / (0.05 sqrt(1 - zeta^2))) / (zeta wn)
    envelope = math.log(4.8 / (0.05 * math.sqrt(1 - zeta**2))) / (zeta * wn)
    assert envelope - 2 * math.pi / (wn * math.sqrt(1 - zeta**2)) < m["settling_time_s"] <= envelope
    assert m["max_abs_error"] == pytest.approx(4.8)
    assert m["mae"]["after_settling"] <= 0.05


def test_downward_step_overshoot_uses_the_direction_of_travel():
    t = np.arange(0, 60.0, 0.1)
    z = damped_step(t, target=1.0, start=4.0)  # rising target 1 from 4: travel is negative
    m = episode_metrics(make_record(t, z, 1.0))["channels"]["z"]
    assert m["overshoot"] == pytest.approx(1.0 - z.min())
    assert 1.0 - z.min() > 0.5


def test_no_overshoot_for_a_monotone_approach():
    t = np.arange(0, 30.0, 0.1)
    z = 5.0 - 4.8 * np.exp(-t / 3.0)
    assert episode_metrics(make_record(t, z, 5.0))["channels"]["z"]["overshoot"] == 0.0


def test_constant_error_gives_that_mae_and_never_settles():
    t = np.arange(0, 10.0 + 1e-9, 0.1)
    m = episode_metrics(make_record(t, np.full(t.size, 4.7), 5.0),
                        windows={"late": (5.0, 10.0)})
    ch = m["channels"]["z"]
    assert ch["mae"]["episode"] == pytest.approx(0.3)
    assert ch["mae"]["late"] == pytest.approx(0.3)
    assert ch["settling_time_s"] is None
    assert ch["mae"]["after_settling"] is None
    json.dumps(m)  # None and floats only: JSON-ready


def test_signal_inside_the_band_settles_at_the_start_and_windows_select_samples():
    t = np.arange(0, 10.0 + 1e-9, 0.5)
    z = np.where(t < 5.0, 5.01, 4.98)
    m = episode_metrics(make_record(t, z, 5.0), windows={"late": (5.0, 10.0)})
    assert m["channels"]["z"]["settling_time_s"] == 0.0
    assert m["channels"]["z"]["mae"]["late"] == pytest.approx(0.02)
    assert m["channels"]["z"]["mae"]["episode"] == pytest.approx((10 * 0.01 + 11 * 0.02) / 21)


def test_bands_are_settings():
    t = np.arange(0, 10.0 + 1e-9, 0.1)
    z = 5.0 + 0.1 * np.sin(t)  # never within 0.05, always within 0.2
    assert settling_time(t, 5.0 - z, 0.05) is None
    m = episode_metrics(make_record(t, z, 5.0), bands={"z": 0.2})
    assert m["channels"]["z"]["settling_time_s"] == 0.0
    with pytest.raises(ValueError, match="band"):
        settling_time(t, z, 0.0)


def test_tracking_overshoot_follows_the_moving_reference():
    t = np.arange(0, 300.0, 0.5)
    ref = np.clip(2 * np.sin(t / 30) + 2, 1.25, 2.75)
    lag = np.clip(2 * np.sin((t - 3.0) / 30) + 2, 1.25, 2.75)  # lags the reference by 3 s
    z = lag + np.where((t > 30) & (t < 60), 0.15 * np.sin((t - 30) * np.pi / 30), 0.0)
    m = episode_metrics(make_record(t, z, ref))["channels"]["z"]
    # the lagging follower is behind, never past, except the 0.15 m bump on the upper plateau
    assert m["overshoot"] == pytest.approx(0.15, abs=2e-3)
    d = travel_direction(ref, 0.0)
    assert d[0] == 0 and d[10] == 1  # no motion at the first sample, then rising
    assert np.all(d[(t > 40) & (t < 50)] == 1)  # carried over the upper plateau


def test_overshoot_without_direction_is_max_abs_error():
    assert overshoot(np.full(5, 2.0), np.array([0.0, 0.1, -0.2, 0.05, 0.0])) == pytest.approx(0.2)


def test_usage_return_and_angle_channels():
    t = np.arange(0, 1.0 + 1e-9, 0.1)
    thrust = np.tile([10.0, -20.0, 5.0, 0.0], (10, 1))
    phi = np.full(t.size, 0.1)
    rec = make_record(t, np.full(t.size, 5.0), 5.0, thrust=thrust, rewards=np.full(10, -2.0),
                      phi=phi, phi_ref=0.0)
    m = episode_metrics(rec)
    assert m["thruster_usage_n"] == pytest.approx(35.0)
    assert m["return"] == pytest.approx(-20.0)
    assert m["channels"]["phi"]["mae"]["episode"] == pytest.approx(0.1)
    assert m["channels"]["phi"]["overshoot"] == 0.0  # stays on its side (never crosses 0)
    assert m["channels"]["z"]["settling_time_s"] == 0.0


def test_plots_label_several_controllers_and_write_png(tmp_path):
    from uuvrl.experiments.plotting import plot_episodes

    t = np.arange(0, 20.0 + 1e-9, 0.5)
    ref = np.clip(2 * np.sin(t / 30) + 2, 1.25, 2.75)
    a = make_record(t, ref + 0.05, ref, thrust=np.full((t.size - 1, 4), 3.0))
    b = make_record(t, ref - 0.02, ref, thrust=np.full((t.size - 1, 4), -1.0))
    fig = plot_episodes({"PID": a, "IL-TD3": b}, tmp_path / "f.png", "task 2")
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    axes = fig.axes
    assert len(axes) == 2 + 2  # depth vs reference, error, one thrust panel per controller
    labels = [line.get_label() for line in axes[0].get_lines()]
    assert labels == ["PID", "IL-TD3", "reference"]
    assert "[m]" in axes[0].get_ylabel() and "[s]" in axes[-1].get_xlabel()
    assert "thrust [N]" in axes[2].get_ylabel()
    with pytest.raises(ValueError, match="at least one"):
        plot_episodes([])


def test_training_plot_clips_the_reward_axis_to_the_curves_not_one_diverging_episode() -> None:
    from uuvrl.experiments.plotting import plot_training

    rng = np.random.default_rng(0)
    runs = [{"mean_step_reward": -3 + 0.1 * rng.standard_normal(100)} for _ in range(3)]
    runs[0]["mean_step_reward"][50] = -500.0  # one diverging episode of one seed
    fig = plot_training({"TD3": runs}, smooth=5)
    ax = fig.axes[0]
    bottom, top = ax.get_ylim()
    # the mean curve dips to about -36 over the 5 smoothed episodes; its band reaches ~-180
    assert -100 < bottom < -36 and -3 < top < 10 and "clipped" in ax.get_title()
    calm = plot_training({"TD3": [{"mean_step_reward": -3 + 0.1 * rng.standard_normal(100)}]})
    assert "clipped" not in calm.axes[0].get_title()
