"""Process-wide settings of a training run: torch and Numba thread counts, the OpenMP wait
policy, denormal flushing and glibc's allocator (``train.torch_threads``, ``train.sim_threads``,
``speed.flush_denormal``, ``speed.keep_freed_memory``; docs/speed.md)."""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import warnings

import numba
import torch

import uuvrl  # its OMP_POLICY_FROM_USER is read below
from uuvrl.learning.config import Config

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
"""glibc's ``mallopt`` parameters (``<malloc.h>``)."""
MMAP_THRESHOLD_MAX = 32 * 2**20
"""The largest mmap threshold glibc accepts on 64-bit Linux."""


def keep_freed_memory() -> bool:
    """Ask glibc's malloc to keep freed memory in the process: allocations up to 32 MiB come
    from the heap (not fresh ``mmap``s) and the heap is never trimmed back to the system. Each
    compiled update allocates its buffers anew; with glibc's defaults many of them arrived as
    fresh pages, each a page fault on first touch (a paper-preset run spent 14 % of its time in
    the kernel, docs/speed.md). Process-wide and not undone. Returns whether it applied (False
    where the C library has no ``mallopt``: macOS, Windows)."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_MAX)) and bool(
        mallopt(M_TRIM_THRESHOLD, 2**31 - 1))


def wants_spinning_workers(cfg: Config) -> bool:
    """Whether this run should have spinning OpenMP workers but has the sleeping ones that
    ``import uuvrl`` chose: several torch threads, the serial simulator kernel (no Numba pool
    to spin beside), and ``OMP_WAIT_POLICY=PASSIVE`` not set by the user. The policy is read
    once, when torch loads its OpenMP runtime, so only a new process can change it (``uuvrl
    train`` restarts itself)."""
    return (cfg.train.torch_threads > 1 and cfg.train.sim_threads == 1
            and not uuvrl.OMP_POLICY_FROM_USER
            and os.environ.get("OMP_WAIT_POLICY", "").upper() == "PASSIVE")


def set_process_threads(cfg: Config) -> None:
    """Thread counts (``train.*``), denormal flushing and the allocator setting (``speed.*``) of
    this process (see docs/speed.md and :func:`keep_freed_memory`).

    With ``sim_threads`` 1 Numba is left alone: the training env steps one vehicle with the
    serial kernel, and ``numba.set_num_threads`` would start Numba's OpenMP pool, whose idle
    workers compete with torch. Otherwise Numba's count is set first: it resets the OpenMP
    thread count that torch reads (set after it, torch ran on every core)."""
    if cfg.train.sim_threads != 1:
        numba.set_num_threads(min(cfg.train.sim_threads, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]
    torch.set_num_threads(cfg.train.torch_threads)
    if cfg.train.torch_threads > 1 and os.environ.get("OMP_WAIT_POLICY", "").upper() == "PASSIVE":
        warnings.warn(
            f"train.torch_threads={cfg.train.torch_threads} with OMP_WAIT_POLICY=PASSIVE (set by "
            "`import uuvrl` unless you set it): torch's OpenMP workers sleep between the "
            "update's small kernels, and two threads ran the update about 3x slower than one "
            "(docs/speed.md). For a lone run on an idle machine start Python with "
            "OMP_WAIT_POLICY=ACTIVE; otherwise keep train.torch_threads=1.",
            RuntimeWarning, stacklevel=2)
    torch.set_flush_denormal(cfg.speed.flush_denormal)
    if cfg.speed.keep_freed_memory:
        keep_freed_memory()
