"""Which reward reading reproduces more of the paper? (issue 17, item 3)

Reads two exported campaigns (``uuvrl report OUT --export DEST``) that differ only in the
task's ``thrust_unit`` and writes, as markdown, (1) every claim of the paper with each
campaign's measurement and verdict, and a score per campaign (reproduced 1, partly 1/2, not
0), (2) the depth error 10-60 s and the thruster usage of each controller on each paper
scenario, the interquartile mean over seeds with every seed's value, and (3) per campaign, the
(learner, scenario) cells where its depth error IQM is the lower one and its (run, scenario)
depth errors above 0.5 m (the report's divergence flag), and the ratio of the learners' thrust.

Usage: compare.py LABEL_A DIR_A LABEL_B DIR_B [OUT.md]
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
from scipy import stats

POINTS = {"reproduced": 1.0, "partly": 0.5, "not": 0.0}
DIVERGED_M = 0.5  # the report's flag for a diverged (run, scenario)


def claims(folder: Path) -> list[dict[str, str]]:
    return json.loads((folder / "claims.json").read_text())


def per_run(folder: Path, column: str) -> dict[tuple[str, str], list[float]]:
    """(label, scenario) -> ``column`` of results.csv per run, in seed order."""
    out: dict[tuple[str, str], list[tuple[int, float]]] = {}
    with (folder / "results.csv").open(newline="") as f:
        for row in csv.DictReader(f):
            if row["status"] != "ok" or not row[column]:
                continue
            seed = int(row["seed"]) if row["seed"] else 0
            out.setdefault((row["label"], row["scenario"]), []).append((seed, float(row[column])))
    return {k: [v for _, v in sorted(vals)] for k, vals in out.items()}


def iqm(values: list[float]) -> float:
    return float(stats.trim_mean(values, 0.25))


def render(label_a: str, a: Path, label_b: str, b: Path) -> str:
    ca, cb = claims(a), claims(b)
    if [c["claim"] for c in ca] != [c["claim"] for c in cb]:
        raise SystemExit(f"{a} and {b} do not list the same claims")
    lines = [f"| claim | paper | {label_a} | {label_b} |", "|---|---|---|---|"]
    for x, y in zip(ca, cb):
        lines.append(f"| {x['claim']} | {x['paper']} | {x['measured']} (**{x['verdict']}**) "
                     f"| {y['measured']} (**{y['verdict']}**) |")
    score_a = sum(POINTS[c["verdict"]] for c in ca)
    score_b = sum(POINTS[c["verdict"]] for c in cb)
    lines.append(f"| **score** (reproduced 1, partly 1/2) | | **{score_a:g} of {len(ca)}** "
                 f"| **{score_b:g} of {len(cb)}** |")
    series = {column: (per_run(a, column), per_run(b, column))
              for column in ("z.mae_window", "thruster_usage_n")}
    for column, title, unit, digits in (("z.mae_window", "Depth error 10-60 s", "m", 3),
                                        ("thruster_usage_n", "Thruster usage (mean sum |F|)", "N", 1)):
        ea, eb = series[column]
        lines += ["", f"{title} [{unit}]: IQM over seeds (every seed).", "",
                  f"| controller | scenario | {label_a} | {label_b} |", "|---|---|---|---|"]
        for key in sorted(set(ea) | set(eb), key=lambda k: (k[1], k[0])):
            cells = [f"{iqm(e[key]):.{digits}f} ({', '.join(f'{v:.{min(digits, 2)}f}' for v in e[key])})"
                     if key in e else "-" for e in (ea, eb)]
            lines.append(f"| {key[0]} | {key[1]} | {cells[0]} | {cells[1]} |")
    ea, eb = series["z.mae_window"]
    cells = [k for k in sorted(set(ea) & set(eb)) if k[0] != "PID"]
    lower_a = sum(iqm(ea[k]) < iqm(eb[k]) for k in cells)
    lines += ["", "| learners' depth error 10-60 s | " + f"{label_a} | {label_b} |", "|---|---|---|",
              f"| (learner, scenario) cells with the lower IQM | {lower_a} of {len(cells)} "
              f"| {len(cells) - lower_a} of {len(cells)} |"]
    for label in dict.fromkeys(k[0] for k in cells):
        for task in dict.fromkeys(k[1].split("-")[0] for k in cells):
            mine = [k for k in cells if k[0] == label and k[1].startswith(task + "-")]
            over = [sum(v > DIVERGED_M for k in mine for v in e[k]) for e in (ea, eb)]
            n = sum(len(ea[k]) for k in mine)
            lines.append(f"| {label} {task}: runs x scenarios above {DIVERGED_M} m | {over[0]} of {n} "
                         f"| {over[1]} of {sum(len(eb[k]) for k in mine)} |")
    ta, tb = series["thruster_usage_n"]
    ratios = sorted(iqm(tb[k]) / iqm(ta[k]) for k in cells if k in ta and k in tb)
    if ratios:
        lines.append(f"| learners' thrust IQM, {label_b} / {label_a} over the cells: min, median, max "
                     f"| | {ratios[0]:.2f}, {float(np.median(ratios)):.2f}, {ratios[-1]:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> None:
    if len(argv) not in (4, 5):
        raise SystemExit(__doc__)
    text = render(argv[0], Path(argv[1]), argv[2], Path(argv[3]))
    if len(argv) == 5:
        Path(argv[4]).write_text(text)
    print(text)


if __name__ == "__main__":
    main(sys.argv[1:])
