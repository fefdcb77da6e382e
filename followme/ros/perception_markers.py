"""rviz markers of the people perception_node sees: a cylinder and a "#<track> d=..." label per person."""
from visualization_msgs.msg import Marker, MarkerArray

PERSON_HEIGHT = 1.7
PERSON_RADIUS = 0.25


def person_markers(result, positions, frame_id, stamp, threshold=None, lifetime=0.5, track_ids=None):
    """MarkerArray for one frame: ``positions`` are map-frame centroids (None = not localised),
    ``track_ids`` each person's track id (None: untracked; the list None without a tracker)."""
    import rospy

    markers = MarkerArray()
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    markers.markers.append(clear)
    for i, (person, position) in enumerate(zip(result.persons, positions)):
        if position is None:
            continue
        is_target = i == result.target_index
        colour = (0.1, 0.9, 0.1) if is_target else (0.9, 0.2, 0.2) if person.distance is not None else (0.9, 0.8, 0.0)
        body = Marker(type=Marker.CYLINDER, action=Marker.ADD, ns="persons", id=2 * i)
        body.header.frame_id, body.header.stamp = frame_id, stamp
        body.pose.position.x, body.pose.position.y = float(position[0]), float(position[1])
        body.pose.position.z = PERSON_HEIGHT / 2.0
        body.pose.orientation.w = 1.0
        body.scale.x = body.scale.y = 2 * PERSON_RADIUS
        body.scale.z = PERSON_HEIGHT
        body.color.r, body.color.g, body.color.b = colour
        body.color.a = 0.6
        body.lifetime = rospy.Duration(lifetime)
        label = Marker(type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, ns="persons", id=2 * i + 1)
        label.header = body.header
        label.pose.position.x, label.pose.position.y = body.pose.position.x, body.pose.position.y
        label.pose.position.z = PERSON_HEIGHT + 0.25
        label.pose.orientation.w = 1.0
        label.scale.z = 0.2
        label.color.r = label.color.g = label.color.b = label.color.a = 1.0
        text = f"d={person.distance:.2f}" if person.distance is not None else "?"
        if threshold is not None:
            text += f" / {threshold:.2f}"
        track = None if track_ids is None else track_ids[i]
        label.text = ("TARGET " if is_target else "") + ("" if track is None else f"#{track} ") + text
        label.lifetime = body.lifetime
        markers.markers.append(label)
    return markers
