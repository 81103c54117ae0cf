"""The only I/O in stlc.plant: a TOML plant file (plus `--set` overrides) to a `LinearPlant`.

    bytes --tomllib--> tree --overrides--> tree' --schema (Table)--> parameters
          --afr / linear--> continuous model --zoh--> discrete model --trigger--> x0

The tree after overrides is what `LinearPlant.config` holds, so a downstream stage (the
nonlinear simulator) re-reads exactly what was validated here.
"""

from __future__ import annotations

import hashlib
import os
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from stlc.errors import PlantError
from stlc.plant.afr import assemble_afr
from stlc.plant.discretize import zoh
from stlc.plant.linear import parse_linear
from stlc.plant.microgrid import parse_microgrid
from stlc.plant.model import Input, LinearPlant, Signal
from stlc.plant.overrides import apply_overrides
from stlc.plant.schema import MISSING, Table, did_you_mean
from stlc.plant.trigger import first_crossing
from stlc.source import caret_excerpt

Array = npt.NDArray[np.float64]

KINDS = ("microgrid", "linear")
STEP_TOLERANCE = 1e-9  # how far horizon/ts may be from a whole number of steps
# Past this many steps the arrays of a compile (and the MILP) no longer fit in memory: a slip
# in ts or the horizon (1e-300 s, 1e7 s) is reported by `check_schedulable`. The loader itself
# accepts any horizon (`stlc plant show` computes a long one's response without a step array).
MAX_STEPS = 100_000


@dataclass(frozen=True)
class _Model:
    """The parsed plant before discretisation, whichever kind it came from."""

    states: tuple[str, ...]
    state_units: tuple[str, ...]
    inputs: tuple[Input, ...]
    signals: dict[str, Signal]
    x0: Array
    d: Array
    continuous: tuple[Array, Array, Array] | None  # (A, B, E), or None for a discrete-only file
    discrete: tuple[Array, Array, Array] | None  # (Ad, Bd, Ed) when given directly
    identical_groups: tuple[tuple[int, ...], ...] = ()


def load_plant(path: str | os.PathLike[str], *, overrides: Mapping[str, str] | None = None) -> LinearPlant:
    """Read, override, validate, assemble and discretise a plant file.

    Raises
    ------
    PlantError
        For an unreadable file, bad TOML syntax, or any invalid key (naming the file and key path).
    """
    name = os.fspath(path)
    try:
        data = Path(name).read_bytes()
    except OSError as exc:
        raise PlantError(f"cannot read the plant file: {exc.strerror or exc}", path=name) from None
    body = data[3:] if data.startswith(b"\xef\xbb\xbf") else data  # a byte-order mark (Windows editors): not text
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = body[: exc.start].decode("utf-8")
        line, col = before.count("\n") + 1, len(before) - (before.rfind("\n") + 1) + 1
        raise PlantError(f"byte 0x{body[exc.start]:02x} is not UTF-8 text; save the plant file as UTF-8",
                         path=f"{name}:{line}:{col}") from None
    return loads_plant(text, path=name, overrides=overrides, sha256=hashlib.sha256(data).hexdigest())


def loads_plant(
    text: str,
    *,
    path: str = "<string>",
    overrides: Mapping[str, str] | None = None,
    sha256: str | None = None,
) -> LinearPlant:
    """`load_plant` on a string (for tests and tools)."""
    try:
        tree = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _syntax_error(exc, path, text) from None
    except RecursionError:  # tomllib recurses once per nested array or inline table
        raise PlantError("invalid TOML: arrays or inline tables nest too deeply (hundreds of levels); "
                         "a plant's deepest value is a matrix, two levels", path=path) from None
    overrides = dict(overrides or {})
    tree = apply_overrides(tree, overrides, path=path)
    digest = sha256 if sha256 is not None else hashlib.sha256(text.encode("utf-8")).hexdigest()
    try:
        return build_plant(tree, path=path, sha256=digest)
    except PlantError as exc:
        if exc.key in overrides:
            raise PlantError(f"{exc.detail} (from --set {exc.key}={overrides[exc.key]})", path=exc.path, key=exc.key) from None
        raise


def _syntax_error(exc: tomllib.TOMLDecodeError, path: str, text: str) -> PlantError:
    """tomllib's message, located as ``file:line:col`` with the line and a caret when tomllib says where."""
    msg = str(exc)
    m = re.search(r"\s*\(at line (\d+), column (\d+)\)$", msg)
    if m:
        line, col = int(m.group(1)), int(m.group(2))
        lines = text.splitlines()
        shown = caret_excerpt(line, lines[line - 1], col) if line <= len(lines) else ""
        return PlantError(f"invalid TOML: {msg[: m.start()]}{shown}", path=f"{path}:{line}:{col}")
    return PlantError(f"invalid TOML: {msg}", path=path)


def build_plant(tree: dict[str, Any], *, path: str = "<plant>", sha256: str = "") -> LinearPlant:
    """The `LinearPlant` of an already parsed (and overridden) TOML tree."""
    root = Table(tree, path=path)
    kind = root.str("kind", choices=KINDS)
    name = root.str("name", default=Path(path).stem)
    root.str("description", default="")
    model = _microgrid_model(root) if kind == "microgrid" else _linear_model(root)
    ts, steps = parse_schedule(root)
    effort, startup = parse_objective(root)
    trig = root.table("trigger", optional=True)
    threshold, trig_signal = (None, None)
    if trig is not None:
        threshold = trig.float("threshold", positive=True)
        trig_signal = trig.str("signal", default="df" if kind == "microgrid" else MISSING)
        if trig_signal not in model.signals:
            raise trig.error("signal", f"unknown signal {trig_signal!r}{did_you_mean(trig_signal, model.signals)}")
    root.done()

    n, m = len(model.states), len(model.inputs)
    if model.continuous is not None:
        A, B, E = model.continuous
        Ad, Bd, Ed = zoh(A, B, E, ts)
    else:
        assert model.discrete is not None
        Ad, Bd, Ed = model.discrete
        A, B, E = np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0))

    x0, t_trig = model.x0, None
    if threshold is not None:
        assert trig is not None and trig_signal is not None
        x0, t_trig = _align_trigger(model, trig, trig_signal, threshold, ts=ts, steps=steps, Ad=Ad, Ed=Ed)

    return LinearPlant(
        name=name,
        states=model.states,
        state_units=model.state_units,
        inputs=model.inputs,
        A=A,
        B=B,
        E=E,
        d=model.d,
        Ad=Ad,
        Bd=Bd.reshape(n, m),
        Ed=Ed.reshape(n, len(model.d)),
        x0=np.asarray(x0, dtype=float),
        ts=ts,
        steps=steps,
        signals=model.signals,
        effort_weight=effort,
        startup_weight=startup,
        trigger_threshold=threshold,
        trigger_time=t_trig,
        identical_groups=model.identical_groups,
        path=path,
        sha256=sha256,
        config=tree,
    )


def _microgrid_model(root: Table) -> _Model:
    p = parse_microgrid(root)
    afr = assemble_afr(p.dg, p.wtgs, f_nominal=p.f_nominal, load_step_mw=p.load_step)
    return _Model(
        states=afr.states,
        state_units=afr.state_units,
        inputs=afr.inputs,
        signals=afr.signals,
        x0=np.zeros(len(afr.states)),
        d=afr.d,
        continuous=(afr.A, afr.B, afr.E),
        discrete=None,
        identical_groups=afr.identical_groups,
    )


def _linear_model(root: Table) -> _Model:
    p = parse_linear(root)
    mats = (p.M, p.N, p.W)
    return _Model(
        states=p.states,
        state_units=p.state_units,
        inputs=p.inputs,
        signals=p.signals,
        x0=p.x0,
        d=p.d,
        continuous=None if p.discrete else mats,
        discrete=mats if p.discrete else None,
    )


def parse_schedule(root: Table) -> tuple[float, int]:
    """(ts, steps) from ``[schedule]``; the horizon must be a whole number of steps."""
    t = root.table("schedule")
    assert t is not None
    ts = t.float("ts", positive=True)
    horizon = t.float("horizon", positive=True)
    ratio = horizon / ts
    steps = round(ratio)
    if steps < 1 or abs(ratio - steps) > STEP_TOLERANCE * max(1.0, ratio):
        raise t.error(
            "horizon",
            f"the horizon {horizon!r} s is not a whole number of steps of ts = {ts!r} s ({ratio:.6g} steps)",
        )
    return ts, int(steps)


def check_schedulable(plant: LinearPlant, overrides: Mapping[str, str] | None = None) -> None:
    """PlantError at schedule.horizon when the plant has too many steps to build a schedule for."""
    if plant.steps <= MAX_STEPS:
        return
    given = [f"--set {k}={v}" for k, v in (overrides or {}).items() if k in ("schedule.horizon", "schedule.ts")]
    raise PlantError(f"the horizon {plant.horizon:g} s at ts = {plant.ts:g} s is {plant.steps:.6g} steps; a schedule "
                     f"can have at most {MAX_STEPS} (a shorter horizon or a larger ts)"
                     + (f" (from {', '.join(given)})" if given else ""), path=plant.path, key="schedule.horizon")


def parse_objective(root: Table) -> tuple[float, float]:
    """(effort, startup) weights from the optional ``[objective]`` (defaults 1 and 0)."""
    t = root.table("objective", optional=True)
    if t is None:
        return 1.0, 0.0
    return t.float("effort", default=1.0, nonneg=True), t.float("startup", default=0.0, nonneg=True)


def _align_trigger(
    model: _Model, trig: Table, signal: str, threshold: float, *, ts: float, steps: int, Ad: Array, Ed: Array
) -> tuple[Array, float]:
    """The unsupported state when |signal| first reaches the threshold, and when (s)."""
    sig = model.signals[signal]
    horizon = steps * ts
    if model.continuous is not None:
        A, _, E = model.continuous
        hit = first_crossing(A, E @ model.d, sig.c, model.x0, threshold, horizon, dt=ts / 50, offset=sig.offset)
        if hit is not None:
            return hit.state, hit.time
    else:
        x = model.x0.copy()
        w = Ed @ model.d
        for k in range(steps + 1):
            if abs(sig.c @ x + sig.offset) >= threshold:
                return x, k * ts
            x = Ad @ x + w
    raise trig.error(
        "threshold",
        f"the unsupported |{signal}| never reaches {threshold!r} {sig.unit} within the horizon ({horizon:g} s)",
    )
