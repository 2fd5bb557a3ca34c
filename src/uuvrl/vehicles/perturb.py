"""Model mismatch: a vehicle whose mass, added mass, damping or buoyancy differ from the nominal.

A :class:`ModelScale` holds four multipliers (1 = the nominal model):

- ``mass``: rigid-body mass and moments of inertia. The weight W is kept, so the vehicle's net
  buoyancy does not change with it (a payload that is re-trimmed, or mass the model missed);
- ``added_mass``: every added-mass (and added-inertia) entry;
- ``damping``: every linear and quadratic damping coefficient;
- ``buoyancy``: the buoyancy force B (W kept). On ODIN B is 1224 N against 4 x 60 N of vertical
  thrust, so 1.02 is already +24.5 N of net buoyancy, a tenth of the thrust; on the BlueROV2
  Heavy (B 131.6 N, 4 x 39.9 N) a few percent are small.

:func:`scaled_vehicle` builds the mismatched vehicle by its registry name; its ``params`` vector
has the nominal vehicle's layout, so a simulator can swap it in between episodes
(:meth:`uuvrl.simulator.Simulator.set_params`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from uuvrl.vehicles.base import Vehicle

MODEL_SCALE_KEYS: tuple[str, ...] = ("mass", "added_mass", "damping", "buoyancy")
SCALE_RANGE: tuple[float, float] = (0.2, 5.0)
"""Allowed range of each multiplier (a model outside it is another vehicle, not a mismatch)."""


@dataclass(frozen=True)
class ModelScale:
    """Multipliers on the nominal model (see the module docstring); each within :data:`SCALE_RANGE`."""

    mass: float = 1.0
    added_mass: float = 1.0
    damping: float = 1.0
    buoyancy: float = 1.0

    def __post_init__(self) -> None:
        lo, hi = SCALE_RANGE
        for key in MODEL_SCALE_KEYS:
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"model_scale.{key} must be a finite number, got {value!r}")
            if not lo <= value <= hi:
                raise ValueError(f"model_scale.{key} must be in [{lo}, {hi}], got {value!r}")
            object.__setattr__(self, key, float(value))

    @classmethod
    def from_mapping(cls, value: Mapping[str, Any] | ModelScale | None) -> ModelScale:
        """From ``{mass: 1.1, ...}`` (missing keys 1), naming unknown keys and the allowed ones."""
        if value is None:
            return cls()
        if isinstance(value, ModelScale):
            return value
        return cls(**known_keys(value, MODEL_SCALE_KEYS, "model_scale"))

    @property
    def nominal(self) -> bool:
        return all(getattr(self, k) == 1.0 for k in MODEL_SCALE_KEYS)

    def as_dict(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in MODEL_SCALE_KEYS}


def known_keys(value: Any, allowed: tuple[str, ...] | list[str], what: str) -> dict[str, Any]:
    """``value`` as a dict if it is a mapping whose keys are all ``allowed``; else a ValueError
    naming ``what``, the unknown keys and the allowed ones (the settings mappings' one check)."""
    if not isinstance(value, Mapping):
        raise ValueError(f"{what} must be a mapping of {list(allowed)}, got {value!r}")
    bad = sorted(set(value) - set(allowed))
    if bad:
        raise ValueError(f"unknown {what} key(s) {bad}; allowed are {list(allowed)}")
    return dict(value)


def _odin(scale: ModelScale) -> Vehicle:
    from uuvrl.vehicles.odin import OdinParams, odin

    p = OdinParams()
    return odin(dataclasses.replace(
        p, m=p.m * scale.mass, Ixx=p.Ixx * scale.mass, Iyy=p.Iyy * scale.mass,
        Z_wdot=p.Z_wdot * scale.added_mass, K_pdot=p.K_pdot * scale.added_mass,
        M_qdot=p.M_qdot * scale.added_mass,
        Z_w=p.Z_w * scale.damping, Z_ww=p.Z_ww * scale.damping, K_p=p.K_p * scale.damping,
        K_pp=p.K_pp * scale.damping, M_q=p.M_q * scale.damping, M_qq=p.M_qq * scale.damping,
        B=p.B * scale.buoyancy,
    ))


def _bluerov2_heavy(scale: ModelScale) -> Vehicle:
    from uuvrl.vehicles.bluerov2 import bluerov2_heavy, bluerov2_heavy_params

    p = bluerov2_heavy_params()
    return bluerov2_heavy(params=dataclasses.replace(
        p, m=p.m * scale.mass, I_g=tuple(v * scale.mass for v in p.I_g),  # type: ignore[arg-type]
        added_mass=tuple(v * scale.added_mass for v in p.added_mass),
        D_lin=tuple(v * scale.damping for v in p.D_lin),  # type: ignore[arg-type]
        D_quad=tuple(v * scale.damping for v in p.D_quad),  # type: ignore[arg-type]
        B=p.B * scale.buoyancy,
    ))


_SCALED: dict[str, Callable[[ModelScale], Vehicle]] = {"odin": _odin, "bluerov2-heavy": _bluerov2_heavy}


def scaled_vehicle(name: str, scale: ModelScale | Mapping[str, Any] | None) -> Vehicle:
    """The registry vehicle ``name`` with its model scaled (see the module docstring)."""
    factory = _SCALED.get(name)
    if factory is None:
        raise ValueError(f"model_scale is defined for the vehicles {sorted(_SCALED)}, not {name!r}")
    return factory(ModelScale.from_mapping(scale))


__all__ = ["MODEL_SCALE_KEYS", "SCALE_RANGE", "ModelScale", "known_keys", "scaled_vehicle"]
