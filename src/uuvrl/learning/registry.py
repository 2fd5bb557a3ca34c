"""The learner registry: every algorithm ``uuvrl train`` can run, found by its ``algo.name``.

A learner is one module that builds an object following :class:`uuvrl.learning.protocol.Learner`
and registers it here with a :class:`LearnerSpec`::

    from uuvrl.learning import registry

    registry.register(registry.LearnerSpec(
        name="my-learner", label="Mine", make=MyLearner,   # MyLearner(obs_dim, act_dim, cfg, seed)
        summary="what it is, in a line"))

Config validation, the trainer, campaigns, sweeps and export look learners up by name through
:func:`get`; nothing else lists algorithm names. The built-in learners live in the modules of
:data:`BUILTIN_MODULES`, imported on the first look-up (they need torch; importing this module
does not). A package of its own can register learners through the ``uuvrl.learners`` entry-point
group (each entry point names a module to import); a script or test can import its module
itself before training.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import gymnasium

    from uuvrl.learning.config import AlgoConfig, Config
    from uuvrl.learning.protocol import Learner, SeedLanes

BUILTIN_MODULES: tuple[str, ...] = (
    "uuvrl.learning.il_td3", "uuvrl.learning.td3", "uuvrl.learning.ddpg", "uuvrl.learning.seeds",
    "uuvrl.learning.residual", "uuvrl.learning.td3_bc",
)
"""Modules that register the learners shipped with uuvrl (first look-up imports them)."""
ENTRY_POINT_GROUP = "uuvrl.learners"


def _no_checks(algo: AlgoConfig) -> None:
    """A learner without constraints of its own on ``algo``."""


def _no_steps(algo: AlgoConfig) -> int:
    return 0


@dataclass(frozen=True)
class LearnerSpec:
    """What the rest of uuvrl needs to know about a learner."""

    name: str
    """``algo.name`` of the learner, as configs spell it."""
    label: str
    """Name in tables and plots (``IL-TD3``)."""
    make: Callable[[int, int, Config, int], Learner]
    """``make(obs_dim, act_dim, cfg, seed)``: a fresh learner for one seed."""
    summary: str = ""
    """One line for ``--help`` and docs."""
    expert_phases: frozenset[str] = frozenset()
    """Phases in which the imitation expert (``train.expert``) acts instead of the learner."""
    validate: Callable[[AlgoConfig], None] = _no_checks
    """Raises ValueError (naming the ``algo.*`` key) for settings the learner cannot run with."""
    steps_before_updates: Callable[[AlgoConfig], int] = _no_steps
    """Env steps the learner takes before its first update (to plan compile and run length)."""
    cost_rank: int = 0
    """Order of long campaigns: learners of higher rank start first, so workers end together."""
    presets: tuple[str, ...] = field(default=())
    """Config files (relative to the repository's ``configs/``) that run this learner."""
    wrap_env: Callable[[gymnasium.Env, Config], gymnasium.Env] | None = None
    """The env the learner acts in, made from the training env (None: that env itself). The
    residual learner puts the PID in the loop there, so its actions are corrections."""
    policy_fields: Callable[[gymnasium.Env, Config], dict[str, Any]] | None = None
    """Extra ``policy.json`` fields of the exported actor, from the (wrapped) training env and the
    run's config (the residual learner: ``residual``, what to add the actor to)."""


class LearnerUnavailable(ValueError):
    """A learner name that cannot be checked here: the built-in learners need torch, which this
    install lacks (configs still read back, for reports; training needs the ``learn`` extra)."""


_REGISTRY: dict[str, LearnerSpec] = {}
SeedBatchFactory = Callable[[int, int, "Config", Sequence[int]], "SeedLanes | None"]
"""``make(obs_dim, act_dim, cfg, seeds)``: one object stepping every seed, or None where the config
asks for what it cannot do (separate learners are trained then)."""
_SEED_BATCHES: dict[str, SeedBatchFactory] = {}
_loaded = False
_missing: ModuleNotFoundError | None = None


def register(spec: LearnerSpec, replace: bool = False) -> LearnerSpec:
    """Add ``spec`` under ``spec.name``; a second learner of the same name is an error unless
    ``replace``. Returns ``spec`` (so a module can keep it as a constant)."""
    if not spec.name or spec.name != spec.name.strip():
        raise ValueError(f"learner name {spec.name!r} must be a non-empty word")
    old = _REGISTRY.get(spec.name)
    if old is not None and not replace and old.make is not spec.make:
        raise ValueError(f"a learner named {spec.name!r} is already registered ({old.label})")
    _REGISTRY[spec.name] = spec
    return spec


def unregister(name: str) -> None:
    """Remove a learner (tests that register a toy learner clean up with this)."""
    _REGISTRY.pop(name, None)
    _SEED_BATCHES.pop(name, None)


def register_seed_batch(name: str, make: SeedBatchFactory) -> None:
    """A faster way to train several seeds of ``name`` at once (``train.n_seeds`` > 1): ``make(
    obs_dim, act_dim, cfg, seeds)`` builds one object that steps them all. Without one, seeds
    are trained side by side as separate learners (:class:`uuvrl.learning.protocol.LearnerLanes`)."""
    _SEED_BATCHES[name] = make


def _load_builtins() -> None:
    global _loaded, _missing
    if _loaded:
        return
    _loaded = True
    try:
        for module in BUILTIN_MODULES:
            importlib.import_module(module)
    except ModuleNotFoundError as err:  # no torch (an ONNX-only install): no built-in learners
        if err.name != "torch":
            raise
        _missing = err
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        importlib.import_module(ep.value.split(":")[0])


def names() -> list[str]:
    """Registered learner names, in registration order."""
    _load_builtins()
    return list(_REGISTRY)


def get(name: str) -> LearnerSpec:
    """The learner registered as ``name``; a ValueError naming ``algo.name`` and listing the
    registered ones otherwise."""
    _load_builtins()
    try:
        return _REGISTRY[name]
    except KeyError:
        if _missing is not None:
            raise LearnerUnavailable(
                f"config key 'algo.name': learner {name!r} cannot be loaded without torch "
                f"({_missing}); install uuvrl's 'learn' extra to train") from None
        allowed = ", ".join(repr(n) for n in _REGISTRY)
        raise ValueError(f"config key 'algo.name': {name!r} is not a registered learner; "
                         f"expected one of {allowed}") from None


def seed_batch(name: str) -> SeedBatchFactory | None:
    """The learner's several-seeds-at-once factory, if it has one."""
    _load_builtins()
    return _SEED_BATCHES.get(name)


def label(name: str) -> str:
    """Display label of a learner name (the name itself if unknown: reports of old runs)."""
    _load_builtins()
    spec = _REGISTRY.get(name)
    return spec.label if spec is not None else name.upper()


def campaign_order(algorithms: Sequence[str]) -> list[str]:
    """``algorithms`` with the costlier learners first (stable among equal ranks)."""
    _load_builtins()
    rank: dict[str, Any] = {n: -s.cost_rank for n, s in _REGISTRY.items()}
    return sorted(algorithms, key=lambda n: rank.get(n, 0))
