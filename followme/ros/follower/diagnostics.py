"""follower_node's /diagnostics task: move_base, tf, the state, the search, frames and
rejections."""
import rospy

from followme.ros.bad_input import summarise


def diagnose(stat, node, target, tf_ok):
    """follower_node's diagnostic_updater task on ``node`` (``target``: its latest target or None,
    ``tf_ok``: whether the robot pose's last tf lookup worked):
    ERROR after a tick fault, WARN without move_base or tf or after a rejected input,
    OK otherwise."""
    problems = []
    if not node.client.connected:
        problems.append("move_base not connected")
    if not tf_ok:
        problems.append(f"no tf {node.map_frame} -> {node.params['base_frame']}")
    summarise(stat, problems, node.faults, node.rejections, ok_message=node.machine.current)
    stat.add("state", node.machine.current)
    stat.add("move_base connected", str(node.client.connected))
    stat.add("last goal", "none" if node.client.last_goal is None else
             "({:.2f}, {:.2f}, yaw {:.2f})".format(*node.client.last_goal))
    stat.add("last result", node.client.last_result)
    feedback = node.client.last_feedback
    stat.add("base position (feedback)", "none" if feedback is None else
             "({:.2f}, {:.2f})".format(*feedback))
    stat.add("goal failures", str(node.client.failures))
    stat.add("tf ok", str(tf_ok))
    stat.add("target age", "none" if target is None else
             f"{rospy.get_time() - target[2]:.2f} s")
    stat.add("d_safe", f"{node.config.d_safe:.2f} m")
    node.search.report(stat, node.machine)
    node.frames.report(stat)
    node.rejections.report(stat)
    node.faults.report(stat)
    stat.add("clock jumps back", str(node.clock.jumps))
    return stat

