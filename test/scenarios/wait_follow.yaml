# Scenario 4 (issue 7): wait / follow gestures. Calibration as in follow_l (the target stands 1 s,
# walks a small loop alone, faces the robot at t = 6.75 s), "follow" 1 s after the calibration
# succeeded (not before t = 7 s); the target walks
# 3 m, turns to the robot and shows "wait" at t = 19.5 s, then walks on to x = 7.5 m while the
# robot must stay stopped; it turns again and shows "follow" at t = 30 s: the robot resumes and
# follows it to the end of the room.
name: wait_follow
duration: 45.0
map:
  size: [13.0, 6.0]
  origin: [-2.0, -3.0]
  resolution: 0.05
  wall_height: 2.5
  boxes:
    - {center: [4.0, 2.4], size: [2.0, 0.8], height: 0.9, color: [120, 85, 55]}
robot: {pose: [0.0, 0.0, 0.0], radius: 0.25, v_max: 0.5, w_max: 1.0}
people:
  - name: target
    target: true
    height: 1.75
    speed: 0.4
    path: [[2.3, 0.0, 1.0], [2.0, 0.4], [1.7, 0.0], [2.0, -0.4], [2.3, 0.0], [2.0, 0.0, 4.0],
           [5.0, 0.0], [4.8, 0.0, 3.25], [7.5, 0.0], [7.3, 0.0, 8.0], [9.5, 0.0]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
    gestures:
      - {t: 7.0, after: calibrated, delay: 1.0, gesture: follow, duration: 2.0}   # not before it faces the robot
      - {t: 19.5, gesture: wait, duration: 2.0}
      - {t: 30.0, gesture: follow, duration: 2.0}
