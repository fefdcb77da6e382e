"""A node's ``_name:=value`` arguments without a ROS master (setup_check_node's ``_once:=true``)."""
import sys

import rospy
import rospy.client
import yaml


def command_line_values(argv=None):
    """``{name: value}`` of the ``_name:=value`` arguments, YAML-typed as rospy reads them; no
    master is contacted. ValueError for a value that is not YAML."""
    argv = sys.argv if argv is None else argv
    try:
        return rospy.client.load_command_line_node_params(argv)
    except rospy.exceptions.ROSInitException as exc:
        for arg in argv:  # name the argument (rospy's message is YAML's, several lines)
            name, _, value = arg.partition(":=")
            try:
                yaml.safe_load(value)
            except yaml.YAMLError as error:
                raise ValueError(f"{name}:={value} is not a YAML value "
                                 f"({getattr(error, 'problem', None) or error})") from exc
        raise ValueError(str(exc)) from exc


def command_line_params(table, argv=None):
    """Every parameter of ``table`` from the ``_name:=value`` arguments
    (:func:`command_line_values`), its default when absent. ValueError naming a bad value or an
    unknown name."""
    given = command_line_values(argv)
    unknown = sorted(set(given) - {p.name for p in table})
    if unknown:
        raise ValueError("unknown parameter " + ", ".join(f"_{name}" for name in unknown)
                         + "; this node takes " + ", ".join(f"_{p.name}" for p in table))
    return {p.name: p.check(given.get(p.name, p.default)) for p in table}
