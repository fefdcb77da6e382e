"""followme.ros.perception.diagnostics' "target" task on a real TargetState (track identity): the
identity's state and where a lost target is being re-acquired, as rqt_robot_monitor shows them."""
import numpy as np
import pytest
from diagnostic_updater import DiagnosticStatusWrapper
from test_identity_state import TARGET_MU, D, Person, run_frame

from followme.core.target.model import TargetModel
from followme.core.target.state import TargetState
from followme.ros.perception.diagnostics import diagnose_target

pytestmark = pytest.mark.ros   # imports ROS packages


def values(stat):
    return {kv.key: kv.value for kv in stat.values}


def test_the_target_task_says_the_identity_state_and_the_open_re_acquisition():
    state = TargetState("synthetic", D, identity="track", tracker_params={"max_age": 0.3})
    rng = np.random.default_rng(3)
    state.set_model(TargetModel.calibrate(TARGET_MU + rng.normal(scale=0.3, size=(40, D)),
                                          extractor="synthetic"))
    shown = values(diagnose_target(DiagnosticStatusWrapper(), state, "profile p", True, "map"))
    assert shown["identity"] == "no frame judged yet" and shown["re-acquisition"] == "closed"
    target = Person(3.0, 0.5, TARGET_MU)
    for k in range(20):
        run_frame(state, [target], 0.1 * k, rng)
    shown = values(diagnose_target(DiagnosticStatusWrapper(), state, "profile p", True, "map"))
    assert shown["identity"].startswith("tracking, track ")
    for k in range(20, 30):                                   # it leaves the view: its track ends
        run_frame(state, [], 0.1 * k, rng)
    shown = values(diagnose_target(DiagnosticStatusWrapper(), state, "profile p", True, "map"))
    assert shown["identity"] == "searching"
    assert (shown["re-acquisition"].startswith("open near (3.00, 0.50)")
            and "1.50 lambda" in shown["re-acquisition"])
