"""rviz markers of the people perception_node sees: a body (CYLINDER, ns "persons") and a label
per person.

The contract other nodes rely on (followme.ros.follower.search_inputs reads it): one
``Marker.CYLINDER`` per localised person, ns ``persons``, in the map frame, after a DELETEALL.
Labels are TEXT_VIEW_FACING markers in ns ``person_labels``, high above the body so that they do
not cover the target's pose arrow on the floor. Colours and label text are the debug image's
(:mod:`followme.core.perception.debug_view`): the target green, a person judged to be someone
else (a Re-ID distance this frame and, with a tracker, a track) red, a person not judged yet
(no feature this frame or no track yet) yellow; the label is ``T<track>`` (``#<index>`` without a
tracker, ``T?`` untracked), ``d=<distance>`` and ``lambda=<threshold>``, ``TARGET`` first.
"""
from visualization_msgs.msg import Marker, MarkerArray

PERSON_HEIGHT = 1.7
PERSON_RADIUS = 0.25
LABEL_NS = "person_labels"
# m above the floor: clear of the body's top and the target arrow
LABEL_HEIGHT = PERSON_HEIGHT + 0.45
LABEL_SIZE = 0.22                     # m, text height

#: role -> (r, g, b), as in the debug image
TARGET = (0.16, 0.86, 0.16)
OTHER = (0.9, 0.2, 0.2)
UNCONFIRMED = (0.94, 0.78, 0.0)


def role(is_target, distance, track, tracked):
    """"target", "other" (judged to be someone else) or "unconfirmed" (not judged yet)
    of one person."""
    if is_target:
        return "target"
    if distance is None or (tracked and track is None):
        return "unconfirmed"
    return "other"


def label_text(index, distance, threshold, track_ids, is_target):
    """The label: name as in the debug image, then d and lambda (``?`` without them)."""
    track = None if track_ids is None else track_ids[index]
    name = f"#{index}" if track_ids is None else ("T?" if track is None else f"T{track}")
    numbers = f"d={distance:.2f}" if distance is not None else "d=?"
    numbers += f" lambda={threshold:.2f}" if threshold is not None else " not calibrated"
    return ("TARGET " if is_target else "") + name + "\n" + numbers


def person_markers(result, positions, frame_id, stamp, threshold=None, lifetime=0.5,
                   track_ids=None):
    """MarkerArray for one frame: ``positions`` are map-frame centroids (None = not localised),
    ``track_ids`` each person's track id (None: untracked; the list None without a tracker)."""
    import rospy

    colours = {"target": TARGET, "other": OTHER, "unconfirmed": UNCONFIRMED}
    markers = MarkerArray()
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    markers.markers.append(clear)
    for i, (person, position) in enumerate(zip(result.persons, positions)):
        if position is None:
            continue
        is_target = i == result.target_index
        track = None if track_ids is None else track_ids[i]
        colour = colours[role(is_target, person.distance, track, track_ids is not None)]
        body = Marker(type=Marker.CYLINDER, action=Marker.ADD, ns="persons", id=i)
        body.header.frame_id, body.header.stamp = frame_id, stamp
        body.pose.position.x, body.pose.position.y = float(position[0]), float(position[1])
        body.pose.position.z = PERSON_HEIGHT / 2.0
        body.pose.orientation.w = 1.0
        body.scale.x = body.scale.y = 2 * PERSON_RADIUS
        body.scale.z = PERSON_HEIGHT
        body.color.r, body.color.g, body.color.b = colour
        body.color.a = 0.75 if is_target else 0.55
        body.lifetime = rospy.Duration(lifetime)
        markers.markers.append(body)
        label = Marker(type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, ns=LABEL_NS, id=i)
        label.header = body.header
        label.pose.position.x, label.pose.position.y = body.pose.position.x, body.pose.position.y
        label.pose.position.z = LABEL_HEIGHT
        label.pose.orientation.w = 1.0
        label.scale.z = LABEL_SIZE
        label.color.r, label.color.g, label.color.b = (1.0, 1.0, 1.0) if not is_target else TARGET
        label.color.a = 1.0
        label.text = label_text(i, person.distance, threshold, track_ids, is_target)
        label.lifetime = body.lifetime
        markers.markers.append(label)
    return markers
