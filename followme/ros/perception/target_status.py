"""perception_node's followme/TargetStatus message: one per processed frame."""
import numpy as np

from followme.msg import TargetStatus

NAN = float("nan")


def target_status(stamp, frame_id, result, model, tracking=False, tracked=False,
                  update=None) -> TargetStatus:
    """One TargetStatus: ``result`` a FrameResult (None: a skipped frame), ``model`` the target
    model (None: not calibrated), ``tracked`` whether the identity is track-level, ``update`` the
    frame's TargetUpdate (its ``identity``)."""
    msg = TargetStatus()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.calibrated = model is not None
    msg.seen = bool(result is not None and result.target_index is not None)
    msg.tracking = bool(tracking)
    msg.persons = len(result.persons) if result is not None else 0
    msg.target_index = (-1 if result is None or result.target_index is None
                        else int(result.target_index))
    ident = result.identification if result is not None else None
    msg.threshold = model.threshold if model is not None else NAN
    distances = np.sort(np.asarray([] if ident is None else ident.distances, float))
    distances = distances[np.isfinite(distances)]  # people without a feature this frame: NaN
    msg.distance = float(distances[0]) if len(distances) else NAN
    msg.gap_to_next = float(distances[1] - distances[0]) if len(distances) > 1 else NAN
    identity = None if update is None else update.identity
    msg.state = ("paper" if not tracked
                 else (identity.state if identity is not None else "searching"))
    msg.track_id = -1 if identity is None or identity.track_id is None else int(identity.track_id)
    if identity is not None:
        msg.evidence, msg.confidence = float(identity.evidence), float(identity.confidence)
    else:
        msg.evidence = msg.confidence = 0.0 if tracked else NAN
    msg.reid_calls = int(getattr(result, "reid_calls", 0)) if result is not None else 0
    return msg
