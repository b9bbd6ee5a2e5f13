"""Random traffic streams over a bridge and the lifetime DAF (``vbi traffic``).

A traffic file (:mod:`vbi.traffic.spec`) gives lanes with their flows (constant, or by hour
of the day: :mod:`vbi.traffic.flows`) and a fleet of truck classes with distributions of their
properties (:mod:`vbi.distributions`, shared with studies); :mod:`vbi.traffic.stream` draws a
seeded stream of trucks (or :mod:`vbi.traffic.wim` replays a weigh-in-motion record),
:mod:`vbi.traffic.events` cuts it into bridge events (the trucks on the bridge together),
:mod:`vbi.traffic.fleet` turns each truck into a vehicle scaled from its class's parent, and
:mod:`vbi.traffic.study` runs the events (each lane's trucks on its own road:
:mod:`vbi.road.lanes`) through the batch engine (:mod:`vbi.batch`: the
store, journal, resume, process pool or Dask). :mod:`vbi.traffic.extremes` and
:mod:`vbi.traffic.lifetime` fit the daily maxima and give the assessment DAF.

The sampling and statistics modules (``distributions``, ``flows``, ``stream``, ``events``,
``extremes``) import neither pydantic nor the input layer.
"""
