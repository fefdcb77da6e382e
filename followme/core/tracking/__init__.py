"""People tracking and track-level identity (ROS-free).

* :mod:`~followme.core.tracking.boxes`: image-box overlap measures (IoU, coverage).
* :mod:`~followme.core.tracking.timed_filter`: the constant-velocity track filter with real time
  steps that every norfair tracker here (camera and laser) uses.
* :mod:`~followme.core.tracking.norfair_tracker`: :class:`NorfairTracker`, the norfair wrapper
  of both trackers (overrides, reset, time order, timed deaths, hit counting).
* :mod:`~followme.core.tracking.tracker`: :class:`PeopleTracker`, tracks with ids across frames
  built on norfair (association by predicted map position when depth gives one, image-box IoU
  when not; a constant-velocity filter per track; births confirmed after a few hits; deaths after
  a timeout).
* :mod:`~followme.core.tracking.identity`: :class:`TargetIdentity`, which track is the target,
  judged over a track's frames from the paper's per-frame distance d / lambda; which tracks need
  Re-ID features this frame.
* :mod:`~followme.core.tracking.calibration`: :class:`CalibrationTrack`, the one person a
  calibration follows in a crowd.

It may import numpy, scipy, norfair (and filterpy) and :mod:`followme.core.checks`; nothing from
ROS, :mod:`followme.ros`, :mod:`followme.sim` or :mod:`followme.tools`, and no other core
subpackage (it gets distances and positions as plain numbers, so perception and target may use it).
"""
