"""Traffic files: lanes with their flows, a fleet of truck classes, the run settings.

A traffic file is YAML (see ``docs/traffic.md``)::

    name: two-lane-highway
    seed: 2026                       # the stream's seed (fresh and recorded if absent)
    lanes:
      - {name: north, direction: 1, flow: 41.7}       # trucks per hour (Poisson arrivals)
      - {name: south, direction: -1, headway: {distribution: lognormal, mean: 86, std: 80}}
      # - {name: west, flow: [24 trucks/h values, hour 0 first]}, or
      # - {name: west, flow: {profile: weekday-trucks, daily: 1000}}  (vbi.traffic.flows)
    min_gap: 5.0                     # m, least clearance between trucks of one lane
    fleet:
      - name: 2-axle
        model: 2-axle-rigid          # the class's parent vehicle (library name or path)
        share: 0.25                  # of the trucks (shares are normalised)
        gross_weight: {distribution: normal, mean: 1.5e5, std: 3.0e4, low: 6.0e4}  # N
        axle_shares: {mean: [0.36, 0.64], concentration: 300}
        spacings: [{distribution: uniform, low: 4.5, high: 6.0}]                  # m
        speed: {distribution: normal, mean: 22.0, std: 2.0, low: 16, high: 28}    # m/s
        correlation: [{between: [gross_weight, "spacings[0]"], r: 0.3}]
    road: {profile: iso8608, class: A}    # the events' road (a case's road)
    approach: 15.0                   # m of road before the bridge for the first truck
    solver: {dt: 2.0e-3}             # a case's solver block
    output: {sensors: [{name: midspan, x: 12.5}]}
    statistics: {distribution: gumbel, return_period_years: 1000, days_per_year: 250,
                 block_hours: 24}

These are the checks of the data only; the classes' vehicles are checked when the fleet is
built (:mod:`vbi.traffic.fleet`).
"""

from __future__ import annotations

import re
from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag, model_validator

from vbi.input.distributions import NumericDistribution
from vbi.spec import Finite, Fraction, NonNegative, Positive, PositiveInt, Spec, bad
from vbi.traffic.flows import FLOW_PROFILES, HOURS, hourly_flow

__all__ = ["ClassSpec", "LaneSpec", "StatisticsSpec", "TrafficSpec"]


Distribution = NumericDistribution


class SharesSpec(Spec):
    """Axle-load shares: Dirichlet of the given ``mean`` (one per axle, normalised) and
    ``concentration`` (larger: less scatter; absent: every truck at the mean)."""

    mean: Annotated[list[Positive()], Field(min_length=1)]
    concentration: Positive() | None = None


class CorrelationSpec(Spec):
    """Correlation ``r`` of the normal scores of two properties of a class."""

    between: Annotated[list[str], Field(min_length=2, max_length=2)]
    r: Fraction(-0.999, 0.999)


_PROPERTY = re.compile(r"^(gross_weight|speed|spacings\[(\d+)\])$")


class ClassSpec(Spec):
    """One vehicle class of the fleet."""

    name: Annotated[str, Field(min_length=1)]
    model: str | dict[str, Any]
    share: Positive()
    gross_weight: Distribution | None = None
    axle_shares: SharesSpec | None = None
    spacings: list[Distribution] | None = None
    speed: Distribution
    correlation: list[CorrelationSpec] = Field(default_factory=list)

    @model_validator(mode="after")
    def _properties(self):
        n_spacings = len(self.spacings) if self.spacings is not None else None
        for c in self.correlation:
            for prop in c.between:
                m = _PROPERTY.match(prop)
                if m is None:
                    raise bad(
                        "correlation of '{p}': expected gross_weight, speed or spacings[i]",
                        p=prop,
                    )
                if m.group(2) is not None and (n_spacings is None or int(m.group(2)) >= n_spacings):
                    raise bad("correlation of '{p}': no such spacing", p=prop)
                if prop == "gross_weight" and self.gross_weight is None:
                    raise bad("correlation of gross_weight, which is not sampled")
            if c.between[0] == c.between[1]:
                raise bad("a property correlated with itself")
        return self

    def properties(self) -> list[str]:
        """The sampled properties, in copula order."""
        out = ["speed"]
        if self.gross_weight is not None:
            out.append("gross_weight")
        out += [f"spacings[{i}]" for i in range(len(self.spacings or ()))]
        return out


#: 24 flows (trucks/h), hour 0 to hour 23 of every day.
HourlyFlows = Annotated[list[NonNegative("trucks/h")], Field(min_length=HOURS, max_length=HOURS)]


class FlowProfileSpec(Spec):
    """``daily`` trucks a day spread over the hours by ``profile``: a named shape
    (:data:`vbi.traffic.flows.FLOW_PROFILES`) or 24 relative weights, hour 0 first."""

    profile: Literal[tuple(FLOW_PROFILES)] | HourlyFlows
    daily: Positive("trucks/day")

    @model_validator(mode="after")
    def _weights(self):
        if not isinstance(self.profile, str) and not sum(self.profile) > 0:
            raise bad("the profile's 24 weights are all 0")
        return self


def _flow_form(value: Any) -> str:
    if isinstance(value, list | tuple):
        return "hourly-flows"
    return "flow-profile" if isinstance(value, dict | FlowProfileSpec) else "one-flow"


#: A lane's flow: one number, 24 hourly numbers, or a named profile (picked by its form, so
#: that a mistake is reported against the form written).
LaneFlow = Annotated[
    Annotated[Positive("trucks/h"), Tag("one-flow")]
    | Annotated[HourlyFlows, Tag("hourly-flows")]
    | Annotated[FlowProfileSpec, Tag("flow-profile")],
    Discriminator(_flow_form),
]


class LaneSpec(Spec):
    """A lane: its direction, its centre line ``y`` across a deck (m, positive left;
    default 0) and its flow: ``flow`` in trucks per hour (Poisson arrivals), one number for
    the whole day, 24 numbers (hour 0 to 23) or ``{profile, daily}``; or a ``headway``
    distribution in s."""

    name: Annotated[str, Field(min_length=1)]
    direction: Literal[1, -1] = 1
    y: Finite("m") | None = None  # the lane's centre line across a deck (a beam ignores it)
    flow: LaneFlow | None = None
    headway: Distribution | None = None

    @model_validator(mode="after")
    def _one_of(self):
        if (self.flow is None) == (self.headway is None):
            raise bad("give exactly one of 'flow' (trucks/h) and 'headway' (s)")
        if isinstance(self.flow, list) and not sum(self.flow) > 0:
            raise bad("the 24 hourly flows are all 0 trucks/h")
        return self

    def hourly(self):
        """The 24 hourly flows (trucks/h) of a flow that varies over the day, else None."""
        if isinstance(self.flow, FlowProfileSpec):
            return hourly_flow(self.flow.profile, self.flow.daily)
        if isinstance(self.flow, list):
            return hourly_flow(self.flow, sum(self.flow))
        return None


class StatisticsSpec(Spec):
    """Lifetime statistics of the block maxima (blocks of ``block_hours`` of traffic, a day
    by default; ``days_per_year`` days of such traffic a year)."""

    distribution: Literal["gumbel", "gev"] = "gumbel"
    return_period_years: Positive("years") = 1000.0
    days_per_year: Positive("days") = 250.0
    block_hours: Positive("h") = 24.0
    bootstrap: PositiveInt = 500
    confidence: Fraction(0.5, 0.999) = 0.95


class TrafficSpec(Spec):
    """The top level of a traffic file."""

    name: Annotated[str, Field(min_length=1)]
    description: str = ""
    seed: Annotated[int, Field(strict=True, ge=0)] | None = None
    lanes: Annotated[list[LaneSpec], Field(min_length=1)]
    min_gap: NonNegative("m") = 5.0
    fleet: Annotated[list[ClassSpec], Field(min_length=1)]
    wim: str | None = None
    road: dict[str, Any] | None = None
    approach: NonNegative("m") = 15.0
    solver: dict[str, Any] = Field(default_factory=dict)
    output: dict[str, Any] = Field(default_factory=dict)
    statistics: StatisticsSpec = StatisticsSpec()

    @model_validator(mode="after")
    def _unique(self):
        for what, items in (("lane", self.lanes), ("class", self.fleet)):
            names = [i.name for i in items]
            dup = {n for n in names if names.count(n) > 1}
            if dup:
                raise bad("{what} names must be unique: {d}", what=what, d=", ".join(sorted(dup)))
        return self
