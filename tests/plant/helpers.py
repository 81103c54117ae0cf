"""Plant texts shared by the plant tests (small, valid; tests break them one key at a time)."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MICROGRID = ROOT / "plants" / "microgrid.toml"
LINEAR = ROOT / "plants" / "linear_example.toml"

# A three-WTG microgrid with different WTGs, so that no entry of the AFR can hide behind a
# symmetric one; the values are arbitrary but plausible.
THREE_WTG = """
kind = "microgrid"
name = "three"
f_nominal = 50.0

[dg]
base = 4.0
H = 3.0
tau_d = 0.2
tau_g = 0.4
droop = 0.04

[[wtg]]
name = "a"
base = 1.5
support = -0.05
[wtg.reduced]
A = -0.3
B = 2.0
C = 0.4
D = -2.0

[[wtg]]
name = "b"
base = 0.8
support = -0.08
[wtg.reduced]
A = -0.5
B = 1.0
C = 0.7
D = -1.5

[[wtg]]
name = "c"
base = 1.5
support = -0.05
[wtg.reduced]
A = -0.3
B = 2.0
C = 0.4
D = -2.0

[contingency]
load_step = 0.9

[schedule]
ts = 0.05
horizon = 3.0
"""
