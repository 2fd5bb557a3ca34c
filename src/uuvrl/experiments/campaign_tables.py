"""A campaign folder's results and the report's tables over seeds.

:class:`CampaignData` reads a ``uuvrl reproduce`` folder (``runs/*/result.json``,
``progress.csv``, ``eval/*/timeseries.csv``); each ``*_table`` function returns the Markdown
lines of one table of ``REPORT.md`` and its numbers for ``tables.json``. Aggregates over seeds
are IQMs with 95 % bootstrap intervals (:mod:`uuvrl.experiments.stats`), every cell followed
by each seed's value; a seed whose depth error on a scenario exceeds :data:`DIVERGED_M` has
diverged (:func:`diverged_seeds`).

The classical baselines other than the paper's PID (``CampaignData.baselines``: tuned PID, LQR,
MPC) are one deterministic run each, so they get a plain value, not an interval: a column each
beside the PID's in the error, usage and settling tables, with their change vs the paper's PID,
and their numbers in :func:`baseline_values`. Every "vs PID" in these tables, and every claim,
is against the paper's PID (``CampaignData.pid``) alone. A campaign without other baselines
gets no baseline columns (and no ``baselines`` in ``tables.json``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uuvrl.experiments.campaign_file import (
    PAPER_BASELINE,
    TASK_SCENARIOS,
    algorithm_label,
    baseline_order,
    report_order,
)
from uuvrl.experiments.metrics import CLAIM_BANDS, channel_settling_time
from uuvrl.experiments.stats import IQMInterval, block_means, convergence_episode, iqm_interval, seed_iqm
from uuvrl.experiments.sweep import RUNS_DIR, collect_results
from uuvrl.experiments.timeseries import read_timeseries

DIVERGED_M = 0.5
"""A seed whose mean depth error on a scenario (its window) exceeds this (m) has diverged."""
UNITS = {"z": "m", "phi": "rad", "theta": "rad"}


def read_progress_csv(path: Path) -> dict[str, np.ndarray]:
    from uuvrl.experiments.plotting import read_progress

    return read_progress(path)


# ---- campaign data ---------------------------------------------------------------------------
@dataclass(frozen=True)
class CampaignData:
    """A campaign folder's results: ``train[task][algo]`` = results sorted by seed, ``pid[task]``
    = the paper's PID, ``baselines[task][spec]`` = every other baseline (``lqr``, ...)."""

    out: Path
    train: Mapping[str, Mapping[str, Sequence[Mapping[str, Any]]]]
    pid: Mapping[str, Mapping[str, Any]]
    failed: Sequence[Mapping[str, Any]]
    baselines: Mapping[str, Mapping[str, Mapping[str, Any]]] = field(default_factory=dict)
    _progress: dict[str, dict[str, np.ndarray]] = field(default_factory=dict, repr=False, compare=False)

    def progress(self, res: Mapping[str, Any]) -> dict[str, np.ndarray]:
        """The run's ``progress.csv`` as columns, read once per report (the tables, figures and
        claims all ask for it)."""
        rid = res["run_id"]
        if rid not in self._progress:
            self._progress[rid] = read_progress_csv(self.out / RUNS_DIR / rid / "progress.csv")
        return self._progress[rid]

    def timeseries(self, res: Mapping[str, Any], scenario: str) -> Path:
        """The run's ``timeseries.csv`` on ``scenario`` (or ``.csv.gz``, as in an export)."""
        path = self.out / RUNS_DIR / res["run_id"] / "eval" / scenario / "timeseries.csv"
        gz = path.with_name(path.name + ".gz")
        return gz if not path.exists() and gz.exists() else path

    def metric(self, task: str, algo: str, scenario: str, get: Callable[[Mapping[str, Any]], float]
               ) -> list[float]:
        """``get(mean metrics)`` of each seed of (task, algo) on ``scenario``."""
        return [_num(get(r["scenarios"][scenario])) for r in self.train.get(task, {}).get(algo, [])
                if scenario in r.get("scenarios", {})]

    def pid_metric(self, task: str, scenario: str, get: Callable[[Mapping[str, Any]], float]) -> float:
        return _run_metric(self.pid.get(task), scenario, get)

    def baseline_metric(self, task: str, spec: str, scenario: str,
                        get: Callable[[Mapping[str, Any]], float]) -> float:
        """``get(metrics)`` of the baseline ``spec`` (not the paper's PID) on ``scenario``."""
        return _run_metric(self.baselines.get(task, {}).get(spec), scenario, get)


def _run_metric(r: Mapping[str, Any] | None, scenario: str,
                get: Callable[[Mapping[str, Any]], float]) -> float:
    if r is None or scenario not in r.get("scenarios", {}):
        return math.nan
    return _num(get(r["scenarios"][scenario]))


def _num(v: Any) -> float:
    return math.nan if v is None else float(v)


def load_campaign(out_dir: str | Path) -> CampaignData:
    out = Path(out_dir)
    train: dict[str, dict[str, list[dict[str, Any]]]] = {}
    pid: dict[str, dict[str, Any]] = {}
    baselines: dict[str, dict[str, dict[str, Any]]] = {}
    failed = []
    for r in collect_results(out):
        if r.get("status") != "ok":
            failed.append(r)
            continue
        params = r.get("params", {})
        if r.get("kind") == "train":
            algo = params.get("algorithm") or r["config"]["algo"]["name"]
            train.setdefault(r["task"], {}).setdefault(algo, []).append(r)
        elif params.get("controller") == PAPER_BASELINE:
            pid[r["task"]] = r
        elif params.get("controller"):
            baselines.setdefault(r["task"], {})[params["controller"]] = r
    for by_algo in train.values():
        for rs in by_algo.values():
            rs.sort(key=lambda r: r["params"].get("seed", 0))
    ordered = {t: {b: by[b] for b in baseline_order(list(by))} for t, by in baselines.items()}
    return CampaignData(out, train, pid, failed, ordered)


def _mae(ch: str) -> Callable[[Mapping[str, Any]], float]:
    return lambda m: m["channels"][ch]["mae_window"]


def _attitude(m: Mapping[str, Any]) -> float:
    return (m["channels"]["phi"]["mae_window"] + m["channels"]["theta"]["mae_window"]) / 2


def _overshoot(ch: str) -> Callable[[Mapping[str, Any]], float]:
    return lambda m: m["channels"][ch]["overshoot"]


def _usage(m: Mapping[str, Any]) -> float:
    return m["thruster_usage_n"]


def _scenarios_of(data: CampaignData, task: str) -> list[str]:
    return list(TASK_SCENARIOS[task])


def _algos(data: CampaignData, task: str) -> list[str]:
    return report_order(list(data.train.get(task, {})))


def _label(algo: str) -> str:
    return algorithm_label(algo)


def _baselines(data: CampaignData, task: str) -> list[str]:
    """The task's baselines besides the paper's PID, in the report's order."""
    return list(data.baselines.get(task, {}))


def _vs(value: float, pid: float) -> float:
    """One run's change vs the PID, ``value / pid - 1`` (NaN where the PID's value is 0 or NaN)."""
    return value / pid - 1 if pid else math.nan


def _baseline_label(data: CampaignData, task: str, spec: str) -> str:
    """A baseline's display name, as its run recorded it (``LQR``; the spec itself without one)."""
    return str(data.baselines[task][spec].get("label") or spec)


def _baseline_labels(data: CampaignData, task: str) -> list[str]:
    return [_baseline_label(data, task, b) for b in _baselines(data, task)]


def _change(value: float, pid: float) -> str:
    """:func:`_vs` as a cell, e.g. ``-97%``."""
    change = _vs(value, pid)
    return f"{change:+.0%}" if math.isfinite(change) else "n/a"


def settling_from_series(path: Path, channel: str, band: float) -> float | None:
    """Settling time (s) of ``channel`` in a stored episode with ``band`` (m or rad), by
    :func:`uuvrl.experiments.metrics.channel_settling_time`."""
    return channel_settling_time(read_timeseries(path), channel, band)


# ---- tables ----------------------------------------------------------------------------------
def reward_blocks_table(data: CampaignData, task: str, block: int) -> tuple[list[str], list[dict[str, Any]]]:
    """Table 3 / 4 analogue: mean reward per step over blocks of ``block`` episodes, per
    algorithm: IQM over seeds with its bootstrap interval, and every seed's value."""
    algos = _algos(data, task)
    per: dict[str, np.ndarray] = {}
    for a in algos:
        curves = [block_means(data.progress(r)["mean_step_reward"], block) for r in data.train[task][a]]
        n = min(len(c) for c in curves)
        per[a] = np.stack([c[:n] for c in curves])
    n_blocks = min((v.shape[1] for v in per.values()), default=0)
    lines = [f"| episodes | {' | '.join(_label(a) for a in algos)} |", "|---" * (len(algos) + 1) + "|"]
    raw = []
    for b in range(n_blocks):
        cells = []
        for a in algos:
            text, iv = _cell(per[a][:, b].tolist(), 4)
            cells.append(text)
            raw.append({"task": task, "algorithm": a, "episodes": [b * block + 1, (b + 1) * block],
                        **iv.to_dict()})
        lines.append(f"| {b * block + 1}-{(b + 1) * block} | {' | '.join(cells)} |")
    return lines, raw


def error_table(data: CampaignData, task: str) -> tuple[list[str], list[dict[str, Any]]]:
    """Tracking error (window MAE) per scenario and channel: PID, each other baseline (its one
    run's error and change vs PID), each algorithm (IQM over seeds, bootstrap interval, every
    seed; depth errors above :data:`DIVERGED_M` in bold) and its change vs PID
    (``err / err_PID - 1`` per seed, IQM and interval)."""
    algos, bases = _algos(data, task), _baselines(data, task)
    lines = ["| scenario | channel | PID | "
             + "".join(f"{n}, vs PID | " for n in _baseline_labels(data, task))
             + " | ".join(f"{_label(a)} | change vs PID" for a in algos) + " |",
             "|---" * (3 + len(bases) + 2 * len(algos)) + "|"]
    raw = []
    for sc in _scenarios_of(data, task):
        chans = _channels(data, task, sc)
        for ch in chans:
            pid = data.pid_metric(task, sc, _mae(ch))
            cells = [f"{pid:.4g} {UNITS[ch]}"]
            for b in bases:
                v = data.baseline_metric(task, b, sc, _mae(ch))
                cells.append(f"{v:.4g} {UNITS[ch]} ({_change(v, pid)})")
            for a in algos:
                vals = data.metric(task, a, sc, _mae(ch))
                text, iv = _cell(vals, 3, UNITS[ch], DIVERGED_M if ch == "z" else None)
                change = seed_iqm([v / pid - 1 for v in vals])
                cells += [text, _pct_iqm(change)]
                raw.append({"task": task, "scenario": sc, "channel": ch, "algorithm": a, "pid": pid,
                            "values": vals, "mae": iv.to_dict(), "change_vs_pid": change.to_dict()})
            lines.append(f"| {sc} | {ch} | {' | '.join(cells)} |")
    return lines, raw


def _channels(data: CampaignData, task: str, scenario: str) -> list[str]:
    r = data.pid.get(task) or next(iter(next(iter(data.train[task].values()))), None)
    if r is None or scenario not in r.get("scenarios", {}):
        return []
    return list(r["scenarios"][scenario]["channels"])


def _pct_iqm(iv: IQMInterval) -> str:
    """A relative change's IQM and interval, e.g. ``+12% [-5%, +340%]``."""
    if iv.n == 0:
        return "n/a"
    return f"{iv.iqm:+.0%}" + (f" [{iv.low:+.0%}, {iv.high:+.0%}]" if iv.n > 1 else "")


def _cell(values: Sequence[float], digits: int = 3, unit: str = "", flag_above: float | None = None
          ) -> tuple[str, IQMInterval]:
    """A table cell: IQM [bootstrap interval] over seeds, then every seed's value in seed order
    (those above ``flag_above`` in bold), and the interval it shows."""
    iv = seed_iqm(values)
    if len(values) < 2:
        return iv.fmt(digits, unit=unit), iv
    each = ", ".join("n/a" if not math.isfinite(v) else f"**{v:.{digits}g}**"
                     if flag_above is not None and v > flag_above else f"{v:.{digits}g}" for v in values)
    return f"{iv.fmt(digits, unit=unit)}<br>seeds: {each}", iv


def _peak(m: Mapping[str, Any]) -> float:
    return m.get("thruster_peak_n", math.nan)  # metrics written before the peak was recorded: n/a


def _peak_text(v: float) -> str:
    return f"{v:.1f}" if math.isfinite(v) else "n/a"


def usage_table(data: CampaignData, task: str) -> tuple[list[str], list[dict[str, Any]]]:
    """Mean sum |F| per scenario (N): PID, each other baseline (its run's usage and change vs
    PID), each algorithm (IQM, interval, every seed) and the change vs PID
    (``usage / usage_PID - 1`` per seed, IQM and interval); then the peak sum |F| of each
    (the PID's, a baseline's, the IQM over seeds and every seed)."""
    algos, bases = _algos(data, task), _baselines(data, task)
    lines = ["| scenario | PID [N] | " + "".join(f"{n} [N], vs PID | " for n in _baseline_labels(data, task))
             + " | ".join(f"{_label(a)} [N] | vs PID | peak [N]" for a in algos) + " |",
             "|---" * (2 + len(bases) + 3 * len(algos)) + "|"]
    raw = []
    for sc in _scenarios_of(data, task):
        pid, pid_peak = data.pid_metric(task, sc, _usage), data.pid_metric(task, sc, _peak)
        cells = [f"{pid:.1f} (peak {_peak_text(pid_peak)})"]
        for b in bases:
            v = data.baseline_metric(task, b, sc, _usage)
            peak = _peak_text(data.baseline_metric(task, b, sc, _peak))
            cells.append(f"{v:.1f} ({_change(v, pid)}; peak {peak})")
        for a in algos:
            vals = data.metric(task, a, sc, _usage)
            text, iv = _cell(vals, 3)
            change = seed_iqm([v / pid - 1 for v in vals])
            peaks = data.metric(task, a, sc, _peak)
            peak_text, peak_iv = _cell(peaks, 3)
            cells += [text, _pct_iqm(change), peak_text if any(map(math.isfinite, peaks)) else "n/a"]
            raw.append({"task": task, "scenario": sc, "algorithm": a, "pid": pid, "values": vals,
                        "usage": iv.to_dict(), "extra_vs_pid": change.to_dict(),
                        "pid_peak": pid_peak, "peak_values": peaks,
                        "peak": peak_iv.to_dict()})
        lines.append(f"| {sc} | {' | '.join(cells)} |")
    return lines, raw


def settling_table(data: CampaignData, task: str) -> tuple[list[str], list[dict[str, Any]]]:
    """Settling time (bands :data:`uuvrl.experiments.metrics.CLAIM_BANDS`; IQM over the seeds
    that settle) and overshoot (IQM over seeds) per scenario and channel, every seed's value;
    the PID's and each other baseline's from their one run."""
    algos, bases = _algos(data, task), _baselines(data, task)
    lines = ["| scenario | channel | PID settling / overshoot | "
             + "".join(f"{n} settling / overshoot | " for n in _baseline_labels(data, task))
             + " | ".join(f"{_label(a)} settling (settled/seeds) / overshoot" for a in algos) + " |",
             "|---" * (3 + len(bases) + len(algos)) + "|"]
    raw = []
    for sc in _scenarios_of(data, task):
        for ch in _channels(data, task, sc):
            band = CLAIM_BANDS[ch]
            pid_ts = _run_settling(data, data.pid.get(task), sc, ch)
            pid_os = data.pid_metric(task, sc, _overshoot(ch))
            cells = [f"{_fmt_s(pid_ts)} / {pid_os:.3g} {UNITS[ch]}"]
            for b in bases:
                b_ts = _run_settling(data, data.baselines[task][b], sc, ch)
                b_os = data.baseline_metric(task, b, sc, _overshoot(ch))
                cells.append(f"{_fmt_s(b_ts)} / {b_os:.3g} {UNITS[ch]}")
            for a in algos:
                rs = data.train[task][a]
                ts = [settling_from_series(data.timeseries(r, sc), ch, band) for r in rs]
                got = [t for t in ts if t is not None]
                os_text, os_ = _cell(data.metric(task, a, sc, _overshoot(ch)), 3, UNITS[ch])
                settled = seed_iqm(got).fmt(3, unit="s") if got else "never"
                each = ", ".join(_fmt_s(t) for t in ts)
                cells.append(f"{settled} ({len(got)}/{len(ts)}) / {os_text}"
                             + (f"<br>settling per seed: {each}" if len(ts) > 1 else ""))
                raw.append({"task": task, "scenario": sc, "channel": ch, "algorithm": a, "band": band,
                            "settling_s": ts, "pid_settling_s": pid_ts, "overshoot": os_.to_dict(),
                            "pid_overshoot": pid_os})
            lines.append(f"| {sc} | {ch} | {' | '.join(cells)} |")
    return lines, raw


def _run_settling(data: CampaignData, r: Mapping[str, Any] | None, scenario: str, channel: str
                  ) -> float | None:
    """Settling time of one run (the PID's, a baseline's) on ``scenario``; None without the run."""
    if r is None:
        return None
    return settling_from_series(data.timeseries(r, scenario), channel, CLAIM_BANDS[channel])


def baseline_values(data: CampaignData, task: str) -> list[dict[str, Any]]:
    """``tables.json``'s numbers of the baselines besides the paper's PID: per scenario and
    baseline, each channel's error, settling time and overshoot, the thruster usage, and the
    error's and usage's change vs the paper's PID (``value / value_PID - 1``)."""
    raw = []
    for b in _baselines(data, task):
        for sc in _scenarios_of(data, task):
            chans = _channels(data, task, sc)
            mae = {ch: data.baseline_metric(task, b, sc, _mae(ch)) for ch in chans}
            usage = data.baseline_metric(task, b, sc, _usage)
            pid_usage = data.pid_metric(task, sc, _usage)
            raw.append({
                "task": task, "scenario": sc, "controller": b, "label": _baseline_label(data, task, b),
                "mae": mae,
                "mae_vs_pid": {ch: _vs(v, data.pid_metric(task, sc, _mae(ch))) for ch, v in mae.items()},
                "settling_s": {ch: _run_settling(data, data.baselines[task][b], sc, ch) for ch in chans},
                "overshoot": {ch: data.baseline_metric(task, b, sc, _overshoot(ch)) for ch in chans},
                "usage": usage, "usage_vs_pid": _vs(usage, pid_usage)})
    return raw


def diverged_seeds(data: CampaignData, task: str, algo: str, scenario: str) -> list[int]:
    """Seeds of (task, algo) whose depth error on ``scenario`` exceeds :data:`DIVERGED_M` (or is
    missing: an episode that has no error cannot vouch for the seed)."""
    out = []
    for i, r in enumerate(data.train.get(task, {}).get(algo, [])):
        if scenario in r.get("scenarios", {}):
            err = _num(_mae("z")(r["scenarios"][scenario]))
            if not err <= DIVERGED_M:
                out.append(int(r["params"].get("seed", i)))
    return out


def divergence_table(data: CampaignData, task: str) -> tuple[list[str], list[dict[str, Any]]]:
    """Per algorithm: the seeds whose depth error exceeds :data:`DIVERGED_M` on each scenario and
    on any, and the depth error / the PID's over all scenarios and seeds (IQM with a 95 %
    stratified-bootstrap interval: seeds resampled within each scenario)."""
    scen = [sc for sc in _scenarios_of(data, task) if _channels(data, task, sc)]
    lines = [f"| algorithm | {' | '.join(scen)} | any scenario | depth error / PID's, all scenarios "
             "(IQM [95 % CI]) |", "|---" * (len(scen) + 3) + "|"]
    raw = []
    for a in _algos(data, task):
        n = len(data.train[task][a])
        per = {sc: diverged_seeds(data, task, a, sc) for sc in scen}
        anyone = sorted(set().union(*per.values()))
        cells = [_seed_list(per[sc], n) for sc in scen] + [_seed_list(anyone, n)]
        ratios = [[v / data.pid_metric(task, sc, _mae("z")) for v in data.metric(task, a, sc, _mae("z"))]
                  for sc in scen]
        ok = bool(ratios) and len({len(r) for r in ratios}) == 1 and np.isfinite(ratios).all()
        m, lo, hi = iqm_interval(np.array(ratios).T) if ok else (math.nan,) * 3
        lines.append(f"| {_label(a)} | {' | '.join(cells)} | {m:.3g} [{lo:.3g}, {hi:.3g}] |")
        raw.append({"task": task, "algorithm": a, "seeds": n, "threshold_m": DIVERGED_M,
                    "diverged": per, "diverged_any": anyone,
                    "depth_vs_pid": {"iqm": m, "low": lo, "high": hi},
                    "depth_vs_pid_values": dict(zip(scen, ratios))})
    return lines, raw


def _seed_list(seeds: Sequence[int], n: int) -> str:
    return f"{len(seeds)}/{n}" + (f" (seed{'s' if len(seeds) > 1 else ''} "
                                  f"{', '.join(map(str, seeds))})" if seeds else "")


def _fmt_s(v: float | None) -> str:
    return "never" if v is None else f"{v:.1f} s"


def convergence_table(data: CampaignData, task: str, window: int, fraction: float = 0.9
                      ) -> tuple[list[str], dict[str, Any]]:
    """Episodes until the smoothed reward reaches ``fraction`` of the way to its final level,
    per algorithm (IQM over seeds, interval, every seed), and the IL-TD3 : TD3 : DDPG ratio of
    the IQMs."""
    algos = _algos(data, task)
    eps: dict[str, list[float]] = {}
    for a in algos:
        eps[a] = [_num(convergence_episode(data.progress(r)["mean_step_reward"], fraction, window))
                  for r in data.train[task][a]]
    ivs = {a: seed_iqm(v) for a, v in eps.items()}
    ref = ivs.get("il-td3")
    ratio = " : ".join(f"{ivs[a].iqm / ref.iqm:.2f}" for a in algos) if ref and ref.iqm > 0 else "n/a"
    lines = ["| algorithm | episodes to 90 % (IQM [95 % CI]) | per seed |", "|---|---|---|"]
    lines += [f"| {_label(a)} | {ivs[a].fmt(3)} | {', '.join(f'{e:.0f}' for e in eps[a])} |" for a in algos]
    lines += ["", f"Ratio {' : '.join(_label(a) for a in algos)} = {ratio} (IQMs; smoothing window "
              f"{window} episodes; a larger number is slower)."]
    return lines, {"task": task, "window": window, "fraction": fraction, "episodes": eps,
                   "iqm": {a: iv.to_dict() for a, iv in ivs.items()}}


# ---- learning milestones and returns ----------------------------------------------------------
HANDOVER_FILE = "handover.json"
"""A run's :func:`uuvrl.learning.validation.handover`, cached (it flies the PID on 20 episodes)."""
HANDOVER_TOLERANCE = 0.10
"""The first RL episodes keep the PID's level when their reward per step is at most this much worse."""


def run_handover(data: CampaignData, res: Mapping[str, Any]) -> dict[str, float] | None:
    """The run's first 20 RL episodes whose actor acts (after any imitation, warm-up or actor
    burn-in) beside the paper PID on the same starts (:func:`uuvrl.learning.validation.handover`
    with ``skip="burn-in"``), read from ``handover.json`` or computed and written there; None
    where the run has no RL episode."""
    from uuvrl.io import read_json, write_json
    from uuvrl.learning.validation import handover

    run = data.out / RUNS_DIR / res["run_id"]
    path = run / HANDOVER_FILE
    if path.exists():
        return dict(read_json(path))
    try:
        h = handover(run, skip="burn-in")
    except ValueError:  # no RL episode (an imitation-only run)
        return None
    write_json(path, h)
    return h


def milestones_table(data: CampaignData, task: str) -> tuple[list[str], list[dict[str, Any]]]:
    """Per algorithm and seed: does learning start from the PID's level (the first 20 RL
    episodes' mean reward per step / the PID's on the same starts; rewards are negative, so 1.1
    is 10 % worse) and how many RL episodes until its validation score first beats the PID
    (:func:`uuvrl.learning.validation.episodes_to_beat_pid`; runs without validation say so)."""
    from uuvrl.learning.validation import VALIDATION_FILE, episodes_to_beat_pid

    lines = ["| algorithm | first 20 RL episodes / PID, reward per step (per seed) | within "
             f"{HANDOVER_TOLERANCE:.0%} | RL episodes until validation beats the PID (per seed) |",
             "|---|---|---|---|"]
    raw = []
    for a in _algos(data, task):
        ratios, beats = [], []
        for r in data.train[task][a]:
            h = run_handover(data, r)
            ratios.append(math.nan if h is None else float(h["ratio"]))
            run = data.out / RUNS_DIR / r["run_id"]
            beats.append("no validation" if not (run / VALIDATION_FILE).exists()
                         else episodes_to_beat_pid(run))
        within = sum(v <= 1 + HANDOVER_TOLERANCE for v in ratios if math.isfinite(v))
        beat_text = ", ".join(b if isinstance(b, str) else "never" if b is None else str(b) for b in beats)
        ratio_text = ", ".join("n/a" if not math.isfinite(v) else f"{v:.3g}" for v in ratios)
        lines.append(f"| {_label(a)} | {ratio_text} | {within}/{len(ratios)} | {beat_text} |")
        raw.append({"task": task, "algorithm": a, "handover_ratio": ratios, "within_tolerance": within,
                    "episodes_to_beat_pid": beats})
    return lines, raw


def _return(m: Mapping[str, Any]) -> float:
    return m["return"]


def return_table(data: CampaignData, task: str) -> tuple[list[str], list[dict[str, Any]]]:
    """Each scenario's return (the task's reward summed over the episode): the PID's, each
    algorithm's IQM [interval] and every seed, and how many seeds earn more than the PID."""
    algos = _algos(data, task)
    lines = ["| scenario | PID | " + " | ".join(f"{_label(a)} | seeds above PID" for a in algos) + " |",
             "|---" * (2 + 2 * len(algos)) + "|"]
    raw = []
    for sc in _scenarios_of(data, task):
        pid = data.pid_metric(task, sc, _return)
        cells = [f"{pid:.4g}"]
        for a in algos:
            vals = data.metric(task, a, sc, _return)
            text, iv = _cell(vals, 4)
            above = sum(v > pid for v in vals if math.isfinite(v))
            cells += [text, f"{above}/{len(vals)}"]
            raw.append({"task": task, "scenario": sc, "algorithm": a, "pid": pid, "values": vals,
                        "return": iv.to_dict(), "seeds_above_pid": above})
        lines.append(f"| {sc} | {' | '.join(cells)} |")
    return lines, raw
