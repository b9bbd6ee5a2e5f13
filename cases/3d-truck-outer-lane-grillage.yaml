# The 3D 5-axle articulated truck in the outer lane (lane 1) of a four-girder grillage deck
# over ISO class B wheel tracks: its wheels load the girders at their own (x, y), the two
# girders under lane 1 most; moments and deflections per girder, each with its DAF.
name: 3d-truck-outer-lane-grillage
description: 3D articulated truck in lane 1 of a four-girder grillage, ISO B wheel tracks
bridge: four-girder-20m
vehicles:
  - model: 5-axle-articulated-3d
    speed: 22.0
    start: -20.0
    lane: 1
road:
  left:
    components:
      - {profile: iso8608, class: B}
  right:
    components:
      - {profile: iso8608, class: B}
  seed: 3
solver: {dt: 2.0e-3}
output:
  sensors:
    - {name: g1-mid, x: 10.0, girder: 1}
    - {name: g2-mid, x: 10.0, girder: 2}
    - {name: g3-mid, x: 10.0, girder: 3}
    - {name: g4-mid, x: 10.0, girder: 4}
