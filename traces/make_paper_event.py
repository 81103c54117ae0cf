"""Regenerate traces/paper_event.cfg + .dat: a disturbance record of the paper's event, as a
recorder would write it (IEEE C37.111-1999 COMTRADE, ASCII).

    PYTHONPATH=. python3 traces/make_paper_event.py          # from the repository root

stlc compiles the cheapest schedule for specs/paper.stl on plants/microgrid.toml (the paper's
case 2, HiGHS), replays it on the nonlinear microgrid (the 0.7 MW load step at t = 0) and
writes 4.5 s of it at 200 samples/s: the absolute frequency FREQ in Hz (60 + df), each WTG's
rotor speed deviation in pu, and each WTG's support mode as a status channel. Monitor it with

    stlc monitor specs/paper.stl traces/paper_event.cfg --signal df=FREQ --nominal df=60 \\
        --signal wtg1.dwr=WTG1-DWR --signal wtg2.dwr=WTG2-DWR
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from stlc.compiler import compile_schedule
from stlc.dsl import load_spec
from stlc.monitor.readers import comtrade
from stlc.plant.load import load_plant
from stlc.simulate import make_model

ROOT = Path(__file__).resolve().parents[1]
RATE = 200  # samples per second: a 5 ms recorder step, on the nonlinear model's output grid


def main(out: Path = ROOT / "traces" / "paper_event.cfg") -> None:
    plant = load_plant(ROOT / "plants" / "microgrid.toml")
    spec = load_spec(ROOT / "specs" / "paper.stl", ts=plant.ts)
    result = compile_schedule(spec, plant)
    if result.schedule is None:
        sys.exit(f"no schedule: {result.status}")
    names = [u.name for u in plant.inputs]
    b = result.schedule.matrix(names)
    sim = make_model("nonlinear", plant).run(b, ts=plant.ts, trigger=plant.trigger_threshold)
    t = np.arange(int(round(sim.t[-1] * RATE)) + 1) / RATE
    # the fine grid holds the 5 ms points (and switching instants, where the right limit is kept)
    signal = {name: np.interp(t, sim.t, sim.signals[name]) for name in ("df", "wtg1.dwr", "wtg2.dwr")}
    k = np.clip(np.floor((t - sim.t_trigger) / plant.ts).astype(int), -1, b.shape[1] - 1)
    on = [(f"{name.upper().replace('.', '-')}", np.where(k >= 0, b[i, np.maximum(k, 0)], 0)) for i, name in enumerate(names)]
    comtrade.write(out, t, [("FREQ", "Hz", 60.0 + signal["df"]), ("WTG1-DWR", "pu", signal["wtg1.dwr"]),
                            ("WTG2-DWR", "pu", signal["wtg2.dwr"])], on,
                   station="stlc paper microgrid", device="nonlinear model", line_frequency=60.0,
                   trigger=f"01/01/2026,00:00:{sim.t_trigger:09.6f}")
    print(f"{out} and {out.with_suffix('.dat').name}: {t.size} samples at {RATE}/s, schedule cost "
          f"{result.schedule.objective:g}, trigger at {sim.t_trigger:.4f} s")


if __name__ == "__main__":
    main()
