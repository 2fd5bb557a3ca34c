"""`uuvrl simulate`: replay a thrust log, and its errors on bad files."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from uuvrl.cli import main
from uuvrl.simulator import Simulator
from uuvrl.thrusters import ThrusterFault
from uuvrl.vehicles import odin


def write_csv(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_simulate_replays_the_log(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    thrust = rng.uniform(-60, 60, size=(40, 4))
    src = tmp_path / "thrust.csv"
    np.savetxt(src, thrust, delimiter=",", header="F1,F2,F3,F4", comments="")
    out = tmp_path / "states.csv"
    rc = main(["simulate", "--vehicle", "odin", "--x0", "0.2,1.0,-1.0,0,0,0", "--thrust", str(src),
               "--dt", "0.1", "--current", "paper-task1", "--fault", "4:0.5", "--out", str(out)])
    assert rc == 0
    header = out.read_text().splitlines()[0]
    assert header == "t,z,phi,theta,w,p,q"
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table.shape == (41, 7)
    np.testing.assert_allclose(table[:, 0], np.arange(41) * 0.1)
    sim = Simulator(odin(), dt=0.1, current="paper-task1", faults=[ThrusterFault(4, 0.5)])
    states, _ = sim.rollout(np.array([[0.2, 1.0, -1.0, 0, 0, 0]]), thrust[:, None, :])
    np.testing.assert_allclose(table[:, 1:], states[:, 0], rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("F1,F2,F3\n1,2,3\n", r"missing columns \['F4'\]"),
        ("F1,F2,F3,F4,F5\n1,2,3,4,5\n", r"unexpected columns \['F5'\]"),
        ("F1,F2,F3,F4\n1,2,3,4\n1,2,3\n", r"line 3: 3 values, expected 4"),
        ("F1,F2,F3,F4\n1,2,3,4\n1,abc,3,4\n", r"line 3, column F2: 'abc' is not a number"),
        ("F1,F2,F3,F4\n1,2,nan,4\n", r"line 2, column F3: 'nan' is not finite"),
        ("F1,F2,F3,F4\n", r"no data rows"),
    ],
)
def test_simulate_bad_files_name_row_and_column(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, message: str
) -> None:
    src = write_csv(tmp_path / "bad.csv", text)
    out = tmp_path / "states.csv"
    out.write_text("keep me\n")
    rc = main(["simulate", "--thrust", str(src), "--out", str(out)])
    assert rc == 2
    err = capsys.readouterr().err
    assert "bad.csv" in err
    assert re.search(message, err), err
    assert out.read_text() == "keep me\n"  # nothing already written is lost


def test_simulate_bad_x0(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = write_csv(tmp_path / "t.csv", "F1,F2,F3,F4\n0,0,0,0\n")
    rc = main(["simulate", "--x0", "1,2", "--thrust", str(src), "--out", str(tmp_path / "o.csv")])
    assert rc == 2
    assert "z,phi,theta,w,p,q" in capsys.readouterr().err


def test_a_thruster_lag_the_integrator_cannot_take_names_the_flag(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = write_csv(tmp_path / "t.csv", "F1,F2,F3,F4\n0,0,0,0\n")
    out = tmp_path / "o.csv"
    rc = main(["simulate", "--thrust", str(src), "--thruster-lag", "0.001", "--out", str(out)])
    assert rc == 2 and not out.exists()
    assert re.search(r"--thruster-lag 0\.001: .*below half the RK4 sub-step", capsys.readouterr().err)
    assert main(["sitl", "--thruster-lag", "0.001", "--duration", "0.1",
                 "--connection", "udpout:127.0.0.1:14998"]) == 2
    assert "--thruster-lag 0.001:" in capsys.readouterr().err


def test_simulate_bluerov2_uses_its_own_state_names(tmp_path: Path) -> None:
    src = tmp_path / "thrust.csv"
    rows = np.zeros((20, 8))
    rows[:, 4:] = 5.0  # the four vertical thrusters push up
    np.savetxt(src, rows, delimiter=",", header=",".join(f"F{i}" for i in range(1, 9)), comments="")
    out = tmp_path / "states.csv"
    assert main(["simulate", "--vehicle", "bluerov2-heavy", "--x0", "0,0,1.0,0,0,0,0,0,0,0,0,0",
                 "--thrust", str(src), "--out", str(out)]) == 0
    assert out.read_text().splitlines()[0] == "t,x,y,z,phi,theta,psi,u,v,w,p,q,r"
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    assert table[-1, 3] < 1.0  # rose: depth decreased
