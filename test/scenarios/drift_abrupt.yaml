# Issue 8, abrupt appearance change: drift.yaml's layout and timing, but the target takes its
# red-and-white striped jacket off at t = 22 s in 2 s (a plain white T-shirt underneath; the
# pattern switches halfway) under unchanged light; at t = 33 s a person in the NEW look (white
# T-shirt, the same trousers), hidden until then behind the wall on the right, comes through its
# door (x 10..11) and crosses between the robot and the target (t ~ 41 s). An abrupt change gives
# adaptation no clear frame to learn from: this scenario measures that limit (offline probe:
# d / lambda of the target's back ~0.7 before, ~1.2 after).
name: drift_abrupt
duration: 60.0
map:
  size: [16.0, 9.0]
  origin: [-2.0, -4.5]
  resolution: 0.05
  wall_height: 2.5
  walls:
    - {from: [4.0, -2.6], to: [10.0, -2.6], color: [200, 200, 190]}
    - {from: [11.0, -2.6], to: [14.0, -2.6], color: [200, 200, 190]}
  boxes:
    - {center: [6.0, 3.6], size: [2.0, 0.8], height: 0.9, color: [120, 85, 55]}
robot: {pose: [0.0, 0.0, 0.0], radius: 0.25, v_max: 0.5, w_max: 1.0}
people:
  - name: target
    target: true
    height: 1.75
    speed: [0.4, 0.4, 0.4, 0.4, 0.4, 0.35, 0.35]
    path: [[2.8, 0.0, 1.0], [2.5, 0.4], [2.2, 0.0], [2.5, -0.4], [2.8, 0.0], [2.5, 0.0, 8.0], [11.0, 0.0], [12.0, 2.0]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
    gestures:
      - {t: 11.0, after: calibrated, delay: 1.0, gesture: follow, duration: 2.0}
    appearance_changes:
      - {t: 22.0, duration: 2.0, clothing: {shirt: {color: [235, 235, 235], pattern: solid}}}
  - name: new_look
    height: 1.74
    start_time: 33.0
    speed: 0.6
    path: [[9.0, -3.5], [10.5, -3.5], [10.5, 4.0]]
    clothing:
      shirt: {color: [235, 235, 235]}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
