# rostest test/rostest/sim.test: a small room with a wall 3 m ahead of the robot and one person
# standing to its front-left, showing "follow" the whole time.
name: sim_test
duration: 30.0
map:
  size: [6.0, 5.0]
  origin: [-1.5, -2.5]
  resolution: 0.05
  walls:
    - {from: [3.0, -2.5], to: [3.0, 1.2], thickness: 0.1}
robot: {pose: [0.0, 0.0, 0.0], radius: 0.25, v_max: 0.5, w_max: 1.5}
people:
  - name: target
    target: true
    yaw: -2.75
    path: [[2.4, 0.6]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
    gestures:
      - {t: 0.0, gesture: follow, duration: 1000.0}
