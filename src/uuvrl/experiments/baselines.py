"""The baselines comparison: classical controllers (and learned ones) on the paper's six scenarios.

:func:`run_comparison` evaluates each controller spec on each scenario with
:func:`uuvrl.experiments.evaluation.evaluate` (so every number comes from the one metric
definitions in :mod:`uuvrl.experiments.metrics`, and compute per step from the evaluation's
timing of each ``act`` call), and :func:`write_comparison` writes ``comparison.json``,
``comparison.md`` (the table), ``comparison.png`` (the figure) and one response plot per scenario.

Which controllers run where: every classical spec on every scenario; the ``fault_aware`` variants
only on scenarios with a fault (elsewhere they equal the plain ones); a learned run folder only on
scenarios of the task it was trained for.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uuvrl.experiments.evaluation import evaluate, load_controller
from uuvrl.experiments.scenarios import PAPER_SCENARIOS, load_scenario
from uuvrl.rollout import EpisodeRecord

CLASSICAL: tuple[str, ...] = ("pid", "pid-tuned", "lqr", "lqr:fault_aware=true", "mpc",
                              "mpc:fault_aware=true")
"""The classical specs of the default comparison."""


def applies(spec: str, scenario: Any, task: str | None) -> bool:
    """Whether ``spec`` runs on ``scenario`` (fault-aware variants: fault scenarios only; a
    learned controller: its own task only)."""
    if "fault_aware=true" in spec.replace(" ", "").lower() and not scenario.faults:
        return False
    return task is None or task == scenario.task


def learned_label(label: str, source: str, long: bool = False) -> str:
    """``IL-TD3 seed-3`` for a run folder named ``..._seed-3``, else ``IL-TD3 (folder)``; with
    ``long`` always the folder (``IL-TD3 (bc-from-mpc-seed-1)``, ``Residual TD3 (task1-val/seed-0)``
    for a folder named just ``seed-0``)."""
    path = Path(source) if Path(source).is_dir() else Path(source).parent
    name = path.name
    if long:
        return f"{label} ({path.parent.name}/{name})" if name.startswith("seed-") else f"{label} ({name})"
    return f"{label} {name[name.index('seed-'):]}" if "seed-" in name else f"{label} ({name})"


def learned_labels(loaded: Sequence[Any]) -> dict[int, str]:
    """Legend labels of the learned controllers among ``loaded`` (by position): the short
    :func:`learned_label`, or the long one where two runs of the same task would share it."""
    short = {i: learned_label(ld.label, ld.source) for i, ld in enumerate(loaded) if ld.policy is not None}
    seen: dict[tuple[str, Any], int] = {}
    for i, lb in short.items():
        key = (lb, loaded[i].task)
        seen[key] = seen.get(key, 0) + 1
    return {i: learned_label(loaded[i].label, loaded[i].source, long=True)
            if seen[(lb, loaded[i].task)] > 1 else lb for i, lb in short.items()}


def run_comparison(
    specs: Sequence[str] = CLASSICAL, scenarios: Sequence[str] = tuple(PAPER_SCENARIOS),
    episodes: int = 1, seed: int = 0, backend: str = "onnx", stream: Any = None,
) -> tuple[dict[str, dict[str, Any]], dict[str, list[EpisodeRecord]]]:
    """``({scenario: {label: metrics}}, {scenario: [first record of each classical controller]})``."""
    loaded = [load_controller(s, backend=backend) for s in specs]  # type: ignore[arg-type]
    labels = learned_labels(loaded)
    results: dict[str, dict[str, Any]] = {}
    shown: dict[str, list[EpisodeRecord]] = {}
    for name in scenarios:
        sc = load_scenario(name)
        results[sc.name], shown[sc.name] = {}, []
        for i, (spec, ld) in enumerate(zip(specs, loaded)):
            if not applies(spec, sc, ld.task):
                continue
            label = ld.label if ld.policy is None else labels[i]
            records, metrics = evaluate(ld, sc, episodes, seed, label)
            metrics["spec"] = spec
            metrics["policy_run"] = ld.policy is not None
            results[sc.name][label] = metrics
            if ld.policy is None:  # response plots: the classical controllers
                shown[sc.name].append(records[0])
            if stream is not None:
                m = metrics["mean"]
                print(f"{sc.name:14s} {label:28s} z MAE {m['channels']['z']['mae_window']:.4f} "
                      f"usage {m['thruster_usage_n']:6.1f} N  p99 {m['compute_ms']['p99']:.3f} ms",
                      file=stream, flush=True)
    return results, shown


def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "never"
    if isinstance(v, float) and not math.isfinite(v):
        return "-"
    return f"{v:.{digits}f}"


def comparison_markdown(results: Mapping[str, Mapping[str, Any]]) -> str:
    """One row per (scenario, controller): window MAE per channel, depth settling and
    overshoot, thruster usage (mean, peak Σ|F|, mean |ΔF| per step) and compute per step."""
    lines = [
        "| scenario | controller | MAE z [m] | MAE φ [rad] | MAE θ [rad] | settling z [s] | "
        "overshoot z [m] | mean Σ\\|F\\| [N] | peak Σ\\|F\\| [N] | mean \\|ΔF\\| [N/step] | "
        "compute p50 / p99 [ms] |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for sc, by_label in results.items():
        for label, metrics in by_label.items():
            m = metrics["mean"]
            ch = m["channels"]
            ang = [_fmt(ch[c]["mae_window"], 4) if c in ch else "" for c in ("phi", "theta")]
            z = ch["z"]
            cm = m.get("compute_ms", {})
            lines.append(
                f"| {sc} | {label} | {_fmt(z['mae_window'], 4)} | {ang[0]} | {ang[1]} | "
                f"{_fmt(z['settling_time_s'], 1)} | {_fmt(z['overshoot'])} | "
                f"{_fmt(m['thruster_usage_n'], 1)} | {_fmt(m['thruster_peak_n'], 1)} | "
                f"{_fmt(m['thruster_chatter_n'], 2)} | "
                f"{_fmt(cm.get('p50', math.nan))} / {_fmt(cm.get('p99', math.nan))} |")
    return "\n".join(lines)


def plot_comparison(results: Mapping[str, Mapping[str, Any]], path: str | Path | None = None) -> Any:
    """Bars per scenario and controller: depth MAE, attitude MAE (task 1), mean Σ|F|, mean |ΔF|,
    compute per step (p50); classical controllers first, then learned ones."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    labels: list[str] = []
    learned: set[str] = set()
    for by_label in results.values():
        labels += [lb for lb in by_label if lb not in labels]
        learned |= {lb for lb, m in by_label.items() if m.get("policy_run", False)}
    labels = [lb for lb in labels if lb not in learned] + [lb for lb in labels if lb in learned]
    from matplotlib import colormaps

    colours = colormaps["tab20"]
    panels = (("depth MAE [m]", lambda m: m["channels"]["z"]["mae_window"], True),
              ("roll + pitch MAE [rad]", lambda m: m["channels"]["phi"]["mae_window"]
               + m["channels"]["theta"]["mae_window"] if "phi" in m["channels"] else math.nan, True),
              ("mean Σ|F| [N]", lambda m: m["thruster_usage_n"], False),
              ("mean |ΔF| per step [N]", lambda m: m["thruster_chatter_n"], True),
              ("compute per step, p50 [ms]", lambda m: m.get("compute_ms", {}).get("p50", math.nan), True))
    scen = list(results)
    fig = Figure(figsize=(12, 11))
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(panels), 1)
    width = 0.8 / max(1, len(labels))
    for ax, (title, fn, log) in zip(axes, panels):
        for k, lb in enumerate(labels):
            vals = [fn(results[s][lb]["mean"]) if lb in results[s] else math.nan for s in scen]
            ax.bar(np.arange(len(scen)) + (k - (len(labels) - 1) / 2) * width, vals, width, label=lb,
                   color=colours(k % 20))
        ax.set_xticks(np.arange(len(scen)), scen, fontsize=8)
        ax.set_title(title, fontsize=10)
        if log:
            ax.set_yscale("log")
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=7, ncol=min(4, len(labels)), loc="best")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def write_comparison(results: Mapping[str, Mapping[str, Any]], shown: Mapping[str, Sequence[EpisodeRecord]],
                     out: str | Path, command: str = "") -> Path:
    """Write ``comparison.json``, ``comparison.md``, ``comparison.png`` and
    ``response_<scenario>.png`` into ``out``; returns the Markdown file."""
    from uuvrl.experiments.plotting import plot_episodes
    from uuvrl.io import atomic_write_text, write_json

    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / "comparison.json", {"command": command, "results": results})
    table = comparison_markdown(results)
    head = "# Baselines on the paper's scenarios\n\n"
    if command:
        head += f"Written by `{command}`.\n\n"
    atomic_write_text(folder / "comparison.md", head + table + "\n")
    plot_comparison(results, folder / "comparison.png")
    for sc, recs in shown.items():
        if recs:
            plot_episodes(list(recs), folder / f"response_{sc}.png", f"controllers on {sc}")
    return folder / "comparison.md"


__all__ = ["CLASSICAL", "applies", "comparison_markdown", "plot_comparison", "run_comparison",
           "write_comparison"]
