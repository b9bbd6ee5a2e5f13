"""Moving-force method: no interaction, to show what interaction changes.

The vehicles are marched alone on the rigid road (the profile only, no bridge deflection
under the wheels), which gives their contact-force histories; the bridge is then marched
alone under those forces. Both marches are those of the whole-history iteration
(:mod:`vbi.coupling.history`): this is its first half-sweep, the classical "moving load"
model with the vehicle's own dynamics on the road. The returned state is consistent: bridge
DOFs from the bridge march, vehicle DOFs from the vehicle march. Prescribed moving forces
(vehicles without DOFs) keep their loads, so on them this method equals every other.
"""

from __future__ import annotations

import numpy as np

from vbi.coupling.effective import effective_matrices
from vbi.coupling.history import BridgeAlone, VehiclesAlone, contact_points
from vbi.coupling.method import CouplingMethod

__all__ = ["MovingForceMethod"]


class MovingForceMethod(CouplingMethod):
    """The vehicles on the rigid road, then the bridge under their contact forces.

    The contact forces (N, compression positive) are those of the vehicles on the rigid road.
    """

    name = "moving-force"

    def march(self) -> None:
        system = self.system
        nb = system.nb
        eff = effective_matrices(system)
        vehicles = self.track(VehiclesAlone(system, eff))
        bridge = BridgeAlone(system, eff)
        self.track(bridge.solver)
        z, lam = vehicles.march(self.start[:, nb:], *contact_points(system, None, None))
        lam[0] = self.lam0
        u = bridge.march(self.start[:, :nb], lam)
        self.stats["bridge_solver"] = bridge.solver.name
        self.state = np.concatenate([u, z], axis=2)
        self.contact_force = lam
