"""A picture of one vehicle's attitude and depth for ``render_mode="rgb_array"`` (matplotlib, Agg)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def render_frame(
    task_state: FloatArray, reference: FloatArray, t: float,
    reference_names: tuple[str, ...] = ("z", "phi", "theta"),
    size_px: tuple[int, int] = (480, 200),
) -> NDArray[np.uint8]:
    """A small picture (H, W, 3) uint8: side view with the pitch, rear view with the roll, and a
    depth gauge with the reference; dashed lines are the target attitude where there is one."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    z, phi, theta = (float(v) for v in task_state[:3])
    ref = dict(zip(reference_names, (float(v) for v in reference)))
    w_px, h_px = size_px
    fig = Figure(figsize=(w_px / 80, h_px / 80), dpi=80)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 3, gridspec_kw={"width_ratios": [2, 2, 1]})

    def vehicle(ax: Any, angle: float, target: float | None, title: str) -> None:
        ax.add_patch(Circle((0, 0), 0.45, color="#f2b233", zorder=2))
        c, s = math.cos(angle), math.sin(angle)
        ax.plot([-0.9 * c, 0.9 * c], [-0.9 * s, 0.9 * s], color="#333333", lw=4, zorder=3)
        ax.plot([0.9 * c], [0.9 * s], "o", color="#c0392b", ms=6, zorder=4)
        if target is not None:
            ct, st = math.cos(target), math.sin(target)
            ax.plot([-ct, ct], [-st, st], "--", color="#2e86c1", lw=1.5, zorder=1)
        ax.set_xlim(-1.1, 1.1)
        ax.set_ylim(-1.1, 1.1)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(title, fontsize=8)

    # side view: x forward to the right, up on screen; nose-up pitch (theta > 0) turns it left
    vehicle(axes[0], theta, ref.get("theta"), f"pitch {theta:+.2f} rad")
    # rear view: starboard to the right; starboard-down roll (phi > 0) turns it right
    vehicle(axes[1], -phi, -ref["phi"] if "phi" in ref else None, f"roll {phi:+.2f} rad")
    gauge = axes[2]
    z_ref = ref.get("z", z)
    bottom = max(6.0, z + 1.0, z_ref + 1.0)
    top = min(0.0, z - 0.5)
    gauge.axhline(z_ref, color="#2e86c1", ls="--", lw=1.5)
    gauge.plot([0.5], [z], "s", color="#f2b233", ms=9, mec="#333333")
    gauge.set_ylim(bottom, top)
    gauge.set_xlim(0, 1)
    gauge.set_xticks([])
    gauge.set_ylabel("depth z (m)", fontsize=7)
    gauge.tick_params(labelsize=7)
    gauge.set_title(f"t {t:.1f} s", fontsize=8)
    fig.tight_layout()
    canvas = fig.canvas
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())  # type: ignore[attr-defined]
    return np.ascontiguousarray(rgba[..., :3], dtype=np.uint8)


__all__ = ["render_frame"]
