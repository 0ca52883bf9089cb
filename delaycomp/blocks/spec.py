"""Turning a scenario mapping ``{type: name, **params}`` into a block, with key-path errors."""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from ..errors import RegistryError, ScenarioError
from ..registry import lookup, suggest
from .base import Block

__all__ = ["build_block", "pydantic_error_to_scenario_error"]


def pydantic_error_to_scenario_error(err: ValidationError, *, key: str | None,
                                     model=None) -> ScenarioError:
    """The first error of a pydantic ``ValidationError`` as one :class:`ScenarioError`.

    The key path is ``key`` + the error's location; an unknown key gets "did you mean …" from the
    model's field names.
    """
    e = err.errors(include_url=False)[0]
    loc = ".".join(str(p) for p in e["loc"])
    path = f"{key}.{loc}" if key and loc else (key or loc or None)
    found = e.get("input")
    if e["type"] == "extra_forbidden":
        fields = list(model.model_fields) if model is not None else []
        name = str(e["loc"][-1]) if e["loc"] else ""
        expected = ", ".join(fields) if fields else "no other keys"
        msg = f"unknown key {name!r}{suggest(name, fields)} (expected one of: {expected})"
    elif e["type"] == "missing":
        msg = "required key is missing"
    else:
        msg = f"{e['msg'].rstrip('.')}; found {found!r}"
    return ScenarioError(msg, key=path)


def build_block(kind: str, mapping: Any, *, key: str | None = None) -> Block:
    """Build the block that ``mapping`` describes, from family ``kind`` of the registry.

    Raises
    ------
    ScenarioError
        Not a mapping, no ``type``, unknown type (with "did you mean"), or invalid parameters.
    """
    if isinstance(mapping, str):
        mapping = {"type": mapping}
    if not isinstance(mapping, dict):
        raise ScenarioError(f"expected a mapping with a 'type' key (a {kind} block), "
                            f"found {type(mapping).__name__} {mapping!r}", key=key)
    if "type" not in mapping:
        raise ScenarioError(f"a {kind} block needs a 'type' key", key=key)
    name = mapping["type"]
    try:
        cls = lookup(kind, name)
    except RegistryError as err:
        raise ScenarioError(str(err), key=f"{key}.type" if key else "type") from None
    values = {k: v for k, v in mapping.items() if k != "type"}
    try:
        return cls.from_dict(values)
    except ValidationError as err:
        raise pydantic_error_to_scenario_error(err, key=key, model=cls.Params) from None
    except ScenarioError as err:
        raise err.located(key_prefix=key) from None
