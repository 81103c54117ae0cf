"""`stlc sweep`: one spec over many operating points, each point a task, results as Parquet.

    sweep file --file--> SweepFile --point--> one row per point --store--> RESULTS_DIR/part-*.parquet
                                     run: the points as Dask tasks, streamed to the store

`stlc.sweep.point` is the one adapter from a point to the compile/verify pipeline.
Dask and pyarrow are imported only when a sweep runs or its results are read.
"""

from stlc.sweep.file import Axis, Options, SweepError, SweepFile, load_sweep, loads_sweep, point_key
from stlc.sweep.point import PointTask, evaluate_point

__all__ = ["Axis", "Options", "PointTask", "SweepError", "SweepFile", "evaluate_point", "load_sweep", "loads_sweep",
           "point_key"]
