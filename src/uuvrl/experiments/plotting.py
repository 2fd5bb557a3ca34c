"""Figures of episode records (matplotlib, Agg canvas; no pyplot state, no display needed).

- :func:`plot_episodes`: the paper's views of one or several controllers on one scenario. Task 1
  (references z, phi, theta): depth, roll and pitch against time with their targets, then each
  controller's thrusts. Task 2 (reference z): depth against the moving reference, the tracking
  error, then each controller's thrusts. Each record's ``label`` names its curves (PID, IL-TD3).
- :func:`plot_pid_terms`: the P, I and D terms of each PID loop over an episode.
- :func:`plot_training`: training reward (and BC loss) per episode over seeds.
- :func:`plot_seed_values`: one value per seed (e.g. a tracking error) per scenario and label,
  every seed a dot beside the IQM with its bootstrap interval.

Every function returns the :class:`matplotlib.figure.Figure` and writes it when given a path.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from uuvrl.experiments.metrics import thruster_usage
from uuvrl.rollout import EpisodeRecord

_UNITS = {"z": "m", "phi": "rad", "theta": "rad", "psi": "rad"}
_TITLES = {"z": "depth z", "phi": "roll φ", "theta": "pitch θ", "psi": "yaw ψ"}
_STYLES = ("-", "--", "-.", ":")


def _records(records: EpisodeRecord | Sequence[EpisodeRecord] | Mapping[str, EpisodeRecord]
             ) -> list[EpisodeRecord]:
    if isinstance(records, EpisodeRecord):
        out = [records]
    elif isinstance(records, Mapping):
        out = [r.with_label(label) for label, r in records.items()]
    else:
        out = list(records)
    if not out:
        raise ValueError("plot needs at least one episode record")
    names = {r.reference_names for r in out}
    if len(names) > 1:
        raise ValueError(f"records track different references {sorted(names)}; plot them apart")
    return [r if r.label else r.with_label(f"run {i + 1}") for i, r in enumerate(out)]


def _finish(fig: Figure, path: str | Path | None) -> Figure:
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
    return fig


def _thrust_panel(ax, rec: EpisodeRecord) -> None:  # type: ignore[no-untyped-def]
    t = rec.t[:-1]
    for j, name in enumerate(rec.thruster_names):
        if np.any(rec.thrust_command_n[:, j] != 0) or name in rec.action_names:
            ax.step(t, rec.thrust_applied_n[:, j], where="post", lw=1.0, label=name)
    ax.set_ylabel("thrust [N]")
    ax.set_title(f"{rec.label}: applied thrust (mean Σ|F| = "
                 f"{thruster_usage(rec.thrust_applied_n):.0f} N)", fontsize=10)
    ax.legend(loc="upper right", ncol=min(4, len(rec.thruster_names)), fontsize=8)
    ax.grid(alpha=0.3)


def plot_episodes(
    records: EpisodeRecord | Sequence[EpisodeRecord] | Mapping[str, EpisodeRecord],
    path: str | Path | None = None,
    title: str = "",
) -> Figure:
    """Responses of one or several controllers on one scenario (see the module docstring)."""
    recs = _records(records)
    ref_names = recs[0].reference_names
    tracking = ref_names == ("z",)
    n_resp = 2 if tracking else len(ref_names)
    n_rows = n_resp + len(recs)
    fig = Figure(figsize=(9, 2.3 * n_rows))
    FigureCanvasAgg(fig)
    axes = fig.subplots(n_rows, 1, sharex=True, squeeze=False)[:, 0]
    for i, rec in enumerate(recs):
        style = _STYLES[i % len(_STYLES)]
        tracked = rec.tracked()
        if tracking:
            axes[0].plot(rec.t, tracked[:, 0], style, lw=1.5, label=rec.label)
            axes[1].plot(rec.t, rec.errors()[:, 0], style, lw=1.2, label=rec.label)
        else:
            for j in range(len(ref_names)):
                axes[j].plot(rec.t, tracked[:, j], style, lw=1.5, label=rec.label)
    first = recs[0]
    if tracking:
        axes[0].plot(first.t, first.references[:, 0], "k:", lw=1.2, label="reference")
        axes[0].set_ylabel("depth z [m]")
        axes[0].set_title("depth tracking (z positive down)", fontsize=10)
        axes[1].axhline(0.0, color="k", lw=0.6)
        axes[1].set_ylabel("error ref − z [m]")
        axes[1].set_title("tracking error", fontsize=10)
    else:
        for j, name in enumerate(ref_names):
            axes[j].plot(first.t, first.references[:, j], "k:", lw=1.2, label="target")
            axes[j].set_ylabel(f"{name} [{_UNITS.get(name, '')}]")
            axes[j].set_title(_TITLES.get(name, name) + (" (positive down)" if name == "z" else ""),
                              fontsize=10)
    for ax in axes[:n_resp]:
        ax.legend(loc="best", fontsize=8)
        ax.grid(alpha=0.3)
    for ax, rec in zip(axes[n_resp:], recs):
        _thrust_panel(ax, rec)
    axes[-1].set_xlabel("time t [s]")
    if title:
        fig.suptitle(title)
    return _finish(fig, path)


def plot_pid_terms(record: EpisodeRecord, path: str | Path | None = None, title: str = "") -> Figure:
    """P, I, D terms and the clipped output of each PID loop (needs ``controller_terms``)."""
    terms = record.controller_terms
    missing = [k for k in ("p", "i", "d", "u") if k not in terms]
    if missing:
        raise ValueError(f"record has no controller terms {missing}; was it run with the PID?")
    t = record.t[:-1]
    loops = ("depth → Z", "roll → K", "pitch → M")
    fig = Figure(figsize=(9, 7))
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    for j, ax in enumerate(axes):
        for key, style in (("p", "-"), ("i", "--"), ("d", ":"), ("u", "-")):
            lw = 2.0 if key == "u" else 1.0
            label = "output (clipped)" if key == "u" else key.upper()
            ax.plot(t, terms[key][:, j], style, lw=lw, label=label)
        ax.set_ylabel("loop output")
        ax.set_title(f"{record.label or 'PID'}: {loops[j]}", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=4)
    axes[-1].set_xlabel("time t [s]")
    if title:
        fig.suptitle(title)
    return _finish(fig, path)


def read_progress(path: str | Path) -> dict[str, np.ndarray]:
    """A run's ``progress.csv`` as columns (the run folder's one reader,
    :func:`uuvrl.learning.run_folder.read_progress`)."""
    from uuvrl.learning.run_folder import read_progress as read

    return read(path)


def plot_training(
    curves: Mapping[str, Sequence[Mapping[str, np.ndarray]]], path: str | Path | None = None,
    title: str = "", smooth: int = 1, aggregate: str = "mean",
) -> Figure:
    """Per-step training reward (and BC loss where logged) per episode, one line per label;
    with several runs (seeds) per label, ``aggregate="mean"``: the line is their mean and the
    band a 95 % t-interval; ``"iqm"``: the line is their IQM, the band its 95 % bootstrap
    interval, and each run's reward a thin line. ``smooth``: each run's reward is first a
    trailing mean over that many episodes. A few diverging episodes would flatten every curve:
    the reward axis then spans the central curves (from their 2nd percentile up) and says it is
    clipped."""
    from scipy import stats

    from uuvrl.experiments.stats import curve_iqm
    from uuvrl.experiments.stats import smooth as trailing_mean

    if aggregate not in ("mean", "iqm"):
        raise ValueError(f"aggregate must be 'mean' or 'iqm', got {aggregate!r}")

    has_bc = any(np.isfinite(r.get("bc_loss", np.array([np.nan]))).any() for rs in curves.values()
                 for r in rs)
    fig = Figure(figsize=(9, 6.0 if has_bc else 3.6))
    FigureCanvasAgg(fig)
    axes = fig.subplots(2 if has_bc else 1, 1, squeeze=False)[:, 0]
    means: list[np.ndarray] = []
    extent = [np.inf, -np.inf]
    for i, (label, runs) in enumerate(curves.items()):
        style = _STYLES[i % len(_STYLES)]
        for ax, key in zip(axes, ("mean_step_reward", "bc_loss")):
            series = [np.asarray(r[key], dtype=float) for r in runs if key in r]
            if not series or not np.isfinite(np.concatenate(series)).any():
                continue
            n = min(len(s) for s in series)
            y = np.stack([s[:n] for s in series])
            logged = np.isfinite(y).any(axis=0)  # e.g. BC loss only in the imitation phase
            y, ep = y[:, logged], np.arange(1, n + 1)[logged]
            if key == "mean_step_reward" and smooth > 1:
                y = np.stack([trailing_mean(row, smooth) for row in y])
            use_iqm = aggregate == "iqm" and len(series) > 1 and bool(np.isfinite(y).all())
            mean, lo, hi = curve_iqm(list(y)) if use_iqm else (np.nanmean(y, axis=0),) * 3
            (line,) = ax.plot(ep, mean, style, lw=1.5, label=f"{label} (n={len(series)})")
            if use_iqm:
                for row in y:
                    ax.plot(ep, row, "-", color=line.get_color(), lw=0.4, alpha=0.45)
            elif len(series) > 1:
                sem = np.nanstd(y, axis=0, ddof=1) / np.sqrt(len(series))
                half = stats.t.ppf(0.975, len(series) - 1) * sem
                lo, hi = mean - half, mean + half
            if len(series) > 1:
                ax.fill_between(ep, lo, hi, color=line.get_color(), alpha=0.2)
            if key == "mean_step_reward":
                means.append(mean)
                drawn = y if use_iqm else np.stack([lo, hi])  # the seeds' lines are drawn too
                extent = [min(extent[0], float(np.nanmin(drawn))), max(extent[1], float(np.nanmax(drawn)))]
    clipped = False
    if means:
        m = np.concatenate(means)
        bottom, top = float(np.nanpercentile(m, 2)), float(np.nanmax(m))
        span = max(top - bottom, 1e-9)
        if extent[0] < bottom - 1.5 * span or extent[1] > top + 1.5 * span:
            axes[0].set_ylim(bottom - 0.5 * span, top + 0.3 * span)
            clipped = True
    several = any(len(r) > 1 for r in curves.values())
    what = f"trailing mean over {smooth} episodes" if smooth > 1 else "per episode"
    axes[0].set_ylabel("mean reward per step")
    central = ("IQM over seeds, 95 % bootstrap interval; each seed a thin line" if aggregate == "iqm"
               else "mean, 95 % interval over seeds")
    axes[0].set_title(f"training reward, {what}" + (f" ({central})" if several else "")
                      + ("; y axis clipped to the mean curves" if clipped else ""), fontsize=10)
    if has_bc:
        axes[1].set_ylabel("BC loss (regression term)")
        axes[1].set_yscale("log")
        axes[1].set_title("behaviour-cloning loss per episode", fontsize=10)
    for ax in axes:
        ax.set_xlabel("episode")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    if title:
        fig.suptitle(title)
    return _finish(fig, path)


def plot_seed_values(
    panels: Mapping[str, Mapping[str, Mapping[str, Sequence[float]]]],
    reference: Mapping[str, Mapping[str, float]], path: str | Path | None = None, title: str = "",
    threshold: Mapping[str, float] | None = None, reference_label: str = "PID",
) -> Figure:
    """One panel per key of ``panels`` (e.g. a channel with its unit): ``panels[p][scenario][label]``
    holds one value per seed. Each seed is a dot; beside the dots, the IQM (a bar) with its 95 %
    bootstrap interval; ``reference[p][scenario]`` (the PID's value) a dashed line over the
    scenario; ``threshold[p]`` (e.g. the divergence limit) a red dotted line. Log y axis where
    every value is positive."""
    from uuvrl.experiments.stats import seed_iqm

    fig = Figure(figsize=(9, 3.2 * len(panels)))
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(panels), 1, squeeze=False)[:, 0]
    for ax, (name, by_scenario) in zip(axes, panels.items()):
        scenarios = list(by_scenario)
        labels = list(dict.fromkeys(lab for sc in scenarios for lab in by_scenario[sc]))
        width = 0.8 / max(1, len(labels))
        positive = True
        for k, lab in enumerate(labels):
            for i, sc in enumerate(scenarios):
                vals = np.asarray(by_scenario[sc].get(lab, []), dtype=float)
                vals = vals[np.isfinite(vals)]
                if vals.size == 0:
                    continue
                positive = positive and bool(np.all(vals > 0))
                x = i + (k - (len(labels) - 1) / 2) * width
                iv = seed_iqm(vals)
                yerr = None if vals.size < 2 else [[iv.iqm - iv.low], [iv.high - iv.iqm]]
                ax.bar(x, iv.iqm, width * 0.9, color=f"C{k}", alpha=0.35, yerr=yerr, capsize=3,
                       label=f"{lab} (IQM, 95 % CI)" if i == 0 else None)
                ax.plot(np.full(vals.size, x), vals, "o", color=f"C{k}", ms=4, mec="k", mew=0.4,
                        label=f"{lab}: each seed" if i == 0 else None)
        for i, sc in enumerate(scenarios):
            ref = reference.get(name, {}).get(sc)
            if ref is not None and np.isfinite(ref):
                ax.hlines(ref, i - 0.45, i + 0.45, colors="k", linestyles="--", lw=1.0,
                          label=reference_label if i == 0 else None)
                positive = positive and ref > 0
        if threshold and name in threshold:
            ax.axhline(threshold[name], color="r", ls=":", lw=1.0,
                       label=f"diverged above {threshold[name]:g}")
        if positive:
            ax.set_yscale("log")
        ax.set_xticks(range(len(scenarios)), scenarios)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(loc="best", fontsize=7, ncol=2)
    if title:
        fig.suptitle(title)
    return _finish(fig, path)
