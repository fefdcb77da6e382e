"""Evaluation of the gesture classifier: Table-I metrics, cross-validation, false commands.

* :func:`metrics` / :func:`format_table`: per-class precision, recall, F1 and accuracy (the
  paper's Table I), :func:`confusion_counts` / :func:`format_confusion` and
  :func:`save_confusion_png` (matplotlib, Agg).
* :func:`cross_validate`: grouped K-fold (groups = recordings / people, never rows) with the
  full training recipe (synthetic shapes are made from the training folds only).
* :func:`false_command_study`: how often hand shapes the model was *not* trained on come out
  as ``follow`` / ``wait``: each synthetic family in turn is left out of training and made
  from held-out recordings; the MediaPipe golden landmarks are never trained on.
"""
import numpy as np
from sklearn.metrics import confusion_matrix, precision_recall_fscore_support
from sklearn.model_selection import GroupKFold

from followme.core.gestures.features import normalise_landmarks
from followme.core.gestures.vocabulary import CLASSES, COMMANDS
from followme.tools.gestures.synthesis import FAMILIES, synthesise
from followme.tools.gestures.training import train

GOLDEN_ASPECTS = (4.0 / 3.0, 1.0, 3.0 / 4.0)   # image width / height: the golden sizes are unknown


def metrics(true, predicted, classes=CLASSES):
    """{"accuracy", "per_class": {class: {"precision", "recall", "f1"}}, "n"}."""
    true, predicted = np.asarray(true), np.asarray(predicted)
    if len(true) != len(predicted) or len(true) == 0:
        raise ValueError("true and predicted must be non-empty and of equal length")
    precision, recall, f1, _ = precision_recall_fscore_support(
        true, predicted, labels=list(classes), zero_division=0)
    per_class = {name: {"precision": float(p), "recall": float(r), "f1": float(f)}
                 for name, p, r, f in zip(classes, precision, recall, f1)}
    return {"accuracy": float(np.mean(true == predicted)), "per_class": per_class, "n": len(true)}


def format_table(report):
    """The metrics as a plain-text table like the paper's Table I."""
    lines = ["{:<8} {:>9} {:>7} {:>6}".format("class", "precision", "recall", "F1")]
    for name, row in report["per_class"].items():
        lines.append("{:<8} {:9.3f} {:7.3f} {:6.3f}".format(name, row["precision"], row["recall"],
                                                             row["f1"]))
    lines.append("accuracy {:.3f}  (n = {})".format(report["accuracy"], report["n"]))
    return "\n".join(lines)


def confusion_counts(true, predicted, classes=CLASSES):
    """{true class: {predicted class: count}} over ``classes``."""
    matrix = confusion_matrix(true, predicted, labels=list(classes))
    return {a: {b: int(matrix[i, j]) for j, b in enumerate(classes)} for i, a in enumerate(classes)}


def format_confusion(counts):
    """:func:`confusion_counts` as a text table (rows: true, columns: predicted)."""
    classes = list(counts)
    lines = ["true \\ predicted " + " ".join(f"{c:>7}" for c in classes)]
    for name in classes:
        lines.append(f"{name:<17} " + " ".join(f"{counts[name][c]:7d}" for c in classes))
    return "\n".join(lines)


def save_confusion_png(true, predicted, path, classes=CLASSES, title="gesture classifier"):
    """Write the confusion matrix (rows: true, columns: predicted) as a PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    matrix = confusion_matrix(true, predicted, labels=list(classes))
    figure, axes = plt.subplots(figsize=(4.2, 3.8))
    axes.imshow(matrix, cmap="Blues")
    for (i, j), value in np.ndenumerate(matrix):
        axes.text(j, i, str(value), ha="center", va="center",
                  color="white" if value > matrix.max() / 2 else "black")
    axes.set_xticks(range(len(classes)), classes)
    axes.set_yticks(range(len(classes)), classes)
    axes.set_xlabel("predicted")
    axes.set_ylabel("true")
    axes.set_title(title)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def predict_with_confidence(model, hands, min_confidence):
    """Class names, with ``other`` where the confidence is below ``min_confidence``."""
    names, confidence = model.predict(hands)
    return np.where(confidence >= min_confidence, names, "other")


def cross_validate(hands, classes, groups, folds=5, weights=None, **train_options):
    """Out-of-fold (class names, confidences) of grouped K-fold cross-validation.

    ``groups``: one id per row (a recording, a person): no group is in two folds.
    ``weights``: optional per-row sample weights; ``train_options`` go to :func:`train`.
    """
    classes = np.asarray(classes)
    names = np.empty(len(classes), dtype=object)
    confidence = np.zeros(len(classes))
    for train_rows, test_rows in GroupKFold(n_splits=folds).split(hands, classes, groups):
        model = train(hands[train_rows], classes[train_rows],
                      weights=None if weights is None else np.asarray(weights)[train_rows],
                      **train_options)
        names[test_rows], confidence[test_rows] = model.predict(hands[test_rows])
    return names.astype(str), confidence


def command_rate(model, hands, min_confidence):
    """Fraction of ``hands`` classified as a command (``follow`` or ``wait``)."""
    return float(np.mean(np.isin(predict_with_confidence(model, hands, min_confidence), COMMANDS)))


def golden_hands(normalised_hands):
    """The golden landmarks (normalised image units) in pixels at every aspect ratio tried."""
    return np.concatenate([np.asarray(normalised_hands) * [aspect, 1.0, aspect]
                           for aspect in GOLDEN_ASPECTS])


def false_command_study(hands, classes, groups, golden, golden_expected, min_confidence,
                        per_family=250, seed=0):
    """Rows (shape, n, rates...) of command rates on shapes left out of training.

    Real rows are split in two by recording; models train on one half and the shapes are made
    from the other. Columns: real-only model at confidence 0 and ``min_confidence``, widened
    model (every family but the tested one) at 0 and ``min_confidence``.
    """
    classes = np.asarray(classes)
    train_rows, test_rows = next(GroupKFold(n_splits=2).split(hands, classes, groups))
    fit_hands, fit_classes = hands[train_rows], classes[train_rows]
    test_open = np.array([normalise_landmarks(h)
                          for h in hands[test_rows][classes[test_rows] == "wait"]])
    test_fist = np.array([normalise_landmarks(h)
                          for h in hands[test_rows][classes[test_rows] == "follow"]])
    rng = np.random.default_rng(seed + 1)
    real_only = train(fit_hands, fit_classes, families=(), seed=seed)
    rows = []
    for family in FAMILIES:
        shapes = synthesise(test_open, test_fist, family, per_family, rng)
        widened = train(fit_hands, fit_classes, families=tuple(f for f in FAMILIES if f != family),
                        per_family=per_family, seed=seed)
        rows.append((family, len(shapes)) + tuple(
            command_rate(m, shapes, c)
            for m in (real_only, widened) for c in (0.0, min_confidence)))
    expected = np.tile(np.asarray(golden_expected), len(GOLDEN_ASPECTS))
    shapes = golden_hands(golden)[expected == "other"]
    widened = train(fit_hands, fit_classes, per_family=per_family, seed=seed)
    rows.append(("golden (non-fist)", len(shapes)) + tuple(
        command_rate(m, shapes, c) for m in (real_only, widened) for c in (0.0, min_confidence)))
    return rows


def format_false_commands(rows, min_confidence):
    """The :func:`false_command_study` rows as a text table."""
    head = "{:<18} {:>4} {:>10} {:>10} {:>10} {:>10}".format(
        "held-out shape", "n", "real", "real+conf", "widened", "wide+conf")
    lines = [head, f"(command rate; conf = min confidence {min_confidence:.2f})"]
    for row in rows:
        lines.append("{:<18} {:4d} {:10.3f} {:10.3f} {:10.3f} {:10.3f}".format(*row))
    return "\n".join(lines)
