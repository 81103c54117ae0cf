"""`--set dotted.key=value`: overriding keys of a parsed plant file before it is validated.

Key syntax: dotted table keys, with ``name[i]`` (counted from 0) for an entry of an array of
tables, exactly as error messages print key paths: ``contingency.load_step``,
``schedule.horizon``, ``wtg[1].support``, ``wtg[0].reduced.B``. The value is read as a TOML
value (``0.8``, ``true``, ``"text"``, ``[1, 2]``); anything that is not valid TOML is taken as
a bare string, so that ``--set name=foo`` works and ``--set contingency.load_step=abc`` is
rejected by validation as a string where a number is expected.

A key may name a key absent from the file (an optional one, say ``trigger.threshold``);
missing tables on the way are created. The overridden tree is then validated like the file,
so a misspelt key is reported as an unknown key with a did-you-mean.
"""

from __future__ import annotations

import copy
import re
import tomllib
from collections.abc import Mapping
from typing import Any

from stlc.errors import PlantError
from stlc.plant.schema import describe, did_you_mean

_SEGMENT = re.compile(r"^(?P<name>[A-Za-z_][A-Za-z0-9_-]*)(?:\[(?P<index>[0-9]+)\])?$")


def parse_value(text: str) -> Any:
    """A `--set` value as TOML (number, boolean, string, array); not TOML -> the bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except (tomllib.TOMLDecodeError, RecursionError):  # too deep an array is no value either
        return text


def split_key(key: str, *, path: str) -> list[tuple[str, int | None]]:
    """``"wtg[1].reduced.B"`` -> [("wtg", 1), ("reduced", None), ("B", None)]."""
    parts: list[tuple[str, int | None]] = []
    for seg in key.split("."):
        m = _SEGMENT.match(seg.strip())
        if not m:
            hint = ""
            if seg.strip().isdigit() and parts:
                hint = f" (an array entry is written {parts[-1][0]}[{seg.strip()}])"
            raise PlantError(f"--set: malformed key {key!r}{hint}", path=path, key=key)
        idx = m.group("index")
        parts.append((m.group("name"), int(idx) if idx is not None else None))
    return parts


def apply_overrides(tree: Mapping[str, Any], overrides: Mapping[str, str], *, path: str) -> dict[str, Any]:
    """A deep copy of `tree` with every override applied (values parsed with `parse_value`)."""
    out = copy.deepcopy(dict(tree))
    for key, text in overrides.items():
        _set(out, split_key(key, path=path), parse_value(text), key=key, path=path)
    return out


def _set(tree: dict[str, Any], parts: list[tuple[str, int | None]], value: Any, *, key: str, path: str) -> None:
    node: dict[str, Any] = tree
    walked = ""
    for depth, (name, index) in enumerate(parts):
        last = depth == len(parts) - 1
        walked = f"{walked}.{name}" if walked else name
        if index is None:
            if last:
                if isinstance(node.get(name), (dict, list)) and not isinstance(value, type(node[name])):
                    raise PlantError(f"--set: {walked} is {describe(node[name])}, not a single value", path=path, key=key)
                node[name] = value
                return
            child = node.setdefault(name, {})
            if isinstance(child, list):
                raise PlantError(f"--set: {walked} is an array of tables; write {name}[i] (i from 0)", path=path, key=key)
            if not isinstance(child, dict):
                raise PlantError(f"--set: {walked} is {describe(child)}, not a table", path=path, key=key)
            node = child
            continue
        if name not in node:
            hint = did_you_mean(name, [k for k, v in node.items() if isinstance(v, list)])
            raise PlantError(f"--set: no array of tables {walked!r} in the file{hint}", path=path, key=key)
        seq = node[name]
        if not isinstance(seq, list):
            raise PlantError(f"--set: {walked} is {describe(seq)}, not an array of tables", path=path, key=key)
        if index >= len(seq):
            raise PlantError(
                f"--set: {walked}[{index}] out of range ({len(seq)} entr{'y' if len(seq) == 1 else 'ies'}, counted from 0)",
                path=path,
                key=key,
            )
        walked = f"{walked}[{index}]"
        if last:
            raise PlantError(f"--set: {walked} is a table, not a single value", path=path, key=key)
        item = seq[index]
        if not isinstance(item, dict):
            raise PlantError(f"--set: {walked} is {describe(item)}, not a table", path=path, key=key)
        node = item
