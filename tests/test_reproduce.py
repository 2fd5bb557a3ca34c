"""uuvrl reproduce: the campaign's runs, a --quick campaign end to end (figures, tables, claims,
raw results), skip-completed on a rerun, an interrupted run resuming from its checkpoint, and
uuvrl report re-rendering the same numbers without training; the classical baselines beside the
PID (--baselines, campaign folders from before it, their columns in the tables)."""

from __future__ import annotations

import csv
import json
import math
import shutil
from pathlib import Path

import pytest

from uuvrl.cli import main
from uuvrl.experiments.campaign import BASELINES, QUICK_OVERRIDES, CampaignSettings, campaign_specs
from uuvrl.experiments.sweep import seed_batches


def test_campaign_runs_every_algorithm_task_and_seed_plus_the_baselines() -> None:
    specs = campaign_specs(CampaignSettings(seeds=3))
    train = [s for s in specs if s.kind == "train"]
    assert len(train) == 2 * 3 * 3 and len({s.run_id for s in specs}) == len(specs)
    cfgs = [s.config() for s in train]
    assert {(c.env.task, c.algo.name, c.train.seed) for c in cfgs} == {
        (t, a, k) for t in ("task1", "task2") for a in ("il-td3", "td3", "ddpg") for k in range(3)}
    assert {c.train.episodes for c in cfgs if c.env.task == "task1"} == {400}  # the presets
    assert all(s.scenarios == (f"{s.task}-normal", f"{s.task}-current", f"{s.task}-fault") for s in specs)
    # one evaluation run per (baseline, task): the paper's PID and, by default, pid-tuned, LQR, MPC
    assert BASELINES == ("pid", "pid-tuned", "lqr", "mpc")
    base = [s for s in specs if s.kind == "evaluate"]
    assert [(s.controller, s.task) for s in base] == [(b, t) for t in ("task1", "task2") for b in BASELINES]
    assert [s.label for s in base[:4]] == ["PID", "PID (tuned)", "LQR", "MPC"]
    # each (task, algorithm)'s seeds train as one batch, unless asked not to
    assert [len(u) for u in seed_batches(specs)] == [3] * 6 + [1] * 8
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


def test_a_campaign_sets_one_reward_setting_of_the_task_and_keeps_the_presets_others() -> None:
    """``--set env.task_params.thrust_unit=...`` reaches every run's task as it does in
    ``uuvrl train`` (the reading of item 3 of issue 17 is a campaign setting)."""
    specs = campaign_specs(CampaignSettings(seeds=1, tasks=("task1",), algorithms=("td3", "residual-td3"),
                                            overrides=(("env.task_params.thrust_unit", "N"),)))
    configs = {s.params[1][1]: s.config() for s in specs if s.kind == "train"}
    assert {k: c.env.task_params["thrust_unit"] for k, c in configs.items()} == {
        "td3": "N", "residual-td3": "N"}
    # the preset's other entry stays
    assert configs["residual-td3"].env.task_params["tracking_error"] == "absolute"
    with pytest.raises(ValueError, match=r"config field 'algo\.tau\.x': algo\.tau is not a mapping key"):
        campaign_specs(CampaignSettings(overrides=(("algo.tau.x", 1.0),)))
    with pytest.raises(ValueError, match="thrust_unit"):  # the task checks the value, naming the setting
        campaign_specs(CampaignSettings(tasks=("task1",),
                                        overrides=(("env.task_params.thrust_unit", "kgf"),)))


def test_baselines_are_checked_by_the_registry_and_always_include_the_paper_pid() -> None:
    assert CampaignSettings(baselines=("lqr",)).baselines == ("pid", "lqr")  # the claims need the PID
    assert CampaignSettings(baselines=("mpc", "pid")).baselines == ("mpc", "pid")  # as given
    specs = campaign_specs(CampaignSettings(seeds=1, tasks=("task2",),
                                            baselines=("mpc:fault_aware=true", "mpc:horizon=10.5")))
    assert [(s.run_id, s.label) for s in specs if s.kind == "evaluate"] == [
        ("task2_pid", "PID"), ("task2_mpc-fault-aware-true", "MPC (fault-aware)"),
        ("task2_mpc-horizon-10.5", "MPC (horizon=10.5)")]
    with pytest.raises(ValueError, match=r"--baselines 'lqg': unknown controller 'lqg'; choose from "
                                         r"\['pid', 'pid-tuned', 'lqr', 'mpc'\]"):
        campaign_specs(CampaignSettings(baselines=("lqg",)))
    with pytest.raises(ValueError, match=r"--baselines 'mpc:horizn=5': controller 'mpc' has no option "
                                         r"'horizn'; options are \['horizon'"):
        campaign_specs(CampaignSettings(baselines=("mpc:horizn=5",)))
    with pytest.raises(ValueError, match=r"--baselines lists \['lqr'\] more than once"):
        CampaignSettings(baselines=("lqr", "pid", "lqr"))


def test_bad_baseline_names_fail_before_anything_is_written(tmp_path: Path, capsys) -> None:
    out = tmp_path / "rq"
    assert main(["reproduce", "--quick", "--baselines", "lqr", "lqg", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "unknown controller 'lqg'" in err and "['pid', 'pid-tuned', 'lqr', 'mpc']" in err
    assert not out.exists()


def test_the_recorded_command_names_baselines_other_than_the_default(monkeypatch) -> None:
    import uuvrl.experiments.campaign as campaign

    ran: list[tuple[CampaignSettings, str]] = []

    def record(settings, out, workers, backend, address, command):  # type: ignore[no-untyped-def]
        ran.append((settings, command))
        return {"ok": 1, "failed": 0, "skipped": 0}

    monkeypatch.setattr(campaign, "run_campaign", record)
    assert main(["reproduce", "--quick", "--baselines", "mpc", "lqr:x_max=[1,2]", "--out", "o"]) == 0
    assert main(["reproduce", "--quick", "--baselines", "mpc", "lqr", "pid-tuned", "pid", "--out", "o"]) == 0
    (custom, cmd), (default, default_cmd) = ran
    assert custom.baselines == ("pid", "mpc", "lqr:x_max=[1,2]")
    assert " --baselines pid mpc 'lqr:x_max=[1,2]' --out o" in cmd  # the PID that ran, shell-quoted
    assert set(default.baselines) == set(BASELINES) and "--baselines" not in default_cmd


def test_campaign_folders_from_before_baselines_read_back_as_the_pid_only(tmp_path: Path) -> None:
    from uuvrl.experiments.campaign import settings_of

    old = CampaignSettings(seeds=2).to_dict()
    assert old.pop("baselines") == list(BASELINES)
    (tmp_path / "campaign.json").write_text(json.dumps({"settings": old, "command": "uuvrl reproduce"}))
    settings, command = settings_of(tmp_path)
    assert settings.baselines == ("pid",) and settings.seeds == 2 and command == "uuvrl reproduce"
    new = CampaignSettings(baselines=("lqr",))
    assert CampaignSettings.from_dict(new.to_dict()) == new


def _claims(out: Path) -> list[dict]:
    return json.loads((out / "claims.json").read_text())


def test_quick_campaign_end_to_end_resumes_and_re_renders(tmp_path: Path, capsys) -> None:
    out = tmp_path / "rq"
    argv = ["reproduce", "--quick", "--seeds", "2", "--workers", "2", "--baselines", "lqr",
            "--out", str(out)]
    assert main(argv) == 0
    report = (out / "REPORT.md").read_text()
    assert "Quick run" in report and "uuvrl reproduce --quick --seeds 2" in report
    assert "--baselines pid lqr" in report and "2 PID + 2 other baseline ok" in report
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
                 "response_task2-current.png", "response_task2-fault.png", "errors_task1.png",
                 "errors_task2.png"):
        assert (out / name).stat().st_size > 10_000, name
        assert f"({name})" in report
    for heading in ("Table 3 analogue", "Table 4 analogue", "change vs PID", "Thruster usage",
                    "Settling time", "Convergence speed", "IL-TD3 : TD3 : DDPG", "### Return",
                    "### Learning milestones"):
        assert heading in report, heading
    with (out / "results.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == (12 + 4) * 3 and {r["status"] for r in rows} == {"ok"}
    assert {r["algo.name"] for r in rows if r["kind"] == "train"} == {"il-td3", "td3", "ddpg"}
    tables = json.loads((out / "tables.json").read_text())
    il_err = next(e for e in tables["task1"]["errors"] if e["algorithm"] == "il-td3"
                  and e["scenario"] == "task1-current" and e["channel"] == "z")
    assert len(il_err["values"]) == 2  # per-seed raw values behind every interval
    assert il_err["mae"]["iqm"] == pytest.approx(sum(il_err["values"]) / 2)  # two seeds: the mean
    # the LQR beside the PID in the per-scenario tables, with its own numbers in tables.json
    for heading in ("| scenario | channel | PID | LQR, vs PID | IL-TD3 |",
                    "| scenario | PID [N] | LQR [N], vs PID | IL-TD3 [N] |",
                    "| PID settling / overshoot | LQR settling / overshoot | IL-TD3 settling"):
        assert heading in report, heading
    lqr = {b["scenario"]: b for b in tables["task1"]["baselines"]}
    assert set(lqr) == {"task1-normal", "task1-current", "task1-fault"}
    stored = {c: json.loads((out / "runs" / f"task1_{c}" / "result.json").read_text())["scenarios"]
              ["task1-current"]["channels"]["z"]["mae_window"] for c in ("lqr", "pid")}
    assert lqr["task1-current"]["mae"]["z"] == stored["lqr"] and f"| {stored['lqr']:.4g} m (" in report
    assert lqr["task1-current"]["mae_vs_pid"]["z"] == pytest.approx(stored["lqr"] / stored["pid"] - 1)
    assert "Diverged seeds (depth error > 0.5 m" in report
    for task in ("task1", "task2"):
        # every seed's first RL episodes against the PID on the same starts, cached per run
        miles = {m["algorithm"]: m for m in tables[task]["milestones"]}
        assert set(miles) == {"il-td3", "td3", "ddpg"}
        for algo, m in miles.items():
            for seed, ratio in enumerate(m["handover_ratio"]):
                h = json.loads((out / "runs" / f"{task}_algorithm-{algo}_seed-{seed}" / "handover.json")
                               .read_text())
                assert ratio == h["ratio"] == pytest.approx(h["learner_step_reward"] / h["pid_step_reward"])
            assert m["within_tolerance"] == sum(r <= 1.1 for r in m["handover_ratio"])
            assert m["episodes_to_beat_pid"] == ["no validation"] * 2  # the paper's presets do not validate
        for ret in tables[task]["returns"]:  # the return table counts the seeds above the PID's return
            assert ret["seeds_above_pid"] == sum(v > ret["pid"] for v in ret["values"])
            assert len(ret["values"]) == 2
        for u in tables[task]["usage"]:  # the peak beside the mean: never below it
            assert all(p >= v for p, v in zip(u["peak_values"], u["values"]))
    for task in ("task1", "task2"):
        div = {d["algorithm"]: d for d in tables[task]["diverged"]}
        assert set(div) == {"il-td3", "td3", "ddpg"}
        for algo, d in div.items():  # the count is the seeds above 0.5 m in the error table
            for e in tables[task]["errors"]:
                if e["algorithm"] == algo and e["channel"] == "z":
                    # NaN (no error in the window) counts as diverged, as the report says
                    assert len(d["diverged"][e["scenario"]]) == sum(not v <= 0.5 for v in e["values"])
    capsys.readouterr()

    # seeds were trained as batches; each seed is still a run of its own
    run = out / "runs" / "task1_algorithm-td3_seed-1"
    before = json.loads((run / "result.json").read_text())
    assert before["seed_batch"]["runs"] == ["task1_algorithm-td3_seed-0", "task1_algorithm-td3_seed-1"]
    batched_rows = (run / "progress.csv").read_text().splitlines()
    # a crash: one run lost its result and its exported policy; the rest is complete
    for f in ("result.json", "actor.onnx", "actor.safetensors", "policy.json"):
        (run / f).unlink()
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["ok"], summary["skipped"], summary["failed"]) == (16, 15, 0)
    after = json.loads((run / "result.json").read_text())
    assert after["resumed_from_episode"] is None and "seed_batch" not in after  # alone, from scratch
    # the same learner: its warm-up episodes (no updates yet) are the batched seed's to the digit;
    # after them stacked and single-seed matmuls round differently and RL amplifies it, by how
    # much depends on the CPU's kernels (up to 2.5e-3 of the return on AVX-512, below 1e-5 on
    # the machines before)
    alone_rows = (run / "progress.csv").read_text().splitlines()
    warmup = [k for k, row in enumerate(batched_rows) if ",warmup," in row]
    assert warmup and [batched_rows[k].split(",")[:5] for k in warmup] == \
        [alone_rows[k].split(",")[:5] for k in warmup]
    for sc, metrics in before["scenarios"].items():
        assert after["scenarios"][sc]["return"] == pytest.approx(metrics["return"], rel=2e-2)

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
    assert len(list(exp.rglob("timeseries.csv.gz"))) == 16 * 3
    assert sorted(p.parent.name for p in exp.rglob("actor.onnx")) == sorted(  # every trained actor
        f"task{t}_algorithm-{a}_seed-{k}" for t in (1, 2) for a in ("ddpg", "il-td3", "td3") for k in (0, 1))
    assert len(list(exp.rglob("handover.json"))) == 12 and len(list(exp.rglob("policy.json"))) == 12
    assert main(["report", str(out), "--export", str(out)]) == 2
    # an export exports again (its series are already gzipped), to the same tables
    again = tmp_path / "again"
    assert main(["report", str(exp), "--export", str(again)]) == 0
    assert json.loads((again / "tables.json").read_text()) == json.loads((exp / "tables.json").read_text())
    assert len(list(again.rglob("timeseries.csv.gz"))) == 16 * 3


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
    assert preset_for("residual-td3", "task1") == configs_dir() / "residual" / "task1-residual-td3-abs.yaml"
    assert all(preset_for(a, t).is_file() for a in ("il-td3", "td3", "ddpg", "residual-td3")
               for t in ("task1", "task2"))
    specs = campaign_specs(CampaignSettings(seeds=1, tasks=("task1",), algorithms=("residual-td3",)))
    assert [s.config().algo.name for s in specs if s.kind == "train"] == ["residual-td3"]


def _fake_campaign(errors: dict[str, list[float]], pid: float,  # type: ignore[no-untyped-def]
                   baselines: dict[str, tuple[float, float]] | None = None):
    """A campaign of one task and algorithm whose seeds have the given depth errors per scenario;
    ``baselines``: controller -> (depth error, usage) on every scenario, beside the PID's."""
    from uuvrl.experiments.report import CampaignData

    def metrics(err: float, usage: float = 100.0) -> dict:
        return {"channels": {"z": {"mae_window": err, "overshoot": 0.0}}, "thruster_usage_n": usage}

    n = len(next(iter(errors.values())))
    runs = [{"run_id": f"s{k}", "params": {"seed": k},
             "scenarios": {sc: metrics(v[k]) for sc, v in errors.items()}} for k in range(n)]
    pid_run = {"run_id": "pid", "scenarios": {sc: metrics(pid) for sc in errors}}
    others = {c: {"run_id": c, "label": c.upper(), "scenarios": {sc: metrics(*v) for sc in errors}}
              for c, v in (baselines or {}).items()}
    return CampaignData(Path("."), {"task2": {"td3": runs}}, {"task2": pid_run}, [],
                        {"task2": others} if others else {})


def test_tables_show_each_baseline_beside_the_pid_and_compare_with_the_pid_only() -> None:
    from uuvrl.experiments.campaign_tables import baseline_values, error_table, usage_table

    scen = ("task2-normal", "task2-current", "task2-fault")
    seeds = [0.3, 0.1, 0.2]
    plain = _fake_campaign({sc: seeds for sc in scen}, 0.2)
    with_lqr = _fake_campaign({sc: seeds for sc in scen}, 0.2, {"lqr": (0.05, 130.0)})
    lines, raw = error_table(with_lqr, "task2")
    assert lines[0] == "| scenario | channel | PID | LQR, vs PID | TD3 | change vs PID |"
    assert lines[2].startswith("| task2-normal | z | 0.2 m | 0.05 m (-75%) | 0.2 [")
    assert raw == error_table(plain, "task2")[1]  # the learners' numbers are as without the LQR
    u_lines, _ = usage_table(with_lqr, "task2")
    assert u_lines[0].startswith("| scenario | PID [N] | LQR [N], vs PID | TD3 [N] |")
    # metrics without a recorded peak (campaigns before thruster_peak_n) say so, not "nan"
    assert u_lines[2].startswith("| task2-normal | 100.0 (peak n/a) | 130.0 (+30%; peak n/a) | 100 [")
    assert u_lines[2].endswith("| n/a |")
    # without other baselines the tables are those of every campaign before them
    assert error_table(plain, "task2")[0][0] == "| scenario | channel | PID | TD3 | change vs PID |"
    assert usage_table(plain, "task2")[0][0] == "| scenario | PID [N] | TD3 [N] | vs PID | peak [N] |"
    assert baseline_values(plain, "task2") == []


def test_a_campaign_folder_files_each_evaluation_run_under_its_controller(tmp_path: Path) -> None:
    from uuvrl.experiments.campaign_tables import load_campaign

    for run_id, controller in (("task2_mpc", "mpc"), ("task2_pid", "pid"), ("task2_lqr", "lqr"),
                               ("task2_pid-tuned", "pid-tuned")):
        (tmp_path / "runs" / run_id).mkdir(parents=True)
        (tmp_path / "runs" / run_id / "result.json").write_text(json.dumps(
            {"run_id": run_id, "kind": "evaluate", "task": "task2", "status": "ok",
             "params": {"controller": controller, "task": "task2"}, "scenarios": {}}))
    data = load_campaign(tmp_path)
    assert data.pid["task2"]["run_id"] == "task2_pid"
    assert list(data.baselines["task2"]) == ["pid-tuned", "lqr", "mpc"]  # the report's order


def test_error_table_shows_the_iqm_its_interval_and_every_seed_in_bold_when_diverged() -> None:
    from uuvrl.experiments.campaign_tables import error_table

    seeds = [4.6, 0.14, 8.3, 0.20, 0.19]
    data = _fake_campaign({"task2-normal": seeds, "task2-current": seeds, "task2-fault": seeds}, 0.2)
    lines, raw = error_table(data, "task2")
    row = raw[0]
    # IQM of 5 seeds: the mean of the middle three, 0.19, 0.20 and 4.6
    assert row["mae"]["iqm"] == pytest.approx((0.19 + 0.20 + 4.6) / 3)
    assert row["mae"]["values"] == seeds and row["values"] == seeds
    assert 0.14 <= row["mae"]["low"] <= row["mae"]["iqm"] <= row["mae"]["high"] <= 8.3
    # change vs PID per seed: err / 0.2 - 1; its IQM is the IQM of the errors / 0.2 - 1
    assert row["change_vs_pid"]["iqm"] == pytest.approx(row["mae"]["iqm"] / 0.2 - 1)
    assert "1.66 [" in lines[2] and "seeds: **4.6**, 0.14, **8.3**, 0.2, 0.19" in lines[2]
    assert "±" not in "\n".join(lines)  # no t-interval outside the claims


def test_divergence_table_counts_the_seeds_above_half_a_metre_per_scenario() -> None:
    from uuvrl.experiments.campaign_tables import DIVERGED_M, diverged_seeds, divergence_table

    assert DIVERGED_M == 0.5
    data = _fake_campaign({"task2-normal": [0.1, 0.6, 0.2, 0.3, 9.0],
                           "task2-current": [0.1, 0.2, 0.5, 0.3, 0.4],  # 0.5 itself is not above
                           "task2-fault": [0.7, 0.2, 0.2, 0.3, math.nan]}, 0.2)
    assert diverged_seeds(data, "task2", "td3", "task2-normal") == [1, 4]
    assert diverged_seeds(data, "task2", "td3", "task2-current") == []
    assert diverged_seeds(data, "task2", "td3", "task2-fault") == [0, 4]  # no error: not vouched for
    lines, raw = divergence_table(data, "task2")
    assert lines[2].startswith("| TD3 | 2/5 (seeds 1, 4) | 0/5 | 2/5 (seeds 0, 4) | 3/5 (seeds 0, 1, 4) |")
    assert raw[0]["diverged_any"] == [0, 1, 4]
    clean = _fake_campaign({sc: [0.2, 0.4, 0.1, 0.3, 0.2] for sc in
                            ("task2-normal", "task2-current", "task2-fault")}, 0.2)
    lines, raw = divergence_table(clean, "task2")
    # 15 ratios, 1, 2, 0.5, 1.5, 1 three times: int(0.25 * 15) = 3 cut from each end (the 0.5s
    # and the 2s) leaves six 1s and three 1.5s, IQM (6 + 4.5) / 9
    assert raw[0]["diverged_any"] == [] and raw[0]["depth_vs_pid"]["iqm"] == pytest.approx(10.5 / 9)
