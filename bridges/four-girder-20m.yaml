# A 20 m simply supported two-lane highway bridge as a grillage: four steel plate girders
# under a 0.22 m concrete slab (the composite girder's I in steel units), slab strips as the
# transverse members, end diaphragms. Modes (vbi modes): bending 5.69 Hz, torsion 5.74 Hz.
name: four-girder-20m
kind: grillage
description: >-
  Simply supported 20 m four-girder steel-concrete composite deck, girders at 2.5 m spacing,
  two 3.5 m lanes, slab strips and end diaphragms, 2 % damping on modes 1 and 2.
source: >-
  Representative values of a short-span composite girder bridge of the kind studied by
  Kim, Kawatani & Kim (2005) Comput. Struct. 83, 1627-1645 and González, OBrien, Cantero et
  al. (2010) (girder EI 4.2e9 N m^2, 2000 kg/m with the slab; open girders, small J); the
  grillage idealisation after Hambly (1991) Bridge Deck Behaviour, ch. 5 (slab strips with
  I = t^3/12 and J = t^3/6 per metre). Not copied from one table.
spans: [20.0]
supports: [pinned, pinned]
elements_per_span: 20
girders:
  - {y: -3.75, E: 2.1e11, I: 0.020, G: 8.1e10, J: 2.0e-4, mass_per_length: 2000, torsion_mass: 1000}
  - {y: -1.25, E: 2.1e11, I: 0.020, G: 8.1e10, J: 2.0e-4, mass_per_length: 2000, torsion_mass: 1000}
  - {y: 1.25, E: 2.1e11, I: 0.020, G: 8.1e10, J: 2.0e-4, mass_per_length: 2000, torsion_mass: 1000}
  - {y: 3.75, E: 2.1e11, I: 0.020, G: 8.1e10, J: 2.0e-4, mass_per_length: 2000, torsion_mass: 1000}
slab: {E: 3.5e10, G: 1.46e10, I: 8.87e-4, J: 1.77e-3}
diaphragms: {stations: [0.0, 20.0], E: 2.1e11, G: 8.1e10, I: 5.0e-3, J: 1.0e-4, mass_per_length: 150}
deck: {y_min: -5.0, y_max: 5.0}
lanes:
  - {centre: -1.75, width: 3.5}
  - {centre: 1.75, width: 3.5}
damping: {ratio: 0.02, modes: [1, 2]}
