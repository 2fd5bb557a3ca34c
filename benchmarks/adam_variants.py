"""Adam on the critics' parameters three ways: why Adam stays torch's fused kernel.

The twin critics' 8 tensors (368,400 float32 parameters, the paper's 400-300-200 networks), one
thread. Times per call (median of 300) of: torch's fused kernel (what the fast path calls); the
same formula in torch ops compiled by inductor (what a whole-update graph would run), alone and
with the soft target update and a bf16 copy folded in; and one Numba pass doing Adam, the soft
update and the bf16 copy over a flat array (docs/speed.md, "Tried and not kept").

    python benchmarks/adam_variants.py
"""

from __future__ import annotations

import functools
from typing import Any

import numba
import numpy as np
import torch

from timing import median_call_s

SHAPES = [(2, 10, 400), (2, 1, 400), (2, 400, 300), (2, 1, 300), (2, 300, 200), (2, 1, 200),
          (2, 200, 1), (2, 1, 1)]


def median_us(f: Any, n: int = 300) -> float:
    return median_call_s(f, n) * 1e6


def torch_adam(params: list[torch.Tensor], grads: list[torch.Tensor], m: list[torch.Tensor],
               v: list[torch.Tensor], targets: list[torch.Tensor], copies: list[torch.Tensor],
               step_size: float, bc2_sqrt: float, soft: bool) -> None:
    for p, g, mi, vi, t, c in zip(params, grads, m, v, targets, copies):
        mi.mul_(0.9).add_(g, alpha=0.1)
        vi.mul_(0.999).addcmul_(g, g, value=0.001)
        p.sub_(step_size * mi / (vi.sqrt() / bc2_sqrt + 1e-8))
        if soft:
            t.lerp_(p, 0.005)
            c.copy_(p)


@numba.njit(fastmath=True, error_model="numpy")
def numba_adam(p: np.ndarray, g: np.ndarray, m: np.ndarray, v: np.ndarray, t: np.ndarray,
               p16: np.ndarray, step_size: float, bc2_sqrt: float) -> None:
    for i in range(p.size):
        mi = 0.9 * m[i] + 0.1 * g[i]
        vi = 0.999 * v[i] + 0.001 * g[i] * g[i]
        m[i], v[i] = mi, vi
        pi = p[i] - step_size * mi / (np.sqrt(vi) / bc2_sqrt + 1e-8)
        p[i] = pi
        t[i] += 0.005 * (pi - t[i])
        u = np.float32(pi).view(np.uint32)  # round to nearest even bf16, as torch does
        p16[i] = np.uint16((u + np.uint32(0x7FFF) + ((u >> np.uint32(16)) & np.uint32(1)))
                           >> np.uint32(16))


def main() -> None:
    torch.set_num_threads(1)
    numba.set_num_threads(1)  # type: ignore[attr-defined]
    ps, gs = [torch.randn(s) for s in SHAPES], [torch.randn(s) for s in SHAPES]
    ms, vs = [torch.zeros(s) for s in SHAPES], [torch.zeros(s) for s in SHAPES]
    ts, cs = [torch.randn(s) for s in SHAPES], [torch.zeros(s, dtype=torch.bfloat16) for s in SHAPES]
    steps = [torch.zeros(()) for _ in SHAPES]
    n = sum(p.numel() for p in ps)

    def fused() -> None:
        torch._foreach_add_(steps, 1.0)
        torch._fused_adam_(ps, gs, ms, vs, [], steps, lr=1e-3, beta1=0.9, beta2=0.999,
                           weight_decay=0.0, eps=1e-8, amsgrad=False, maximize=False)

    print(f"Adam over {n:,} float32 parameters in {len(SHAPES)} tensors, one thread, us per call:")
    print(f"  torch's fused kernel (+ step counts)                 {median_us(fused):7.1f}")
    with torch.no_grad():
        for soft in (False, True):
            f = torch.compile(functools.partial(torch_adam, step_size=0.01, bc2_sqrt=0.5, soft=soft),
                              fullgraph=True, dynamic=False)
            what = "+ soft update + bf16 copy" if soft else "alone"
            print(f"  torch ops compiled by inductor, {what:26s} "
                  f"{median_us(lambda f=f: f(ps, gs, ms, vs, ts, cs)):7.1f}")
    rng = np.random.default_rng(0)
    flat = [rng.standard_normal(n, dtype=np.float32) for _ in range(5)]
    flat[3] = np.abs(flat[3])
    p16 = np.zeros(n, np.uint16)
    print(f"  one Numba pass: Adam + soft update + bf16 copy        "
          f"{median_us(lambda: numba_adam(*flat, p16, 0.01, 0.5)):7.1f}")  # type: ignore[call-arg,arg-type]


if __name__ == "__main__":
    main()
