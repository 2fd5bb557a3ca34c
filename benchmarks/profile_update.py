"""Profile the fast path's TD3 update: where one env step's time goes (docs/speed.md).

Builds the benchmark's TD3 trainer (``train_speed.Ours``: paper networks, batch 100, one update
per env step, compiled bf16 update), runs two 600-step episodes to warm up, then prints
``torch.profiler``'s table of self CPU time over the next episode. Divide by the episode's
steps (600) for the time per update.

    python benchmarks/profile_update.py [--rows 30] [--kernel-profile]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from torch.profiler import ProfilerActivity, profile

sys.path.insert(0, str(Path(__file__).resolve().parent))
from train_speed import Ours


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rows", type=int, default=30)
    ap.add_argument("--set", action="append", default=["algo.compile=true"],
                    help="config overrides of the profiled variant (default: compiled fast path)")
    ap.add_argument("--kernel-profile", action="store_true",
                    help="also time each of inductor's generated C++ kernels (rows graph_N_cpp_...)")
    args = ap.parse_args()
    if args.kernel_profile:
        import torch._inductor.config as inductor_config

        inductor_config.cpp.enable_kernel_profile = True
    with tempfile.TemporaryDirectory() as tmp:
        ours = Ours(args.set, 1000, Path(tmp))
        print(f"warm-up: {ours.run(600):.0f} env steps/s, then {ours.run(600):.0f}")
        with profile(activities=[ProfilerActivity.CPU]) as prof:
            rate = ours.run(300)  # whole episodes: one 600-step episode
        print(f"under the profiler: {rate:.0f} env steps/s")
        print(prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=args.rows))


if __name__ == "__main__":
    main()
