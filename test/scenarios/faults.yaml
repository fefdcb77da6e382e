# Scenario 5 (issue 7): faults, injected by test/rostest/scenario_faults.test (sim_node's
# camera_outages / abort_goals_at, the director's kill_perception). Calibration as in follow_l;
# "follow" 1 s after the calibration succeeded (not before t = 7 s); the target walks 4 m along x (t = 10.75..21.75 s; the camera is off for
# t = 13..18 s: Search, a full turn, found again), turns to the robot, shows "wait" at t = 34 s;
# perception is killed at t = 37 s and respawned (in lock-step the clock waits for the respawn:
# it costs no simulated time); "follow" at t = 50 s, or 1 s after perception is back if that is
# later, needs the reloaded profile (the target's box comes from perception); it walks on at
# t = 52 s (the goal active at t = 55 s is aborted).
name: faults
duration: 66.0
map:
  size: [13.0, 6.0]
  origin: [-2.0, -3.0]
  resolution: 0.05
  wall_height: 2.5
robot: {pose: [0.0, 0.0, 0.0], radius: 0.25, v_max: 0.5, w_max: 1.0}
people:
  - name: target
    target: true
    height: 1.75
    speed: 0.4
    path: [[2.3, 0.0, 1.0], [2.0, 0.4], [1.7, 0.0], [2.0, -0.4], [2.3, 0.0], [2.0, 0.0, 4.0],
           [6.2, 0.0], [6.0, 0.0, 30.25], [9.5, 0.0]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
    gestures:
      - {t: 7.0, after: calibrated, delay: 1.0, gesture: follow, duration: 2.0}   # not before it faces the robot
      - {t: 34.0, gesture: wait, duration: 2.0}
      - {t: 50.0, after: perception_restarted, delay: 1.0, gesture: follow, duration: 2.0}
