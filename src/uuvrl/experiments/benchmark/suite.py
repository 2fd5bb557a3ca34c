"""The benchmark's named suite: scenario files shipped with the package (``uuvrl/benchmarks``).

A suite is a folder of scenario YAML files (:mod:`uuvrl.experiments.scenarios`, one scenario a
file, each with its ``group``); ``robustness`` names the shipped one (ODIN task 1 and task 2,
BlueROV2 Heavy task 1, groups ``nominal``, ``currents``, ``faults``, ``mismatch``,
``sensing``). The first comment line of a file says what the scenario varies.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from uuvrl.experiments.scenarios import Scenario, ScenarioError, load_scenario

SUITES: tuple[str, ...] = ("robustness",)
"""Names of the shipped suites (``--suite`` takes these or a folder of scenario files)."""


@dataclass(frozen=True)
class SuiteEntry:
    """One scenario of a suite, with the file it came from and its one-line description."""

    scenario: Scenario
    path: Path
    about: str


def suite_dir(suite: str | Path = "robustness") -> Path:
    """The folder of a named suite, or ``suite`` itself when it is a folder."""
    if str(suite) in SUITES:
        return Path(str(resources.files("uuvrl") / "benchmarks"))
    path = Path(suite)
    if not path.is_dir():
        raise ScenarioError(f"--suite {str(suite)!r}: not a named suite {list(SUITES)} nor a folder "
                            "of scenario .yaml files")
    return path


def load_suite(suite: str | Path = "robustness", groups: Sequence[str] = (),
               match: str | None = None) -> list[SuiteEntry]:
    """The suite's scenarios sorted by name, only those of ``groups`` (all when empty) whose name
    matches the glob ``match``; a bad file fails with its name and field."""
    folder = suite_dir(suite)
    files = sorted(folder.glob("*.yaml")) + sorted(folder.glob("*.yml"))
    if not files:
        raise ScenarioError(f"suite {str(suite)!r}: no scenario files (*.yaml) in {folder}")
    entries = []
    for path in files:
        scenario = load_scenario(path)
        first = path.read_text(encoding="utf-8").splitlines()[:1]
        about = first[0].lstrip("# ").strip() if first and first[0].startswith("#") else ""
        entries.append(SuiteEntry(scenario, path, about))
    names = [e.scenario.name for e in entries]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ScenarioError(f"suite {str(suite)!r}: scenario name(s) {dup} appear in more than one file")
    known = sorted({e.scenario.group for e in entries})
    bad = sorted(set(groups) - set(known))
    if bad:
        raise ScenarioError(f"--group {bad}: not in suite {str(suite)!r}; its groups are {known}")
    out = [e for e in entries if (not groups or e.scenario.group in groups)
           and (match is None or fnmatch.fnmatch(e.scenario.name, match))]
    if not out:
        raise ScenarioError(f"suite {str(suite)!r}: no scenario matches group(s) {list(groups)} "
                            f"and name {match!r}")
    return sorted(out, key=lambda e: e.scenario.name)


def suite_table(entries: Sequence[SuiteEntry]) -> str:
    """A plain-text listing: name, group, task, vehicle, description."""
    rows = [("scenario", "group", "task", "vehicle", "what it varies")]
    rows += [(e.scenario.name, e.scenario.group, e.scenario.task, e.scenario.vehicle, e.about)
             for e in entries]
    widths = [max(len(r[k]) for r in rows) for k in range(4)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r[:4], widths)) + "  " + r[4] for r in rows]
    groups = sorted({e.scenario.group for e in entries})
    counts = ", ".join(f"{g} {sum(e.scenario.group == g for e in entries)}" for g in groups)
    return "\n".join([*lines, f"{len(entries)} scenarios ({counts})"])
