"""A fraction of the paper preset run, with and without a setting, alternating processes.

Settings that act on the whole process (the allocator: ``speed.keep_freed_memory``) cannot be
switched inside one benchmark process, and the full preset takes half an hour; this runs the
first ``--episodes`` episodes of ``configs/paper/task1-il-td3.yaml`` (101 imitation episodes,
then RL at the preset's 4 updates per step) as ``uuvrl train`` subprocesses, the variants
alternating ``--repeats`` times, and reports for each the time per RL env step after the first
RL episode (which compiles) from its progress.csv, and the process's minor page faults and
system time.

    python benchmarks/preset_fraction.py --set speed.keep_freed_memory=false \
        --set speed.keep_freed_memory=true
    OMP_WAIT_POLICY=ACTIVE python benchmarks/preset_fraction.py --set train.torch_threads=1 \
        --set train.torch_threads=2

The subprocesses inherit the environment; the JSON records ``OMP_WAIT_POLICY`` (null: unset,
so ``import uuvrl`` set ``PASSIVE``).
"""

from __future__ import annotations

import argparse
import csv
import os
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from uuvrl.io import write_json

ROOT = Path(__file__).resolve().parents[1]
PRESET = ROOT / "configs/paper/task1-il-td3.yaml"


def run(override: str, episodes: int, out: Path) -> dict[str, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-m", "uuvrl", "train", str(PRESET), "--episodes", str(episodes),
                    "--set", "speed.compile=true", "--set", "train.progress_bar=false",
                    "--set", "train.tensorboard=false", "--set", override, "--out", str(out)],
                   check=True, stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    with open(out / "progress.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    rl = [r for r in rows if r["phase"] == "rl"]
    first, last = rl[0], rl[-1]  # from the end of the first RL episode (compile) to the end
    steps = int(last["env_steps"]) - int(first["env_steps"])
    return {"ms_per_rl_step": (float(last["wall_s"]) - float(first["wall_s"])) / steps * 1e3,
            "rl_steps_timed": steps,
            "minor_page_faults": after.ru_minflt - before.ru_minflt,
            "system_s": after.ru_stime - before.ru_stime}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--set", action="append", required=True, dest="sets",
                    help="one override per variant (KEY=VALUE), e.g. speed.keep_freed_memory=false")
    ap.add_argument("--episodes", type=int, default=106)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    results: dict[str, list[dict[str, float]]] = {s: [] for s in args.sets}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeats):
            for i, s in enumerate(args.sets):
                r = run(s, args.episodes, Path(tmp) / f"{k}-{i}")
                results[s].append(r)
                print(f"{s}: {r['ms_per_rl_step']:.2f} ms per RL step, "
                      f"{r['minor_page_faults']:,} minor page faults, {r['system_s']:.1f} s system",
                      flush=True)
    print("\nmedians:")
    for s, rs in results.items():
        print(f"  {s:40s} {statistics.median(r['ms_per_rl_step'] for r in rs):.2f} ms per RL step, "
              f"{statistics.median(r['minor_page_faults'] for r in rs):,.0f} page faults")
    if args.json:
        # the OpenMP wait policy decides what two torch threads are worth (docs/speed.md)
        policy = os.environ.get("OMP_WAIT_POLICY")
        write_json(args.json, {"command": " ".join([Path(sys.executable).name, *sys.argv]),
                               "OMP_WAIT_POLICY": policy, "episodes": args.episodes,
                               "runs": results})
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
