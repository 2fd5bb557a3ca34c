"""What the layers mean at run time: controllers, rollout and demonstrations load without the
learning layer or torch, the report reads campaigns without the campaign runner, and the
campaign orders learners it does not know (the static walk of every import is
tests/test_layers.py)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

from uuvrl.experiments.campaign_file import report_order, training_order

SRC = Path(__file__).resolve().parents[1] / "src"


def imports(path: Path) -> set[str]:
    """uuvrl modules named by the import statements of ``path`` (inside functions too)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module)
    return {m for m in out if m == "uuvrl" or m.startswith("uuvrl.")}


def test_report_does_not_import_the_campaign_runner() -> None:
    report = SRC / "uuvrl/experiments/report.py"
    assert "uuvrl.experiments.campaign" not in imports(report)
    shared = SRC / "uuvrl/experiments/campaign_file.py"
    assert imports(shared) <= {"uuvrl.io", "uuvrl.tasks.ids", "uuvrl.learning"}


def test_policy_file_and_controllers_import_without_learning_or_experiments() -> None:
    code = (
        "import sys\n"
        "import uuvrl.policy_file, uuvrl.controllers, uuvrl.controllers.policy, uuvrl.rollout\n"
        "import uuvrl.demonstrations, uuvrl.experiments\n"
        "bad = sorted(m for m in sys.modules if m.startswith(('uuvrl.learning', 'uuvrl.experiments.')))\n"
        "assert not bad and 'torch' not in sys.modules, bad\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_training_order_tolerates_unknown_algorithms() -> None:
    assert training_order(("il-td3", "td3", "ddpg")) == ["td3", "ddpg", "il-td3"]
    assert training_order(["il-td3", "sac", "td3", "ppo"]) == ["td3", "il-td3", "sac", "ppo"]
    assert training_order([]) == []
    assert report_order(["td3", "mine", "il-td3"]) == ["il-td3", "td3", "mine"]
