"""Run controllers over a suite: one unit = one controller member on one scenario, ``seeds``
episodes stepped as one vector env, its result written to ``DIR/runs/KEY/MEMBER--SCENARIO.json``
(write then rename).

A controller is anything ``uuvrl evaluate`` accepts (:func:`~uuvrl.experiments.evaluation.load_controller`)
or a folder of run folders (one per training seed; its members). Episode ``k`` of a unit starts
from seed ``k``, so a unit is deterministic and every controller meets the same noise and
current draws. A unit whose file exists with the same scenario and seeds is not run again
(resume); a controller made for another task or vehicle than a scenario's skips it. A named
controller (PID, LQR, MPC) is built for the nominal vehicle, so a scenario's ``model_scale``
is a model error it meets, as a trained policy meets it.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uuvrl.experiments.benchmark.scores import episode_error
from uuvrl.experiments.benchmark.suite import SuiteEntry
from uuvrl.experiments.evaluation import LoadedController, env_kwargs_for, load_controller
from uuvrl.experiments.metrics import episode_metrics
from uuvrl.experiments.scenarios import Scenario, load_scenario
from uuvrl.io import read_json, write_json

BASELINE = "pid"
"""The reference every error is normalised by: the paper's PID."""


@dataclass(frozen=True)
class BenchController:
    """A controller of the benchmark: its spec, a folder-safe key, a label and its members."""

    spec: str
    key: str
    label: str
    members: tuple[str, ...]
    """Specs of the members: the controller itself, or each run folder of a folder of runs."""
    task: str | None
    """The task it was made for (None: any, a named controller)."""
    vehicle: str | None
    """The vehicle it was made for (None: any)."""

    def runs_on(self, scenario: Scenario) -> bool:
        """Whether the controller was made for the scenario's task and vehicle."""
        return (self.task in (None, scenario.task)) and (self.vehicle in (None, scenario.vehicle))


def controller_key(spec: str) -> str:
    """A folder-safe name for a controller spec (``results/a/b`` -> ``results-a-b``)."""
    return re.sub(r"[^A-Za-z0-9.=_]+", "-", spec).strip("-.") or "controller"


def expand_controller(spec: str) -> BenchController:
    """The :class:`BenchController` of a ``--controller`` value; a folder without ``policy.json``
    whose sub-folders have one is a folder of runs (sorted by name)."""
    path = Path(spec)
    members: tuple[str, ...] = (spec,)
    if path.is_dir() and not (path / "policy.json").exists():
        runs = sorted(p for p in path.iterdir() if (p / "policy.json").exists())
        if not runs:
            raise ValueError(f"--controller {spec}: no policy.json in it nor in its sub-folders; give a "
                             "run folder, a folder of run folders, or a named controller (pid, lqr, ...)")
        members = tuple(str(p) for p in runs)
    first = load_controller(members[0])
    label = first.label if first.policy is None else f"{first.label} ({path.name})"
    vehicle = None if first.policy is None else first.policy.vehicle
    return BenchController(spec, controller_key(spec), label, members, first.task, vehicle)


@functools.lru_cache(maxsize=16)
def _loaded(spec: str) -> LoadedController:
    return load_controller(spec)


def run_unit(member: str, scenario_file: str, seeds: int) -> dict[str, Any]:
    """Episodes ``0..seeds-1`` of controller ``member`` on the scenario in ``scenario_file``."""
    from uuvrl.envs import ENV_IDS, UUVVectorEnv, register_envs
    from uuvrl.rollout import run_episodes

    register_envs()
    scenario = load_scenario(scenario_file)
    loaded = _loaded(member)
    t0 = time.perf_counter()
    kwargs = {**ENV_IDS[scenario.env_id], **env_kwargs_for(loaded, scenario)}
    env = UUVVectorEnv(num_envs=seeds, **kwargs)
    # a model-based controller is built for the nominal vehicle: the plant's model_scale is the
    # mismatch it meets, not a model it is told about
    nominal = {k: v for k, v in kwargs.items() if k != "model_scale"}
    design_env = env if nominal == kwargs else UUVVectorEnv(num_envs=seeds, **nominal)
    controller = loaded.for_env(design_env, scenario.task)
    records = run_episodes(controller, env, seed=0, label=loaded.label)
    env.close()
    episodes = []
    for k, rec in enumerate(records):
        m = episode_metrics(rec, windows={"scenario": scenario.window})
        mae = {ch: v["mae"]["scenario"] for ch, v in m["channels"].items()}
        episodes.append({"seed": k, "error": episode_error(mae, rec.terminated), "mae": mae,
                         "terminated": bool(rec.terminated), "thruster_usage_n": m["thruster_usage_n"]})
    return {"member": member, "scenario": scenario.to_dict(), "seeds": seeds, "episodes": episodes,
            "seconds": time.perf_counter() - t0}


def unit_path(out: Path, ctrl: BenchController, member_index: int, scenario: Scenario) -> Path:
    return out / "runs" / ctrl.key / f"{member_index:02d}--{scenario.name}.json"


def _done(path: Path, scenario: Scenario, seeds: int) -> bool:
    if not path.exists():
        return False
    try:
        data = read_json(path)
    except (OSError, ValueError):
        return False
    return bool(data.get("seeds") == seeds and data.get("scenario") == _jsonable(scenario.to_dict()))


def _jsonable(value: Any) -> Any:
    """``value`` as it reads back from JSON (tuples as lists)."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    return value


@dataclass(frozen=True)
class Unit:
    controller: BenchController
    member_index: int
    entry: SuiteEntry
    path: Path


def plan(controllers: Sequence[BenchController], entries: Sequence[SuiteEntry], out: Path,
         seeds: int) -> tuple[list[Unit], list[Unit]]:
    """(to run, already done) units of every controller member on every scenario it runs on."""
    todo: list[Unit] = []
    done: list[Unit] = []
    for ctrl in controllers:
        for i, _member in enumerate(ctrl.members):
            for e in entries:
                if not ctrl.runs_on(e.scenario):
                    continue
                u = Unit(ctrl, i, e, unit_path(out, ctrl, i, e.scenario))
                (done if _done(u.path, e.scenario, seeds) else todo).append(u)
    return todo, done


def run_units(units: Sequence[Unit], seeds: int, jobs: int = 2,
              progress: Callable[[Iterable[Any], int], Iterable[Any]] | None = None) -> None:
    """Run ``units`` (``jobs`` processes; 1: in this one), each result written as it ends."""
    show = progress or (lambda items, total: items)

    def save(u: Unit, result: dict[str, Any]) -> None:
        result = {"controller": u.controller.spec, "label": u.controller.label, **result}
        write_json(u.path, result)

    if jobs <= 1 or len(units) <= 1:
        for u in show(units, len(units)):
            save(u, run_unit(u.controller.members[u.member_index], str(u.entry.path), seeds))
        return
    workers = min(jobs, len(units), os.cpu_count() or 1)
    # spawned, not forked: a forked child that runs torch after its parent has (a run folder's
    # actor.safetensors loads as a TorchPolicy) can hang for ever on the parent's thread-pool locks
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {pool.submit(run_unit, u.controller.members[u.member_index], str(u.entry.path), seeds): u
                   for u in units}
        for fut in show(as_completed(futures), len(units)):
            save(futures[fut], fut.result())


def read_units(out: Path, controllers: Sequence[BenchController], entries: Sequence[SuiteEntry],
               seeds: int) -> list[dict[str, Any]]:
    """Every stored unit result of ``controllers`` on ``entries`` (with its member index)."""
    rows = []
    for ctrl in controllers:
        for i in range(len(ctrl.members)):
            for e in entries:
                path = unit_path(out, ctrl, i, e.scenario)
                if ctrl.runs_on(e.scenario) and _done(path, e.scenario, seeds):
                    rows.append({**read_json(path), "key": ctrl.key, "member_index": i})
    return rows
