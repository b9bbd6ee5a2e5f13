"""Output quantities at sensors: one table for the reducer, Results, HDF5, export and studies.

Each :class:`SensorQuantity` says which field of the bridge model it reads (the name of a
quantity of :meth:`Bridge.operator <vbi.bridge.protocol.Bridge.operator>`), from which time
derivative of the state (0: displacements, 2: accelerations), in which unit and sign
convention, whether it has a static reference (and so a DAF), and what the summary of
``vbi run --json`` reports of it. :data:`COLUMNS` is the flat list of stored histories
(each quantity, then its static reference right after it): the order of the HDF5 datasets.

A new output quantity is one row here (and, if it reads a new field, that field in the bridge
models that offer it); the reducer, :class:`~vbi.results.SensorResult`, the results file, the
exports and the study store follow from the table.
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = [
    "COLUMNS",
    "QUANTITIES",
    "Column",
    "SensorQuantity",
    "columns",
    "dof_unit",
    "static_key",
]


class SensorQuantity(NamedTuple):
    """One response recorded at every sensor.

    Attributes
    ----------
    key : str
        Name of the history (``SensorResult`` attribute, HDF5 dataset).
    field : str
        The bridge field it reads (a quantity of ``Bridge.operator``).
    time_derivative : int
        0: the field of the displacements; 2: of the accelerations.
    units : str
    positive : str or None
        Sign convention ("up", "sagging", ...).
    description : str
    static : str or None
        Description of its quasi-static reference (stored as ``<key>_static``); None if the
        quantity has none.
    summary : str or None
        What the run summary reports: ``"daf"`` (dynamic and static extremes and their ratio)
        or ``"max_abs"`` (largest magnitude); None for nothing.
    summary_unit : str
        Unit suffix of the summary keys (``dynamic_extreme_m``, ``max_abs_m_s2``).
    envelope : bool
        Recorded along the whole bridge (extremes at every node, ``Results.envelope``).
    per_sensor : str or None
        A sensor parameter the quantity needs: ``"fibre"`` (strain = −z κ with the sensor's
        ``fibre_z``; NaN at sensors without one).
    """

    key: str
    field: str
    time_derivative: int
    units: str
    positive: str | None
    description: str
    static: str | None = None
    summary: str | None = None
    summary_unit: str = ""
    envelope: bool = False
    per_sensor: str | None = None


#: Every sensor quantity, in the order they are stored.
QUANTITIES: tuple[SensorQuantity, ...] = (
    SensorQuantity(
        "deflection",
        "deflection",
        0,
        "m",
        "up",
        "vertical displacement, dynamic (static part included)",
        static="quasi-static deflection under the static wheel loads",
        summary="daf",
        summary_unit="m",
        envelope=True,
    ),
    SensorQuantity("rotation", "rotation", 0, "rad", "counterclockwise", "rotation dw/dx"),
    SensorQuantity(
        "moment",
        "moment",
        0,
        "N m",
        "sagging",
        "bending moment, dynamic (static part included)",
        static="quasi-static moment under the static wheel loads",
        summary="daf",
        summary_unit="nm",
        envelope=True,
    ),
    SensorQuantity(
        "shear",
        "shear",
        0,
        "N",
        "dM/dx",
        "shear force V = dM/dx, dynamic (static part included); V(x+) at a wheel on the point",
        static="quasi-static shear under the static wheel loads",
        summary="daf",
        summary_unit="n",
        envelope=True,
    ),
    SensorQuantity(
        "acceleration",
        "deflection",
        2,
        "m/s^2",
        "up",
        "vertical acceleration",
        summary="max_abs",
        summary_unit="m_s2",
    ),
    SensorQuantity(
        "reaction",
        "reaction",
        0,
        "N",
        "up",
        "support reaction (force of the support on the deck); NaN off a support",
        static="quasi-static support reaction under the static wheel loads",
        summary="daf",
        summary_unit="n",
    ),
    SensorQuantity(
        "strain",
        "curvature",
        0,
        "1",
        "tension",
        "bending strain -z M/EI at the sensor's fibre_z; NaN without one",
        static="quasi-static bending strain under the static wheel loads",
        summary="daf",
        summary_unit="strain",
        per_sensor="fibre",
    ),
    SensorQuantity(
        "m_x",
        "m_x",
        0,
        "N m/m",
        "sagging",
        "plate moment m_x per unit width (bending along x), dynamic (static part included)",
        static="quasi-static m_x under the static wheel loads",
        summary="daf",
        summary_unit="nm_m",
        envelope=True,
    ),
    SensorQuantity(
        "m_y",
        "m_y",
        0,
        "N m/m",
        "sagging",
        "plate moment m_y per unit width (bending across), dynamic (static part included)",
        static="quasi-static m_y under the static wheel loads",
        summary="daf",
        summary_unit="nm_m",
        envelope=True,
    ),
    SensorQuantity(
        "m_xy",
        "m_xy",
        0,
        "N m/m",
        "2 D_xy w_xy",
        "plate twisting moment m_xy per unit width, dynamic (static part included)",
        static="quasi-static m_xy under the static wheel loads",
        summary="daf",
        summary_unit="nm_m",
        envelope=True,
    ),
)


class Column(NamedTuple):
    """A stored sensor history: (key, units, sign convention, description)."""

    key: str
    units: str
    positive: str | None
    description: str


def dof_unit(name: str) -> str:
    """Unit of a displacement DOF from its name: ``rad`` for theta/beta/phi DOFs, else ``m``."""
    return "rad" if name.split("_")[0].lower() in ("theta", "beta", "phi") else "m"


def static_key(key: str) -> str:
    """Name of the static reference history of quantity ``key``."""
    return f"{key}_static"


def columns(quantities: tuple[SensorQuantity, ...] = QUANTITIES) -> tuple[Column, ...]:
    """The stored histories of ``quantities``: each one, then its static reference."""
    out = []
    for q in quantities:
        out.append(Column(q.key, q.units, q.positive, q.description))
        if q.static is not None:
            out.append(Column(static_key(q.key), q.units, q.positive, q.static))
    return tuple(out)


#: Every stored sensor history, in file order.
COLUMNS: tuple[Column, ...] = columns()
