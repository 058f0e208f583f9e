"""The viser scene nodes of the explorer, created once per track and moved every frame.

A frame is computed anywhere (`TrackScene.frame_state`, pure numpy) and applied in one
`server.atomic()` block (`TrackScene.apply`), which the app runs on viser's own event loop (see
`explorer.frame_pump`). The rail and the track below it are skinned meshes: a frame moves only
the bones that visibly moved (a few dozen small messages), never whole vertex arrays.
"""

from __future__ import annotations

import math
import time

import numpy as np
import viser

from .frames import BONE_STEP_M, FrameState, PreparedResult, compute_frame
from .legend import force_legend_image, track_legend_image
from .scene_geometry import (
    GAUGE_HALF_M,
    RAIL_HEIGHT_M,
    RAIL_PROFILE_YZ,
    SLEEPER_DIMS_M,
    rail_mesh,
    to_instance_colors,
    track_layout,
)
from .skinning import arrow_skin, box, coil_springs, move_bones, station_skin, stretched_boxes, vertical_bones
from .track_marks import TRACK_COLORS, VOID_COLOR, tint_color
from .track_skins import TrackSkins
from .vehicle_geometry import (
    BOGIE_DIMS_M,
    CAR_HEIGHT_M,
    VehicleLayout,
    drawn_flat_depth_m,
    flat_local_angle_rad,
    rest_frame,
    rot_y_wxyz,
    spring_ends,
)

STRIP_Y_M = -2.15  # the optional force strip lies on the ground beside the ballast, on the viewer's side
STRIP_WIDTH_M = 0.5
AMBIENT_INTENSITY = 2.9  # with this the legend colours come out within ~10 % (measured in Chromium)
SUN_INTENSITY = 0.35
_X_AXIS_TO_Y = (np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0)  # cylinder axis z → −y
_FACE_MINUS_Y = (np.cos(np.pi / 4), -np.sin(np.pi / 4), 0.0, 0.0)  # image plane upright, facing −y
WHEEL_Y_M = (-GAUGE_HALF_M - 0.03, GAUGE_HALF_M + 0.03)
GHOST_Y_M = -GAUGE_HALF_M - 0.16  # the previous run's rail: a slim grey bar just outside the near rail
GHOST_SCALE = 0.35  # of the rail's cross-section, its top level with the rail head
ZONE_BED_DIMS_M = (0.16, 5.4)  # the tinted bed under a zone's ballast: height, width (1 m beyond the subgrade)
# the void marker under a hanging sleeper: a little wider than the sleeper and than the ballast below it,
# so that it shows from every side where the drawn ballast layer would otherwise fill the void
VOID_MARKER_DIMS_M = (SLEEPER_DIMS_M[0] + 0.04, 2.96)


class TrackScene:
    """Handles of every scene node: track, ground, vehicle, springs, force arrows, labels, legend."""

    def __init__(self, server: viser.ViserServer, scenario, n_sleepers: int = 150):
        self.server = server
        scene = server.scene
        scene.set_up_direction("+z")
        # Fixed lights and no environment map: the same picture on every load and in the replay.
        scene.configure_environment_map(None)
        scene.configure_default_lights(enabled=False)
        # Mostly ambient light: colour-coded parts show close to their legend colour on every face,
        # and a weak sun keeps the shapes readable.
        scene.add_light_ambient("/lights/ambient", intensity=AMBIENT_INTENSITY)
        scene.add_light_directional(
            "/lights/sun", intensity=SUN_INTENSITY, wxyz=(0.88, 0.28, -0.36, 0.12), cast_shadow=False
        )
        self.mesh = rail_mesh(scenario.rail.length_m)
        self._length = scenario.rail.length_m
        self.skins: TrackSkins | None = None
        self._track_key = None
        self.label_frame = scene.add_frame("/labels", show_axes=False)
        # what the ballast tint and the magenta void mean, beside the force legend (shown with zones or voids)
        self.track_legend = self._label_image("/labels/track_legend", track_legend_image(), 3.6, 0.55, x_m=4.25)
        self.track_legend.visible = False
        self._build_track(n_sleepers, scenario.foundation.sleeper_spacing_m)
        self._build_void_marker()
        self.ground = scene.add_box(
            "/ground",
            dimensions=(self._length + 160, 160.0, 0.04),
            color=(122, 140, 112),
            position=(self._length / 2, 0.0, -1.0),
            cast_shadow=False,
        )
        self._build_vehicle(VehicleLayout.from_vehicle(scenario.vehicle))
        self._build_ghost_rail()
        # force arrows as skinned meshes: their ends move with bones, applied in the same render
        # frame as the wheels (a changed arrow geometry would reach the picture a frame later)
        self.arrow_skin = arrow_skin()
        self.arrows = [
            scene.add_mesh_skinned(
                f"/vehicle/force{w}",
                self.arrow_skin.vertices,
                self.arrow_skin.faces,
                bone_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (2, 1)),
                bone_positions=self.arrow_skin.rest_positions,
                skin_weights=self.arrow_skin.weights,
                color=(40, 110, 230),
                cast_shadow=False,
                receive_shadow=False,
            )
            for w in range(1, 5)
        ]
        self.label = scene.add_label(
            "/labels/exaggeration", "vertical displacements ×200", position=(0.0, -1.6, 1.1), anchor="bottom-center"
        )
        legend = force_legend_image()
        self.legend = self._label_image("/labels/legend", legend, width_m=4.5, height_m=0.6)
        self.frame_ms: list[float] = []  # computing a frame [ms] (playback thread)
        self.apply_ms: list[float] = []  # sending it [ms] (viser's event loop)
        self._last = {}

    # ------------------------------------------------------------------ construction
    def _build_track(self, n: int, spacing_m: float) -> None:
        """(Re)create the skinned track for `n` sleepers (only when the track changes)."""
        key = (n, round(spacing_m, 6))
        if key == self._track_key:
            return
        x_sleepers = (np.arange(n) + 0.5) * spacing_m
        self.skins = TrackSkins.build(self.mesh, x_sleepers, spacing_m, track_layout(0.0))
        self.track_handles = {}
        for name, skin in self.skins.items():
            self.track_handles[name] = self.server.scene.add_mesh_skinned(
                f"/track/{name}",
                skin.vertices,
                skin.faces,
                bone_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (skin.n_bones, 1)),
                bone_positions=skin.rest_positions,
                skin_weights=skin.weights,
                color=TRACK_COLORS[name],
                flat_shading=name != "rails",
                cast_shadow=False,
                receive_shadow=False,
            )
        tile_v, tile_f = box(spacing_m * 0.9, STRIP_WIDTH_M, 0.02)
        self.force_strip = self.server.scene.add_batched_meshes_simple(
            "/track/force_strip",
            tile_v,
            tile_f,
            np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
            np.column_stack([x_sleepers, np.full(n, STRIP_Y_M), np.zeros(n)]),
            batched_colors=to_instance_colors((200, 200, 200)),
            lod="off",
            cast_shadow=False,
            receive_shadow=False,
            visible=False,
        )
        # zones: a bed under the ballast tinted sleeper by sleeper (recoloured per solve, never rebuilt: viser's
        # page fails when a skinned mesh is removed and another added, so the track meshes stay as they are)
        bed_h, bed_w = ZONE_BED_DIMS_M
        bed_v, bed_f = box(spacing_m, bed_w, bed_h)
        self.zone_bed = self.server.scene.add_batched_meshes_simple(
            "/track/zone_bed",
            bed_v,
            bed_f,
            np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
            np.column_stack([x_sleepers, np.zeros(n), np.zeros(n)]),
            batched_colors=to_instance_colors(TRACK_COLORS["ballast"]),
            lod="off",
            flat_shading=True,
            cast_shadow=False,
            receive_shadow=False,
            visible=False,
        )
        self._strip_x = x_sleepers
        self._track_key = key
        self._applied = {name: np.zeros(skin.n_bones) for name, skin in self.skins.items()}

    def _build_ghost_rail(self) -> None:
        """The previous run's rail (hidden until a frame carries it): the rail's stations, one bone each."""
        profile = RAIL_PROFILE_YZ * GHOST_SCALE + (0.0, RAIL_HEIGHT_M * (1 - GHOST_SCALE))
        mesh = rail_mesh(self._length, rails_y_m=(GHOST_Y_M,), profile_yz=profile)
        skin = station_skin(mesh.vertices, mesh.faces, mesh.station_of_vertex, mesh.x_stations_m)
        self.ghost_rail = self.server.scene.add_mesh_skinned(
            "/track/ghost_rail",
            skin.vertices,
            skin.faces,
            bone_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (skin.n_bones, 1)),
            bone_positions=skin.rest_positions,
            skin_weights=skin.weights,
            color=(245, 245, 250),
            opacity=0.6,
            cast_shadow=False,
            receive_shadow=False,
            visible=False,
        )
        self._ghost_applied = np.zeros(skin.n_bones)

    def _build_void_marker(self) -> None:
        """The magenta void under a hanging sleeper: a box whose top follows the sleeper's bottom (bone 0) and
        whose bottom the ballast top under it (bone 1); placed along x per result, hidden while shut."""
        rest = vertical_bones(np.zeros(2))
        skin = stretched_boxes([0.0], [0.0], VOID_MARKER_DIMS_M, 0.0, 0.0, [1], [0], rest)
        self.void_marker = self.server.scene.add_mesh_skinned(
            "/track/hanging_void",
            skin.vertices,
            skin.faces,
            bone_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (2, 1)),
            bone_positions=rest,
            skin_weights=skin.weights,
            color=VOID_COLOR,
            flat_shading=True,
            cast_shadow=False,
            receive_shadow=False,
            visible=False,
        )
        self._void_applied = np.zeros(2)

    def _build_vehicle(self, layout: VehicleLayout) -> None:
        scene = self.server.scene
        self.car = scene.add_box(
            "/vehicle/car", dimensions=(layout.car_length_m, 2.9, CAR_HEIGHT_M), color=(38, 92, 160), cast_shadow=False
        )
        self.bogies = [
            scene.add_box(f"/vehicle/bogie{b}", dimensions=BOGIE_DIMS_M, color=(70, 70, 76), cast_shadow=False)
            for b in (1, 2)
        ]
        self.wheels, self.flats, self.wheel_discs = [], [], []
        r = layout.wheel_radius_m
        for w in range(1, 5):
            frame = scene.add_frame(f"/vehicle/wheel{w}", show_axes=False)
            discs = []
            for side, y in zip(("L", "R"), WHEEL_Y_M):
                discs.append(
                    scene.add_cylinder(
                        f"/vehicle/wheel{w}/wheel{side}",
                        radius=r,
                        height=0.13,
                        color=(40, 110, 230),
                        wxyz=_X_AXIS_TO_Y,
                        position=(0.0, y, 0.0),
                        cast_shadow=False,
                    )
                )
                face_y = y - 0.07 if y < 0 else y + 0.07
                scene.add_box(
                    f"/vehicle/wheel{w}/spoke{side}",
                    dimensions=(0.05, 0.01, 2 * r * 0.92),
                    color=(235, 235, 235),
                    position=(0.0, face_y, 0.0),
                    cast_shadow=False,
                )
            scene.add_cylinder(
                f"/vehicle/wheel{w}/axle",
                radius=0.08,
                height=2.1,
                color=(90, 90, 95),
                wxyz=_X_AXIS_TO_Y,
                cast_shadow=False,
            )
            self.wheels.append(frame)
            self.wheel_discs.append(discs)
            self.flats.append(
                [
                    scene.add_box(
                        f"/vehicle/wheel{w}/flat{side}",
                        dimensions=(0.06, 0.17, 0.025),
                        color=(255, 120, 0),
                        visible=False,
                        cast_shadow=False,
                    )
                    for side in ("L", "R")
                ]
            )
        tops, bottoms = spring_ends(rest_frame(layout), layout)
        self.spring_skin = coil_springs(tops, bottoms)
        self.springs = scene.add_mesh_skinned(
            "/vehicle/springs",
            self.spring_skin.vertices,
            self.spring_skin.faces,
            bone_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (self.spring_skin.n_bones, 1)),
            bone_positions=np.zeros_like(self.spring_skin.rest_positions),
            skin_weights=self.spring_skin.weights,
            color=(60, 60, 60),
            cast_shadow=False,
            receive_shadow=False,
        )
        self._springs_applied = np.zeros_like(self.spring_skin.rest_positions)
        self._vehicle_layout = layout

    def add_caption(self, lines: list[str]) -> None:
        """A caption image above the legend (for the replay, which has no side panel)."""
        from .legend import caption_image

        image = caption_image(lines)
        self._label_image("/labels/caption", image, width_m=6.0, height_m=1.9)

    def _label_image(self, name: str, image, width_m: float, height_m: float, x_m: float = 0.0):
        """An RGB image facing the −y viewer above the label frame, `width_m` wide, at z = `height_m`
        (and `x_m` along the track)."""
        return self.server.scene.add_image(
            name,
            image[..., :3].copy(),
            render_width=width_m,
            render_height=width_m * image.shape[0] / image.shape[1],
            format="png",
            wxyz=_FACE_MINUS_Y,
            position=(x_m, -1.6, height_m),
            cast_shadow=False,
            receive_shadow=False,
        )

    # ------------------------------------------------------------------ per result
    def set_result(self, prepared: PreparedResult, exaggeration: float = 200.0) -> None:
        """Adapt nodes to a new result (sleeper count, flat patch at the drawn scale); not per frame."""
        result = prepared.result
        scenario = result.scenario
        self._build_track(len(result.x_sleepers_m), scenario.foundation.sleeper_spacing_m)
        self.show_flat(prepared, exaggeration)
        self.show_track_marks(prepared)
        self._last = {}

    def show_track_marks(self, prepared: PreparedResult) -> None:
        """Tint the zones' bed, place the void marker at the hanging sleeper and show the track legend."""
        levels, hanging = prepared.tint_levels, prepared.hanging.indices
        with self.server.atomic():
            if levels.any():
                colors = np.array([tint_color(level) for level in levels])
                self.zone_bed.batched_colors = to_instance_colors(colors)
            self.zone_bed.visible = bool(levels.any())
            if hanging:
                x = float(prepared.result.x_sleepers_m[hanging[0]])
                self.void_marker.position = (x, 0.0, track_layout(0.0).sleeper_top_z - SLEEPER_DIMS_M[2])
            self.void_marker.visible = False  # until a frame finds the void open
            self.track_legend.visible = bool(levels.any() or hanging)

    def show_flat(self, prepared: PreparedResult, exaggeration: float) -> None:
        """The flat as a bright patch, its depth exaggerated like the displacements (capped at R/5)."""
        flat, radius = prepared.result.scenario.flat, prepared.result.scenario.vehicle.wheel_radius_m
        depth = drawn_flat_depth_m(flat.depth_m, prepared.drawn_exaggeration(exaggeration), radius)
        psi = flat_local_angle_rad(flat, radius) if flat.depth_m > 0 else 0.0
        chord = 2 * math.sqrt(max(2 * radius * depth - depth**2, 0.0))
        centre_r = radius - depth / 2
        with self.server.atomic():
            for w, patches in enumerate(self.flats, start=1):
                visible = flat.depth_m > 0 and flat.wheel == w
                for patch, y in zip(patches, WHEEL_Y_M):
                    if visible:
                        patch.position = (centre_r * math.sin(psi), y, -centre_r * math.cos(psi))
                        patch.wxyz = rot_y_wxyz(-psi)
                        patch.dimensions = (max(chord, 0.04), 0.17, max(depth, 0.01))
                    patch.visible = visible

    # ------------------------------------------------------------------ per frame
    def frame_state(
        self,
        prepared: PreparedResult,
        i: int,
        exaggeration: float,
        t_label: str = "",
        strip: bool = False,
        ghost: bool = False,
    ) -> FrameState:
        """The drawing of time index `i` (pure: any thread may compute it)."""
        return compute_frame(prepared, i, exaggeration, self.spring_skin.rest_positions, t_label, strip, ghost)

    def apply(self, state: FrameState) -> None:
        """Send one frame, all of it inside one atomic block (run on viser's event loop by the app)."""
        with self.server.atomic():
            for name, heights in state.track_bones.items():
                handle, applied = self.track_handles[name], self._applied[name]
                moved = np.flatnonzero(np.abs(heights - applied) > 0.25 * BONE_STEP_M)
                move_bones(handle, moved, np.column_stack([np.zeros((len(moved), 2)), heights[moved]]))
                applied[:] = heights
            self._apply_ghost(state.ghost_rail)
            moved = np.flatnonzero(np.abs(state.spring_bones - self._springs_applied).max(axis=1) > 0.25 * BONE_STEP_M)
            move_bones(self.springs, moved, state.spring_bones[moved])
            self._springs_applied[moved] = state.spring_bones[moved]
            self.springs.position = (state.vehicle.x_car_m, 0.0, 0.0)
            if state.void_bones is not None:
                moved = np.flatnonzero(np.abs(state.void_bones - self._void_applied) > 0.25 * BONE_STEP_M)
                move_bones(self.void_marker, moved, [(0.0, 0.0, state.void_bones[k]) for k in moved])
                self._void_applied[moved] = state.void_bones[moved]
            void_open = state.void_bones is not None and state.void_bones[0] > state.void_bones[1]
            if self._last.get("void") != void_open:
                self.void_marker.visible = void_open
                self._last["void"] = void_open
            if self._last.get("ground") != state.ground_z:
                self.ground.position = (self._length / 2, 0.0, state.ground_z - 0.02)
                bed_z = state.ground_z + ZONE_BED_DIMS_M[0] / 2 - 0.01
                x = self._strip_x
                self.zone_bed.batched_positions = np.column_stack([x, np.zeros(len(x)), np.full(len(x), bed_z)]).astype(
                    np.float32
                )
                x = self._strip_x
                self.force_strip.batched_positions = np.column_stack(
                    [x, np.full(len(x), STRIP_Y_M), np.full(len(x), state.ground_z + 0.012)]
                ).astype(np.float32)
                self._last["ground"] = state.ground_z
            shown = state.strip_colors is not None
            if self._last.get("strip") != shown:
                self.force_strip.visible = shown
                self._last["strip"] = shown
            if shown:
                self.force_strip.batched_colors = to_instance_colors(state.strip_colors)
            v = state.vehicle
            self.car.position, self.car.wxyz = v.car_position, v.car_wxyz
            for b in range(2):
                self.bogies[b].position, self.bogies[b].wxyz = v.bogie_positions[b], v.bogie_wxyzs[b]
            for w in range(4):
                self.wheels[w].position, self.wheels[w].wxyz = v.wheel_positions[w], v.wheel_wxyzs[w]
                color = tuple(int(c) for c in state.wheel_colors[w])
                if self._last.get(("wheel", w)) != color:
                    for disc in self.wheel_discs[w]:
                        disc.color = color
                    self._last[("wheel", w)] = color
            for w, arrow in enumerate(self.arrows):
                tail, tip = state.arrows[w]
                move_bones(arrow, (0, 1), (tail, tip))
                pulling = bool(tail[2] < tip[2])
                if self._last.get(("pull", w)) != pulling:
                    arrow.bones[1].wxyz = (0.0, 1.0, 0.0, 0.0) if pulling else (1.0, 0.0, 0.0, 0.0)
                    self._last[("pull", w)] = pulling
                color = tuple(int(c) for c in state.arrow_colors[w])
                if self._last.get(("arrow", w)) != color:
                    arrow.color = color
                    self._last[("arrow", w)] = color
            self.label_frame.position = state.label_position
            if self._last.get("label") != state.label:
                self.label.text = state.label
                self._last["label"] = state.label

    def _apply_ghost(self, heights: np.ndarray | None) -> None:
        shown = heights is not None and len(heights) == len(self._ghost_applied)
        if self._last.get("ghost") != shown:
            self.ghost_rail.visible = shown
            self._last["ghost"] = shown
        if shown:
            moved = np.flatnonzero(np.abs(heights - self._ghost_applied) > 0.25 * BONE_STEP_M)
            move_bones(self.ghost_rail, moved, np.column_stack([np.zeros((len(moved), 2)), heights[moved]]))
            self._ghost_applied[:] = heights

    def show_frame(self, prepared: PreparedResult, i: int, exaggeration: float, label: str | None = None) -> float:
        """Compute and apply time index `i` on the calling thread; returns the work in ms (kept in `frame_ms`)."""
        start = time.perf_counter()
        self.apply(self.frame_state(prepared, i, exaggeration, label or ""))
        ms = 1000 * (time.perf_counter() - start)
        self.frame_ms.append(ms)
        del self.frame_ms[:-300]
        return ms

    def car_x(self, prepared: PreparedResult, i: int) -> float:
        r = prepared.result
        i = int(np.clip(i, 0, len(r.t_s) - 1))
        return float(r.x_wheels_m[i, 0] - prepared.layout.wheel_offsets_m[0])
