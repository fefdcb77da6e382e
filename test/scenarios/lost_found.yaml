# Scenario 3 (issue 7): lost and found. Calibration as in follow_l; "follow" 1 s after it; the
# target walks 2.5 m along x, turns left behind a tall cabinet (out of sight), comes out on the
# far side and stops at (2.0, 1.4), to the robot's left, outside the camera's field of view: the robot must
# enter Search, rotate toward the last bearing (left), re-identify the target and follow again.
name: lost_found
duration: 45.0
map:
  size: [10.0, 8.0]
  origin: [-2.0, -3.0]
  resolution: 0.05
  wall_height: 2.5
  boxes:
    - {center: [4.2, 1.5], size: [1.2, 0.8], height: 2.0, color: [90, 110, 140]}   # the cabinet
robot: {pose: [0.0, 0.0, 0.0], radius: 0.25, v_max: 0.5, w_max: 1.0}
people:
  - name: target
    target: true
    height: 1.75
    speed: [0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.5, 0.8, 0.8, 0.8]
    # the last leg brings the target out from behind the cabinet to a spot the robot can see from
    # wherever it stopped following (stopping behind the cabinet at (2.2, 3.0) hid it for good
    # from some stop positions, which no in-place search can fix)
    path: [[2.3, 0.0, 1.0], [2.0, 0.4], [1.7, 0.0], [2.0, -0.4], [2.3, 0.0], [2.0, 0.0, 4.0],
           [4.5, 0.0], [5.2, 0.3], [5.2, 3.0], [2.2, 3.0], [2.0, 1.4, 30.0]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
    gestures:
      - {t: 7.0, after: calibrated, delay: 1.0, gesture: follow, duration: 2.0}   # not before it faces the robot
