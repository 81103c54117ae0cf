"""Output paths of every command: checked before any work, written with a clear error."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

import click

from stlc import fileio
from stlc.cli.common import err
from stlc.errors import StlcError
from stlc.fileio import STDOUT


def check_output(path: str | None, option: str, inputs: tuple[str | None, ...] = ()) -> None:
    """Fail before any solve or simulation if `path` cannot be written (the work would be lost).

    stlc.fileio.check_output holds the rules (regular files only, not read-only, a folder where
    a file can be created, `-` for stdout); one of the command's own input files is refused too.
    """
    if path is None:
        return
    for given in inputs:
        if (path != STDOUT and given is not None and Path(path).exists() and Path(given).exists()
                and os.path.samefile(path, given)):
            raise click.BadParameter(f"{path} is an input of this command ({given}); write somewhere else",
                                     param_hint=option)
    try:
        fileio.check_output(path)
    except fileio.OutputError as exc:
        raise click.BadParameter(f"cannot write {exc.filename}: {exc.reason}", param_hint=option) from None


PLOT_SUFFIXES = (".png", ".svg", ".pdf")  # what stlc.report.plot.save_figure writes


def check_plot_suffix(path: str | None) -> None:
    """Fail before any work if `--plot` names a format the figures cannot be written in."""
    if path is not None and Path(path).suffix.lower() not in PLOT_SUFFIXES:
        raise click.BadParameter("the plot file must end in .png, .svg or .pdf", param_hint="--plot")


@contextlib.contextmanager
def writing(path: str) -> Iterator[None]:
    """Turn an OS error while writing `path` into `path: error: cannot write: ...` (exit 2), and
    say which missing folders the write created (docs/cli.md: created, never silently)."""
    created = fileio.missing_folders(path)
    try:
        yield
    except fileio.OutputError as exc:
        raise StlcError(f"{path}: error: {exc.strerror}") from None
    except (IsADirectoryError, PermissionError, FileNotFoundError, NotADirectoryError, FileExistsError) as exc:
        raise StlcError(f"{path}: error: cannot write: {exc.strerror}") from None
    except OSError as exc:
        raise StlcError(f"{path}: error: cannot write: {exc.strerror or exc}") from None
    for folder in created:
        if folder.is_dir():
            err.print(f"created folder {folder} (for {path})", soft_wrap=True, markup=False)
