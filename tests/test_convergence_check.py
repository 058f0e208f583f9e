"""The accuracy a run reports: its a-priori error, and `--check-convergence` measuring the real one."""

import json

import numpy as np
import pytest

from vti.cli import main
from vti.model import integrate, preset, simulate
from vti.model.convergence import check_convergence


def test_default_summary_states_dt_k_and_an_a_priori_error():
    summary = simulate(preset("paper", {"run.travel_m": 1.0})).summary()
    assert summary["n_harmonics"] == 10 and summary["dt_s"] > 0
    error = summary["estimated_error"]
    assert error["method"].startswith("a priori") and 0 < error["relative"] < 0.1
    assert error["time_scale"]


@pytest.mark.parametrize("model", [1, 2, "hertz"])
def test_the_flat_passage_is_judged_at_the_step_that_takes_it(model):
    """On the converged preset every law takes the flat's passage on impact substeps: the a-priori
    error judges the passage at that step, not at the record's (7 steps per passage, 6.7 %), and the
    figure stated is the worst of every step's, named by its time scale."""
    from vti.model.parameters import flat_chord_length_m
    from vti.model.timestep import FLAT_PASSAGE

    s = preset("converged", {"run.model": model, "run.travel_m": 3.0})
    result = simulate(s)
    error = result.summary()["estimated_error"]
    passage_s = flat_chord_length_m(s.flat.depth_m, s.vehicle.wheel_radius_m) / s.run.speed_m_s
    impact_dt = result.info["impact_dt_s"]
    assert impact_dt < result.dt_s and error["impact"]["time_scale"] == FLAT_PASSAGE
    assert error["impact"]["relative"] == pytest.approx((2 * np.pi * impact_dt / passage_s) ** 2 / 12)
    parts = [error[name] for name in ("impact", "long_steps", "ring_down") if name in error]
    assert error["relative"] >= max(part["relative"] for part in parts)
    assert error["relative"] < 0.01 and error["time_scale"] != FLAT_PASSAGE
    paper = simulate(preset("paper", {"run.model": model, "run.travel_m": 3.0})).summary()["estimated_error"]
    if "impact" not in paper:  # no substeps (Model 1 on the paper's k = 10): the record step takes the passage
        assert paper["time_scale"] == FLAT_PASSAGE and paper["relative"] > 0.05


def test_refining_dt_moves_the_extremes_less_than_the_coarse_step_does():
    """The check measures: halving every step changes the peak by what the check reports, and halving
    them again by less (second-order convergence of the average-acceleration rule)."""
    s = preset("paper", {"run.travel_m": 3.0})
    runs = [integrate(s, refine=refine) for refine in (1, 2, 4)]
    static = float(np.mean(runs[0].static_contact_force_N))
    peaks = [float(r.contact_force_peak_N().max()) for r in runs]
    first = check_convergence(s, runs[0])["half_dt"]["peak_force_difference"]
    assert first == pytest.approx((peaks[1] - peaks[0]) / static, rel=1e-9)
    assert runs[1].dt_s == pytest.approx(runs[0].dt_s / 2)
    assert abs(peaks[2] - peaks[1]) < abs(peaks[1] - peaks[0])


def test_check_convergence_flag_reports_both_reruns(capsys):
    assert main(["run", "--preset", "paper", "--travel-m", "1", "--check-convergence", "--json"]) == 0
    error = json.loads(capsys.readouterr().out)["estimated_error"]
    assert error["half_dt"]["n_harmonics"] == 10 and error["double_k"]["n_harmonics"] == 20
    assert error["within_target"] is False and any("k = 10 below" in limit for limit in error["limits"])
    assert error["relative"] == pytest.approx(
        max(
            abs(error[n][k]) for n in ("half_dt", "double_k") for k in ("peak_force_difference", "min_force_difference")
        )
    )


@pytest.mark.slow
@pytest.mark.parametrize("speed_kmh", [100.0, 200.0])
def test_rigid_edge_estimate_bounds_the_minimum_moving_with_k(speed_kmh):
    """Model 2's minimum at the flat's edges settles slowly in k: from k = 300 to 600 it moves by
    about 1 % of the static load at 100 km/h and 6 % at 200 km/h (two passages of a 1 mm flat). The
    a-priori `rigid_edges` figure, its distance from k → ∞, must be larger than that move (the
    distance is more) and not more than 2.5 times it."""
    s = preset("converged", {"run.model": 2, "run.speed_kmh": speed_kmh, "run.travel_m": 5.0})
    coarse, fine = integrate(s), integrate(s.with_overrides({"rail.n_harmonics": 600}))
    static = float(np.mean(coarse.static_contact_force_N))
    moved = abs(fine.contact_force_lowest_N().min() - coarse.contact_force_lowest_N().min()) / static
    estimate = coarse.summary()["estimated_error"]["rigid_edges"]["relative"]
    assert moved > 0.005 and moved < estimate < 2.5 * moved


def test_the_rigid_edge_estimate_names_the_least_k_that_meets_the_target(capsys):
    """Model 2 at 200 km/h: the k the estimate names is the least at which it is within 0.5 % of the
    static load (it falls as 1/k²), and the run's text says so beside the figure."""
    from vti.model.convergence import ACCURACY_TARGET, rigid_edge_k_for

    s = preset("converged", {"run.model": 2, "run.speed_kmh": 200.0, "run.travel_m": 0.5})
    edges = simulate(s).summary()["estimated_error"]["rigid_edges"]
    needed = edges["n_harmonics_for_target"]
    assert edges["target_relative"] == ACCURACY_TARGET and edges["relative"] > ACCURACY_TARGET
    assert needed > 1000
    assert rigid_edge_k_for(s.with_overrides({"rail.n_harmonics": needed}), ACCURACY_TARGET) == needed
    assert rigid_edge_k_for(s.with_overrides({"rail.n_harmonics": needed - 1}), ACCURACY_TARGET) == needed
    slow = preset("converged", {"run.model": 2, "run.speed_kmh": 36.0})
    assert rigid_edge_k_for(slow, ACCURACY_TARGET) == slow.rail.n_harmonics  # already within
    assert main(["run", "--model", "2", "--speed-kmh", "200", "--travel-m", "0.5"]) == 0
    assert f"(k ≥ {needed} for 0.5 %)" in capsys.readouterr().out


def test_a_result_claims_the_accuracy_target_only_where_the_defaults_are_tested(capsys):
    """The automatic step, the converged k, a speed the accuracy tests reach and (Model 2) flat edges
    within the target: only then does a result say it is within 0.5 % of its converged answer. Each
    departure is named by the option that causes it, in the JSON and in the text."""
    from vti.model.convergence import TESTED_SPEED_MAX_KMH, accuracy_limits

    def limits(name="converged", **overrides):
        return accuracy_limits(preset(name, {"run.travel_m": 0.5, **overrides}))

    assert limits() == [] and limits(**{"run.model": 1}) == [] and limits(**{"run.model": 2}) == []
    assert limits(**{"run.speed_kmh": TESTED_SPEED_MAX_KMH}) == []
    (paper,) = limits("paper")
    assert "k = 10" in paper and "rail.n_harmonics" in paper
    (given,) = limits(**{"run.dt_s": 1e-4})
    assert "run.dt_s" in given
    (fast,) = limits(**{"run.speed_kmh": TESTED_SPEED_MAX_KMH + 50})
    assert "run.speed_kmh" in fast
    (edges,) = limits(**{"run.model": 2, "run.speed_kmh": 200.0})
    assert "rail.n_harmonics ≥ 1264" in edges
    summary = simulate(preset("converged", {"run.travel_m": 0.5})).summary()["estimated_error"]
    assert summary["within_target"] is True and summary["limits"] == [] and summary["target_relative"] == 0.005
    assert main(["run", "--preset", "paper", "--travel-m", "0.5"]) == 0
    text = capsys.readouterr().out
    assert "accuracy: not known to be within 0.5 %" in text and "k = 10 below 2l/l_s = 300" in text
