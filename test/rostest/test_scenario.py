#!/usr/bin/env python3
"""rostest node for the closed-loop scenarios: waits for scenario_monitor's metrics, then checks.

``~checks`` (a dict, from the .test file) says what to check; each key present is one test (an
empty dict never reaches the parameter server: give a check at least one key):
    final_distance_max (m), min_distance_min (m), collisions_max, false_follow_max_s,
    false_goals_max, goals_inside_safety_max, states_in_order [names]: the follower visits them in
    this order, states_exclude_after {after, states}: once in ``after``, none of ``states`` is
    visited afterwards,
    search_toward_bearing (true): every Search turns first toward the last bearing,
    loss_to_reconfirm_max (s): every Search is re-confirmed (Follow again) within this long of the
        last sighting before it (metrics.loss_to_reconfirm_s, simulated seconds),
    wait_stop {t, within, until}: Wait and |v| < 0.05 m/s from t + within to until,
    resume {t, within}: Follow and moving within ``within`` s after t,
    outage {start, end, stop_within, recover_within}: stopped, only in-place goals, then Follow,
    abort {after, retry_within}: a goal aborted after ``after`` and a goal sent within retry_within,
    navigation_restart {after, within}: after the director's kill_move_base (after ``after``) the
        robot stands still (from the last cmd_vel's timeout on) until the follower's next goal,
        which comes within ``within`` s of the kill and gets a result (the respawned move_base),
    restart {after, within}: perception back (calibrated, target_pose) within ``within`` s of the
        kill after ``after``, and only the director's first calibration,
    lockstep {restarts: n}: the run was in lock-step throughout (the simulator's counts in
        metrics.lockstep: every consumer live at the end, no timeout, none lost, ``restarts``
        respawns of perception), and every scripted gesture was shown (no condition missing).
``~timeout`` (wall s, 570): how long to wait for the metrics (in lock-step a loaded machine runs the
scenario slower, never differently: the .test files' time-limit is 600 s).
"""
import json
import math
import os
import unittest

import rospy
import rostest
from std_msgs.msg import String

from followme.sim.metrics import ScenarioRecord

STOPPED = 0.05        # m/s
STALE_CMD_VEL_S = 0.7  # s: the simulator's cmd_vel_timeout (0.5) and a margin
MOVING = 0.1          # m/s
IN_PLACE = 0.3        # m: a goal this close to the robot is a rotation, not a drive


class ScenarioTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_scenario")
        cls.checks = rospy.get_param("~checks", {})
        msg = rospy.wait_for_message("/followme/sim/metrics", String,
                                     timeout=float(rospy.get_param("~timeout", 570)))
        data = json.loads(msg.data)
        cls.metrics = data["metrics"]
        with open(os.path.join(data["output_dir"], "timeline.json")) as handle:
            cls.record = ScenarioRecord.from_timeline(json.load(handle))
        rospy.loginfo("test_scenario: metrics %s", json.dumps(cls.metrics, sort_keys=True))

    def check(self, name):
        if name not in self.checks:
            self.skipTest(f"{name} not asked for in ~checks")
        return self.checks[name]

    def calibrations(self):
        """The director's calibration results (not its "calibrating" announcement)."""
        return [e for e in self.record.events
                if e[1].split()[0].rstrip(":") in ("calibrated", "calibration_failed")]

    def test_calibrated_at_start(self):
        events = self.calibrations()
        self.assertTrue(events and events[0][1].startswith("calibrated"), events)

    def test_lockstep(self):
        c = self.check("lockstep")
        lockstep = self.metrics.get("lockstep") or {}
        self.assertEqual(lockstep.get("mode"), "lockstep", lockstep)
        for name, counts in lockstep["consumers"].items():
            self.assertEqual((counts["state"], counts["timeouts"], counts["lost"]), ("live", 0, 0),
                             f"{name}: {counts}")
            self.assertGreater(counts["answered"], 0, name)
        restarts = sum(counts["restarts"] for counts in lockstep["consumers"].values())
        self.assertEqual(restarts, c.get("restarts", 0), lockstep)
        self.assertEqual(self.metrics.get("gestures_waiting"), [],
                         "gestures whose condition never happened")

    def test_final_distance(self):
        self.assertLessEqual(self.metrics["final_distance_m"], self.check("final_distance_max"),
                             self.metrics)

    def test_min_distance(self):
        self.assertGreaterEqual(self.metrics["min_distance_m"], self.check("min_distance_min"),
                                self.metrics)

    def test_collisions(self):
        self.assertLessEqual(self.metrics["collisions"], self.check("collisions_max"), self.metrics)

    def test_false_follow(self):
        self.assertLessEqual(self.metrics["false_follow_s"], self.check("false_follow_max_s"),
                             self.metrics)

    def test_false_goals(self):
        self.assertLessEqual(self.metrics["false_goals"], self.check("false_goals_max"),
                             self.metrics)

    def test_seen_after_change(self):
        # the share of frames with the target visible in which it was re-identified, after the
        # scenario's first appearance change (drift scenarios only)
        self.assertGreaterEqual(self.metrics.get("seen_fraction_after", -1.0),
                                self.check("seen_fraction_after_min"), self.metrics)

    def test_goals_inside_safety(self):
        self.assertLessEqual(self.metrics["goals_inside_safety"],
                             self.check("goals_inside_safety_max"), self.metrics)

    def test_states_in_order(self):
        wanted = list(self.check("states_in_order"))
        visited = [s for _t, s in self.record.states]
        it = iter(visited)
        self.assertTrue(all(state in it for state in wanted),
                        f"wanted {wanted} in order, visited {visited}")

    def test_states_exclude_after(self):
        c = self.check("states_exclude_after")
        visited = [s for _t, s in self.record.states]
        self.assertIn(c["after"], visited, f"never in {c['after']}: {self.record.states}")
        later = visited[visited.index(c["after"]):]
        self.assertFalse(set(later) & set(c["states"]),
                         f"{c['states']} after {c['after']}: {self.record.states}")

    def test_search_toward_bearing(self):
        self.check("search_toward_bearing")
        turns = self.record.search_turns()
        self.assertTrue(turns, "no Search episode")
        for start, _end, bearing, turned in turns:
            self.assertIsNotNone(bearing, f"no estimate before the search at {start:.1f} s")
            self.assertGreater(bearing * turned, 0.0,
                               f"search at {start:.1f} s: last bearing {bearing:.2f} rad, "
                               f"turned {turned:.2f} rad")

    def test_loss_to_reconfirm(self):
        limit = self.check("loss_to_reconfirm_max")
        times = self.metrics.get("loss_to_reconfirm_s")
        self.assertTrue(times, f"no Search episode: {self.metrics}")
        for i, t in enumerate(times):
            self.assertIsNotNone(t, f"Search {i + 1} never re-confirmed the target: {times}")
            self.assertLessEqual(t, limit,
                                 f"Search {i + 1}: {t:.1f} s from the loss to re-confirmation")

    def test_wait_stop(self):
        c = self.check("wait_stop")
        since = c["t"] + c["within"]
        self.assertEqual(self.record.state_at(since), "Wait")
        self.assertLess(self.record.speed_max(since, c["until"]), STOPPED)

    def test_resume(self):
        c = self.check("resume")
        self.assertEqual(self.record.state_at(c["t"] + c["within"]), "Follow")
        self.assertGreater(self.record.speed_max(c["t"], c["t"] + c["within"]), MOVING)

    def test_outage(self):
        c = self.check("outage")
        record = self.record
        self.assertLess(record.speed_max(c["start"] + c["stop_within"], c["end"]), STOPPED)
        for t, x, y in record.goals:
            if c["start"] + c["stop_within"] <= t <= c["end"]:
                robot = record.truth_at(t)["robot"]
                self.assertLess(math.hypot(x - robot["x"], y - robot["y"]), IN_PLACE,
                                f"a drive goal at {t:.1f} s on stale data")
        self.assertFalse([p for p in record.poses if c["start"] + 0.2 < p[0] < c["end"]],
                         "target_pose during the outage")
        back = [t for t, s in record.states
                if c["end"] < t <= c["end"] + c["recover_within"] and s == "Follow"]
        self.assertTrue(back or record.state_at(c["end"] + c["recover_within"]) == "Follow",
                        "not back in Follow within {:.1f} s: {}".format(
                            c["recover_within"], record.states))

    def test_abort(self):
        c = self.check("abort")
        aborted = [r for r in self.record.results if r[0] >= c["after"] and r[1] == 4]
        self.assertTrue(aborted, "no aborted goal after {:.1f} s: {}".format(
            c["after"], self.record.results))
        t = aborted[0][0]
        retries = [g for g in self.record.goals if t < g[0] <= t + c["retry_within"]]
        self.assertTrue(retries, "no goal within {:.1f} s of the abort at {:.1f} s".format(
            c["retry_within"], t))

    def test_navigation_restart(self):
        c = self.check("navigation_restart")
        kills = [t for t, e in self.record.events if e == "kill_move_base" and t >= c["after"]]
        self.assertTrue(kills, f"move_base was not killed: {self.record.events}")
        kill = kills[0]
        goals = [g[0] for g in self.record.goals if g[0] > kill + STALE_CMD_VEL_S]
        self.assertTrue(goals and goals[0] <= kill + c["within"],
                        f"no goal within {c['within']:.1f} s of the kill at {kill:.1f} s: "
                        f"{self.record.goals}")
        back = goals[0]
        self.assertLess(self.record.speed_max(kill + STALE_CMD_VEL_S, back), STOPPED,
                        f"the robot moved while move_base was down ({kill:.1f}-{back:.1f} s)")
        self.assertTrue([r for r in self.record.results if r[0] > back],
                        f"no result after the goal at {back:.1f} s: {self.record.results}")

    def test_restart(self):
        c = self.check("restart")
        kills = [t for t, e in self.record.events if e == "kill_perception" and t >= c["after"]]
        self.assertTrue(kills, f"perception was not killed: {self.record.events}")
        kill = kills[0]
        status = [s for s in self.record.status if s[0] > kill + 0.5]
        self.assertTrue(status and status[0][0] <= kill + c["within"],
                        f"no target_status within {c['within']:.1f} s of the kill")
        self.assertTrue(status[0][3], "the restarted perception has no profile")
        self.assertTrue([p for p in self.record.poses if kill + 0.5 < p[0] <= kill + c["within"]],
                        "no target_pose within {:.1f} s of the kill".format(c["within"]))
        self.assertEqual(len(self.calibrations()), 1)


if __name__ == "__main__":
    rostest.rosrun("followme", "test_scenario", ScenarioTest)
