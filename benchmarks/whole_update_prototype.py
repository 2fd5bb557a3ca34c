"""Prototype (not in the library): the whole TD3 update as ONE compiled graph per update.

The library's fast path compiles the two gradient functions and calls torch's fused Adam
between them (two graph calls and two Adam calls per actor update). Here the critics' and the
actor's gradients, Adam (written out in torch ops, its bias corrections passed in as 0-d
tensors so that no per-element power is computed and nothing recompiles), and both soft
updates run in one graph with inductor's C++ wrapper. Prints the time of a pair of updates
(critic-only, then critic + actor) beside the library's current fast path, in the same process
on the benchmark's replay (``train_speed.Ours``). Not wired into TD3: no checks, no seed batch,
fixed paper settings; docs/speed.md lists it as the next lever.

    python benchmarks/whole_update_prototype.py
"""

from __future__ import annotations

import functools
import sys
import tempfile
from pathlib import Path
from typing import Any

import torch
import torch._inductor.inductor_prims

sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import median_call_s
from train_speed import Ours
from uuvrl.learning import fast

CRITIC: dict[str, Any] = dict(n_seeds=1, actor_linear=True, n_critics=2, gamma=0.99, policy_noise=0.2,
              noise_clip=0.5, lowp=True)


def adam_scalar(params: list[torch.Tensor], grads: list[torch.Tensor], m: list[torch.Tensor],
                v: list[torch.Tensor], step_size: torch.Tensor, bc2_sqrt: torch.Tensor) -> None:
    """torch's Adam formula in place, bias corrections given (lr / (1 - b1^t), sqrt(1 - b2^t))."""
    for p, g, mi, vi in zip(params, grads, m, v):
        mi.lerp_(g, 0.1)
        vi.mul_(0.999).addcmul_(g, g, value=0.001)
        p.sub_(step_size * mi / (vi.sqrt() / bc2_sqrt + 1e-8))


def whole(state: tuple[Any, ...], replay: list[torch.Tensor], rows: torch.Tensor,
          noise: torch.Tensor, scalars: list[torch.Tensor], *, do_actor: bool) -> torch.Tensor:
    actor, actor_target, qf, qf_target, actor_adam, qf_adam = state
    with torch.no_grad():
        g, stats, obs = fast.critic_grads(actor_target, qf, qf_target, replay, rows, noise,
                                          qf_adam[2], **CRITIC)
        adam_scalar(qf, g, qf_adam[0], qf_adam[1], scalars[0], scalars[1])
        if do_actor:
            ga, _ = fast.actor_grads(actor, qf, obs, actor_adam[2], qf_target, actor_linear=True,
                                     n_critics=2, lowp=True, tau=0.005)
            adam_scalar(actor, ga, actor_adam[0], actor_adam[1], scalars[2], scalars[3])
            for t, o in zip(actor_target, actor):
                t.lerp_(o, 0.005)
        return stats


def median_ms(f: Any, n: int = 300) -> float:
    return median_call_s(f, n) * 1e3


def main() -> None:
    ours = Ours(["algo.compile=true"], 1000, Path(tempfile.mkdtemp()))
    ours.run(50)
    td3, replay = ours.trainer.agent.td3, ours.trainer.replay  # type: ignore[union-attr]
    state = td3._fast_state()
    buffers = [replay.obs, replay.actions, replay.rewards, replay.next_obs, replay.terminated]
    graphs = {d: torch.compile(functools.partial(whole, do_actor=d), fullgraph=True, dynamic=False,
                               options={"cpp_wrapper": True}) for d in (False, True)}
    counts = [0, 0]

    def update(do_actor: bool) -> None:
        counts[0] += 1
        counts[1] += do_actor
        tq, ta = counts[0], max(counts[1], 1)
        scalars = [torch.tensor(1e-3 / (1 - 0.9**tq)), torch.tensor((1 - 0.999**tq) ** 0.5),
                   torch.tensor(1e-3 / (1 - 0.9**ta)), torch.tensor((1 - 0.999**ta) ** 0.5)]
        graphs[do_actor](state, buffers, replay.sample_indices(100), torch.randn(1, 100, 4),
                         scalars)

    def pair_whole() -> None:
        update(False)
        update(True)

    def pair_library() -> None:
        td3.train(replay, 1)
        td3.train(replay, 1)

    for _ in range(2):
        one, now = median_ms(pair_whole), median_ms(pair_library)
        print(f"a pair of updates: whole-update graph {one:.3f} ms, the library's fast path "
              f"{now:.3f} ms ({now / one:.2f}x)")


if __name__ == "__main__":
    main()
