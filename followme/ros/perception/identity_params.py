"""perception_node's track-level identity parameters.

:data:`IDENTITY_PARAMETERS` joins perception_node's PARAMETERS table (same convention:
followme.ros.params.Param); :func:`tracker_params` / :func:`identity_params` turn them into the
core's :class:`~followme.core.tracking.tracker.TrackerParams` / :class:`~followme.core.tracking.
identity.IdentityParams` fields, :func:`apply_live_identity` applies the live ones
(cfg/Perception.cfg).
"""
import dataclasses
import os

from followme.core.tracking.identity_params import IdentityParams
from followme.core.tracking.tracker import TrackerParams
from followme.ros.params import Param

#: the defaults' one source: the core's parameter classes
_IDENTITY, _TRACKER = IdentityParams(), TrackerParams()

IDENTITY_PARAMETERS = (
    Param("identity", "track", str, choices=("paper", "track"),
          doc="track: the target is a confirmed track (the calibration's person at once), kept "
              "through d > lambda while unambiguous, held where people cross, re-acquired where "
              "it was lost; paper: the paper's per-frame rule (least d <= lambda)"),
    Param("confirm_evidence", _IDENTITY.confirm_evidence, low=0.1, high=100.0,
          doc="evidence a track needs to become the target (full votes: frames with d at least "
              "~agree_margin under lambda; <= identity_window); live"),
    Param("agree_margin", _IDENTITY.agree_margin, low=0.01, high=1.0,
          doc="fraction of lambda a frame's d must be under lambda for a full vote "
              "(at lambda: 0; beyond: against)"),
    Param("identity_window", _IDENTITY.window, int, low=1, high=100,
          doc="judged frames a track's evidence is summed over "
              "(partial votes add up over ~1 s at 10 Hz)"),
    Param("ambiguity_radius", _IDENTITY.ambiguity_radius, low=0.05, high=10.0,
          doc="m: another person this close to the target holds it (no new measurement); live"),
    Param("max_overlap", _IDENTITY.max_overlap, low=0.0, high=1.0,
          doc="fraction of a person's box another's may cover before it is held / its frame not "
              "judged; live"),
    Param("max_hold", _IDENTITY.max_hold, low=0.1, high=600.0,
          doc="s the target may be held before it is dropped"),
    Param("outlier_tolerance", _IDENTITY.outlier_tolerance, low=0.0, high=10.0,
          doc="a tracked target's frame with d / lambda > 1 and > (1 + this) x its median "
              "stays the target's but is neither seen nor measured (a half-hidden view: "
              "biased centroid)"),
    Param("reacquire_slack", _IDENTITY.reacquire_slack, low=0.0, high=2.0,
          doc="for ~reacquire_time s after the target was lost, a new track where it can have "
              "walked to is confirmed on votes against lambda x (1 + this x m), m its median "
              "d / lambda before the loss in [1, 2]: the target back at range or "
              "from behind (0: off)"),
    Param("reacquire_time", _IDENTITY.reacquire_time, low=0.0, high=600.0,
          doc="s after a loss the re-acquisition stays open"),
    Param("reacquire_speed", _IDENTITY.reacquire_speed, low=0.0, high=10.0,
          doc="m/s: the re-acquisition gate grows from ~ambiguity_radius around the last "
              "sighting at this speed"),
    Param("reid_period", _IDENTITY.reid_period, int, low=1, high=100,
          doc="frames between Re-ID features of settled people (new, candidate, target and "
              "nearby people: every frame); live"),
    Param("track_gate", _TRACKER.position_gate, low=0.05, high=10.0,
          doc="m: the farthest a person may be from its track's prediction"),
    Param("track_min_iou", _TRACKER.min_iou, low=0.0, high=0.99,
          doc="least box IoU with a track's prediction for people without a position"),
    Param("track_min_hits", _TRACKER.min_hits, int, low=1, high=100,
          doc="detections before a new track is confirmed"),
    Param("track_max_age", _TRACKER.max_age, low=0.05, high=60.0,
          doc="s a track lives without a detection"),
)

#: live identity parameters: PARAMETERS / .cfg name -> IdentityParams field
LIVE_IDENTITY = {"confirm_evidence": "confirm_evidence", "agree_margin": "agree_margin",
                 "ambiguity_radius": "ambiguity_radius", "max_overlap": "max_overlap",
                 "reid_period": "reid_period"}


#: node parameter -> TrackerParams field
TRACKER_FIELDS = {"track_gate": "position_gate", "track_min_iou": "min_iou",
                  "track_min_hits": "min_hits", "track_max_age": "max_age"}
#: node parameter -> IdentityParams field
IDENTITY_FIELDS = {"confirm_evidence": "confirm_evidence", "identity_window": "window",
                   "ambiguity_radius": "ambiguity_radius", "max_overlap": "max_overlap",
                   "max_hold": "max_hold",
                   "reid_period": "reid_period", "agree_margin": "agree_margin",
                   "outlier_tolerance": "outlier_tolerance", "reacquire_slack": "reacquire_slack",
                   "reacquire_time": "reacquire_time", "reacquire_speed": "reacquire_speed"}


def tracker_params(p):
    """The PeopleTracker's parameters from the node's."""
    return {field: p[name] for name, field in TRACKER_FIELDS.items()}


def track_identity_kwargs(p):
    """TargetState's tracker_params / identity_params from the node's (ValueError when they
    disagree) and the last sighting's file: ``<profile>_sighting.json`` next to ~profile_path."""
    return {"tracker_params": tracker_params(p), "identity_params": identity_params(p),
            "sighting_path": sighting_path(p["profile_path"])}


def sighting_path(profile_path):
    """Where the track identity keeps the target's last sighting for a respawned node."""
    return os.path.splitext(profile_path)[0] + "_sighting.json"


def identity_params(p):
    """The TargetIdentity's parameters from the node's (ValueError when they disagree)."""
    if p["confirm_evidence"] > p["identity_window"]:
        raise ValueError(f"~confirm_evidence ({p['confirm_evidence']!r}) must be "
                         f"<= ~identity_window ({p['identity_window']!r})")
    return {field: p[name] for name, field in IDENTITY_FIELDS.items()}


def apply_live_identity(tracked, config) -> None:
    """The live identity parameters of a dynamic_reconfigure ``config`` into ``tracked`` (a
    TrackedIdentity, or None with ~identity paper); confirm_evidence is capped at the window."""
    if tracked is None:
        return
    window = tracked.identity.params.window
    if config.confirm_evidence > window:      # the window is fixed at start
        config.confirm_evidence = float(window)
    live = {field: getattr(config, name) for name, field in LIVE_IDENTITY.items()}
    tracked.identity.params = dataclasses.replace(tracked.identity.params, **live)
