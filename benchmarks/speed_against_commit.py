"""This tree's training speed against another commit's, in the same session on the same machine.

Runs ``benchmarks/train_speed.py --levers ends`` of a checkout of ``--commit`` (made with ``git
worktree``, removed afterwards) and of this tree, alternating, ``--repeats`` times each; every
run also times Stable-Baselines3, which did not change, as a check on the host's speed. Prints
each run's fast-path env steps/s and seed-steps/s of the several-seed layout, and the ratio of
this tree's medians to the commit's.

    python benchmarks/speed_against_commit.py --commit 503378f --repeats 2 \
        --json results/bench/speed_against_503378f.json
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
FAST = "+ the next action computed in that graph (the default fast path)"


def run(tree: Path, out: Path, args: argparse.Namespace) -> dict[str, Any]:
    """One ``train_speed.py`` run of ``tree`` (its own ``src`` first on the path)."""
    cmd = [sys.executable, str(tree / "benchmarks" / "train_speed.py"), "--levers", "ends",
           "--rounds", str(args.rounds), "--seconds", str(args.seconds), "--json", str(out)]
    env = {**os.environ, "PYTHONPATH": str(tree / "src")}
    subprocess.run(cmd, check=True, cwd=tree, env=env)
    data: dict[str, Any] = json.loads(out.read_text())
    return data


def figures(data: dict[str, Any]) -> dict[str, float]:
    """The fast path's and SB3's env steps/s, and the 2x2 seed layout's seed-steps/s."""
    single = data["steps_per_s"]
    out = {"fast": float(single[FAST]["median"]), "sb3": float(single["Stable-Baselines3 TD3"]["median"])}
    seeds = data.get("four_seeds_seed_steps_per_s", {})
    if "2 processes x 2-seed batch" in seeds:
        out["seeds_2x2"] = float(seeds["2 processes x 2-seed batch"])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--commit", required=True, help="the commit to compare against (e.g. 503378f)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    runs: dict[str, list[dict[str, float]]] = {"commit": [], "this tree": []}
    with tempfile.TemporaryDirectory() as tmp:
        other = Path(tmp) / "other"
        subprocess.run(["git", "worktree", "add", "--detach", str(other), args.commit], check=True, cwd=ROOT)
        try:
            for k in range(args.repeats):
                for name, tree in (("commit", other), ("this tree", ROOT)):
                    data = run(tree, Path(tmp) / f"{name.replace(' ', '_')}-{k}.json", args)
                    runs[name].append(figures(data))
                    print(f"{name} run {k + 1}: {runs[name][-1]}", flush=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(other)], check=False, cwd=ROOT)
    med = {name: {key: statistics.median(r[key] for r in rs) for key in rs[0]} for name, rs in runs.items()}
    ratio = {key: med["this tree"][key] / med["commit"][key] for key in med["commit"]}
    print(f"medians: {med}")
    print("this tree / commit: " + ", ".join(f"{k} {v:.3f}" for k, v in ratio.items()))
    if args.json:
        args.json.write_text(json.dumps({"commit": args.commit, "runs": runs, "medians": med,
                                         "ratio_this_tree_to_commit": ratio,
                                         "command": " ".join(sys.argv)}, indent=2) + "\n")


if __name__ == "__main__":
    main()
