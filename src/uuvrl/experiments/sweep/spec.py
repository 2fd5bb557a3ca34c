"""Run specs: :class:`RunSpec` (one unit of work), its fingerprint, run ids and baseline runs.

A spec holds no state of its own: its training config is resolved from ``base`` and ``overrides``
on demand (:mod:`uuvrl.learning.config` is torch-free, so the sweep package imports without
torch: ``uuvrl report`` reads sweep folders on machines that never train).
"""

from __future__ import annotations

import dataclasses
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uuvrl.io import check_path_name
from uuvrl.learning.config import Config, config_from_dict, config_to_dict, load_config, set_config_value
from uuvrl.tasks.ids import TASK_SPECS

SCENARIO_TASK = {t.key: t.name for t in TASK_SPECS}
"""Training config ``env.task`` -> the scenario task it is evaluated on (from :mod:`uuvrl.tasks.ids`)."""
SWEEP_FIXED = {"train.progress_bar": False}
"""Overrides every sweep run gets (a progress bar per worker would garble the terminal)."""


class GridError(ValueError):
    """A grid file or run list is invalid; the message names the entry, the key and what is allowed."""


@dataclass(frozen=True)
class RunSpec:
    """One run: train a config (``kind="train"``) or take a fixed controller
    (``kind="evaluate"``, e.g. ``pid``), then evaluate it on ``scenarios``."""

    run_id: str
    """Folder name under ``OUT/runs``; unique in a sweep, stable when the grid grows; a plain
    name (no path separators, not ``.`` or ``..``: checked, so no run writes outside ``OUT``)."""
    kind: str = "train"
    base: str | None = None
    """Training config file (absolute path); None = the config defaults."""
    overrides: tuple[tuple[str, Any], ...] = ()
    """Dotted config keys and values applied to ``base`` in order."""
    scenarios: tuple[str, ...] = ()
    """Scenario names or files to evaluate on."""
    eval_episodes: int = 1
    eval_seed: int = 0
    controller: str = ""
    """``kind="evaluate"``: the controller spec (``pid``, an ``.onnx`` file, a run folder)."""
    task: str = ""
    """Training task (``task1``/``task2``)."""
    params: tuple[tuple[str, Any], ...] = ()
    """The varied values that define this run (grid axes, seed), for tables and plots."""
    label: str = ""
    """Controller label in tables and figures (default: the algorithm in capitals)."""
    batch: str = ""
    """Train runs with the same non-empty key that differ only in consecutive ``train.seed`` are
    trained together as one seed batch (``train.n_seeds``, docs/speed.md) on every backend; each
    seed still gets its own run folder and result. Not part of the fingerprint."""

    def __post_init__(self) -> None:
        try:
            check_path_name(self.run_id, "run id")
        except ValueError as err:
            raise GridError(str(err)) from None

    def config(self) -> Config:
        """The resolved training :class:`~uuvrl.learning.config.Config` (``kind="train"`` only)."""

        cfg = load_config(self.base) if self.base else Config()
        return config_from_dict(set_values(config_to_dict(cfg), dict(self.overrides)))

    def fingerprint(self) -> dict[str, Any]:
        """What a finished result must match to be reused: the resolved config (or controller),
        scenarios and evaluation settings."""

        fp: dict[str, Any] = {"kind": self.kind, "scenarios": list(self.scenarios),
                              "eval_episodes": self.eval_episodes, "eval_seed": self.eval_seed}
        if self.kind == "train":
            cfg = config_to_dict(self.config())
            for key in SWEEP_FIXED:
                section, _, name = key.partition(".")
                cfg[section].pop(name, None)
            fp["config"] = cfg
        else:
            fp["controller"] = self.controller
        return json.loads(json.dumps(fp))

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data (``specs.json``, ``spec.json``, what a worker process receives)."""
        return json.loads(json.dumps(dataclasses.asdict(self)))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunSpec:
        """The spec of :meth:`to_dict`'s data."""
        kw = dict(data)
        for key in ("overrides", "params"):
            kw[key] = tuple((str(k), v) for k, v in kw.get(key, ()))
        kw["scenarios"] = tuple(kw.get("scenarios", ()))
        return cls(**kw)


def as_spec(spec: RunSpec | Mapping[str, Any]) -> RunSpec:
    """``spec`` itself, or the spec of its :meth:`RunSpec.to_dict` data."""
    return spec if isinstance(spec, RunSpec) else RunSpec.from_dict(spec)


def set_values(data: dict[str, Any], values: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of a nested config dict with dotted ``section.key`` values set, or single entries
    of a mapping key as ``section.key.entry`` (``env.task_params.thrust_unit``; validated later
    by :func:`~uuvrl.learning.config.config_from_dict`)."""
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    for key, value in values.items():
        section, dot, name = key.partition(".")
        if not dot or not name:
            raise GridError(f"config field {key!r} must be a dotted section.key (e.g. algo.batch_size)")
        out.setdefault(section, {})
        if not isinstance(out[section], dict):
            raise GridError(f"config field {key!r}: section {section!r} is not a mapping")
        try:
            set_config_value(out, key, value, f"config field {key!r}")
        except ValueError as err:
            raise GridError(str(err)) from None
    return out


def slug(value: Any) -> str:
    """``value`` as a file-name-safe word (floats in ``%g``, lists joined by ``x``)."""
    if isinstance(value, float):
        text = f"{value:g}"
    elif isinstance(value, (list, tuple)):
        text = "x".join(slug(v) for v in value)
    else:
        text = str(value)
    text = re.sub(r"[^A-Za-z0-9.+-]+", "-", text).strip("-")
    return text or "none"


def run_id_for(params: Sequence[tuple[str, Any]], prefix: str = "") -> str:
    """A readable, stable folder name from the varied values (``actor_lr-0.001_seed-0``)."""
    parts = [prefix] if prefix else []
    for key, value in params:
        short = key.rsplit(".", 1)[-1]
        if key == "base":
            value = Path(str(value)).stem
        parts.append(f"{short}-{slug(value)}")
    return "_".join(parts) or "run"


def baseline_spec(controller: str, task: str, scenarios: Sequence[str], episodes: int = 1,
                  seed: int = 0) -> RunSpec:
    """A no-training run: evaluate a fixed controller (``pid``, ``lqr:fault_aware=true``, an
    ``.onnx`` file, a run folder) on a task's scenarios. Its run id is ``TASK_`` and the
    registered spec whole (so ``mpc:horizon=10.5`` keeps its ``.5``), or the file's stem."""
    from uuvrl.controllers.registry import is_controller_spec

    name = controller if is_controller_spec(controller) else Path(controller).stem
    return RunSpec(run_id=f"{task}_{slug(name)}", kind="evaluate", controller=controller,
                   scenarios=tuple(scenarios), eval_episodes=episodes, eval_seed=seed, task=task,
                   params=(("controller", controller), ("task", task)),
                   label="PID" if controller == "pid" else "")
