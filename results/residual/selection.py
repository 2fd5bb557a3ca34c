"""Which validation rule picks the checkpoint that wins from the paper's start? (issue 17)

For runs trained with ``train.keep_validated_actors`` (every validated actor kept in
``RUN/validated/``), each kept actor is scored again under several selection rules, on the very
same training, and also flown from the paper's start on the three task-1 scenarios:

- ``run``: the run's own validation score (``validation.csv``, what it exported by);
- ``uniform8``: 8 validation episodes without far starts (the rule before
  ``train.validation_far_start_probability``);
- ``far16``: 16 validation episodes, 30 % of them far starts (the run's rule with twice the
  episodes: is the rest selection noise?);
- ``faronly16`` (only when named in the environment's ``RULES``, e.g. ``RULES=faronly16``;
  the default is ``uniform8 far16``): 16 validation episodes, every one a far start (the paper's
  kind of start, weighed fully);
- ``last``: the last validated actor;
- ``run@N`` (for each N in the environment's ``HORIZONS``, e.g. ``HORIZONS=150``): the run's
  own rule over the actors of episodes <= N only, i.e. what a run of N episodes would have
  exported (runs on one CPU are the same up to that episode), and ``last@N`` its actor of
  episode N.

Each rule picks the actor with its lowest score (the last: the final one); the table gives the
picked episode and its depth error change against the PID on task1-normal / -current / -fault
(10-60 s, ``uuvrl evaluate``'s window), the worst roll/pitch error, and whether the pick meets
issue 17's task-1 bars. The ``oracle`` row (the actor with the best mean depth change on the
three scenarios) is the bound a rule could reach; it uses the test scenarios, so it is not a
rule. ``OUT.png`` beside ``OUT.json`` plots, per seed, each rule's score and the mean depth
error ratio to the PID over the three paper scenarios against the episode.
Usage: selection.py OUT.json RUN/seed-0 [RUN/seed-1 ...]; then
``selection.py --export RULE OUT.json DEST`` writes each seed's pick under RULE as a run folder
``DEST/seed-N/`` (``actor.onnx`` and ``policy.json`` with the picked
``selected_episode``), which ``uuvrl evaluate --controller`` loads.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

from compare import meets_task1_bars  # results/residual/compare.py, beside this script

from uuvrl.experiments.evaluation import evaluate, load_controller
from uuvrl.experiments.scenarios import load_scenario
from uuvrl.learning.export import load_actor
from uuvrl.learning.run_folder import read_run_config
from uuvrl.learning.validation import VALIDATED_DIR, Validator, read_validation, validated_actor_path

SCENARIOS = ("task1-normal", "task1-current", "task1-fault")
RULES = {"uniform8": {"validation_episodes": 8, "validation_far_start_probability": 0.0},
         "far16": {"validation_episodes": 16, "validation_far_start_probability": 0.3},
         "faronly16": {"validation_episodes": 16, "validation_far_start_probability": 1.0}}
DEFAULT_RULES = ("uniform8", "far16")


def fly(loaded: Any) -> dict[str, Any]:
    """A loaded controller flown on the three scenarios: depth MAE, worst attitude MAE."""
    out = {}
    for name in SCENARIOS:
        ch = evaluate(loaded, load_scenario(name))[1]["mean"]["channels"]
        out[name] = {"z": ch["z"]["mae_window"],
                     "att": max(ch["phi"]["mae_window"], ch["theta"]["mae_window"])}
    return out


def _paper(run: Path, actor_file: Path) -> dict[str, Any]:
    """The kept actor flown (with its PID) on the three scenarios (:func:`fly`)."""
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copy(run / "policy.json", Path(tmp) / "policy.json")
        shutil.copy(actor_file, Path(tmp) / "actor.safetensors")
        return fly(load_controller(tmp))


def _pid() -> dict[str, float]:
    loaded = load_controller("pid")
    return {name: evaluate(loaded, load_scenario(name))[1]["mean"]["channels"]["z"]["mae_window"]
            for name in SCENARIOS}


def _rescore(run: Path, episodes: list[int], rule: dict[str, Any]) -> dict[int, float]:
    cfg = read_run_config(run)
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, keep_validated_actors=False, **rule))
    with tempfile.TemporaryDirectory() as tmp:
        v = Validator(cfg, Path(tmp))
        v.start()
        for e in episodes:
            v(load_actor(validated_actor_path(run, e)), e, 0, "rescore")
        return {int(r["episode"]): float(r["score"]) for r in read_validation(Path(tmp) / "validation.csv")}


def actor_sets(run: Path, ks: list[int]) -> dict[str, list[int]]:
    """The kept actors' episodes a post hoc combination draws on (averaging.py, ensemble.py):
    the run's own pick (best validation score) and, for each K, the K best-scored (``topK``)
    and the last K (``lastK``) trained actors (episode 0, the untrained actor, left out)."""
    own = {int(r["episode"]): float(r["score"]) for r in read_validation(run / "validation.csv")
           if int(r["episode"]) > 0}
    ranked = sorted(own, key=lambda e: (own[e], e))
    sets = {"run's pick": ranked[:1]}
    for k in ks:
        sets[f"top{k}"] = ranked[:k]
        sets[f"last{k}"] = sorted(own)[-k:]
    return sets


def _verdict(paper: dict[str, Any], pid: dict[str, float]) -> dict[str, Any]:
    ch = {name: paper[name]["z"] / pid[name] - 1 for name in SCENARIOS}
    att = max(paper[name]["att"] for name in SCENARIOS)
    return {"changes": ch, "attitude_rad": att,
            "beats_pid_on_all_3": all(c <= 0 for c in ch.values()),
            "meets_bars": meets_task1_bars(ch["task1-normal"], ch["task1-current"], ch["task1-fault"], att)}


def study(run: Path, pid: dict[str, float]) -> dict[str, Any]:
    """One seed's kept actors: their scores under each rule, their paper-start verdicts, the picks.
    ``NO_RESCORE=1`` (environment): only the run's own scores (no ``uniform8`` / ``far16``
    rescoring, which flies 24 validation episodes per kept actor: the slow part).
    ``MIN_EPISODE=N``: rescore (and let the rescored rules pick among) only the actors of
    episodes >= N, to save time where every run's own pick lies later."""
    if not (run / VALIDATED_DIR).is_dir():
        raise SystemExit(f"{run}: no {VALIDATED_DIR}/ (train with train.keep_validated_actors=true)")
    own = {int(r["episode"]): float(r["score"]) for r in read_validation(run / "validation.csv")}
    episodes = sorted(own)
    names = os.environ.get("RULES", " ".join(DEFAULT_RULES)).split()
    unknown = sorted(set(names) - set(RULES))
    if unknown:
        raise SystemExit(f"RULES: unknown {unknown}; allowed: {sorted(RULES)}")
    rules = {} if os.environ.get("NO_RESCORE") == "1" else {n: RULES[n] for n in names}
    late = [e for e in episodes if e >= int(os.environ.get("MIN_EPISODE", "0"))]
    scores = {"run": own, **{name: _rescore(run, late, rule) for name, rule in rules.items()}}
    picks = {name: min(s, key=lambda e, s=s: (s[e], e)) for name, s in scores.items()}  # type: ignore[misc]
    picks["last"] = episodes[-1]
    for n in (int(h) for h in os.environ.get("HORIZONS", "").split()):
        early = [e for e in episodes if e <= n]
        picks[f"run@{n}"] = min(early, key=lambda e: (own[e], e))
        picks[f"last@{n}"] = early[-1]
    verdicts = {e: _verdict(_paper(run, validated_actor_path(run, e)), pid) for e in episodes}
    picks["oracle"] = min(episodes, key=lambda e: sum(verdicts[e]["changes"].values()))
    return {"run": str(run), "scores": scores, "verdicts": verdicts,
            "picks": {k: {"episode": e, **verdicts[e]} for k, e in picks.items()}}


def main(out: Path, runs: list[Path]) -> None:
    """``JOBS`` (environment, default 1) seeds at a time, one process each."""
    from concurrent.futures import ProcessPoolExecutor

    pid = _pid()
    studies: list[dict[str, Any]] = []
    result: dict[str, Any] = {"pid_depth_mae_m": pid, "runs": studies}
    with ProcessPoolExecutor(max_workers=int(os.environ.get("JOBS", "1"))) as pool:
        for r in pool.map(study, runs, [pid] * len(runs)):
            studies.append(r)
            out.write_text(json.dumps(result, indent=1) + "\n")  # each seed kept as it comes
    for r in studies:
        for k, p in r["picks"].items():
            print(f"{r['run']} {k:9s} episode {p['episode']:4d}: "
                  + " / ".join(f"{c:+.0%}" for c in p["changes"].values())
                  + f", attitude {p['attitude_rad']:.4f}, all 3 {p['beats_pid_on_all_3']}, "
                  f"bars {p['meets_bars']}")
    out.write_text(json.dumps(result, indent=1) + "\n")
    plot(result, out.with_suffix(".png"))


def plot(result: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = result["runs"]
    fig, axes = plt.subplots(1, len(runs), figsize=(3.2 * len(runs), 3.2), sharey=True, squeeze=False)
    for ax, r in zip(axes[0], runs):
        for name, style in (("run", "-"), ("uniform8", "--"), ("far16", ":"), ("faronly16", "-.")):
            if name in r["scores"]:
                eps = sorted(r["scores"][name])
                ax.plot(eps, [r["scores"][name][e] for e in eps], style, label=f"validation: {name}")
        episodes = sorted(r["verdicts"])
        paper = [1 + sum(r["verdicts"][e]["changes"].values()) / 3 for e in episodes]
        ax.plot(episodes, paper, "k.-", label="paper start: depth error / PID's")
        ax.axhline(1.0, color="grey", lw=0.8)
        ax.axhline(0.5, color="grey", lw=0.5, ls="--")
        ax.set_title(Path(r["run"]).name)
        ax.set_xlabel("episode")
        ax.set_ylim(0, 2.5)
    axes[0][0].set_ylabel("score (PID = 1)")
    axes[0][0].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def export(rule: str, study_file: Path, dest: Path) -> None:
    from uuvrl.learning.export import export_onnx, onnx_checksums, write_policy_json

    for r in json.loads(study_file.read_text())["runs"]:
        run = Path(r["run"])
        episode = int(r["picks"][rule]["episode"])
        out = dest / run.name
        out.mkdir(parents=True, exist_ok=True)
        actor = load_actor(validated_actor_path(run, episode))
        policy = json.loads((run / "policy.json").read_text())
        sha = export_onnx(actor, policy["action"]["thrust_limit_n"], out / "actor.onnx")
        write_policy_json({**policy, **onnx_checksums(out / "actor.onnx", sha), "selected_episode": episode,
                           "selected_by": rule}, out / "policy.json")
        print(f"{out}: episode {episode} ({rule})")


if __name__ == "__main__":
    if sys.argv[1] == "--export":
        export(sys.argv[2], Path(sys.argv[3]), Path(sys.argv[4]))
    else:
        main(Path(sys.argv[1]), [Path(p) for p in sys.argv[2:]])
