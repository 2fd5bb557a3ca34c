"""The paper's campaign on the sweep machinery: IL-TD3, TD3 and DDPG x tasks x seeds, plus the PID.

:func:`campaign_specs` builds the runs: for each task, the ``configs/paper/TASK-ALGO.yaml``
preset of each algorithm over ``seeds`` seeds (``train.seed`` 0..N-1), each evaluated on the
task's three paper scenarios (normal, current, fault), and one PID run per task on the same
scenarios. With ``batch_seeds`` (the default) each (task, algorithm)'s seeds train together as
one seed batch in one process. :func:`run_campaign` runs them with
:func:`uuvrl.experiments.sweep.run_sweep` (so finished runs are skipped and interrupted ones
resume: single runs from their checkpoints, seed batches from the start) and renders the report
(:mod:`uuvrl.experiments.report`). ``quick`` shrinks everything (40-step episodes, 12 episodes,
32-unit networks) so that the whole pipeline runs in a minute or two: its numbers test the
machinery, not the paper.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uuvrl.experiments.sweep import RunSpec, baseline_spec, run_id_for, run_sweep
from uuvrl.io import write_json
from uuvrl.tasks.ids import TASK_SPECS, task_spec

ALGORITHMS = ("il-td3", "td3", "ddpg")
LONGEST_FIRST = ("td3", "ddpg", "il-td3")
"""Training order: IL-TD3's imitation phase is cheap, so two workers end together this way."""
ALGO_LABELS = {"il-td3": "IL-TD3", "td3": "TD3", "ddpg": "DDPG"}
TASK_SCENARIOS: dict[str, tuple[str, ...]] = {t.key: t.paper_scenarios for t in TASK_SPECS}
CAMPAIGN_FILE = "campaign.json"
QUICK_OVERRIDES: dict[str, Any] = {
    "env.max_steps": 40, "train.episodes": 12, "algo.actor_hidden": [32, 32],
    "algo.critic_hidden": [32, 32], "algo.batch_size": 32, "algo.bc_batch_size": 32,
    "algo.buffer_size": 2000, "algo.m_min": 160, "algo.warmup_steps": 160,
    "algo.updates_per_step": 1, "train.checkpoint_every": 4, "train.tensorboard": False,
}
"""``--quick``: 4 imitation / warm-up episodes of 40 steps, then 8 learning episodes."""


def paper_config_dir() -> Path:
    """``configs/paper`` of this checkout (the presets of ``uuvrl train``)."""
    import uuvrl

    root = Path(uuvrl.__file__).resolve().parents[2] / "configs" / "paper"
    if not root.is_dir():
        raise FileNotFoundError(f"paper presets not found at {root}; run from a uuvrl checkout")
    return root


@dataclass(frozen=True)
class CampaignSettings:
    """What ``uuvrl reproduce`` runs."""

    seeds: int = 5
    """Training seeds per (task, algorithm): ``train.seed`` 0..seeds-1."""
    tasks: tuple[str, ...] = ("task1", "task2")
    algorithms: tuple[str, ...] = ALGORITHMS
    quick: bool = False
    """Minutes-long version (:data:`QUICK_OVERRIDES`)."""
    episodes: int | None = None
    """Override ``train.episodes`` (None: the presets' 400 / 200, or 12 with ``quick``)."""
    eval_episodes: int = 1
    """Evaluation episodes per scenario (the paper's scenarios are deterministic: 1)."""
    overrides: tuple[tuple[str, Any], ...] = ()
    """Further dotted config overrides for every training run."""
    batch_seeds: bool = True
    """Train each (task, algorithm)'s seeds together as one seed batch (``train.n_seeds``) in one
    process (local backend): about twice the seed-steps per second of one run per seed, but a
    batch keeps no checkpoints (an interrupted batch starts again). Each seed keeps its own run
    folder and result either way."""

    def __post_init__(self) -> None:
        if self.seeds < 1:
            raise ValueError(f"--seeds must be >= 1, got {self.seeds}")
        bad = [t for t in self.tasks if t not in TASK_SCENARIOS]
        if bad or not self.tasks:
            raise ValueError(f"--tasks {bad or list(self.tasks)}: allowed are {list(TASK_SCENARIOS)}")
        bad = [a for a in self.algorithms if a not in ALGORITHMS]
        if bad or not self.algorithms:
            raise ValueError(f"algorithms {bad}: allowed are {list(ALGORITHMS)}")
        if self.episodes is not None and self.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {self.episodes}")

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["tasks"], d["algorithms"] = list(self.tasks), list(self.algorithms)
        d["overrides"] = [list(kv) for kv in self.overrides]
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> CampaignSettings:
        kw = dict(data)
        kw["tasks"] = tuple(kw.get("tasks", ()))
        kw["algorithms"] = tuple(kw.get("algorithms", ALGORITHMS))
        kw["overrides"] = tuple((str(k), v) for k, v in kw.get("overrides", ()))
        return cls(**kw)


def campaign_specs(settings: CampaignSettings) -> list[RunSpec]:
    """Every run of the campaign (see the module docstring), training runs first."""
    root = paper_config_dir()
    fixed: dict[str, Any] = {"train.progress_bar": False}
    if settings.quick:
        fixed.update(QUICK_OVERRIDES)
    fixed.update(dict(settings.overrides))
    if settings.episodes is not None:
        fixed["train.episodes"] = settings.episodes
    specs: list[RunSpec] = []
    for task in settings.tasks:
        for algo in sorted(settings.algorithms, key=LONGEST_FIRST.index):
            base = root / f"{task}-{algo}.yaml"
            for seed in range(settings.seeds):
                params = (("task", task), ("algorithm", algo), ("seed", seed))
                spec = RunSpec(
                    run_id=run_id_for(params[1:], prefix=task), kind="train", base=str(base),
                    overrides=(*fixed.items(), ("train.seed", seed)),
                    scenarios=TASK_SCENARIOS[task], eval_episodes=settings.eval_episodes,
                    task=task, params=params, label=ALGO_LABELS[algo],
                    batch=f"{task}-{algo}" if settings.batch_seeds else "")
                spec.config()  # validate now: a bad --set fails before anything runs
                specs.append(spec)
    for task in settings.tasks:
        specs.append(baseline_spec("pid", task, TASK_SCENARIOS[task], settings.eval_episodes))
    return specs


def run_campaign(settings: CampaignSettings, out_dir: str | Path, workers: int | None = None,
                 backend: str = "local", address: str | None = None,
                 command: str | None = None, stream: Any = None) -> dict[str, Any]:
    """Run (or resume) the campaign into ``out_dir`` and render ``REPORT.md``; returns the summary."""
    from uuvrl.experiments.report import render_campaign_report

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    specs = campaign_specs(settings)
    cmd = command or " ".join(["uuvrl", *sys.argv[1:]])
    write_json(out / CAMPAIGN_FILE, {"settings": settings.to_dict(), "command": cmd})
    _, summary = run_sweep(specs, out, backend, workers, address,
                           meta={"command": cmd, "campaign": settings.to_dict()}, stream=stream)
    render_campaign_report(out)
    return summary


def settings_of(out_dir: str | Path) -> tuple[CampaignSettings, str]:
    """The settings and command stored in a campaign folder."""
    from uuvrl.experiments.sweep import read_json

    path = Path(out_dir) / CAMPAIGN_FILE
    if not path.exists():
        raise FileNotFoundError(f"{out_dir} holds no {CAMPAIGN_FILE}: not a uuvrl reproduce folder")
    data = read_json(path)
    return CampaignSettings.from_dict(data["settings"]), str(data.get("command", ""))


def tasks_arg(values: Sequence[str]) -> tuple[str, ...]:
    """``--tasks task1 task2`` or ``--tasks 1 2`` -> ("task1", "task2")."""
    return tuple(task_spec(v).key for v in values)
