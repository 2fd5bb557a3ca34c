"""The paper's campaign on the sweep machinery: IL-TD3, TD3 and DDPG x tasks x seeds, plus the
classical baselines (the paper's PID, and by default the tuned PID, LQR and MPC).

:func:`campaign_specs` builds the runs: for each task, the preset of each learner
(``LearnerSpec.presets``: ``configs/paper/TASK-ALGO.yaml`` for the paper's three) over ``seeds``
seeds (``train.seed`` 0..N-1), each evaluated on the task's three paper scenarios (normal, current,
fault), and one evaluation run per (baseline, task) on the same scenarios (``settings.baselines``,
the paper's PID always among them: :mod:`uuvrl.experiments.campaign_file`). With ``batch_seeds``
(the default) each (task, algorithm)'s seeds train together as one seed batch in one process.
:func:`run_campaign` runs them with :func:`uuvrl.experiments.sweep.run_sweep` (so finished runs
are skipped and interrupted ones resume from their checkpoints, single runs and seed batches
alike) and renders the report (:mod:`uuvrl.experiments.report`). ``quick`` shrinks everything
(40-step episodes, 12 episodes, 32-unit networks) so that the whole pipeline runs in a minute or
two: its numbers test the machinery, not the paper.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from uuvrl.experiments.campaign_file import (
    ALGORITHMS,
    BASELINES,
    CAMPAIGN_FILE,
    TASK_SCENARIOS,
    CampaignSettings,
    algorithm_label,
    campaign_record,
    settings_of,
    training_order,
)
from uuvrl.experiments.sweep import RunSpec, baseline_spec, run_id_for, run_sweep
from uuvrl.io import write_json
from uuvrl.tasks.ids import task_spec

QUICK_OVERRIDES: dict[str, Any] = {
    "env.max_steps": 40, "train.episodes": 12, "algo.actor_hidden": [32, 32],
    "algo.critic_hidden": [32, 32], "algo.batch_size": 32, "algo.bc_batch_size": 32,
    "algo.buffer_size": 2000, "algo.m_min": 160, "algo.warmup_steps": 160,
    "algo.updates_per_step": 1, "train.checkpoint_every": 4, "train.tensorboard": False,
}
"""``--quick``: 4 imitation / warm-up episodes of 40 steps, then 8 learning episodes."""


def configs_dir() -> Path:
    """``configs/`` of this checkout, where every learner's presets live."""
    import uuvrl

    root = Path(uuvrl.__file__).resolve().parents[2] / "configs"
    if not (root / "paper").is_dir():
        raise FileNotFoundError(f"presets not found at {root}; run from a uuvrl checkout")
    return root


def preset_for(algo: str, task: str) -> Path:
    """The preset of learner ``algo`` for ``task``: the one of its ``LearnerSpec.presets`` named
    ``TASK-...yaml`` (``paper/task1-td3.yaml``, ``residual/task2-residual-td3.yaml``)."""
    from uuvrl.learning import registry

    presets = registry.get(algo).presets
    for rel in presets:
        if Path(rel).name.startswith(f"{task}-"):
            return configs_dir() / rel
    raise ValueError(f"learner {algo!r} has no preset for {task} (its presets: {list(presets)})")


def baseline_label(spec: str) -> str:
    """The display name of a ``--baselines`` spec, which is checked here: the registry's label
    (``lqr`` -> ``LQR``, ``mpc:fault_aware=true`` -> ``MPC (fault-aware)``), any other options
    spelled out (``MPC (horizon=10)``) so that two variants of one controller stay apart. A name
    the registry does not know, or an option its controller does not have, is refused with the
    choices."""
    from uuvrl.controllers import registry

    if not registry.is_controller_spec(spec):
        raise ValueError(f"--baselines {spec!r}: unknown controller {spec.partition(':')[0]!r}; "
                         f"choose from {registry.controller_names()} (NAME or NAME:KEY=VALUE,...)")
    try:
        entry, options = registry.parse_spec(spec)
    except ValueError as err:
        raise ValueError(f"--baselines {spec!r}: {err}") from None
    if set(options) <= {"fault_aware"}:
        return registry.spec_label(spec)
    return f"{entry.label} ({spec.partition(':')[2]})"


def campaign_specs(settings: CampaignSettings) -> list[RunSpec]:
    """Every run of the campaign (see the module docstring), training runs first. Every value is
    checked before a run is planned: the baselines by the controller registry, each training
    config as resolved (a bad ``--set`` key)."""
    labels = {ctrl: baseline_label(ctrl) for ctrl in settings.baselines}
    fixed: dict[str, Any] = {"train.progress_bar": False}
    if settings.quick:
        fixed.update(QUICK_OVERRIDES)
    fixed.update(dict(settings.overrides))
    if settings.episodes is not None:
        fixed["train.episodes"] = settings.episodes
    specs: list[RunSpec] = []
    for task in settings.tasks:
        for algo in training_order(settings.algorithms):
            base = preset_for(algo, task)
            for seed in range(settings.seeds):
                params = (("task", task), ("algorithm", algo), ("seed", seed))
                spec = RunSpec(
                    run_id=run_id_for(params[1:], prefix=task), kind="train", base=str(base),
                    overrides=(*fixed.items(), ("train.seed", seed)),
                    scenarios=TASK_SCENARIOS[task], eval_episodes=settings.eval_episodes,
                    task=task, params=params, label=algorithm_label(algo),
                    batch=f"{task}-{algo}" if settings.batch_seeds else "")
                spec.config()  # validate now: a bad --set fails before anything runs
                specs.append(spec)
    for task in settings.tasks:
        for ctrl in settings.baselines:
            spec = baseline_spec(ctrl, task, TASK_SCENARIOS[task], settings.eval_episodes)
            specs.append(dataclasses.replace(spec, label=labels[ctrl]))
    ids = [s.run_id for s in specs]
    same = sorted({r for r in ids if ids.count(r) > 1})
    if same:  # two option spellings of one controller that slug to one folder name
        raise ValueError(f"--baselines {list(settings.baselines)} give the run id(s) {same} twice; "
                         "keep one of each")
    return specs


def run_campaign(settings: CampaignSettings, out_dir: str | Path, workers: int | None = None,
                 backend: str = "local", address: str | None = None,
                 command: str | None = None, stream: Any = None) -> dict[str, Any]:
    """Run (or resume) the campaign into ``out_dir`` and render ``REPORT.md``; returns the summary."""
    from uuvrl.experiments.report import render_campaign_report  # planning a campaign needs no report

    specs = campaign_specs(settings)  # a bad value fails here, before the folder exists
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cmd = command or " ".join(["uuvrl", *sys.argv[1:]])
    write_json(out / CAMPAIGN_FILE, campaign_record(settings, cmd))
    _, summary = run_sweep(specs, out, backend, workers, address,
                           meta={"command": cmd, "campaign": settings.to_dict()}, stream=stream)
    render_campaign_report(out)
    return summary


def tasks_arg(values: Sequence[str]) -> tuple[str, ...]:
    """``--tasks task1 task2`` or ``--tasks 1 2`` -> ("task1", "task2")."""
    return tuple(task_spec(v).key for v in values)


__all__ = [
    "ALGORITHMS", "BASELINES", "CAMPAIGN_FILE", "QUICK_OVERRIDES", "TASK_SCENARIOS",
    "CampaignSettings", "baseline_label", "campaign_specs", "configs_dir", "preset_for",
    "run_campaign", "settings_of", "tasks_arg",
]
