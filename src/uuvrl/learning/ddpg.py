"""DDPG (Lillicrap et al. 2016) as TD3 with three switches off: one critic
(``twin_critics=false``), no target smoothing (``target_smoothing=false``) and an actor update
after every critic update (``policy_delay=1``). The same :class:`~uuvrl.learning.td3.TD3Agent`
runs it; this module registers the name and checks the switches.
"""

from __future__ import annotations

from uuvrl.learning import registry
from uuvrl.learning.config import AlgoConfig
from uuvrl.learning.td3 import make_td3_agent, warmup_steps


def check_switches(algo: AlgoConfig) -> None:
    """DDPG is TD3 with ``twin_critics``, ``target_smoothing`` off and ``policy_delay`` 1."""
    on = [k for k, v in (("twin_critics", algo.twin_critics),
                         ("target_smoothing", algo.target_smoothing)) if v]
    if algo.policy_delay != 1:
        on.append("policy_delay")
    if on:
        raise ValueError(
            f"algo.name=ddpg is TD3 with twin_critics=false, target_smoothing=false, "
            f"policy_delay=1; got {', '.join(f'algo.{k}={getattr(algo, k)}' for k in on)}"
        )


DDPG_SPEC = registry.register(registry.LearnerSpec(
    name="ddpg", label="DDPG", make=make_td3_agent,
    summary="DDPG: TD3 with one critic, no target smoothing, policy_delay 1",
    validate=check_switches, steps_before_updates=warmup_steps, cost_rank=1,
    presets=("paper/task1-ddpg.yaml", "paper/task2-ddpg.yaml"),
))
