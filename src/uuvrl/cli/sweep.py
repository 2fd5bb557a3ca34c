"""``uuvrl sweep GRID.yaml [--backend NAME] [--address ADDR] [--workers N] [--out DIR]``: a grid's runs
on a backend of :data:`uuvrl.experiments.sweep.BACKENDS`, then its report."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "run a grid of training runs (config fields x seeds x scenarios) locally or on Ray"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from uuvrl.cli import bounded_float, positive_int
    from uuvrl.experiments.sweep import BACKENDS

    p.add_argument("grid", type=Path, help="grid file (see configs/sweeps/ and docs/experiments.md)")
    p.add_argument("--backend", choices=list(BACKENDS), default="local",
                   help="local: a process pool on this machine (default); ray: one Ray task per run "
                        "or seed batch")
    p.add_argument("--address", default=None,
                   help="Ray cluster address (e.g. auto or ray://HOST:10001); default: start a local Ray")
    p.add_argument("--workers", type=positive_int(1024), default=None,
                   help="parallel runs, 1..1024 (local: processes, default = the cores; ray: CPUs "
                        "of a local Ray)")
    p.add_argument("--cpus-per-run", type=bounded_float(0.0, 1024.0, lo_open=True), default=1.0,
                   help="Ray CPUs per task, a run or a seed batch, in (0, 1024] (default 1)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default out/sweeps/GRID-NAME); a shared path for a Ray cluster")
    p.add_argument("--dry-run", action="store_true", help="list the runs and exit")


def run(args: argparse.Namespace) -> int:
    import re
    import sys

    from uuvrl.cli import CLIError, check_out_folder
    from uuvrl.experiments.report import render_sweep_report
    from uuvrl.experiments.scenarios import safe_name
    from uuvrl.experiments.sweep import (
        BackendOptions,
        SearchBackend,
        get_backend,
        load_grid,
        read_rows_csv,
        run_sweep,
        search_table,
    )
    from uuvrl.io import write_json

    grid, specs = load_grid(args.grid)
    if args.workers is not None and args.workers < 1:
        raise CLIError(f"--workers must be >= 1, got {args.workers}")
    if args.out is None:  # the grid's name (checked by load_grid) or the file's, made safe
        name = str(grid.get("name") or re.sub(r"[^A-Za-z0-9._+-]+", "-", args.grid.stem).strip(".-"))
        out: Path = Path("out/sweeps") / safe_name(name or "sweep", "grid name")
    else:
        out = check_out_folder(args.out)
    if args.dry_run:
        for s in specs:
            print(f"{s.run_id}: {s.kind} {dict(s.params)} on {list(s.scenarios)}")
        print(f"{len(specs)} runs into {out}")
        return 0
    workers = args.workers or grid.get("workers")
    backend = get_backend(args.backend, BackendOptions(workers, args.address, args.cpus_per_run))
    if "search" in grid and isinstance(backend, SearchBackend):  # the backend's own search engine
        print(f"search on the {backend.name} backend into {out}", file=sys.stderr)
        found = backend.search(grid, args.grid.parent, out, str(args.grid))
        render_sweep_report(out)
        best = found["trials"][0] if found["trials"] else None
        print(f"best trial: {best}; wrote {out}/search.json, results.csv, REPORT.md")
        return 1 if any(t["error"] for t in found["trials"]) else 0
    print(f"{len(specs)} runs into {out} on the {backend.name} backend", file=sys.stderr)
    _, summary = run_sweep(specs, out, backend, workers,
                           meta={"grid": str(args.grid), "command": " ".join(sys.argv)})
    if "search" in grid:  # points sampled by load_grid, ranked here
        s = grid["search"]
        metric = s.get("metric", "trained.final_reward")
        table = search_table(read_rows_csv(out / "results.csv"), metric, s.get("mode", "max"))
        write_json(out / "search.json", {"metric": metric, "mode": s.get("mode", "max"), "trials": table})
        if table:
            print(f"best of {len(table)} trials by {metric} (mean over seeds): {table[0]}")
    render_sweep_report(out)
    wrote = ("no run succeeded: kept the earlier results.csv, summary.json and REPORT.md"
             if summary.get("kept_earlier_results") else f"wrote {out}/results.csv, summary.json, REPORT.md")
    print(f"{summary['ok']} ok, {summary['failed']} failed ({summary['skipped']} skipped as done); {wrote}")
    for f in summary["failures"]:
        print(f"  FAILED {f['run_id']}: {f['error']}", file=sys.stderr)
    return 1 if summary["failed"] else 0
