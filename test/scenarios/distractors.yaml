# Scenario 2 (issue 7): while the robot follows the target along x, two people cross between them:
# first a look-alike (same red-and-white striped shirt but narrower stripes, grey trousers, fair
# hair; it then walks away to the left), then a person in green checks crossing the other way.
# The robot must keep following the target. As in follow_l the target is calibrated alone first
# (stands 1 s, walks a small loop, faces the robot at t = 6.75 s), shows "follow" 1 s after the
# calibration succeeded (not before t = 7 s) and leaves at t = 10.75 s.
name: distractors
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
  - name: lookalike
    height: 1.72
    start_time: 16.0
    speed: 0.7
    path: [[5.3, -4.0], [5.3, 2.5], [2.0, 3.8]]
    clothing:
      shirt: {color: [195, 40, 40], pattern: hstripes, color2: [235, 235, 235], scale: 0.06}
      pants: {color: [80, 80, 85]}
      skin: [230, 190, 160]
      hair: [190, 150, 90]
  - name: crosser
    height: 1.82
    start_time: 24.0
    speed: 0.8
    path: [[8.1, 4.0], [8.1, -4.0]]
    clothing:
      shirt: {color: [40, 130, 60], pattern: checks, color2: [230, 220, 90], scale: 0.08}
      pants: {color: [160, 140, 100]}
      skin: [120, 85, 60]
      hair: [15, 10, 5]
