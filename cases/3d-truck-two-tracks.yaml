# The 5-axle articulated truck with roll (3D: two wheels per axle) on different left and
# right wheel tracks: a correlated pair of ISO class C profiles (the isotropic coherence of
# Dodds & Robson 1973, tracks 1.8 m apart) plus a 30 mm step under the right track only, at
# midspan, as a badly finished pothole repair.
name: 3d-truck-two-tracks
description: 3D articulated truck, correlated left/right ISO class C tracks, right-hand step
bridge: ss-25m
vehicles:
  - model: 5-axle-articulated-3d
    speed: 20.0
    start: -25.0
road:
  components:
    - {profile: iso8608, class: C}
    - {profile: step, at: 12.5, height: 0.03, track: right}
  coherence: {model: isotropic, separation: 1.8}
  seed: 7
solver: {dt: 1.0e-3}
