"""Figures of the test rigs (``bunker rig ...``): the model beside its closed-form theory.

Drawn on a private :class:`matplotlib.figure.Figure` (no pyplot, no global state) and written to the
path given (the rig writer, :func:`bunker.sim.output.write_rig_result`, makes the output set atomic).
"""

from __future__ import annotations

from pathlib import Path

_MODEL = {"color": (0.80, 0.10, 0.10), "zorder": 3}
_THEORY = {"color": "k", "linestyle": "--", "linewidth": 1.2, "zorder": 2}


def _figure(ncols: int, width: float = 11.0, height: float = 4.2):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110)
    axes = [fig.add_subplot(1, ncols, k + 1) for k in range(ncols)]
    return fig, axes


def _label(ax, xlabel: str, ylabel: str, title: str | None = None, legend: dict | None = None) -> None:
    """Axis labels, optional title, the grid and the legend (``legend``: its keywords, default size 8)."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title is not None:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(**(legend or {"fontsize": 8}))


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, format="png", metadata={"Software": None})


def plot_drawbar(result, path: Path) -> None:
    """DP/W vs slip (model) with Wong's curve and the soil limit; DP/W time series per slip."""
    import numpy as np

    from bunker.forces.closed_form import wong_tractive_effort

    sm, tab = result.summary, result.table
    fig, (a, b) = _figure(2)
    soil = sm["soil"]
    W = sm["weight_n"]
    L = float(np.mean(sm["contact_length_m"]))
    A = float(tab.contact_area_m2.mean())
    ii = np.linspace(0.005, max(1.0, max(sm["slip"])), 200)
    a.plot(
        ii,
        [wong_tractive_effort(i, W, A, L, soil["c"], soil["tanphi"], soil["K"], soil["mu"]) / W for i in ii],
        label=f"Wong, uniform pressure (L = {L:.3f} m)",
        **_THEORY,
    )
    a.axhline(
        float(np.mean(sm["soil_limit_over_w"])),
        color="0.5",
        linestyle=":",
        label="soil limit (A c + W tan phi)/W",
    )
    a.errorbar(
        tab.slip,
        tab.dp_over_w,
        yerr=tab.dp_std_over_w,
        marker="o",
        linestyle="-",
        label="model DP/W",
        **_MODEL,
    )
    grousers = "on" if sm["grousers"] else "off"
    _label(
        a, "slip i [-]", "drawbar pull / weight [-]", f"drawbar pull, {sm['terrain']}, grousers {grousers}"
    )
    ser = result.series
    t0, t1 = sm["window_s"]
    for i, g in ser.groupby("slip"):
        b.plot(g.t, g.dp_over_w, linewidth=0.8, label=f"i = {i:g}")
    b.axvspan(t0, t1, color="0.9", zorder=0, label="window")
    b.set_ylim(-0.2, max(0.5, float(np.nanmax(tab.dp_over_w)) * 1.5))
    _label(b, "t [s]", "DP / W [-]", legend={"fontsize": 7, "ncol": 2})
    _save(fig, path)


def plot_sinkage(result, path: Path) -> None:
    """Per-element sinkage along the track (both sides) with Bekker's z0; mean sinkage vs time."""
    sm, tab = result.summary, result.table
    fig, (a, b) = _figure(2)
    for side, style in (
        ("left", {"marker": "o", "markersize": 7, "markerfacecolor": "none"}),
        ("right", {"marker": "x", "markersize": 5}),
    ):
        g = tab[(tab.side == side) & (tab.contact_fraction > 0)]
        a.plot(
            g.x_chassis_m,
            1e3 * g.sinkage_m,
            linestyle="none",
            label=f"model, {side} track",
            color=_MODEL["color"],
            **style,
        )
    a.axhline(1e3 * sm["mean_sinkage_m"], color=_MODEL["color"], linewidth=1.0, label="model, track average")
    a.axhline(
        1e3 * sm["bekker_sinkage_m"], label=f"Bekker z0 at p = {sm['mean_pressure_pa']:.0f} Pa", **_THEORY
    )
    grousers = "on" if sm["grousers"] else "off"
    _label(
        a,
        "element position, chassis x [m]",
        "soil sinkage [mm]",
        f"sinkage at rest, {sm['terrain']}, grousers {grousers}",
    )
    ser = result.series
    b.plot(ser.t, 1e3 * ser.mean_sinkage_m, label="model, track average", **_MODEL)
    b.axhline(1e3 * sm["bekker_sinkage_m"], label="Bekker z0", **_THEORY)
    b.axvspan(*sm["window_s"], color="0.9", zorder=0, label="window")
    _label(b, "t [s]", "sinkage [mm]")
    _save(fig, path)


def plot_turning(result, path: Path) -> None:
    """RP path with the no-slip circle; yaw rate vs time with the no-slip value."""
    import numpy as np

    sm, ser = result.summary, result.series
    fig, (a, b) = _figure(2)
    a.plot(ser.x, ser.y, label="model (RP)", **_MODEL)
    t0, t1 = sm["window_s"]
    w = ser[(ser.t >= t0) & (ser.t <= t1)]
    R = sm["no_slip_radius_m"]
    if R is not None and len(w) and abs(R) < 50:
        # no-slip circle through the window's first point, tangent to the heading there
        p, yaw = w.iloc[0], float(w.iloc[0].yaw)
        cx, cy = p.x - R * np.sin(yaw), p.y + R * np.cos(yaw)
        th = np.linspace(0, 2 * np.pi, 200)
        a.plot(
            cx + abs(R) * np.cos(th),
            cy + abs(R) * np.sin(th),
            label=f"no-slip circle R = {R:.3f} m",
            **_THEORY,
        )
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.set_title(
        f"turning, {sm['terrain']}, sprockets R {sm['sprocket_speeds_rad_s'][0]:g}, "
        f"L {sm['sprocket_speeds_rad_s'][1]:g} rad/s",
        fontsize=9,
    )
    a.grid(alpha=0.3)
    a.legend(fontsize=8)
    b.plot(ser.t, ser.yaw_rate, label="model yaw rate", **_MODEL)
    b.axhline(sm["no_slip_yaw_rate"], label="no-slip yaw rate", **_THEORY)
    b.axhline(
        sm["yaw_rate"], color=_MODEL["color"], linestyle=":", label=f"window mean {sm['yaw_rate']:.3f} rad/s"
    )
    b.axvspan(t0, t1, color="0.9", zorder=0, label="window")
    _label(b, "t [s]", "yaw rate [rad/s]")
    _save(fig, path)


PLOTS = {"drawbar": plot_drawbar, "sinkage": plot_sinkage, "turning": plot_turning}
"""The figure function of each rig, called as ``plot(result, path)``."""
