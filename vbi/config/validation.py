"""Validation: a :class:`Document` into a Spec model, pydantic's errors into problems.

Each error names the key path the user wrote (union members and validator labels that
pydantic puts into its ``loc`` drop out), what was expected with units, and the line.
"""

from __future__ import annotations

import difflib
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from vbi.config.documents import Document, KeyPath
from vbi.errors import InputError, Problem, excerpt

__all__ = ["problems_from", "validate"]

T = TypeVar("T", bound=BaseModel)


def _data_path(data: Any, loc: tuple, model: type[BaseModel]) -> KeyPath:
    """Keep the parts of a pydantic ``loc`` that index into ``data``.

    Union members and validator names that pydantic puts into ``loc`` are not keys of the
    data, so they drop out; what remains is the path the user wrote. A missing key is kept
    when it is a key of the model at that place.
    """
    path: list[str | int] = []
    node = data
    for part in loc:
        if isinstance(node, Mapping) and isinstance(part, str) and part in node:
            path.append(part)
            node = node[part]
        elif isinstance(node, list | tuple) and isinstance(part, int) and 0 <= part < len(node):
            path.append(part)
            node = node[part]
        elif (
            isinstance(node, Mapping)
            and isinstance(part, str)
            and part in _allowed_keys(model, tuple(path))
        ):
            path.append(part)  # a missing key: name it, and stop walking
            node = None
        # else: a union member or validator label; skip it
    return tuple(path)


def _unwrap(annotation: Any) -> list[Any]:
    """The concrete types an annotation may stand for (Annotated, Optional, unions)."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _unwrap(typing.get_args(annotation)[0])
    if origin is typing.Union or origin is types.UnionType:
        out: list[Any] = []
        for arg in typing.get_args(annotation):
            out.extend(_unwrap(arg))
        return out
    return [annotation]


def _models_at(model: type[BaseModel], path: KeyPath) -> list[type[BaseModel]]:
    """Best effort: the model classes that describe the mapping at ``path``."""
    current: list[Any] = [model]
    for part in path:
        nxt: list[Any] = []
        for ann in current:
            for t in _unwrap(ann):
                origin = typing.get_origin(t)
                if isinstance(part, int):
                    if origin in (list, tuple) or t in (list, tuple):
                        for arg in typing.get_args(t):
                            if arg is not Ellipsis:
                                nxt.append(arg)
                elif isinstance(t, type) and issubclass(t, BaseModel):
                    for name, info in t.model_fields.items():
                        if part in (name, info.alias):
                            nxt.append(info.annotation)
                elif origin in (dict, Mapping):
                    args = typing.get_args(t)
                    if len(args) == 2:
                        nxt.append(args[1])
        current = nxt
    return [
        t
        for ann in current
        for t in _unwrap(ann)
        if isinstance(t, type) and issubclass(t, BaseModel)
    ]


def _allowed_keys(model: type[BaseModel], path: KeyPath) -> list[str]:
    keys: list[str] = []
    for m in _models_at(model, path):
        for name, info in m.model_fields.items():
            key = info.alias or name
            if key not in keys:
                keys.append(key)
    return keys


def _describe(value: Any) -> str:
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return "a list"
    return excerpt(value)


def _message(err: Mapping[str, Any], model: type[BaseModel], path: KeyPath) -> str:
    kind = err["type"]
    value = err.get("input")
    ctx = err.get("ctx") or {}
    if kind == "vbi":
        return err["msg"]
    if kind == "missing":
        return "required key is missing"
    if kind == "extra_forbidden":
        allowed = _allowed_keys(model, path[:-1])
        key = path[-1] if path else "?"
        text = f"unknown key {excerpt(str(key))}"
        close = difflib.get_close_matches(str(key), allowed, n=1)
        if close:
            return text + f"; did you mean '{close[0]}'?"
        if allowed:
            return text + f"; expected one of: {', '.join(allowed)}"
        return text
    if kind in (
        "float_type",
        "float_parsing",
        "int_type",
        "int_parsing",
        "int_from_float",
        "finite_number",
    ):
        what = "an integer" if kind.startswith("int") else "a number"
        return f"expected {what}, got {_describe(value)}"
    if kind in ("string_type",):
        return f"expected a string, got {_describe(value)}"
    if kind in ("bool_type", "bool_parsing"):
        return f"expected true or false, got {_describe(value)}"
    if kind in ("list_type", "tuple_type"):
        return f"expected a list, got {_describe(value)}"
    if kind in ("model_type", "dict_type", "model_attributes_type"):
        return f"expected a mapping, got {_describe(value)}"
    if kind == "union_tag_invalid":  # the path already ends at the tag key (problems_from)
        tags = str(ctx.get("expected_tags", "?")).rsplit(", ", 1)
        return f"must be {' or '.join(tags)}, got {_describe(ctx.get('tag'))}"
    if kind == "union_tag_not_found":
        return f"required key {ctx.get('discriminator', '?')} is missing"
    if kind == "literal_error":
        return f"must be {ctx.get('expected', '?')}, got {_describe(value)}"
    noun = "character" if isinstance(value, str) else "item"
    if kind == "too_short" and "min_length" in ctx:
        n = ctx["min_length"]
        return f"expected at least {n} {noun}{'s' if n != 1 else ''}, got {len(value or ())}"
    if kind == "too_long" and "max_length" in ctx:
        n = ctx["max_length"]
        return f"expected at most {n} {noun}{'s' if n != 1 else ''}, got {len(value or ())}"
    if kind in ("too_short", "too_long"):
        return err["msg"][0].lower() + err["msg"][1:]
    if kind == "value_error":
        msg = str(err["msg"])
        return msg.removeprefix("Value error, ")
    if kind == "assertion_error":
        return str(err["msg"]).removeprefix("Assertion failed, ")
    msg = str(err["msg"])
    return msg[0].lower() + msg[1:] + (f", got {_describe(value)}" if value is not None else "")


def _tag_path(err: Mapping[str, Any], path: KeyPath) -> KeyPath:
    """An unknown tag of a tagged union is an error of the tag key, not of the mapping."""
    if err["type"] == "union_tag_invalid":
        key = str((err.get("ctx") or {}).get("discriminator", "")).strip("'")
        if isinstance(err.get("input"), Mapping) and key in err["input"]:
            return (*path, key)
    return path


def _typo_targets(errors: list[tuple[Any, KeyPath]], model: type[BaseModel]) -> set[KeyPath]:
    """Paths of missing keys that an unknown key beside them is a misspelling of."""
    targets = set()
    for err, path in errors:
        if err["type"] == "extra_forbidden" and path:
            allowed = _allowed_keys(model, path[:-1])
            close = difflib.get_close_matches(str(path[-1]), allowed, n=1)
            if close:
                targets.add((*path[:-1], close[0]))
    return targets


def problems_from(exc: ValidationError, model: type[BaseModel], doc: Document) -> list[Problem]:
    """Translate a pydantic :class:`ValidationError` into :class:`Problem` s.

    Several errors at the same path (one per member of a union) merge into one line whose
    alternatives are joined by ``or``. A list that is "too short" only because its items
    failed is not reported besides the items' own errors, nor a missing key whose
    misspelling is reported as an unknown key ("did you mean ...?").
    """
    grouped: dict[KeyPath, list[str]] = {}
    errors = [
        (err, _tag_path(err, _data_path(doc.data, tuple(err["loc"]), model)))
        for err in exc.errors(include_url=False)
    ]
    inner = {path[:i] for _, path in errors for i in range(len(path))}
    typos = _typo_targets(errors, model)
    for err, path in errors:
        if err["type"] == "too_short" and path in inner:
            continue
        msg = _message(err, model, path)
        if path in typos and msg.startswith("required key is missing"):
            continue
        bucket = grouped.setdefault(path, [])
        if msg not in bucket:
            bucket.append(msg)
    problems = []
    for path, messages in grouped.items():
        if len(messages) > 1:
            # a union: "got X" repeated in every alternative reads badly; keep it once
            text = " or ".join(messages)
        else:
            text = messages[0]
        problems.append(doc.problem(path, text))
    return problems


def validate(model: type[T], doc: Document, context: dict[str, Any] | None = None) -> T:
    """Validate ``doc`` into ``model``; every problem found becomes part of one InputError."""
    if not isinstance(doc.data, Mapping) and model.model_fields:
        raise doc.error((), f"expected a mapping of keys, got {_describe(doc.data)}")
    try:
        return model.model_validate(doc.data, context=context)
    except ValidationError as exc:
        raise InputError(problems_from(exc, model, doc)) from None
