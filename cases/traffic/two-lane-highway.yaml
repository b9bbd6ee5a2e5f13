# An example fleet on a two-lane highway, one lane each way, 2,000 trucks per day in all.
# The class shares, weights, spacings and speeds are representative values chosen by the vbi
# project for this example (in the ranges reported for European motorway weigh-in-motion
# data, e.g. OBrien & Enright 2011, Enright & OBrien 2013), not a fit of a measured record.
#   vbi traffic cases/traffic/two-lane-highway.yaml --bridge ss-25m --days 1 -o traffic.h5
name: two-lane-highway
description: Two-lane highway, one lane each way, 2000 trucks/day, five truck classes
seed: 2026
lanes:
  - {name: eastbound, direction: 1, flow: 41.667}     # trucks per hour (1000 per day)
  - {name: westbound, direction: -1, flow: 41.667}
min_gap: 5.0                # m, least clearance between trucks of a lane
fleet:
  - name: 2-axle
    model: 2-axle-rigid
    share: 0.30
    gross_weight: {distribution: mixture, weights: [0.5, 0.5], means: [8.0e4, 1.5e5], stds: [1.5e4, 2.5e4], low: 4.0e4, high: 2.2e5}  # N
    axle_shares: {mean: [0.40, 0.60], concentration: 200}
    spacings: [{distribution: normal, mean: 5.0, std: 0.5, low: 3.5, high: 6.5}]   # m
    speed: {distribution: normal, mean: 23.0, std: 2.0, low: 16.0, high: 30.0}      # m/s
    correlation: [{between: [gross_weight, "spacings[0]"], r: 0.3}]
  - name: 3-axle
    model: 3-axle-rigid
    share: 0.10
    gross_weight: {distribution: normal, mean: 1.8e5, std: 4.0e4, low: 8.0e4, high: 3.0e5}
    axle_shares: {mean: [0.30, 0.35, 0.35], concentration: 200}
    spacings:
      - {distribution: normal, mean: 4.5, std: 0.4, low: 3.5, high: 5.5}
      - {distribution: normal, mean: 1.35, std: 0.05, low: 1.2, high: 1.5}
    speed: {distribution: normal, mean: 22.0, std: 2.0, low: 16.0, high: 30.0}
  - name: 4-axle
    model: 4-axle-articulated
    share: 0.10
    gross_weight: {distribution: normal, mean: 2.4e5, std: 5.0e4, low: 1.2e5, high: 3.8e5}
    axle_shares: {mean: [0.20, 0.30, 0.25, 0.25], concentration: 200}
    spacings:
      - {distribution: normal, mean: 3.6, std: 0.3, low: 3.0, high: 4.2}
      - {distribution: normal, mean: 6.5, std: 0.8, low: 5.0, high: 8.0}
      - {distribution: normal, mean: 1.3, std: 0.05, low: 1.2, high: 1.4}
    speed: {distribution: normal, mean: 22.0, std: 2.0, low: 16.0, high: 30.0}
  - name: 5-axle
    model: 5-axle-articulated
    share: 0.50
    gross_weight: {distribution: mixture, weights: [0.3, 0.7], means: [1.6e5, 3.6e5], stds: [2.5e4, 4.5e4], low: 1.2e5, high: 4.8e5}
    axle_shares: {mean: [0.16, 0.27, 0.19, 0.19, 0.19], concentration: 300}
    spacings:
      - {distribution: normal, mean: 3.6, std: 0.2, low: 3.1, high: 4.1}
      - {distribution: normal, mean: 6.2, std: 0.6, low: 5.0, high: 7.5}
      - {distribution: normal, mean: 1.31, std: 0.03, low: 1.2, high: 1.4}
      - {distribution: normal, mean: 1.31, std: 0.03, low: 1.2, high: 1.4}
    speed: {distribution: normal, mean: 22.0, std: 1.5, low: 16.0, high: 28.0}
    correlation: [{between: [gross_weight, speed], r: -0.2}]
road: {profile: iso8608, class: A, envelope: {window: 0.24}}
approach: 15.0              # m of road before the bridge for the first truck of an event
solver: {dt: 2.0e-3}
output: {sensors: [{name: midspan, x: 12.5}, {name: quarter, x: 6.25}]}
statistics: {distribution: gumbel, return_period_years: 1000, days_per_year: 250, bootstrap: 500}
