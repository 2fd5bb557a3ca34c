"""``uuvrl report DIR [--export DEST]``: re-render the report of a sweep or reproduce folder."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "re-render REPORT.md, tables and figures of a sweep or reproduce folder (no training)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("folder", type=Path, help="output folder of uuvrl sweep or uuvrl reproduce")
    p.add_argument("--export", type=Path, default=None, metavar="DEST",
                   help="reproduce folders: copy the report, figures, per-seed results, gzipped time "
                        "series and every trained actor (ONNX + policy.json; no checkpoints) to DEST "
                        "and render it there")


def run(args: argparse.Namespace) -> int:
    from uuvrl.experiments.report import export_campaign, render_report

    path = export_campaign(args.folder, args.export) if args.export else render_report(args.folder)
    print(f"wrote {path}")
    return 0
