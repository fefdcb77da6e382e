"""The calibration plot: distances of the threshold set and lambda (the paper's threshold figure).

Written as a PNG next to the profile after a calibration, so an operator can see whether the
threshold sits clear of the target's own distances.
"""
import numpy as np

from followme.core.target.model import split_indices


def write_calibration_plot(model, features, path, split=2.0 / 3.0):
    """Plot d(x) of each calibration sample (both parts of ``split``) against lambda;
    save ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    features = np.asarray(features, dtype=np.float32)
    calibration_idx, threshold_idx = split_indices(len(features), split)
    distances = model.distance(features)
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=100)
    ax.scatter(calibration_idx, distances[calibration_idx], s=12, label="mu/sigma set (2/3)",
               color="0.6")
    ax.scatter(threshold_idx, distances[threshold_idx], s=16, label="threshold set (1/3)",
               color="tab:blue")
    ax.axhline(model.threshold, color="tab:red",
               label=f"lambda = mu_d + {model.k:.1f} sigma_d = {model.threshold:.2f}")
    ax.axhline(model.mu_d, color="tab:blue", linestyle="--", linewidth=0.8,
               label=f"mu_d = {model.mu_d:.2f}")
    ax.set_xlabel("calibration frame")
    ax.set_ylabel("Re-ID distance d")
    ax.set_title(f"followme calibration ({model.extractor_name}, D={model.dim})")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path

