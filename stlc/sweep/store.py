"""The results folder: one Parquet part file per finished point, and the sweep it belongs to.

    RESULTS_DIR/_sweep.json             what the folder holds (base hash, axes, requirements)
    RESULTS_DIR/part-<key>.parquet      one row: the point whose content hash is <key>

Each part is written atomically (`stlc.fileio.atomic_open`: a temporary dotfile, then a rename),
so a killed sweep leaves only whole points, and the points done are the part files present.
pyarrow's dataset reader skips names starting with "." or "_", so ``pandas.read_parquet(DIR)``
and ``polars.read_parquet(DIR + "/*.parquet")`` read exactly the rows. Every part has the same
schema (built here from the axes and the spec's requirements), so no column is lost whichever
file a reader looks at first.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from stlc.fileio import atomic_open, atomic_write_text
from stlc.sweep.file import Axis, SweepError, SweepFile

if TYPE_CHECKING:
    import pyarrow as pa

MANIFEST = "_sweep.json"
PART_PREFIX, PART_SUFFIX = "part-", ".parquet"
FORMAT = 1

# (column, type) of every row, after the axes; the per-requirement columns follow these.
_FLOAT = ("objective", "gap", "bound", "load_s", "spec_s", "build_s", "solve_s", "verify_s", "margin_s", "total_s",
          "margin_added_cost")
_INT = ("effort", "startups", "margin_iterations")
_BOOL = ("holds_afr", "holds_nonlinear", "margin_found")


def _axis_type(axis: Axis, values: list[Any]) -> pa.DataType:
    import pyarrow as pa

    if all(isinstance(v, bool) for v in values):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return pa.int64()
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return pa.float64()
    return pa.string()


def schema(sweep: SweepFile, requirements: tuple[str, ...]) -> pa.Schema:
    import pyarrow as pa

    fields = [pa.field("key", pa.string()), pa.field("run", pa.string())]
    for i, a in enumerate(sweep.axes):
        values = list(a.values) if a.values else [row[i] for row in sweep.listed or ()]
        fields.append(pa.field(a.key, _axis_type(a, values)))
    fields += [pa.field("status", pa.string()), pa.field("message", pa.string())]
    fields += [pa.field(n, pa.float64()) for n in _FLOAT]
    fields += [pa.field(n, pa.int64()) for n in _INT]
    fields += [pa.field(n, pa.bool_()) for n in _BOOL]
    for prefix in ("rho_afr", "rho_nonlinear", "margin"):
        fields += [pa.field(f"{prefix}.{q}", pa.float64()) for q in requirements]
    fields += [pa.field("schedule", pa.string()), pa.field("worker", pa.string()),
               pa.field("finished_at", pa.timestamp("ms", tz="UTC"))]
    return pa.schema(fields)


def part_path(results: str | os.PathLike[str], key: str) -> Path:
    return Path(results) / f"{PART_PREFIX}{key}{PART_SUFFIX}"


def write_row(results: str | os.PathLike[str], row: dict[str, Any], sch: pa.Schema) -> Path:
    """The row as its own part file, atomically; a value of the wrong type is a bug, and says so."""
    import datetime

    import pyarrow as pa
    import pyarrow.parquet as pq

    values = dict(row)
    if isinstance(values.get("finished_at"), (int, float)):
        values["finished_at"] = datetime.datetime.fromtimestamp(values["finished_at"], datetime.UTC)
    unknown = set(values) - set(sch.names)
    if unknown:
        raise SweepError(f"internal error: a results row has columns the schema does not: {sorted(unknown)}")
    table = pa.Table.from_pylist([{n: values.get(n) for n in sch.names}], schema=sch)
    path = part_path(results, str(row["key"]))
    with atomic_open(path, "wb") as fh:
        pq.write_table(table, fh)
    return path


def done_keys(results: str | os.PathLike[str]) -> set[str]:
    """The keys of the points in the folder (the part files present; no file is read)."""
    return {n[len(PART_PREFIX):-len(PART_SUFFIX)] for n in _part_names(results)}


def _part_names(results: str | os.PathLike[str]) -> list[str]:
    """The part files' names, sorted: regular files only (a folder of that name is no row)."""
    p = Path(results)
    if not p.is_dir():
        return []
    with os.scandir(p) as it:
        return sorted(e.name for e in it
                      if e.name.startswith(PART_PREFIX) and e.name.endswith(PART_SUFFIX) and e.is_file())


def failed_keys(results: str | os.PathLike[str]) -> set[str]:
    """The keys of the rows whose status is "error"."""
    if not done_keys(results):
        return set()
    t = read_table(results, columns=["key", "status"])
    return {k for k, s in zip(t.column("key").to_pylist(), t.column("status").to_pylist()) if s == "error"}


def read_table(results: str | os.PathLike[str], columns: list[str] | None = None) -> pa.Table:
    """Every row of the folder as one pyarrow Table (what pandas.read_parquet(DIR) reads)."""
    import pyarrow.dataset as ds

    p = Path(results)
    if not p.is_dir():
        raise SweepError(f"{results}: error: no such results folder")
    names = _part_names(p)
    if not names:
        raise SweepError(f"{results}: error: no results in this folder (no {PART_PREFIX}*{PART_SUFFIX} files)")
    # The part files by name, not the folder: pyarrow would read any other file there too (notes,
    # a copy's leftovers) and fail on the first that is not Parquet.
    try:
        return ds.dataset([str(p / n) for n in names], format="parquet").to_table(columns=columns)
    except (OSError, ValueError) as exc:  # pyarrow's ArrowInvalid is a ValueError, its IO errors OSErrors
        raise _unreadable_part(p, names, exc) from None


def _unreadable_part(p: Path, names: list[str], exc: Exception) -> SweepError:
    """The first part file pyarrow cannot read, named, with what to do about it."""
    import pyarrow.parquet as pq

    for n in names:
        try:
            pq.read_metadata(p / n)
        except (OSError, ValueError) as bad:
            return SweepError(f"{p / n}: error: not a readable Parquet part ({bad}); delete it and run the "
                              "sweep again: that point is computed anew")
    return SweepError(f"{p}: error: cannot read the results: {exc}")


def manifest(sweep: SweepFile, requirements: tuple[str, ...], sch: pa.Schema) -> dict[str, Any]:
    return {"format": FORMAT, "base_hash": sweep.base_hash, "sweep": os.path.abspath(sweep.path),
            "spec": sweep.spec_path, "plant": sweep.plant_path, "fixed": dict(sweep.fixed),
            "options": sweep.options.as_dict(), "requirements": list(requirements),
            "axes": [{"key": a.key, "values": list(a.values)} for a in sweep.axes],
            "listed": None if sweep.listed is None else [list(r) for r in sweep.listed],
            "columns": _columns(sch)}


def _columns(sch: pa.Schema) -> list[list[str]]:
    return [[f.name, str(f.type)] for f in sch]


def read_manifest(results: str | os.PathLike[str]) -> dict[str, Any]:
    path = Path(results) / MANIFEST
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{results}: error: not a sweep results folder (no {MANIFEST}; "
                         "`stlc sweep SWEEP.toml -o DIR` writes one)") from None
    except (OSError, ValueError) as exc:
        raise SweepError(f"{path}: error: cannot read the results manifest: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise SweepError(f"{path}: error: not a results manifest of this stlc (format {FORMAT})")
    return data


def open_results(results: str | os.PathLike[str], sweep: SweepFile, requirements: tuple[str, ...], sch: pa.Schema) -> None:
    """Create the folder, or check that it holds this sweep's results (the same spec, plant,
    [set] and options; other axes are fine: their points are added)."""
    p = Path(results)
    if p.exists() and not p.is_dir():
        raise SweepError(f"{results}: error: exists and is not a folder")
    if (p / MANIFEST).exists():
        old = read_manifest(p)
        if old.get("base_hash") != sweep.base_hash:
            raise SweepError(f"{results}: error: holds the results of another sweep ({old.get('sweep')}: a different "
                             "spec, plant, [set] table or [options]); write to a new folder with -o")
        if sorted(map(tuple, old.get("columns") or [])) != sorted(map(tuple, _columns(sch))):  # order: no matter
            raise SweepError(f"{results}: error: its rows have other columns (other axes or requirements); "
                             "write to a new folder with -o")
    elif p.is_dir() and done_keys(p):
        raise SweepError(f"{results}: error: holds part files but no {MANIFEST}; write to a new folder with -o")
    atomic_write_text(p / MANIFEST, json.dumps(manifest(sweep, requirements, sch), indent=1) + "\n")
