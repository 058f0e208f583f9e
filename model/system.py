"""The coupled vehicle–track system: its constant pieces and the global matrices at any instant.

Global coordinates (Model 1): ``q = [vehicle (10), rail z (2 + 2k), sleepers (N), ballast (N)]``,
then one node per sleeper for each resilient layer present (foundation.py).
The rail pads couple z to the sleepers through the fixed sleeper interpolation
``Φ_s = φ(x_i)ᵀ`` (the paper's L of eq. 24); the four contacts couple z to the wheels at
moving points. `full_matrices` assembles everything densely from relative-displacement vectors;
it is the reference route (tests, static solution, initial accelerations), while
`stepping.py` solves the same equations with the structure exploited.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from . import foundation as fnd
from . import vehicle as veh
from .chain import chain_parts
from .errors import ParameterError
from .hanging import HangingSupports, hanging_supports
from .layer_chain import LayerCouplings, layer_couplings
from .parameters import Scenario
from .rail_basis import rail_basis
from .rail_matrices import rail_mass_matrix, rail_stiffness_matrix, rail_weight_load
from .sleeper_space import Fold, fold_columns
from .springs import assemble, gram
from .track import SleeperProperties, sleeper_properties


@dataclass(frozen=True)
class System:
    """Constant matrices of one scenario; slices name the blocks of the global coordinates."""

    scenario: Scenario
    n_rail: int
    n_sleepers: int
    x_sleepers_m: np.ndarray
    sleeper_basis: np.ndarray  # Φ_s, (N, n_rail)
    vehicle_mass: np.ndarray  # (10,) diagonal
    vehicle_stiffness: np.ndarray  # (10, 10) suspensions only
    vehicle_damping: np.ndarray
    rail_mass: np.ndarray  # (n_rail, n_rail), diagonal
    rail_stiffness: np.ndarray
    sleeper_props: SleeperProperties  # the foundation's coefficients sleeper by sleeper
    foundation_mass: np.ndarray  # (n_f,) diagonal: sleepers, blocks, resilient-layer nodes
    foundation_stiffness: np.ndarray  # (n_f, n_f) below the pads
    foundation_damping: np.ndarray
    gravity_load: np.ndarray  # (n,) global
    hanging: HangingSupports  # unilateral supports of hanging sleepers (left out of the matrices)

    @property
    def n_dofs(self) -> int:
        return 10 + self.n_rail + self.foundation_mass.shape[0]

    @property
    def n_layers(self) -> int:
        """Resilient layers present (each adds one node per sleeper after the blocks)."""
        return self.foundation_mass.shape[0] // self.n_sleepers - 2

    @property
    def rail(self) -> slice:
        return slice(10, 10 + self.n_rail)

    @property
    def sleepers(self) -> slice:
        return slice(10 + self.n_rail, 10 + self.n_rail + self.n_sleepers)

    @property
    def ballast(self) -> slice:
        return slice(10 + self.n_rail + self.n_sleepers, 10 + self.n_rail + 2 * self.n_sleepers)

    @property
    def foundation(self) -> slice:
        """Sleepers and blocks (the chain the structured route sweeps)."""
        return slice(10 + self.n_rail, 10 + self.n_rail + 2 * self.n_sleepers)

    @property
    def below_pads(self) -> slice:
        """Sleepers, blocks and the resilient layers' nodes."""
        return slice(10 + self.n_rail, self.n_dofs)

    @property
    def layer_nodes(self) -> slice:
        return slice(10 + self.n_rail + 2 * self.n_sleepers, self.n_dofs)

    @cached_property
    def hanging_vectors(self) -> np.ndarray:
        """(n_h, n_dofs) rows d with d·q = y_s − y_b at each hanging sleeper (hanging.py)."""
        return self.hanging.vectors(self.n_dofs, self.sleepers.start, self.ballast.start)

    @cached_property
    def sleeper_fold(self) -> Fold:
        """Φ_s folded by the harmonics' aliasing at the sleepers (sleeper_space.fold_columns)."""
        return fold_columns(self.sleeper_basis)

    def rail_basis_at(self, x_m, derivative: int = 0) -> np.ndarray:
        rail = self.scenario.rail
        return rail_basis(x_m, rail.length_m, rail.n_harmonics, derivative)

    # ------------------------------------------------------------------ relative-displacement vectors
    def pad_vectors(self) -> np.ndarray:
        """Rows a_i with a_iᵀq = y_r(x_i) − y_s,i (pad i's compression, negated)."""
        a = np.zeros((self.n_sleepers, self.n_dofs))
        a[:, self.rail] = self.sleeper_basis
        a[np.arange(self.n_sleepers), self.sleepers.start + np.arange(self.n_sleepers)] = -1.0
        return a

    def contact_vectors(self, x_wheels_m) -> np.ndarray:
        """Rows a_i with a_iᵀq = φ(x_wi)ᵀz − y_wi: contact i's compression without the irregularity."""
        a = np.zeros((4, self.n_dofs))
        a[:, self.rail] = self.rail_basis_at(x_wheels_m)
        a[np.arange(4), veh.WHEELS] = -1.0
        return a

    # ------------------------------------------------------------------ global matrices (reference route)
    @property
    def track_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Dense (M, C, K) of everything but the contacts: constant, so each is assembled once per
        System, on first use (a run's static start needs K alone)."""
        return self.track_mass, self.track_damping, self.track_stiffness

    @cached_property
    def track_mass(self) -> np.ndarray:
        out = np.zeros((self.n_dofs, self.n_dofs))
        out[:10, :10] = np.diag(self.vehicle_mass)
        out[self.rail, self.rail] = self.rail_mass
        below = np.arange(self.below_pads.start, self.below_pads.stop)
        out[below, below] = self.foundation_mass
        return _read_only(out)

    @cached_property
    def track_damping(self) -> np.ndarray:
        return self._track_matrix(
            self.vehicle_damping, None, self.foundation_damping, self.sleeper_props.pad_damping_N_s_m
        )

    @cached_property
    def track_stiffness(self) -> np.ndarray:
        return self._track_matrix(
            self.vehicle_stiffness,
            self.rail_stiffness,
            self.foundation_stiffness,
            self.sleeper_props.pad_stiffness_N_m,
        )

    def _track_matrix(
        self, vehicle: np.ndarray, rail: np.ndarray | None, foundation: np.ndarray, pad_coefficients: np.ndarray
    ) -> np.ndarray:
        out = np.zeros((self.n_dofs, self.n_dofs))
        out[:10, :10] = vehicle
        if rail is not None:
            out[self.rail, self.rail] = rail
        out[self.below_pads, self.below_pads] = foundation
        pads, G = gram(self.pad_vectors(), self.n_dofs, pad_coefficients)
        out[pads] += G
        return _read_only(out)

    @cached_property
    def foundation_chains(self) -> tuple[tuple, tuple]:
        """(K_f, C_f) on sleepers and blocks as chain diagonals (ss, sb, bb, off) (chain.chain_parts):
        what the structured route builds its foundation from, extracted (and checked) once per System."""
        n = self.n_sleepers
        f = slice(0, 2 * n)
        return chain_parts(self.foundation_stiffness[f, f], n), chain_parts(self.foundation_damping[f, f], n)

    @cached_property
    def layer_couplings(self) -> LayerCouplings:
        """Each resilient-layer node's coefficients (layer_chain.py), extracted once per System."""
        return layer_couplings(
            self.foundation_mass, self.foundation_stiffness, self.foundation_damping, self.n_sleepers
        )

    def full_matrices(self, x_wheels_m, contact_stiffness_N_m: float | None = None):
        """Dense (M, C, K) of Model 1 with the wheels at `x_wheels_m`.

        M and C do not depend on the wheels: they are the shared, read-only `track_matrices`;
        K is a new array (the contact springs added to the track's)."""
        return self.track_mass, self.track_damping, self.stiffness_matrix(x_wheels_m, contact_stiffness_N_m)

    def stiffness_matrix(self, x_wheels_m, contact_stiffness_N_m: float | None = None) -> np.ndarray:
        """K of `full_matrices` alone (a new array)."""
        kw = self.scenario.vehicle.contact_stiffness_N_m if contact_stiffness_N_m is None else contact_stiffness_N_m
        return assemble(self.contact_vectors(x_wheels_m), kw, self.n_dofs, out=self.track_stiffness.copy())

    def contact_irregularity_load(self, x_wheels_m, irregularity_m, contact_stiffness_N_m=None) -> np.ndarray:
        """−K_w Σ a_i r_i: the irregularity r_i enters the contact compression a_iᵀq + r_i."""
        kw = self.scenario.vehicle.contact_stiffness_N_m if contact_stiffness_N_m is None else contact_stiffness_N_m
        return -kw * self.contact_vectors(x_wheels_m).T @ np.asarray(irregularity_m, dtype=float)


def _read_only(matrix: np.ndarray) -> np.ndarray:
    matrix.flags.writeable = False
    return matrix


def check_fits_in_memory(scenario: Scenario, n_steps: int = 0) -> None:
    """Refuse a k (or a run) whose dense matrices and histories would not fit comfortably in memory."""
    n_z = scenario.rail.n_coords
    f = scenario.foundation
    n_f = (2 + f.has_under_sleeper_pads + f.has_under_ballast_mat) * round(scenario.rail.length_m / f.sleeper_spacing_m)
    n = 10 + n_z + n_f
    bytes_needed = 8 * (8 * n * n + (n_steps + 1) * (n_z + 1.5 * n_f + 30))
    try:
        available = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        available = 8 * 2**30
    if bytes_needed > 0.5 * available:
        raise ParameterError(
            f"rail.n_harmonics (k) = {scenario.rail.n_harmonics}"
            + (f" with {n_steps} time steps" if n_steps else "")
            + f" needs about {bytes_needed / 2**30:.1f} GiB, more than half the {available / 2**30:.1f} GiB "
            "available: expected a smaller k" + (", a shorter run.travel_m or a larger run.dt_s" if n_steps else "")
        )


def build_system(scenario: Scenario) -> System:
    """Assemble the constant pieces of `scenario` (vehicle, rail, foundation)."""
    check_fits_in_memory(scenario)
    v, rail, f = scenario.vehicle, scenario.rail, scenario.foundation
    g = scenario.run.gravity_m_s2
    x_s = fnd.sleeper_positions(rail, f)
    props = sleeper_properties(f, x_s, rail.length_m, scenario.zones)
    hanging = hanging_supports(scenario.hanging_sleepers, props)
    gravity = np.concatenate(
        [veh.vehicle_gravity_load(v, g), rail_weight_load(rail, g), fnd.foundation_gravity_load(props, g)]
    )
    return System(
        scenario=scenario,
        n_rail=rail.n_coords,
        n_sleepers=len(x_s),
        x_sleepers_m=x_s,
        sleeper_basis=rail_basis(x_s, rail.length_m, rail.n_harmonics),
        vehicle_mass=veh.vehicle_masses(v),
        vehicle_stiffness=veh.vehicle_stiffness(v),
        vehicle_damping=veh.vehicle_damping(v),
        rail_mass=rail_mass_matrix(rail),
        rail_stiffness=rail_stiffness_matrix(rail),
        sleeper_props=props,
        foundation_mass=fnd.foundation_masses(props),
        foundation_stiffness=fnd.foundation_stiffness(props, hanging.index),
        foundation_damping=fnd.foundation_damping(props, hanging.index),
        gravity_load=gravity,
        hanging=hanging,
    )
