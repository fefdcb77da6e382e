"""The perception debug image: masks, boxes, Re-ID distance d per person, lambda, the target.

Pure OpenCV drawing on a copy of the RGB frame, so the node only converts and publishes it.
The target is green, rejected people are red; each label is "d=<distance>" (and "TARGET").
"""
import cv2
import numpy as np

TARGET_RGB = (40, 220, 40)
OTHER_RGB = (230, 50, 50)
UNKNOWN_RGB = (240, 200, 0)


def debug_image(rgb, result, threshold=None, calibrating=False, mask_alpha=0.4):
    """Draw a :class:`followme.core.perception.pipeline.FrameResult` on ``rgb``; returns a new HxWx3 uint8."""
    image = np.ascontiguousarray(rgb, dtype=np.uint8).copy()
    overlay = image.copy()
    for i, person in enumerate(result.persons):
        colour = (TARGET_RGB if i == result.target_index
                  else UNKNOWN_RGB if person.distance is None else OTHER_RGB)
        overlay[person.instance.mask] = colour
    cv2.addWeighted(overlay, mask_alpha, image, 1.0 - mask_alpha, 0.0, dst=image)
    for i, person in enumerate(result.persons):
        is_target = i == result.target_index
        colour = TARGET_RGB if is_target else UNKNOWN_RGB if person.distance is None else OTHER_RGB
        x0, y0, x1, y1 = (int(round(v)) for v in person.instance.box)
        cv2.rectangle(image, (x0, y0), (x1 - 1, y1 - 1), colour, 2)
        label = "#%d" % i if person.distance is None else "#%d d=%.2f" % (i, person.distance)
        if is_target:
            label += " TARGET"
        if person.centroid_camera is not None:
            label += f" {float(np.linalg.norm(person.centroid_camera)):.1f}m"
        cv2.putText(image, label, (x0 + 2, max(14, y0 + 14)), cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1,
                    cv2.LINE_AA)
    header = ("CALIBRATING" if calibrating else
              f"lambda={threshold:.2f}" if threshold is not None else "not calibrated")
    header += "  persons=%d" % len(result.persons)
    cv2.putText(image, header, (6, image.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1,
                cv2.LINE_AA)
    return image
