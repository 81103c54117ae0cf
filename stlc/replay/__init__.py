"""`stlc replay`: both levels of the paper's controller over an operating day (docs/replay.md).

    DAY.toml --day--> DayFile --run.prepare--> Inputs (spec, plant, conditions, events, policies)
    policy.attempts: when each policy re-schedules   run.run_replay: compiles and events as Dask tasks
    tables / summary / plot: the Parquet tables, the side-by-side summary, the figures

`stlc.replay.tasks` is the one adapter to the pipeline (compile, verify) and to the plant's
operating points. Dask, pyarrow and matplotlib are imported only when a replay runs.
"""
