# A small study for the fuzz tests: two grid points and one draw of every distribution kind.
name: fuzz-small-study
base: ../2-axle-truck-ss-25m.yaml
sweep:
  vehicles[0].speed: [20.0, 25.0]
random:
  draws: 1
  keys:
    vehicles[0].start: {distribution: normal, mean: -20.0, std: 1.0, low: -22.0, high: -18.0}
    road.class: {distribution: choice, values: [A, B], weights: [3, 1]}
    vehicles[0].model: {distribution: choice, values: [2-axle-rigid]}
    bridge.section.E: {distribution: lognormal, mean: 3.5e10, std: 1.0e9}
    road.envelope.window: {distribution: uniform, low: 0.2, high: 0.3}
repeats: 1
seed: 11
