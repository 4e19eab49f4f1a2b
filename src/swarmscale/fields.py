"""Config fields that declare their own bounds, checked and turned into JSON Schema.

A config dataclass declares each value once: its type (``int``, ``float``,
``bool``, ``str``, a ``Literal`` of choices, ``X | None``, a tuple, a dict),
its default, its bounds as field metadata and its documentation as the string
literal under the field::

    k: int = setting(5, ge=1)
    \"\"\"Neighbours per agent in the k-NN graph.\"\"\"

:func:`check_fields` validates an instance against those declarations (called
from each ``__post_init__``), and :func:`object_schema` writes the same
declarations as JSON Schema, so code-built configs and YAML configs get the
same checks.

Metadata keys:
    ge, gt, le, lt: bounds of a number (of each element of a tuple or dict).
    pattern: regular expression a string (each string element) must match.
    min_length: shortest string allowed.
    min_items: fewest elements of a variable-length tuple (default 1).
    optional: the YAML section may leave the key out (the default applies).
    env: the task key lives in the shared ``env:`` section (:class:`TaskConfig`).
    obstacle: the task key is required only for a task with an obstacle.

This module imports nothing of torch and nothing else of swarmscale.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import inspect
import numbers
import re
import textwrap
import types
import typing
from collections.abc import Mapping
from typing import Any, Literal, Union, get_args, get_origin

BOUNDS = {"ge": (">=", "minimum"), "gt": (">", "exclusiveMinimum"),
          "le": ("<=", "maximum"), "lt": ("<", "exclusiveMaximum")}
"""Bound metadata key -> (operator in error messages, JSON Schema keyword)."""
JSON_TYPES = {bool: "boolean", int: "integer", float: "number", str: "string"}
"""Python scalar type -> JSON Schema type."""


class ConfigError(ValueError):
    """A configuration value is invalid; the message names the offending key."""


def setting(default: Any = dataclasses.MISSING, **meta: Any) -> Any:
    """A dataclass field with ``default`` and the declarations ``meta`` (see module doc)."""
    unknown = set(meta) - {*BOUNDS, "pattern", "min_length", "min_items", "optional", "env",
                           "obstacle"}
    if unknown:
        raise TypeError(f"setting: unknown metadata {sorted(unknown)}")
    return dataclasses.field(default=default, metadata=meta)


@functools.cache
def type_hints(cls: type) -> dict[str, Any]:
    """The resolved type of every field of ``cls`` (annotations are strings here)."""
    return typing.get_type_hints(cls)


@functools.cache
def field_docs(cls: type) -> dict[str, str]:
    """Field name -> the string literal under it in the class body, on one line.

    Base classes are read too, so a subclass's fields and its parents' are found.
    """
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__[:-1]):
        try:
            source = textwrap.dedent(inspect.getsource(klass))
        except (OSError, TypeError):
            continue
        body = ast.parse(source).body[0].body  # type: ignore[attr-defined]
        for node, nxt in zip(body, body[1:], strict=False):
            if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                    and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                    and isinstance(nxt.value.value, str)):
                docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def _optional(tp: Any) -> tuple[Any, bool]:
    """``(X, True)`` for ``X | None``, else ``(tp, False)``."""
    if get_origin(tp) in (Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(get_args(tp)) == 2:
            return args[0], True
    return tp, False


def _is_variable_tuple(tp: Any) -> bool:
    args = get_args(tp)
    return get_origin(tp) is tuple and len(args) == 2 and args[1] is Ellipsis


# --- checking ---------------------------------------------------------------

def check_fields(obj: Any, prefix: str = "") -> None:
    """Coerce and check every field of the dataclass instance ``obj`` against its declaration.

    Tuples become tuples of their element type (a lone scalar becomes a 1-tuple),
    then bounds, choices, patterns, lengths and uniqueness are checked.

    Args:
        obj: A (frozen) dataclass instance; fields are set with ``object.__setattr__``.
        prefix: Prepended to the key in error messages (``"evaluate."``).

    Raises:
        ConfigError: Naming the first offending key.
    """
    hints = type_hints(type(obj))
    for f in dataclasses.fields(obj):
        key = f"{prefix}{f.name}"
        value = _coerce(getattr(obj, f.name), hints[f.name], key)
        object.__setattr__(obj, f.name, value)
        _check(value, hints[f.name], f.metadata, key)


def _coerce(value: Any, tp: Any, key: str, element: bool = False) -> Any:
    """``value`` as ``tp``: tuples as tuples, their numbers as the element type.

    A scalar field keeps what it was given, so config hashes do not change.
    """
    tp, nullable = _optional(tp)
    if value is None and nullable:
        return None
    if get_origin(tp) is tuple:
        if isinstance(value, (str, int, float)):
            value = (value,)
        value = tuple(value)
        if not _is_variable_tuple(tp) and len(value) != len(get_args(tp)):
            raise ConfigError(f"{key}: expected {len(get_args(tp))} values, got {list(value)!r}")
        subs = _element_types(tp, len(value))
        return tuple(_coerce(v, a, key, True) for v, a in zip(value, subs, strict=True))
    if get_origin(tp) is dict:
        sub = get_args(tp)[1]
        return {k: _coerce(v, sub, f"{key}.{k}", True) for k, v in dict(value).items()}
    if element and tp in (int, float) and isinstance(value, numbers.Real) \
            and not isinstance(value, bool):
        return tp(value)
    return value


def _check(value: Any, tp: Any, meta: Mapping[str, Any], key: str) -> None:
    tp, nullable = _optional(tp)
    if value is None:
        if not nullable:
            raise ConfigError(f"{key}: must not be null")
        return
    origin = get_origin(tp)
    if origin is Literal:
        if value not in get_args(tp):
            choices = " | ".join(str(c) for c in get_args(tp))
            raise ConfigError(f"{key}: unknown value {value!r}; expected {choices}")
    elif origin is tuple:
        if _is_variable_tuple(tp):
            if len(value) < meta.get("min_items", 1):
                raise ConfigError(f"{key}: the list is empty")
            if len(set(value)) != len(value):
                raise ConfigError(f"{key}: values must be unique, got {list(value)}")
        for v, sub in zip(value, _element_types(tp, len(value)), strict=True):
            _check(v, sub, meta, key)
    elif origin is dict:
        for k, v in value.items():
            _check(v, get_args(tp)[1], meta, f"{key}.{k}")
    else:
        _check_scalar(value, meta, key)


def _element_types(tp: Any, n: int) -> list[Any]:
    args = get_args(tp)
    return [args[0]] * n if _is_variable_tuple(tp) else list(args)


def _check_scalar(value: Any, meta: Mapping[str, Any], key: str) -> None:
    for name, (op, _) in BOUNDS.items():
        if name in meta and not _holds(value, op, meta[name]):
            raise ConfigError(f"{key}: must be {op} {meta[name]}, got {value}")
    if "pattern" in meta and not re.fullmatch(meta["pattern"], str(value)):
        raise ConfigError(f"{key}: {value!r} does not match {meta['pattern']}")
    if "min_length" in meta and len(value) < meta["min_length"]:
        raise ConfigError(f"{key}: must have at least {meta['min_length']} characters")


def _holds(value: Any, op: str, bound: float) -> bool:
    return {">=": value >= bound, ">": value > bound, "<=": value <= bound,
            "<": value < bound}[op]


# --- JSON Schema ------------------------------------------------------------

def field_schema(tp: Any, meta: Mapping[str, Any]) -> dict[str, Any]:
    """JSON Schema of one value of type ``tp`` with the declarations ``meta``."""
    tp, nullable = _optional(tp)
    if nullable:
        return {"anyOf": [field_schema(tp, meta), {"type": "null"}]}
    origin = get_origin(tp)
    if origin is Literal:
        choices = list(get_args(tp))
        return {"const": choices[0]} if len(choices) == 1 else {"enum": choices}
    if origin is tuple:
        args = get_args(tp)
        if _is_variable_tuple(tp):
            out = {"type": "array", "items": field_schema(args[0], meta), "uniqueItems": True}
            if meta.get("min_items", 1):
                out["minItems"] = meta.get("min_items", 1)
            return out
        return {"type": "array", "items": field_schema(args[0], meta),
                "minItems": len(args), "maxItems": len(args)}
    if origin is dict:
        return {"type": "object", "additionalProperties": field_schema(get_args(tp)[1], meta)}
    out = {"type": JSON_TYPES[tp]}
    out.update({BOUNDS[k][1]: v for k, v in meta.items() if k in BOUNDS})
    if "pattern" in meta:
        out["pattern"] = f"^{meta['pattern']}$"
    if "min_length" in meta:
        out["minLength"] = meta["min_length"]
    return out


def property_schemas(cls: type, keep: Any = None) -> dict[str, dict[str, Any]]:
    """Field name -> JSON Schema (with its description) of the fields of ``cls``.

    Args:
        cls: A config dataclass.
        keep: ``keep(field) -> bool`` selects fields; all when None.
    """
    hints, docs = type_hints(cls), field_docs(cls)
    out = {}
    for f in dataclasses.fields(cls):
        if keep is None or keep(f):
            schema = field_schema(hints[f.name], f.metadata)
            if f.name in docs:
                schema["description"] = docs[f.name]
            out[f.name] = schema
    return out


def object_schema(cls: type, keep: Any = None, required: Any = None,
                  description: str | None = None) -> dict[str, Any]:
    """JSON Schema of a YAML section holding the fields of ``cls`` (unknown keys rejected).

    Args:
        cls: A config dataclass.
        keep: ``keep(field) -> bool`` selects the section's fields; all when None.
        required: ``required(field) -> bool``; default: every field not marked optional.
        description: Of the section; default: the first line of ``cls``'s docstring.
    """
    props = property_schemas(cls, keep)
    required = required or (lambda f: not f.metadata.get("optional"))
    names = [f.name for f in dataclasses.fields(cls) if f.name in props and required(f)]
    doc = description or (inspect.getdoc(cls) or "").splitlines()[0]
    out: dict[str, Any] = {"type": "object", "additionalProperties": False}
    if doc:
        out["description"] = doc
    out["properties"] = props
    if names:
        out["required"] = names
    return out
