"""Settings files: one way to read YAML into frozen dataclasses, every problem named by its key.

``read_yaml`` reads a file with pyyaml's safe loader and also rejects a key given twice
in one mapping (``safe_load`` keeps the last one silently), a file over ``MAX_BYTES`` and
aliases that expand to more than ``MAX_VALUES`` values (a few hundred bytes of anchors can
stand for billions), before building anything. ``parse`` validates the data
into a standard-library frozen dataclass whose field types may carry ``annotated_types``
constraints (``Annotated[float, Gt(0)]``), with pydantic::

    @dataclass(frozen=True)
    class Simulation:
        time_step: Annotated[float, Gt(0)] = 1 / 240
        gui: bool = False

    parse(Simulation, read_yaml(path)["simulation"], str(path), "simulation")

The rules are those of a hand-written settings file: a boolean is not a number and a
string is not a number (an integer is fine where a number belongs), a list is fine
where a tuple belongs, NaN and infinities are no numbers unless the field allows them
(``Annotated[float, pydantic.AllowInfNan()]``), and a key the dataclass does not have
is an error. A ``ValueError`` raised by ``__post_init__`` is a problem of the section
it checks. Either way one ``ConfigError`` lists every problem, e.g.::

    key simulation.time_step: expected a number greater than 0, found -1
    unknown key simulation.tme_step (did you mean simulation.time_step?)
    key planner.layers: expected an integer, found a string ('3')

How: pydantic validates the data as JSON in strict mode, which is exactly these rules
(in strict Python mode a mapping is no dataclass and a list no tuple; in lax mode
``"3"`` and ``True`` are integers). The data is checked for what JSON cannot hold
first: mapping keys that are not strings; dates become their ISO text.
"""

from __future__ import annotations

import datetime
import difflib
import json
import reprlib
import types
from collections.abc import Hashable
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Annotated, Any, TypeVar, Union, get_args, get_origin, get_type_hints

import pydantic
import yaml

from joinery.errors import ConfigError

T = TypeVar("T")

__all__ = ["MAX_BYTES", "MAX_VALUES", "kind", "parse", "read_yaml", "shown"]

MAX_BYTES = 1 << 20
"""Largest settings file read (bytes): a task file is a few hundred."""
MAX_VALUES = 100_000
"""Most values (mappings, lists, scalars) a file may hold once its aliases are expanded."""


# -- reading ------------------------------------------------------------------------------


def read_yaml(path: Path) -> Any:
    """The data of a YAML file (None for an empty one); raise ``ConfigError`` naming the file.

    Problems: the file cannot be read, is not UTF-8 text, has a YAML syntax error (with
    its line and column) or gives a key twice in one mapping (with both lines).
    """
    path = Path(path)
    try:
        with open(path, "rb") as file:
            raw = file.read(MAX_BYTES + 1)
        text = raw.decode("utf-8")
    except OSError as exc:
        raise ConfigError(str(path), [f"cannot read file: {exc.strerror or exc}"]) from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(str(path), [f"not UTF-8 text: {exc.reason} at byte {exc.start}"]) from exc
    if len(raw) > MAX_BYTES:
        raise ConfigError(str(path), [f"the file is larger than {MAX_BYTES // 1024} KiB: not a settings file"])
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        problem = _expansion_problem(node)
        if problem:
            raise ConfigError(str(path), [problem])
        data = None if node is None else loader.construct_document(node)
    except yaml.YAMLError as exc:
        raise ConfigError(str(path), [_yaml_problem(exc)]) from exc
    finally:
        loader.dispose()
    if loader.duplicates:
        raise ConfigError(str(path), [problem for _, problem in sorted(loader.duplicates)])
    return data


def _expansion_problem(root: yaml.Node | None) -> str | None:
    """Why the document is too big once its aliases are expanded, or holds itself (None: neither).

    The composed graph shares an anchored node among its aliases; each node's expanded size
    is counted once (memoised), so this costs the graph's size, not the expansion's."""
    sizes: dict[int, int] = {}
    open_nodes: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)] if root is not None else []
    while stack:
        node, children_done = stack.pop()
        if id(node) in sizes:
            continue
        children = _children(node)
        if children_done:
            open_nodes.discard(id(node))
            sizes[id(node)] = 1 + sum(sizes[id(child)] for child in children)
            if sizes[id(node)] > MAX_VALUES:
                line = node.start_mark.line + 1
                return (f"line {line}: its aliases expand to more than {MAX_VALUES} values: "
                        f"not a settings file")
            continue
        if id(node) in open_nodes:
            return f"line {node.start_mark.line + 1}: a value that contains itself (an alias of its own anchor)"
        open_nodes.add(id(node))
        stack.append((node, True))
        for child in children:
            if id(child) in open_nodes:
                return (f"line {child.start_mark.line + 1}: a value that contains itself "
                        f"(an alias of its own anchor)")
            if id(child) not in sizes:
                stack.append((child, False))
    return None


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [part for pair in node.value for part in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


class _Loader(yaml.SafeLoader):
    """pyyaml's safe loader that also reports a key given twice."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.duplicates: list[tuple[int, str]] = []  # (line, problem)

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        self.flatten_mapping(node)
        first: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            if not isinstance(key, Hashable):
                continue  # the base class reports it with its line
            if key in first:
                self.duplicates.append((line, f"line {line}: key {key} given twice (first on line {first[key]})"))
            else:
                first[key] = line
        return super().construct_mapping(node, deep=deep)


def _yaml_problem(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    if mark is None:
        return f"YAML syntax error: {problem}"
    return f"line {mark.line + 1}, column {mark.column + 1}: YAML syntax error: {problem}"


def kind(value: object) -> str:
    """What ``value`` is, in words for a message: ``"a string"``, ``"a list"``, ``"null"``, ..."""
    if value is None:
        return "null"
    for cls, name in ((bool, "a boolean"), (int, "an integer"), (float, "a number"), (str, "a string"),
                      ((list, tuple), "a list"), (dict, "a mapping"), (datetime.date, "a date")):
        if isinstance(value, cls):
            return name
    return type(value).__name__


# -- validating ---------------------------------------------------------------------------


def parse(cls: type[T], data: Any, source: str, prefix: str = "") -> T:
    """``data`` (a mapping; None counts as an empty one) validated into the dataclass ``cls``.

    ``source`` names the file for the error; ``prefix`` is the dotted key of ``data`` in
    it (``"simulation"``, ``"root.retry"``; empty for the whole file), put before every key
    in the problems. Raise one ``ConfigError(source, problems)`` listing every problem.
    """
    prefix = prefix.rstrip(".")
    problems: list[str] = []
    bad: set[str] = set()
    plain = _jsonable({} if data is None else data, (), prefix, problems, bad)
    value: _Value | None = None
    try:
        value = _adapter(cls).model_validate_json(json.dumps({"value": plain}), strict=True)
    except pydantic.ValidationError as exc:
        problems += _problems(cls, exc, prefix, bad)
    if problems or value is None:
        raise ConfigError(source, list(dict.fromkeys(problems)))
    return value.value


class _Value(pydantic.BaseModel):
    """What every model of ``_adapter`` is: one field ``value`` (typed there), strict, no extra keys."""

    model_config = pydantic.ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)
    value: Any


_MODELS: dict[type, type[_Value]] = {}


def _adapter(cls: type) -> type[_Value]:
    """A model with one field, ``value: cls``, built once per class.

    TypeAdapter refuses a config for a dataclass; a nested standard-library dataclass
    (one without ``__pydantic_config__``) takes the config of the model around it.
    """
    if cls not in _MODELS:
        _MODELS[cls] = pydantic.create_model(f"{cls.__name__}Settings", __base__=_Value, value=(cls, ...))
    return _MODELS[cls]


def _jsonable(value: Any, loc: tuple[Any, ...], prefix: str, problems: list[str], bad: set[str]) -> Any:
    """``value`` with what JSON cannot hold reported (keys that are not strings) or turned to text (dates)."""
    if isinstance(value, dict):
        plain = {}
        for key, item in value.items():
            if isinstance(key, str):
                plain[key] = _jsonable(item, (*loc, key), prefix, problems, bad)
            else:
                problems.append(f"{_where(prefix, loc)}: keys must be strings, found {kind(key)} ({key!r})")
        return plain
    if isinstance(value, (list, tuple)):
        return [_jsonable(item, (*loc, i), prefix, problems, bad) for i, item in enumerate(value)]
    if isinstance(value, (datetime.date, datetime.datetime)):
        return value.isoformat()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    key = _key(prefix, loc)
    bad.add(key)
    problems.append(f"key {key}: unsupported value, found {kind(value)} ({shown(value)})")
    return None


def _problems(cls: type, exc: pydantic.ValidationError, prefix: str, bad: set[str]) -> list[str]:
    """One problem per key of ``exc``, in its order (the failed members of a union joined with "or")."""
    found_at: dict[tuple[str, str], list[str]] = {}  # (key, what was found) -> what was expected
    problems: list[str | tuple[str, str]] = []  # a finished problem, or the key of an entry of found_at
    for error in exc.errors(include_url=False):
        loc, known, parent, at = _resolve(cls, error["loc"][1:])
        key = _key(prefix, loc)
        if key in bad:
            continue
        found = error.get("input")
        error_type = error["type"]
        ctx = error.get("ctx") or {}
        if error_type in ("unexpected_keyword_argument", "extra_forbidden"):
            close = difflib.get_close_matches(str(loc[-1]), known, n=1, cutoff=0.6)
            section = _key(prefix, loc[:-1])
            join = f"{section}." if section else ""
            hint = f"did you mean {join}{close[0]}?" if close else f"known keys: {', '.join(known) or 'none'}"
            problems.append(f"unknown key {key} ({hint})")
        elif error_type == "missing" and loc and isinstance(loc[-1], int):  # a short fixed-length tuple
            count = len(get_args(parent))
            problems.append(f"{_where(prefix, loc[:-1])}: expected a list of {_count(count)}, found {_items(found)}")
        elif error_type == "missing":
            problems.append(f"key {key} is missing")
        elif error_type in ("too_short", "too_long") and not _wrong_length(error_type, ctx, found):
            continue  # pydantic counts only the valid items; the others' problems are reported
        elif error_type in ("value_error", "assertion_error"):
            problems.append(f"{_where(prefix, loc)}: {ctx.get('error', error['msg'])}")
        else:
            if error_type in _CONSTRAINTS:
                text = shown(found)
            elif error_type in ("too_short", "too_long"):
                text = _items(found)
            else:
                text = "null" if found is None else f"{kind(found)} ({shown(found)})"
            if (key, text) not in found_at:
                found_at[(key, text)] = []
                problems.append((key, text))
            found_at[(key, text)].append(_expected(error_type, ctx, error["msg"], at))
    return [p if isinstance(p, str) else
            f"{_where(p[0], ())}: expected {' or '.join(dict.fromkeys(found_at[p]))}, found {p[1]}"
            for p in problems]


_CONSTRAINTS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal", "multiple_of",
                "finite_number", "literal_error", "enum", "string_too_short", "string_too_long"}
_TYPES = {"int_type": "an integer", "int_parsing": "an integer", "int_from_float": "an integer",
          "float_type": "a number", "float_parsing": "a number", "bool_type": "a boolean",
          "bool_parsing": "a boolean", "string_type": "a string", "none_required": "null",
          "list_type": "a list", "tuple_type": "a list", "set_type": "a list", "frozen_set_type": "a list",
          "dict_type": "a mapping", "dataclass_type": "a mapping", "model_type": "a mapping",
          "path_type": "a path"}


def _expected(error_type: str, ctx: dict[str, Any], message: str, at: Any) -> str:
    """What the value should have been, in words (``"a number greater than 0"``)."""
    if error_type in _TYPES:
        return _TYPES[error_type]
    bounds = {"greater_than": ("greater than", "gt"), "greater_than_equal": ("at least", "ge"),
              "less_than": ("less than", "lt"), "less_than_equal": ("at most", "le"),
              "multiple_of": ("a multiple of", "multiple_of")}
    if error_type in bounds:
        words, name = bounds[error_type]
        return f"{'an integer' if at is int else 'a number'} {words} {ctx[name]:g}"
    if error_type == "finite_number":
        return "a finite number"
    if error_type in ("literal_error", "enum"):
        return str(ctx["expected"])
    if error_type in ("too_short", "too_long"):
        args = get_args(at) if get_origin(at) is tuple else ()
        if args and args[-1] is not Ellipsis:
            return f"a list of {_count(len(args))}"
        if error_type == "too_short" and ctx.get("min_length") == 1:
            return "a non-empty list"
        if error_type == "too_short":
            return f"a list of at least {_count(ctx['min_length'])}"
        return f"a list of at most {_count(ctx['max_length'])}"
    if error_type == "string_too_short":
        count = ctx["min_length"]
        return "a non-empty string" if count == 1 else f"a string of at least {count} characters"
    if error_type == "string_too_long":
        return f"a string of at most {ctx['max_length']} characters"
    return message.removeprefix("Input should be ")


def _wrong_length(error_type: str, ctx: dict[str, Any], found: object) -> bool:
    if not isinstance(found, list):
        return True
    if error_type == "too_short":
        return len(found) < ctx.get("min_length", 0)
    return len(found) > ctx.get("max_length", len(found))


def _count(n: int) -> str:
    return f"{n} item" if n == 1 else f"{n} items"


def _items(found: object) -> str:
    if not isinstance(found, list):
        return f"{kind(found)} ({shown(found)})"
    return f"{_count(len(found))} ({shown(found)})" if found else "an empty list"


def _resolve(cls: type, loc: tuple[Any, ...]) -> tuple[tuple[Any, ...], list[str], Any, Any]:
    """``loc`` of a pydantic error without the union-member tags, the known keys of its
    last mapping (the fields of the dataclass it belongs to), the type holding its last
    part and the type at it."""
    kept: list[Any] = []
    current: Any = cls
    parent: Any = Any
    known: list[str] = []
    parts = list(loc)
    while parts:
        current = parent = _unwrap(current)
        part = parts.pop(0)
        if _members(current) and isinstance(part, str):  # a union member's tag, not a key
            current = next((m for m in _members(current) if _tag(m) == part), Any)
            continue
        kept.append(part)
        if is_dataclass(current) and isinstance(part, str):
            keys = _written_keys(current)
            known = list(keys)
            current = get_type_hints(current, include_extras=True).get(keys.get(part, part), Any)
        elif get_origin(current) in (tuple, list) and isinstance(part, int):
            args = get_args(current)
            current = args[0] if len(args) == 2 and args[1] is Ellipsis else (args[part] if part < len(args) else Any)
        elif get_origin(current) is dict:
            args = get_args(current)
            current = args[1] if len(args) == 2 else Any
        else:
            current = Any
    return tuple(kept), known, parent, _unwrap(current)


def _written_keys(cls: Any) -> dict[str, str]:
    """The keys a file writes for a dataclass's fields (a field's alias, else its name) → field names."""
    hints = get_type_hints(cls, include_extras=True)
    keys = {}
    for f in fields(cls):
        if not f.init:
            continue
        hint = hints.get(f.name)
        metadata = get_args(hint)[1:] if get_origin(hint) is Annotated else ()
        alias = next((m.alias for m in metadata if isinstance(getattr(m, "alias", None), str)), None)
        keys[alias or f.name] = f.name
    return keys


def written_keys(cls: type) -> tuple[str, ...]:
    """The keys a settings file may write for the dataclass ``cls`` (its fields' aliases, else names)."""
    return tuple(_written_keys(cls))


def _unwrap(tp: Any) -> Any:
    while get_origin(tp) is Annotated:
        tp = get_args(tp)[0]
    members = [m for m in _members(tp) if m is not type(None)]
    return members[0] if len(members) == 1 else tp


def _members(tp: Any) -> tuple[Any, ...]:
    return get_args(tp) if get_origin(tp) in (Union, types.UnionType) else ()


def _tag(tp: Any) -> str:
    tp = _unwrap(tp)
    origin = get_origin(tp)
    if origin is not None:
        return f"{origin.__name__}[{','.join(_tag(a) for a in get_args(tp))}]"
    return "none" if tp is type(None) else getattr(tp, "__name__", str(tp))


def _key(prefix: str, loc: tuple[Any, ...]) -> str:
    """The dotted key of ``loc`` under ``prefix``: ``planner.layers``, ``root.sequence.children[1]``."""
    key = prefix
    for part in loc:
        key = f"{key}[{part}]" if isinstance(part, int) else (f"{key}.{part}" if key else str(part))
    return key


def _where(prefix: str, loc: tuple[Any, ...]) -> str:
    key = _key(prefix, loc)
    return f"key {key}" if key else "the file"


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxdict, _REPR.maxlist, _REPR.maxtuple, _REPR.maxset = 3, 4, 6, 6, 6
_REPR.maxstring, _REPR.maxother, _REPR.maxlong = 48, 48, 40


def shown(value: object, limit: int = 60) -> str:
    """``value`` for a message: its repr, at most ``limit`` characters, never built whole first
    (a shared-alias structure can stand for billions of values)."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."
