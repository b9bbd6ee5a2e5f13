"""Bridge supports as written in YAML: restraint names and elastic supports.

A support is ``pinned`` (w = 0), ``fixed`` (w = θ = 0), ``free``, or an
:class:`ElasticSupport` ``{vertical: N/m, rotational: N m/rad}`` in which an absent spring is 0
(free) and ``rigid`` is a constraint. Every support reduces to a pair of stiffnesses
(vertical, rotational) with ``inf`` for a constraint (:mod:`vbi.beam_rules`).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

from pydantic import (
    BeforeValidator,
    Discriminator,
    PlainSerializer,
    PlainValidator,
    Tag,
    model_validator,
)

from vbi.beam_rules import RESTRAINTS
from vbi.spec import Spec, bad

__all__ = ["ElasticSupport", "Support"]


def _show(value: Any) -> str:
    return repr(value) if isinstance(value, str) else str(value)


def _stiffness(unit: str):
    """A spring stiffness >= 0 in ``unit``, or ``rigid`` (stored as ``inf``: a constraint)."""

    def check(value: Any) -> float:
        if value == "rigid" or (isinstance(value, float) and value == math.inf):
            return math.inf
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if not ok or not math.isfinite(value) or value < 0:
            raise bad(
                "must be a stiffness >= 0 {unit} or 'rigid', got {value}",
                unit=unit,
                value=_show(value),
            )
        return float(value)

    def dump(value: float) -> float | str:
        return "rigid" if value == math.inf else value

    return Annotated[float, PlainValidator(check), PlainSerializer(dump, when_used="json")]


class ElasticSupport(Spec):
    """Springs at a support; an absent spring is 0 (free), ``rigid`` is a constraint.

    Attributes
    ----------
    vertical : float
        Vertical spring stiffness (N/m); ``inf`` for w = 0.
    rotational : float
        Rotational spring stiffness (N m/rad); ``inf`` for θ = 0.
    """

    vertical: _stiffness("N/m") = 0.0
    rotational: _stiffness("N m/rad") = 0.0

    @model_validator(mode="after")
    def _something_given(self) -> ElasticSupport:
        if not self.model_fields_set:
            raise bad("an elastic support needs 'vertical' (N/m) and/or 'rotational' (N m/rad)")
        return self


Restraint = Literal["pinned", "fixed", "free"]


def _restraint(value: Any) -> Any:
    if not isinstance(value, str) or value not in RESTRAINTS:
        raise bad(
            "must be pinned, fixed, free or a mapping {vertical: N/m, rotational: N m/rad}, "
            "got {value}",
            value=_show(value),
        )
    return value


# Union tags are never keys of the data, so that error paths skip them (see vbi.config).


def _support_kind(value: Any) -> str:
    return "elastic-support" if isinstance(value, dict | ElasticSupport) else "restraint-name"


Support = Annotated[
    Union[  # noqa: UP007 (a discriminated union needs the explicit form)
        Annotated[Annotated[Restraint, BeforeValidator(_restraint)], Tag("restraint-name")],
        Annotated[ElasticSupport, Tag("elastic-support")],
    ],
    Discriminator(_support_kind),
]
