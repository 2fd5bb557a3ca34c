"""Experiments: evaluation scenarios, metrics, plots, evaluation, sweeps, campaigns and reports.

``metrics`` turns an episode record (:mod:`uuvrl.rollout`) into a JSON-ready dict; ``plotting``
(matplotlib) draws records; ``scenarios`` names the paper's evaluation settings; ``evaluation``
loads a controller (:func:`~uuvrl.experiments.evaluation.load_controller`) and runs it on a
scenario. Importing the package imports none of them: ``EpisodeRecord``, ``run_episode``,
``run_episodes`` and ``episode_metrics`` are looked up on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {"EpisodeRecord": "uuvrl.rollout", "run_episode": "uuvrl.rollout",
         "run_episodes": "uuvrl.rollout", "episode_metrics": "uuvrl.experiments.metrics"}

__all__ = ["EpisodeRecord", "episode_metrics", "run_episode", "run_episodes"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
