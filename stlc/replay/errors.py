"""The one error of a replay's input: a day file, a conditions or an events file that cannot be run.

It names the file and either a TOML key path (``policy[1].every``) or a line and column with the
offending text and a caret, as the plant files' and the specs' errors do, and exits with 2.
"""

from __future__ import annotations

from stlc.errors import StlcError
from stlc.source import caret_excerpt


class ReplayError(StlcError, ValueError):
    """A replay input that cannot be run (exit code 2)."""

    def __init__(self, message: str, *, path: str, key: str = "", line: int = 0, col: int = 0,
                 text: str | None = None):
        self.path, self.key, self.line, self.col, self.detail = path, key, line, col, message
        if line:
            where = f"{path}:{line}:{col}" if col else f"{path}:{line}"
        else:
            where = f"{path}: {key}" if key else path
        excerpt = caret_excerpt(line, text, max(col, 1)) if line and text is not None else ""
        super().__init__(f"{where}: error: {message}{excerpt}")
