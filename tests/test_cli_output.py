"""What the CLI prints: aligned tables with units, the whole scenario in one line, signed extremes, contact loss."""

import dataclasses
import io
import json
import re

import numpy as np
import pytest
from cached_runs import cached_run

from vti.budget import LARGE_RUN_BYTES, check_budget
from vti.cli import main
from vti.compare_command import dynamic_metrics
from vti.model import preset, simulate
from vti.model.compare import Comparison, compare_results
from vti.model.cost import RunCost, estimate_cost
from vti.model.errors import ParameterError
from vti.output import run_text, scenario_line
from vti.progress import ProgressBar, wants_progress
from vti.tables import format_table


def _short():
    return cached_run("paper", (("run.travel_m", 2.0),))


def _columns_end_together(lines: list[str]) -> None:
    """Every right-aligned column ends at the same character in every line."""
    ends = [
        [i + 1 for i in range(len(line)) if line[i] != " " and (i + 1 == len(line) or line[i + 1] == " ")][-4:]
        for line in lines
    ]
    assert all(e == ends[0] for e in ends), lines


def test_the_formatter_aligns_every_column_under_its_header():
    text = format_table(["wheel", "1", "2 [kN]"], [["peak force [kN]", "1.5", "123.25"], ["min", "-10.0", "2"]])
    header, rule, *rows = text.splitlines()
    widths = [len(cell) for cell in rule.split("  ")]
    assert widths == [len("peak force [kN]"), len("-10.0"), len("123.25")]
    for line in [header, *rows]:
        assert line.index(line.split()[-1]) + len(line.split()[-1]) == sum(widths) + 2 * (len(widths) - 1)


def test_run_text_echoes_the_whole_scenario_and_aligns_the_wheel_table():
    res = _short()
    text = run_text(res.summary(), res.scenario)
    first, *rest = text.splitlines()
    for part in (
        "preset paper",
        "model 1",
        "k = 10",
        "ms (automatic)",
        "V = 36 km/h",
        "travel 2 m",
        "flat 1 mm on wheel 1 (haversine",
        "no roughness",
    ):
        assert part in first, (part, first)
    table = rest[: rest.index("")]
    _columns_end_together([table[0], *table[2:]])
    assert "most downward sleeper displacement [mm]" in text and "total time in flight" in text


def test_scenario_line_names_roughness_with_its_seed():
    scenario = _short().scenario.with_overrides({"roughness.profile": "fra4", "roughness.seed": 7, "flat.depth_m": 0})
    line = scenario_line(scenario)
    assert "roughness fra4 seed 7" in line and "no flat" in line


def test_sleeper_displacements_are_signed_like_the_rail():
    summary = _short().summary()
    sleepers = _short().sleeper_m
    assert summary["sleeper_displacement_min_m"] == sleepers.min() < 0  # the sleepers go down under the load
    assert summary["sleeper_displacement_upward_max_m"] == sleepers.max()
    assert summary["sleeper_displacement_max_m"] == np.abs(sleepers).max()  # the old key: a magnitude
    assert summary["rail_displacement_min_m"] < 0


def _with_force(force):
    res = _short()
    n = min(len(res.t_s), len(force))
    f = np.tile(np.full(n, 1e5)[:, None], (1, 4))
    f[:, : force.shape[1]] = force[:n]
    # the step extremes follow the new force (Result fills them from it when None)
    return dataclasses.replace(
        res, t_s=res.t_s[:n], contact_force_N=f, contact_force_step_max_N=None, contact_force_step_min_N=None
    )


def test_a_loss_seen_at_one_sample_has_a_start_before_its_end():
    force = np.full((50, 1), 1e4)
    force[20, 0] = -1e4  # symmetric dip: P crosses zero half a step either side
    res = _with_force(force)
    (interval,) = res.contact_loss_intervals()
    dt = res.t_s[1] - res.t_s[0]
    assert interval["t_start_s"] < res.t_s[20] < interval["t_end_s"]
    assert interval["duration_s"] == pytest.approx(dt) and res.contact_loss_time_s() == pytest.approx(dt)


def test_total_time_in_flight_counts_overlapping_wheels_once():
    force = np.full((60, 2), 1e4)
    force[10:20, 0] = -1e4
    force[15:30, 1] = -1e4  # overlaps wheel 1 over samples 15..19
    res = _with_force(force)
    dt = res.t_s[1] - res.t_s[0]
    durations = [i["duration_s"] for i in res.contact_loss_intervals()]
    assert durations == pytest.approx([10 * dt, 15 * dt])
    assert res.contact_loss_time_s() == pytest.approx(20 * dt)  # samples 10..29, crossings half a step out
    text = run_text(res.summary(), res.scenario)
    assert "loss of contact (P < 0) in 2 interval(s)" in text and "duration [ms]" in text


def test_no_contact_loss_is_null_in_json_and_none_in_text(capsys):
    assert main(["run", "--preset", "paper", "--travel-m", "1", "--flat-depth-mm", "0", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["contact_loss"] is False and summary["contact_loss_time_s"] is None
    assert re.search(r"total time in flight.*\[ms\] +none", run_text(summary, _short().scenario))


def test_static_total_weight_is_vehicle_plus_track_and_the_wheels_carry_the_vehicle(capsys):
    assert main(["static", "--preset", "paper", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["vehicle_weight_N"] + s["track_weight_N"] == pytest.approx(s["total_weight_N"], rel=1e-12)
    assert sum(s["contact_force_N"]) == pytest.approx(s["vehicle_weight_N"], rel=1e-9)  # equilibrium of the vehicle
    assert s["sleeper_displacement_min_m"] < 0
    assert main(["static", "--preset", "paper"]) == 0
    text = capsys.readouterr().out
    assert "track's own weight" in text and "vehicle weight [kN]" in text and "total weight, vehicle + track" in text


def test_dynamic_scores_ignore_a_constant_offset_that_the_raw_scores_see():
    res = _short()
    shifted = dataclasses.replace(res, vehicle=res.vehicle + 1e-3, rail_under_wheels_m=res.rail_under_wheels_m - 1e-4)
    comparison = Comparison(res.scenario, {1: res, 2: shifted}, 2, {1: compare_results(res, shifted)}, {})
    dynamic = dynamic_metrics(comparison)
    for name in ("y_c", "y_b1", "rail_under_w1"):
        assert comparison.metrics[name]["nrms"] > 1e-3
        assert dynamic[name]["nrms"] == pytest.approx(0, abs=1e-12)


def test_compare_names_its_reference_and_explains_each_metric(capsys, tmp_path):
    report = tmp_path / "r.html"
    assert main(["compare", "--preset", "paper", "--travel-m", "1", "--report", str(report)]) == 0
    out = capsys.readouterr().out
    assert "scored against the reference Model 2 (rigid contact)" in out
    for word in ("sg_magnitude", "sg_phase", "sg_combined", "nrms", "dynamic"):
        assert f"  {word} " in out
    assert "C dynamic" in out.splitlines()[2] and report.stat().st_size > 1000


def test_a_run_over_a_minute_or_a_gigabyte_needs_yes_and_max_steps_caps_it():
    big = RunCost(
        n_steps=10**6, dt_s=1e-6, n_rail_coords=22, n_sleepers=150, history_bytes=2 * LARGE_RUN_BYTES, seconds=5.0
    )
    with pytest.raises(ParameterError, match="1000000 time steps.*pass --yes"):
        check_budget(big, "", yes=False, max_steps=None)
    check_budget(big, "", yes=True, max_steps=None)
    check_budget(big, "", yes=False, max_steps=None, ask=lambda prompt: True)
    with pytest.raises(ParameterError, match="--max-steps = 999 is invalid"):
        check_budget(big, "", yes=True, max_steps=999)


def test_the_progress_bar_shows_steps_and_time_left():
    stream = io.StringIO()
    with ProgressBar("solving", file=stream, mininterval_s=0) as bar:
        for done in (0, 250, 500, 1000):
            bar(done, 1000)
    text = stream.getvalue()
    assert "500/1000 steps" in text and "left]" in text and "1000/1000" in text
    assert not wants_progress(100.0, False, 2.0, stream) and wants_progress(0.1, True, 2.0, stream)


def test_run_with_progress_hands_a_callback_to_the_solver(capsys, monkeypatch):
    seen = []

    def fake_simulate(scenario, progress=None):
        seen.append(progress)
        progress(5, 10)
        progress(10, 10)
        return _short()

    monkeypatch.setattr("vti.cli.simulate", fake_simulate)
    assert main(["run", "--preset", "paper", "--travel-m", "2", "--progress", "--json"]) == 0
    assert isinstance(seen[0], ProgressBar) and "10/10 steps" in capsys.readouterr().err


def test_the_cost_counts_the_time_steps_a_run_takes_and_max_steps_caps_those():
    """With substeps over the impacts and long steps elsewhere a run takes other than one step per
    record row: the estimate counts the steps the run takes (its `time_steps_taken`), and --max-steps
    refuses on those."""
    scenario = preset("converged", {"run.model": "hertz", "run.travel_m": 5.0})
    cost = estimate_cost(scenario)
    taken = simulate(scenario).summary()["time_steps_taken"]
    assert cost.time_steps == taken and taken > 1.2 * cost.n_steps
    assert f"{taken} time steps over {cost.n_steps} record rows" in cost.describe()
    check_budget(cost, "", yes=False, max_steps=taken)
    with pytest.raises(ParameterError, match=f"--max-steps = {cost.n_steps} is invalid: expected at least the {taken}"):
        check_budget(cost, "", yes=False, max_steps=cost.n_steps)
