"""Track-support packages as data: sources, the rules their values follow, and `--package` on every command."""

import dataclasses
import math

import pytest

from vti.cli import build_parser, main, scenario_from_args
from vti.model import Foundation, preset
from vti.model.errors import ParameterError
from vti.model.packages import _raw, load_package, package_names, parse_package

RESILIENT_LAYER_FIELDS = {
    "usp": ("under_sleeper_pad_stiffness_N_m", "under_sleeper_pad_damping_N_s_m"),
    "ubm": ("under_ballast_mat_stiffness_N_m", "under_ballast_mat_damping_N_s_m"),
}
FOUNDATION_FIELDS = {f.name for f in dataclasses.fields(Foundation)}


def test_the_documented_packages_exist():
    assert {"ballasted", "soft-pads", "soft-subgrade", "stiff-subgrade", "usp", "ubm"} <= set(package_names())


@pytest.mark.parametrize("name", sorted(package_names()))
def test_every_value_of_a_package_has_a_source_and_is_a_valid_foundation(name):
    package = load_package(name)
    assert package.source and package.description
    assert set(package.sources) == set(package.foundation)
    assert all(len(text) > 10 for text in package.sources.values())
    Foundation(**package.foundation)


def test_the_default_package_is_the_papers_track():
    ballasted = load_package("ballasted")
    assert set(ballasted.foundation) == {name for name in FOUNDATION_FIELDS if not name.startswith("under_")}
    for name in ("paper", "converged"):
        assert ballasted.apply(preset(name)).foundation == preset(name).foundation


def test_soft_pads_keep_the_pad_loss_factor():
    base, soft = _raw("ballasted")["foundation"], load_package("soft-pads").foundation
    ratio = lambda f: f["pad_damping_N_s_m"] / f["pad_stiffness_N_m"]  # ωC/K ∝ C/K
    assert ratio(soft) == pytest.approx(ratio({k: v["value"] for k, v in base.items()}), rel=1e-12)
    assert soft["pad_stiffness_N_m"] < base["pad_stiffness_N_m"]["value"]


@pytest.mark.parametrize("name", ["soft-subgrade", "stiff-subgrade"])
def test_subgrade_damping_scales_with_the_root_of_its_stiffness(name):
    """The Lysmer-analog radiation damping the files cite: C ∝ √K at a fixed footprint and density."""
    base = load_package("ballasted").foundation
    changed = load_package(name).foundation
    k_ratio = changed["subgrade_stiffness_N_m"] / base["subgrade_stiffness_N_m"]
    c_ratio = changed["subgrade_damping_N_s_m"] / base["subgrade_damping_N_s_m"]
    assert c_ratio == pytest.approx(math.sqrt(k_ratio), rel=2e-3)
    assert (k_ratio < 1) == (name == "soft-subgrade")


@pytest.mark.parametrize(
    "name, bedding_N_m3, area_m2", [("usp", 0.15e9, 0.35), ("ubm", 0.03e9, 1.0)], ids=["usp", "ubm"]
)
def test_resilient_layers_follow_their_bedding_modulus_and_loss_factor(name, bedding_N_m3, area_m2):
    """K = c_stat · A and C = η K / (2π · 30 Hz) with η = 0.15, as each file's source states."""
    stiffness_name, damping_name = RESILIENT_LAYER_FIELDS[name]
    layer = _raw(name)["foundation"]
    stiffness, damping = layer[stiffness_name]["value"], layer[damping_name]["value"]
    assert stiffness == pytest.approx(bedding_N_m3 * area_m2, rel=1e-12)
    assert damping == pytest.approx(0.15 * stiffness / (2 * math.pi * 30), rel=1e-3)


@pytest.mark.parametrize("name", sorted(RESILIENT_LAYER_FIELDS))
def test_usp_and_ubm_set_their_resilient_layer_on_the_ballasted_track(name):
    package = load_package(name)
    ballasted = load_package("ballasted").foundation
    for field_name in RESILIENT_LAYER_FIELDS[name]:
        assert package.foundation[field_name] > 0
    assert {k: v for k, v in package.foundation.items() if k in ballasted} == ballasted


def test_the_loader_refuses_unknown_fields_and_values_without_a_source():
    with pytest.raises(ParameterError, match=r"foundation\.pad_stifness_N_m is not a parameter of this version"):
        parse_package("typo", {"foundation": {"pad_stifness_N_m": {"value": 1e8, "source": "x"}}})
    with pytest.raises(ParameterError, match=r"foundation\.pad_stiffness_N_m is invalid: expected \{ value"):
        parse_package("bare", {"foundation": {"pad_stiffness_N_m": 1e8}})
    with pytest.raises(ParameterError, match=r"foundation\.pad_stiffness_N_m = -1\.0 is invalid"):
        parse_package("negative", {"foundation": {"pad_stiffness_N_m": {"value": -1.0, "source": "x"}}})


def scenario(*argv):
    return scenario_from_args(build_parser().parse_args(list(argv)))[0]


@pytest.mark.parametrize("command", ["run", "static", "compare", "ground"])
def test_package_is_an_option_of_every_scenario_command(command):
    extra = ["--report", "x.html"] if command == "compare" else []
    chosen = scenario(command, "--preset", "paper", "--package", "soft-pads", *extra)
    assert chosen.foundation.pad_stiffness_N_m == 60e6
    assert chosen.rail.n_harmonics == 10  # the preset stays


def test_a_package_comes_after_the_preset_and_before_the_factor_options():
    soft = scenario("static", "--package", "soft-subgrade", "--subgrade-factor", "0.5")
    assert soft.foundation.subgrade_stiffness_N_m == pytest.approx(23.52e6 * 0.5)
    explicit = scenario("static", "--package", "soft-pads", "--set", "foundation.pad_stiffness_N_m=1e8")
    assert explicit.foundation.pad_stiffness_N_m == 1e8


def test_a_softer_subgrade_package_lets_the_rail_deflect_further(capsys):
    import json

    deflections = {}
    for name in ("stiff-subgrade", "ballasted", "soft-subgrade"):
        assert main(["static", "--preset", "paper", "--package", name, "--json"]) == 0
        deflections[name] = min(json.loads(capsys.readouterr().out)["rail_displacement_under_wheels_m"])
    assert deflections["stiff-subgrade"] > deflections["ballasted"] > deflections["soft-subgrade"]


@pytest.mark.parametrize("command", ["run", "static", "compare", "ground"])
def test_a_bad_package_name_lists_the_available_ones(capsys, tmp_path, command):
    extra = ["--report", str(tmp_path / "x.html")] if command == "compare" else []
    assert main([command, "--package", "gravel", "--preset", "paper", *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("vti: error: --package = 'gravel' is invalid: expected one of ballasted, ")
    assert all(name in err for name in package_names()) and "\n" not in err
