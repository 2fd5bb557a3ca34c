"""The one batched simulator: advances N vehicles over one control period.

Every env, the PID runs, evaluation, the demonstration recorder and the MAVLink twin call
:class:`Simulator`. One :meth:`Simulator.step` is one call of a compiled (Numba) kernel that

1. checks that the state and the commanded thrusts are finite,
2. saturates the commanded thrusts to the vehicle's limits,
3. applies thruster faults at the vehicle's time (gain, offset and onset per thruster from
   :class:`~uuvrl.thrusters.FaultModel`; onset quantised to the step start),
4. integrates the equations of motion with ``substeps`` classical RK4 sub-steps (one loop over
   vehicles, spread over Numba's threads), evaluating the ocean profile at every RK4 stage time
   and, when ``thruster_lag_s > 0``, a first-order lag from commanded to produced thrust as
   part of the integrated state,
5. checks that every new state is finite.

A non-finite value comes back as the index of the first bad (vehicle, entry), and Python raises
:class:`SimulationError` naming the vehicle, the state or thruster and the step.

The number of sub-steps defaults to ``ceil(dt / max_substep_s)`` (12 for the paper's 0.1 s):
the roll/pitch time constant of ODIN is (Ixx + K_pdot) / K_p = 0.02 s, and 12 RK4 sub-steps keep
the state within 1e-4 of a DOP853 solve (rtol 1e-10) over 60 s of random +/-60 N thrusts
(``tests/test_simulator.py``; measured errors at other counts in ``docs/simulator.md``).

It holds no episode state: :meth:`Simulator.step` takes the state and returns a new one (inputs
are never written to), so callers own their arrays; a caller that steps often may pass its own
output arrays (``out=``). Threads: see :class:`Simulator` and ``docs/simulator.md``.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from uuvrl.io import atomic_write_text
from uuvrl.ocean import CurrentProfile, make_current
from uuvrl.thrusters import FaultModel, ThrusterFault
from uuvrl.vehicles.base import Vehicle

FloatArray = NDArray[np.float64]


class SimulationError(FloatingPointError):
    """A state or input became non-finite; the message names vehicle, state and step."""


_KERNELS: dict[object, tuple[Callable[..., int], Callable[..., int]]] = {}


def rk4_kernel(deriv: object) -> tuple[Callable[..., int], Callable[..., int]]:
    """The compiled batched RK4 kernels (parallel, serial) for one vehicle model (memoised).

    The derivative is bound into the kernels (imported by the generated module, not passed as an
    argument) so that Numba compiles a direct, inlinable call, and the machine code is cached on
    disk (see ``_build_kernel``). The parallel build spreads vehicles over Numba's threads; the
    serial one runs on the calling thread and never starts Numba's thread pool.
    """
    kernels = _KERNELS.get(deriv)
    if kernels is None:
        kernels = _build_kernel(deriv)
        _KERNELS[deriv] = kernels
    return kernels


def _build_kernel(deriv: object) -> tuple[Callable[..., int], Callable[..., int]]:
    """Import (writing it first if needed) the kernel module for ``deriv``; see ``_rk4_kernel``."""
    from uuvrl import _rk4_kernel

    module, name = getattr(deriv, "__module__", None), getattr(deriv, "__name__", None)
    if (module, name) == ("uuvrl.vehicles.odin", "odin_deriv"):
        return _rk4_kernel.kernel, _rk4_kernel.kernel_serial
    if module is None or name is None or getattr(importlib.import_module(module), name, None) is not deriv:
        raise ValueError(
            f"vehicle derivative {deriv!r} must be a module-level Numba function (importable as "
            "module.name) so that its kernel can be compiled and cached"
        )
    template = Path(_rk4_kernel.__file__).read_text()
    line = "from uuvrl.vehicles.odin import odin_deriv as deriv  # DERIV-IMPORT"
    source = template.replace(line, f"from {module} import {name} as deriv  # DERIV-IMPORT")
    tag = hashlib.sha1(source.encode()).hexdigest()[:12]
    mod_name = f"uuvrl_rk4_{module.replace('.', '_')}_{name}"
    path = kernel_cache_dir() / f"{mod_name}_{tag}.py"
    if not path.exists():
        try:
            atomic_write_text(path, source)
        except OSError:  # no writable cache: a per-process folder (compiles every time)
            path = Path(tempfile.mkdtemp(prefix="uuvrl-kernels-")) / path.name
            atomic_write_text(path, source)
    spec = importlib.util.spec_from_file_location(f"{mod_name}_{tag}", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod.kernel, mod.kernel_serial


def kernel_cache_dir() -> Path:
    """Where generated kernel modules (and so Numba's cache of them) live:
    ``$UUVRL_CACHE_DIR`` or ``~/.cache/uuvrl/kernels``."""
    root = os.environ.get("UUVRL_CACHE_DIR")
    base = Path(root) if root else Path.home() / ".cache" / "uuvrl"
    return base / "kernels"


@dataclass(frozen=True)
class StepResult:
    """What one control step produced, all arrays (N, ...)."""

    state: FloatArray
    """State at the end of the step (N, n_state)."""
    thrust_command_n: FloatArray
    """Commanded thrust after saturation (N, n_thr), N."""
    thrust_applied_n: FloatArray
    """Thrust the thrusters were asked to give after faults (N, n_thr), N (with a lag, the
    produced thrust approaches it; see ``thrust_state_n``)."""
    thrust_state_n: FloatArray
    """Produced thrust at the end of the step (N, n_thr) (equals applied without lag)."""


THREADS_ENV = "UUVRL_SIM_THREADS"
"""Environment variable that sets :class:`Simulator`'s ``threads`` when the argument is None."""
SMALL_BATCH = 256
"""Batches below this many vehicles run on one Numba thread by default (see ``docs/simulator.md``)."""


def _resolve_threads(threads: int | str | None) -> int | None:
    """Thread setting: an int >= 1, or None for automatic (``UUVRL_SIM_THREADS`` when set)."""
    source: str = "threads"
    value: object = threads
    if threads is None:
        text = os.environ.get(THREADS_ENV, "").strip()
        if not text:
            return None
        source, value = THREADS_ENV, text
    count: object = value
    if isinstance(value, str):
        if value.strip().lower() == "auto":
            return None
        try:
            count = int(value)
        except ValueError:
            count = None
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ValueError(f"{source} must be an integer >= 1 or 'auto', got {value!r}")
    return min(int(count), int(numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]


class _ThreadChooser:
    """Picks, for one batch size, between one thread and Numba's setting by measured call time.

    The setting in use keeps a running mean of its time per call (weight 1/4 on the newest); the
    other is tried again (its time replaced by the fresh one) after ``PROBE`` calls, then after
    twice as many each time it stays slower (up to ``MAX_PROBE``). So a machine that becomes
    busy (a second thread then waits for a core) or idle is followed, and a slow setting costs
    little while it stays slow.
    """

    PROBE = 25
    MAX_PROBE = 800

    def __init__(self) -> None:
        self.seconds = {0: math.nan, 1: math.nan}
        self.best = 0
        self.interval = self.PROBE
        self.countdown = self.PROBE

    def pick(self) -> int:
        """Thread setting for the next call: 1, or 0 for Numba's current setting."""
        if math.isnan(self.seconds[0]):
            return 0
        if math.isnan(self.seconds[1]):
            return 1
        self.countdown -= 1
        if self.countdown <= 0:
            return 1 - self.best
        return self.best

    def record(self, threads: int, seconds: float) -> None:
        """Add a call's time and update the choice (a probe that loses backs the next one off)."""
        old = self.seconds[threads]
        # the setting in use: a running mean; a probe of the other: its fresh time replaces
        fresh = math.isnan(old) or threads != self.best
        self.seconds[threads] = seconds if fresh else 0.75 * old + 0.25 * seconds
        if math.isnan(self.seconds[0]) or math.isnan(self.seconds[1]):
            return
        best = 1 if self.seconds[1] <= self.seconds[0] else 0
        if threads != self.best:  # a probe (or the first measurement of this setting)
            self.interval = self.PROBE if best != self.best else min(2 * self.interval, self.MAX_PROBE)
            self.countdown = self.interval
        self.best = best


_Fixed = tuple[FloatArray, "FloatArray | None", "FloatArray | None", "_ThreadChooser | None", int]


class Simulator:
    """Batched vehicle simulator over one control period ``dt`` (see the module docstring).

    ``threads``: Numba threads per :meth:`step` call. None (default) reads ``UUVRL_SIM_THREADS``
    (an integer or ``auto``); automatic is one thread for batches below :data:`SMALL_BATCH`
    vehicles (a second thread costs more than it gives there, and on a busy machine waiting for
    it took milliseconds) and, above, whichever of one thread and Numba's current setting has
    been faster lately (:class:`_ThreadChooser`). The count is set for the call only.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        dt: float = 0.1,
        substeps: int | None = None,
        current: CurrentProfile | str | None = None,
        faults: Sequence[ThrusterFault] = (),
        thruster_lag_s: float = 0.0,
        max_substep_s: float = 1.0 / 120.0,
        threads: int | str | None = None,
    ) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0, got {dt!r}")
        self.vehicle = vehicle
        self.dt = float(dt)
        if substeps is None:
            substeps = max(1, math.ceil(self.dt / max_substep_s - 1e-9))
        if int(substeps) < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps!r}")
        self.substeps = int(substeps)
        self.thruster_lag_s = self._checked_lag(thruster_lag_s)
        self.current = make_current(current)
        self.faults = FaultModel(faults, vehicle.n_thrusters)
        self._threads = _resolve_threads(threads)
        h = self.substep_s
        self._stage_offsets = np.arange(2 * self.substeps + 1) * (h / 2.0)
        self._zero_cache: dict[tuple[int, ...], FloatArray] = {}
        # rows: limit, fault gain, fault offset, fault onset (inf: never) per thruster
        self._thr = np.ascontiguousarray(np.stack([
            np.asarray(vehicle.thrust_limit_n, np.float64), self.faults.gain,
            self.faults.offset_n, self.faults.onset_s,
        ]))
        self._kernel, self._kernel_serial = rk4_kernel(vehicle.deriv)
        self._checked_out: StepResult | None = None
        self._nx, self._n_thr = vehicle.n_state, vehicle.n_thrusters
        self._layout, self._params = vehicle.layout, vehicle.params
        self._fixed: dict[int, _Fixed] = {}

    def set_conditions(
        self, *, params: FloatArray | None = None, current: CurrentProfile | str | None = None,
        faults: Sequence[ThrusterFault] | None = None, thrust_limit_n: Any = None,
        thruster_lag_s: float | None = None,
    ) -> None:
        """Swap what may change between episodes of one vehicle kind (domain randomisation):
        the model's parameter vector (the vehicle's layout, e.g. from
        :func:`uuvrl.vehicles.perturb.scaled_vehicle`), the current, the thruster faults, the
        saturation limit per thruster (N; scalar or one per thruster), the thruster lag (s). None
        keeps that part as it is."""
        if params is not None:
            vec = np.array(params, dtype=np.float64)
            if vec.shape != self.vehicle.params.shape or not np.isfinite(vec).all():
                raise ValueError(f"params must be {self.vehicle.params.shape[0]} finite numbers "
                                 f"(the layout of {self.vehicle.name!r}), got shape {vec.shape}")
            self._params = vec
        if current is not None:
            self.current = make_current(current)
            self._fixed.clear()  # the still-water stage inputs depend on the current
        if faults is not None:
            self.faults = FaultModel(faults, self.vehicle.n_thrusters)
            self._thr[1:] = np.stack([self.faults.gain, self.faults.offset_n, self.faults.onset_s])
        if thrust_limit_n is not None:
            lim = np.broadcast_to(np.asarray(thrust_limit_n, dtype=np.float64), (self.vehicle.n_thrusters,))
            if not (np.isfinite(lim).all() and (lim > 0).all()):
                raise ValueError(f"thrust_limit_n must be finite and > 0, got {thrust_limit_n!r}")
            self._thr[0] = lim
        if thruster_lag_s is not None:
            self.thruster_lag_s = self._checked_lag(thruster_lag_s)

    @property
    def substep_s(self) -> float:
        """The RK4 sub-step h = dt / substeps, s."""
        return self.dt / self.substeps

    def _checked_lag(self, lag_s: float) -> float:
        """``lag_s`` as a float: 0 (no lag) or at least half the sub-step h. The lag's equation
        f' = (applied - f) / lag is integrated with the state, and RK4 diverges on it once
        h / lag exceeds 2.79; h / 2 keeps a margin (a lag near 0 would make the state NaN)."""
        if not (math.isfinite(lag_s) and lag_s >= 0):
            raise ValueError(f"thruster_lag_s must be >= 0, got {lag_s!r}")
        h = self.substep_s
        if 0 < lag_s < 0.5 * h:
            raise ValueError(f"thruster_lag_s = {lag_s!r} s is below half the RK4 sub-step "
                             f"({h:.6g} s = dt {self.dt:g} s / {self.substeps} substeps); allowed: "
                             f"0 (no lag) or >= {0.5 * h:.6g} s")
        return float(lag_s)

    @property
    def params(self) -> FloatArray:
        """The model parameter vector the simulator integrates with (read only)."""
        view = self._params.view()
        view.flags.writeable = False
        return view

    def _fixed_inputs(self, n: int) -> _Fixed:
        """Per-batch-size constants: zero lagged thrust, still-water stage inputs (None when
        there is a current), the thread chooser (None: fixed count); cached (read only)."""
        v = self.vehicle
        still = not (self.current.has_force or self.current.has_velocity)
        adaptive = self._threads is None and n >= SMALL_BATCH and numba.get_num_threads() > 1
        fixed = (np.zeros((n, v.n_thrusters)),
                 np.zeros((n, 1, v.n_tau)) if still else None,
                 np.zeros((n, 1, 3)) if still else None,
                 _ThreadChooser() if adaptive else None,
                 self.threads_for(n))
        self._fixed[n] = fixed
        return fixed

    @property
    def threads(self) -> int | None:
        """Numba threads per call (None: automatic, see the class docstring); settable."""
        return self._threads

    @threads.setter
    def threads(self, value: int | str | None) -> None:
        self._threads = _resolve_threads(value)
        self._fixed.clear()

    def threads_for(self, n: int) -> int:
        """Numba threads a step of ``n`` vehicles runs on (0: Numba's current setting)."""
        if self._threads is not None:
            return self._threads
        return 1 if n < SMALL_BATCH else 0

    def _stage_inputs(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Ocean force and velocity at the RK4 stage times, (N, S, n_tau) and (N, S, 3).

        Always writable C-contiguous float64 (zeros of S = 1 when absent): Numba compiles one
        kernel per array type, so keeping one type means one compilation per vehicle model
        whatever the batch size or current.
        """
        n = t.shape[0]
        cur = self.current
        if cur.has_force or cur.has_velocity:
            ts = (t[:, None] + self._stage_offsets[None, :]).ravel()
        if cur.has_force:
            tau = np.ascontiguousarray(cur.force(ts, self.vehicle.n_tau).reshape(n, -1, self.vehicle.n_tau))
        else:
            tau = self._zeros(n, 1, self.vehicle.n_tau)
        if cur.has_velocity:
            vc = np.ascontiguousarray(cur.velocity(ts).reshape(n, -1, 3))
        else:
            vc = self._zeros(n, 1, 3)
        return tau, vc

    def _zeros(self, *shape: int) -> FloatArray:
        """Cached zeros (only ever read by the kernel)."""
        z = self._zero_cache.get(shape)
        if z is None:
            z = np.zeros(shape)
            self._zero_cache[shape] = z
        return z

    def new_result(self, n: int) -> StepResult:
        """Fresh output arrays for ``n`` vehicles, e.g. to pass as ``step(..., out=)``."""
        v = self.vehicle
        return StepResult(np.empty((n, v.n_state)), np.empty((n, v.n_thrusters)),
                          np.empty((n, v.n_thrusters)), np.empty((n, v.n_thrusters)))

    def _check_out(self, out: StepResult, n: int) -> None:
        v = self.vehicle
        for name, width in (("state", v.n_state), ("thrust_command_n", v.n_thrusters),
                            ("thrust_applied_n", v.n_thrusters), ("thrust_state_n", v.n_thrusters)):
            arr = getattr(out, name)
            if not (isinstance(arr, np.ndarray) and arr.dtype == np.float64 and arr.shape == (n, width)
                    and arr.flags.c_contiguous and arr.flags.writeable):
                raise ValueError(
                    f"out.{name} must be a writable C-contiguous float64 array of shape ({n}, {width})"
                )
        self._checked_out = out

    def step(
        self,
        state: FloatArray,
        thrust_cmd_n: FloatArray,
        t: FloatArray | float = 0.0,
        thrust_state_n: FloatArray | None = None,
        step_index: NDArray[Any] | int | None = None,
        out: StepResult | None = None,
    ) -> StepResult:
        """Advance ``state`` (N, n_state) by one period under ``thrust_cmd_n`` (N, n_thr), N.

        ``t`` is each vehicle's time at the step start (s); ``thrust_state_n`` the produced
        thrust at the step start when a lag is modelled (default: zero); ``step_index`` only
        labels errors. The result's arrays are new unless ``out`` (a :class:`StepResult` of
        writable C-contiguous float64 arrays of the right shapes, not aliasing the inputs, e.g.
        from :meth:`new_result`) is given: then they are written and ``out`` is returned.
        """
        x = as_kernel_array(state)
        cmd = as_kernel_array(thrust_cmd_n)
        nx, n_thr = self._nx, self._n_thr
        if x.ndim != 2 or x.shape[1] != nx:
            raise ValueError(f"state must have shape (N, {nx}), got {x.shape}")
        n = x.shape[0]
        if cmd.shape != (n, n_thr):
            raise ValueError(f"thrust_cmd_n must have shape ({n}, {n_thr}), got {cmd.shape}")
        if type(t) is np.ndarray and t.shape == (n,):
            tv = as_kernel_array(t)
        else:
            tv = np.array(np.broadcast_to(np.asarray(t, dtype=np.float64), (n,)))
        if self.thruster_lag_s > 0 and thrust_state_n is not None:
            f0 = as_kernel_array(thrust_state_n)
            if f0.shape != cmd.shape:
                raise ValueError(f"thrust_state_n must have shape {cmd.shape}, got {f0.shape}")
        else:
            f0 = None
        if out is None:
            out = self.new_result(n)
        elif out is not self._checked_out or out.state.shape[0] != n:
            self._check_out(out, n)
        return self._step_into(x, cmd, tv, f0, step_index, out)

    def _step_into(
        self, x: FloatArray, cmd: FloatArray, t: FloatArray, f0: FloatArray | None,
        step_index: NDArray[Any] | int | None, out: StepResult,
    ) -> StepResult:
        """:meth:`step` on arrays that are already kernel-ready and of checked shapes (the env
        engine's own buffers); ``f0`` None means zero lagged thrust."""
        n = x.shape[0]
        fixed = self._fixed.get(n)
        if fixed is None:
            fixed = self._fixed_inputs(n)
        if f0 is None or self.thruster_lag_s <= 0:
            f0 = fixed[0]
        tau_ext, vc = self._stage_inputs(t) if fixed[1] is None else (fixed[1], fixed[2])
        chooser = fixed[3]
        threads = fixed[4] if chooser is None else chooser.pick()
        restore = 0
        if threads == 1:
            # one thread: the serial build, so Numba's pool is never started (its idle OpenMP
            # workers slowed every PyTorch op in the same process ~30x; docs/simulator.md)
            kernel = self._kernel_serial
        else:
            kernel = self._kernel
            current = numba.get_num_threads()
            if threads > 0 and threads != current:  # this call only: put back below
                numba.set_num_threads(threads)
                restore = current
        start = time.perf_counter()
        bad = kernel(x, cmd, t, f0, tau_ext, vc, self._layout, self._params, self._thr, self.dt,
                     self.substeps, self.thruster_lag_s, out.state, out.thrust_command_n,
                     out.thrust_applied_n, out.thrust_state_n)
        if restore:
            numba.set_num_threads(restore)
        if chooser is not None:
            chooser.record(threads, time.perf_counter() - start)
        if bad >= 0:
            self._raise_non_finite(int(bad), n, (x, cmd, out.state), step_index, t, tau_ext)
        return out

    def _raise_non_finite(
        self, code: int, n: int, arrays: tuple[FloatArray, FloatArray, FloatArray],
        step_index: NDArray[Any] | int | None, t: FloatArray | None = None,
        tau_ext: FloatArray | None = None,
    ) -> None:
        """Raise the :class:`SimulationError` for the kernel's code (see ``rk4_kernel``): the
        vehicle model, batch row, step and time, the entry, and for a state that became
        non-finite the inputs that fed the step (start state, thrust command, current)."""
        v = self.vehicle
        width = max(v.n_state, v.n_thrusters)
        kind, rest = divmod(code, n * width)
        i, j = divmod(rest, width)
        what = ("state", "thrust command", "state")[kind]
        names = v.thruster_names if kind == 1 else v.state_names
        if step_index is None:
            step = "?"
        else:
            step = str(int(np.broadcast_to(np.asarray(step_index), (n,))[i]))
        when = "after" if kind == 2 else "at the start of"
        time_s = "" if t is None else f" (t = {float(np.asarray(t).reshape(-1)[i % np.size(t)]):g} s)"
        model = getattr(v, "name", None) or type(v).__name__
        text = (f"non-finite {what} {when} step {step}{time_s} of vehicle model {model!r} "
                f"(batch row {i}): {names[j]} = {arrays[kind][i, j]}")
        if kind == 0:
            text += " (the state given at the start: check the initial state)"
        elif kind == 2:
            text += "; inputs of the step: " + _inputs_text(v, arrays[0][i], arrays[1][i], tau_ext, i)
        raise SimulationError(text)

    def rollout(
        self, state0: FloatArray, thrust_cmd_n: FloatArray, t0: float = 0.0
    ) -> tuple[FloatArray, FloatArray]:
        """Replay a thrust sequence (T, N, n_thr) from ``state0`` (N, n_state).

        Returns (states (T+1, N, n_state) including the start, applied thrust (T, N, n_thr)).
        """
        cmds = np.asarray(thrust_cmd_n, dtype=np.float64)
        x = np.asarray(state0, dtype=np.float64)
        n = x.shape[0]
        states = np.empty((cmds.shape[0] + 1, *x.shape))
        applied = np.empty(cmds.shape)
        states[0] = x
        f_state = np.zeros((n, self.vehicle.n_thrusters))
        for k in range(cmds.shape[0]):
            res = self.step(x, cmds[k], t0 + k * self.dt, f_state, k)
            x, f_state = res.state, res.thrust_state_n
            states[k + 1] = x
            applied[k] = res.thrust_applied_n
        return states, applied


def _inputs_text(v: Vehicle, x: FloatArray, cmd: FloatArray, tau_ext: FloatArray | None,
                 i: int) -> str:
    """The start state, thrust command and current force of one row, largest first flagged."""
    state = ", ".join(f"{n}={val:.3g}" for n, val in zip(v.state_names, x))
    thrust = ", ".join(f"{n}={val:.3g}" for n, val in zip(v.thruster_names, cmd))
    text = f"state [{state}], thrust command [{thrust}] N"
    if tau_ext is not None and np.size(tau_ext):
        force = np.asarray(tau_ext)  # (N, stages, n_tau): the force at the step start
        cur = force[min(i, force.shape[0] - 1), 0] if force.ndim == 3 else np.ravel(force)
        if np.any(cur != 0) or not np.isfinite(cur).all():
            text += f", current force [{', '.join(f'{val:.3g}' for val in np.ravel(cur)[:6])}]"
    big = max(float(np.max(np.abs(x))), float(np.max(np.abs(cmd))) if cmd.size else 0.0)
    if big > 1e6:
        text += f" (an input of magnitude {big:.3g}: outside what the model is valid for)"
    return text


def as_kernel_array(arr: object) -> FloatArray:
    """``arr`` as a writable C-contiguous float64 ndarray, copying only when it is not one.

    Numba compiles a function once per argument type (dtype, layout, writability), so handing
    every compiled kernel this one type keeps it to one compilation.
    """
    if type(arr) is np.ndarray and (arr.dtype is _F64 or arr.dtype == _F64) and arr.flags.carray:
        return arr
    return np.array(arr, dtype=np.float64, order="C")


_F64 = np.dtype(np.float64)
