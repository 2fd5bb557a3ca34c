"""``uuvrl benchmark``: controllers over a named suite of scenarios, scored against the paper PID
with the aggregates of rliable (IQM with bootstrap intervals, probability of improvement,
performance profiles, success rate); docs/benchmark.md.

- :mod:`.suite`: the shipped suite (``uuvrl/benchmarks/*.yaml``), loading and listing;
- :mod:`.runner`: controllers and their members, units run in processes, stored, resumed;
- :mod:`.scores`: the definitions (episode error, normalisation, aggregates);
- :mod:`.leaderboard`: ``metrics.csv``, ``leaderboard.md/.csv`` and the figures.
"""

from __future__ import annotations

from uuvrl.experiments.benchmark.suite import SUITES, SuiteEntry, load_suite, suite_table

__all__ = ["SUITES", "SuiteEntry", "load_suite", "suite_table"]
