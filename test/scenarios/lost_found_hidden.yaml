# lost_found as issue 7 first meant it (issue 15): calibration and "follow" as in lost_found; the
# target walks 2.5 m along x, turns left round the far side of a tall cabinet and stays behind it,
# at (4.2, 2.5), for the rest of the run. From where the robot stops following (about 1.5 m short of
# the corner) the cabinet hides the target from every heading, so the in-place sweep alone finds
# nobody and gives up to Steady; the moving search must go to where the target was last seen
# (round the cabinet's corner) and look toward where it went, re-identify it and follow again.
name: lost_found_hidden
duration: 60.0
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
    speed: [0.4, 0.4, 0.4, 0.4, 0.4, 0.5, 0.8, 0.8, 0.8]
    path: [[2.3, 0.0, 1.0], [2.0, 0.4], [1.7, 0.0], [2.0, -0.4], [2.3, 0.0], [2.0, 0.0, 4.0],
           [4.5, 0.0], [5.4, 0.3], [5.4, 2.5], [4.2, 2.5, 40.0]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
    gestures:
      - {t: 7.0, after: calibrated, delay: 1.0, gesture: follow, duration: 2.0}   # not before it faces the robot
