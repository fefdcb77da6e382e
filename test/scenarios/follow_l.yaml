# Scenario 1 (issue 7): the target walks an L-shaped path of 10 m (6 m along x, 4 m along y)
# around a block of shelves; a bystander stands near the desk side. While the scenario director
# calibrates the target (60 frames, t = 0..6.5 s) it stands 1 s, then walks a small loop in front
# of the robot (front, sides and back in view), alone; it faces the robot at t = 6.75 s, shows
# "follow" 1 s after the calibration succeeded (not before t = 7 s; ~7.2 s in lock-step) and leaves
# at t = 10.75 s.
name: follow_l
duration: 45.0
map:
  size: [13.0, 10.0]
  origin: [-2.0, -3.5]
  resolution: 0.05
  wall_height: 2.5
  boxes:
    - {center: [5.5, 3.2], size: [3.0, 2.0], height: 1.6, color: [120, 85, 55]}     # shelves inside the L
    - {center: [0.5, -2.6], size: [1.2, 0.6], height: 0.75, color: [90, 110, 140]}  # a desk
    - {center: [10.3, -2.6], size: [0.8, 0.8], height: 1.0, color: [60, 60, 60], pattern: logo, color2: [230, 200, 40], scale: 0.15}
robot: {pose: [0.0, 0.0, 0.0], radius: 0.25, v_max: 0.5, w_max: 1.0}
people:
  - name: target
    target: true
    height: 1.75
    start_time: 0.0
    speed: 0.4
    path: [[2.3, 0.0, 1.0], [2.0, 0.4], [1.7, 0.0], [2.0, -0.4], [2.3, 0.0], [2.0, 0.0, 4.0], [8.0, 0.0], [8.0, 4.0]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
    gestures:
      - {t: 7.0, after: calibrated, delay: 1.0, gesture: follow, duration: 2.0}   # not before it faces the robot
  - name: bystander
    height: 1.68
    yaw: 1.5708
    path: [[6.0, -3.0]]
    clothing:
      shirt: {color: [40, 140, 70], pattern: logo, color2: [250, 250, 250], scale: 0.06}
      pants: {color: [170, 150, 110]}
      skin: [150, 105, 80]
      hair: [20, 15, 10]
