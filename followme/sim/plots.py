"""Figures of a scenario run (matplotlib, Agg): the path chart and the state / Re-ID timeline.

:func:`path_chart` draws, like the paper's result figure, the map's walls and boxes, the true
target path, the other people's paths, the robot path, the move_base goals, the target estimate,
and start / finish markers. :func:`timeline_chart` draws the follower state over time above the
Re-ID distance of the best candidate against lambda. Both read a
:class:`followme.sim.metrics.ScenarioRecord` and the :class:`followme.sim.scenario.Scenario`.
"""
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

STATE_COLOURS = {"Steady": "#9e9e9e", "Follow": "#2e7d32", "Search": "#f9a825", "Wait": "#1565c0"}
STATES = ("Steady", "Follow", "Search", "Wait")


def _box_corners(box):
    c, s = math.cos(box.yaw), math.sin(box.yaw)
    hx, hy = box.size[0] / 2.0, box.size[1] / 2.0
    return [(box.center[0] + c * x - s * y, box.center[1] + s * x + c * y)
            for x, y in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]


def path_chart(record, scenario, path, metrics=None):
    """Write the path chart of one run to ``path`` (PNG)."""
    fig, ax = plt.subplots(figsize=(8, 6.5), dpi=110)
    for wall in scenario.map.walls:
        ax.plot([wall.start[0], wall.end[0]], [wall.start[1], wall.end[1]], color="#424242",
                linewidth=max(1.5, wall.thickness * 30))
    for i, box in enumerate(scenario.map.boxes):
        ax.add_patch(Polygon(_box_corners(box), closed=True, facecolor="#8d6e63",
                             edgecolor="#4e342e", alpha=0.8,
                             label="obstacles" if i == 0 else None))
    truth = record.truth
    target_id = truth[0]["target_id"]
    for k, spec in enumerate(scenario.people, start=1):
        xs = [p["x"] for s in truth for p in s["people"] if p["id"] == k]
        ys = [p["y"] for s in truth for p in s["people"] if p["id"] == k]
        if k == target_id:
            ax.plot(xs, ys, color="#c62828", linewidth=2.2, label="target (true path)")
            ax.plot(xs[0], ys[0], "o", color="#c62828", markersize=9)
            ax.plot(xs[-1], ys[-1], "*", color="#c62828", markersize=15)
        else:
            ax.plot(xs, ys, color="#7e57c2", linewidth=1.2, linestyle="--", alpha=0.8,
                    label="other people" if k == min(i for i in range(1, len(scenario.people) + 1)
                                                     if i != target_id) else None)
            ax.plot(xs[-1], ys[-1], "o", color="#7e57c2", markersize=7)
            ax.annotate(spec.name, (xs[-1], ys[-1]), fontsize=8, color="#4527a0")
    if record.poses:
        ax.plot([p[1] for p in record.poses], [p[2] for p in record.poses], ".", color="#ef9a9a",
                markersize=2.5, label="target estimate (target_pose)")
    rx = [s["robot"]["x"] for s in truth]
    ry = [s["robot"]["y"] for s in truth]
    ax.plot(rx, ry, color="#1565c0", linewidth=2.2, label="robot path")
    ax.plot(rx[0], ry[0], "s", color="#1565c0", markersize=9,
            label="start (o target, square robot)")
    ax.plot(rx[-1], ry[-1], "*", color="#1565c0", markersize=15, label="finish (stars)")
    if record.goals:
        ax.plot([g[1] for g in record.goals], [g[2] for g in record.goals], "x", color="#00838f",
                markersize=6, label="move_base goals")
    x0, y0 = scenario.map.origin
    ax.set_xlim(x0, x0 + scenario.map.size[0])
    ax.set_ylim(y0, y0 + scenario.map.size[1])
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x (m, map)")
    ax.set_ylabel("y (m, map)")
    title = f"{scenario.name}: robot following the target"
    if metrics:
        title += (f"\nfinal {metrics['final_distance_m']:.2f} m, "
                  f"min {metrics['min_distance_m']:.2f} m, "
                  f"collisions {metrics['collisions']}, "
                  f"false follow {metrics['false_follow_s']:.1f} s")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", fontsize=7, framealpha=0.85)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def timeline_chart(record, scenario, path):
    """Write the follower-state and Re-ID-distance timeline of one run to ``path`` (PNG)."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 5.5), dpi=110, sharex=True,
                                      gridspec_kw={"height_ratios": [1, 2]})
    t_end = record.truth[-1]["t"] if record.truth else scenario.duration
    for state in STATES:
        for start, end in record.episodes(state, t_end):
            top.barh(STATES.index(state), end - start, left=start, height=0.7,
                     color=STATE_COLOURS[state])
    top.set_yticks(range(len(STATES)))
    top.set_yticklabels(STATES)
    top.set_ylim(-0.6, len(STATES) - 0.4)
    top.set_title(f"{scenario.name}: follower state and Re-ID distance", fontsize=10)
    for start, end, gesture, _pid in record.gesture_intervals():  # as shown (conditions resolved)
        top.axvspan(start, end, color="#ce93d8", alpha=0.4)
        top.annotate(gesture, (start, len(STATES) - 0.5), fontsize=8, color="#6a1b9a")
    for t, text in record.events:
        for axis in (top, bottom):
            axis.axvline(t, color="#616161", linestyle=":", linewidth=1)
        top.annotate(text.split(" ")[0], (t, -0.55), fontsize=7, color="#424242", rotation=0)
    status = [s for s in record.status if s[4] == s[4]]          # NaN: nobody in view
    seen = [s for s in status if s[1]]
    unseen = [s for s in status if not s[1]]
    bottom.plot([s[0] for s in seen], [s[4] for s in seen], ".", color="#2e7d32", markersize=3,
                label="best candidate d, identified as target")
    bottom.plot([s[0] for s in unseen], [s[4] for s in unseen], ".", color="#c62828", markersize=3,
                label="best candidate d, rejected (d > lambda)")
    lam = [s for s in record.status if s[5] == s[5]]
    bottom.step([s[0] for s in lam], [s[5] for s in lam], where="post", color="black",
                linewidth=1.2, label="lambda = mu_d + k sigma_d")
    bottom.set_xlabel("time (s, simulated)")
    bottom.set_ylabel("Re-ID distance d")
    bottom.set_xlim(0, t_end)
    bottom.grid(True, alpha=0.3)
    bottom.legend(loc="upper left", fontsize=7, framealpha=0.85)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
