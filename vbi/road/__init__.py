"""Road profiles: the surface elevation r(x) under every wheel track, and its slope.

A road is specified by a mapping — a case's ``road:`` key, or on its own as a *profile
definition* file (``vbi profile FILE``, ``vbi validate FILE``)::

    road: {profile: iso8608, class: B, seed: 7, envelope: {window: 0.24}}

Profile types (``profile:``; :mod:`vbi.input.road_components`): ``smooth``, ``iso8608`` (random,
ISO 8608 class A–H, :mod:`vbi.road.iso8608`), ``harmonic``, ``step``, ``ramp``, ``bump``,
``pothole``, ``plank`` (at the bridge ends), ``file`` (measured CSV, :mod:`vbi.measured`).
Any sum of them: ``components: [...]``. Two wheel tracks: ``left:``/``right:``, or a random
profile as a correlated pair with ``coherence:`` (:mod:`vbi.road.tracks`). Tyre envelopment:
``envelope: {window: L}`` (:mod:`vbi.road.envelope`). The forms are described in
:mod:`vbi.input.road`, which validates them (this package is the numeric model only).

Building: ``build_road(spec, RoadExtent(x_start, x_end, bridge_start, bridge_end, n_tracks),
seed=None, base_dir=None) -> Road``; ``Road.elevation(x, track)`` (m, positive up) and
``Road.slope(x, track)`` (dr/dx, its exact derivative), vectorised; x outside
[x_start, x_end] is a ValueError. Roughness: ``iri(road, track)`` in m/km (:mod:`vbi.road.iri`).

Conventions: x (m) along the bridge from its left end, vehicles drive toward +x; track 0 is
the left wheel track, track 1 the right one; planar vehicles use track 0.
"""

from vbi.measured import MeasuredProfile, read_profile_csv
from vbi.road.extent import RoadExtent
from vbi.road.iri import iri, iri_of_samples
from vbi.road.iso8608 import class_gd0
from vbi.road.model import Road, build_road, seed_entropy, track_count

__all__ = [
    "MeasuredProfile",
    "Road",
    "RoadExtent",
    "build_road",
    "class_gd0",
    "iri",
    "iri_of_samples",
    "read_profile_csv",
    "seed_entropy",
    "track_count",
]
