# Issue 8, appearance drift: the target's look changes gradually while the robot follows it, then
# a person dressed like the target's NEW look crosses between them (adapting toward the new look
# is the risk: a false follow). As in distractors.yaml the target is calibrated alone first
# (stands 1 s, walks a small loop, faces the robot at t = 6.75 s) and, so that a slow calibration
# on a loaded machine (60 frames) is over first, shows "follow" at t = 11 s (or 1 s after the
# calibration succeeded, if that is later); it
# walks off along x at t = 14.75 s. From t = 18 s to 33 s it walks into a dim, warm-lit hall
# (lighting gain 1 -> 0.6, warm tint) while its red-and-white striped top fades into a navy one
# (a gradual proxy for zipping a navy jacket up: both stripe colours blend to navy, so the
# pattern never switches abruptly). Without adaptation the calibrated model loses the target
# halfway (offline probe: d / lambda of its back ~0.7 before, ~1.35 after). At t = 33 s a person
# in the NEW look (navy top, the same trousers), hidden until then behind a wall on the right,
# comes through its door (x 10..11) and crosses between the robot and the target (t ~ 41 s).
name: drift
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
lighting:
  - {t: 18.0, duration: 15.0, gain: 0.6, tint: [255, 215, 165]}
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
      - {t: 18.0, duration: 15.0, clothing: {shirt: {color: [30, 40, 90], pattern: hstripes, color2: [30, 40, 90], scale: 0.1}}}
  - name: new_look
    height: 1.74
    start_time: 33.0
    speed: 0.6
    path: [[9.0, -3.5], [10.5, -3.5], [10.5, 4.0]]
    clothing:
      shirt: {color: [30, 40, 90]}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
