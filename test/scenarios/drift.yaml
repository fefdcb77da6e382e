# Issue 8, appearance drift: the target's look changes gradually while the robot follows it, then
# a person dressed like the target's NEW look crosses between them (adapting toward the new look
# is the risk: a false follow). As in distractors.yaml the target is calibrated alone first
# (stands 1 s, walks a small loop, faces the robot at t = 6.75 s), shows "follow" at t = 8 s and
# walks off along x at t = 10.75 s. From t = 14 s to 29 s it walks into a dim, warm-lit hall
# (lighting gain 1 -> 0.7, warm tint) while its striped shirt drifts from red to blue (it pulls a
# blue jacket on, or a colour-shifting light; the stripes stay). At t = 31 s the look-alike in
# the new blue-striped shirt starts across the target's path, 2 m ahead of it.
name: drift
duration: 55.0
map:
  size: [16.0, 9.0]
  origin: [-2.0, -4.5]
  resolution: 0.05
  wall_height: 2.5
  boxes:
    - {center: [6.0, 3.6], size: [2.0, 0.8], height: 0.9, color: [120, 85, 55]}
lighting:
  - {t: 14.0, duration: 15.0, gain: 0.7, tint: [255, 220, 175]}
robot: {pose: [0.0, 0.0, 0.0], radius: 0.25, v_max: 0.5, w_max: 1.0}
people:
  - name: target
    target: true
    height: 1.75
    speed: [0.4, 0.4, 0.4, 0.4, 0.4, 0.35, 0.35]
    path: [[2.8, 0.0, 1.0], [2.5, 0.4], [2.2, 0.0], [2.5, -0.4], [2.8, 0.0], [2.5, 0.0, 4.0], [11.0, 0.0], [12.0, 2.0]]
    clothing:
      shirt: {color: [200, 35, 35], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
    gestures:
      - {t: 8.0, gesture: follow, duration: 2.0}
    appearance_changes:
      - {t: 14.0, duration: 15.0, clothing: {shirt: {color: [40, 70, 180], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}}}
  - name: new_look
    height: 1.74
    start_time: 31.0
    speed: 0.6
    path: [[10.5, -4.0], [10.5, 4.0]]
    clothing:
      shirt: {color: [40, 70, 180], pattern: hstripes, color2: [235, 235, 235], scale: 0.1}
      pants: {color: [40, 55, 120]}
      skin: [224, 172, 135]
      hair: [45, 30, 20]
