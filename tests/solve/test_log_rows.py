"""Progress rows read from the solvers' logs: the time, the incumbent and the bound."""

from __future__ import annotations

import pytest

from stlc.solve.base import Progress
from stlc.solve.mathopt import parse_log_row

SCIP_HEADER = (" time | node  | left  |LP iter|LP it/n|mem/heur|mdpt |vars |cons |rows |cuts |sepa|confs|strbr|"
               "  dualbound   | primalbound  |  gap   | compl. ")


def scip_row(first: str) -> str:
    """A SCIP row (copied from a case 3 log) with its first column replaced."""
    return (f"{first}|  3001 |  1200 |   909 |     - |    43M |   0 | 419 | 432 | 451 |  19 |  2 |   0 |   0 |"
            " 1.623884e+02 | 1.900000e+02 |  17.00%| unknown")


@pytest.mark.parametrize(("first", "seconds"), [
    ("  0.4s", 0.4), ("r 0.4s", 0.4), ("i99.0s", 99.0), (" 14.9s", 14.9),
    # Past 99.9 s SCIP drops the decimal, then counts minutes and hours. The letter slot was
    # read as "\S?", which ate the first digit of any time from 10 s: 14.9 s came out as 4.9 s,
    # 100 s as 0 s.
    ("  100s", 100.0), (" 1234s", 1234.0), ("* 100s", 100.0), ("  167m", 167 * 60.0), ("  2.5h", 9000.0),
])
def test_scip_rows(first: str, seconds: float) -> None:
    assert parse_log_row("scip", scip_row(first)) == Progress(seconds, 190.0, pytest.approx(162.3884))


def test_scip_rows_without_bounds_and_other_lines() -> None:
    row = ("i 0.1s|     1 |     0 |     0 |     - |  oneopt|   0 | 419 | 432 | 432 |   0 |  0 |   0 |   0 |"
           "      --      | 4.146000e+03 |    Inf | unknown")
    assert parse_log_row("scip", row) == Progress(0.1, 4146.0, None)
    assert parse_log_row("scip", SCIP_HEADER) is None
    assert parse_log_row("scip", "SCIP Status        : solving was interrupted [time limit reached]") is None


def test_highs_rows() -> None:
    row = " C       0       0         0   0.00%   99.12169609     130               23.75%      220     17      0       289     0.2s"
    assert parse_log_row("highs", row) == Progress(0.2, 130.0, pytest.approx(99.12169609))
    first = " u       0       0         0   0.00%   -inf            4380               Large        0      0      0         0     0.0s"
    assert parse_log_row("highs", first) == Progress(0.0, 4380.0, None)
    late = "        1204     310        97  38.52%   162.41          190               14.51%     5021    211    180    912345  1234.5s"
    assert parse_log_row("highs", late) == Progress(1234.5, 190.0, pytest.approx(162.41))
    assert parse_log_row("highs", "Solving report") is None
