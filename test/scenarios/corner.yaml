# The corridor corner (issue 15): a 2 m wide corridor along x that turns left at its end into a
# second corridor along y. After the calibration and "follow" (as in follow_l) the target walks
# away at 1.0 m/s (walking speed; the robot's v_max is 0.5 m/s), turns the corner at (7, 0) and
# walks on up the second corridor to (7, 6), where it stays. The robot, 1.5 m or more behind, loses
# sight of it at the corner; the moving search goes to the corner (where it was last seen) and looks
# up the second corridor (line of sight to the prediction), re-identifies it and follows again.
name: corner
duration: 60.0
map:
  size: [12.0, 12.0]
  origin: [-2.0, -2.0]
  resolution: 0.05
  wall_height: 2.5
  boxes:
    - {center: [2.0, 5.5], size: [8.0, 9.0], height: 2.5, color: [150, 150, 140]}   # inside of the L: x < 6, y > 1
    - {center: [9.0, 4.0], size: [2.0, 12.0], height: 2.5, color: [150, 150, 140]}  # outside of the L: x > 8
    - {center: [4.0, -1.5], size: [8.0, 1.0], height: 2.5, color: [150, 150, 140]}  # below the corridor: y < -1
robot: {pose: [0.0, 0.0, 0.0], radius: 0.25, v_max: 0.5, w_max: 1.0}
people:
  - name: target
    target: true
    height: 1.75
    speed: [0.4, 0.4, 0.4, 0.4, 0.4, 1.0, 1.0]
    path: [[2.3, 0.0, 1.0], [2.0, 0.4], [1.7, 0.0], [2.0, -0.4], [2.3, 0.0], [2.0, 0.0, 4.0],
           [7.0, 0.0], [7.0, 6.0, 40.0]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
    gestures:
      - {t: 7.0, after: calibrated, delay: 1.0, gesture: follow, duration: 2.0}   # not before it faces the robot
