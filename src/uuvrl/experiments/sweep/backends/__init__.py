"""Sweep backends by name: the registry :data:`BACKENDS` and :func:`get_backend`.

A backend implements :class:`~uuvrl.experiments.sweep.backends.base.SweepBackend` (``name`` and
``run(units, out_dir, progress)``); registering it is adding a factory here (or, from outside,
``BACKENDS["NAME"] = factory``): ``uuvrl sweep --backend NAME`` and
:func:`~uuvrl.experiments.sweep.driver.run_sweep` then find it.
"""

from __future__ import annotations

from collections.abc import Callable

from uuvrl.experiments.sweep.backends.base import (
    BackendOptions,
    SearchBackend,
    SweepBackend,
    default_workers,
    run_specs,
    split_completed,
)
from uuvrl.experiments.sweep.backends.local import LocalBackend, run_local
from uuvrl.experiments.sweep.backends.ray import RayBackend, run_ray
from uuvrl.experiments.sweep.backends.ray_tune import run_tune_search

BackendFactory = Callable[[BackendOptions], SweepBackend]
"""Makes a backend from the command line's options."""

BACKENDS: dict[str, BackendFactory] = {
    "local": LocalBackend.from_options,
    "ray": RayBackend.from_options,
}
"""Backend name (``--backend NAME``) -> the factory that makes it from the options."""


def get_backend(name: str, options: BackendOptions | None = None) -> SweepBackend:
    """The backend registered as ``name``, made with ``options``; an unknown name is a ValueError
    that lists the registered ones."""
    try:
        factory = BACKENDS[name]
    except KeyError:
        raise ValueError(f"--backend {name!r} is not known; allowed: {', '.join(BACKENDS)}") from None
    return factory(options or BackendOptions())


__all__ = [
    "BACKENDS", "BackendFactory", "BackendOptions", "LocalBackend", "RayBackend", "SearchBackend",
    "SweepBackend", "default_workers", "get_backend", "run_local", "run_ray", "run_specs",
    "run_tune_search", "split_completed",
]
