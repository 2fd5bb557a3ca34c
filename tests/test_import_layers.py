"""Import direction of the file-format, controller, rollout and campaign modules.

Every ``import`` statement counts, also those inside functions: a module may import its own layer
or lower ones, never a higher one (layers low -> high: formats, simulator, tasks, envs,
controllers, rollout/demonstrations, learning, experiments, hardware, cli).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from uuvrl.experiments.campaign_file import LONGEST_FIRST, training_order

SRC = Path(__file__).resolve().parents[1] / "src"
LAYERS: dict[str, int] = {
    "uuvrl.io": 0, "uuvrl.policy_file": 0, "uuvrl.tasks.ids": 0, "uuvrl.vehicles": 0,
    "uuvrl.thrusters": 0, "uuvrl.ocean": 0, "uuvrl._rk4_kernel": 0, "uuvrl.simulator": 1,
    "uuvrl.tasks": 2, "uuvrl.envs": 3, "uuvrl": 3, "uuvrl.controllers": 4, "uuvrl.rollout": 5,
    "uuvrl.demonstrations": 5, "uuvrl.learning": 6, "uuvrl.experiments": 7, "uuvrl.hardware": 8,
    "uuvrl.cli": 9,
}
CHECKED = ("uuvrl/policy_file.py", "uuvrl/rollout.py", "uuvrl/demonstrations.py", "uuvrl/controllers",
           "uuvrl/learning/policy.py", "uuvrl/learning/export.py", "uuvrl/experiments",
           "uuvrl/hardware/deploy.py")


def layer(module: str) -> int:
    best = max((name for name in LAYERS if module == name or module.startswith(name + ".")), key=len)
    return LAYERS[best]


def module_of(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> list[tuple[int, str]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.lineno, node.module))
    return [(n, m) for n, m in out if m == "uuvrl" or m.startswith("uuvrl.")]


def checked_files() -> list[Path]:
    files: list[Path] = []
    for rel in CHECKED:
        p = SRC / rel
        files += sorted(p.rglob("*.py")) if p.is_dir() else [p]
    return files


@pytest.mark.parametrize("path", checked_files(), ids=lambda p: str(p.relative_to(SRC)))
def test_no_import_goes_up(path: Path) -> None:
    mod = module_of(path)
    up = [f"line {n}: {m}" for n, m in imports(path) if layer(m) > layer(mod)]
    assert not up, f"{mod} (layer {layer(mod)}) imports a higher layer: {up}"


def test_report_does_not_import_the_campaign_runner() -> None:
    report = SRC / "uuvrl/experiments/report.py"
    assert all(m != "uuvrl.experiments.campaign" for _, m in imports(report))
    shared = SRC / "uuvrl/experiments/campaign_file.py"
    assert {m for _, m in imports(shared)} <= {"uuvrl.tasks.ids"}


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
    assert training_order(("il-td3", "td3", "ddpg")) == list(LONGEST_FIRST)
    assert training_order(["il-td3", "sac", "td3", "ppo"]) == ["td3", "il-td3", "sac", "ppo"]
    assert training_order([]) == []
