"""Design points → tasks: each scenario built from the fixed options plus its varied values, hashed from its
canonical JSON, given its own roughness seed, and costed before anything runs.

The hash is that of the scenario itself (not of the design's order), so it identifies a row across runs
and `--resume`; the seed comes from the sweep's seed and that hash, so every engine, order and batch size
gives each scenario the same random roughness.
"""

from __future__ import annotations

import argparse
import hashlib
import json
from dataclasses import dataclass

import numpy as np

from vti.model import bands
from vti.model.cost import estimate_cost
from vti.model.errors import ParameterError
from vti.model.parameters import Scenario
from vti.model.timestep import checked_time_step

from .spec import Factor

SEED_NAMES = ("seed", "roughness.seed")  # varying these gives the seeds explicitly
SCENARIO_OVERHEAD_S = 0.005  # building the system, the static start and the summary, beside the time steps
INPUT_PREFIX = "input."  # input columns are "input.<NAME>", apart from the summary's keys of the same name


@dataclass(frozen=True)
class Task:
    """One scenario to run; `scenario` is None when its inputs are invalid (then `error` says why)."""

    index: int
    scenario_hash: str
    inputs: dict
    scenario: Scenario | None
    roughness_seed: int | None
    cost_s: float
    error: str = ""
    ground: bool = False  # also the force-density levels of `vti ground` (`engine.ground_columns`)


def scenario_hash(scenario: Scenario) -> str:
    return hashlib.sha256(scenario.to_json().encode()).hexdigest()[:16]


def derived_seed(sweep_seed: int, hash_hex: str) -> int:
    """A roughness seed in [0, 2^32) from the sweep's seed and the scenario's hash (numpy SeedSequence)."""
    return int(np.random.SeedSequence([sweep_seed, int(hash_hex, 16)]).generate_state(1, np.uint32)[0])


def _namespace(base_args: argparse.Namespace, point: dict, factors: list[Factor]) -> argparse.Namespace:
    args = argparse.Namespace(**vars(base_args))
    args.set = list(base_args.set)
    for factor in factors:
        value = point[factor.name.name]
        if factor.name.dest is None:
            args.set.append(f"{factor.name.name}={value}")
        else:
            setattr(args, factor.name.dest, value)
    return args


def _scenario_builder(base_args, factors: list[Factor], scenario_from_args):
    """`point → scenario_from_args(options with the point's values)`, the options' part computed once per
    distinct value of the varied CLI options and the varied dotted names applied on top: the same scenario,
    since `--set` names are applied after the options, except foundation fields, which the stiffness factors
    scale afterwards (those keep the full path)."""
    options = [f for f in factors if f.name.dest is not None]
    dotted = [f for f in factors if f.name.dest is None]
    if any(f.name.name.startswith("foundation.") for f in dotted):
        return lambda point: scenario_from_args(_namespace(base_args, point, factors))
    cache: dict[tuple, object] = {}

    def build(point: dict):
        key = tuple(point[f.name.name] for f in options)
        if key not in cache:
            try:
                cache[key] = scenario_from_args(_namespace(base_args, point, options))
            except ParameterError as error:
                cache[key] = error
        base = cache[key]
        if isinstance(base, ParameterError):
            raise base
        return base.with_overrides({f.name.name: str(point[f.name.name]) for f in dotted}) if dotted else base

    return build


def base_row(task: Task) -> dict:
    """The columns every row has, whether its scenario ran or not."""
    row = {INPUT_PREFIX + name: value for name, value in task.inputs.items()}
    row.update(scenario_index=task.index, scenario_hash=task.scenario_hash, roughness_seed=task.roughness_seed)
    return row


def build_tasks(
    points: list[dict], factors: list[Factor], base_args, scenario_from_args, sweep_seed: int, ground: bool = False
) -> tuple[list[Task], list[str]]:
    """The distinct tasks of the design (first occurrence kept) and every point's hash, in design order.
    With `ground`, a scenario whose time step cannot resolve the top 1/3-octave band is an invalid input,
    as `vti ground` refuses it before running."""
    seeds_given = any(f.name.name in SEED_NAMES for f in factors)
    fixed_json = scenario_from_args(base_args).to_json()
    build = _scenario_builder(base_args, factors, scenario_from_args)
    tasks: dict[str, Task] = {}
    hashes = []
    costs: dict[str, float] = {}  # by the scenario without its roughness seed, which the cost does not depend on
    for index, point in enumerate(points):
        try:
            scenario = build(point)
            hash_hex = scenario_hash(scenario)
            seed = scenario.roughness.seed if seeds_given else derived_seed(sweep_seed, hash_hex)
            scenario = scenario.with_overrides({"roughness.seed": seed})
            if ground:
                bands.check_sampling(checked_time_step(scenario))
            unseeded = scenario.with_overrides({"roughness.seed": 0})
            key = unseeded.to_json()
            if key not in costs:
                costs[key] = estimate_cost(unseeded).seconds + SCENARIO_OVERHEAD_S
            cost_s = costs[key]
            task = Task(index, hash_hex, point, scenario, seed, cost_s, ground=ground)
        except ParameterError as error:
            key = json.dumps({"fixed": fixed_json, "vary": point}, sort_keys=True)
            hash_hex = hashlib.sha256(key.encode()).hexdigest()[:16]
            task = Task(index, hash_hex, point, None, None, 0.0, error=str(error))
        hashes.append(task.scenario_hash)
        tasks.setdefault(task.scenario_hash, task)
    return list(tasks.values()), hashes
