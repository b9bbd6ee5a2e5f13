"""The input layer: bridge specs tagged by ``kind``, checks that need the models made above
them with today's messages, and ``vbi validate`` checking a case without marching."""

from __future__ import annotations

from typing import Literal

import pytest

import vbi.prepare
from vbi.cli import main
from vbi.config import parse_yaml
from vbi.errors import InputError
from vbi.input import BRIDGE_KINDS, BeamSpec, bridge_spec_from, register_bridge_kind
from vbi.spec import Positive, Spec

BEAM = """\
spans: [25.0]
supports: [pinned, pinned]
section: {E: 3.5e10, I: 1.39, mass_per_length: 18358}
"""

CASE = """\
name: t
bridge: ss-25m
vehicles:
  - model: 2-axle-rigid
    speed: 20
    start: -6
road: {profile: smooth}
solver: {dt: 0.004}
"""


def problems(text: str, path: str = "bridges/x.yaml") -> list[str]:
    with pytest.raises(InputError) as info:
        bridge_spec_from(parse_yaml(text, path))
    return [str(p) for p in info.value.problems]


def test_a_bridge_without_kind_is_a_beam():
    plain = bridge_spec_from(parse_yaml(BEAM, "bridges/x.yaml"))
    tagged = bridge_spec_from(parse_yaml("kind: beam\n" + BEAM, "bridges/x.yaml"))
    assert isinstance(plain, BeamSpec) and plain.kind == "beam"
    assert plain == tagged


def test_an_unknown_bridge_kind_names_the_key_and_the_known_kinds():
    (message,) = problems("kind: truss\n" + BEAM)
    assert message == (
        "bridges/x.yaml: kind: unknown bridge kind 'truss'; "
        "expected one of: beam, modal, plate, grillage (line 1)"
    )
    (message,) = problems("kind: bem\n" + BEAM)
    expected = (
        "unknown bridge kind 'bem' (did you mean 'beam'?); expected one of: beam, modal, "
        "plate, grillage"
    )
    assert expected in message


def test_an_unknown_bridge_kind_in_a_case_is_at_bridge_kind(tmp_path, capsys):
    path = tmp_path / "case.yaml"
    path.write_text(CASE.replace("bridge: ss-25m", "bridge: {kind: truss, spans: [10]}"))
    assert main(["validate", str(path)]) == 1
    err = capsys.readouterr().err
    assert f"{path}: bridge.kind: unknown bridge kind 'truss'; expected one of: beam, modal" in err


class ToySpec(Spec):
    """A toy bridge kind: only a length."""

    kind: Literal["toy"]
    name: str | None = None
    length: Positive("m")


def test_a_new_bridge_kind_registers_in_one_place(monkeypatch):
    monkeypatch.setitem(BRIDGE_KINDS, "toy", ToySpec)
    spec = bridge_spec_from(parse_yaml("kind: toy\nlength: 12.0\n", "bridges/toy.yaml"))
    assert isinstance(spec, ToySpec) and spec.length == 12.0
    (message,) = problems("kind: toy\nlength: -1\n")
    assert message == "bridges/x.yaml: length: must be > 0 m, got -1.0 (line 2)"
    (message,) = problems("kind: truss\n" + BEAM)
    assert message.endswith("expected one of: beam, modal, plate, grillage, toy (line 1)")


def test_register_bridge_kind_adds_to_the_registry(monkeypatch):
    monkeypatch.setattr("vbi.input.bridge_kinds.BRIDGE_KINDS", dict(BRIDGE_KINDS))
    import vbi.input.bridge_kinds as kinds

    register_bridge_kind("toy", ToySpec)
    assert kinds.BRIDGE_KINDS["toy"] is ToySpec
    assert "toy" not in BRIDGE_KINDS


@pytest.mark.parametrize(
    ("solver", "expected"),
    [
        (
            "solver: {dt: 0.004, coupling: magic}",
            "solver.coupling: unknown coupling 'magic'; expected one of: lagrange, ",
        ),
        (
            "solver: {dt: 0.004, newmark: wilson}",
            "solver.newmark: unknown Newmark family 'wilson'; expected one of: "
            "average-acceleration, ",
        ),
    ],
)
def test_solver_names_are_checked_above_the_models_with_file_key_and_line(
    tmp_path, capsys, solver, expected
):
    path = tmp_path / "case.yaml"
    path.write_text(CASE.replace("solver: {dt: 0.004}", solver))
    assert main(["validate", str(path)]) == 1
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"error: {path}: {expected}"), line
    assert line.endswith("(line 8)"), line


def test_validate_checks_a_case_without_computing_its_histories(tmp_path, capsys, monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("vbi validate computed a contact history or coupled system")

    monkeypatch.setattr(vbi.prepare, "contact_history", forbidden)
    monkeypatch.setattr(vbi.prepare, "assemble_system", forbidden)
    path = tmp_path / "case.yaml"
    path.write_text(CASE)
    assert main(["validate", str(path)]) == 0
    assert "ok (case)" in capsys.readouterr().out
    path.write_text(CASE.replace("start: -6", "start: 3"))
    assert main(["validate", str(path)]) == 1
    assert "vehicles[0].start: a wheel is on the bridge at t = 0" in capsys.readouterr().err


def test_plan_and_build_give_what_prepare_gives():
    from vbi.case import case_from_document

    case = case_from_document(parse_yaml(CASE, "c.yaml"))
    plan = vbi.prepare.plan(case)
    prepared = vbi.prepare.build(plan)
    again = vbi.prepare.prepare(case)
    assert prepared.dt == again.dt == plan.dt and prepared.sensors == again.sensors
    assert (prepared.contact.x == again.contact.x).all()
    assert (prepared.contact.t == plan.t).all()
