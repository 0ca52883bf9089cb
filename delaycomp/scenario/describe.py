"""Validation failures described in the user's terms: a found value in YAML spelling, and a
pydantic error turned into one :class:`~delaycomp.errors.ScenarioError` with its key path."""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, ValidationError

from ..errors import ScenarioError
from ..registry import suggest

__all__ = ["describe_value", "pydantic_error_to_scenario_error"]


def describe_value(value: Any, limit: int = 80) -> str:
    """A short YAML-flavoured rendering of a found value for error messages.

    Parameters
    ----------
    value : object
        What the scenario contained.
    limit : int
        Longer renderings are cut to this many characters.

    Returns
    -------
    str
        ``'fast'`` for a string, ``null``/``true`` for None/bools, ``[0, 0]`` for a list, ...
    """
    text = _flow(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _flow(v: Any) -> str:
    # YAML spelling rather than Python's (null, true), since the user wrote YAML
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return ".nan"
        if math.isinf(v):
            return ".inf" if v > 0 else "-.inf"
        return repr(v)
    if isinstance(v, int | str):
        return repr(v)
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_flow(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_flow(x) for x in v) + "]"
    return repr(v)


_KIND_WORDS = {
    "float_type": "a number", "float_parsing": "a number", "finite_number": "a finite number",
    "int_type": "an integer", "int_parsing": "an integer", "int_from_float": "an integer",
    "bool_type": "true or false", "bool_parsing": "true or false",
    "string_type": "a string", "list_type": "a list", "tuple_type": "a list",
    "set_type": "a list", "dict_type": "a mapping", "model_type": "a mapping",
    "model_attributes_type": "a mapping", "none_required": "null",
}


def _field(model: type[BaseModel] | None, loc: tuple) -> tuple[type[BaseModel] | None, Any]:
    """Walk ``loc`` through nested models: (the model owning the last key, its FieldInfo)."""
    owner, info = model, None
    for i, part in enumerate(loc):
        if owner is None or not isinstance(part, str) or part not in owner.model_fields:
            return (owner if i == len(loc) - 1 else None), None
        info = owner.model_fields[part]
        if i < len(loc) - 1:
            ann = info.annotation
            owner = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else None
    return owner, info


def _unit(info) -> str:
    extra = getattr(info, "json_schema_extra", None)
    return str(extra.get("unit", "")) if isinstance(extra, dict) else ""


def pydantic_error_to_scenario_error(err: ValidationError, *, key: str | None,
                                     model: type[BaseModel] | None = None) -> ScenarioError:
    """The first error of a pydantic ``ValidationError`` as one :class:`ScenarioError`.

    Parameters
    ----------
    err : pydantic.ValidationError
        From ``model.model_validate``.
    key : str or None
        Key path of the validated mapping inside the scenario (``"plant"``, ``"time"``); the
        error's ``loc`` is appended to it.
    model : type of pydantic.BaseModel, optional
        The validated model: gives the known field names ("did you mean") and units.

    Returns
    -------
    ScenarioError
        Message "expected …, found …"; ``key`` is the full key path; no file or line yet (the
        scenario loader adds them).
    """
    errors = err.errors(include_url=False)
    # an unknown key usually is a misspelt one that is then reported missing too: the
    # "did you mean" message is the useful one
    e = next((x for x in errors if x["type"] == "extra_forbidden"), errors[0])
    loc = tuple(e["loc"])
    loc_text = ".".join(str(p) for p in loc)
    path = f"{key}.{loc_text}" if key and loc_text else (key or loc_text or None)
    found = e.get("input")
    ctx = e.get("ctx") or {}
    kind = e["type"]
    owner, info = _field(model, loc)
    unit = _unit(info) if info is not None else ""
    unit_text = f" ({unit})" if unit else ""

    if kind == "extra_forbidden":
        fields = list(owner.model_fields) if owner is not None else []
        name = str(loc[-1]) if loc else ""
        expected = ", ".join(fields) if fields else "no other keys"
        # the key path names the offending key itself, so the message need not repeat its value
        msg = f"unknown key {name!r}{suggest(name, fields)} (expected one of: {expected})"
    elif kind == "missing":
        name = str(loc[-1]) if loc else ""
        parts = [info.description] if info is not None and info.description not in (None, name) \
            else []
        if unit:
            parts.append(f"in {unit}")
        msg = f"required key {name!r} is missing" + (f" ({', '.join(parts)})" if parts else "")
    elif kind in ("value_error", "assertion_error"):
        inner = ctx.get("error")
        if isinstance(inner, ScenarioError):
            # a nested block (e.g. a sum's terms) already names its own key path; it is relative
            # to the model, or to the field when it does not repeat the field's name
            sub = inner.key or ""
            if loc_text and not (sub == loc_text or sub.startswith(loc_text + ".")):
                sub = f"{loc_text}.{sub}" if sub else loc_text
            full = f"{key}.{sub}" if key and sub else (key or sub or None)
            return ScenarioError(inner.message, key=full, line=inner.line)
        msg = str(inner) if inner is not None else e["msg"].removeprefix("Value error, ")
        if "found" not in msg:
            msg += f"; found {describe_value(found)}"
    elif kind == "order":
        # a relation between two fields (dt < t_end): name the first; the scenario loader may
        # re-blame the one the user changed last
        fields = tuple(ctx.get("fields", ()))
        if fields:
            path = f"{path}.{fields[0]}" if path else str(fields[0])
        msg = e["msg"]
    elif kind in _KIND_WORDS:
        msg = f"expected {_KIND_WORDS[kind]}{unit_text}, found {describe_value(found)}"
    elif kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
              "less_than_equal": "<="}[kind]
        bound = next(iter(ctx.values())) if ctx else "?"
        msg = f"expected a value {op} {bound}{unit_text}, found {describe_value(found)}"
    elif kind == "too_short":
        n = ctx.get("min_length", "?")
        msg = f"expected at least {n} item{'s' if n != 1 else ''}, found {describe_value(found)}"
    elif kind == "too_long":
        n = ctx.get("max_length", "?")
        msg = f"expected at most {n} item{'s' if n != 1 else ''}, found {describe_value(found)}"
    elif kind in ("literal_error", "enum"):
        expected = str(ctx.get("expected", ""))
        choices = [c.strip().strip("'\"") for c in expected.replace(" or ", ",").split(",")]
        hint = suggest(found, [c for c in choices if c]) if isinstance(found, str) else ""
        msg = f"expected {expected}, found {describe_value(found)}{hint}"
    else:
        msg = f"{e['msg'].rstrip('.')}; found {describe_value(found)}"
    return ScenarioError(msg, key=path)
