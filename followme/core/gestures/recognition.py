"""Gesture commands: landmarks -> SVM class -> debounced ``follow`` / ``wait``.

* :class:`GestureClassifier`: StandardScaler + SVC (RBF, one-vs-one, as in the paper) on the
  features of :mod:`followme.core.gestures.features`; its confidence is the winner's smallest
  one-vs-one decision value (>= 1: outside every pairwise margin). Trained with scikit-learn,
  saved as ONNX (run by onnxruntime on every supported Python and scikit-learn) plus a JSON file
  (layout, classes, feature size, training command, checksum) checked before the model is run
  (:mod:`followme.core.model_file`).
* :func:`hands_in_box`: only hands whose wrist lies inside the target's box count.
* :class:`Debouncer`: a command is emitted once after ``xi`` equal consecutive outputs.
* :class:`GestureRecognizer`: the three composed for one frame.
"""

import logging

import numpy as np
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from followme.core.gestures.features import LAYOUTS, check_layout, feature_matrix
from followme.core.gestures.vocabulary import CLASSES, COMMANDS
from followme.core.model_file import OnnxModel, agreement, load_model, save_model, to_onnx

LOG = logging.getLogger(__name__)
FORMAT_VERSION = 2
#: the ONNX model's one-vs-one decision values agree with scikit-learn's within this (onnxruntime's
#: SVM computes in float32: 3.5e-6 at most on the shipped model's 7,849 training rows)
DECISION_TOLERANCE = 1e-4
OUTPUTS = (
    "label",
    "probabilities",
)  # skl2onnx's names; for this SVC: the one-vs-one decision values
RETRAIN = "retrain it with scripts/train_gestures (see data/gestures/README.md)"


class GestureModelError(ValueError):
    """A gesture model file is missing, corrupt, or not one this code runs."""


class GestureClassifier:
    """An RBF SVC (one-vs-one) with feature scaling over normalised hand landmarks.

    Trained (:meth:`fit`) it predicts with its scikit-learn pipeline; loaded (:meth:`load`) with the
    ONNX model file's onnxruntime session (``runtime``).
    """

    def __init__(
        self, layout="xy", C=10.0, gamma="scale", pipeline=None, metadata=None, runtime=None
    ):
        check_layout(layout)
        if float(C) <= 0:
            raise ValueError(f"C must be > 0, got {C}")
        self.layout = layout
        self.pipeline = pipeline or Pipeline(
            [
                ("scale", StandardScaler()),
                ("svm", SVC(kernel="rbf", C=float(C), gamma=gamma, decision_function_shape="ovo")),
            ]
        )
        self.runtime = runtime
        self.metadata = dict(metadata or {})
        self.fitted_features = None

    @property
    def classes(self):
        """Class names in the order of the SVM (sorted)."""
        if self.runtime is not None:
            return tuple(self.metadata["classes"])
        return tuple(self.pipeline.classes_)

    def fit(self, hands, classes, sample_weight=None):
        """Train on hands (n, 21, 2/3), their class names and optional row weights; returns self."""
        classes = np.asarray(classes)
        missing = sorted(set(CLASSES) - set(classes))
        if missing:
            raise ValueError(f"classes: no training rows for {missing}")
        options = (
            {}
            if sample_weight is None
            else {"svm__sample_weight": np.asarray(sample_weight, float)}
        )
        features = feature_matrix(hands, self.layout)
        self.pipeline.fit(features, classes, **options)
        self.runtime, self.fitted_features = (
            None,
            features,
        )  # the rows :meth:`save` checks the export on
        return self

    def decide(self, features):
        """(class names (n,), one-vs-one decision values (n, pairs)) of feature rows."""
        if self.runtime is not None:
            names, margins = self.runtime.run(features)
            return np.asarray(names, dtype=object), np.asarray(margins, dtype=np.float64)
        return self.pipeline.predict(features), np.atleast_2d(
            self.pipeline.decision_function(features)
        )

    def predict(self, hands):
        """(class names (n,), confidences (n,)) for hands (n, 21, 2/3)."""
        features = feature_matrix(hands, self.layout)
        if len(features) == 0:
            return np.array([], dtype=object), np.zeros(0)
        names, margins = self.decide(features)
        classes = self.classes
        pairs = [(i, j) for i in range(len(classes)) for j in range(i + 1, len(classes))]
        confidence = np.full(len(names), np.inf)
        for k, (i, j) in enumerate(pairs):
            for row, name in enumerate(names):  # libsvm: a positive value votes for class i
                if name == classes[i]:
                    confidence[row] = min(confidence[row], margins[row, k])
                elif name == classes[j]:
                    confidence[row] = min(confidence[row], -margins[row, k])
        return names, confidence

    def classify(self, hand, min_confidence=0.0):
        """(class, confidence) of one hand; ``other`` when the confidence is below the minimum."""
        names, confidence = self.predict([hand])
        name = names[0] if confidence[0] >= min_confidence else "other"
        return str(name), float(confidence[0])

    def save(self, path, check_features=None, **metadata):
        """Export the fitted pipeline to the ONNX file ``path`` (+ its JSON metadata, ``metadata``
        adds fields); the file is run on the training rows (and ``check_features``) first: every
        class must equal scikit-learn's and every decision value agree within
        :data:`DECISION_TOLERANCE`, else ValueError and nothing is written."""
        rows = [f for f in (self.fitted_features, check_features) if f is not None]
        if not rows:
            raise ValueError(
                "save needs rows to check the export on: fit first or give check_features"
            )
        features = np.concatenate(rows)
        size = len(self.pipeline.named_steps["scale"].mean_)
        model = to_onnx(self.pipeline, size).SerializeToString()
        exported = GestureClassifier(
            self.layout, runtime=OnnxModel(model), metadata={"classes": list(self.classes)}
        )
        check = agreement(
            *exported.decide(features),
            *GestureClassifier.decide(self, features),
            DECISION_TOLERANCE,
        )
        self.metadata = save_model(
            path,
            model,
            **metadata,
            format_version=FORMAT_VERSION,
            layout=self.layout,
            feature_size=size,
            classes=list(self.classes),
            export_check=dict(check, what="one-vs-one decision values"),
        )

    @classmethod
    def load(cls, path):
        """Load a model saved by :meth:`save`; :class:`GestureModelError` says what is wrong."""
        runtime, meta = load_model(
            path,
            GestureModelError,
            "gesture model",
            RETRAIN,
            required=("layout", "classes"),
            outputs=OUTPUTS,
        )
        layout = meta["layout"]
        if layout not in LAYOUTS or meta.get("feature_size", LAYOUTS[layout]) != LAYOUTS[layout]:
            raise GestureModelError(
                f"gesture model {path}: feature layout {layout!r} with {meta.get('feature_size')} "
                f"values is not one this code computes ({LAYOUTS}); {RETRAIN}"
            )
        if tuple(meta["classes"]) != tuple(sorted(CLASSES)):
            raise GestureModelError(
                f"gesture model {path} has classes {meta['classes']}, "
                f"expected {sorted(CLASSES)}; {RETRAIN}"
            )
        return cls(layout=layout, runtime=runtime, metadata=meta)


def expand_box(box, margin):
    """(x_min, y_min, x_max, y_max) of box (x, y, width, height) grown by ``margin`` x its size."""
    x, y, width, height = (float(v) for v in box)
    if width <= 0 or height <= 0:
        raise ValueError(f"box must have a positive width and height, got {box}")
    if margin < 0:
        raise ValueError(f"margin must be >= 0, got {margin}")
    return (
        x - margin * width,
        y - margin * height,
        x + (1 + margin) * width,
        y + (1 + margin) * height,
    )


def hands_in_box(hands, box, margin=0.0):
    """The hands (each 21 x 2/3, pixels) whose wrist lies inside ``box`` expanded by ``margin``."""
    x_min, y_min, x_max, y_max = expand_box(box, margin)
    return [hand for hand in hands if x_min <= hand[0][0] <= x_max and y_min <= hand[0][1] <= y_max]


class Debouncer:
    """Emits a command once after ``xi`` equal consecutive outputs (paper: xi = 5).

    Any other output (``other`` or the other command) restarts the count; :meth:`reset` (a lost
    hand, no target) does too. A command held for longer is not emitted again.
    """

    def __init__(self, xi=5, commands=COMMANDS):
        if int(xi) != xi or xi < 1:
            raise ValueError(f"xi must be an integer >= 1, got {xi!r}")
        self.xi = int(xi)
        self.commands = tuple(commands)
        self.reset()

    def reset(self):
        """Forget the current run of outputs."""
        self.current, self.count = None, 0

    def update(self, output):
        """Feed one frame's output; returns the command to emit now, or None."""
        if output is None:
            self.reset()
            return None
        if output == self.current:
            self.count += 1
        else:
            self.current, self.count = output, 1
        if self.count == self.xi and output in self.commands:
            return output
        return None


class GestureRecognizer:
    """One frame: target-box filter -> classifier (most confident hand) -> debouncer."""

    def __init__(self, classifier, debouncer, min_confidence=0.0, margin=0.1):
        if margin < 0:
            raise ValueError(f"margin must be >= 0, got {margin}")
        self.classifier = classifier
        self.debouncer = debouncer
        self.min_confidence = float(min_confidence)
        self.margin = float(margin)

    def update(self, hands, box):
        """hands: landmarks in pixels; box: the target's (x, y, w, h) or None.

        Returns (class of the frame or None when no target hand, confidence, command or None).
        """
        if box is None:
            self.debouncer.reset()
            return None, 0.0, None
        candidates = hands_in_box(hands, box, self.margin)
        if not candidates:
            self.debouncer.reset()
            return None, 0.0, None
        names, confidence = self.classifier.predict(candidates)
        best = int(np.argmax(confidence))
        name = str(names[best]) if confidence[best] >= self.min_confidence else "other"
        return name, float(confidence[best]), self.debouncer.update(name)
