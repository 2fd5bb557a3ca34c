"""Time per TD3 update of the compiled fast path's variants, alternating in one process.

``train_speed.py`` measures whole training loops, whose rounds swing by 10-20 % with the host;
this times only the updates (``TD3.train``), so that variants that differ by a few percent can
be told apart: each round times every variant at one update per call (the benchmark's setting)
and at four (the paper presets' ``updates_per_step``), the median of many calls each, and the
rounds alternate; ``--seeds S`` times an S-seed batch instead (``seeds.SeedBatchAgent``, the
time per call of all seeds). The replay holds ``--rows`` random transitions (default: the
presets' full 120,000-row buffer, whose gathers miss the caches as in a preset run). Paper
networks, batch 100, bf16 products where the CPU has them, one thread, and glibc's malloc set as
the trainer sets it (``speed.keep_freed_memory``; ``--glibc-defaults`` leaves it alone: the
4-update graph then ran into page faults in some processes and not in others).

    python benchmarks/update_speed.py [--rounds 3] [--rows 120000] [--seeds 1] [--threads 1]
                                      [--acting | --switch KEY]
                                      [--json results/bench/update_speed.json]

``--acting`` times the one-graph update with the action that follows it instead (the next
action computed inside the graph, ``speed.act_in_update``, or by a separate forward pass);
``--switch KEY`` the one-graph update with the boolean ``algo.KEY`` off and on (with
``--seeds`` too), e.g. ``compile_cpp_wrapper``. ``--threads 2`` runs everything on two torch
threads (start Python with ``OMP_WAIT_POLICY=ACTIVE``, see docs/speed.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from timing import median_call_s
from train_speed import ACTOR, CRITIC, process_settings
from uuvrl.io import write_json
from uuvrl.learning.config import AlgoConfig, SpeedConfig
from uuvrl.learning.process import keep_freed_memory
from uuvrl.learning.replay import ReplayBuffer
from uuvrl.learning.td3 import TD3

VARIANTS: dict[str, tuple[dict[str, Any], bool]] = {
    "two gradient graphs, torch's fused Adam between": ({"compile_whole_update": False}, False),
    "each call's updates as one graph": ({"compile_whole_update": True}, False),
    "one graph per update (a call of n = n calls of 1)": ({"compile_whole_update": True}, True),
}
"""name -> (algo overrides, whether a call of n updates is made as n calls of one: the same
draws and maths, one graph per update)."""
ACTING: dict[str, dict[str, Any]] = {
    "one graph, then the next action by a separate forward pass": {"act_in_update": False},
    "one graph that also computes the next action (speed.act_in_update)": {"act_in_update": True},
}
"""With ``--acting``, instead: each call is one env step's updates and the action that follows
(``TD3.act`` on the observation handed to the update), ms per env step."""


def switch_variants(key: str) -> dict[str, dict[str, Any]]:
    """With ``--switch KEY``, instead: the one-graph update with ``speed.KEY`` off and on."""
    return {f"one graph, speed.{key}=false": {key: False}, f"one graph, speed.{key}=true": {key: True}}


OBS, ACT = 6, 4


def filled_replay(rows: int, seed: int = 0) -> ReplayBuffer:
    g = torch.Generator().manual_seed(seed)
    rb = ReplayBuffer(rows, OBS, ACT, seed=seed + 1)
    rb.add(torch.randn(rows, OBS, generator=g), torch.rand(rows, ACT, generator=g) * 2 - 1,
           torch.randn(rows, generator=g), torch.randn(rows, OBS, generator=g),
           torch.zeros(rows))
    return rb


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--rows", type=int, default=120_000)
    ap.add_argument("--calls", type=int, default=200, help="timed calls of one update per median")
    ap.add_argument("--seeds", type=int, default=1,
                    help="train this many seeds as one batch (seeds.SeedBatchAgent), each with "
                         "its own --rows replay")
    ap.add_argument("--glibc-defaults", action="store_true",
                    help="leave glibc's malloc at its defaults instead of what the trainer sets "
                         "by default (speed.keep_freed_memory)")
    ap.add_argument("--acting", action="store_true",
                    help="time each env step's updates with the action that follows, the next "
                         "action computed in the update's graph or by a separate forward pass "
                         "(one seed)")
    ap.add_argument("--switch", metavar="KEY",
                    help="time the one-graph update with the boolean speed.KEY off and on")
    ap.add_argument("--threads", type=int, default=1, help="torch threads")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    if args.switch is not None and not isinstance(getattr(SpeedConfig(), args.switch, None), bool):
        ap.error(f"--switch {args.switch}: not a boolean speed key")
    if args.acting and args.switch:
        ap.error("--acting and --switch each choose the variants: give one of them")
    if args.acting and args.seeds > 1:
        ap.error("--acting times one seed's TD3 (leave --seeds at 1)")
    process_settings()
    torch.set_num_threads(args.threads)
    kept = False if args.glibc_defaults else keep_freed_memory()
    base = AlgoConfig(name="td3", actor_hidden=tuple(ACTOR), critic_hidden=tuple(CRITIC),
                      batch_size=100, buffer_size=args.rows, m_min=0)
    speed = SpeedConfig(compile=True)
    if args.seeds > 1:
        from uuvrl.learning.seeds import SeedBatchAgent

        agent = SeedBatchAgent(OBS, ACT, base, list(range(args.seeds)), speed=speed)
        for s, rb in enumerate(agent.replays):
            src = filled_replay(args.rows, seed=s)
            rb.add(src.obs, src.actions, src.rewards, src.next_obs, src.terminated)

        def train(n: int) -> None:
            agent.train(n)

        def use(kw: dict[str, Any]) -> None:
            agent.speed = dataclasses.replace(speed, **kw)
    else:
        td3 = TD3(OBS, ACT, base, seed=0, speed=speed)
        replay = filled_replay(args.rows)
        next_obs = torch.randn(1, OBS)

        def train(n: int) -> None:
            if args.acting:  # one env step: its updates, then the action on next_obs
                td3.train(replay, n, next_obs=next_obs)
                td3.act(next_obs, explore=True)
            else:
                td3.train(replay, n)

        def use(kw: dict[str, Any]) -> None:
            td3.speed = dataclasses.replace(speed, **kw)
    compare = ACTING if args.acting else switch_variants(args.switch) if args.switch else None
    variants = (VARIANTS if compare is None else
                {k: ({"compile_whole_update": True, **kw}, False) for k, kw in compare.items()})
    t0 = time.perf_counter()
    for kw, _ in variants.values():  # compile every graph outside the rounds
        use(kw)
        for n in (1, 1, 4, 4):
            train(n)
    print(f"compiled in {time.perf_counter() - t0:.0f} s; load {os.getloadavg()[0]:.2f}")
    ms: dict[str, dict[int, list[float]]] = {v: {1: [], 4: []} for v in variants}
    faults: dict[str, dict[int, list[float]]] = {v: {1: [], 4: []} for v in variants}
    for r in range(args.rounds):
        for n in (1, 4):
            for name, (kw, split) in variants.items():
                use(kw)
                calls = max(args.calls // (2 * n), 10)

                def pair_of_calls(n: int = n, split: bool = split) -> None:
                    for _ in range(2):
                        if split:
                            for _ in range(n):
                                train(1)
                        else:
                            train(n)

                f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
                pair = median_call_s(pair_of_calls, calls)
                f1 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
                ms[name][n].append(pair * 1e3 / (2 * n))
                faults[name][n].append((f1 - f0) / (calls * 2 * n))
        print(f"round {r + 1}: " + ", ".join(f"{k[:20]} n={n} {v[n][-1]:.3f}"
                                             for k, v in ms.items() for n in (1, 4)), flush=True)
    unit = "ms per update, the step's action included" if args.acting else "ms per update"
    print(f"\n{unit}, median of {args.rounds} rounds (load {os.getloadavg()[0]:.2f}):")
    med = {k: {n: statistics.median(v[n]) for n in v} for k, v in ms.items()}
    old = next(iter(variants))
    for n in (1, 4):
        for k in variants:
            print(f"  {n} update(s) per call, {k:52s} {med[k][n]:.3f}  "
                  f"({med[old][n] / med[k][n]:.2f}x; "
                  f"{statistics.median(faults[k][n]):.0f} page faults per update)")
    if args.json:
        write_json(args.json, {
            "command": " ".join([Path(sys.executable).name, *sys.argv]),
            "rows": args.rows, "seeds": args.seeds, "keep_freed_memory": kept,
            "threads": args.threads, "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY"),
            "torch": torch.__version__,
            "ms_per_update": {k: {str(n): {"median": med[k][n], "rounds": ms[k][n]} for n in v}
                              for k, v in ms.items()},
            "minor_page_faults_per_update": {k: {str(n): v[n] for n in v}
                                             for k, v in faults.items()},
            "acting": args.acting, "switch": args.switch,
            ("speedup_over_separate_act" if args.acting else
             "speedup_over_switch_off" if args.switch else "speedup_over_two_graphs"): {
                k: {str(n): med[old][n] / med[k][n] for n in (1, 4)} for k in variants},
        })
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
