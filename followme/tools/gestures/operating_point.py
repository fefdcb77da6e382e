"""Choosing the confidence floor and the debouncer xi from per-frame precision / recall.

A frame whose SVM confidence is below ``min_confidence`` counts as ``other``; a command is
emitted after ``xi`` equal consecutive frames
(:class:`followme.core.gestures.recognition.Debouncer`).

* :func:`threshold_curves`: per-frame precision and recall of each command, ``other`` recall
  and the false-command rate of ``other`` frames, against the floor.
* :func:`command_probability`: the chance that ``n`` frames drawn from a per-frame class
  distribution contain ``xi`` equal consecutive command frames (exact, by dynamic programming
  over the debouncer's state). With one distribution per held shape (a photo seen through
  several jittered frames, a recording) this gives both requirements of the node:
  a held command accepted within 1 s (10 frames at ~10 Hz) and an ``other`` shape held 5 s
  (50 frames) giving no command.
* :func:`save_curves_png`: the curves, and the chosen floor.
"""
import numpy as np

from followme.core.gestures.vocabulary import COMMANDS, OTHER

FRAME_RATE_HZ = 10.0        # gesture_node's ~max_rate
ACCEPT_WITHIN_S = 1.0
OTHER_HELD_S = 5.0


def floor_names(names, confidence, floor):
    """Class names with ``other`` where the confidence is below ``floor``."""
    return np.where(np.asarray(confidence) >= floor, np.asarray(names), OTHER)


def threshold_curves(true, names, confidence, floors):
    """{"floor", "<command>_precision", "<command>_recall", "other_recall", "false_command"}: arrays
    over ``floors`` (false_command: fraction of true ``other`` frames read as a command; NaN where
    undefined: no frame of the class, or none predicted as it)."""
    true = np.asarray(true)
    curves = {"floor": np.asarray(floors, dtype=float)}
    for key in ([f"{c}_{m}" for c in COMMANDS for m in ("precision", "recall")]
                + ["other_recall", "false_command"]):
        curves[key] = np.zeros(len(floors))
    for k, floor in enumerate(floors):
        predicted = floor_names(names, confidence, floor)
        for command in COMMANDS:
            said, meant = predicted == command, true == command
            hits = np.sum(said & meant)
            curves[f"{command}_precision"][k] = hits / np.sum(said) if said.any() else np.nan
            curves[f"{command}_recall"][k] = hits / np.sum(meant) if meant.any() else np.nan
        others = true == OTHER
        curves["other_recall"][k] = np.mean(predicted[others] == OTHER) if others.any() else np.nan
        curves["false_command"][k] = (np.mean(np.isin(predicted[others], COMMANDS))
                                      if others.any() else np.nan)
    return curves


def command_probability(distribution, xi, frames, command=None):
    """P(``frames`` i.i.d. frames give a command): some command (or ``command`` only) seen
    ``xi`` times in a row. ``distribution``: {class: per-frame probability} (sums to <= 1; the
    rest is ``other`` / no hand, which restarts the count)."""
    if int(xi) < 1 or int(frames) < 0:
        raise ValueError(f"xi must be >= 1 and frames >= 0, got {xi}, {frames}")
    commands = [c for c in COMMANDS if distribution.get(c, 0.0) > 0]
    # state: (command, run length < xi) -> probability; "none" = no run; fired mass absorbed
    state = {None: 1.0}
    fired = {c: 0.0 for c in COMMANDS}
    for _ in range(int(frames)):
        nxt = {None: 0.0}
        for key, mass in state.items():
            if mass == 0.0:
                continue
            rest = 1.0
            for c in commands:
                p = distribution[c]
                rest -= p
                run = key[1] + 1 if key is not None and key[0] == c else 1
                if run >= xi:
                    fired[c] += mass * p
                else:
                    nxt[(c, run)] = nxt.get((c, run), 0.0) + mass * p
            nxt[None] += mass * max(0.0, rest)
        state = nxt
    return fired[command] if command is not None else float(sum(fired.values()))


def frame_distribution(predicted):
    """{class: fraction} of one held shape's frames (``predicted`` class names)."""
    predicted = np.asarray(predicted)
    return {c: float(np.mean(predicted == c)) for c in COMMANDS}


def held_shape_rates(shapes, xi, rate_hz=FRAME_RATE_HZ):
    """(accept rate of the meant command within 1 s, false-command rate of ``other`` held 5 s).

    ``shapes``: [(true class, predicted class names of that shape's frames)], one per held
    shape. Each shape's frames are taken as i.i.d. draws from its own class distribution.
    """
    accept = int(round(ACCEPT_WITHIN_S * rate_hz))
    held = int(round(OTHER_HELD_S * rate_hz))
    accepted, false = [], []
    for true, predicted in shapes:
        distribution = frame_distribution(predicted)
        if true in COMMANDS:
            accepted.append(command_probability(distribution, xi, accept, command=true))
        else:
            false.append(command_probability(distribution, xi, held))
    return (float(np.mean(accepted)) if accepted else np.nan,
            float(np.mean(false)) if false else np.nan)


def save_curves_png(curves, path, chosen=None, title="per-frame precision / recall"):
    """Plot :func:`threshold_curves` (a dict, or {label: dict} for several data sets)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sets = curves if "floor" not in curves else {"": curves}
    figure, axes = plt.subplots(1, len(sets), figsize=(5.2 * len(sets), 4.0), squeeze=False)
    for ax, (label, curve) in zip(axes[0], sets.items()):
        for key, style in (("wait_precision", "b-"), ("wait_recall", "b--"),
                           ("follow_precision", "r-"), ("follow_recall", "r--"),
                           ("other_recall", "g-"), ("false_command", "k:")):
            if not np.all(np.isnan(curve[key])):
                ax.plot(curve["floor"], curve[key], style, label=key.replace("_", " "))
        if chosen is not None:
            ax.axvline(chosen, color="grey", lw=0.8)
        ax.set_xlabel("min_confidence (SVM one-vs-one margin)")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
        ax.set_title(f"{title} {label}".strip())
        ax.legend(fontsize=7, loc="lower left")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
