"""`vti sweep --ground`: every row also carries `vti ground`'s 1/3-octave force-density levels of its own
scenario, in CSV and parquet, with the same determinism, failure rows and `--resume` as the other columns."""

import json

import pyarrow.csv as pa_csv
import pyarrow.parquet as pq
import pytest
from sweep_helpers import QUICK, CountingRuns, sweep_args, table_rows, without_wall_times

from vti.cli import main
from vti.model import bands
from vti.sweep import engine
from vti.sweep.executors import open_executor
from vti.sweep.run import plan_sweep

FIXED = ["--preset", "paper", "--travel-m", "6", "--roughness", "fra5", "--flat-first-impact-m", "0.5"]
BAND_COLUMNS = [f"force_density_level_dB_{c:g}Hz" for c in bands.nominal_centres_Hz(bands.DEFAULT_BAND_INDICES)]
GROUND_COLUMNS = [*BAND_COLUMNS, "force_density_level_overall_dB"]


def _read(path):
    return pa_csv.read_csv(path) if path.suffix == ".csv" else pq.read_table(path)


def _ground_json(capsys, *options):
    capsys.readouterr()
    assert main(["ground", *options, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_the_ground_columns_are_one_per_band_from_3_15_to_315_hz_and_the_overall_level():
    assert engine.ground_column_names() == GROUND_COLUMNS
    assert BAND_COLUMNS[0] == "force_density_level_dB_3.15Hz" and BAND_COLUMNS[-1] == "force_density_level_dB_315Hz"
    assert len(BAND_COLUMNS) == 21 and "force_density_level_dB_12.5Hz" in BAND_COLUMNS


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_each_row_has_the_band_levels_vti_ground_gives_for_its_scenario(tmp_path, capsys, suffix):
    out = tmp_path / f"t{suffix}"
    vary = ["--vary", "speed_kmh=40,120", "--vary", "flat_depth_mm=0.5,2"]
    assert main(["sweep", *FIXED, *vary, "--ground", "--workers", "1", "--out", str(out)]) == 0
    rows = _read(out).to_pylist()
    assert len(rows) == 4 and all(row["error"] in ("", None) for row in rows)
    for row in rows:
        expected = _ground_json(
            capsys,
            *FIXED,
            "--speed-kmh",
            str(row["input.speed_kmh"]),
            "--flat-depth-mm",
            str(row["input.flat_depth_mm"]),
            "--seed",
            str(row["roughness_seed"]),
        )
        assert expected["band_nominal_Hz"] == [float(name.split("_")[-1][:-2]) for name in BAND_COLUMNS]
        assert [row[name] for name in BAND_COLUMNS] == pytest.approx(expected["force_density_level_dB"], rel=1e-9)
        assert row["force_density_level_overall_dB"] == pytest.approx(expected["force_density_level_overall_dB"])
    # the levels follow the scenario: a deeper flat and a faster pass put more force into the ground
    level = {(r["input.speed_kmh"], r["input.flat_depth_mm"]): r["force_density_level_overall_dB"] for r in rows}
    assert level[(40.0, 2.0)] > level[(40.0, 0.5)] and level[(120.0, 2.0)] > level[(40.0, 2.0)]


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_failing_scenarios_are_rows_with_their_error_and_empty_levels_in_every_ground_column(tmp_path, capsys, suffix):
    out = tmp_path / f"t{suffix}"
    # at 10 km/h dt = 2 ms resolves the sleeper bays (a valid run) but not the 315 Hz band: an invalid input
    # for the levels, as `vti ground` refuses it; 500 mm is deeper than the wheel radius allows
    vary = ["--vary", "dt_s=0.0005,0.002", "--vary", "flat_depth_mm=0,500"]
    argv = ["sweep", "--preset", "paper", "--speed-kmh", "10", "--travel-m", "1", *vary, "--ground"]
    assert main([*argv, "--workers", "1", "--out", str(out)]) == 0
    assert "3 with an error" in capsys.readouterr().out
    table = _read(out)
    assert set(GROUND_COLUMNS) <= set(table.column_names)
    by_case = {(r["input.dt_s"], r["input.flat_depth_mm"]): r for r in table.to_pylist()}
    good = by_case[(0.0005, 0.0)]
    assert good["error"] in ("", None)
    assert all(isinstance(good[name], float) for name in GROUND_COLUMNS)
    assert "run.dt_s = 0.002 is invalid" in by_case[(0.002, 0.0)]["error"]
    assert "354.8 Hz" in by_case[(0.002, 0.0)]["error"]  # the 315 Hz band's upper edge
    for dt_s in (0.0005, 0.002):
        assert "--flat-depth-mm = 500.0 is invalid" in by_case[(dt_s, 500.0)]["error"]
    for case, row in by_case.items():
        if case != (0.0005, 0.0):
            assert all(row[name] is None for name in GROUND_COLUMNS)


def test_local_processes_give_the_serial_ground_levels_in_another_order():
    tasks = plan_sweep(sweep_args("--ground", "--out", "unused.csv")).tasks[:6]
    assert all(task.ground for task in tasks)
    serial = [engine.run_task(task) for task in tasks]
    assert all(set(GROUND_COLUMNS) <= set(row) for row in serial)
    rows = []
    with open_executor(2) as (executor, slots, _):
        engine.run_batches(engine.pack(tasks[::-1], 0.01), executor, slots, rows.extend, pytest.fail)
    assert without_wall_times(rows) == without_wall_times(serial)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_resume_keeps_the_ground_columns_and_refuses_a_change_of_ground(tmp_path, monkeypatch, capsys, suffix):
    def sweep(out, *extra):
        return main(["sweep", *QUICK, "--workers", "1", "--batch-s", "0.012", "--out", str(out), *extra])

    reference = tmp_path / f"reference{suffix}"
    assert sweep(reference, "--ground") == 0
    out = tmp_path / f"interrupted{suffix}"
    CountingRuns(monkeypatch, stop_at=9)
    assert sweep(out, "--ground") == 130
    monkeypatch.undo()
    capsys.readouterr()
    assert sweep(out, "--resume") == 2  # the rows so far have the levels: the rest must too
    err = capsys.readouterr().err.strip()
    assert err.startswith("vti: error: --ground = absent is invalid: expected --ground") and "\n" not in err
    resumed = CountingRuns(monkeypatch)
    assert sweep(out, "--resume", "--ground") == 0
    assert 0 < resumed.count < 20
    assert table_rows(_read(out)) == table_rows(_read(reference))
    assert _read(out).column_names == _read(reference).column_names
    plain = tmp_path / f"plain{suffix}"
    assert sweep(plain) == 0
    assert not any(name.startswith("force_density_level") for name in _read(plain).column_names)
    assert sweep(plain, "--resume", "--ground") == 2
    assert "--ground = given is invalid: expected no --ground" in capsys.readouterr().err
