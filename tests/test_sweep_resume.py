"""An interrupted sweep keeps its finished batches; `--resume` runs only the missing scenarios and ends
with the table an uninterrupted sweep writes (CSV appended line by line, parquet as part files)."""

import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
import pytest
from sweep_helpers import QUICK, CountingRuns, table_rows

from vti.cli import main
from vti.sweep import engine


def _read(path):
    return pa_csv.read_csv(path) if path.suffix == ".csv" else pq.read_table(path)


def _sweep(out, *extra):
    return main(["sweep", *QUICK, "--workers", "1", "--batch-s", "0.012", "--out", str(out), *extra])


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_resume_runs_only_the_missing_scenarios_and_ends_with_the_uninterrupted_table(
    tmp_path, monkeypatch, capsys, suffix
):
    reference = tmp_path / f"reference{suffix}"
    assert _sweep(reference) == 0
    out = tmp_path / f"interrupted{suffix}"
    interrupted = CountingRuns(monkeypatch, stop_at=9)
    assert _sweep(out) == 130
    assert "--resume" in capsys.readouterr().err
    monkeypatch.undo()
    if suffix == ".csv":
        kept = _read(out).num_rows
        with out.open("r+b") as f:  # an interruption in the middle of the last write: half a line
            f.truncate(out.stat().st_size - 40)
        kept -= 1
    else:
        kept = sum(pq.read_table(p).num_rows for p in (tmp_path / "interrupted.parquet.parts").glob("*.parquet"))
    assert 0 < kept < interrupted.count
    assert _sweep(out) == 2  # an existing table is never overwritten without --resume
    resumed = CountingRuns(monkeypatch)
    assert _sweep(out, "--resume") == 0
    assert resumed.count == 20 - kept
    assert table_rows(_read(out)) == table_rows(_read(reference))
    assert _read(out).column_names == _read(reference).column_names
    resumed.count = 0
    assert _sweep(out, "--resume") == 0 and resumed.count == 0


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_resume_with_more_points_runs_only_the_new_ones_and_keeps_design_order(tmp_path, monkeypatch, suffix):
    out = tmp_path / f"t{suffix}"
    base = ["sweep", "--preset", "paper", "--travel-m", "1", "--workers", "1", "--out", str(out)]
    assert main([*base, "--vary", "speed_kmh=20,40"]) == 0
    first = {row["scenario_hash"]: row for row in _read(out).to_pylist()}
    runs = CountingRuns(monkeypatch)
    assert main([*base, "--vary", "speed_kmh=10,20,30,40", "--resume"]) == 0
    assert runs.count == 2
    table = _read(out).to_pylist()
    assert [row["input.speed_kmh"] for row in table] == [10.0, 20.0, 30.0, 40.0]
    assert [row["scenario_index"] for row in table] == [0, 1, 2, 3]
    for row in table:
        if row["scenario_hash"] in first:
            assert row["contact_force_peak_N_w1"] == first[row["scenario_hash"]]["contact_force_peak_N_w1"]


def test_batches_the_engine_loses_are_left_out_and_rerun_by_resume(tmp_path, monkeypatch, capsys):
    out = tmp_path / "t.csv"
    argv = ["sweep", "--preset", "paper", "--travel-m", "1", "--workers", "1", "--batch-s", "1e-9"]
    argv += ["--vary", "speed_kmh=20,40,60", "--out", str(out)]
    real = engine.run_batch

    def losing_the_40_kmh_batch(tasks):
        if any(task.inputs["speed_kmh"] == 40.0 for task in tasks):
            raise RuntimeError("worker lost")
        return real(tasks)

    monkeypatch.setattr(engine, "run_batch", losing_the_40_kmh_batch)
    assert main(argv) == 1
    assert "1 scenarios were not run (RuntimeError: worker lost)" in capsys.readouterr().err
    assert [row["input.speed_kmh"] for row in _read(out).to_pylist()] == [20.0, 60.0]
    monkeypatch.undo()
    runs = CountingRuns(monkeypatch)
    assert main([*argv, "--resume"]) == 0 and runs.count == 1
    assert [row["input.speed_kmh"] for row in _read(out).to_pylist()] == [20.0, 40.0, 60.0]
