# Issue 14: the target walks past the robot and on behind it. Calibration and "follow" as in
# follow_l (the small loop in front, then standing 2 m ahead facing the robot); at ~10.75 s it walks
# toward the robot's left, passes it 1 m to the side (out of the camera's 55 deg view from x ~ 1.6 m),
# goes on 2.5 m behind the robot and turns right to stand behind it, on its left. With the laser
# (scenario.launch laser:=true) the laser track keeps it the target and the robot turns after it
# without Search; without the laser perception's target expires (t_exp) and the follower searches.
name: walk_past
duration: 40.0
map:
  size: [12.0, 9.0]
  origin: [-6.0, -4.5]
  resolution: 0.05
  wall_height: 2.5
  boxes:
    - {center: [4.5, -3.2], size: [1.2, 0.6], height: 0.75, color: [90, 110, 140]}   # a desk, off the path
robot: {pose: [0.0, 0.0, 0.0], radius: 0.25, v_max: 0.5, w_max: 1.0}
people:
  - name: target
    target: true
    height: 1.75
    start_time: 0.0
    speed: [0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4]
    path: [[2.3, 0.0, 1.0], [2.0, 0.4], [1.7, 0.0], [2.0, -0.4], [2.3, 0.0], [2.0, 0.0, 4.0], [1.0, 1.0],
           [-2.5, 1.0], [-3.0, 0.0], [-3.0, -1.0]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
    gestures:
      - {t: 7.0, after: calibrated, delay: 1.0, gesture: follow, duration: 2.0}   # not before it faces the robot
