"""Figures, tables and ``REPORT.md`` from stored results only (never retrains).

- :func:`render_sweep_report`: any sweep folder -> ``results.csv`` (re-collected from the run
  folders), ``training.png`` and a ``REPORT.md`` with the grid's metrics grouped over seeds.
- :func:`render_campaign_report`: a ``uuvrl reproduce`` folder -> the paper's figures
  (training reward, each seed a line, IQM with a bootstrap band, and BC loss; every seed's
  tracking error as a dot; responses PID vs IL-TD3 normal / current / fault with thruster
  outputs, depth tracking vs reference), the Table 3 / 4 analogues, tracking error with the
  change vs PID, thruster usage, settling and overshoot, convergence speed, the seeds that
  diverged, and each claim of the paper beside the measured value and a verdict.

The campaign's classical baselines besides the paper's PID (tuned PID, LQR, MPC: ``uuvrl
reproduce --baselines``) are columns beside the PID in the error, usage and settling tables; the
claims, the divergence table and every "vs PID" compare with the paper's PID only, as the paper
does. A campaign that ran the PID alone (as does every folder whose ``campaign.json`` has no
``baselines`` key) gets no baseline columns: the PID-only report.

Aggregates over seeds are IQMs with 95 % stratified-bootstrap intervals
(:mod:`uuvrl.experiments.stats`), each cell followed by every seed's value; only the claims,
set beside the paper's own means, are means with Student-t intervals.

Every number comes from files in the folder (``runs/*/result.json``, ``progress.csv``,
``eval/*/metrics.json`` and ``timeseries.csv``), so ``uuvrl report DIR`` re-renders it all.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import gzip
import json
import math
import shutil
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uuvrl.experiments.campaign_file import CAMPAIGN_FILE, PAPER_BASELINE, settings_of
from uuvrl.experiments.campaign_tables import (
    DIVERGED_M,
    HANDOVER_FILE,
    UNITS,
    CampaignData,
    _algos,
    _attitude,
    _channels,
    _fmt_s,
    _label,
    _mae,
    _overshoot,
    _scenarios_of,
    _usage,
    baseline_values,
    convergence_table,
    divergence_table,
    error_table,
    load_campaign,
    milestones_table,
    read_progress_csv,
    return_table,
    reward_blocks_table,
    settling_from_series,
    settling_table,
    usage_table,
)
from uuvrl.experiments.metrics import CLAIM_BANDS
from uuvrl.experiments.stats import Interval, reduction, smooth, t_interval
from uuvrl.experiments.sweep import (
    RESULT_FILE,
    RUNS_DIR,
    collect_results,
    keeps_earlier_results,
    machine_info,
    read_json,
    result_rows,
    write_json,
    write_rows_csv,
)
from uuvrl.experiments.timeseries import read_timeseries
from uuvrl.io import atomic_write_text
from uuvrl.rollout import EpisodeRecord

NO_OVERSHOOT_M = 0.05
"""An overshoot below this (m) counts as "no overshoot"."""
TRACKING_M = 0.2
"""A mean depth error (10-60 s) below this (m) counts as reaching the target depth."""


# ---- records back from CSV ------------------------------------------------------------------
def record_from_timeseries(path: str | Path, label: str = "") -> EpisodeRecord:
    """An :class:`EpisodeRecord` rebuilt from a ``timeseries.csv`` or ``timeseries.csv.gz``
    (:func:`~uuvrl.experiments.timeseries.read_timeseries`, the format's owner)."""
    return read_timeseries(path, label)


# ---- generic sweep report -------------------------------------------------------------------
def _group_key(row: Mapping[str, Any]) -> tuple[Any, ...]:
    params = dict(row.get("params", {}))
    params.pop("seed", None)
    return (row.get("label"), *sorted((k, json.dumps(v)) for k, v in params.items()))


def render_sweep_report(out_dir: str | Path) -> Path:
    """``results.csv``, ``training.png`` and ``REPORT.md`` for any sweep folder. A folder whose
    runs have all failed but that holds an earlier report keeps it, and its ``results.csv``, as
    they were (:func:`~uuvrl.experiments.sweep.keeps_earlier_results`)."""
    from uuvrl.experiments.plotting import plot_training

    out = Path(out_dir)
    path = out / "REPORT.md"
    results = collect_results(out)
    keep = keeps_earlier_results(out, results)
    if keep and path.exists():
        return path
    if not keep:
        write_rows_csv(out / "results.csv", result_rows(results))
    ok = [r for r in results if r.get("status") == "ok"]
    failed = [r for r in results if r.get("status") != "ok"]
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in ok:
        groups.setdefault(_group_key(r), []).append(r)
    curves: dict[str, list[dict[str, np.ndarray]]] = {}
    for key, rs in groups.items():
        name = " ".join([str(key[0])] + [f"{k}={json.loads(v)}" for k, v in key[1:]
                                        if k not in ("task", "algorithm", "controller")])
        for r in rs:
            p = out / RUNS_DIR / r["run_id"] / "progress.csv"
            if r.get("kind") == "train" and p.exists():
                curves.setdefault(name, []).append(read_progress_csv(p))
    lines = [f"# Sweep report: {out.name}", "",
             f"{len(results)} runs: {len(ok)} ok, {len(failed)} failed. Rendered "
             f"{_dt.datetime.now(_dt.timezone.utc):%Y-%m-%d %H:%M} UTC by uuvrl {machine_info()['uuvrl']}.",
             "", "Every run's numbers: `results.csv` (one row per run and scenario, config fields as "
             "columns) and `runs/RUN_ID/` (result.json, progress.csv, eval/SCENARIO/).", ""]
    if failed:
        lines += ["## Failed runs", "", "| run | error |", "|---|---|"]
        lines += [f"| {r['run_id']} | {str(r.get('error', '')).replace('|', '/')} |" for r in failed]
        lines.append("")
    if len(curves) > 0:
        shown = dict(list(curves.items())[:8])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            plot_training(shown, out / "training.png", "training reward per episode")
        lines += ["## Training", "", "![training](training.png)", ""]
    lines += ["## Results (mean ± 95 % t-interval over seeds)", "",
              "| group | seeds | scenario | return | usage [N] | channel MAE (window) | final train reward |",
              "|---|---|---|---|---|---|---|"]
    for key, rs in groups.items():
        name = " ".join([str(key[0])] + [f"{k}={json.loads(v)}" for k, v in key[1:]])
        scen = rs[0].get("scenarios") or {}
        final = t_interval([r["train"]["final_reward"] for r in rs if r.get("train")])
        for sc in scen or [""]:
            ms = [r["scenarios"][sc] for r in rs if sc in (r.get("scenarios") or {})]
            if not ms:
                lines.append(f"| {name} | {len(rs)} | - | - | - | - | {final.fmt()} |")
                continue
            chans = ", ".join(f"{ch} {t_interval([m['channels'][ch]['mae_window'] for m in ms]).fmt()}"
                              for ch in ms[0]["channels"])
            lines.append(f"| {name} | {len(rs)} | {sc} | {t_interval([m['return'] for m in ms]).fmt(4)} | "
                         f"{t_interval([m['thruster_usage_n'] for m in ms]).fmt()} | {chans} | "
                         f"{final.fmt() if final.n else '-'} |")
    if (out / "search.json").exists():
        s = read_json(out / "search.json")
        lines += ["", f"## Search: {s['metric']} ({s['mode']}), mean over seeds", "",
                  "| trial | objective | seeds | point |", "|---|---|---|---|"]
        for t in s["trials"]:
            point = ", ".join(f"{k}={v}" for k, v in t.items()
                              if k not in ("trial", "objective", "n_seeds", "seeds", "run_ids", "error"))
            err = f" (failed: {t['error']})" if t.get("error") else ""
            lines.append(f"| {t['trial']} | {t['objective']:.4g} | {t['n_seeds']} | {point}{err} |")
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


def _pct(iv: Interval) -> str:
    """A per-seed reduction's mean ± t as a change in error (for the claims)."""
    if math.isnan(iv.mean):
        return "n/a"
    if iv.n < 2:
        return f"{-iv.mean:+.0%}"
    return f"{-iv.mean:+.0%} ± {iv.half_width:.0%}"


# ---- claims ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Claim:
    """One claim of the paper beside what this campaign measured."""

    claim: str
    paper: str
    measured: str
    verdict: str
    """``reproduced``, ``partly``, ``not`` or ``n/a`` (not measured in this campaign)."""
    reason: str = ""
    """The rule behind the verdict."""
    why: str = ""
    """Where it differs: what the measurement shows instead (empty when reproduced)."""


def _verdict(ok: bool, partly: bool) -> str:
    return "reproduced" if ok else "partly" if partly else "not"


def _why_reduction(red: Interval, target: float) -> str:
    if red.mean >= target - 0.1:
        return ""
    if red.mean <= 0:
        return f"IL-TD3's error is {1 - red.mean:.2g}x the PID's"
    return f"less than the paper's -{target:.0%}"


def _why_fault(fault: Interval, normal: Interval, near: bool, limit: float) -> str:
    if near and fault.mean <= limit:
        return ""
    if not near:
        return f"fault error {fault.mean:.2g} is far from normal {normal.mean:.2g}"
    return f"close to normal, but normal itself is {normal.mean:.2g} m"


def _why_started_high(data: CampaignData, task: str, window: int) -> str:
    """The convergence metric's blind spot, stated where it applies: each curve is counted from
    its own start, and IL-TD3's first episodes are the PID's (imitation phase). Says when the
    other algorithms first reach that starting level (smoothed, mean over seeds)."""
    il = [data.progress(r)["mean_step_reward"] for r in data.train[task].get("il-td3", [])]
    il = [y for y in il if len(y) >= window]
    if not il:
        return ""
    start = float(np.mean([np.mean(y[:window]) for y in il]))
    parts = []
    for algo in _algos(data, task):
        if algo == "il-td3":
            continue
        eps = []
        for r in data.train[task][algo]:
            y = data.progress(r)["mean_step_reward"]
            if np.mean(y[:window]) >= start:
                return ""  # it started as high: no blind spot
            hit = np.flatnonzero(smooth(y, window) >= start)
            eps.append(float(hit[0] + 1) if hit.size else math.nan)
        reached = [e for e in eps if math.isfinite(e)]
        parts.append(f"{_label(algo)} first reaches it at episode {np.mean(reached):.0f} "
                     f"({len(reached)}/{len(eps)} seeds)" if reached else f"{_label(algo)} never does")
    return (f"; each curve counts from its own start, and IL-TD3 starts at the PID's level "
            f"({start:.3g} per step in the imitation phase): " + ", ".join(parts))


def paper_claims(data: CampaignData, window: int) -> list[Claim]:
    """The paper's claims (PAPER_NOTES) with our numbers and a verdict each."""
    out: list[Claim] = []
    il = "il-td3"
    if "task1" in data.train and il in data.train["task1"]:
        rs = data.train["task1"][il]
        pid_r = data.pid.get("task1")
        ts = [settling_from_series(data.timeseries(r, "task1-normal"), "z", CLAIM_BANDS["z"]) for r in rs]
        got = [t for t in ts if t is not None]
        pid_ts = (settling_from_series(data.timeseries(pid_r, "task1-normal"), "z", CLAIM_BANDS["z"])
                  if pid_r else None)
        iv = t_interval(got)
        ok = bool(got) and len(got) == len(ts) and iv.mean <= 15
        partly = bool(got) and (pid_ts is None or iv.mean < pid_ts)
        why = ("" if ok else f"{len(ts) - len(got)} of {len(ts)} seeds never settle in the band"
               if len(got) < len(ts) else f"settles after {iv.mean:.0f} s")
        out.append(Claim("IL-TD3 settles depth faster than PID (task 1, normal)",
                         "12 s vs 25 s", f"{iv.fmt(3, unit='s') if got else 'never'} "
                         f"({len(got)}/{len(ts)} seeds settle) vs PID {_fmt_s(pid_ts)}",
                         _verdict(ok, partly), f"settling band {CLAIM_BANDS['z']} m, mean <= 15 s", why))
        pid_os = data.pid_metric("task1", "task1-normal", _overshoot("z"))
        out.append(Claim("PID depth overshoot (task 1, normal)", "0.3 m", f"{pid_os:.3g} m",
                         _verdict(abs(pid_os - 0.3) <= 0.1, abs(pid_os - 0.3) <= 0.3), "±0.1 m tolerance",
                         "" if abs(pid_os - 0.3) <= 0.1 else f"{pid_os - 0.3:+.2f} m from the paper's "
                         "(the PID output reading: docs/pid.md)"))
        os_ = t_interval(data.metric("task1", il, "task1-normal", _overshoot("z")))
        err = t_interval(data.metric("task1", il, "task1-normal", _mae("z")))
        tracks = err.mean < TRACKING_M
        out.append(Claim("IL-TD3 has no depth overshoot (task 1, normal)", "none",
                         f"{os_.fmt(3, unit='m')} (depth error 10-60 s {err.fmt(3, unit='m')})",
                         _verdict(os_.mean < NO_OVERSHOOT_M and tracks, os_.mean < pid_os and tracks),
                         f"'none' read as < {NO_OVERSHOOT_M} m, and only if the depth is reached "
                         f"(error < {TRACKING_M} m)",
                         "" if os_.mean < NO_OVERSHOOT_M and tracks else
                         f"IL-TD3 does not hold 5 m (mean error {err.mean:.2f} m)" if not tracks
                         else f"overshoots {os_.mean:.2f} m"))
        for what, get, target in (("depth", _mae("z"), 0.75),
                                  ("attitude (mean of roll, pitch)", _attitude, 0.5)):
            pid = data.pid_metric("task1", "task1-current", get)
            vals = data.metric("task1", il, "task1-current", get)
            red = t_interval([reduction(v, pid) for v in vals])
            out.append(Claim(f"IL-TD3 {what} error under current vs PID (task 1)", f"-{target:.0%}",
                             f"{_pct(red)} (IL-TD3 {t_interval(vals).fmt(3)}, PID {pid:.3g})",
                             _verdict(red.mean >= target - 0.1, red.mean > 0),
                             "window 10-60 s; reduction = 1 - err / err_PID per seed",
                             _why_reduction(red, target)))
        normal = t_interval(data.metric("task1", il, "task1-normal", _mae("z")))
        fault = t_interval(data.metric("task1", il, "task1-fault", _mae("z")))
        pid_f = data.pid_metric("task1", "task1-fault", _mae("z"))
        near = fault.mean <= 1.5 * normal.mean + 0.05
        out.append(Claim("IL-TD3 with thruster 4 at 50 % stays close to normal (task 1)",
                         "~0.1 m, ~0.1 rad", f"depth {fault.fmt(3, unit='m')} (normal {normal.fmt(3)}, "
                         f"PID {pid_f:.3g})",
                         _verdict(near and fault.mean <= 0.2, fault.mean <= 0.4),
                         "close = within 1.5x normal + 0.05 m and <= 2x the paper's 0.1 m",
                         _why_fault(fault, normal, near, 0.2)))
    if "task2" in data.train and il in data.train["task2"]:
        pid = data.pid_metric("task2", "task2-current", _mae("z"))
        vals = data.metric("task2", il, "task2-current", _mae("z"))
        red = t_interval([reduction(v, pid) for v in vals])
        out.append(Claim("IL-TD3 depth tracking error under current vs PID (task 2)", "-70 %",
                         f"{_pct(red)} (IL-TD3 {t_interval(vals).fmt(3)} m, PID {pid:.3g} m)",
                         _verdict(red.mean >= 0.6, red.mean > 0), "whole 300 s run",
                         _why_reduction(red, 0.7)))
        normal = t_interval(data.metric("task2", il, "task2-normal", _mae("z")))
        fault = t_interval(data.metric("task2", il, "task2-fault", _mae("z")))
        pid_f = data.pid_metric("task2", "task2-fault", _mae("z"))
        near = fault.mean <= 1.5 * normal.mean + 0.05
        out.append(Claim("IL-TD3 with thruster 4 dead stays close to normal (task 2)", "~0.15 m",
                         f"{fault.fmt(3, unit='m')} (normal {normal.fmt(3)}, PID {pid_f:.3g})",
                         _verdict(near and fault.mean <= 0.3, fault.mean <= 0.6),
                         "close = within 1.5x normal + 0.05 m and <= 2x the paper's 0.15 m",
                         _why_fault(fault, normal, near, 0.3)))
    for task in ("task1", "task2"):
        algos = _algos(data, task)
        if il not in algos or len(algos) < 2:
            continue
        _, conv = convergence_table(data, task, window)
        m = {a: t_interval(conv["episodes"][a]).mean for a in algos}  # means, as the paper's
        ratios = {a: m[a] / m[il] for a in algos if a != il and m[il] > 0}
        text = ", ".join(f"{_label(a)} / IL-TD3 = {r:.2f}" for a, r in ratios.items())
        worst = min(ratios.values(), default=math.nan)
        why = ("" if worst >= 1.5 else "IL-TD3 gets there no sooner than "
               + ", ".join(_label(a) for a, r in ratios.items() if r <= 1.0) if worst <= 1.0
               else "faster, but by less than 1.5x")
        if worst < 1.5:
            why += _why_started_high(data, task, window)
        out.append(Claim(f"IL-TD3 converges about 2x faster than TD3 and DDPG ({task})", "2x",
                         text or "n/a", _verdict(worst >= 1.5, worst > 1.0),
                         "episodes to 90 % of the way to the final smoothed reward", why))
    if "task1" in data.train and il in data.train["task1"]:
        pid = data.pid_metric("task1", "task1-normal", _usage)
        vals = data.metric("task1", il, "task1-normal", _usage)
        extra = t_interval([v / pid - 1 for v in vals])
        out.append(Claim("IL-TD3 uses about 50 % more thrust than PID (task 1, normal)", "+50 %",
                         f"{extra.mean:+.0%}" + (f" ± {extra.half_width:.0%}" if extra.n > 1 else ""),
                         _verdict(0.25 <= extra.mean <= 0.75, extra.mean > 0), "mean Σ|F| over the run",
                         "" if 0.25 <= extra.mean <= 0.75 else "IL-TD3 uses less thrust than the PID"
                         if extra.mean <= 0 else "IL-TD3 uses far more thrust than the paper's"))
    return out


# ---- figures and the campaign report -----------------------------------------------------------
def _response_figures(data: CampaignData, task: str) -> list[str]:
    from uuvrl.experiments.plotting import plot_episodes

    names = []
    il = data.train.get(task, {}).get("il-td3", [])
    pid = data.pid.get(task)
    for sc in _scenarios_of(data, task):
        recs = []
        if pid is not None and data.timeseries(pid, sc).exists():
            recs.append(record_from_timeseries(data.timeseries(pid, sc), "PID"))
        if il and data.timeseries(il[0], sc).exists():
            recs.append(record_from_timeseries(data.timeseries(il[0], sc),
                                               f"IL-TD3 (seed {il[0]['params'].get('seed', 0)})"))
        if not recs:
            continue
        fname = f"response_{sc}.png"
        what = "depth tracking vs reference" if task == "task2" else "depth, roll, pitch"
        plot_episodes(recs, data.out / fname, f"{sc}: {what}, {' vs '.join(r.label for r in recs)}")
        names.append(fname)
    return names


def _seed_error_figure(data: CampaignData, task: str) -> str:
    """``errors_TASK.png``: every seed's tracking error per scenario and channel (dots), the IQM
    with its interval, the PID's error and the divergence limit (depth)."""
    from uuvrl.experiments.plotting import plot_seed_values

    panels: dict[str, dict[str, dict[str, list[float]]]] = {}
    refs: dict[str, dict[str, float]] = {}
    for sc in _scenarios_of(data, task):
        for ch in _channels(data, task, sc):
            name = f"{ch} error [{UNITS[ch]}]"
            panels.setdefault(name, {})[sc] = {_label(a): data.metric(task, a, sc, _mae(ch))
                                               for a in _algos(data, task)}
            refs.setdefault(name, {})[sc] = data.pid_metric(task, sc, _mae(ch))
    fname = f"errors_{task}.png"
    plot_seed_values(panels, refs, data.out / fname, f"{task}: tracking error per seed (window MAE)",
                     threshold={f"z error [{UNITS['z']}]": DIVERGED_M})
    return fname


def render_campaign_report(out_dir: str | Path) -> Path:
    """Figures, tables, ``claims.json``, ``tables.json`` and ``REPORT.md`` of a reproduce folder."""
    from uuvrl.experiments.plotting import plot_training

    out = Path(out_dir)
    settings, command = settings_of(out)
    data = load_campaign(out)
    write_rows_csv(out / "results.csv", result_rows(collect_results(out)))
    summary = read_json(out / "summary.json") if (out / "summary.json").exists() else {}
    episodes = {t: min((len(data.progress(r)["mean_step_reward"]) for rs in by.values() for r in rs),
                       default=0) for t, by in data.train.items()}
    shortest = min(episodes.values(), default=12)
    window = 10 if shortest >= 60 else max(2, shortest // 6)
    others = [f"`{b}`" for b in settings.baselines if b != PAPER_BASELINE]
    n_other = sum(len(by) for by in data.baselines.values())
    lines = ["# Reproduction report: IL-TD3 vs TD3, DDPG and PID", ""]
    if settings.quick:
        lines += ["> **Quick run** (`--quick`: tiny episodes, networks and run lengths). Its numbers test "
                  "the pipeline; they say nothing about the paper. Run without `--quick` for the "
                  "real campaign.", ""]
    mi = summary.get("machine") or machine_info()
    lines += [f"- command: `{command}`", f"- uuvrl {mi.get('uuvrl')}, torch {mi.get('torch')}, "
              f"numpy {mi.get('numpy')}, Python {mi.get('python')}",
              f"- machine: {mi.get('host')}, {mi.get('platform')}, {mi.get('cpus')} CPUs",
              f"- rendered {_dt.datetime.now(_dt.timezone.utc):%Y-%m-%d %H:%M} UTC; campaign wall time "
              f"{summary.get('wall_s', math.nan):.0f} s (last invocation, {summary.get('backend', '?')} "
              f"backend)",
              *(["- changed from the presets for every run: "
                 + ", ".join(f"`{k}={v}`" for k, v in settings.overrides)] if settings.overrides else []),
              f"- seeds per algorithm: {settings.seeds}; tasks: {', '.join(settings.tasks)}; episodes: "
              + ", ".join(f"{t} {n}" for t, n in episodes.items()),
              *([f"- classical baselines beside the paper's PID: {', '.join(others)} (docs/baselines.md); "
                 "the claims compare with the paper's PID only"] if others else []),
              f"- runs: {sum(len(rs) for by in data.train.values() for rs in by.values())} training + "
              f"{len(data.pid)} PID"
              + (f" + {n_other} other baseline" if n_other else "")
              + f" ok, {len(data.failed)} failed", ""]
    if data.failed:
        lines += ["**Failed runs** (rerun the same command to retry them):", ""]
        lines += [f"- {r['run_id']}: {r.get('error')}" for r in data.failed]
        lines.append("")
    claims = paper_claims(data, window)
    if settings.quick:
        claims = [c if c.verdict == "reproduced" else dataclasses.replace(
            c, why=f"{c.why}; quick run: barely trained" if c.why else "quick run: barely trained")
            for c in claims]
    lines += ["## The paper's claims", "",
              "Means with Student-t 95 % intervals over seeds, as the paper reports means; every "
              "other table gives IQMs with bootstrap intervals and each seed's value.", "",
              "| claim | paper | measured (mean ± 95 % over seeds) | verdict | rule | where it differs |",
              "|---|---|---|---|---|---|"]
    lines += [f"| {c.claim} | {c.paper} | {c.measured} | **{c.verdict}** | {c.reason} | {c.why} |"
              for c in claims]
    lines.append("")
    tables: dict[str, Any] = {}
    diverged: dict[str, Any] = {}
    d_lines: list[str] = []
    for task in settings.tasks:
        if task in data.train:
            t_lines, diverged[task] = divergence_table(data, task)
            d_lines += [f"**{task}**", "", *t_lines, ""]
    if d_lines:
        lines += [f"## Diverged seeds (depth error > {DIVERGED_M} m on a scenario)", "",
                  "Seeds whose mean depth error over the scenario's window exceeds "
                  f"{DIVERGED_M} m, per algorithm, and each algorithm's depth error relative to the "
                  "PID's over all of the task's scenarios and seeds.", "", *d_lines]
    for task in settings.tasks:
        if task not in data.train:
            continue
        n_ep = episodes[task]
        paper_block = 30 if task == "task1" else 20
        block = paper_block if n_ep >= 2 * paper_block else max(1, n_ep // 4)
        curves = {_label(a): [data.progress(r) for r in data.train[task][a]] for a in _algos(data, task)}
        fig = f"training_{task}.png"
        with warnings.catch_warnings():  # BC loss is NaN after the imitation phase
            warnings.simplefilter("ignore", RuntimeWarning)
            plot_training(curves, out / fig, f"{task}: training ({settings.seeds} seeds, IQM and "
                          "95 % bootstrap band)", smooth=window, aggregate="iqm")
        lines += [f"## {task}", "", f"![training {task}]({fig})", "",
                  f"Top: mean reward per step of each training episode, trailing mean over {window} "
                  "episodes, each seed a thin line, the IQM over seeds with its 95 % bootstrap band "
                  "(Fig. 6 / 16 analogue); bottom: "
                  "the IL-TD3 behaviour-cloning loss during imitation (Fig. 5 / 15 analogue).", ""]
        t_lines, t_raw = reward_blocks_table(data, task, block)
        table_no = 3 if task == "task1" else 4
        lines += [f"### Mean reward per step per {block} episodes (Table {table_no} analogue)",
                  "", *t_lines, ""]
        e_lines, e_raw = error_table(data, task)
        err_fig = _seed_error_figure(data, task)
        lines += ["### Tracking error (mean |e| over the scenario window) and change vs PID", "",
                  f"![tracking error per seed, {task}]({err_fig})", "",
                  "IQM over seeds [95 % bootstrap interval], then every seed's value (seed order; depth "
                  f"errors above {DIVERGED_M} m in bold). Change vs PID: err / err_PID - 1 per seed, "
                  "IQM [interval]."
                  + (" The other baselines are one run each: their error, and its change vs the "
                     "paper's PID in parentheses." if data.baselines.get(task) else ""),
                  "", *e_lines, ""]
        u_lines, u_raw = usage_table(data, task)
        lines += ["### Thruster usage (Σ|F| per step: mean over the episode, and its peak)", "",
                  *u_lines, ""]
        r_lines, r_raw = return_table(data, task)
        lines += ["### Return (the task's reward summed over the episode; higher is better)", "",
                  *r_lines, ""]
        m_lines, m_raw = milestones_table(data, task)
        lines += ["### Learning milestones", "",
                  "Does learning start from the PID's level, and when does it pass it? First: the "
                  "mean reward per step of each seed's first 20 RL episodes whose actor acts "
                  "(after any imitation, warm-up or actor burn-in phase, in which the PID or an "
                  "untrained actor drives) divided by the paper PID's on the very same episodes (rewards "
                  "are negative: 1.1 is 10 % worse, below 1 better). Then the RL episodes until the "
                  "validation score (train.validate_every, docs/learning.md) first beats the PID's.",
                  "", *m_lines, ""]
        s_lines, s_raw = settling_table(data, task)
        lines += [f"### Settling time (bands {CLAIM_BANDS['z']} m, {CLAIM_BANDS['phi']} rad) and "
                  "overshoot", "", *s_lines, ""]
        c_lines, c_raw = convergence_table(data, task, window)
        lines += ["### Convergence speed", "", *c_lines, ""]
        figs = _response_figures(data, task)
        lines += ["### Responses (PID vs IL-TD3, first seed; applied thrust per thruster below)", ""]
        lines += [f"![{f}]({f})" for f in figs]
        lines.append("")
        tables[task] = {"reward_blocks": t_raw, "errors": e_raw, "usage": u_raw, "returns": r_raw,
                        "milestones": m_raw, "settling": s_raw,
                        "convergence": c_raw, "block": block, "diverged": diverged[task]}
        if data.baselines.get(task):
            tables[task]["baselines"] = baseline_values(data, task)
    lines += ["## Raw results", "",
              "- `results.csv`: one row per run and scenario, every config field as a column;",
              "- `runs/RUN_ID/`: `config.yaml`, `progress.csv` (per episode), `result.json`, "
              "`eval/SCENARIO/metrics.json` and `timeseries.csv` (per step), the policy files;",
              "- `tables.json`, `claims.json`: every number above with its per-seed values.",
              "", f"Re-render with `uuvrl report {out}`; resume or extend with the command above."]
    write_json(out / "claims.json", [c.__dict__ for c in claims])
    write_json(out / "tables.json", tables)
    path = out / "REPORT.md"
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


EXPORT_TOP = ("REPORT.md", "campaign.json", "claims.json", "tables.json", "summary.json", "specs.json",
              "results.csv")
EXPORT_RUN = ("result.json", "config.yaml", "progress.csv",
              "validation.csv",  # uuvrl.learning.validation.VALIDATION_FILE (not imported: torch)
              HANDOVER_FILE)
EXPORT_POLICY = ("actor.onnx", "actor.safetensors", "policy.json")


def export_campaign(out_dir: str | Path, dest: str | Path, policies: Sequence[str] | None = None) -> Path:
    """Copy what a reproduce folder's report is made of into ``dest`` (for committing): the top-level
    tables and figures, each run's ``result.json``, ``config.yaml``, ``progress.csv``,
    ``validation.csv`` and ``handover.json``, evaluation ``metrics.json`` and gzipped
    ``timeseries.csv.gz``, and the policy files (ONNX, safetensors, policy.json) of every trained
    run, or of those whose algorithm is in ``policies``; no checkpoints, TensorBoard logs or worker
    files. The report is then rendered again in ``dest``, so ``uuvrl report DEST`` works on the copy."""
    src, dst = Path(out_dir), Path(dest)
    if src.resolve() == dst.resolve():
        raise ValueError(f"--export {dest}: choose a folder other than the campaign folder")
    load_campaign(src)  # a clear error if src is not a campaign folder
    dst.mkdir(parents=True, exist_ok=True)
    for name in EXPORT_TOP:
        if (src / name).exists():
            shutil.copy2(src / name, dst / name)
    for png in src.glob("*.png"):
        shutil.copy2(png, dst / png.name)
    for r in collect_results(src):
        rsrc, rdst = src / RUNS_DIR / r["run_id"], dst / RUNS_DIR / r["run_id"]
        rdst.mkdir(parents=True, exist_ok=True)
        algo = (r.get("params") or {}).get("algorithm")
        keep = r.get("kind") == "train" and (policies is None or algo in policies)
        for name in (*EXPORT_RUN, *(EXPORT_POLICY if keep else ())):
            if (rsrc / name).exists():
                shutil.copy2(rsrc / name, rdst / name)
        for sdir in sorted(p for p in (rsrc / "eval").glob("*") if p.is_dir()):
            (rdst / "eval" / sdir.name).mkdir(parents=True, exist_ok=True)
            shutil.copy2(sdir / "metrics.json", rdst / "eval" / sdir.name / "metrics.json")
            ts, gz = sdir / "timeseries.csv", rdst / "eval" / sdir.name / "timeseries.csv.gz"
            if ts.exists():
                with ts.open("rb") as fin, gzip.GzipFile(gz, "wb", compresslevel=9, mtime=0) as fout:
                    shutil.copyfileobj(fin, fout)
            elif (sdir / gz.name).exists():  # the source is itself an export
                shutil.copy2(sdir / gz.name, gz)
    return render_campaign_report(dst)


def render_report(out_dir: str | Path) -> Path:
    """A reproduce folder's campaign report, or any sweep folder's report."""
    out = Path(out_dir)
    if not (out / RUNS_DIR).is_dir() and not (out / CAMPAIGN_FILE).exists():
        raise FileNotFoundError(f"{out} is not a sweep or reproduce folder (no {RUNS_DIR}/ inside)")
    if (out / CAMPAIGN_FILE).exists():
        return render_campaign_report(out)
    return render_sweep_report(out)


__all__ = ["RESULT_FILE", "Claim", "export_campaign", "record_from_timeseries", "render_campaign_report",
           "render_report", "render_sweep_report"]
