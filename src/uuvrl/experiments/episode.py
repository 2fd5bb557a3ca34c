"""Re-exports the episode runner; :mod:`uuvrl.rollout` owns it (import from there)."""

from __future__ import annotations

from uuvrl.rollout import EpisodeRecord, check_dt, env_metadata, run_episode, run_episodes

__all__ = ["EpisodeRecord", "check_dt", "env_metadata", "run_episode", "run_episodes"]
