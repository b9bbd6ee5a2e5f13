# A 15 m simply supported solid reinforced-concrete slab deck as a Kirchhoff plate
# (Bogner-Fox-Schmit elements), free edges along the sides. Modes: bending 6.07 Hz, torsion 15.5 Hz.
name: slab-deck-15m
kind: plate
description: >-
  Simply supported 15 m solid concrete slab deck, 9 m wide and 0.8 m thick, free sides, two
  3.5 m lanes, 2 % damping on modes 1 and 2.
source: >-
  Representative values of a short-span solid slab highway bridge (span/depth about 19);
  concrete E = 35 GPa, nu = 0.2, 2500 kg/m^3 with the surfacing. Not copied from one table.
spans: [15.0]
width: 9.0
supports: [simple, simple]
sides: free
elements_per_span: 20
elements_across: 8
section: {E: 3.5e10, thickness: 0.8, poisson: 0.2, density: 2500}
lanes:
  - {centre: -1.75, width: 3.5}
  - {centre: 1.75, width: 3.5}
damping: {ratio: 0.02, modes: [1, 2]}
