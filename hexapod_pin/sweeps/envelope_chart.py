"""The isolation envelope's capability chart: amplitude against frequency for one base DOF, coloured by the
screen's margin, with the boundary of each limit drawn and the closed-loop points marked by their isolation [dB].

Drawn from a :class:`~hexapod_pin.envelope.EnvelopeScreen` and the closed-loop points read from the sweep's store
(:mod:`hexapod_pin.sweeps.envelope`), so a chart is redrawn without rerunning the closed loop.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic_io import save_figure
from ..envelope import LIMIT_LABELS, LIMITS, EnvelopeScreen

#: Colour of each limit's boundary line.
LIMIT_COLOURS = {
    "stroke": "tab:blue",
    "u_joint": "tab:purple",
    "spherical_joint": "tab:pink",
    "condition": "tab:gray",
    "moment_peak": "tab:red",
    "moment_rms": "tab:orange",
    "motor_speed": "black",
    "leg_clearance": "tab:brown",
}
#: The paper's aim: 80 mm up to 5 Hz.
PAPER_TARGET = (0.080, 5.0)


def draw_chart(ax, screen: EnvelopeScreen, points: Sequence[Mapping[str, Any]] = (), colourbars: bool = True,
               fig=None) -> None:  # fmt: skip
    """Draw one DOF's chart on ``ax``: the screen's margin ``1 - max usage`` (green inside every limit, red beyond),
    the line usage = 1 of each limit reached on the grid, the paper's target as a dashed box, and the closed-loop
    ``points`` (``frequency`` [Hz], ``displacement`` [m], ``isolation_dB`` per rung as ``dB`` {rung: value},
    ``stopped`` bool: a run ended on a limit, ``over`` bool: a completed run used more than a limit) as markers
    coloured by the last rung's dB, labelled with every rung's."""
    from matplotlib.lines import Line2D

    f, d = screen.frequency, screen.displacement * 1e3
    F, D = np.meshgrid(f, d)
    margin = np.clip(screen.limits.margin, -1.0, 1.0)
    mesh = ax.pcolormesh(F, D, margin, cmap="RdYlGn", vmin=-1.0, vmax=1.0, shading="nearest")
    handles = []
    for i, name in enumerate(LIMITS):
        u = screen.limits.usage[..., i]
        reached = bool(np.any(u > 1.0)) and bool(np.any(u < 1.0)) and min(u.shape) > 1
        if reached:
            ax.contour(F, D, u, levels=[1.0], colors=LIMIT_COLOURS[name], linewidths=1.6)
        label = LIMIT_LABELS[name] + ("" if reached else " (not reached)")
        handles.append(Line2D([], [], color=LIMIT_COLOURS[name], lw=1.6 if reached else 0.0, label=label))
    d80, f5 = PAPER_TARGET[0] * 1e3, PAPER_TARGET[1]
    ax.plot([f[0], f5, f5], [d80, d80, d[0]], "k--", lw=1.2)
    handles.append(Line2D([], [], color="k", ls="--", lw=1.2, label="paper: 80 mm up to 5 Hz"))
    scatter = None
    if points:
        fs = np.array([p["frequency"] for p in points])
        ds = np.array([p["displacement"] for p in points]) * 1e3
        last = np.array([list(p["dB"].values())[-1] if p["dB"] else np.nan for p in points], dtype=float)
        stopped = np.array([bool(p["stopped"]) for p in points])
        over = np.array([bool(p.get("over", False)) for p in points]) & ~stopped
        ok = ~stopped & np.isfinite(last)
        style = {"cmap": "viridis", "vmin": 0.0, "vmax": 120.0, "s": 46, "zorder": 3}
        inside = ok & ~over
        scatter = ax.scatter(fs[inside], ds[inside], c=last[inside], edgecolors="k", linewidths=0.8, **style)
        if np.any(ok & over):
            ax.scatter(fs[ok & over], ds[ok & over], c=last[ok & over], marker="s", edgecolors="red",
                       linewidths=1.4, **style)  # fmt: skip
            handles.append(Line2D([], [], marker="s", color="red", mfc="none", lw=0,
                                  label="closed loop beyond a limit (ran: no saturation)"))  # fmt: skip
        if np.any(~ok):
            ax.scatter(fs[~ok], ds[~ok], marker="x", c="k", s=40, zorder=3)
            handles.append(Line2D([], [], marker="x", color="k", lw=0, label="closed loop stopped on a limit"))
        for p, x, y in zip(points, fs, ds, strict=True):
            if p["dB"] and not p["stopped"]:
                text = "/".join(f"{v:.0f}" for v in p["dB"].values())
                ax.annotate(text, (x, y), xytext=(4, 4), textcoords="offset points", fontsize=6.5, zorder=4)
    ax.set_xscale("log")
    ax.set_yscale("log")
    xs = [f[0], f[-1], *(p["frequency"] for p in points)]
    ys = [d[0], d[-1], *(1e3 * p["displacement"] for p in points)]
    ax.set_xlim(min(xs) / 1.1, max(xs) * 1.15)
    ax.set_ylim(min(ys) / 1.1, max(ys) * 1.25)
    ax.set_xlabel("frequency [Hz]")
    unit = "amplitude [mm]" if screen.dof in ("x", "y", "z") else "amplitude at the base plate's border [mm]"
    ax.set_ylabel(unit)
    ax.legend(handles=handles, fontsize=7, loc="lower left", framealpha=0.85)
    if colourbars and fig is not None:
        fig.colorbar(mesh, ax=ax, label="screen margin 1 - max usage", pad=0.01)
        if scatter is not None:
            fig.colorbar(scatter, ax=ax, label="closed-loop isolation [dB]", pad=0.01)


def save_chart(path: str | Path, screen: EnvelopeScreen, points: Sequence[Mapping[str, Any]] = (),
               title: str = "") -> Path:  # fmt: skip
    """Write one DOF's chart (:func:`draw_chart`) as the PNG ``path`` (through :mod:`hexapod_pin.atomic_io`)."""
    from matplotlib.figure import Figure  # no pyplot: no backend switch

    fig = Figure(figsize=(10.5, 6.8))
    ax = fig.subplots()
    draw_chart(ax, screen, points, fig=fig)
    ax.set_title(title or f"isolation envelope, base {screen.dof}", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)
