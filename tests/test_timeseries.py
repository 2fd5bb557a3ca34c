"""timeseries.csv: the writer and the reader agree (plain and gzipped), and a malformed file is
refused with an error naming the file, the line and the column."""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np
import pytest

from uuvrl.experiments.episode import EpisodeRecord
from uuvrl.experiments.report import record_from_timeseries
from uuvrl.experiments.timeseries import read_timeseries, write_timeseries
from uuvrl.io import FileFormatError


def _record(n: int = 5) -> EpisodeRecord:
    """A synthetic episode of ``n`` steps: two states, one reference, two thrusters, one action."""
    rng = np.random.default_rng(0)
    t = np.arange(n + 1) * 0.1
    return EpisodeRecord(
        t=t, states=rng.normal(size=(n + 1, 2)), references=np.full((n + 1, 1), 4.8),
        observations=rng.normal(size=(n + 1, 3)), actions=rng.uniform(-1, 1, (n, 1)),
        thrust_command_n=rng.normal(size=(n, 2)), thrust_applied_n=rng.normal(size=(n, 2)),
        rewards=rng.normal(size=n), reward_terms={"z": rng.normal(size=n), "u": rng.normal(size=n)},
        terminated=False, truncated=True, state_names=("z", "w"), reference_names=("z",),
        thruster_names=("F1", "F2"), action_names=("F1",), dt=0.1, label="PID")


def test_written_timeseries_reads_back_plain_and_gzipped(tmp_path: Path) -> None:
    rec = _record()
    path = tmp_path / "eval" / "timeseries.csv"
    write_timeseries(path, rec)
    head = path.read_text().splitlines()[0].split(",")
    assert head == ["t_s", "z", "w", "z_ref", "action_F1", "F1_command_n", "F2_command_n",
                    "F1_applied_n", "F2_applied_n", "reward", "reward_z", "reward_u"]
    assert path.read_text().splitlines()[-1].endswith(",,,,,,,,")  # the last row has no step
    gz = tmp_path / "timeseries.csv.gz"
    gz.write_bytes(gzip.compress(path.read_bytes()))
    for back in (read_timeseries(path, "PID"), read_timeseries(gz, "PID"), record_from_timeseries(gz, "PID")):
        assert (back.state_names, back.reference_names) == (rec.state_names, rec.reference_names)
        assert (back.thruster_names, back.action_names) == (rec.thruster_names, rec.action_names)
        assert back.dt == pytest.approx(0.1) and back.label == "PID" and back.observations.shape == (6, 1)
        for name in ("t", "states", "references", "actions", "thrust_command_n", "thrust_applied_n",
                     "rewards"):
            np.testing.assert_allclose(getattr(back, name), getattr(rec, name), rtol=1e-8, err_msg=name)
        assert back.reward_terms.keys() == rec.reward_terms.keys()
        np.testing.assert_allclose(back.reward_terms["u"], rec.reward_terms["u"], rtol=1e-8)


@pytest.mark.parametrize(("edit", "match"), [
    (lambda lines: [], "empty file"),
    (lambda lines: ["time" + lines[0][3:], *lines[1:]], r"line 1: the first column is 'time', expected t_s"),
    (lambda lines: [lines[0], lines[1] + ",7", *lines[2:]], r"line 2: 13 cells, expected 12"),
    (lambda lines: [lines[0], lines[1], "0.1,x" + lines[2][lines[2].index(",", 4):], *lines[3:]],
     r"line 3, column z: 'x' is not a number"),
    (lambda lines: [lines[0].replace("z_ref", "zr"), *lines[1:]], "no NAME_ref column"),
    (lambda lines: [lines[0].replace("F2_applied_n", "F2_other"), *lines[1:]],
     r"missing column\(s\) \['F2_applied_n'\]"),
    (lambda lines: lines[:1], "no data rows after the header"),
])
def test_a_malformed_timeseries_names_the_file_and_the_place(tmp_path: Path, edit, match: str) -> None:
    path = tmp_path / "timeseries.csv"
    write_timeseries(path, _record())
    path.write_text("\n".join(edit(path.read_text().splitlines())) + "\n")
    with pytest.raises(FileFormatError, match=match) as info:
        read_timeseries(path)
    assert str(path) in str(info.value)


def test_a_corrupt_gzip_is_a_format_error(tmp_path: Path) -> None:
    path = tmp_path / "timeseries.csv.gz"
    path.write_bytes(b"not gzip at all")
    with pytest.raises(FileFormatError, match=r"not a readable timeseries\.csv"):
        read_timeseries(path)
