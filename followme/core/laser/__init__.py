"""People from a 2D laser scanner's legs (ROS-free).

* :mod:`~followme.core.laser.scan`: :class:`Scan` (a sensor_msgs/LaserScan's numbers) -> points in
  the scan's frame (invalid, out-of-limits, NaN and inf ranges dropped) -> clusters of points
  closer than a jump distance.
* :mod:`~followme.core.laser.features`: per-cluster geometric features (points, spread, width,
  length, linearity, circularity, radius, boundary regularity, mean curvature, distance, ...).
* :mod:`~followme.core.laser.classifier`: :class:`LegClassifier`, a scikit-learn ensemble over
  those features, saved as ONNX (run by onnxruntime) with checked JSON metadata.
* :mod:`~followme.core.laser.detector`: :class:`LegDetector`, one scan -> legs with their leg
  probability -> legs paired into person candidates.
* :mod:`~followme.core.laser.tracker`: :class:`LaserPeopleTracker`, person candidates tracked
  across scans (norfair, time-based constant-velocity filter) in the scan's frame or in a fixed
  frame whose transform the caller supplies.
* :mod:`~followme.core.laser.fusion`: :class:`TargetFusion`, the camera's identified target
  associated to a laser track: the laser's position while the camera sees it, the laser track
  alone while it is out of view and the association unambiguous.

It may import numpy, scipy, scikit-learn, onnx, norfair (and filterpy) and
:mod:`followme.core.checks`, :mod:`followme.core.camera_view` (the fusion's in-view test),
:mod:`followme.core.model_file` and :mod:`followme.core.tracking` (the timed track filter); nothing
from ROS, :mod:`followme.ros`, :mod:`followme.sim` or :mod:`followme.tools`. A ROS message is read
by attribute (:meth:`Scan.from_message`), never imported.
"""
