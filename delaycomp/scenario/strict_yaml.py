"""The strict, line-aware YAML reader of scenario files.

Plain data only: strings, numbers, booleans, null, lists and mappings, with YAML 1.2 core scalars
(``true``/``false`` only — ``yes``/``no``/``on`` are strings; ``1e6`` is a number; dates are
strings). Tags, aliases, merge keys (``<<``) and duplicate keys are refused. The file is composed
into nodes and never passed to a YAML constructor, so no tag can ever construct an object.
"""

from __future__ import annotations

import math
import re
from typing import Any, ClassVar

import yaml

from ..errors import ScenarioError
from .describe import describe_value

__all__ = ["Dumper", "Loader", "compose", "dotted", "to_data"]


class _Core(yaml.resolver.BaseResolver):
    """YAML 1.2 core-schema resolution of plain scalars (shared by the loader and the dumper)."""


_Core.add_implicit_resolver("tag:yaml.org,2002:bool",
                            re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))
_Core.add_implicit_resolver("tag:yaml.org,2002:int",
                            re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"),
                            list("-+0123456789"))
_Core.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
               r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"),
    list("-+0123456789."))
_Core.add_implicit_resolver("tag:yaml.org,2002:null", re.compile(r"^(?:~|null|Null|NULL|)$"),
                            ["~", "n", "N", ""])

_TAG = "tag:yaml.org,2002:"
_PLAIN_TAGS = {_TAG + t for t in ("str", "int", "float", "bool", "null", "seq", "map")}


class _Refused(yaml.MarkedYAMLError):
    """Valid YAML that a scenario may not use (an alias): reported as such, not as syntax."""


def _refuse_construction(loader, node):
    raise yaml.constructor.ConstructorError(None, None, "scenario YAML is never constructed",
                                            node.start_mark)


class Loader(yaml.SafeLoader):
    """Composes nodes only. Even if someone passes it to ``yaml.load``, nothing is constructed."""

    yaml_implicit_resolvers = _Core.yaml_implicit_resolvers
    yaml_constructors: ClassVar[dict] = {None: _refuse_construction}
    yaml_multi_constructors: ClassVar[dict] = {}

    def compose_node(self, parent, index):
        # an alias would share one node between several paths (and allows "billion laughs")
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _Refused(
                None, None, f"YAML aliases (*{event.anchor}) are not supported; "
                "write the value out, or use cases: for variants", event.start_mark)
        return super().compose_node(parent, index)


class Dumper(yaml.SafeDumper):
    """Dumps with the loader's scalar rules, so strings like ``1e6`` get quoted; no aliases."""

    yaml_implicit_resolvers = _Core.yaml_implicit_resolvers

    def ignore_aliases(self, data):
        return True


def _show_tag(tag: str) -> str:
    return "!!" + tag[len(_TAG):] if tag.startswith(_TAG) else tag


def _line(node) -> int:
    return node.start_mark.line + 1


def dotted(path: tuple[str, ...]) -> str:
    return ".".join(path)


def compose(text: str, file: str, *, what: str = "") -> yaml.Node | None:
    """Compose ``text`` into a node tree; YAML errors become one ScenarioError with the line."""
    loader = None
    try:
        loader = Loader(text)  # the reader already refuses control characters here
        return loader.get_single_node()
    except _Refused as err:
        raise ScenarioError(f"{what}{err.problem}", file=file,
                            line=err.problem_mark.line + 1) from None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        problem = err.problem or err.context or "invalid YAML"
        context = f" ({err.context})" if err.context and err.problem else ""
        where = f", column {mark.column + 1}" if mark is not None else ""
        raise ScenarioError(f"{what}YAML syntax error: {problem}{context}{where}", file=file,
                            line=mark.line + 1 if mark is not None else None) from None
    except yaml.reader.ReaderError as err:
        line = text.count("\n", 0, err.position) + 1 if isinstance(text, str) else None
        raise ScenarioError(f"{what}unacceptable character #x{err.character:04x} in the file "
                            f"({err.reason}); expected printable text", file=file,
                            line=line) from None
    except yaml.YAMLError as err:
        raise ScenarioError(f"{what}unreadable YAML: {err}", file=file) from None
    except RecursionError:
        raise ScenarioError(f"{what}the YAML is nested too deeply", file=file) from None
    finally:
        if loader is not None:
            loader.dispose()


def _scalar(node: yaml.ScalarNode, file: str, path: tuple[str, ...]) -> Any:
    tag, v = node.tag, node.value
    try:
        if tag == _TAG + "null":
            return None
        if tag == _TAG + "bool":
            low = v.lower()
            if low not in ("true", "false"):
                raise ValueError
            return low == "true"
        if tag == _TAG + "int":
            s = v.replace("_", "")
            sign = -1 if s.startswith("-") else 1
            body = s.lstrip("+-")
            if body.startswith(("0o", "0O")):
                return sign * int(body[2:], 8)
            if body.startswith(("0x", "0X")):
                return sign * int(body[2:], 16)
            return sign * int(body, 10)
        if tag == _TAG + "float":
            low = v.lower()
            if low in (".inf", "+.inf"):
                return math.inf
            if low == "-.inf":
                return -math.inf
            if low == ".nan":
                return math.nan
            return float(v.replace("_", ""))
    except ValueError:
        raise ScenarioError(f"cannot read {v!r} as {_show_tag(tag)}", file=file,
                            key=dotted(path) or None, line=_line(node)) from None
    return v


def to_data(node: yaml.Node, path: tuple[str, ...], lines: dict, file: str) -> Any:
    """Plain Python data from a node tree, refusing tags and duplicate keys, recording lines."""
    key = dotted(path) or None
    if node.tag not in _PLAIN_TAGS:
        raise ScenarioError(
            f"YAML tag {_show_tag(node.tag)} is not allowed: scenario files are plain data "
            "(strings, numbers, booleans, null, lists, mappings) and tags are never constructed",
            file=file, key=key, line=_line(node))
    if isinstance(node, yaml.ScalarNode):
        return _scalar(node, file, path)
    if isinstance(node, yaml.SequenceNode):
        out_list = []
        for i, item in enumerate(node.value):
            p = (*path, str(i))
            lines[p] = _line(item)
            out_list.append(to_data(item, p, lines, file))
        return out_list
    out: dict[str, Any] = {}
    first_line: dict[str, int] = {}
    for knode, vnode in node.value:
        if knode.tag not in _PLAIN_TAGS:
            raise ScenarioError(f"YAML tag {_show_tag(knode.tag)} is not allowed (on a key)",
                                file=file, key=key, line=_line(knode))
        if not isinstance(knode, yaml.ScalarNode) or knode.tag != _TAG + "str":
            found = (describe_value(_scalar(knode, file, path))
                     if isinstance(knode, yaml.ScalarNode) else "a " + knode.id)
            raise ScenarioError(f"a mapping key must be a string, found {found}; quote it",
                                file=file, key=key, line=_line(knode))
        k = knode.value
        if k == "<<" and knode.style is None:
            raise ScenarioError("YAML merge keys (<<) are not supported; use cases: for "
                                "variants", file=file, key=key, line=_line(knode))
        p = (*path, k)
        if k in out:
            raise ScenarioError(f"duplicate key {k!r} (first at line {first_line[k]}); YAML "
                                "would silently keep the last one", file=file, key=dotted(p),
                                line=_line(knode))
        first_line[k] = _line(knode)
        lines[p] = _line(knode)
        out[k] = to_data(vnode, p, lines, file)
    return out

