"""rviz markers and poses of laser_node: person candidates, tracks and the fused target.

After a DELETEALL, in the fixed frame: ns ``laser_candidates`` (a small SPHERE per person
candidate of the scan, yellow), ns ``laser_tracks`` (a CYLINDER per live track: confirmed
people blue, static tracks grey, tentative ones thin and pale) with ns ``laser_track_labels``
(``L<id>``, ``static`` where static), and ns ``laser_target`` (the fused target: a green
CYLINDER, labelled with its source). ``laser_people`` is a PoseArray of the confirmed, non-static
tracks (heading = walking direction, 0 when standing).
"""
import math

from geometry_msgs.msg import Pose, PoseArray
from visualization_msgs.msg import Marker, MarkerArray

from followme.ros.conversions import yaw_quaternion

HEIGHT = 1.0
RADIUS = 0.2
COLOURS = {"candidate": (0.94, 0.78, 0.0, 0.9), "person": (0.2, 0.4, 1.0, 0.6),
           "static": (0.5, 0.5, 0.5, 0.5), "tentative": (0.6, 0.7, 1.0, 0.3),
           "target": (0.16, 0.86, 0.16, 0.8)}


def _marker(kind, ns, i, frame, stamp, x, y, z, size, colour):
    m = Marker(type=kind, action=Marker.ADD, ns=ns, id=i)
    m.header.frame_id, m.header.stamp = frame, stamp
    m.pose.position.x, m.pose.position.y, m.pose.position.z = x, y, z
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = size
    m.color.r, m.color.g, m.color.b, m.color.a = colour
    return m


def _label(ns, i, frame, stamp, x, y, text):
    m = _marker(Marker.TEXT_VIEW_FACING, ns, i, frame, stamp, x, y, HEIGHT + 0.25, (0.0, 0.0, 0.18),
                (1.0, 1.0, 1.0, 0.9))
    m.text = text
    return m


def laser_markers(candidates, tracks, static, target, frame, stamp):
    """The MarkerArray of the module doc: ``candidates`` (n, 2), ``tracks`` (LaserTrack),
    ``static`` ({track_id: bool}), ``target`` (a FusedTarget or None)."""
    out = MarkerArray()
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id, clear.header.stamp = frame, stamp
    out.markers.append(clear)
    for i, (x, y) in enumerate(candidates):
        out.markers.append(_marker(Marker.SPHERE, "laser_candidates", i, frame, stamp, x, y, 0.3,
                                   (0.15,) * 3, COLOURS["candidate"]))
    for track in tracks:
        x, y = track.position
        kind = ("tentative" if not track.confirmed
                else ("static" if static.get(track.track_id) else "person"))
        size = (0.1, 0.1, HEIGHT) if kind == "tentative" else (2 * RADIUS, 2 * RADIUS, HEIGHT)
        out.markers.append(_marker(Marker.CYLINDER, "laser_tracks", track.track_id, frame, stamp,
                                   x, y, HEIGHT / 2, size, COLOURS[kind]))
        if track.confirmed:
            text = f"L{track.track_id}" + (" static" if kind == "static" else "")
            out.markers.append(_label("laser_track_labels", track.track_id, frame, stamp, x, y,
                                      text))
    if target is not None:
        x, y = target.position
        out.markers.append(_marker(Marker.CYLINDER, "laser_target", 0, frame, stamp, x, y,
                                   HEIGHT / 2, (2.4 * RADIUS, 2.4 * RADIUS, HEIGHT * 1.05),
                                   COLOURS["target"]))
        out.markers.append(_label("laser_target", 1, frame, stamp, x, y + 0.3,
                                  f"TARGET ({target.source})"))
    return out


def laser_people(tracks, static, frame, stamp):
    """The PoseArray of the confirmed, non-static ``tracks``."""
    msg = PoseArray()
    msg.header.frame_id, msg.header.stamp = frame, stamp
    for track in tracks:
        if not track.confirmed or static.get(track.track_id):
            continue
        pose = Pose()
        pose.position.x, pose.position.y = track.position
        vx, vy = track.velocity
        pose.orientation = yaw_quaternion(math.atan2(vy, vx) if math.hypot(vx, vy) > 0.1 else 0.0)
        msg.poses.append(pose)
    return msg
