# The 3D 5-axle articulated truck in lane 2 of a 15 m solid slab deck (a Kirchhoff plate)
# over ISO class B wheel tracks: deflection, acceleration and the plate moments m_x, m_y,
# m_xy per metre at midspan under the lane, on the axis and at the far edge.
name: 3d-truck-plate-deck
description: 3D articulated truck in lane 2 of a plate slab deck, ISO B wheel tracks
bridge: slab-deck-15m
vehicles:
  - model: 5-axle-articulated-3d
    speed: 22.0
    start: -20.0
    lane: 2
road:
  left:
    components:
      - {profile: iso8608, class: B}
  right:
    components:
      - {profile: iso8608, class: B}
  seed: 4
solver: {dt: 2.0e-3}
output:
  sensors:
    - {name: lane2-mid, x: 7.5, y: 1.75}
    - {name: axis-mid, x: 7.5, y: 0.0}
    - {name: edge-mid, x: 7.5, y: -4.5}
