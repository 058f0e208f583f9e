"""The scenario options of the command line: one table from option to parameter and unit.

The same table adds the options to a parser, applies what the user typed to a scenario, and
restates a refused parameter in the option and unit the user typed (a refused ``run.speed_m_s``
given as ``--speed-kmh -5`` is reported as ``--speed-kmh = -5 … km/h``). Values are parsed
here, not by argparse, so that every bad value gets the one error format of `vti`.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
from dataclasses import dataclass

from vti.model.errors import ParameterError, range_text
from vti.model.packages import apply_package, package_names
from vti.model.parameters import MODEL_CHOICES, Scenario
from vti.model.presets import load_preset, preset_names
from vti.model.track import MAX_HANGING_GAP_MM, ZONE_FACTORS, HangingSleeper, Zone


@dataclass(frozen=True)
class Option:
    """One CLI option for one scenario field: typed value = SI value × `per_si`, in `unit`."""

    flag: str
    dotted: str  # the SI field it sets
    kind: str  # "float", "int", "choice", "str"
    unit: str
    help: str
    per_si: float = 1.0
    choices: tuple = ()
    alias: str | None = None  # derived dotted name `--set` also accepts in this unit
    dynamic: bool = True  # only for commands that integrate in time
    metavar: str | None = None


OPTIONS = (
    Option("--model", "run.model", "choice", "", "1: contact springs K_w; 2: rigid contact; hertz: nonlinear Hertz contact that can lose contact (default: the preset's)",
           choices=MODEL_CHOICES, dynamic=False, metavar="|".join(map(str, MODEL_CHOICES))),
    Option("--k", "rail.n_harmonics", "int", "", "rail interpolation degree k (2 + 2k rail coordinates) [-]",
           dynamic=False, metavar="K"),
    Option("--speed-kmh", "run.speed_m_s", "float", "km/h", "vehicle speed V [km/h] (default 36)",
           per_si=3.6, alias="run.speed_kmh", metavar="V"),
    Option("--flat-depth-mm", "flat.depth_m", "float", "mm", "wheel-flat depth d [mm] (0: none; preset: 1)",
           per_si=1000.0, alias="flat.depth_mm", metavar="D"),
    Option("--flat-wheel", "flat.wheel", "choice", "", "wheel carrying the flat, 1 = leading [-]",
           choices=(1, 2, 3, 4), metavar="1..4"),
    Option("--flat-first-impact-m", "flat.first_impact_m", "float", "m",
           "rolled distance s0 at the flat's first impact [m]", metavar="S0"),
    Option("--flat-shape", "flat.shape", "choice", "", "flat profile (default haversine)",
           choices=("haversine", "sharp"), metavar="haversine|sharp"),
    Option("--roughness", "roughness.profile", "str", "",
           "rail roughness: none, fra1..fra6, iso3095, or a CSV file of x [m], r [m] (at most 20 MB)",
           metavar="none|fra1..fra6|iso3095|FILE.csv"),
    Option("--seed", "roughness.seed", "int", "", "random seed of a generated roughness profile [-]", metavar="N"),
    Option("--travel-m", "run.travel_m", "float", "m", "distance the car body travels [m] (default 40)", metavar="L"),
    Option("--dt-s", "run.dt_s", "float", "s", "time step [s] (default: automatic from the excitation)", metavar="DT"),
)  # fmt: skip
FACTORS = ("foundation", "pad", "ballast", "subgrade", "shear")  # --<part>-factor → Foundation.scaled(<part>=…)
OTHER_NAMES = {"position_m": "--position-m", "skip_s": "--skip-s"}  # refused names of non-scenario options


def _attr(flag: str) -> str:
    return flag.lstrip("-").replace("-", "_")


def add_scenario_options(parser: argparse.ArgumentParser, dynamic: bool = True) -> None:
    g = parser.add_argument_group("scenario")
    g.add_argument(
        "--preset",
        default="converged",
        metavar="paper|converged",
        help=f"parameter set: {', '.join(preset_names())} "
        "(paper: Table 1 with k = 10; converged: k = 300). Default: converged",
    )
    g.add_argument(
        "--package",
        metavar="NAME",
        help=f"track-support package: {', '.join(package_names())}; applied after the preset, before the "
        "other options (default: the preset's own track, the paper's ballasted one)",
    )
    for option in OPTIONS:
        if option.dynamic and not dynamic:
            continue
        g.add_argument(option.flag, metavar=option.metavar, help=option.help)
    g.add_argument(
        "--zone",
        action="append",
        default=[],
        metavar="START_M:END_M:NAME=VALUE[,…]",
        help="factors on the foundation of the sleepers in [START, END) m, e.g. 40:46:subgrade_factor=0.3 (a soft "
        f"spot); ramp_m=R ramps them in over R m; names: {', '.join(sorted(ZONE_FACTORS))} (repeatable)",
    )
    g.add_argument(
        "--hanging-sleeper",
        action="append",
        default=[],
        metavar="X_M:GAP_MM",
        help="the sleeper nearest X m hangs GAP mm above its ballast: its support acts once the gap has closed, "
        f"and never pulls; GAP in [0, {MAX_HANGING_GAP_MM:g}] mm, 0 is the supported track (repeatable)",
    )
    g.add_argument("--foundation-factor", metavar="F", help="factor on ballast and subgrade stiffness [-] (default 1)")
    for part in FACTORS[1:]:
        g.add_argument(f"--{part}-factor", metavar="F", help=f"factor on the {part} stiffness alone [-] (default 1)")
    g.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override any parameter by dotted name in SI units, e.g. vehicle.wheel_mass_kg=600 "
        "(repeatable; see README, Parameters)",
    )


@dataclass
class Typed:
    """What the user typed for each parameter: {dotted SI name: (label, raw text, typed per SI, unit)}."""

    by_name: dict = dataclasses.field(default_factory=dict)
    flags: dict = dataclasses.field(default_factory=dict)  # flag → raw text
    available: set = dataclasses.field(default_factory=set)  # the scenario options this command has

    def restate(self, error: ParameterError) -> ParameterError:
        """`error` in the option and unit the user typed, if it concerns one of them (once)."""
        if getattr(error, "restated", False):
            return error
        restated = self._restate(error)
        restated.restated = True
        return restated

    def _restate(self, error: ParameterError) -> ParameterError:
        name = error.name or _parsed_name(str(error))
        key = name.split(" ")[0] if name else None
        if key not in self.by_name:
            flags = {o.dotted: o.flag for o in OPTIONS if o.flag in self.available}
            if key and "." in key:  # a value the user did not give: say which option would change it
                setter = flags.get(key, f"--set {key}=…")
                return ParameterError(f"{error} (the preset's value; {setter} sets it)", name=name)
            return error
        label, raw, per_si, unit = self.by_name[key]
        if error.bounds is not None and error.unit is not None and per_si != 1.0:
            lo, hi = error.bounds
            valid = "expected " + range_text(lo * per_si, hi * per_si, unit, error.reason)
        elif error.valid is not None:
            valid = "expected " + error.valid
        else:  # a message in words only: keep its words, put the option and the typed value in front
            match = _MESSAGE.match(str(error))
            rest = match.group("rest") if match else f" is invalid: {error}"
            return ParameterError(f"{label} = {raw}{rest}", name=label, value=raw)
        return ParameterError(f"{label} = {raw} is invalid: {valid}", name=label, value=raw, valid=valid)


_MESSAGE = re.compile(r"^(?P<name>\S+)(?: \([^)]*\))? = (?P<value>\S+?)(?P<rest>:? .*)$")


def _parsed_name(message: str) -> str | None:
    match = _MESSAGE.match(message)
    return match.group("name") if match else None


def _value(option: Option, raw: str):
    """The SI value of `raw` typed for `option`, or a ParameterError in the option's terms."""
    text = str(raw).strip()
    if option.kind == "choice":
        for choice in option.choices:
            if text == str(choice):
                return choice
        raise ParameterError(f"{option.flag} = {raw} is invalid: expected one of {', '.join(map(str, option.choices))}")
    if option.kind == "int":
        try:
            return int(text)
        except ValueError:
            raise ParameterError(f"{option.flag} = {raw} is invalid: expected an integer") from None
    if option.kind == "float":
        if option.dotted == "run.dt_s" and text.lower() == "auto":
            return None
        try:
            return float(text) / option.per_si
        except ValueError:
            unit = f" [{option.unit}]" if option.unit else ""
            raise ParameterError(f"{option.flag} = {raw} is invalid: expected a number{unit}") from None
    return text


def _factor(flag: str, raw: str) -> float:
    try:
        return float(raw)
    except ValueError:
        raise ParameterError(f"{flag} = {raw} is invalid: expected a number in [0.01, 100]") from None


def scenario_from_args(args: argparse.Namespace) -> tuple[Scenario, Typed]:
    """The preset named by --preset with every given option applied, and what was typed (for errors)."""
    typed = Typed(available={o.flag for o in OPTIONS if hasattr(args, _attr(o.flag))})
    if args.preset not in preset_names():  # a name, never a path
        raise ParameterError(f"--preset = {args.preset} is invalid: expected one of {', '.join(preset_names())}")
    overrides = {}
    for option in OPTIONS:
        raw = getattr(args, _attr(option.flag), None)
        if raw is None:
            continue
        overrides[option.dotted] = _value(option, raw)
        typed.by_name[option.dotted] = (option.flag, raw, option.per_si, option.unit)
        typed.flags[option.flag] = raw
    aliases = {o.alias: o for o in OPTIONS if o.alias}
    for item in args.set:
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name:
            raise ParameterError(f"--set {item!r} is invalid: expected NAME=VALUE, e.g. vehicle.wheel_mass_kg=600")
        if name in aliases:
            option = aliases[name]
            typed.by_name[option.dotted] = (f"--set {name}", value, option.per_si, option.unit)
        else:
            typed.by_name[name] = (f"--set {name}", value, 1.0, "")
        overrides[name] = value
    for name, flag in OTHER_NAMES.items():
        if getattr(args, name, None) is not None:
            typed.by_name[name] = (flag, str(getattr(args, name)), 1.0, "")
    factors = {}
    for part in FACTORS:
        raw = getattr(args, f"{part}_factor", None)
        if raw is not None:
            factors[part] = _factor(f"--{part}-factor", raw)
            typed.by_name[f"{part}"] = (f"--{part}-factor", raw, 1.0, "")
    zones = tuple(Zone.parse(text) for text in getattr(args, "zone", None) or ())
    hanging = tuple(HangingSleeper.parse(text) for text in getattr(args, "hanging_sleeper", None) or ())
    package = getattr(args, "package", None)
    if package is not None:
        typed.flags["--package"] = package
    try:
        scenario = apply_package(load_preset(args.preset).scenario, package).with_overrides(overrides)
        if factors:
            scenario = dataclasses.replace(scenario, foundation=scenario.foundation.scaled(**factors))
        if zones:
            scenario = dataclasses.replace(scenario, zones=scenario.zones + zones)
        if hanging:
            scenario = dataclasses.replace(scenario, hanging_sleepers=scenario.hanging_sleepers + hanging)
    except ParameterError as error:
        raise typed.restate(error) from None
    return scenario, typed
