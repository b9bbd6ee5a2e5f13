# The 3D 5-axle articulated truck off-centre on a deck imported as a mode file: the 12 modes
# of a 20 m two-girder deck (bridges/two-girder-deck.yaml, computed by
# bridges/two-girder-deck.py and stored as a VTU quad mesh). The truck's centre line runs
# 0.6 m left of the deck's axis, so the torsional modes are excited; sensors on the axis read
# deflection and acceleration (the file holds no moment fields: no moments are reported).
name: 3d-truck-two-girder-modes
description: 3D articulated truck 0.6 m off-centre on an imported two-girder mode file, ISO B
bridge:
  kind: modal
  file: ../bridges/two-girder-deck-modes.vtu
  frequencies_hz: [4.609926, 6.442117, 18.202218, 21.361875, 38.809752, 42.374951, 45.949771, 51.390920, 58.669009, 65.243613, 72.973211, 80.081281]
  damping: {ratio: 0.02}
  lane: 0.6
vehicles:
  - model: 5-axle-articulated-3d
    speed: 22.0
    start: -25.0
road:
  left:
    components:
      - {profile: iso8608, class: B}
  right:
    components:
      - {profile: iso8608, class: B}
  seed: 11
solver: {dt: 1.0e-3}
output:
  sensors:
    - {name: midspan, x: 10.0}
    - {name: quarter, x: 5.0}
