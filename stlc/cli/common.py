"""What every command shares: consoles, `--set` parsing, and turning errors into exit codes."""

from __future__ import annotations

import contextlib
import functools
import math
import os
import re
import sys
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any, TypeVar, cast

import click

from stlc.cli import signals
from stlc.errors import StlcError
from stlc.numtext import plain

if TYPE_CHECKING:
    from rich.console import Console

F = TypeVar("F", bound=Callable[..., Any])

PIPED_WIDTH = 10_000  # a pipe or a file has no width of its own
_LINE_END_PADDING = re.compile(r" +(?=\n)")


def _console_class() -> type[Console]:
    from rich.console import Console, ConsoleDimensions
    from rich.segment import Segment

    class _Console(Console):
        """A rich console that, on a pipe or a file (not a terminal), neither wraps a line at 80
        columns nor pads it with spaces: a value is never cut in two, and what `grep`, `diff` or a
        log sees is what was meant. COLUMNS, when set, is still the width; a terminal is unchanged."""

        @property
        def size(self) -> ConsoleDimensions:
            dims = super().size
            if self.is_terminal or self._width is not None or "COLUMNS" in self._environ:
                return dims
            return ConsoleDimensions(PIPED_WIDTH, dims.height)

        @size.setter
        def size(self, new_size: tuple[int, int]) -> None:
            Console.size.fset(self, new_size)  # type: ignore[attr-defined]

        def _render_buffer(self, buffer: Iterable[Segment]) -> str:
            text = super()._render_buffer(buffer)
            return text if self.is_terminal else _LINE_END_PADDING.sub("", text)

    return _Console


class _LazyConsole:
    """A console made at its first use: importing rich costs 0.03-0.1 s, and a command that
    prints none of its output through rich (`stlc monitor --json`, an error) should not pay it.
    Everything else is the console's own: attributes, methods and `with console:` (rich's Live
    uses that) all go to it."""

    def __init__(self, **kwargs: Any) -> None:
        object.__setattr__(self, "_kwargs", kwargs)
        object.__setattr__(self, "_made", None)

    def _console(self) -> Console:
        made = object.__getattribute__(self, "_made")
        if made is None:
            made = _console_class()(**object.__getattribute__(self, "_kwargs"))
            object.__setattr__(self, "_made", made)
        return cast("Console", made)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._console(), name)

    def __setattr__(self, name: str, value: Any) -> None:
        setattr(self._console(), name, value)

    def __enter__(self) -> Console:
        return self._console().__enter__()

    def __exit__(self, *exc: object) -> None:
        self._console().__exit__(*exc)


# Results go to stdout, diagnostics and progress to stderr. emoji=False: a path or a name is
# printed as it is (rich would show `-o run:ok:1.json` as "run🆗1.json"), and rich's table of
# emoji codes (13 M instructions to import, on every command that prints through rich) is not loaded.
out = cast("Console", _LazyConsole(highlight=False, soft_wrap=False, emoji=False))
err = cast("Console", _LazyConsole(stderr=True, highlight=False, emoji=False))


# What makes rich call a stream a terminal besides isatty() (rich.console.Console.is_terminal).
_RICH_TERMINAL_ENV = ("FORCE_TERMINAL", "TTY_COMPATIBLE", "FORCE_COLOR")


def stderr_is_terminal() -> bool:
    """Whether rich would draw on stderr, without importing rich when it would not: a spinner or
    a transient progress bar leaves nothing on a pipe or in a file, so a command can skip it
    (and rich's 0.05-0.1 s import) there."""
    return _is_terminal(err, sys.stderr)


def stdout_is_terminal() -> bool:
    """Whether rich would style stdout (colour): on a pipe or a file, plain text is what it prints."""
    return _is_terminal(out, sys.stdout)


def _is_terminal(console: Console, stream: Any) -> bool:
    if any(name in os.environ for name in _RICH_TERMINAL_ENV):
        return bool(console.is_terminal)
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # replaced or closed
        return False


def guarded(fn: F) -> F:
    """Print an StlcError as its diagnostic (no traceback) and exit with its code."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            with signals.handled():
                try:
                    return fn(*args, **kwargs)
                finally:
                    _flush_stdout()  # here, where a closed pipe can still be told apart
        except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: atomic_open has removed its temporary file
            click.echo("interrupted: nothing was written", err=True)
            sys.exit(signals.exit_code(exc))
        except BrokenPipeError:
            signals.quiet_broken_pipe()
        except StlcError as exc:
            click.echo(str(exc), err=True)
            sys.exit(exc.exit_code)
        except OSError as exc:  # a path the OS refuses: missing, a file as a folder, a link loop, too long
            where = f"{exc.filename}: " if exc.filename is not None else ""
            click.echo(f"{where}error: {exc.strerror or exc}", err=True)
            sys.exit(2)
        except MemoryError:
            # numpy, the solvers and the integrator can each run out; none says which input was too big.
            click.echo("error: out of memory: the problem is too large for this machine "
                       "(a shorter horizon, a larger ts or fewer requirements make it smaller)", err=True)
            sys.exit(3)

    return wrapper  # type: ignore[return-value]


def _flush_stdout() -> None:
    """Flush stdout now: a BrokenPipeError at the interpreter's exit would be printed, not caught."""
    with contextlib.suppress(ValueError):  # already closed
        sys.stdout.flush()


class FiniteFloat(click.FloatRange):
    """A FloatRange that refuses nan and ±inf: nan passes every range check (its comparisons
    are all false) and then fails deep inside a solver or a resampler."""

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        x = super().convert(_plain_text(value, self, param, ctx), param, ctx)
        if not math.isfinite(x):
            self.fail(f"expected a finite number, got {value!r}", param, ctx)
        return x


class Count(click.IntRange):
    """An IntRange that reads only what the user would write: `int` also takes '1_0' and '١٠'."""

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        return super().convert(_plain_text(value, self, param, ctx), param, ctx)


def _plain_text(value: Any, kind: click.FloatRange | click.IntRange, param: click.Parameter | None,
                ctx: click.Context | None) -> Any:
    if isinstance(value, str):
        try:
            plain(value)
        except ValueError:
            kind.fail(f"{value!r} is not a number (ASCII digits, no '_')", param, ctx)
    return value


def split_sets(values: tuple[str, ...]) -> tuple[dict[str, str], dict[str, str]]:
    """Split `--set NAME=VALUE` options into spec params (no dot) and plant keys (dotted)."""
    params: dict[str, str] = {}
    keys: dict[str, str] = {}
    for item in values:
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq or not name:
            raise click.BadParameter(f"expected NAME=VALUE, got {item!r}", param_hint="--set")
        into = keys if "." in name else params
        if name in into:  # the last one would win without a word: which did the user mean?
            raise click.BadParameter(f"{name} given twice ({into[name]!r} and {value.strip()!r}); give it once",
                                     param_hint="--set")
        into[name] = value.strip()
    return params, keys


rounding_option = click.option(
    "--rounding",
    type=click.Choice(["strict", "nearest", "inward", "outward"]),
    default=None,
    help="How times that are not whole samples round (overrides the spec's `set rounding`; "
         "default strict: an error, E104). Each rounding is a warning (W209). docs/language.md.",
)

set_option = click.option(
    "--set",
    "sets",
    multiple=True,
    metavar="NAME=VALUE",
    help="Override a spec param (NAME=VALUE) or a plant key (dotted.key=VALUE). Repeatable.",
)
