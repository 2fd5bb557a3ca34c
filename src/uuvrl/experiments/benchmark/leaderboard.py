"""The benchmark's outputs from stored unit results: ``metrics.csv`` (one row per episode),
``leaderboard.csv`` / ``leaderboard.md`` (per controller and group: IQM of the normalised error
with its bootstrap interval, probability of improvement over the PID, success rate; definitions
in :mod:`uuvrl.experiments.benchmark.scores`) and figures (``iqm_by_group.png``,
``group-GROUP.png`` per group with every run as a dot, ``profile.png``)."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uuvrl.experiments.benchmark import scores as sc
from uuvrl.experiments.benchmark.runner import BASELINE, BenchController
from uuvrl.experiments.benchmark.suite import SuiteEntry
from uuvrl.experiments.stats import BOOTSTRAP_REPS, iqm_interval
from uuvrl.io import atomic_write_text

CHANNELS = ("z", "phi", "theta")


@dataclass(frozen=True)
class Results:
    """Normalised errors per controller key and scenario, (runs,) in member-then-seed order."""

    scores: Mapping[str, Mapping[str, np.ndarray]]
    pid_error: Mapping[str, float]
    """The PID's mean episode error per scenario (the normaliser)."""
    rows: Sequence[Mapping[str, Any]]
    """One row per episode, as ``metrics.csv`` has them."""


def collect(units: Sequence[Mapping[str, Any]], entries: Sequence[SuiteEntry]) -> Results:
    """Normalise every stored episode by the PID's mean error on its scenario."""
    group = {e.scenario.name: e.scenario.group for e in entries}
    pid: dict[str, float] = {}
    for u in units:
        if u["key"] == BASELINE:
            ok = [e for e in (ep["error"] for ep in u["episodes"]) if e is not None and math.isfinite(e)]
            pid[u["scenario"]["name"]] = float(np.mean(ok)) if ok else math.nan
    by: dict[str, dict[str, list[float]]] = {}
    rows = []
    for u in sorted(units, key=lambda u: (u["key"], u["member_index"], u["scenario"]["name"])):
        name = u["scenario"]["name"]
        ref = pid.get(name, math.nan)
        errs = np.array([math.nan if ep["error"] is None else ep["error"] for ep in u["episodes"]])
        norm = sc.normalise(errs, ref) if math.isfinite(ref) else np.full(len(errs), math.nan)
        by.setdefault(u["key"], {}).setdefault(name, []).extend(norm.tolist())
        for ep, n in zip(u["episodes"], norm):
            rows.append({
                "controller": u["controller"], "label": u["label"], "member": u["member"],
                "scenario": name, "group": group.get(name, u["scenario"].get("group", "")),
                "task": u["scenario"]["task"], "vehicle": u["scenario"]["vehicle"], "seed": ep["seed"],
                "error": ep["error"], "normalised_error": float(n), "terminated": ep["terminated"],
                **{f"mae_{c}": ep["mae"].get(c) for c in CHANNELS},
                "thruster_usage_n": ep["thruster_usage_n"],
            })
    arrays = {k: {s: np.asarray(v) for s, v in d.items()} for k, d in by.items()}
    return Results(arrays, pid, rows)


def matrix(results: Results, key: str, scenarios: Sequence[str]) -> np.ndarray:
    """(runs, scenarios) normalised errors of controller ``key`` on ``scenarios``."""
    return np.stack([results.scores[key][s] for s in scenarios], axis=1)


def leaderboard(results: Results, controllers: Sequence[BenchController], entries: Sequence[SuiteEntry],
                reps: int = BOOTSTRAP_REPS) -> list[dict[str, Any]]:
    """One row per controller and group (``all`` first): the aggregates of the module docstring
    over the scenarios of the group that both it and the PID ran (NaN PID errors left out)."""
    groups = ["all", *sorted({e.scenario.group for e in entries})]
    out = []
    for ctrl in controllers:
        have = results.scores.get(ctrl.key, {})
        for g in groups:
            names = [e.scenario.name for e in entries if (g == "all" or e.scenario.group == g)
                     and e.scenario.name in have and math.isfinite(results.pid_error.get(e.scenario.name,
                                                                                         math.nan))]
            if not names:
                continue
            x = matrix(results, ctrl.key, names)
            y = matrix(results, BASELINE, names)
            m, lo, hi = iqm_interval(x, reps)
            p, plo, phi = sc.improvement_interval(x, y, reps)
            out.append({"controller": ctrl.label, "spec": ctrl.spec, "group": g, "scenarios": len(names),
                        "runs": int(x.shape[0]), "iqm": m, "iqm_low": lo, "iqm_high": hi,
                        "p_improve": p, "p_low": plo, "p_high": phi,
                        "success_rate": sc.success_rate(x, y),
                        "failures": float(np.mean(x >= sc.FAIL_SCORE))})
    return out


def _csv(rows: Sequence[Mapping[str, Any]]) -> str:
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue()


def markdown(board: Sequence[Mapping[str, Any]], seeds: int, suite: str) -> str:
    lines = [
        f"# Benchmark leaderboard ({suite})", "",
        "Normalised error = episode error / the paper PID's on the same scenario (lower is better, "
        f"1 = PID, {sc.FAIL_SCORE:g} = failed or worse). IQM with a 95 % stratified-bootstrap interval; "
        "P(better than PID) with its interval; success = fraction of runs better than the PID's "
        f"run of the same episode seed, averaged over scenarios. Runs = members x {seeds} episode seeds.", "",
        "| controller | group | scenarios | runs | IQM [95 % CI] | P(better than PID) [95 % CI] | "
        "success | failed |", "|---|---|---|---|---|---|---|---|",
    ]
    for r in board:
        lines.append(
            f"| {r['controller']} | {r['group']} | {r['scenarios']} | {r['runs']} | "
            f"{r['iqm']:.3f} [{r['iqm_low']:.3f}, {r['iqm_high']:.3f}] | "
            f"{r['p_improve']:.2f} [{r['p_low']:.2f}, {r['p_high']:.2f}] | "
            f"{r['success_rate']:.0%} | {r['failures']:.0%} |")
    return "\n".join(lines) + "\n"


def write_outputs(out: Path, results: Results, board: Sequence[Mapping[str, Any]],
                  controllers: Sequence[BenchController], entries: Sequence[SuiteEntry],
                  seeds: int, suite: str) -> list[Path]:
    """Write the tables and figures; returns their paths."""
    written = [out / "metrics.csv", out / "leaderboard.csv", out / "leaderboard.md"]
    atomic_write_text(written[0], _csv(results.rows))
    atomic_write_text(written[1], _csv(board))
    atomic_write_text(written[2], markdown(board, seeds, suite))
    written += plot_figures(out, results, board, controllers, entries)
    return written


def plot_figures(out: Path, results: Results, board: Sequence[Mapping[str, Any]],
                 controllers: Sequence[BenchController], entries: Sequence[SuiteEntry]) -> list[Path]:
    """IQM per group (bars with intervals), each group's scenarios (median bar, runs as dots)
    and the performance profile over all scenarios."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    groups = sorted({r["group"] for r in board if r["group"] != "all"})
    labels = [c.label for c in controllers]
    width = 0.8 / max(1, len(controllers))
    fig, ax = plt.subplots(figsize=(1.6 + 1.4 * len(groups), 3.6))
    for k, ctrl in enumerate(controllers):
        rows = {r["group"]: r for r in board if r["spec"] == ctrl.spec}
        xs = [i + (k - (len(controllers) - 1) / 2) * width for i, g in enumerate(groups) if g in rows]
        got = [rows[g] for g in groups if g in rows]
        ax.bar(xs, [r["iqm"] for r in got], width, label=ctrl.label,
               yerr=[[r["iqm"] - r["iqm_low"] for r in got], [r["iqm_high"] - r["iqm"] for r in got]],
               capsize=3)
    ax.set_xticks(range(len(groups)), groups)
    ax.set_ylabel("IQM normalised error (PID = 1)")
    paths.append(_save(plt, fig, ax, out / "iqm_by_group.png", pid_line="h"))
    for g in groups:
        names = [e.scenario.name for e in entries if e.scenario.group == g]
        fig, ax = plt.subplots(figsize=(2 + 0.45 * len(names) * len(controllers) ** 0.5, 4))
        for k, ctrl in enumerate(controllers):
            have = results.scores.get(ctrl.key, {})
            for i, s in enumerate(names):
                if s not in have:
                    continue
                x = i + (k - (len(controllers) - 1) / 2) * width
                ax.bar(x, float(np.median(have[s])), width, color=f"C{k}", alpha=0.5,
                       label=labels[k] if i == names.index(next(n for n in names if n in have)) else None)
                ax.plot(np.full(len(have[s]), x), have[s], ".", color=f"C{k}", ms=4)
        ax.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=7)
        ax.set_ylabel("normalised error (PID = 1)")
        ax.set_title(f"group {g}: median bar, each run a dot", fontsize=9)
        paths.append(_save(plt, fig, ax, out / f"group-{g}.png", pid_line="h"))
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for k, ctrl in enumerate(controllers):
        have = results.scores.get(ctrl.key, {})
        if have:
            allruns = np.concatenate([have[s] for s in sorted(have)])
            ax.plot(sc.PROFILE_TAUS, sc.performance_profile(allruns, sc.PROFILE_TAUS),
                    color=f"C{k}", label=ctrl.label)
    ax.set_xlabel("normalised error threshold tau")
    ax.set_ylabel("fraction of runs with error <= tau")
    paths.append(_save(plt, fig, ax, out / "profile.png", pid_line="v"))
    return paths


def _save(plt: Any, fig: Any, ax: Any, path: Path, pid_line: str) -> Path:
    """Finish a figure the same way: the PID's level (1.0) as a dashed horizontal (``"h"``) or
    vertical (``"v"``) line, the legend, then write ``path`` and close the figure."""
    (ax.axhline if pid_line == "h" else ax.axvline)(1.0, color="k", lw=0.8, ls="--")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
