"""perception_node's profile and calibration services: calibrate, save_profile, load_profile,
reset_target.

:class:`ProfileServices` owns the node's profile message (what rosout and /diagnostics say about
the profile) and answers the four services on the node's :class:`~followme.core.target.state.
TargetState`; a calibration is bounded by ``~calibration_timeout`` and reset_target cancels it.
"""
import math
import os
import time

import rospy
from std_srvs.srv import Trigger, TriggerResponse

from followme.core.target.model import ProfileError, calibration_request
from followme.srv import Calibrate, CalibrateResponse, Profile, ProfileResponse

NAN = float("nan")


class ProfileServices:
    """The profile / calibration services of perception_node on ``target`` (a TargetState)."""

    def __init__(self, target, params):
        self.target = target
        self.params = params
        self.profile_message = "no profile"

    def advertise(self):
        """Offer the four services (after the profile at ``~profile_path`` was tried)."""
        rospy.Service("calibrate", Calibrate, self.handle_calibrate)
        rospy.Service("save_profile", Profile, self.handle_save)
        rospy.Service("load_profile", Profile, self.handle_load)
        rospy.Service("reset_target", Trigger, self.handle_reset)

    def load_at_start(self):
        path = self.params["profile_path"]
        if not os.path.isfile(path):
            self.profile_message = f"no profile at {path}: call the calibrate service"
            rospy.logwarn("perception_node: %s", self.profile_message)
            return
        try:
            self._load(path)
        except ProfileError as exc:
            self.profile_message = f"profile not loaded: {exc}"
            rospy.logerr("perception_node: %s", self.profile_message)

    def _load(self, path):
        model = self.target.load_profile(path)
        self.profile_message = (f"profile {path} (lambda {model.threshold:.3f}, "
                                f"{model.n_calibration + model.n_threshold} samples)")
        rospy.loginfo("perception_node: loaded %s", self.profile_message)

    def handle_load(self, req):
        path = os.path.expanduser(req.path) if req.path else self.params["profile_path"]
        try:
            self._load(path)
        except (ProfileError, OSError) as exc:
            rospy.logerr("perception_node: load_profile failed, current profile kept: %s", exc)
            return ProfileResponse(success=False, message=str(exc), path=path)
        return ProfileResponse(success=True, message=self.profile_message, path=path)

    def handle_save(self, req):
        path = os.path.expanduser(req.path) if req.path else self.params["profile_path"]
        model = self.target.model
        if model is None:
            return ProfileResponse(success=False, message="no profile to save: calibrate first",
                                   path=path)
        try:
            os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
            model.save(path)
        except (OSError, ValueError) as exc:
            return ProfileResponse(success=False, message=f"cannot write {path}: {exc}", path=path)
        return ProfileResponse(success=True, message=f"saved to {path}", path=path)

    def handle_reset(self, _req):
        adaptive, cancelled = self.target.reset(), self.target.cancel_calibration()
        return TriggerResponse(success=True, message="target position forgotten; profile kept"
                               + ("; adaptation restarted from the calibration" if adaptive else "")
                               + ("; the running calibration cancelled" if cancelled else ""))

    def handle_calibrate(self, req):
        """Bounded by ~calibration_timeout (a longer request is refused);
        reset_target cancels it."""
        try:
            samples, duration = calibration_request(int(req.samples), float(req.duration),
                                                    self.params["calibration_samples"],
                                                    self.params["calibration_timeout"])
        except ValueError as exc:
            return CalibrateResponse(success=False, message=f"calibrate refused: {exc}",
                                     threshold=NAN)
        if not self.target.start_calibration(samples):
            return CalibrateResponse(success=False, threshold=NAN,
                                     message="a calibration is already running "
                                             "(reset_target cancels it)")
        rospy.loginfo("perception_node: calibrating (%s): the person must be alone in view",
                      f"{samples} frames" if samples else f"{duration:.1f} s")
        start = time.monotonic()
        limit = duration if duration else self.params["calibration_timeout"]
        next_report = 0.1
        while not rospy.is_shutdown() and time.monotonic() - start < limit:
            progress = self.target.calibration_progress()
            if progress is None:      # cancelled by reset_target
                break
            done = progress.used / float(samples) if samples else (time.monotonic() - start) / limit
            if done >= next_report:
                rospy.loginfo("perception_node: calibration %3d%%: %s", int(min(done, 1.0) * 100),
                              progress.summary)
                next_report = math.floor(done * 10 + 1) / 10.0
            if progress.done:
                break
            time.sleep(0.05)
        try:
            outcome = self.target.finish_calibration()
        except RuntimeError:          # cancelled by reset_target
            rospy.logwarn("perception_node: calibration cancelled by reset_target; "
                          "profile unchanged")
            return CalibrateResponse(success=False,
                                     message="calibration cancelled by reset_target; "
                                             "profile unchanged",
                                     threshold=NAN)
        if not outcome.success:
            rospy.logerr("perception_node: calibration failed: %s", outcome.error)
            return CalibrateResponse(success=False, message=outcome.error, threshold=NAN,
                                     samples=outcome.used, skipped=outcome.skipped)
        model = outcome.model
        message = f"calibrated on {outcome.summary}; lambda {model.threshold:.3f}"
        message += self._save_calibration(outcome)
        self.profile_message = (f"calibrated profile (lambda {model.threshold:.3f}, "
                                f"{outcome.used} samples)")
        rospy.loginfo("perception_node: %s", message)
        return CalibrateResponse(success=True, message=message, threshold=model.threshold,
                                 samples=outcome.used, skipped=outcome.skipped)

    def _save_calibration(self, outcome):
        """Write the new profile (and its plot) to ~profile_path; the message's tail
        saying where."""
        path = self.params["profile_path"]
        try:
            os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
            outcome.model.save(path)
            message = f"; saved to {path}"
            if self.params["calibration_plot"]:
                from followme.core.target.calibration_plot import write_calibration_plot
                plot = os.path.splitext(path)[0] + "_calibration.png"
                write_calibration_plot(outcome.model, outcome.features, plot, split=outcome.split)
                message += f" (plot {plot})"
        except (OSError, ValueError) as exc:
            return f"; NOT saved: {exc}"
        return message
