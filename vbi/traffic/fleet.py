"""A truck of the stream as a vehicle: the class's parent model scaled to the sampled truck.

A sampled truck has a gross weight W, axle-load shares p (summing to 1) and axle spacings s
(front to rear). Its vehicle is the class's parent vehicle file with:

1. **Spacings.** The front axle keeps its place on its body; every following axle of the
   same body is placed at the sampled spacing behind the previous one. For an articulated
   parent, the spacing from the tractor's last axle to the trailer's first moves the kingpin
   on the trailer (``articulation.x_trailer``), not the fifth wheel on the tractor.
2. **Masses.** Unsprung masses, suspensions and tyres are the class's (the parent's). The
   static axle loads of the vehicle are linear in each body's weight ``W_b`` and first
   moment ``W_b δ_b`` about its centre of gravity (δ_b: a shift of the CG, forward):
   ``a = a_u + A [W_T, W_T δ_T, W_S, W_S δ_S]``, A from static solves of the vehicle's own
   stiffness on a rigid road (the tyres and suspensions decide how a tandem or tridem
   shares its load). The body weights and moments are the least-squares fit of the sampled
   axle loads W p under the exact constraint Σ a = W. So the **gross weight is exact**; the
   axle loads are exact where the bodies' CG positions can carry them (a 2-axle rigid truck:
   any shares; a steer axle plus a tandem: the steer load and the tandem's total, split
   within the tandem by its suspensions), the nearest otherwise.
3. **Inertias.** Each body's pitch (and roll) inertia is scaled with its mass; its CG moves
   by δ_b (every axle and the hinge point of that body are given relative to the new CG).

Without ``axle_shares`` the parent's shares at the sampled weight are kept (δ = 0, both
bodies scaled by one factor). A ``moving-force`` parent takes W p at the sampled spacings
exactly; a ``sprung-mass`` or ``moving-mass`` parent gets the mass W / g. The result is a
plain vehicle mapping (a valid vehicle file), so everything downstream is unchanged.
"""

from __future__ import annotations

import copy
import json

import numpy as np

from vbi.errors import InputError, Problem

__all__ = ["axle_count", "scaled_vehicle", "unsprung_weight", "vehicle_model"]


def unsprung_weight(data: dict, g: float = 9.81) -> float:
    """The weight of a vehicle mapping's unsprung masses [N] (0 for the limiting kinds)."""
    if data.get("kind") not in ("rigid", "quarter-car", "articulated"):
        return 0.0
    bodies = [data["tractor"]] + ([data["trailer"]] if "trailer" in data else [])
    return g * sum(float(a.get("unsprung_mass", 0.0)) for b in bodies for a in b["axles"])


def vehicle_model(data: dict):
    """The vehicle model of a vehicle mapping (validated as a vehicle file would be)."""
    from vbi.checks import checked_vehicle_spec
    from vbi.config import Document
    from vbi.vehicle import build_vehicles

    spec = checked_vehicle_spec(Document(json.loads(json.dumps(data)), "<traffic fleet>"))
    return build_vehicles(spec)[0]


def _unchecked_model(data: dict):
    """The model of a vehicle mapping validated by the input layer only: a class's parent
    (checked whole with its model when the traffic file was read) at sampled spacings. The
    scaled truck is checked whole in its event's case; a fit that fails here is redone on
    :func:`vehicle_model`, whose checks then say why."""
    from vbi.config import Document
    from vbi.input import vehicle_spec_from
    from vbi.vehicle import build_vehicles

    with np.errstate(all="raise"):
        return build_vehicles(vehicle_spec_from(Document(data, "<traffic fleet>")))[0]


def axle_count(data: dict) -> int:
    """Number of axles of a vehicle mapping (its lead vehicle)."""
    kind = data.get("kind")
    if kind in ("sprung-mass", "moving-mass"):
        return 1
    if kind == "moving-force":
        return len(data["axles"])
    n = len(data["tractor"]["axles"])
    if kind == "articulated":
        n += len(data["trailer"]["axles"])
    return n


def _place(axles: list, spacings: list[float]) -> None:
    for k in range(1, len(axles)):
        axles[k]["x"] = axles[k - 1]["x"] - spacings[k - 1]


def _apply_spacings(data: dict, spacings: list[float]) -> None:
    kind = data["kind"]
    if kind == "moving-force":
        _place(data["axles"], spacings)
        return
    tractor = data["tractor"]["axles"]
    n_t = len(tractor)
    _place(tractor, spacings[: n_t - 1])
    if kind == "articulated":
        trailer = data["trailer"]
        hinge = trailer["articulation"]
        first = trailer["axles"][0]["x"]
        # trailer axle in the tractor frame: x_tractor - x_trailer + x; put it s behind
        hinge["x_trailer"] = (
            hinge.get("x_tractor", 0.0) + first - tractor[-1]["x"] + spacings[n_t - 1]
        )
        _place(trailer["axles"], spacings[n_t:])


def _bodies(data: dict, model) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Per body: its key, g of its CG's vertical displacement, g of its pitch."""
    names = list(model.dof_names)

    def unit(name: str) -> np.ndarray:
        e = np.zeros(len(names))
        if name in names:
            e[names.index(name)] = 1.0
        return e

    out = [("tractor", unit("y_T"), unit("theta_T"))]
    if data["kind"] == "articulated":
        hinge = data["trailer"]["articulation"]
        g = unit("y_T") + hinge.get("x_tractor", 0.0) * unit("theta_T")
        out.append(("trailer", g - hinge.get("x_trailer", 0.0) * unit("theta_S"), unit("theta_S")))
    return out


def _axle_loads(model, w: np.ndarray) -> np.ndarray:
    """Static axle loads [N] under generalised downward weights ``w`` [N] (rigid road);
    ``w`` (n,) or (n, k): k load cases solved at once, loads (n_axles,) or (n_axles, k)."""
    free = model._free()
    w = np.asarray(w, float)
    z = np.zeros((model.n_dofs, *w.shape[1:]))
    z[free] = np.linalg.solve(model.K[np.ix_(free, free)], -w[free])
    wheels = -model.tyre_k.reshape(-1, *([1] * (w.ndim - 1))) * (model.wheel_map @ z)
    one_hot = np.eye(model.n_axles)[model.wheel_axle]  # (n_wheels, n_axles)
    return one_hot.T @ wheels


def _fit(data: dict, model, gross: float, target: np.ndarray | None, g: float):
    """Body weights [N] and CG shifts [m] carrying ``gross`` (and ``target`` axle loads)."""
    bodies = _bodies(data, model)
    masses = [float(data[b]["mass"]) for b, _, _ in bodies]
    sprung = g * sum(m * gv for m, (_, gv, _) in zip(masses, bodies, strict=True))
    w_u = g * model.weights - sprung  # the unsprung masses' weights
    a_u = _axle_loads(model, w_u)
    rest = gross - float(a_u.sum())
    if rest <= 0:
        raise ValueError(
            f"a gross weight of {gross:.6g} N is below the class's unsprung weight "
            f"{a_u.sum():.6g} N"
        )
    if target is None:
        scale = rest / (g * sum(masses))
        return [m * g * scale for m in masses], [0.0] * len(masses)
    A = _axle_loads(model, np.column_stack([v for _, gv, gp in bodies for v in (gv, gp)]))
    n = A.shape[1]
    c = np.zeros(n)
    c[0::2] = 1.0  # Σ axle loads = Σ body weights
    # least squares subject to the weight: the KKT system
    kkt = np.zeros((n + 1, n + 1))
    kkt[:n, :n] = A.T @ A
    kkt[:n, n] = kkt[n, :n] = c
    rhs = np.concatenate([A.T @ (target - a_u), [rest]])
    p = np.linalg.lstsq(kkt, rhs, rcond=None)[0][:n]
    weights, moments = p[0::2], p[1::2]
    if np.any(weights <= 0.05 * rest):
        return _fit(data, model, gross, None, g)  # shares no CG can carry: keep the parent's
    return list(weights), list(moments / weights)


def scaled_vehicle(
    parent: dict,
    gross_weight: float | None,
    shares: np.ndarray | None,
    spacings: np.ndarray | None,
    name: str,
    g: float = 9.81,
) -> dict:
    """The vehicle mapping of one sampled truck (see the module docstring).

    Parameters
    ----------
    parent : dict
        The class's vehicle file data (library references inlined).
    gross_weight : float or None
        W [N]; None keeps the parent's.
    shares : ndarray or None
        Axle-load shares, one per axle, summing to 1.
    spacings : ndarray or None
        Axle spacings front to rear [m] (one fewer than the axles).
    name : str
        The vehicle's name.
    g : float
        Gravity [m/s²] (the case's).
    """
    data = copy.deepcopy(parent)
    data["name"] = name
    kind = data.get("kind")
    if data.get("towed") is not None:
        raise InputError(Problem("<traffic fleet>", (), "a class's model cannot tow a trailer"))
    if spacings is not None and len(spacings):
        _apply_spacings(data, [float(s) for s in spacings])
    if gross_weight is None:
        return data
    if kind == "moving-force":
        n = len(data["axles"])
        p = np.full(n, 1.0 / n) if shares is None else np.asarray(shares, float)
        if shares is None:
            loads = np.array([a["load"] for a in data["axles"]], float)
            p = loads / loads.sum()
        for a, share in zip(data["axles"], p, strict=True):
            a["load"] = float(gross_weight * share)
        return data
    if kind in ("sprung-mass", "moving-mass"):
        data["mass"] = float(gross_weight / g)
        return data
    target = None if shares is None else gross_weight * np.asarray(shares, float)
    try:
        weights, shifts = _fit(data, _unchecked_model(data), float(gross_weight), target, g)
    except Exception:  # what the model checks would say, or the fit's own refusal
        model = vehicle_model(data)
        try:
            weights, shifts = _fit(data, model, float(gross_weight), target, g)
        except ValueError as exc:
            raise InputError(Problem(name, (), str(exc))) from None
    keys = ["tractor", "trailer"][: len(weights)]
    for key, weight, shift in zip(keys, weights, shifts, strict=True):
        body = data[key]
        factor = weight / g / float(body["mass"])
        body["mass"] = float(weight / g)
        for inertia in ("pitch_inertia", "roll_inertia"):
            if inertia in body:
                body[inertia] = float(body[inertia] * factor)
        for axle in body["axles"]:
            axle["x"] = float(axle["x"] - shift)
        if key == "tractor" and "trailer" in data:
            hinge = data["trailer"]["articulation"]
            hinge["x_tractor"] = float(hinge.get("x_tractor", 0.0) - shift)
        if key == "trailer":
            hinge = body["articulation"]
            hinge["x_trailer"] = float(hinge.get("x_trailer", 0.0) - shift)
    return data
