"""Tabulate `uuvrl demo` runs: per run folder, its settings' label, seed, training time, the
exported episode, and the depth error change against the PID on task1-normal and
task1-current, and whether it meets the demo's bar (issue 17: at most the PID's depth error on
task1-normal and less under task1-current). Prints markdown, with a count per label.

Usage: python results/demo/table.py LABEL=DEMO_OUT [LABEL=DEMO_OUT ...]
(DEMO_OUT is a `uuvrl demo --out` folder, holding demo.json, or a folder of them, seed-N/.)
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

from from_selection import meets_demo_bar  # results/demo/from_selection.py, beside this script


def exported_episode(demo_dir: Path) -> str:
    """The episode of the best validated actor (validation.csv's ``best`` row), or '?'."""
    path = next((p for p in (demo_dir / "validation.csv", demo_dir / "run" / "validation.csv")
                 if p.exists()), None)
    if path is None:
        return "?"
    with path.open(newline="") as f:
        best = [row["episode"] for row in csv.DictReader(f) if row.get("best") == "1"]
    return best[-1] if best else "?"


def rows(label: str, out: Path) -> list[dict[str, object]]:
    found = sorted(out.glob("demo.json")) or sorted(out.glob("seed-*/demo.json"))
    if not found:
        raise SystemExit(f"{out}: no demo.json nor seed-*/demo.json (is it a `uuvrl demo --out` folder?)")
    result = []
    for path in found:
        demo = json.loads(path.read_text())
        change = demo["depth_error_change_vs_pid"]
        normal, current = change["task1-normal"], change["task1-current"]
        result.append({"label": label, "seed": demo["seed"], "train_s": demo["train_wall_s"],
                       "episode": exported_episode(path.parent), "normal": normal,
                       "current": current, "bar": meets_demo_bar(normal, current)})
    return result


def render(all_rows: list[dict[str, object]]) -> str:
    lines = ["| settings | seed | training [s] | exported episode | depth error vs PID, task1-normal "
             "| task1-current | demo bar met |", "|---|---|---|---|---|---|---|"]
    for r in all_rows:
        lines.append(f"| {r['label']} | {r['seed']} | {r['train_s']:.0f} | {r['episode']} "
                     f"| {100 * r['normal']:+.0f} % | {100 * r['current']:+.0f} % "
                     f"| {'yes' if r['bar'] else 'no'} |")
    lines += ["", "| settings | seeds meeting the bar |", "|---|---|"]
    for label in dict.fromkeys(r["label"] for r in all_rows):
        mine = [r for r in all_rows if r["label"] == label]
        lines.append(f"| {label} | {sum(bool(r['bar']) for r in mine)} of {len(mine)} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> None:
    if not argv or any("=" not in a for a in argv):
        raise SystemExit(__doc__)
    all_rows = []
    for arg in argv:
        label, folder = arg.split("=", 1)
        all_rows += rows(label, Path(folder))
    print(render(all_rows), end="")


if __name__ == "__main__":
    main(sys.argv[1:])
