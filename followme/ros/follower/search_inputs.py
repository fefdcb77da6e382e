"""follower_node's moving-search inputs (map, people to keep d_safe from, sightings) and ~params.

:class:`SearchInputs` subscribes to ``~map_topic`` (nav_msgs/OccupancyGrid, latched), to
``persons`` (perception's visualization_msgs/MarkerArray: one CYLINDER per person seen, in the
map frame), to ``~laser_people_topic`` (a laser's people, geometry_msgs/PoseArray in the map
frame; the search's ``Glance``) and to ``target_status`` (followme/TargetStatus, one per
processed frame) and hands them to :class:`followme.core.follower.fsm.FollowerStateMachine` as an
:class:`~followme.core.follower.occupancy.OccupancyGrid`, a tuple of positions and the latest
sighting: the ``target_pose`` of a frame whose status says ``seen`` (a pose with no status of its
own stamp, e.g. laser_node's ``fused_target_pose``: one within 0.1 s of a seen frame;
:class:`followme.core.follower.sightings.SightingMatcher`), so the last seen spot and the motion
prediction never come from the filter's extrapolation. A ``target_status`` with a zero, future,
stale (older than ``~target_timeout``) or out-of-order stamp is rejected (counted, named on
/diagnostics). Until the first status arrives every target_pose counts as seen (perception without
``target_status``); after it, no status for ``~target_timeout`` means perception is silent (camera
outage, node down) and the search does not drive, it only turns in place. Without a map the
search is the in-place sweep, and :meth:`SearchInputs.report` says so on /diagnostics. What the
camera sees (``~camera_fov``, ``~camera_range``: followme.ros.camera_view, the same in every node
that needs it; with ``~camera_fov`` 0 the fov comes from ``camera/color/camera_info``) goes into
the machine's config (:meth:`SearchInputs.with_camera`).
:data:`PARAMETERS` is the search's part of follower_node's PARAMETERS table.
"""
import dataclasses
import math
import threading

import rospy
from geometry_msgs.msg import PoseArray
from nav_msgs.msg import OccupancyGrid as OccupancyGridMsg
from visualization_msgs.msg import Marker, MarkerArray

from followme.core.follower.interface import FollowerConfig
from followme.core.follower.occupancy import OccupancyGrid
from followme.core.follower.sightings import SightingMatcher
from followme.core.time_sanity import StampGuard
from followme.msg import TargetStatus
from followme.ros.camera_view import CAMERA_PARAMETERS, CameraViewSource, view_from_params
from followme.ros.conversions import quaternion_yaw
from followme.ros.node_start import clock_catch_up
from followme.ros.params import Param

#: the defaults of the FollowerConfig fields come from FollowerConfig itself (one source)
_CONFIG = FollowerConfig(d_safe=1.0, follow_distance=1.5)

#: the moving search's ~params (follower_node appends them to its table)
PARAMETERS = (
    Param("moving_search", _CONFIG.moving_search, bool,
          "with a map: search at the last seen spot, a look-out on the prediction and look-outs "
          "over the places the target can be hidden in, then the sweep (false: the sweep only)"),
    Param("map_topic", "/map", str, "nav_msgs/OccupancyGrid topic (latched) of the moving search"),
    Param("search_goal_tolerance", _CONFIG.search_goal_tolerance,
          doc="m, a search goal is reached this close", positive=True, high=5.0),
    Param("search_goal_timeout", _CONFIG.search_goal_timeout,
          doc="s, a search goal not reached by then is given up",
          positive=True, high=300.0),
    Param("search_max_time", _CONFIG.search_max_time,
          doc="s, the moving part of a search ends after this (then the sweep)",
          positive=True, high=600.0),
    Param("search_max_distance", _CONFIG.search_max_distance,
          doc="m, no search goal farther than this from where the search started",
          positive=True, high=100.0),
    Param("search_clearance", _CONFIG.search_clearance,
          doc="m, search goals keep this far from walls (about the robot radius)",
          positive=True, high=2.0),
    Param("search_look_time", _CONFIG.search_look_time,
          doc="s, watching at the look-out, turned to the prediction", low=0.0,
          high=60.0),
    Param("search_max_uncertainty", _CONFIG.search_max_uncertainty,
          doc="m, no look-out when the prediction's std is larger",
          positive=True, high=50.0),
    Param("prediction_horizon", _CONFIG.prediction_horizon,
          doc="s, the predicted target keeps walking this long after the last "
          "sighting", low=0.0, high=60.0),
    Param("prediction_keep", _CONFIG.prediction_keep,
          doc="s, the prediction is kept this long after the last sighting",
          positive=True, high=600.0),
    Param("people_timeout", 1.0,
          doc="s, people markers (and laser people) older than this are forgotten",
          positive=True, high=10.0),
    Param("laser_people_topic", "", str, "geometry_msgs/PoseArray of the people a laser tracks "
          "(laser_node's laser_people): the search turns the camera to those near the last "
          "sighting out of its view; '' = none (followme.launch sets it with a scan)",
          allow_empty=True),
) + CAMERA_PARAMETERS
#: the ~params that are FollowerConfig fields of the same name
CONFIG_FIELDS = ("moving_search", "search_goal_tolerance", "search_goal_timeout",
                 "search_max_time", "search_max_distance", "search_clearance", "search_look_time",
                 "search_max_uncertainty", "prediction_horizon", "prediction_keep")


def config_fields(params):
    """The FollowerConfig keyword arguments of the search from the node's ``params`` (the camera's
    view before any camera_info: :meth:`SearchInputs.with_camera` brings it up to date)."""
    return dict({name: params[name] for name in CONFIG_FIELDS}, search_speed=params["v_max"],
                camera=view_from_params(params))


def grid_from_msg(msg, map_frame):
    """The OccupancyGrid of a nav_msgs/OccupancyGrid in ``map_frame``; ValueError says
    what is wrong."""
    frame = msg.header.frame_id.lstrip("/")
    if frame != map_frame:
        raise ValueError(f"in frame '{frame}', not '{map_frame}'")
    info, origin = msg.info, msg.info.origin
    return OccupancyGrid(msg.data, info.width, info.height, info.resolution,
                         (origin.position.x, origin.position.y, quaternion_yaw(origin.orientation)))


def people_from_markers(msg, map_frame):
    """Positions (x, y) of the CYLINDER markers added in ``map_frame`` (others ignored)."""
    return tuple((m.pose.position.x, m.pose.position.y) for m in msg.markers
                 if m.type == Marker.CYLINDER and m.action == Marker.ADD
                 and m.header.frame_id.lstrip("/") == map_frame
                 and math.isfinite(m.pose.position.x) and math.isfinite(m.pose.position.y))


class SearchInputs:
    """The latest map and people for the search (thread-safe; callbacks run in rospy's threads)."""

    def __init__(self, params, map_frame, rejections, on_frame=None, on_persons=None):
        self.map_frame = map_frame
        # called with each accepted target_status (follower_node's frame step)
        self.frame_hook = on_frame
        # called with the stamp of each persons array (None: no stamped marker)
        self.persons_hook = on_persons
        self.rejections = rejections
        self.sightings = SightingMatcher()
        self.clock_catch_up = clock_catch_up(params["stamp_tolerance"])
        self.status_stamps = StampGuard(params["stamp_tolerance"], max_age=params["target_timeout"],
                                        what="target_status stamp")
        self.target_timeout = params["target_timeout"]
        self._status_stamp = None    # the last accepted target_status stamp
        self.topic = rospy.resolve_name(params["map_topic"])
        self.people_timeout = params["people_timeout"]
        self.moving = params["moving_search"]
        self.camera = CameraViewSource(params, what="follower")
        self._lock = threading.Lock()
        self.grid = None             # the OccupancyGrid; None: the in-place search only
        self._grid_info = f"none on {self.topic}: in-place search only"
        self._people = ((), None)    # (positions, receive time)
        self._candidates = ((), None)   # laser people: (positions, receive time)
        rospy.Subscriber(params["map_topic"], OccupancyGridMsg, self.on_map, queue_size=1)
        self.laser_topic = (params["laser_people_topic"]
                            and rospy.resolve_name(params["laser_people_topic"]))
        if self.laser_topic:
            rospy.Subscriber(params["laser_people_topic"], PoseArray, self.on_laser_people,
                             queue_size=1)
        rospy.Subscriber("persons", MarkerArray, self.on_persons, queue_size=1)
        rospy.Subscriber("target_status", TargetStatus, self.on_status, queue_size=5)

    def on_map(self, msg):
        try:
            grid = grid_from_msg(msg, self.map_frame)
            grid.clearance_map()     # here, not in the control tick of the first search
        except ValueError as exc:
            rospy.logwarn(f"follower: map on {self.topic} rejected: {exc}")
            return
        info = f"{grid.width} x {grid.height} cells of {grid.resolution:.3f} m"
        with self._lock:
            self.grid, self._grid_info = grid, info
        rospy.loginfo(f"follower: map for the moving search: {info}")

    def on_persons(self, msg):
        people = people_from_markers(msg, self.map_frame)
        stamps = [m.header.stamp.to_sec() for m in msg.markers
                  if m.action == Marker.ADD and not m.header.stamp.is_zero()]
        with self._lock:
            self._people = (people, rospy.get_time())
        if self.persons_hook is not None:
            self.persons_hook(max(stamps) if stamps else None)

    def on_laser_people(self, msg):
        frame = msg.header.frame_id.lstrip("/")
        people = tuple((p.position.x, p.position.y) for p in msg.poses
                       if math.isfinite(p.position.x) and math.isfinite(p.position.y))
        if frame != self.map_frame or len(people) != len(msg.poses):
            self.rejections.reject("laser_people", f"in frame '{frame}' (not '{self.map_frame}')" if
                                   frame != self.map_frame else "a non-finite position")
            return
        with self._lock:
            self._candidates = (people, rospy.get_time())

    def on_status(self, msg):
        """A target_status that passes the stamp rule gives its frame's ``seen`` to the matcher."""
        try:
            if msg.header.stamp.is_zero():
                raise ValueError("no stamp (0)")
            stamp = msg.header.stamp.to_sec()
            now = self.clock_catch_up.now_for(stamp)
            with self._lock:
                self.status_stamps.check(stamp, now)
                self.sightings.add_status(bool(msg.seen), stamp)
                self._status_stamp = stamp
        except ValueError as exc:      # StampError included
            self.rejections.reject("target_status", str(exc))
            return
        if self.frame_hook is not None:
            self.frame_hook(msg)

    def add_pose(self, x, y, stamp):
        """An accepted target_pose (map frame): a sighting when its frame's status said seen."""
        with self._lock:
            self.sightings.add_pose(x, y, stamp)

    def sighting(self, now):
        """``(reported, latest, perceiving)`` at ``now``, the Observation's sightings / sighting /
        perceiving: whether target_status arrives (then only ``latest``, the newest sighting or
        None, feeds the last seen spot), and whether perception is reporting: its last status no
        older than ``~target_timeout`` (True before any status: perception without
        target_status)."""
        with self._lock:
            reported, latest, stamp = (self.sightings.has_status, self.sightings.latest,
                                       self._status_stamp)
        return reported, latest, not reported or (stamp is not None
                                                  and now - stamp <= self.target_timeout)

    def with_camera(self, config):
        """``config`` (a FollowerConfig) with the camera's view now (``config`` if unchanged)."""
        view = self.camera.view()
        if view == config.camera:
            return config
        rospy.loginfo(f"follower: the search's camera view: {self.camera.describe()}")
        return dataclasses.replace(config, camera=view)

    def reset(self):
        """Forget the sightings (the follower restarts its state machine)."""
        with self._lock:
            self.sightings.reset()
            self.status_stamps.reset()
            self._status_stamp = None

    def people(self, now, laser=False):
        """The people seen (``laser``: the laser's people) no more than ``~people_timeout`` before
        ``now``."""
        with self._lock:
            people, seen = self._candidates if laser else self._people
        return people if seen is not None and now - seen <= self.people_timeout else ()

    def report(self, stat, machine):
        """Add the search's lines to a diagnostic status."""
        stat.add("search map",
                 self._grid_info if self.moving else "moving search off (~moving_search)")
        stat.add("search step", machine.substate or "-")
        stat.add("camera view", self.camera.describe())
        now = rospy.get_time()
        stat.add("laser people", f"{len(self.people(now, laser=True))} on {self.laser_topic}"
                 if self.laser_topic else "none (~laser_people_topic empty)")
        reported, latest, perceiving = self.sighting(now)
        stat.add("last sighting", "none" if latest is None else
                 f"({latest[0]:.2f}, {latest[1]:.2f}) {now - latest[2]:.2f} s ago")
        stat.add("sightings from",
                 "target_status seen" if reported else "target_pose (no target_status yet)")
        stat.add("perception reporting",
                 "yes" if perceiving else "no: the search turns in place only")
