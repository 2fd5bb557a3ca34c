"""Plots of a ``uuvrl deploy`` log like the paper's Fig. 23-25: depth, pitch and roll against
their targets over time, and the thrust of each thruster."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray


def read_log(path: str | Path) -> dict[str, NDArray[np.float64] | list[str]]:
    """Columns of a deploy CSV: numeric ones as float arrays (NaN where empty), others as text."""
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    if len(rows) < 2:
        raise ValueError(f"deploy log {path} has no data rows")
    header, body = rows[0], rows[1:]
    out: dict[str, NDArray[np.float64] | list[str]] = {}
    for j, name in enumerate(header):
        col = [r[j] if j < len(r) else "" for r in body]
        try:
            out[name] = np.array([float(v) if v != "" else np.nan for v in col])
        except ValueError:
            out[name] = col
    for need in ("t_s", "z_m", "phi_rad", "theta_rad"):
        if need not in out:
            raise ValueError(f"deploy log {path} lacks column {need!r}")
    return out


def plot_log(path: str | Path, out_path: str | Path, title: str | None = None) -> Path:
    """Write a 4-panel figure (depth, pitch, roll vs target; thrusts) of a deploy log to a PNG/PDF."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log = read_log(path)
    t = np.asarray(log["t_s"])
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 9.0), sharex=True)
    panels = (("z_m", "z_target_m", "depth z (m)"), ("theta_rad", "theta_target_rad", "pitch (rad)"),
              ("phi_rad", "phi_target_rad", "roll (rad)"))
    for ax, (col, target, label) in zip(axes[:3], panels):
        ax.plot(t, np.asarray(log[col]), label="measured")
        if target in log:
            ax.plot(t, np.asarray(log[target]), "--", label="target")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].invert_yaxis()  # depth grows downwards
    axes[0].legend(loc="best", fontsize=8)
    for n in range(1, 9):
        col = f"thrust_n_{n}"
        if col in log and np.any(np.abs(np.nan_to_num(np.asarray(log[col]))) > 0):
            axes[3].plot(t, np.asarray(log[col]), label=f"T{n}")
    axes[3].set_ylabel("thrust (N)")
    axes[3].set_xlabel("time (s)")
    axes[3].grid(alpha=0.3)
    if axes[3].lines:
        axes[3].legend(loc="best", fontsize=7, ncol=4)
    if title:
        fig.suptitle(title)
    return save_figure(fig, out_path, 120)


def save_figure(fig: Any, out_path: str | Path, dpi: int) -> Path:
    """Lay out ``fig``, write it to ``out_path`` (folders made) and close it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


__all__ = ["plot_log", "read_log", "save_figure"]
