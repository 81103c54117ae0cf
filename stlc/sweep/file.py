"""The sweep file (TOML, docs/sweep.md): the spec, the base plant, the axes, the options.

Read with the plant files' validated reader (`stlc.plant.schema.Table`), so a bad sweep file
gets the same ``file: key.path: error: ...`` message, with a did-you-mean for a misspelt key.
Everything here is pure and cheap: `load_sweep` reads and checks the file and the two files it
names; `points` enumerates the points; `check_axes` (in `stlc.sweep.point`) tries each axis
value on the real loaders before any work is scheduled.

Axis keys follow `--set`: a name without a dot is a spec param (``eps``), a dotted key is a
plant key (``contingency.load_step``, ``wtg[1].support``).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stlc.errors import PlantError, StlcError
from stlc.plant.overrides import split_key
from stlc.plant.schema import Table, describe
from stlc.source import caret_excerpt

VERIFY_CHOICES = ("none", "afr", "nonlinear", "both")
SOLVERS = ("highs", "scip", "cpsat")
MAX_POINTS = 1_000_000  # a grid larger than this is a slip (a step of 1e-9), not a study
# Columns every results row has; an axis of the same name would shadow one of them.
RESERVED = ("key", "run", "status", "message", "objective", "effort", "startups", "gap", "bound", "schedule",
            "worker", "finished_at", "load_s", "spec_s", "build_s", "solve_s", "verify_s", "margin_s", "total_s",
            "holds_afr", "holds_nonlinear", "margin_found", "margin_added_cost", "margin_iterations")


class SweepError(StlcError, ValueError):
    """A sweep file (or results folder) that cannot be run; names the file and the key path."""


Value = bool | int | float | str


@dataclass(frozen=True)
class Axis:
    key: str  # as in --set: a spec param name, or a dotted plant key
    values: tuple[Value, ...]  # empty for an axis of listed points

    @property
    def is_param(self) -> bool:
        return "." not in self.key


@dataclass(frozen=True)
class Options:
    """What each point runs, as `stlc compile` options; part of every point's content hash."""

    solver: str = "highs"
    time_limit_s: float = 60.0  # per solve, as `stlc compile --time-limit`
    verify: str = "nonlinear"  # none | afr | nonlinear | both
    auto_margin: bool = False
    margin_tol: float = 1e-3
    margin: float = 0.0  # `--margin R` for every requirement (not with auto_margin)
    threads: int = 1  # per solve; the sweep's parallelism is its workers
    # Spec params the verifying model is judged against instead of the point's (eps = 0: a
    # schedule compiled with a robust factor is checked against the original requirement).
    verify_params: tuple[tuple[str, Value], ...] = ()

    def as_dict(self) -> dict[str, Any]:
        return {"solver": self.solver, "time_limit_s": self.time_limit_s, "verify": self.verify,
                "auto_margin": self.auto_margin, "margin_tol": self.margin_tol, "margin": self.margin,
                "threads": self.threads, **({"verify_params": [list(kv) for kv in self.verify_params]}
                                            if self.verify_params else {})}


@dataclass(frozen=True)
class SweepFile:
    path: str
    spec_path: str  # absolute
    spec_text: str
    plant_path: str  # absolute
    plant_text: str
    fixed: tuple[tuple[str, Value], ...]  # the [set] table: overrides every point shares
    axes: tuple[Axis, ...]
    listed: tuple[tuple[Value, ...], ...] | None  # `points = [[...], ...]`, in axis order; None: full grid
    options: Options

    @property
    def base_hash(self) -> str:
        """What every point of this sweep shares: spec, plant, fixed overrides and options."""
        return content_hash({"spec": self.spec_text, "plant": self.plant_text, "fixed": [list(kv) for kv in self.fixed],
                             "options": self.options.as_dict()})

    @property
    def n_points(self) -> int:
        return len(self.listed) if self.listed is not None else math.prod(len(a.values) for a in self.axes)

    def points(self) -> Iterator[tuple[tuple[str, Value], ...]]:
        """Every point as ((axis key, value), ...) in axis order: the listed ones, or the full grid
        (the last axis varies fastest)."""
        keys = [a.key for a in self.axes]
        rows = self.listed if self.listed is not None else itertools.product(*(a.values for a in self.axes))
        for row in rows:
            yield tuple(zip(keys, row))


def content_hash(obj: Any) -> str:
    """sha256 of the canonical JSON of `obj` (sorted keys; floats in repr, so 0.5 and 0.50 agree)."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, separators=(",", ":")).encode("utf-8")).hexdigest()


def point_key(base_hash: str, point: tuple[tuple[str, Value], ...]) -> str:
    """The point's content hash (16 hex digits): the sweep's base hash and the point's values.
    The axis order does not matter; a value's type does (1 and 1.0 name the same number)."""
    return content_hash({"base": base_hash, "point": sorted([k, _canonical(v)] for k, v in point)})[:16]


def _canonical(v: Value) -> Value:
    if isinstance(v, bool) or isinstance(v, str):
        return v
    return float(v)


def load_sweep(path: str | os.PathLike[str]) -> SweepFile:
    """Read and check a sweep file; SweepError (``file: key.path: error: ...``) on anything wrong."""
    name = os.fspath(path)
    try:
        data = Path(name).read_bytes()
    except OSError as exc:
        raise SweepError(f"{name}: error: cannot read the sweep file: {exc.strerror or exc}") from None
    try:
        return loads_sweep(data.decode("utf-8").removeprefix("\ufeff"), path=name)
    except UnicodeDecodeError as exc:
        raise SweepError(f"{name}: error: byte {exc.start} is not UTF-8 text; save the sweep file as UTF-8") from None


def loads_sweep(text: str, *, path: str = "<sweep>") -> SweepFile:
    """`load_sweep` on text; relative spec and plant paths are taken from `path`'s folder."""
    try:
        tree = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _syntax_error(exc, path, text) from None
    try:
        return _read(Table(tree, path=path), path)
    except PlantError as exc:  # the schema reader's errors, with their key path
        raise SweepError(str(exc)) from None


def _syntax_error(exc: tomllib.TOMLDecodeError, path: str, text: str) -> SweepError:
    msg = str(exc)
    marker = msg.rfind(" (at line ")
    if marker >= 0 and msg.endswith(")"):
        try:
            line_s, col_s = msg[marker + len(" (at line "):-1].split(", column ")
            line, col = int(line_s), int(col_s)
        except ValueError:
            line = col = 0
        if line:
            lines = text.splitlines()
            shown = caret_excerpt(line, lines[line - 1], col) if line <= len(lines) else ""
            return SweepError(f"{path}:{line}:{col}: error: invalid TOML: {msg[:marker]}{shown}")
    return SweepError(f"{path}: error: invalid TOML: {msg}")


def _read(root: Table, path: str) -> SweepFile:
    here = Path(path).absolute().parent
    spec_path, spec_text = _input(root, "spec", here)
    plant_path, plant_text = _input(root, "plant", here)
    root.str("description", default="")
    listed_raw = root.raw("points", default=None)
    fixed = _fixed(root.table("set", optional=True))
    options = _options(root.table("options", optional=True))
    axes_t = root.tables("axis", optional=True)
    if not axes_t:
        raise root.error("axis", "a sweep needs at least one [[axis]]")
    axes = tuple(_axis(t, listed=listed_raw is not None) for t in axes_t)
    seen: dict[str, str] = {}
    for t, a in zip(axes_t, axes):
        if a.key in seen:
            raise t.error("key", f"axis {a.key!r} is given twice (also at {seen[a.key]})")
        seen[a.key] = t.key
        if a.key in dict(fixed):
            raise t.error("key", f"{a.key!r} is an axis and in [set]; give it in one place")
    listed = None if listed_raw is None else _listed(root, listed_raw, axes)
    root.done()
    sweep = SweepFile(path=path, spec_path=spec_path, spec_text=spec_text, plant_path=plant_path,
                      plant_text=plant_text, fixed=fixed, axes=axes, listed=listed, options=options)
    if sweep.n_points > MAX_POINTS:
        raise root.error("axis", f"the sweep has {sweep.n_points:.3g} points; at most {MAX_POINTS} "
                                 "(split it, or list the points you need)")
    if sweep.n_points == 0:
        raise root.error("points" if listed is not None else "axis", "the sweep has no points")
    return sweep


def _input(root: Table, name: str, here: Path) -> tuple[str, str]:
    """The absolute path (relative ones from the sweep file's folder) and the text of `spec` / `plant`."""
    given = root.str(name)
    p = Path(given) if Path(given).is_absolute() else here / given
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise root.error(name, f"cannot read {given} ({p}): {exc.strerror or exc}") from None
    try:
        text = data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError:
        raise root.error(name, f"{given} is not UTF-8 text") from None
    return os.path.normpath(str(p)), text


def _options(t: Table | None) -> Options:
    if t is None:
        return Options()
    # Always a limit: one point that runs for hours (case 3 takes HiGHS 86 minutes to prove) holds up a study.
    limit = t.float("time_limit", default=60.0, positive=True)
    verify = t.str("verify", default="nonlinear", choices=VERIFY_CHOICES)
    auto = t.bool("auto_margin", default=False)
    margin = t.float("margin", default=0.0)
    tol = t.float("margin_tol", default=1e-3, positive=True)
    if auto and verify not in ("nonlinear", "afr"):
        raise t.error("auto_margin", f'auto_margin needs verify = "nonlinear" (or "afr"), got verify = "{verify}"')
    if auto and t.has("margin"):
        raise t.error("margin", "auto_margin chooses the margins itself; drop margin (or auto_margin)")
    if t.has("margin_tol") and not auto:
        raise t.error("margin_tol", "margin_tol only applies with auto_margin = true")
    vp = t.table("verify_params", optional=True)
    verify_params: tuple[tuple[str, Value], ...] = ()
    if vp is not None:
        for k in vp.keys():
            if not k.isidentifier():
                raise vp.error(k, f"{k!r} is not a spec param name (the verifying model is judged against the "
                                  "point's plant; only spec params can differ)")
        verify_params = tuple((k, _scalar(vp, k, vp.raw(k))) for k in vp.keys())
        if verify == "none":
            raise vp.error("", 'verify_params needs a verifying model (verify = "nonlinear", "afr" or "both")')
        if auto:
            raise vp.error("", "auto_margin judges each margin against the spec as written; drop verify_params")
    opts = Options(solver=t.str("solver", default="highs", choices=SOLVERS), time_limit_s=limit, verify=verify,
                   auto_margin=auto, margin_tol=tol, margin=margin, threads=t.int("threads", default=1, positive=True),
                   verify_params=verify_params)
    t.done()
    return opts


def _check_key(t: Table, name: str, key: str) -> None:
    if not key.strip() or key != key.strip():
        raise t.error(name, f"expected a spec param name or a dotted plant key, got {key!r}")
    if "." in key:
        try:
            split_key(key, path=t.path)
        except PlantError:
            raise t.error(name, f"malformed plant key {key!r} (dotted names, name[i] for an array entry, "
                                "as in --set)") from None
    elif not key.isidentifier():
        raise t.error(name, f"{key!r} is neither a spec param name nor a dotted plant key")


def _fixed(t: Table | None) -> tuple[tuple[str, Value], ...]:
    if t is None:
        return ()
    out = []
    for k in t.keys():
        v = t.raw(k)
        if isinstance(v, dict) and "." not in k:
            # `[set] schedule.horizon = 2` parses as a nested table: flatten it back to dotted keys
            for sub, val in _flatten(v, t.key_of(k), t.path):
                _check_key(t, k, f"{k}.{sub}")
                out.append((f"{k}.{sub}", val))
            continue
        _check_key(t, k, k)
        out.append((k, _scalar(t, k, v)))
    return tuple(out)


def _flatten(tree: dict[str, Any], where: str, path: str) -> list[tuple[str, Value]]:
    out: list[tuple[str, Value]] = []
    for k, v in tree.items():
        if isinstance(v, dict):
            out += [(f"{k}.{sub}", val) for sub, val in _flatten(v, f"{where}.{k}", path)]
        elif isinstance(v, (bool, int, float, str)):
            out.append((k, v))
        else:
            raise PlantError(f"expected a number, boolean or string, got {describe(v)}", path=path, key=f"{where}.{k}")
    return out


def _scalar(t: Table, name: str, v: Any, where: str = "") -> Value:
    key = f"{name}{where}"
    if isinstance(v, float) and not math.isfinite(v):
        raise t.error(key, f"expected a finite number, got {v!r}")
    if isinstance(v, (bool, int, float, str)):
        return v
    raise t.error(key, f"expected a number, boolean or string, got {describe(v)}")


def _axis(t: Table, *, listed: bool) -> Axis:
    key = t.str("key")
    _check_key(t, "key", key)
    if key in RESERVED:
        raise t.error("key", f"{key!r} is the name of a results column; a spec param of that name cannot be an axis")
    given = [n for n in ("values", "start") if t.has(n)]
    if listed:
        if given:
            raise t.error(given[0], "with a top-level `points` list the points give the values; an axis then "
                                    "has only its key")
        t.done()
        return Axis(key, ())
    if len(given) != 1:
        raise t.error("values" if not given else "start",
                      "give the axis its values: `values = [...]`, or a range `start`, `stop` and `step` (or `num`)"
                      if not given else "give either `values` or a range (`start`, `stop`, `step`/`num`), not both")
    if given[0] == "values":
        raw = t.raw("values")
        if not isinstance(raw, list) or not raw:
            raise t.error("values", f"expected a non-empty array, got {describe(raw)}")
        values = tuple(_scalar(t, "values", v, f"[{i}]") for i, v in enumerate(raw))
    else:
        values = _range(t)
    _same_kind(t, "values", values)
    dup = _first_duplicate(values)
    if dup is not None:
        raise t.error("values", f"the value {values[dup]!r} is given twice")
    t.done()
    return Axis(key, values)


def _range(t: Table) -> tuple[float, ...]:
    """`start`, `stop` (inclusive, to a part in 1e9 of the step) and `step`, or `num` evenly spaced."""
    start, stop = t.float("start"), t.float("stop")
    has_step, has_num = t.has("step"), t.has("num")
    if has_step == has_num:
        raise t.error("step", "give a range either `step` or `num`, not " + ("both" if has_step else "neither"))
    if has_num:
        num = t.int("num", positive=True)
        if num == 1:
            return (start,)
        return tuple(_tidy(start + (stop - start) * i / (num - 1)) for i in range(num))
    step = t.float("step")
    if step == 0 or (stop - start) * step < 0:
        raise t.error("step", f"a step of {step!r} never goes from {start!r} to {stop!r}")
    count = math.floor((stop - start) / step + 1e-9) + 1
    if count > MAX_POINTS:
        raise t.error("step", f"the range has {count:.3g} values; at most {MAX_POINTS}")
    # Values as a person writes them: 0.4 + 3 * 0.1 is 0.7000000000000001, not the 0.7 a --set would give.
    return tuple(_tidy(start + i * step) for i in range(count))


def _tidy(x: float) -> float:
    return float(f"{x:.12g}")


def _same_kind(t: Table, name: str, values: tuple[Value, ...]) -> None:
    kinds = {"boolean" if isinstance(v, bool) else "number" if isinstance(v, (int, float)) else "string"
             for v in values}
    if len(kinds) > 1:
        raise t.error(name, f"an axis holds one kind of value, got {' and '.join(k + 's' for k in sorted(kinds))}")


def _first_duplicate(values: tuple[Value, ...]) -> int | None:
    seen: set[Any] = set()
    for i, v in enumerate(values):
        c = (type(v) is bool, _canonical(v))
        if c in seen:
            return i
        seen.add(c)
    return None


def _listed(root: Table, raw: Any, axes: tuple[Axis, ...]) -> tuple[tuple[Value, ...], ...]:
    if not isinstance(raw, list) or not raw:
        raise root.error("points", f"expected a non-empty array of points (each an array of {len(axes)} values, "
                                   f"in axis order), got {describe(raw)}")
    rows = []
    for i, row in enumerate(raw):
        if not isinstance(row, list) or len(row) != len(axes):
            raise root.error(f"points[{i}]", f"expected an array of {len(axes)} values (one per axis: "
                                             f"{', '.join(a.key for a in axes)}), got {describe(row)}")
        rows.append(tuple(_scalar(root, f"points[{i}]", v, f"[{j}]") for j, v in enumerate(row)))
    for j, _ in enumerate(axes):
        _same_kind(root, "points", tuple(r[j] for r in rows))
    seen: dict[tuple[Any, ...], int] = {}
    for i, r in enumerate(rows):
        c = tuple((type(v) is bool, _canonical(v)) for v in r)
        if c in seen:
            raise root.error(f"points[{i}]", f"the same point as points[{seen[c]}]")
        seen[c] = i
    return tuple(rows)
