# Issue 12: a person dressed exactly like the target (the same clothes, skin, hair and height) crosses
# between the robot and the target while the robot follows, then walks off to the left and back
# toward the robot's side. Appearance cannot tell them apart: the target's track must carry identity
# through the crossing (held while they are close, re-judged after), with no goal toward the twin
# and under 0.5 s of false follow. Otherwise as distractors.yaml (same room, target and calibration).
name: twin_crossing
duration: 50.0
map:
  size: [14.0, 9.0]
  origin: [-2.0, -4.5]
  resolution: 0.05
  wall_height: 2.5
  boxes:
    - {center: [6.0, 3.6], size: [2.0, 0.8], height: 0.9, color: [120, 85, 55]}
robot: {pose: [0.0, 0.0, 0.0], radius: 0.25, v_max: 0.5, w_max: 1.0}
people:
  - name: target
    target: true
    height: 1.75
    speed: [0.4, 0.4, 0.4, 0.4, 0.4, 0.35, 0.35]
    path: [[2.8, 0.0, 1.0], [2.5, 0.4], [2.2, 0.0], [2.5, -0.4], [2.8, 0.0], [2.5, 0.0, 4.0], [9.0, 0.0], [10.0, 1.5]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
    gestures:
      - {t: 7.0, after: calibrated, delay: 1.0, gesture: follow, duration: 2.0}   # not before it faces the robot
  - name: twin
    height: 1.75
    start_time: 16.0
    speed: 0.7
    path: [[5.3, -4.0], [5.3, 2.5], [2.0, 3.8]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
