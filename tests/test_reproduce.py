"""uuvrl reproduce: the campaign's runs, a --quick campaign end to end (figures, tables, claims,
raw results), skip-completed on a rerun, an interrupted run resuming from its checkpoint, and
uuvrl report re-rendering the same numbers without training."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from uuvrl.cli import main
from uuvrl.experiments.campaign import QUICK_OVERRIDES, CampaignSettings, campaign_specs
from uuvrl.experiments.sweep import seed_batches


def test_campaign_runs_every_algorithm_task_and_seed_plus_the_pid() -> None:
    specs = campaign_specs(CampaignSettings(seeds=3))
    train = [s for s in specs if s.kind == "train"]
    assert len(train) == 2 * 3 * 3 and len({s.run_id for s in specs}) == len(specs)
    cfgs = [s.config() for s in train]
    assert {(c.env.task, c.algo.name, c.train.seed) for c in cfgs} == {
        (t, a, k) for t in ("task1", "task2") for a in ("il-td3", "td3", "ddpg") for k in range(3)}
    assert {c.train.episodes for c in cfgs if c.env.task == "task1"} == {400}  # the presets
    assert all(s.scenarios == (f"{s.task}-normal", f"{s.task}-current", f"{s.task}-fault") for s in specs)
    pid = [s for s in specs if s.kind == "evaluate"]
    assert [(s.controller, s.task) for s in pid] == [("pid", "task1"), ("pid", "task2")]
    # each (task, algorithm)'s seeds train as one batch, unless asked not to
    assert [len(u) for u in seed_batches(specs)] == [3] * 6 + [1, 1]
    singles = campaign_specs(CampaignSettings(seeds=3, batch_seeds=False))
    assert all(len(u) == 1 for u in seed_batches(singles))
    assert [s.fingerprint() for s in singles] == [s.fingerprint() for s in specs]  # same runs
    quick = campaign_specs(CampaignSettings(seeds=1, tasks=("task2",), quick=True, episodes=5))
    qc = quick[0].config()
    assert qc.env.task == "task2" and qc.train.episodes == 5
    assert qc.env.max_steps == QUICK_OVERRIDES["env.max_steps"] and qc.algo.actor_hidden == (32, 32)


def test_campaign_settings_errors_name_the_option() -> None:
    with pytest.raises(ValueError, match=r"--tasks \['task3'\]: allowed are \['task1', 'task2'\]"):
        CampaignSettings(tasks=("task3",))
    with pytest.raises(ValueError, match="--seeds must be >= 1"):
        CampaignSettings(seeds=0)
    with pytest.raises(ValueError, match=r"unknown config key 'algo\.tua'"):
        campaign_specs(CampaignSettings(overrides=(("algo.tua", 1.0),)))


def _claims(out: Path) -> list[dict]:
    return json.loads((out / "claims.json").read_text())


def test_quick_campaign_end_to_end_resumes_and_re_renders(tmp_path: Path, capsys) -> None:
    out = tmp_path / "rq"
    assert main(["reproduce", "--quick", "--seeds", "2", "--workers", "2", "--out", str(out)]) == 0
    report = (out / "REPORT.md").read_text()
    assert "Quick run" in report and "uuvrl reproduce --quick --seeds 2" in report
    assert "torch" in report and "CPUs" in report  # version and machine
    for claim in ("settles depth faster", "no depth overshoot", "depth error under current",
                  "attitude (mean of roll, pitch) error under current", "thruster 4 at 50 %",
                  "tracking error under current vs PID (task 2)", "thruster 4 dead",
                  "converges about 2x faster", "50 % more thrust"):
        assert claim in report, claim
    claims = _claims(out)
    assert len(claims) == 11 and {c["verdict"] for c in claims} <= {"reproduced", "partly", "not"}
    for name in ("training_task1.png", "training_task2.png", "response_task1-normal.png",
                 "response_task1-current.png", "response_task1-fault.png", "response_task2-normal.png",
                 "response_task2-current.png", "response_task2-fault.png"):
        assert (out / name).stat().st_size > 10_000, name
        assert f"({name})" in report
    for heading in ("Table 3 analogue", "Table 4 analogue", "reduction vs PID", "Thruster usage",
                    "Settling time", "Convergence speed", "IL-TD3 : TD3 : DDPG"):
        assert heading in report, heading
    with (out / "results.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == (12 + 2) * 3 and {r["status"] for r in rows} == {"ok"}
    assert {r["algo.name"] for r in rows if r["kind"] == "train"} == {"il-td3", "td3", "ddpg"}
    tables = json.loads((out / "tables.json").read_text())
    il_err = next(e for e in tables["task1"]["errors"] if e["algorithm"] == "il-td3"
                  and e["scenario"] == "task1-current" and e["channel"] == "z")
    assert len(il_err["values"]) == 2  # per-seed raw values behind every interval
    capsys.readouterr()

    # seeds were trained as batches; each seed is still a run of its own
    run = out / "runs" / "task1_algorithm-td3_seed-1"
    before = json.loads((run / "result.json").read_text())
    assert before["seed_batch"]["runs"] == ["task1_algorithm-td3_seed-0", "task1_algorithm-td3_seed-1"]
    # a crash: one run lost its result and its exported policy; the rest is complete
    for f in ("result.json", "actor.onnx", "actor.safetensors", "policy.json"):
        (run / f).unlink()
    assert main(["reproduce", "--quick", "--seeds", "2", "--workers", "2", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["ok"], summary["skipped"], summary["failed"]) == (14, 13, 0)
    after = json.loads((run / "result.json").read_text())
    assert after["resumed_from_episode"] is None and "seed_batch" not in after  # alone, from scratch
    for sc, metrics in before["scenarios"].items():  # the same learner, up to batched rounding
        assert after["scenarios"][sc]["return"] == pytest.approx(metrics["return"], rel=1e-5)

    # uuvrl report re-renders from the files alone (a copy without the policies' checkpoints)
    copy = tmp_path / "copy"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("*.safetensors", "*.onnx", "*.png"))
    (copy / "REPORT.md").unlink()
    assert main(["report", str(copy)]) == 0
    assert _claims(copy) == _claims(out)
    assert (copy / "training_task1.png").exists() and (copy / "REPORT.md").exists()
    assert main(["report", str(tmp_path)]) == 2
    assert "not a sweep or reproduce folder" in capsys.readouterr().err

    # --export: what results/paper commits (no checkpoints, gzipped series), and it re-renders alike
    exp = tmp_path / "export"
    assert main(["report", str(out), "--export", str(exp)]) == 0
    assert _claims(exp) == _claims(out)
    assert json.loads((exp / "tables.json").read_text()) == json.loads((out / "tables.json").read_text())
    assert not list(exp.rglob("checkpoint*")) and not list(exp.rglob("timeseries.csv"))
    assert len(list(exp.rglob("timeseries.csv.gz"))) == 14 * 3
    assert sorted(p.parent.name for p in exp.rglob("actor.onnx")) == [
        f"task{t}_algorithm-il-td3_seed-{k}" for t in (1, 2) for k in (0, 1)]
    assert main(["report", str(out), "--export", str(out)]) == 2


def test_convergence_claim_names_the_episode_the_others_reach_il_td3s_start() -> None:
    import numpy as np

    from uuvrl.experiments.report import CampaignData, _why_started_high

    class Curves(CampaignData):
        def progress(self, res):  # type: ignore[no-untyped-def]
            return {"mean_step_reward": res["curve"]}

    ramp = np.concatenate([np.full(10, -15.0), np.linspace(-15, -1, 40), np.full(50, -1.0)])
    il = np.concatenate([np.full(50, -3.0), np.full(50, -2.0)])  # the PID's level, then better
    data = Curves(Path("."), {"task1": {"il-td3": [{"curve": il}], "td3": [{"curve": ramp}]}}, {}, [])
    why = _why_started_high(data, "task1", 5)
    # smoothed over 5 episodes the ramp first reaches -3 at episode 10 + 35 + 2 = 47
    assert "-3 per step" in why and "TD3 first reaches it at episode 47 (1/1 seeds)" in why
    flat = Curves(Path("."), {"task1": {"il-td3": [{"curve": il}], "td3": [{"curve": il}]}}, {}, [])
    assert _why_started_high(flat, "task1", 5) == ""  # both start alike: nothing to explain


def test_campaigns_find_each_learner_s_preset_in_the_registry() -> None:
    from uuvrl.experiments.campaign import configs_dir, preset_for

    assert preset_for("td3", "task2") == configs_dir() / "paper" / "task2-td3.yaml"
    assert preset_for("residual-td3", "task1") == configs_dir() / "residual" / "task1-residual-td3.yaml"
    assert all(preset_for(a, t).is_file() for a in ("il-td3", "td3", "ddpg", "residual-td3")
               for t in ("task1", "task2"))
    specs = campaign_specs(CampaignSettings(seeds=1, tasks=("task1",), algorithms=("residual-td3",)))
    assert [s.config().algo.name for s in specs if s.kind == "train"] == ["residual-td3"]
