"""Immutable, validated input data: the base model and the constrained number types.

Every input structure of vbi (bridge, vehicle, road, case, study) is a :class:`Spec`: a frozen
pydantic model that rejects unknown keys. Number fields use the annotated types below so that
an error names the bound *and the unit*: ``must be > 0 N/m, got -1``.

Example
-------
>>> class Tyre(Spec):
...     k: Positive("N/m")
...     c: NonNegative("N s/m") = 0.0
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError
from pydantic_core import InitErrorDetails, PydanticCustomError

__all__ = [
    "Between",
    "Finite",
    "Fraction",
    "NonNegative",
    "Positive",
    "PositiveInt",
    "Spec",
    "bad",
    "with_error",
]


class Spec(BaseModel):
    """Base of every input model: frozen, unknown keys are errors, aliases accepted."""

    model_config = ConfigDict(
        extra="forbid",
        frozen=True,
        populate_by_name=True,
        arbitrary_types_allowed=False,
        validate_default=False,
        defer_build=True,
    )


def bad(message: str, **context: Any) -> PydanticCustomError:
    """An error to ``raise`` from a validator; ``message`` may use ``{name}`` from context."""
    return PydanticCustomError("vbi", message, context)


def with_error(exc: ValidationError, error: PydanticCustomError, value: Any) -> ValidationError:
    """``exc`` (a field's own errors) with ``error`` added at the field itself.

    For a ``mode="wrap"`` field validator whose check does not depend on the items that
    failed (the axles' order beside a bad tyre): raise the result, and both are reported in
    one pass instead of the second only once the first is fixed.
    """
    details = [
        InitErrorDetails(
            type=PydanticCustomError(
                e["type"], e["msg"].replace("{", "{{").replace("}", "}}"), e.get("ctx")
            ),
            loc=tuple(e["loc"]),
            input=e.get("input"),
        )
        for e in exc.errors(include_url=False)
    ]
    details.append(InitErrorDetails(type=error, loc=(), input=value))
    return ValidationError.from_exception_data(exc.title, details)


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


def _number(unit: str, check, text: str, bounds: dict[str, float] | None = None):
    def validate(value: float) -> float:
        if not math.isfinite(value) or not check(value):
            raise bad("must be " + text + "{unit}, got {value}", unit=_unit(unit), value=value)
        return float(value)

    # the unit and bounds in the JSON Schema (vbi schema KIND, the reference pages); the
    # check itself stays in ``validate``, for its message with the unit
    extra: dict[str, Any] = {**(bounds or {})}
    if unit:
        extra["x-unit"] = unit
    return Annotated[float, Field(strict=True, json_schema_extra=extra), AfterValidator(validate)]


def Positive(unit: str = ""):
    """A finite float > 0 in ``unit``."""
    return _number(unit, lambda v: v > 0, "> 0", {"exclusiveMinimum": 0})


def NonNegative(unit: str = ""):
    """A finite float >= 0 in ``unit``."""
    return _number(unit, lambda v: v >= 0, ">= 0", {"minimum": 0})


def Finite(unit: str = ""):
    """Any finite float in ``unit``."""
    return _number(unit, lambda v: True, "finite")


def Between(low: float, high: float, unit: str = ""):
    """A finite float in (low, high] in ``unit``: a quantity with a physical range."""
    return _number(
        unit,
        lambda v: low < v <= high,
        f"in ({low:g}, {high:g}]",
        {"exclusiveMinimum": low, "maximum": high},
    )


def Fraction(low: float = 0.0, high: float = 1.0, *, open_high: bool = False):
    """A float in [low, high] (or [low, high) with ``open_high``), dimensionless."""
    if open_high:
        return _number(
            "",
            lambda v: low <= v < high,
            f"in [{low:g}, {high:g})",
            {"minimum": low, "exclusiveMaximum": high},
        )
    return _number(
        "", lambda v: low <= v <= high, f"in [{low:g}, {high:g}]", {"minimum": low, "maximum": high}
    )


def _positive_int(value: int) -> int:
    if value <= 0:
        raise bad("must be a positive integer, got {value}", value=value)
    return value


PositiveInt = Annotated[
    int, Field(strict=True, json_schema_extra={"minimum": 1}), AfterValidator(_positive_int)
]
