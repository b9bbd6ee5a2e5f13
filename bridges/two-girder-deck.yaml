# Modes of a 20 m two-girder composite deck, computed by bridges/two-girder-deck.py
# (a grillage independent of vbi's beam model) and stored as a mode file.
name: two-girder-deck
kind: modal
description: >-
  Simply supported 20 m two-girder steel-concrete deck, girders at y = +-1.75 m, the
  12 lowest modes of a grillage (bridges/two-girder-deck.py), 2 % modal damping.
file: two-girder-deck-modes.vtu
frequencies_hz: [4.609926, 6.442117, 18.202218, 21.361875, 38.809752, 42.374951, 45.949771, 51.390920, 58.669009, 65.243613, 72.973211, 80.081281]
damping: {ratio: 0.02}
