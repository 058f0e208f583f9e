"""Shared pieces of the sweep tests: a quick 20-scenario sweep of the paper preset and table comparisons."""

from vti.cli import build_parser
from vti.sweep import engine

WALL_COLUMNS = ("wall_time_s", "scenario_wall_time_s")

# 1 m of travel keeps every run a few ms; the flat's first impact at 0.2 m and a generated roughness make
# the speed, the flat depth and each scenario's own seed show in the results
QUICK = [
    "--preset",
    "paper",
    "--travel-m",
    "1",
    "--flat-first-impact-m",
    "0.2",
    "--roughness",
    "fra5",
    "--vary",
    "speed_kmh=20:110:10",
    "--vary",
    "flat_depth_mm=0.5,2",
]


def sweep_args(*extra):
    return build_parser().parse_args(["sweep", *QUICK, *extra])


def without_wall_times(rows):
    """Rows keyed by scenario hash, the timing columns (which differ from run to run) left out."""
    return {row["scenario_hash"]: {k: v for k, v in row.items() if k not in WALL_COLUMNS} for row in rows}


def table_rows(table):
    return [{k: v for k, v in row.items() if k not in WALL_COLUMNS} for row in table.to_pylist()]


class CountingRuns:
    """Counts the scenarios run and raises KeyboardInterrupt (as Ctrl-C would) at run number `stop_at`."""

    def __init__(self, monkeypatch, stop_at=None):
        self.count, self.stop_at, self.real = 0, stop_at, engine.run_task
        monkeypatch.setattr(engine, "run_task", self)

    def __call__(self, task):
        self.count += 1
        if self.count == self.stop_at:
            raise KeyboardInterrupt
        return self.real(task)
