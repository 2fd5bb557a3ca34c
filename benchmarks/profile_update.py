"""Profile the fast path's TD3 update: where one env step's time goes (docs/speed.md).

Builds the benchmark's TD3 trainer (``train_speed.Ours``: paper networks, batch 100, one update
per env step, compiled bf16 update), runs two 600-step episodes to warm up, then prints
``torch.profiler``'s table of self CPU time over the next episode. Divide by the episode's
steps (600) for the time per update.

    python benchmarks/profile_update.py [--rows 30] [--kernel-profile]
    python benchmarks/profile_update.py --updates 400 --kernel-profile --set speed.compile_cpp_wrapper=false

``--updates N`` profiles N single updates back to back instead of an episode (no env steps in
between), and lists each product shape's time per call (``aten::bmm`` grouped by shape) beside
the same product timed alone on fresh tensors; with the Python wrapper the kernels show one by
one (the C++ wrapper folds them into its call).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from torch.profiler import ProfilerActivity, profile

sys.path.insert(0, str(Path(__file__).resolve().parent))
from train_speed import Ours


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rows", type=int, default=30)
    ap.add_argument("--set", action="append", default=["speed.compile=true"],
                    help="config overrides of the profiled variant (default: compiled fast path)")
    ap.add_argument("--kernel-profile", action="store_true",
                    help="also time each of inductor's generated C++ kernels (rows graph_N_cpp_...)")
    ap.add_argument("--layouts", action="store_true",
                    help="only time the critic's bf16 weight-gradient product with a row-major "
                         "and a column-major left operand (what fast.row_major is for)")
    ap.add_argument("--step-parts", action="store_true",
                    help="only time the parts of an env step (act, env, replay write, update) and "
                         "acting right after an update against acting again")
    ap.add_argument("--updates", type=int, default=0,
                    help="profile this many updates alone instead of an episode")
    args = ap.parse_args()
    if args.layouts:
        time_layouts()
        return
    if args.kernel_profile:
        import torch._inductor.config as inductor_config

        inductor_config.cpp.enable_kernel_profile = True
    with tempfile.TemporaryDirectory() as tmp:
        ours = Ours(args.set, 1000, Path(tmp))
        print(f"warm-up: {ours.run(600):.0f} env steps/s, then {ours.run(600):.0f}")
        if args.step_parts:
            time_step_parts(ours)
            return
        if args.updates:
            td3, replay = ours.trainer.agent.td3, ours.trainer.replay  # type: ignore[union-attr]
            with profile(activities=[ProfilerActivity.CPU], record_shapes=True) as prof:
                for _ in range(args.updates):
                    td3.train(replay, 1)
            total = sum(e.self_cpu_time_total for e in prof.key_averages())
            print(f"self CPU time per update: {total / args.updates / 1e3:.3f} ms")
        else:
            with profile(activities=[ProfilerActivity.CPU]) as prof:
                rate = ours.run(300)  # whole episodes: one 600-step episode
            print(f"under the profiler: {rate:.0f} env steps/s")
        print(prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=args.rows))
        if args.updates:
            print_products(prof, args.updates)


def _per_call_us(f: Any, n: int = 400, warmup: int = 30) -> float:
    """Mean wall time of ``f()`` over ``n`` calls after ``warmup`` untimed ones, us."""
    for _ in range(warmup):
        f()
    t0 = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t0) / n * 1e6


def time_step_parts(ours: Any, n: int = 400) -> None:
    """Microseconds per env step of each part of the training loop, as Trainer.run_episode
    runs them; then acting right after an update against acting a second time."""
    import numpy as np
    import torch

    tr = ours.trainer
    agent, env, replay = tr.agent, tr.env, tr.replay
    obs, _ = env.reset(seed=123)
    parts = np.zeros(4)
    for _ in range(n):
        t0 = time.perf_counter()
        action = agent.act(torch.from_numpy(np.asarray(obs, np.float32))[None])[0].numpy()
        t1 = time.perf_counter()
        nxt, reward, term, trunc, _ = env.step(action)
        t2 = time.perf_counter()
        replay.add(obs, action, float(reward), nxt, bool(term))
        t3 = time.perf_counter()
        agent.learn_step(replay)
        t4 = time.perf_counter()
        obs = env.reset()[0] if (term or trunc) else nxt
        parts += [t1 - t0, t2 - t1, t3 - t2, t4 - t3]
    act, step, add, learn = parts / n * 1e6
    print(f"per env step: act {act:.0f} us, env step {step:.0f} us, replay write {add:.0f} us, "
          f"update {learn:.0f} us")
    o = torch.from_numpy(np.asarray(obs, np.float32))[None]
    first, again = np.zeros(n), np.zeros(n)
    for i in range(n):
        agent.learn_step(replay)
        t0 = time.perf_counter()
        agent.act(o)
        t1 = time.perf_counter()
        agent.act(o)
        first[i], again[i] = t1 - t0, time.perf_counter() - t1
    print(f"acting right after an update {np.median(first) * 1e6:.0f} us, "
          f"again at once {np.median(again) * 1e6:.0f} us (medians)")


def time_layouts() -> None:
    """dW = h^T g for the critics' 400x300 layer (twin critics, batch 100), bf16, one thread."""
    import torch

    torch.set_num_threads(1)
    h = torch.randn(2, 100, 400).to(torch.bfloat16)
    g = torch.randn(2, 100, 300).to(torch.bfloat16)
    col = h.transpose(1, 2)  # (2, 400, 100) column-major: what inductor had passed
    row = col.contiguous()
    t_col = _per_call_us(lambda: torch.bmm(col, g))
    t_row = _per_call_us(lambda: torch.bmm(row, g))
    print(f"(2, 400, 100) x (2, 100, 300) bf16: column-major left operand {t_col:.1f} us, "
          f"row-major {t_row:.1f} us ({t_col / t_row:.2f}x)")


def print_products(prof: Any, n_updates: int) -> None:
    """Each product shape: calls per update, us per call inside the update, us alone."""
    import torch

    print("products: calls/update, us/call in the update, us/call alone (fresh operands)")
    rows = [e for e in prof.key_averages(group_by_input_shape=True)
            if e.key == "aten::bmm" and e.input_shapes and len(e.input_shapes) >= 2]
    if not rows:
        print("  none recorded: inductor's C++ wrapper calls them unseen; add "
              "--set speed.compile_cpp_wrapper=false")
    for e in rows:
        a, b = e.input_shapes[0], e.input_shapes[1]
        # hidden-to-hidden products run in bf16 (matmul_dtype auto): no dimension is the obs,
        # action or output width (all <= 10 here); the batch dimension is 100
        hidden = min(*a[1:], *b[1:]) >= 100
        dtype = torch.bfloat16 if hidden else torch.float32
        x, y = torch.randn(a).to(dtype), torch.randn(b).to(dtype)
        alone = _per_call_us(lambda x=x, y=y: torch.bmm(x, y), n=200, warmup=20)
        print(f"  {a!s:16s} x {b!s:16s} {e.count / n_updates:4.1f}  "
              f"{e.self_cpu_time_total / e.count:7.1f}  {alone:7.1f}  ({dtype})")


if __name__ == "__main__":
    main()
