"""The tank test on the twin: a trained actor flown over MAVLink (UDP loopback), the twin's
perturbations and sensors, the metrics, and the command's handling of bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numba
import numpy as np
import pytest

from uuvrl.hardware.logplot import read_log
from uuvrl.hardware.mavlink_link import MavLink, loopback_pair
from uuvrl.hardware.sitl import SensorModel, SitlTwin, TwinConfig, parse_model_scale
from uuvrl.hardware.tank_test import (
    CONDITIONS,
    FlightSettings,
    flight_metrics,
    fly,
    meets_bars,
    twin_config,
)
from uuvrl.vehicles import get_vehicle

numba.set_num_threads(1)
ROOT = Path(__file__).resolve().parents[1]
PRESET = ROOT / "configs" / "bluerov2" / "task1-residual-td3.yaml"


def test_flight_metrics_against_hand_values() -> None:
    s = FlightSettings(duration_s=4.0, window_s=2.0, target=(1.5, 0.0, 0.0))
    t = np.arange(0.0, 4.0001, 0.5)  # 0, 0.5, ..., 4
    z = np.array([0.2, 0.8, 1.3, 1.45, 1.52, 1.48, 1.5, 1.54, 1.46])
    phi = np.array([0.1, 0.0, 0.0, 0.0, 0.01, -0.01, 0.03, -0.01, 0.01])
    theta = np.zeros_like(t)
    thrust = np.zeros((t.size, 8))
    thrust[:, 4] = 10.0
    thrust[2, 5] = -30.0
    m = flight_metrics(t, np.column_stack([z, phi, theta]), thrust, np.full((t.size, 8), 1500.0), s)
    assert m["time_to_depth_s"] == 1.5  # first |z - 1.5| <= 0.1: 1.45 at t = 1.5
    hold = np.array([1.52, 1.48, 1.5, 1.54, 1.46]) - 1.5  # t >= 2
    assert m["depth_error_m"] == pytest.approx(np.abs(hold).mean())
    assert m["depth_oscillation_m"] == pytest.approx(0.5 * (0.04 + 0.04))
    assert m["roll_error_rad"] == pytest.approx(np.mean([0.01, 0.01, 0.03, 0.01, 0.01]))
    assert m["roll_oscillation_rad"] == pytest.approx(0.5 * (0.03 + 0.01))
    assert m["thrust_abs_peak_n"] == 40.0 and m["thrust_abs_mean_n"] == pytest.approx(10.0 + 30.0 / 9)
    assert meets_bars(m) == {"time_to_depth_s": True, "depth_error_m": True, "pitch_error_rad": True,
                             "roll_error_rad": True}
    never = flight_metrics(t, np.column_stack([np.zeros_like(t), phi, theta]), thrust,
                           np.full((t.size, 8), 1500.0), s)
    assert never["time_to_depth_s"] is None and not meets_bars(never)["time_to_depth_s"]


def test_twin_conditions_perturb_the_model_lag_and_sensors() -> None:
    nominal, heavy = twin_config("nominal"), twin_config("perturbed-heavy")
    link = MavLink(loopback_pair()[0], 1, 1)
    a, b = SitlTwin(link, nominal), SitlTwin(link, heavy)
    assert b.sim.thruster_lag_s == 0.06 and a.sim.thruster_lag_s == 0.04
    veh = get_vehicle("bluerov2-heavy")
    assert not np.allclose(a.sim.params, b.sim.params)
    np.testing.assert_allclose(a.sim.params, veh.params)
    with pytest.raises(ValueError, match="unknown tank-test condition"):
        twin_config("stormy")
    assert parse_model_scale("mass=1.2, damping=0.8") == {"mass": 1.2, "damping": 0.8}
    with pytest.raises(ValueError, match="KEY=NUMBER"):
        parse_model_scale("mass:1.2")
    with pytest.raises(ValueError, match="model_scale"):
        parse_model_scale("volume=1.2")
    with pytest.raises(ValueError, match=r"sensors\.depth_noise_m"):
        SensorModel(depth_noise_m=-1.0)


def _reported_roll(config: TwinConfig, n: int = 200) -> np.ndarray:
    """Roll values of the twin's ATTITUDE messages over ``n`` sends, read back from the link."""
    twin_end, deploy_end = loopback_pair()
    twin = SitlTwin(MavLink(twin_end, 1, 1), config)
    rx = MavLink(deploy_end, 255, 190, accept_systems=[1])
    for _ in range(n):
        twin._send("ATTITUDE")
    return np.array([m.roll for m in rx.poll(0.0) if m.get_type() == "ATTITUDE"])


def test_twin_sensor_bias_and_noise_reach_the_telemetry_seeded() -> None:
    base = dict(initial_state=[1.0, 0.2, 0.0, 0.0, 0.0, 0.0])
    exact = _reported_roll(TwinConfig(**base))
    np.testing.assert_allclose(exact, 0.2, atol=1e-6)
    noisy_cfg = TwinConfig(**base, sensors=SensorModel(attitude_noise_rad=0.01, attitude_bias_rad=(0.03, 0.0),
                                                      seed=5))
    noisy = _reported_roll(noisy_cfg)
    assert noisy.mean() == pytest.approx(0.23, abs=0.003) and noisy.std() == pytest.approx(0.01, rel=0.2)
    np.testing.assert_array_equal(noisy, _reported_roll(noisy_cfg))  # seeded


def _tiny_residual_run(tmp_path: Path) -> Path:
    """The BlueROV2 residual preset trained for one short episode (a small trained actor)."""
    pytest.importorskip("torch")
    from uuvrl.cli import main

    out = tmp_path / "run"
    assert main(["train", str(PRESET), "--episodes", "2", "--out", str(out),
                 "--set", "env.max_steps=80", "--set", "algo.warmup_steps=40",
                 "--set", "algo.actor_burn_in_steps=0", "--set", "algo.batch_size=32",
                 "--set", "train.validate_every=0", "--set", "train.progress_bar=false",
                 "--set", "train.tensorboard=false", "--set", "algo.actor_hidden=[32,32]",
                 "--set", "algo.critic_hidden=[32,32]"]) == 0
    return out


def test_trained_residual_actor_flies_the_perturbed_twin_over_udp(tmp_path: Path) -> None:
    run = _tiny_residual_run(tmp_path)
    policy = json.loads((run / "policy.json").read_text())
    assert policy["residual"]["base"] == "pid-tuned" and policy["dt_s"] == 0.05
    assert policy["residual"]["gate"] == [0.1, 0.05, 0.05, 0.2, 0.2, 0.2]  # the gated controller flies
    log = tmp_path / "flight.csv"
    settings = FlightSettings(duration_s=8.0, window_s=5.0)
    flight = fly(str(run), "perturbed-heavy+current", settings, log_path=log)
    m = flight.metrics
    assert m["stop_reason"] == "duration reached" and m["cycles"] == 160 and m["neutral_cycles"] == 0
    assert m["controller_dt_s"] == 0.05
    assert m["time_to_depth_s"] is not None and m["time_to_depth_s"] <= 3.0, m
    assert abs(flight.state[-1, 0] - settings.target[0]) < 0.15
    # every command within the safety limits: what the vehicle received and what the loop sent
    assert flight.pwm_us.min() >= 1100.0 and flight.pwm_us.max() <= 1900.0
    rows = read_log(log)
    pwm = np.column_stack([rows[f"pwm_us_{n}"] for n in range(1, 9)])
    thrust = np.column_stack([rows[f"thrust_n_{n}"] for n in range(1, 9)])
    assert len(pwm) == 160 and pwm.min() >= 1100.0 and pwm.max() <= 1900.0
    assert np.nanmax(np.abs(thrust)) <= 40.0 + 1e-9
    assert np.all(pwm[:, :4] == 1500.0)  # the horizontal motors are not driven


def test_cli_tank_test_writes_report_and_refuses_bad_input_first(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from uuvrl.cli import main

    out = tmp_path / "tt"
    assert main(["tank-test", "--controller", "pid", "--conditions", "stormy", "--out", str(out)]) == 2
    assert "unknown ['stormy']" in capsys.readouterr().err and not out.exists()
    assert main(["tank-test", "--controller", "pid", "--controller", str(tmp_path / "no-run"),
                 "--out", str(out)]) == 2
    assert "no-run" in capsys.readouterr().err and not out.exists()
    assert main(["tank-test", "--controller", "paper PID=pid", "--conditions", "nominal", "current",
                 "--duration", "11", "--out", str(out)]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert [f["condition"] for f in doc["flights"]] == ["nominal", "current"]
    assert {f["label"] for f in doc["flights"]} == {"paper PID"}
    assert set(doc["conditions"]) == {"nominal", "current"}
    assert doc["conditions"]["current"] == CONDITIONS["current"]
    report = (out / "REPORT.md").read_text()
    assert "| paper, real tank (IL-TD3) |" in report and "## current" in report
    assert (out / "flight-nominal.png").stat().st_size > 10_000


def test_actor_origin_names_the_checkpoint_a_run_folder_holds(tmp_path: Path) -> None:
    from uuvrl.hardware.tank_test import actor_origin

    run = tmp_path / "seed-0"
    (run / "last").mkdir(parents=True)
    header = "episode,env_steps,phase,score,depth_mae_m,attitude_mae_rad,thrust_abs_n,pid_depth_mae_m," \
             "pid_attitude_mae_rad,pid_thrust_abs_n,best"
    rows = ["0,0,init,0.52,0,0,0,0,0,0,1", "5,600,rl,0.48,0,0,0,0,0,0,1", "10,1200,rl,0.61,0,0,0,0,0,0,0"]
    (run / "validation.csv").write_text("\n".join([header, *rows]) + "\n")
    assert actor_origin(str(run)) == {"checkpoint": "best", "episode": 5, "score": 0.48}
    assert actor_origin(str(run / "last")) == {"checkpoint": "last", "episode": 10, "score": 0.61}
    assert actor_origin("pid") is None and actor_origin(str(tmp_path)) is None


def test_command_line_is_recorded_only_when_started_as_that_command(monkeypatch: pytest.MonkeyPatch) -> None:
    from uuvrl.cli import command_line

    monkeypatch.setattr("sys.argv", ["uuvrl", "tank-test", "--controller", "PID (tuned)=pid-tuned"])
    assert command_line("tank-test") == "uuvrl tank-test --controller 'PID (tuned)=pid-tuned'"
    assert command_line("baselines") == ""
