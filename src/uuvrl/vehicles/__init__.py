"""Vehicle models: parameters, layout and equations of motion (see :mod:`uuvrl.vehicles.base`)."""

from __future__ import annotations

from collections.abc import Callable

from uuvrl.vehicles.base import Vehicle
from uuvrl.vehicles.odin import OdinParams, odin

_FACTORIES: dict[str, Callable[[], Vehicle]] = {"odin": odin}


def register_vehicle(name: str, factory: Callable[[], Vehicle]) -> None:
    """Make ``get_vehicle(name)`` build a vehicle with ``factory``."""
    _FACTORIES[name] = factory


def vehicle_names() -> list[str]:
    _load_optional()
    return sorted(_FACTORIES)


def get_vehicle(name: str) -> Vehicle:
    """A vehicle by registry name (``odin``, ``bluerov2-heavy``)."""
    _load_optional()
    try:
        return _FACTORIES[name]()
    except KeyError:
        raise ValueError(f"unknown vehicle {name!r}; choose one of {sorted(_FACTORIES)}") from None


def _bluerov2_limit(volts: float) -> float:
    from uuvrl.vehicles.bluerov2 import bluerov2_thrust_limit_n

    return bluerov2_thrust_limit_n(volts)


BATTERY_VEHICLES: dict[str, Callable[[float], float]] = {"bluerov2-heavy": _bluerov2_limit}
"""Vehicles whose thrust limit follows the battery voltage: name -> limit per thruster (N) at a
voltage (V), from the T200 curve (``domain.battery_volts``)."""


def _load_optional() -> None:
    if "bluerov2-heavy" not in _FACTORIES:
        try:
            from uuvrl.vehicles.bluerov2 import bluerov2_heavy
        except ImportError:  # pragma: no cover - the module ships with the package
            return
        _FACTORIES["bluerov2-heavy"] = bluerov2_heavy


__all__ = ["BATTERY_VEHICLES", "OdinParams", "Vehicle", "get_vehicle", "odin", "register_vehicle",
           "vehicle_names"]
