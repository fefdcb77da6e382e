"""The perception debug image: masks, boxes, track id and Re-ID distance d per person, lambda,
the target.

Pure OpenCV drawing on a copy of the RGB frame, so the node only converts and publishes it.
The target is green, rejected people are red, people without a feature this frame yellow; each
label is "T<track>" (or "#<index>" without a tracker) and "d=<distance>" (and "TARGET"); the
footer has lambda, the identity state and the Re-ID calls of the frame.
"""
from typing import Optional, Sequence

import cv2
import numpy as np

from followme.core.checks import check_number
from followme.core.perception.pipeline import FrameResult

TARGET_RGB = (40, 220, 40)
OTHER_RGB = (230, 50, 50)
UNKNOWN_RGB = (240, 200, 0)


def debug_image(rgb: np.ndarray, result: FrameResult, threshold: Optional[float] = None,
                calibrating: bool = False, mask_alpha: float = 0.4,
                track_ids: Optional[Sequence[Optional[int]]] = None,
                identity: Optional[str] = None) -> np.ndarray:
    """Draw a :class:`~followme.core.perception.pipeline.FrameResult` on ``rgb``; returns a new
    HxWx3 uint8.

    ``threshold``: the Re-ID threshold lambda in use (None: not calibrated); ``mask_alpha``: the
    opacity of the mask colours in [0, 1]; ``track_ids``: each person's track id (None: untracked);
    ``identity``: the track-level identity's state.
    """
    mask_alpha = check_number("mask_alpha", mask_alpha, 0.0, 1.0)
    image = np.ascontiguousarray(rgb, dtype=np.uint8).copy()
    overlay = image.copy()
    colours = [TARGET_RGB if i == result.target_index
               else UNKNOWN_RGB if person.distance is None else OTHER_RGB
               for i, person in enumerate(result.persons)]
    for person, colour in zip(result.persons, colours):
        overlay[person.instance.mask] = colour
    cv2.addWeighted(overlay, mask_alpha, image, 1.0 - mask_alpha, 0.0, dst=image)
    for i, (person, colour) in enumerate(zip(result.persons, colours)):
        is_target = i == result.target_index
        x0, y0, x1, y1 = (int(round(v)) for v in person.instance.box)
        cv2.rectangle(image, (x0, y0), (x1 - 1, y1 - 1), colour, 2)
        track = None if track_ids is None else track_ids[i]
        name = f"#{i}" if track_ids is None else ("T?" if track is None else f"T{track}")
        label = name if person.distance is None else f"{name} d={person.distance:.2f}"
        if is_target:
            label += " TARGET"
        if person.centroid_camera is not None:
            label += f" {float(np.linalg.norm(person.centroid_camera)):.1f}m"
        cv2.putText(image, label, (x0 + 2, max(14, y0 + 14)), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    colour, 1, cv2.LINE_AA)
    header = ("CALIBRATING" if calibrating else
              f"lambda={threshold:.2f}" if threshold is not None else "not calibrated")
    header += (f"  persons={len(result.persons)}  "
               f"reid={getattr(result, 'reid_calls', len(result.persons))}")
    if identity is not None and not calibrating:
        header += f"  {identity}"
    cv2.putText(image, header, (6, image.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                (255, 255, 255), 1, cv2.LINE_AA)
    return image
