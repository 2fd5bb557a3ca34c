"""Malformed input to every command fails clearly and early (property-based, Hypothesis).

Each property generates a kind of bad input (config values and files, ``--set`` items, scenario
files, grid files, thrust logs, ``policy.json``), runs ``uuvrl.cli.main`` in-process and asserts:
a non-zero exit, one ``uuvrl CMD: error:`` line and no traceback, a message that names the
offender (the file, the key or the option), and the files already in the output folder unchanged.
``uuvrl train --check`` stops after validation, so no generated config ever trains.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uuvrl.cli import main
from uuvrl.learning import config as config_module
from uuvrl.learning.config import SECTIONS

ROOT = Path(__file__).resolve().parents[1]
TD3 = ROOT / "configs/paper/task1-td3.yaml"
BOUNDED = settings(max_examples=30, deadline=None,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

NASTY_NUMBERS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 10**30, -(10**30), -1, 0, 1e-320]
NASTY_TEXT = ["", "abc", "[1, 2", "{a: [}", "../../escaped", "\t: x", "nan", "1e999", "- 1"]


@contextlib.contextmanager
def workdir() -> Iterator[Path]:
    """A fresh folder per example, with an output folder holding a file that must survive."""
    with tempfile.TemporaryDirectory() as d:
        root = Path(d)
        (root / "out").mkdir()
        (root / "out" / "keep.txt").write_text("earlier result\n")
        yield root


def run_cli(argv: list[str]) -> tuple[int, str]:
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse's usage errors
            rc = exc.code if isinstance(exc.code, int) else 1
    return rc, err.getvalue()


def assert_refused(rc: int, stderr: str, root: Path, *names: str) -> None:
    """Non-zero exit, no traceback, one error line naming one of ``names``; earlier files kept."""
    assert rc != 0, f"accepted: {stderr}"
    assert "Traceback" not in stderr, stderr
    assert "internal error" not in stderr, stderr
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert lines and "error:" in lines[-1], stderr
    if names:
        assert any(n in lines[-1] for n in names), (names, lines[-1])
    assert (root / "out" / "keep.txt").read_text() == "earlier result\n"
    escaped = [p for p in root.parent.glob("escaped*")] + list(root.glob("escaped*"))
    assert not escaped, escaped


# ---- configs -------------------------------------------------------------------------------
def _numeric_fields() -> list[tuple[str, str, Any]]:
    """(section, key, range) of every numeric config field with a range."""
    out = []
    for section, cls in SECTIONS.items():
        for f in dataclasses.fields(cls):
            if "range" in f.metadata:
                out.append((section, f.name, f.metadata["range"]))
    return out


FIELDS = _numeric_fields()


def _out_of_range(spec: tuple[float | None, float | None, bool]) -> st.SearchStrategy[Any]:
    lo, hi, lo_open = spec
    bad: list[Any] = [math.nan, math.inf, -math.inf]
    if lo is not None:
        bad.append(lo if lo_open else lo - 1)
        bad.append(lo - 1e6)
    if hi is not None:
        bad.extend([hi * 2 + 1, 1e308])
    return st.sampled_from(bad)


@st.composite
def bad_value(draw: Any) -> tuple[str, Any]:
    section, key, spec = draw(st.sampled_from(FIELDS))
    value = draw(st.one_of(_out_of_range(spec), st.sampled_from(["abc", [1, "x"], {"a": 1}])))
    return f"{section}.{key}", value


@BOUNDED
@given(bad_value())
def test_config_file_with_a_bad_value_is_refused_naming_the_key(item: tuple[str, Any]) -> None:
    key, value = item
    section, _, name = key.partition(".")
    with workdir() as root:
        cfg = root / "bad.yaml"
        cfg.write_text(yaml.safe_dump({section: {name: value}}))
        rc, err = run_cli(["train", str(cfg), "--check", "--out", str(root / "out")])
        assert_refused(rc, err, root, key)
        assert str(cfg) in err


@BOUNDED
@given(bad_value())
def test_set_with_a_bad_value_is_refused_naming_the_key(item: tuple[str, Any]) -> None:
    key, value = item
    text = value if isinstance(value, str) else json.dumps(value).replace("NaN", ".nan").replace(
        "-Infinity", "-.inf").replace("Infinity", ".inf")
    with workdir() as root:
        rc, err = run_cli(["train", str(TD3), "--set", f"{key}={text}", "--check",
                           "--out", str(root / "out")])
        assert_refused(rc, err, root, key)


@BOUNDED
@given(st.sampled_from([k for k, _, _ in FIELDS]), st.sampled_from(NASTY_TEXT[1:5]))
def test_set_that_is_not_yaml_is_refused_naming_the_item(key: str, raw: str) -> None:
    with workdir() as root:
        rc, err = run_cli(["train", str(TD3), "--set", f"{key}={raw}", "--check",
                           "--out", str(root / "out")])
        assert_refused(rc, err, root, key)


@BOUNDED
@given(st.one_of(
    st.sampled_from(["", "\n", "# only a comment\n", "---\n", "~\n", "[]\n", "- 1\n", "42\n",
                     "env: " + "[" * 2000 + "]" * 2000 + "\n"]),
    st.binary(min_size=1, max_size=64).filter(lambda b: b"\x00" in b or not _utf8(b)),
))
def test_empty_binary_or_odd_config_files_are_refused_naming_the_file(text: str | bytes) -> None:
    with workdir() as root:
        cfg = root / "odd.yaml"
        (cfg.write_bytes if isinstance(text, bytes) else cfg.write_text)(text)  # type: ignore[operator]
        rc, err = run_cli(["train", str(cfg), "--check", "--out", str(root / "out")])
        assert_refused(rc, err, root, str(cfg))


def _utf8(b: bytes) -> bool:
    try:
        b.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return True


@BOUNDED
@given(st.integers(min_value=0, max_value=200))
def test_a_key_given_twice_is_refused(pick: int) -> None:
    lines = [ln for ln in TD3.read_text().splitlines() if ln.startswith("  ") and ":" in ln]
    line = lines[pick % len(lines)]
    text = TD3.read_text().replace(line, f"{line}\n{line}", 1)
    with workdir() as root:
        cfg = root / "dup.yaml"
        cfg.write_text(text)
        rc, err = run_cli(["train", str(cfg), "--check", "--out", str(root / "out")])
        assert_refused(rc, err, root, "given twice")
        assert str(cfg) in err


@pytest.mark.parametrize("target", ["file", "devnull"])
def test_train_out_that_is_a_file_is_refused(tmp_path: Path, target: str) -> None:
    out = tmp_path / "afile"
    out.write_text("keep")
    path = "/dev/null" if target == "devnull" else str(out)
    rc, err = run_cli(["train", str(TD3), "--out", path])
    assert rc == 2 and "Traceback" not in err and path in err
    assert out.read_text() == "keep"


def test_a_valid_config_passes_the_check(tmp_path: Path) -> None:
    """The properties above would pass on a ``--check`` that refuses everything."""
    rc, err = run_cli(["train", str(TD3), "--check", "--out", str(tmp_path / "run")])
    assert rc == 0, err
    assert not (tmp_path / "run").exists()


def test_every_numeric_config_field_has_a_range() -> None:
    import typing

    numeric = (int, float, float | None, int | None, tuple[int, ...], tuple[float, ...])
    for section, cls in SECTIONS.items():
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if hints[f.name] in numeric:
                assert "range" in f.metadata, f"{section}.{f.name} has no documented range"
    assert config_module.MAX_ENV_STEPS > 400 * 600


# ---- scenario files --------------------------------------------------------------------------
SCENARIO_BAD: dict[str, list[Any]] = {
    "name": ["../../escaped", "a/b", ".hidden", "", "x" * 200, [1], None],
    "duration_s": [*NASTY_NUMBERS, "long"],
    "dt": [*NASTY_NUMBERS, 1e300],
    "initial_state": [[math.nan] * 6, [1e300, 0, 0, 0, 0, 0], [1, 2], "deep", [0, 0, 0, 99, 0, 0]],
    "target": [[math.inf, 0, 0], [5, 0], [1e6, 0, 0], "x"],
    "obs_noise_std": [math.nan, -1, 1e9, [math.nan], "x"],
    "window_s": [[5, 1], [0, 1e300], [math.nan, 1], [-1, 5]],
    "current": ["bogus", 5],
    "faults": [["9:0.5"], ["4:abc"], "4:0.5x", [{"thruster": 4, "efficiency": math.nan}]],
    "task": ["bogus", 5],
    "vehicle": ["bogus"],
    "bogus_field": [1],
}


@st.composite
def bad_scenario(draw: Any) -> tuple[str, dict[str, Any]]:
    key = draw(st.sampled_from(sorted(SCENARIO_BAD)))
    value = draw(st.sampled_from(SCENARIO_BAD[key]))
    data: dict[str, Any] = {"name": "probe", "duration_s": 20.0}
    if key == "target":
        data["task"] = "depth-attitude"
    data[key] = value
    return key, data


@BOUNDED
@given(bad_scenario())
def test_bad_scenario_files_are_refused_before_anything_runs(item: tuple[str, dict[str, Any]]) -> None:
    key, data = item
    if key == "duration_s" and data[key] == 1e-320:  # positive: refused by the window, not the range
        data["window_s"] = [0.0, 1.0]
    with workdir() as root:
        scen = root / "scenario.yaml"
        scen.write_text(yaml.safe_dump(data))
        (root / "out" / "metrics.json").write_text("{}")
        rc, err = run_cli(["evaluate", "--controller", "pid", "--scenario", str(scen),
                           "--out", str(root / "out")])
        assert_refused(rc, err, root, str(scen), "scenario 'probe'")
        assert (root / "out" / "metrics.json").read_text() == "{}"


# ---- grid files ----------------------------------------------------------------------------
GRID_BAD: list[dict[str, Any]] = [
    {"name": "../../escaped"}, {"name": "a/b"}, {"seeds": 10**6}, {"seeds": 0}, {"seeds": [1, 1]},
    {"seeds": list(range(2000))}, {"workers": -1}, {"workers": "two"},
    {"search": {"space": {"algo.tau": {"uniform": [0.001, 0.01]}}, "samples": 10**7}},
    {"search": {"space": {"algo.tau": {"uniform": [math.nan, 0.01]}}}},
    {"search": {"space": {"algo.tau": {"uniform": [0.001, 0.01]}}, "seed": -5}},
    {"grid": {"algo.gamma": [math.nan]}}, {"grid": {"algo.actor_lr": [1e308]}},
    {"grid": {"algo.batch_size": list(range(1, 150)), "algo.policy_delay": list(range(1, 150))}},
    {"grid": {"algo.bogus": [1]}}, {"evaluation": {"episodes": 10**6}}, {"set": {"train.n_seeds": 10**6}},
    {"bogus": 1}, {"base": "missing.yaml"}, {"baselines": ["bogus"]},
]


@BOUNDED
@given(st.sampled_from(GRID_BAD), st.booleans())
def test_bad_grid_files_are_refused_naming_the_file(bad: dict[str, Any], dry: bool) -> None:
    with workdir() as root:
        grid = root / "grid.yaml"
        data = {"name": "probe", "base": str(TD3), "seeds": 1, **bad}
        grid.write_text(yaml.safe_dump(data))
        argv = ["sweep", str(grid), "--out", str(root / "out")] + (["--dry-run"] if dry else [])
        rc, err = run_cli(argv)
        assert_refused(rc, err, root, str(grid))


@BOUNDED
@given(st.sampled_from(["--workers", "--cpus-per-run"]),
       st.sampled_from(["two", "-1", "0", "1.5", "nan", "inf", "1e9", ""]))
def test_bad_sweep_options_are_usage_errors(flag: str, value: str) -> None:
    if flag == "--cpus-per-run" and value == "1.5":
        value = "-1.5"
    with workdir() as root:
        grid = root / "grid.yaml"
        grid.write_text(yaml.safe_dump({"name": "probe", "base": str(TD3)}))
        rc, err = run_cli(["sweep", str(grid), flag, value, "--out", str(root / "out")])
        assert_refused(rc, err, root, flag)


# ---- thrust logs and simulate options -------------------------------------------------------------
@st.composite
def bad_thrust_csv(draw: Any) -> tuple[str, str]:
    header = "F1,F2,F3,F4"
    rows = [",".join(["1.0"] * 4) for _ in range(draw(st.integers(1, 4)))]
    kind = draw(st.sampled_from(["cell", "header", "width", "empty"]))
    if kind == "cell":
        cell = draw(st.sampled_from(["nan", "inf", "-inf", "1e400", "abc", "", "1e308", "0x10"]))
        r, c = draw(st.integers(0, len(rows) - 1)), draw(st.integers(0, 3))
        cells = rows[r].split(",")
        cells[c] = cell
        rows[r] = ",".join(cells)
        return "line", "\n".join([header, *rows]) + "\n"
    if kind == "header":
        return "line 1", "\n".join([draw(st.sampled_from(["F1,F2,F3", "F4,F3,F2,F1", "a,b,c,d"])),
                                    *rows]) + "\n"
    if kind == "width":
        return "line", "\n".join([header, rows[0] + ",1.0", *rows[1:]]) + "\n"
    return "", draw(st.sampled_from(["", header + "\n"]))


@BOUNDED
@given(bad_thrust_csv())
def test_bad_thrust_logs_are_refused_naming_the_file_and_line(item: tuple[str, str]) -> None:
    where, text = item
    with workdir() as root:
        log = root / "thrust.csv"
        log.write_text(text)
        out = root / "out" / "keep.txt"
        rc, err = run_cli(["simulate", "--thrust", str(log), "--out", str(out)])
        assert_refused(rc, err, root, str(log))
        assert where in err


@BOUNDED
@given(st.sampled_from(["--x0", "--dt", "--substeps", "--thruster-lag"]),
       st.sampled_from(["nan", "inf", "-1", "1e300", "0", "abc", "1,2", "1e308,0,0,0,0,0"]))
def test_bad_simulate_options_are_refused_naming_the_option(flag: str, value: str) -> None:
    if flag == "--thruster-lag" and value == "0":
        value = "-0.5"
    with workdir() as root:
        log = root / "thrust.csv"
        log.write_text("F1,F2,F3,F4\n1,1,1,1\n")
        out = root / "out" / "keep.txt"
        rc, err = run_cli(["simulate", "--thrust", str(log), flag, value, "--out", str(out)])
        assert_refused(rc, err, root, flag)


# ---- policy.json ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run-like folder with a small ONNX actor and a matching policy.json."""
    pytest.importorskip("torch")
    from uuvrl.learning.export import export_onnx
    from uuvrl.learning.networks import Actor
    from uuvrl.policy_file import PolicyFile

    d = tmp_path_factory.mktemp("policy")
    export_onnx(Actor(6, 4, (4,)), [60.0] * 4, d / "actor.onnx")
    PolicyFile(observation_names=("z_err", "phi_err", "theta_err", "w", "p", "q"),
               thruster_names=("F1", "F2", "F3", "F4"), thrust_limit_n=(60.0,) * 4, dt_s=0.1,
               task="depth-attitude", env_id="uuvrl/DepthAttitude-v0", env_options={},
               algorithm="td3", vehicle="odin", actuated_thrusters=(1, 2, 3, 4)).write(d)
    return d


POLICY_MUTATIONS: list[Callable[[dict[str, Any]], None]] = [
    lambda p: p["action"].__setitem__("thrust_limit_n", [0.0] * 4),
    lambda p: p["action"].__setitem__("thrust_limit_n", [60.0] * 3),
    lambda p: p["action"].__setitem__("thrust_limit_n", [math.nan] * 4),
    lambda p: p["action"].__setitem__("thrust_limit_n", [6.0] * 4),
    lambda p: p["action"].__setitem__("thrust_limit_n", [-60.0] * 4),
    lambda p: p["observation"].__setitem__("names", ["a", "b", "c", "d", "e", "f"]),
    lambda p: p["observation"].__setitem__("names", ["z_err", "phi_err", "theta_err", "w", "p"]),
    lambda p: p["observation"].__setitem__("names", ["z_err", "phi_err", "theta_err", "w", "q", "p"]),
    lambda p: (p["action"].__setitem__("names", ["F1", "F2", "F3"]),
               p["action"].__setitem__("thrust_limit_n", [60.0] * 3), p.pop("actuated_thrusters")),
    lambda p: p["action"].__setitem__("names", ["F4", "F3", "F2", "F1"]),
    lambda p: p.__setitem__("dt_s", math.inf),
    lambda p: p.__setitem__("env_id", "uuvrl/DepthTracking-v0"),
    lambda p: p.__setitem__("observation_set", "bogus"),
    lambda p: p.__setitem__("format", "other-1"),
    lambda p: p.pop("action"),
    lambda p: p.__setitem__("actuated_thrusters", [1, 2, 3, 9]),
]


@BOUNDED
@given(st.sampled_from(range(len(POLICY_MUTATIONS))))
def test_policy_json_that_does_not_fit_its_actor_or_task_is_refused(exported: Path, i: int) -> None:
    import shutil

    with workdir() as root:
        run = root / "run"
        shutil.copytree(exported, run)
        policy = json.loads((run / "policy.json").read_text())
        POLICY_MUTATIONS[i](policy)
        (run / "policy.json").write_text(json.dumps(policy).replace("NaN", "NaN"))
        rc, err = run_cli(["evaluate", "--controller", str(run / "actor.onnx"),
                           "--scenario", "task1-normal", "--out", str(root / "out")])
        assert_refused(rc, err, root, str(run))


@BOUNDED
@given(st.one_of(st.binary(max_size=80), st.sampled_from([b"", b"{", b"[]", b"null", b"{\"format\": 1}"])))
def test_damaged_policy_or_onnx_files_are_refused_naming_the_file(exported: Path, data: bytes) -> None:
    import shutil

    with workdir() as root:
        run = root / "run"
        shutil.copytree(exported, run)
        target = run / ("policy.json" if len(data) % 2 else "actor.onnx")
        target.write_bytes(data)
        rc, err = run_cli(["evaluate", "--controller", str(run / "actor.onnx"),
                           "--scenario", "task1-normal", "--out", str(root / "out")])
        assert_refused(rc, err, root, str(target))


def test_the_exported_policy_itself_evaluates(exported: Path, tmp_path: Path) -> None:
    """The policy properties above would pass on a loader that refuses everything."""
    scen = tmp_path / "short.yaml"
    scen.write_text("name: short\nduration_s: 2\nwindow_s: [0, 2]\n")
    rc, err = run_cli(["evaluate", "--controller", str(exported / "actor.onnx"),
                       "--scenario", str(scen), "--out", str(tmp_path / "out")])
    assert rc == 0, err
    assert (tmp_path / "out" / "metrics.json").exists()


# ---- the error boundary ----------------------------------------------------------------------
def test_debug_flag_and_env_var_show_the_traceback(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                                   ) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("algo: {gamma: .nan}\n")
    rc, err = run_cli(["train", str(bad), "--check"])
    assert rc == 2 and err.count("\n") == 1 and "algo.gamma" in err
    with pytest.raises(ValueError, match=r"algo\.gamma"):
        main(["--debug", "train", str(bad), "--check"])
    with pytest.raises(ValueError, match=r"algo\.gamma"):
        main(["train", str(bad), "--check", "--debug"])
    monkeypatch.setenv("UUVRL_DEBUG", "1")
    with pytest.raises(ValueError, match=r"algo\.gamma"):
        main(["train", str(bad), "--check"])


def test_an_internal_error_says_so_and_how_to_see_it(monkeypatch: pytest.MonkeyPatch) -> None:
    import uuvrl.cli.simulate as simulate

    def boom(args: Any) -> int:
        raise TypeError("a bug")

    monkeypatch.setattr(simulate, "run", boom)
    rc, err = run_cli(["simulate", "--thrust", "x.csv", "--out", "y.csv"])
    assert rc == 1
    assert "internal error: TypeError: a bug" in err and "--debug" in err and "Traceback" not in err


def test_ctrl_c_exits_130_with_a_line(monkeypatch: pytest.MonkeyPatch) -> None:
    import uuvrl.cli.simulate as simulate

    def interrupted(args: Any) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(simulate, "run", interrupted)
    rc, err = run_cli(["simulate", "--thrust", "x.csv", "--out", "y.csv"])
    assert rc == 130 and "interrupted" in err
