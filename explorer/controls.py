"""The control panel: GUI widgets on one side, a typed `ControlValues` on the other.

The mapping `scenario_from_controls(values) -> Scenario` is a pure function, so the unit
conversions (km/h → m/s, mm → m) and the stiffness factors are tested without a server, and
every invalid combination surfaces as the model's own `ParameterError` (which names the
parameter and its valid range; the page shows that message verbatim). The explorer never
builds parameter dataclasses itself: it asks `model.preset` and `Foundation.scaled`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import viser

from vti.model import ParameterError, Scenario, load_preset, preset_names
from vti.model.errors import require
from vti.model.packages import apply_package

from .track_controls import (
    NO_PACKAGE,
    TrackFolder,
    hanging_sleepers,
    package_choices,
    soft_spot_zones,
    transition_zones,
)

MODEL_CHOICES = ("Hertz – nonlinear contact", "1 – contact spring", "2 – rigid contact", "1 and 2", "all three")
MODEL_KEYS = ("hertz", "1", "2", "both", "all")  # ControlValues.model, in the order of MODEL_CHOICES
MODELS_OF_KEY = {"hertz": ("hertz",), "1": (1,), "2": (2,), "both": (1, 2), "all": ("hertz", 1, 2)}
MODEL_LABELS = {1: "Model 1", 2: "Model 2", "hertz": "Hertz"}  # the charts' legend names
ROUGHNESS_KEYS = ("none", "fra1", "fra2", "fra3", "fra4", "fra5", "fra6", "iso3095")
ROUGHNESS_CHOICES = (  # the same, in words (assets/roughness: FRA class 1 is the roughest, 6 the smoothest)
    "none: a perfectly smooth rail",
    "FRA class 1: the roughest track",
    "FRA class 2: rough track",
    "FRA class 3: fair track",
    "FRA class 4: good track",
    "FRA class 5: very good track",
    "FRA class 6: the smoothest FRA class",
    "ISO 3095 limit: smoother still (noise tests)",
)
WHEEL_CHOICES = ("1", "2", "3", "4")
DEFAULT_PRESET = "converged"
DEFAULT_K = load_preset(DEFAULT_PRESET).scenario.rail.n_harmonics  # the preset's own k, one place for it


@dataclass(frozen=True)
class ControlValues:
    """Everything the user can set, in the units shown in the page."""

    preset: str = DEFAULT_PRESET
    speed_kmh: float = 36.0
    flat_depth_mm: float = 1.0
    flat_wheel: int = 1
    foundation_factor: float = 1.0  # one factor on ballast AND subgrade stiffness
    pad_factor: float = 1.0  # Advanced: multiply on top of the foundation factor
    ballast_factor: float = 1.0
    subgrade_factor: float = 1.0
    shear_factor: float = 1.0
    roughness: str = "none"
    seed: int = 0
    model: str = "hertz"  # a key of MODELS_OF_KEY: "hertz", "1", "2", "both" (1 and 2) or "all"
    n_harmonics: int = DEFAULT_K  # k
    package: str = "ballasted"  # a track-support package (assets/packages/)
    versus_package: str = "none"  # a second package to compare what reaches the ground with
    soft_spot_x_m: float = 0.0  # centre of a 6 m soft spot (0: none)
    soft_spot_factor: float = 0.3  # its subgrade stiffness factor
    transition_x_m: float = 0.0  # start of a transition to the rail's end (0: none)
    transition_factor: float = 4.0  # its subgrade stiffness factor beyond the ramp
    transition_ramp_m: float = 6.0  # the ramp over which the factor changes from 1
    hanging_sleeper_x_m: float = 0.0  # the sleeper nearest this hangs above its ballast (0: none)
    hanging_gap_mm: float = 1.0  # its gap (0: supported)


def models_of(values: ControlValues) -> tuple:
    """The solver models one request runs, e.g. ("hertz",) or (1, 2)."""
    if values.model not in MODELS_OF_KEY:
        raise ParameterError(f"model = {values.model!r} is invalid: expected one of {', '.join(MODELS_OF_KEY)}")
    return MODELS_OF_KEY[values.model]


def versus_scenario(values: ControlValues) -> Scenario | None:
    """The first model's scenario on the comparison package (same pass), or None."""
    if values.versus_package in (NO_PACKAGE, values.package):
        return None
    return scenario_from_controls(dataclasses.replace(values, package=values.versus_package))


def scenario_from_controls(values: ControlValues, model: int | None = None) -> Scenario:
    """The Scenario the controls describe (for `model`, default: the first model of the request).

    Effective stiffness factors: ballast = foundation × ballast, subgrade = foundation × subgrade,
    pad and shear as given. Raises `ParameterError` (readable, names the parameter) if invalid.
    """
    model = models_of(values)[0] if model is None else model
    require(values.package in package_choices(), "package", values.package, f"one of {', '.join(package_choices())}")
    base = apply_package(load_preset(values.preset).scenario, values.package).with_overrides(
        {
            "run.speed_kmh": float(values.speed_kmh),
            "flat.depth_mm": float(values.flat_depth_mm),
            "flat.wheel": int(values.flat_wheel),
            "run.model": model,
            "rail.n_harmonics": int(values.n_harmonics),
            "roughness.profile": values.roughness,
            "roughness.seed": int(values.seed),
        },
    )
    foundation = base.foundation.scaled(
        pad=values.pad_factor,
        ballast=values.ballast_factor,
        subgrade=values.subgrade_factor,
        shear=values.shear_factor,
        foundation=values.foundation_factor,
    )
    zones = soft_spot_zones(values) + transition_zones(values, base.rail.length_m)
    hanging = hanging_sleepers(values)
    require(
        not (hanging and foundation.has_under_sleeper_pads),
        "Hanging sleeper at [m]",
        values.hanging_sleeper_x_m,
        f"0 (none) on package {values.package}: a hanging sleeper on under-sleeper pads is not modelled",
    )
    return dataclasses.replace(base, foundation=foundation, zones=zones, hanging_sleepers=hanging)


def scenarios_from_controls(values: ControlValues) -> dict[str, Scenario]:
    """One Scenario per requested model, keyed "Hertz" / "Model 1" / "Model 2" (the charts' legend names)."""
    return {MODEL_LABELS[m]: scenario_from_controls(values, m) for m in models_of(values)}


def stiffness_markdown(scenario: Scenario) -> str:
    """The resulting foundation stiffnesses, so a factor is never an anonymous number."""
    f = scenario.foundation
    return (
        f"K_b = **{f.ballast_stiffness_N_m / 1e6:.1f}** MN/m · K_sg = **{f.subgrade_stiffness_N_m / 1e6:.1f}** MN/m"
        f"  \nK_p = {f.pad_stiffness_N_m / 1e6:.1f} MN/m · K_sh = {f.shear_stiffness_N_m / 1e6:.1f} MN/m"
    )


class ControlPanel:
    """The "Run" tab's widgets (`gui_` handles) and their typed reading, `values()`.

    Built on `server.gui`, so every browser shares one scenario (see `explorer.app`).
    `on_change(callback)` registers a callback fired after any user change.
    """

    def __init__(self, gui: viser.GuiApi, initial: ControlValues = ControlValues()):
        self._callbacks: list[Callable[[], None]] = []
        self._user_callbacks: list[Callable[[viser.GuiEvent], None]] = []
        self._defaults = initial
        self.gui_speed = gui.add_slider(
            "Speed [km/h]",
            min=5.0,
            max=250.0,
            step=1.0,
            initial_value=initial.speed_kmh,
            hint="Vehicle speed V. The run covers 40 m of travel.",
        )
        self.gui_flat = gui.add_slider(
            "Flat depth [mm]",
            min=0.0,
            max=5.0,
            step=0.1,
            initial_value=initial.flat_depth_mm,
            hint="Radial depth d of the wheel flat (0 = no flat).",
        )
        self.gui_foundation = gui.add_slider(
            "Foundation stiffness ×",
            min=0.1,
            max=5.0,
            step=0.05,
            initial_value=initial.foundation_factor,
            hint="One factor on ballast (K_b) and subgrade (K_sg) stiffness.",
        )
        self.gui_stiffness = gui.add_markdown("")
        self.gui_wheel = gui.add_dropdown(
            "Flat on wheel",
            WHEEL_CHOICES,
            initial_value=str(initial.flat_wheel),
            hint="Wheel 1 leads; wheels 1–2 on the front bogie.",
        )
        self.gui_model = gui.add_dropdown(
            "Model",
            MODEL_CHOICES,
            initial_value=_model_label(initial.model),
            hint="Hertz: nonlinear contact, the wheel can fly; 1: the paper's contact spring K_w (may pull); "
            "2: rigid contact; several: compare them.",
        )
        self.track = TrackFolder(gui, initial)
        with gui.add_folder("Advanced", expand_by_default=False):
            self.gui_preset = gui.add_dropdown(
                "Preset",
                tuple(preset_names()),
                initial_value=initial.preset,
                hint=f"paper: Table 1 with k = 10; converged: k = {DEFAULT_K}.",
            )
            self.gui_k = gui.add_number(
                "k (rail harmonics)",
                int(initial.n_harmonics),
                min=1,
                max=400,
                step=1,
                hint="Rail basis size: 2 + 2k functions; shortest wavelength 90 m / k.",
            )
            self.gui_roughness = gui.add_dropdown(
                "Roughness",
                ROUGHNESS_CHOICES,
                initial_value=ROUGHNESS_CHOICES[ROUGHNESS_KEYS.index(initial.roughness)],
                hint="Random rail profile from a published PSD (FRA class 1–6, ISO 3095).",
            )
            self.gui_seed = gui.add_number("Roughness seed", int(initial.seed), min=0, max=10_000, step=1)
            self.gui_pad = gui.add_slider(
                "Pad stiffness ×", min=0.1, max=5.0, step=0.05, initial_value=initial.pad_factor
            )
            self.gui_ballast = gui.add_slider(
                "Ballast stiffness ×",
                min=0.1,
                max=5.0,
                step=0.05,
                initial_value=initial.ballast_factor,
                hint="Multiplies on top of the foundation factor.",
            )
            self.gui_subgrade = gui.add_slider(
                "Subgrade stiffness ×",
                min=0.1,
                max=5.0,
                step=0.05,
                initial_value=initial.subgrade_factor,
                hint="Multiplies on top of the foundation factor.",
            )
            self.gui_shear = gui.add_slider(
                "Shear stiffness ×", min=0.1, max=5.0, step=0.05, initial_value=initial.shear_factor
            )
        self._inputs = (
            self.gui_speed,
            self.gui_flat,
            self.gui_foundation,
            self.gui_wheel,
            self.gui_model,
            self.gui_preset,
            self.gui_k,
            self.gui_roughness,
            self.gui_seed,
            self.gui_pad,
            self.gui_ballast,
            self.gui_subgrade,
            self.gui_shear,
            *self.track.inputs,
        )
        self.gui_reset = gui.add_button("Reset to defaults", icon=viser.Icon.RESTORE)
        self.gui_reset.on_click(lambda _event: self.reset())
        for handle in self._inputs:
            handle.on_update(self._changed)
        self.gui_preset.on_update(self._preset_changed)
        self.refresh_stiffness()

    @property
    def inputs(self) -> tuple:
        """The scenario's input handles (the reset button excluded)."""
        return self._inputs

    def values(self, proposed: tuple | None = None) -> ControlValues:
        """The typed controls; `proposed = (handle, value)` reads that one control as `value` instead."""

        def read(handle):
            return proposed[1] if proposed is not None and handle is proposed[0] else handle.value

        return ControlValues(
            preset=read(self.gui_preset),
            speed_kmh=float(read(self.gui_speed)),
            flat_depth_mm=float(read(self.gui_flat)),
            flat_wheel=int(read(self.gui_wheel)),
            foundation_factor=float(read(self.gui_foundation)),
            pad_factor=float(read(self.gui_pad)),
            ballast_factor=float(read(self.gui_ballast)),
            subgrade_factor=float(read(self.gui_subgrade)),
            shear_factor=float(read(self.gui_shear)),
            roughness=ROUGHNESS_KEYS[ROUGHNESS_CHOICES.index(read(self.gui_roughness))],
            seed=int(read(self.gui_seed)),
            model=_model_key(read(self.gui_model)),
            n_harmonics=int(read(self.gui_k)),
            **self.track.read(read),
        )

    def reset(self) -> None:
        """Every control back to the values the explorer started with (one re-solve, debounced)."""
        self.set_values(self._defaults)

    def set_values(self, d: ControlValues) -> None:
        """Set every control to `d` (a named scenario, or the defaults)."""
        for handle, value in (
            (self.gui_preset, d.preset),
            (self.gui_speed, d.speed_kmh),
            (self.gui_flat, d.flat_depth_mm),
            (self.gui_wheel, str(d.flat_wheel)),
            (self.gui_foundation, d.foundation_factor),
            (self.gui_pad, d.pad_factor),
            (self.gui_ballast, d.ballast_factor),
            (self.gui_subgrade, d.subgrade_factor),
            (self.gui_shear, d.shear_factor),
            (self.gui_roughness, ROUGHNESS_CHOICES[ROUGHNESS_KEYS.index(d.roughness)]),
            (self.gui_seed, d.seed),
            (self.gui_model, _model_label(d.model)),
            (self.gui_k, d.n_harmonics),
            *self.track.pairs(d),
        ):
            handle.value = value

    def on_change(self, callback: Callable[[], None]) -> None:
        self._callbacks.append(callback)

    def on_user_change(self, callback: Callable[[viser.GuiEvent], None]) -> None:
        """`callback(event)` after a change a browser made (event.client_id and event.target say who and what)."""
        self._user_callbacks.append(callback)

    def refresh_stiffness(self) -> None:
        """Show K_b, K_sg of the current controls (or why they are invalid)."""
        try:
            self.gui_stiffness.content = stiffness_markdown(scenario_from_controls(self.values()))
        except ParameterError as error:
            self.gui_stiffness.content = f"**Invalid:** {error}"

    def _changed(self, event) -> None:
        self.refresh_stiffness()
        for callback in self._callbacks:
            callback()
        if event.client is not None:
            for callback in self._user_callbacks:
                callback(event)

    def _preset_changed(self, event) -> None:
        """Choosing a preset also chooses its k (paper: 10, converged: 300); the user may then edit k."""
        if event.client is None:
            return
        try:
            self.gui_k.value = load_preset(self.gui_preset.value).scenario.rail.n_harmonics
        except ParameterError:
            pass


def _model_label(key: str) -> str:
    return MODEL_CHOICES[MODEL_KEYS.index(key)]


def _model_key(label: str) -> str:
    return MODEL_KEYS[MODEL_CHOICES.index(label)]
