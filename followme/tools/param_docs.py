"""docs/PARAMETERS.md from the nodes' PARAMETERS tables (the one source of defaults and limits).

    python -m followme.tools.param_docs > docs/PARAMETERS.md

(test_param_docs checks it is current)
"""
import importlib
import sys

from followme.ros.params import param_table_doc

#: (node name as launched, module, config file or "") in the order the docs list them
NODES = (
    ("perception", "followme.ros.perception.node", "config/perception.yaml"),
    ("gestures", "followme.ros.gestures.node", "config/gestures.yaml"),
    ("follower", "followme.ros.follower.node", "config/follower.yaml"),
    ("laser", "followme.ros.laser.node", "config/laser.yaml"),
    ("record_gestures", "followme.ros.gestures.recorder", ""),
    ("setup_check", "followme.ros.setup_check_node", ""),
    ("status", "followme.ros.status.node", ""),
    ("sim (test harness)", "followme.ros.sim.sim_node", "config/sim.yaml"),
    ("scenario_director (test harness)", "followme.ros.sim.scenario_director", ""),
    ("scenario_monitor (test harness)", "followme.ros.sim.scenario_monitor", ""),
)

HEADER = """# Parameters of every node

Generated from each node module's `PARAMETERS` table by `python -m followme.tools.param_docs`
(do not edit by hand: `test_param_docs` fails when this file and the tables disagree). Each node
reads its private `~parameters` once at start; a wrong type, an out-of-range value or an unknown
choice is one FATAL line naming the parameter and exit status 2. The config/*.yaml files only
override these defaults; the live ones are also in cfg/*.cfg (dynamic_reconfigure), with the same
limits.
"""


def render() -> str:
    """The whole Markdown page."""
    parts = [HEADER]
    for name, module_name, config in NODES:
        module = importlib.import_module(module_name)
        where = f" (overrides: `{config}`)" if config else ""
        parts.append(f"## {name}: `{module_name}`{where}\n\n{param_table_doc(module.PARAMETERS)}\n")
    return "\n".join(parts)


def main() -> int:
    sys.stdout.write(render())
    return 0


if __name__ == "__main__":
    sys.exit(main())
