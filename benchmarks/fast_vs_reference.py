"""Learning curves of the fast path and of the plain reference path: statistically the same?

IL-TD3 on task 1 (paper networks, batch 100, 4 updates per step) in a SHORT run: episodes of
``--max-steps`` steps, ``--m-min`` imitation transitions, ``--episodes`` in all, for seeds
0..n-1 in each arm:

- ``reference``: autograd update, float32, no compile, denormals kept (``speed.fast_update=false``);
- ``fast``: the fast update with bf16 hidden products (where the CPU has them) and
  ``torch.compile``, denormals flushed (every speed switch on);
- ``seed-batch`` (optional): the fast path with all seeds trained as one batch
  (``train.n_seeds``).

Per run the score is the mean per-step reward of the last ``--last`` episodes. Tests (fast vs
reference, and seed-batch vs reference): Welch's t-test and the Mann-Whitney U test on the
scores, and an exact permutation test on the whole curves (statistic: the mean squared
difference between the two arms' mean curves, over all label permutations).

    python benchmarks/fast_vs_reference.py [--seeds 5] [--json results/bench/fast_vs_reference.json]

``--reuse OLD.json --arms fast,seed-batch`` runs only the named arms and takes the others'
curves from an earlier result of the same settings (for a change that leaves those arms' code
alone); ``--verify-reused K`` first reruns the first K seeds of each reused arm and stops unless
their curves are identical to the stored ones.
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from uuvrl.io import write_json
from uuvrl.learning.config import apply_overrides, load_config
from uuvrl.learning.trainer import Trainer

ROOT = Path(__file__).resolve().parents[1]
ARMS = {
    "reference": ["speed.fast_update=false", "speed.compile=false", "speed.matmul_dtype=float32",
                  "speed.flush_denormal=false"],
    "fast": ["speed.fast_update=true", "speed.compile=true", "speed.matmul_dtype=auto",
             "speed.flush_denormal=true"],
}


def run_arm(arm: str, seeds: int, short: list[str], batch: bool) -> tuple[list[list[float]], float]:
    """Each seed's per-episode mean step reward, and the arm's wall time, s."""
    base = load_config(ROOT / "configs/paper/task1-il-td3.yaml")
    curves = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        if batch:
            cfg = apply_overrides(base, [*short, *ARMS["fast"], f"train.n_seeds={seeds}", "train.seed=0"])
            recs = Trainer(cfg, Path(tmp) / arm).run()
            for s in range(seeds):
                curves.append([r.mean_step_reward for r in recs][
                    s * cfg.train.episodes:(s + 1) * cfg.train.episodes])
        else:
            for s in range(seeds):
                cfg = apply_overrides(base, [*short, *ARMS[arm], f"train.seed={s}"])
                recs = Trainer(cfg, Path(tmp) / f"{arm}-{s}").run()
                curves.append([r.mean_step_reward for r in recs])
                print(f"{arm} seed {s}: last reward {curves[-1][-1]:.4f} "
                      f"({time.perf_counter() - t0:.0f} s)", flush=True)
    return curves, time.perf_counter() - t0


def permutation_test(a: np.ndarray, b: np.ndarray) -> float:
    """Exact p-value of the mean squared difference of mean curves under label permutation."""
    both = np.concatenate([a, b])
    n = len(a)

    def stat(ia: tuple[int, ...]) -> float:
        mask = np.zeros(len(both), bool)
        mask[list(ia)] = True
        return float(np.mean((both[mask].mean(0) - both[~mask].mean(0)) ** 2))

    observed = stat(tuple(range(n)))
    perms = [stat(c) for c in itertools.combinations(range(len(both)), n)]
    return float(np.mean([p >= observed - 1e-15 for p in perms]))


def compare(a: list[list[float]], b: list[list[float]], last: int) -> dict[str, Any]:
    ca, cb = np.asarray(a), np.asarray(b)
    sa, sb = ca[:, -last:].mean(1), cb[:, -last:].mean(1)
    welch = stats.ttest_ind(sa, sb, equal_var=False)
    mw = stats.mannwhitneyu(sa, sb, alternative="two-sided")
    return {"scores_a": sa.tolist(), "scores_b": sb.tolist(),
            "mean_a": float(sa.mean()), "mean_b": float(sb.mean()),
            "welch_t": float(welch.statistic), "welch_p": float(welch.pvalue),
            "mann_whitney_u": float(mw.statistic), "mann_whitney_p": float(mw.pvalue),
            "permutation_curves_p": permutation_test(ca, cb)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--max-steps", type=int, default=200)
    ap.add_argument("--m-min", type=int, default=2000)
    ap.add_argument("--last", type=int, default=10, help="episodes in the final score")
    ap.add_argument("--seed-batch", action="store_true", help="also the seeds-as-a-batch arm")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--arms", default="reference,fast,seed-batch",
                    help="arms to run (seed-batch only with --seed-batch)")
    ap.add_argument("--reuse", type=Path, help="take the arms not run from this earlier JSON")
    ap.add_argument("--verify-reused", type=int, default=0, metavar="K",
                    help="rerun K seeds of each reused arm; stop unless identical")
    args = ap.parse_args()
    short = [f"env.max_steps={args.max_steps}", f"algo.m_min={args.m_min}",
             f"train.episodes={args.episodes}", "train.progress_bar=false",
             "train.tensorboard=false", "train.checkpoint_every=0"]
    out: dict[str, Any] = {"command": " ".join(["python", *sys.argv]), "overrides": short,
                           "arms": ARMS, "loadavg_before": os.getloadavg(), "curves": {}, "wall_s": {}}
    arms = [("reference", False), ("fast", False)] + ([("seed-batch", True)] if args.seed_batch else [])
    run = set(args.arms.split(","))
    old: dict[str, Any] = {}
    if args.reuse is not None:
        import json

        old = json.loads(args.reuse.read_text(encoding="utf-8"))
        if old.get("overrides") != short or old.get("arms") != ARMS:
            raise SystemExit(f"{args.reuse} was run with other settings: {old.get('overrides')}")
        out["reused"] = {"file": str(args.reuse), "arms": [a for a, _ in arms if a not in run]}
    for arm, batch in arms:
        if arm in run:
            out["curves"][arm], out["wall_s"][arm] = run_arm(arm, args.seeds, short, batch)
            continue
        if arm not in old.get("curves", {}) or len(old["curves"][arm]) < args.seeds:
            raise SystemExit(f"arm {arm!r} is neither run (--arms) nor in --reuse with {args.seeds} seeds")
        out["curves"][arm], out["wall_s"][arm] = old["curves"][arm][:args.seeds], old["wall_s"][arm]
        if args.verify_reused and not batch:
            again, _ = run_arm(arm, args.verify_reused, short, batch)
            same = again == out["curves"][arm][:args.verify_reused]
            out["reused"][f"{arm}_rerun_identical_seeds"] = args.verify_reused if same else 0
            if not same:
                raise SystemExit(f"arm {arm!r} rerun differs from {args.reuse}: rerun it in full")
            print(f"{arm}: {args.verify_reused} seed(s) rerun, curves identical to {args.reuse}")
    out["fast_vs_reference"] = compare(out["curves"]["fast"], out["curves"]["reference"], args.last)
    if args.seed_batch:
        out["seed_batch_vs_reference"] = compare(out["curves"]["seed-batch"], out["curves"]["reference"],
                                                 args.last)
    out["loadavg_after"] = os.getloadavg()
    for key in ("fast_vs_reference", "seed_batch_vs_reference"):
        if key in out:
            r = out[key]
            print(f"{key}: final-{args.last} mean reward {r['mean_a']:.4f} vs {r['mean_b']:.4f}; "
                  f"Welch p={r['welch_p']:.3f}, Mann-Whitney p={r['mann_whitney_p']:.3f}, "
                  f"curve permutation p={r['permutation_curves_p']:.3f}")
    print("wall s:", {k: round(v) for k, v in out["wall_s"].items()})
    if args.json:
        write_json(args.json, out)
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
