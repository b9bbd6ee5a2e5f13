"""The results file layout: format identity, metadata keys, sensor quantities, DOF units.

Shared by the writer (:mod:`vbi.io.hdf5`) and the reader (:mod:`vbi.io.reader`); the layout
itself is documented in ``docs/results-format.md``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

from vbi.quantities import COLUMNS, dof_unit

_NODE_DOF = re.compile(r"(w|theta)\[(\d+)\]")

__all__ = [
    "FILE_KEYS",
    "FORMAT",
    "FORMAT_VERSION",
    "KIND",
    "SENSOR_QUANTITIES",
    "dof_unit",
    "node_dof_map",
]

FORMAT = "vbi.results"
FORMAT_VERSION = 2
KIND = "crossing"

#: Keys that :func:`load_results` adds to ``Results.info`` from the file's metadata; the
#: writer takes ``case_dir`` and ``case_source`` from them when it re-writes loaded results,
#: and never copies them into the stored ``info``.
FILE_KEYS = (
    "file",
    "format_version",
    "vbi_version",
    "created",
    "case_dir",
    "case_source",
    "bridge_dof_map",
)

#: Stored sensor histories (key, units, sign convention, description): the table of
#: :mod:`vbi.quantities`, in file order.
SENSOR_QUANTITIES = COLUMNS


def node_dof_map(names: Sequence[str], n_nodes: int) -> np.ndarray | None:
    """The (n_nodes, 2) map of free DOF indices of (w, θ) at each node (−1: restrained) of
    DOFs named ``w[i]``/``theta[i]`` (i = node index), as a beam names them; None if the names
    are not all of that form."""
    out = np.full((n_nodes, 2), -1, dtype=np.int64)
    for dof, name in enumerate(names):
        match = _NODE_DOF.fullmatch(name)
        if match is None or int(match[2]) >= n_nodes:
            return None
        out[int(match[2]), 0 if match[1] == "w" else 1] = dof
    return out if len(names) else None
