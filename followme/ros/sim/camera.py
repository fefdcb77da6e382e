"""SimCamera: the simulator's RGB-D camera topics, one rendered frame at a time (or that frame
again).

Renders the world from the camera on the robot (:class:`followme.sim.render.Renderer`), applies
the scene's lighting and publishes, all with one stamp in the optical frame: colour (rgb8), aligned
depth (16UC1 mm), camera_info, the instance mask (16UC1, person k = k), the target's box
(``sim/target_roi``) and the landmarks of every visible hand that shows a scripted gesture
(``hand_landmarks``, one message per frame, empty when none). :meth:`SimCamera.republish` sends
the last frame again unchanged (the lock-step handshake re-sends it to a consumer that is
starting or respawning).
"""
import numpy as np
import rospy
from sensor_msgs.msg import CameraInfo, Image, RegionOfInterest
from std_msgs.msg import Float32MultiArray

from followme.ros.sim import messages as msgs
from followme.sim.appearance import apply_lighting
from followme.sim.gestures import place_landmarks
from followme.sim.people import hand_wrist

# ground truth "visible": at least this many pixels in the instance mask
MIN_VISIBLE_PIXELS = 20


class SimCamera:
    """Publishers of the camera topics and the last frame's messages."""

    def __init__(self, renderer, intrinsics, mount, keypoints, optical_frame):
        self.renderer, self.intrinsics, self.mount = renderer, intrinsics, mount
        self.bank = keypoints                   # a KeypointBank, or None when nobody gestures
        self.frame_id = optical_frame
        self.color_pub = rospy.Publisher("camera/color/image_raw", Image, queue_size=2)
        self.depth_pub = rospy.Publisher("camera/aligned_depth_to_color/image_raw", Image,
                                         queue_size=2)
        self.info_pub = rospy.Publisher("camera/color/camera_info", CameraInfo, queue_size=2)
        self.mask_pub = rospy.Publisher("camera/instance_mask", Image, queue_size=2)
        self.roi_pub = rospy.Publisher("sim/target_roi", RegionOfInterest, queue_size=2)
        self.hands_pub = rospy.Publisher("hand_landmarks", Float32MultiArray, queue_size=2)
        self.last = []                           # [(publisher, message)] of the last frame

    def publish(self, world, people, stamp):
        """Render and publish one frame of ``world`` (people in ``people``);
        returns the visible ids."""
        scenario = world.scenario
        camera_pose = world.camera_pose(self.mount)
        primitives, hands = world.primitives(people)
        frame = self.renderer.render(camera_pose, primitives)
        rgb = apply_lighting(frame.rgb, world.light())
        target_id = scenario.target_index + 1
        self.last = [
            (self.color_pub, msgs.image(rgb, "rgb8", stamp, self.frame_id)),
            (self.depth_pub, msgs.image(msgs.depth_mm(frame.depth), "16UC1", stamp, self.frame_id)),
            (self.mask_pub, msgs.image(frame.instance, "16UC1", stamp, self.frame_id)),
            (self.info_pub, msgs.camera_info(self.intrinsics, stamp, self.frame_id)),
            (self.roi_pub, msgs.roi(msgs.box_of(frame.instance == target_id))),
            (self.hands_pub,
             msgs.landmarks(self.visible_hands(scenario, people, hands, frame, camera_pose))),
        ]
        self.republish()
        counts = np.bincount(frame.instance.ravel(), minlength=len(scenario.people) + 1)
        return {int(k) for k in np.nonzero(counts[1:] >= MIN_VISIBLE_PIXELS)[0] + 1}

    def republish(self):
        """Publish the last frame's messages again (same stamp)."""
        for publisher, message in self.last:
            publisher.publish(message)

    def visible_hands(self, scenario, people, hands, frame, camera_pose):
        """Pixel landmarks of every raised hand that the camera sees (not hidden,
        inside the image)."""
        out = []
        k = self.intrinsics
        for pid, (spec, state, hand) in enumerate(zip(scenario.people, people, hands), start=1):
            if hand is None:
                continue
            seen = self.renderer.project(camera_pose, hand)
            wrist = self.renderer.project(camera_pose, hand_wrist(spec, hand))
            if seen is None or wrist is None:
                continue
            u, v = int(round(seen[0])), int(round(seen[1]))
            if not (0 <= u < k.width and 0 <= v < k.height) or frame.instance[v, u] != pid:
                continue                                  # outside the image, or hidden
            out.append(place_landmarks(self.bank.draw(state.gesture), wrist[:2], wrist[2], k.fx))
        return out
