"""Closed-loop scenario metrics from recorded tracks (ROS-free; fed by scenario_monitor).

A :class:`ScenarioRecord` collects, in simulated seconds: the simulator's ground truth (robot and
people), the perception estimate (``target_pose``, ``target_status``), the follower's state and
the move_base goals, results and recoveries, and the robot's estimated position (localisation).
:meth:`ScenarioRecord.metrics` turns them into numbers:

``final_distance_m``    robot to true target at the last ground-truth sample.
``min_distance_m``      smallest robot-to-target distance over the scenario.
``false_follow_s``      time the estimate sat on a distractor. A ``target_pose`` sample at time t is
                        *on a distractor* when some other person is nearer to it than the true
                        target is AND the true target is farther than ``tolerance`` (m) from it
                        (positions of the ground-truth sample nearest to t). Each such sample counts
                        the time to the next sample, at most ``max_gap`` s (no pose = no estimate).
``false_follow_max_s``  the longest run of consecutive on-distractor samples (same accounting).
``false_goals``         goals sent while the latest pose (within ``max_gap``) was on a distractor.
``collisions``          contacts begun (the simulator's count).
``goals_inside_safety`` goals within ``d_safe`` of the target's true position when sent.
``time_in_state_s``     follower state -> seconds (the first state holds from the first sample).
``perception_hz``       target_status messages per simulated second (one per processed frame).
``goals``, ``aborted_goals``: counts.
``recoveries``          move_base recovery behaviours started (its ``recovery_status`` messages;
                        the stand-in has none: 0).
``stopped_while_target_moves`` the share of the time the robot stood still while it had a reason
                        to move. Each ground-truth sample after the first stands for the interval
                        from the previous one; the interval *has a reason to move* when the true
                        target walked faster than ``target_walking`` m/s over it (its displacement
                        between the two samples / their time step), the follower state at the
                        sample is Follow and the true robot-target distance at the sample is
                        > ``follow_distance`` (m); it is *stopped* when, in addition, the sample's
                        robot |v| < ``still_v`` m/s and |w| < ``still_w`` rad/s. Stopped time /
                        reason-to-move time; None when there is no reason-to-move time.
``target_walking_follow_s`` that denominator: the reason-to-move time, s.
``localisation_error_mean_m``, ``localisation_error_max_m`` the robot's estimated position (tf
                        map -> base_link, recorded by the monitor at the ground-truth samples'
                        times) against the true one (the ground-truth sample nearest in time):
                        mean and largest distance in x, y; None when no estimate was recorded.
``localisation_lookups_failed`` ground-truth samples whose estimate could not be looked up.
``loss_to_reconfirm_s`` per Search episode, in order: seconds from the loss (the last
                        ``target_status`` with ``seen`` before the episode began) to the
                        re-confirmation (the follower back in Follow); None when the episode ended
                        otherwise (Steady, Wait) or the run ended first.
With ``after`` (s; the monitor passes the start of the scenario's first appearance or lighting
change, :func:`followme.sim.appearance.first_change`), also:
``seen_fraction_after``   of the ``target_status`` samples from ``after`` on at which the true
                        target was visible (ground truth), the fraction with ``seen`` (someone was
                        accepted as the target: read it with ``false_follow_s``); None if none.
``time_in_state_after_s`` as ``time_in_state_s``, from ``after`` on.
"""
import bisect
import math

from followme.core.checks import wrap_angle

ABORTED = 4          # actionlib_msgs/GoalStatus.ABORTED
TARGET_WALKING = 0.2  # m/s: the target walks (stopped_while_target_moves)
STILL_V = 0.02        # m/s and...
STILL_W = 0.05        # ...rad/s: the robot stands still


class ScenarioRecord:
    """Time-stamped tracks of one scenario run; :meth:`metrics` and :meth:`timeline` read them."""

    def __init__(self):
        # {t, robot: {x, y, yaw, v, w}, target_id, people: [{id, x, y, visible, gesture}],
        #  collisions}
        self.truth = []
        self.poses = []       # (t, x, y) target_pose
        self.status = []      # (t, seen, tracking, calibrated, distance, threshold)
        self.states = []      # (t, state)
        self.goals = []       # (t, x, y)
        self.results = []     # (t, status, text)
        self.events = []      # (t, description): director actions, calibration
        self.recoveries = []  # (t, name): move_base recovery behaviours
        self.estimates = []   # (t, x, y): the robot's estimated position (tf map -> base_link)
        self.estimate_failures = []   # t of the ground-truth samples without an estimate

    # -- recording ---------------------------------------------------------------------------------
    def add_truth(self, sample):
        """One ground-truth dict (the simulator's JSON) with keys t, robot,
        target_id, people, collisions."""
        for key in ("t", "robot", "target_id", "people", "collisions"):
            if key not in sample:
                raise ValueError(f"sample: ground truth without {key!r}")
        self.truth.append({"t": float(sample["t"]), "robot": dict(sample["robot"]),
                           "target_id": int(sample["target_id"]),
                           "collisions": int(sample["collisions"]),
                           "people": [{"id": int(p["id"]), "x": float(p["x"]), "y": float(p["y"]),
                                       "visible": bool(p.get("visible", False)),
                                       "gesture": p.get("gesture")}
                                      for p in sample["people"]]})

    def add_pose(self, t, x, y):
        self.poses.append((float(t), float(x), float(y)))

    def add_status(self, t, seen, tracking, calibrated, distance, threshold):
        self.status.append((float(t), bool(seen), bool(tracking), bool(calibrated), float(distance),
                            float(threshold)))

    def add_state(self, t, state):
        self.states.append((float(t), str(state)))

    def add_goal(self, t, x, y):
        self.goals.append((float(t), float(x), float(y)))

    def add_result(self, t, status, text=""):
        self.results.append((float(t), int(status), str(text)))

    def add_event(self, t, description):
        self.events.append((float(t), str(description)))

    def add_recovery(self, t, name=""):
        self.recoveries.append((float(t), str(name)))

    def add_estimate(self, t, x, y):
        self.estimates.append((float(t), float(x), float(y)))

    def add_estimate_failure(self, t):
        self.estimate_failures.append(float(t))

    # -- queries -----------------------------------------------------------------------------------
    def truth_at(self, t):
        """The ground-truth sample nearest in time to ``t`` (ValueError when there is none)."""
        if not self.truth:
            raise ValueError("no ground truth recorded")
        times = [s["t"] for s in self.truth]
        i = bisect.bisect_left(times, t)
        candidates = [j for j in (i - 1, i) if 0 <= j < len(times)]
        return self.truth[min(candidates, key=lambda j: abs(times[j] - t))]

    @staticmethod
    def target_of(sample):
        for person in sample["people"]:
            if person["id"] == sample["target_id"]:
                return person
        raise ValueError(f"ground truth at t={sample['t']:.2f} has no person with the target id "
                         f"{sample['target_id']}")

    def robot_target_distance(self, sample):
        target, robot = self.target_of(sample), sample["robot"]
        return math.hypot(robot["x"] - target["x"], robot["y"] - target["y"])

    def on_distractor(self, t, x, y, tolerance):
        """Whether an estimate at (x, y), time t, sits on a person other than the target."""
        sample = self.truth_at(t)
        target = self.target_of(sample)
        d_target = math.hypot(x - target["x"], y - target["y"])
        if d_target <= tolerance:
            return False
        return any(math.hypot(x - p["x"], y - p["y"]) < d_target
                   for p in sample["people"] if p["id"] != sample["target_id"])

    def false_follow(self, tolerance, max_gap):
        """(total s, longest run s, flags per pose sample) of estimates on a distractor."""
        flags = [self.on_distractor(t, x, y, tolerance) for t, x, y in self.poses]
        total = longest = run = 0.0
        for i, flag in enumerate(flags):
            step = (min(self.poses[i + 1][0] - self.poses[i][0], max_gap) if i + 1 < len(flags)
                    else 0.0)
            if flag:
                total += step
                run += step
                longest = max(longest, run)
            else:
                run = 0.0
        return total, longest, flags

    def time_in_state(self, t_end, t_start=None):
        """State -> seconds from the first ground-truth sample (or ``t_start``) to ``t_end``."""
        out = {}
        if not self.states or not self.truth:
            return out
        t0 = self.truth[0]["t"] if t_start is None else max(self.truth[0]["t"], t_start)
        for i, (t, state) in enumerate(self.states):
            start = max(t, t0) if i else t0
            end = min(self.states[i + 1][0], t_end) if i + 1 < len(self.states) else t_end
            if end > start:
                out[state] = out.get(state, 0.0) + end - start
        return out

    def seen_fraction(self, start):
        """Fraction of target_status samples at t >= ``start`` with ``seen``, among those at which
        the true target was visible (nearest ground-truth sample); None when there are none."""
        flags = []
        for t, seen, *_rest in self.status:
            if t >= start and self.target_of(self.truth_at(t))["visible"]:
                flags.append(seen)
        return round(sum(flags) / len(flags), 3) if flags else None

    def state_at(self, t):
        """The follower state at time ``t`` (the first one before any change), or None."""
        current = self.states[0][1] if self.states else None
        for ts, state in self.states:
            if ts > t:
                break
            current = state
        return current

    def gesture_intervals(self):
        """``[(start, end, gesture, person id)]`` of the gestures shown, from the ground truth (the
        scripted ones that waited for a condition included)."""
        out, open_ = [], {}
        for sample in self.truth:
            for person in sample["people"]:
                pid, gesture = person["id"], person.get("gesture")
                current = open_.get(pid)
                if current is not None and current[1] != gesture:
                    out.append((current[0], sample["t"], current[1], pid))
                    del open_[pid]
                    current = None
                if current is None and gesture:
                    open_[pid] = (sample["t"], gesture)
        end = self.truth[-1]["t"] if self.truth else 0.0
        out += [(start, end, gesture, pid) for pid, (start, gesture) in open_.items()]
        return sorted(out)

    def speed_max(self, start, end):
        """Largest |v| of the robot over ground-truth samples with start <= t <= end (0 if none)."""
        return max([abs(s["robot"]["v"]) for s in self.truth if start <= s["t"] <= end] or [0.0])

    def episodes(self, state, t_end):
        """[(start, end)] of the follower's stays in ``state`` (the last ends at ``t_end``)."""
        out = []
        for i, (t, name) in enumerate(self.states):
            if name == state:
                out.append((t, self.states[i + 1][0] if i + 1 < len(self.states) else t_end))
        return out

    def search_turns(self):
        """Per Search episode: (start, end, bearing of the last estimate seen from the robot at
        the start, net robot yaw change over the episode), angles in radians
        (bearing None: no estimate)."""
        out = []
        t_end = self.truth[-1]["t"] if self.truth else 0.0
        for start, end in self.episodes("Search", t_end):
            first = self.truth_at(start)["robot"]
            before = [p for p in self.poses if p[0] <= start]
            bearing = None
            if before:
                _t, x, y = before[-1]
                bearing = wrap_angle(math.atan2(y - first["y"], x - first["x"]) - first["yaw"])
            turned = sum(wrap_angle(b["robot"]["yaw"] - a["robot"]["yaw"])
                         for a, b in zip(self.truth, self.truth[1:])
                         if start <= a["t"] and b["t"] <= end)
            out.append((start, end, bearing, turned))
        return out

    def loss_to_reconfirm(self):
        """Per Search episode: seconds from the last ``seen`` status before it to the next
        Follow, or None."""
        out = []
        t_end = self.truth[-1]["t"] if self.truth else 0.0
        seen = [s[0] for s in self.status if s[1]]
        for start, end in self.episodes("Search", t_end):
            i = bisect.bisect_right(seen, start) - 1
            reconfirmed = self.state_at(end) == "Follow" and end < t_end
            out.append(round(end - seen[i], 3) if reconfirmed and i >= 0 else None)
        return out

    def stopped_while_target_moves(self, follow_distance, target_walking=TARGET_WALKING,
                                   still_v=STILL_V, still_w=STILL_W):
        """(stopped share or None, reason-to-move seconds): see the module docstring."""
        reason = stopped = 0.0
        for a, b in zip(self.truth, self.truth[1:]):
            dt = b["t"] - a["t"]
            if not dt > 0:
                continue
            ta, tb = self.target_of(a), self.target_of(b)
            walking = math.hypot(tb["x"] - ta["x"], tb["y"] - ta["y"]) / dt > target_walking
            if (walking and self.state_at(b["t"]) == "Follow"
                    and self.robot_target_distance(b) > follow_distance):
                reason += dt
                robot = b["robot"]
                if abs(robot["v"]) < still_v and abs(robot["w"]) < still_w:
                    stopped += dt
        return (round(stopped / reason, 3) if reason > 0 else None), round(reason, 3)

    def localisation_errors(self):
        """Distances (m) of each recorded estimate from the true robot position at the
        ground-truth sample nearest in time."""
        out = []
        for t, x, y in self.estimates:
            robot = self.truth_at(t)["robot"]
            out.append(math.hypot(x - robot["x"], y - robot["y"]))
        return out

    # -- results -----------------------------------------------------------------------------------
    def metrics(self, d_safe, tolerance=0.75, max_gap=0.5, after=None, follow_distance=1.5):
        """The metrics dict of the module docstring (``follow_distance``: the follower's, m)."""
        if not self.truth:
            raise ValueError("no ground truth recorded: the scenario did not run")
        last = self.truth[-1]
        distances = [self.robot_target_distance(s) for s in self.truth]
        false_total, false_longest, flags = self.false_follow(tolerance, max_gap)
        pose_times = [p[0] for p in self.poses]
        false_goals = 0
        for t, _x, _y in self.goals:
            i = bisect.bisect_right(pose_times, t) - 1
            if i >= 0 and t - pose_times[i] <= max_gap and flags[i]:
                false_goals += 1
        inside = 0
        for t, x, y in self.goals:
            target = self.target_of(self.truth_at(t))
            if math.hypot(x - target["x"], y - target["y"]) < d_safe:
                inside += 1
        t0 = self.truth[0]["t"]
        span = last["t"] - t0
        n_status = len({s[0] for s in self.status if t0 <= s[0] <= last["t"]})
        extra = {}
        if after is not None:
            extra = {"after_s": float(after), "seen_fraction_after": self.seen_fraction(after),
                     "time_in_state_after_s": {k: round(v, 2) for k, v in
                                               self.time_in_state(last["t"], after).items()}}
        stopped, reason = self.stopped_while_target_moves(follow_distance)
        errors = self.localisation_errors()
        return dict(extra, **{
            "duration_s": round(span, 3),
            "final_distance_m": round(distances[-1], 3),
            "min_distance_m": round(min(distances), 3),
            "false_follow_s": round(false_total, 3),
            "false_follow_max_s": round(false_longest, 3),
            "false_goals": false_goals,
            "collisions": last["collisions"],
            "goals": len(self.goals),
            "aborted_goals": sum(1 for r in self.results if r[1] == ABORTED),
            "recoveries": len(self.recoveries),
            "stopped_while_target_moves": stopped,
            "target_walking_follow_s": reason,
            "localisation_error_mean_m": round(sum(errors) / len(errors), 3) if errors else None,
            "localisation_error_max_m": round(max(errors), 3) if errors else None,
            "localisation_lookups_failed": len(self.estimate_failures),
            "goals_inside_safety": inside,
            "loss_to_reconfirm_s": self.loss_to_reconfirm(),
            "time_in_state_s": {k: round(v, 2) for k, v in self.time_in_state(last["t"]).items()},
            "perception_hz": round(n_status / span, 2) if span > 0 else 0.0,
            "d_safe_m": round(d_safe, 3),
            "false_follow_tolerance_m": tolerance,
        })

    def timeline(self):
        """Every track as JSON-ready lists (for plots and the scenario tests)."""
        return {"truth": self.truth, "poses": self.poses, "status": self.status,
                "states": self.states, "goals": self.goals, "results": self.results,
                "events": self.events, "recoveries": self.recoveries,
                "estimates": self.estimates, "estimate_failures": self.estimate_failures}

    @classmethod
    def from_timeline(cls, data):
        """The inverse of :meth:`timeline`."""
        record = cls()
        record.truth = [dict(s) for s in data["truth"]]
        record.poses = [tuple(p) for p in data["poses"]]
        record.status = [tuple(s) for s in data["status"]]
        record.states = [tuple(s) for s in data["states"]]
        record.goals = [tuple(g) for g in data["goals"]]
        record.results = [tuple(r) for r in data["results"]]
        record.events = [tuple(e) for e in data["events"]]
        # absent from the timelines written before issue 25
        record.recoveries = [tuple(r) for r in data.get("recoveries", [])]
        record.estimates = [tuple(e) for e in data.get("estimates", [])]
        record.estimate_failures = [float(t) for t in data.get("estimate_failures", [])]
        return record
