"""The configuration's schema: one frozen dataclass per section, each key with its type, unit,
meaning and allowed range (no default values: those are the YAML files under
``porous_eos/presets/defaults/``). Add a key: add a field here *and* its default in
presets/defaults/<section>.yaml.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import ClassVar, Optional

import yaml

from ..errors import ConfigError
from .build import build, merge


def spec(doc: str, unit: str = "", *, min=None, max=None, min_exclusive=False,
         max_exclusive=False, choices=None, min_items=None):
    """Field metadata: what a key means and which values are allowed."""
    return field(metadata=dict(doc=doc, unit=unit, min=min, max=max, min_exclusive=min_exclusive,
                               max_exclusive=max_exclusive, choices=choices, min_items=min_items))


@dataclass(frozen=True)
class GradingConfig:
    kind: str = spec("grain-size distribution", choices=("equal", "lognormal", "sieve"))
    d50: float = spec(
        "D50 by mass: the diameter of equal grains, the mass median of a lognormal grading "
        "(ignored by a sieve grading, whose curve has its own D50); sets the box size", "m",
        min=0.0, min_exclusive=True)
    sigma_g: float = spec("geometric standard deviation of the diameter (lognormal)", "-",
                          min=1.0)
    sieve_diameters: list[float] = spec("sieve opening sizes, ascending (sieve)", "m")
    sieve_passing: list[float] = spec("mass fraction passing each sieve, ascending, 0..1 (sieve)",
                                      "-")


@dataclass(frozen=True)
class InsertionConfig:
    min_diameter_ratio: float = spec(
        "size criterion: an inserted sphere is kept if its diameter >= this times the largest",
        "-", min=0.0, max=1.0, min_exclusive=True)
    max_attempts: int = spec(
        "failed insertion attempts in a row (point inside a grain, or grain below the size "
        "criterion) before the space counts as full", min=1)


@dataclass(frozen=True)
class PackingConfig:
    grains: int = spec("number of spheres in the periodic cell", min=2, max=20000)
    seed: int = spec("random seed of the packing (stored in every output)", min=0)
    grading: GradingConfig = spec("grain grading")
    target_fraction: Optional[float] = spec(
        "packing fraction to reach; null = grow until the ensemble jams; above the jamming "
        "fraction the insertion algorithm adds grains", "-", min=0.0, max=0.95, min_exclusive=True)
    growth_rate: float = spec(
        "Lubachevsky-Stillinger growth rate: d<d>/dt over the thermal speed (slower = denser)",
        "-", min=0.0, max=1.0, min_exclusive=True)
    jam_pressure: float = spec(
        "reduced pressure p = PV/(NkT), from the collision virial over a window of 5 "
        "collisions per grain, at which the ensemble counts as jammed", "-", min=10.0)
    max_events_per_grain: int = spec("event budget per grain before the run is abandoned", min=100)
    hardcore_fraction: float = spec(
        "packing fraction of the Matern hard-core start", "-", min=0.0, max=0.3,
        min_exclusive=True)
    insertion: InsertionConfig = spec("polydisperse insertion (paper section 3.4)")


@dataclass(frozen=True)
class MeshConfig:
    elements_per_box: int = spec("box length over target element size h = L/n", min=4, max=400)
    sliver_fraction: float = spec(
        "pieces of a grain thinner than this times h are dropped, and cuts nearer than this "
        "to tangent are deepened to it (volumes reported)", "-", min=0.0, max=2.0)
    surface_size_factor: float = spec(
        "element size on the spherical grain surfaces over h (below 1 reduces the faceting "
        "volume deficit, about 0.35 (size/r)^2, at the price of more and smaller elements)",
        "-", min=0.1, max=1.0)
    preserve_volume: bool = spec(
        "move each grain's spherical surface nodes out until its body holds its packing "
        "grain's solid volume (faceting, slivers, deepened cuts), so that every mesh size "
        "starts from the packing's porosity (meshing.volume)")
    min_elements_across: float = spec(
        "the smallest grain must be at least this many elements across", "-", min=1.0)
    processes: int = spec("worker processes meshing grains in parallel", min=1, max=256)
    cache: bool = spec("reuse meshes cached by a hash of (packing, mesh settings)")
    cache_dir: str = spec("cache folder; empty = ~/.cache/porous-eos")


@dataclass(frozen=True)
class MaterialConfig:
    name: str = spec("grain material name")
    density: float = spec("solid (grain) density", "kg/m^3", min=0.0, min_exclusive=True)
    bulk_modulus: float = spec("bulk modulus K", "Pa", min=0.0, min_exclusive=True)
    shear_modulus: float = spec("shear modulus G", "Pa", min=0.0, min_exclusive=True)
    yield_stress: float = spec("initial yield stress sigma_y", "Pa", min=0.0, min_exclusive=True)
    hardening: float = spec("linear hardening modulus beta (sigma = sigma_y + beta eps_p)", "Pa",
                            min=0.0)


@dataclass(frozen=True)
class FemConfig:
    """Stage 3a: explicit FEM of the grains (element, time step, bulk viscosity, walls)."""
    element: str = spec(
        "tet4: constant-strain tet, element pressure; tet4_nodal_pressure: nodal-averaged "
        "pressure (Bonet & Burton 1998, LS-DYNA ELFORM 13), against volumetric locking",
        choices=("tet4", "tet4_nodal_pressure"))
    nodal_pressure_stabilization: float = spec(
        "tet4_nodal_pressure only: the weight of each element's own pressure K ln(V0/V) "
        "beside the nodal average (0 = Bonet & Burton as published), which keeps single "
        "elements from collapsing", "-", min=0.0, max=0.5)
    time_step_safety: float = spec(
        "time step = this times the stable step l/c of the smallest element (LS-DYNA TSSFAC)",
        "-", min=0.0, max=1.0, min_exclusive=True)
    min_time_step_ratio: float = spec(
        "stop with an error when the step falls below this fraction of the first step", "-",
        min=0.0, max=1.0, min_exclusive=True)
    bulk_viscosity_linear: float = spec(
        "linear bulk viscosity coefficient Q1 (LS-DYNA default 0.06)", "-", min=0.0)
    bulk_viscosity_quadratic: float = spec(
        "quadratic bulk viscosity coefficient Q2 (LS-DYNA default 1.5)", "-", min=0.0)
    mass_scaling: float = spec(
        "selective mass scaling: tets whose stable step is below this fraction of the median "
        "tet's get the density that lifts them to it (0 = off); the added mass is reported",
        "-", min=0.0, max=1.0)
    output_steps: int = spec("steps between two history records", min=1)
    threads: int = spec(
        "work chunks (= threads) of the FEM kernels; 0 = numba's thread count on meshes of "
        ">= 10 000 tets, each step on all of them or on one, whichever the measured step times "
        "say is faster (fem/threads.py: another busy process makes the threads' barriers "
        "wait); a number fixes both", min=0, max=1024)
    max_energy_error: float = spec(
        "stop with an error when the energy-balance error (balance_error: the residual over "
        "the largest energy), checked between the loading's chunks of steps and after every "
        "unloading stair, exceeds this: a run going numerically wrong",
        "-", min=0.0, min_exclusive=True)


@dataclass(frozen=True)
class ContactConfig:
    """Stage 3b: grain-grain penalty contact (porous_eos/fem/contact.py)."""
    penalty_scale: float = spec(
        "LS-DYNA SLSFAC: segment stiffness k = penalty_scale * K * A^2 / V (A face area, "
        "V volume of the tet that owns the face)", "-", min=0.0, min_exclusive=True, max=10.0)
    interface_stiffness: float = spec(
        "rough grains: normal stiffness per unit area of the grains' asperity layer, in series "
        "with the penalty (a small interface traction t closes the layer by t / this; the stick "
        "spring follows the softened contact); 0 = smooth grains, the penalty alone",
        "Pa/m", min=0.0)
    interface_closure: float = spec(
        "rough grains: the asperity layer's largest closure u_max, the hyperbolic law "
        "t = interface_stiffness u / (1 - u/u_max) (Goodman; Bandis et al.): the layer "
        "stiffens with the traction and closes by at most u_max, so that beyond pore closure "
        "the grains meet as solids; 0 = a linear layer, which never closes "
        "(porous_eos/fem/contact/law.py)", "m", min=0.0)
    max_omega_dt: float = spec(
        "stiffness cap: the assembled contact keeps omega * dt_solid <= this (each spring "
        "sqrt(k (1/m_node + 1/m_lightest_node_of_other_body)) * dt_solid <= this/sqrt(2), "
        "dt_solid = min l/c); stable with the springs while fem.time_step_safety <= "
        "1/sqrt(1 + this^2/4) (0.819 for 1.4; a config above it is refused)",
        "-", min=0.0, min_exclusive=True, max=2.0)
    friction: float = spec("Coulomb friction coefficient (static = dynamic); 0 = frictionless",
                           "-", min=0.0, max=2.0)
    friction_law: str = spec(
        "spring: Coulomb friction with an elastic stick spring of friction_stiffness times the "
        "normal penalty on the relative tangential move, capped at mu F_n (it sticks at rest); "
        "velocity: regularised Coulomb F_t = -mu F_n v_t / sqrt(|v_t|^2 + v_eps^2) (no force "
        "at rest)", choices=("spring", "velocity"))
    friction_stiffness: float = spec(
        "spring law: the stick spring's stiffness over the normal penalty's (at most 1, which "
        "keeps the penalty's stable step)", "-", min=0.0, min_exclusive=True, max=1.0)
    friction_velocity: float = spec(
        "velocity law: regularisation v_eps of F_t = -mu F_n v_t / sqrt(|v_t|^2 + v_eps^2)",
        "m/s", min=0.0, min_exclusive=True)
    penetration_limit: float = spec(
        "deepest penetration that still counts as contact, times the surface element size h "
        "(a node deeper than this is released, as LS-DYNA does)", "-", min=0.0,
        min_exclusive=True, max=2.0)
    search_margin: float = spec(
        "broad-phase margin times h: candidate lists are rebuilt when a surface node has moved "
        "more than half of it since the last build", "-", min=0.0, min_exclusive=True, max=5.0)
    edge_to_edge: bool = spec(
        "also push apart crossed surface edges of different grains (porous_eos/fem/contact/"
        "edges.py): faceted surfaces then cannot interleave between their nodes")
    edge_penetration_limit: float = spec(
        "edge-to-edge pass: the deepest crossing of two edges still pushed apart, times h",
        "-", min=0.0, min_exclusive=True, max=1.0)


@dataclass(frozen=True)
class UnloadingConfig:
    """Stage 3c: the unloading runs, one from each rho_max (porous_eos/simulate/unloading/)."""

    method: str = spec(
        "quasi_static: the walls stop at rho_max, the damped RVE settles, then the walls step "
        "out in stairs, each followed by a damped hold to equilibrium (the branch is the "
        "equilibrium points); continuous: the walls reverse at rate_factor times the "
        "loading speed (the paper's runs; at hydrocode-scale RVEs the release wave, rho c v, "
        "is of the order of the pressure itself)",
        choices=("quasi_static", "continuous"))
    stair_drops: list[float] = spec(
        "quasi_static: pressure drop of each stair, as a fraction of the pressure at rho_max "
        "(the last value repeats until the end pressure); fine first stairs resolve the "
        "tangent that gives c", "-", min=0.0, min_exclusive=True, max=1.0, min_items=1)
    stop_crossings: float = spec(
        "quasi_static: the walls decelerate from the loading speed to rest over this many "
        "elastic-wave crossings of the box (a quicker stop sends a release wave, rho c v, "
        "that leaves the RVE below the loading curve)", "-", min=0.0)
    min_settled_fraction: float = spec(
        "quasi_static: a rho_max where the RVE at rest keeps less than this fraction of the "
        "loading run's pressure gives no branch (the loading pressure there was the grains' "
        "dynamics; a slope at a few kPa is noise); it is left out with a warning", "-",
        min=0.0, max=1.0)
    hold_tolerance: float = spec(
        "quasi_static: a hold ends when the pressure changes by less than this fraction of "
        "the stair's pressure drop over each of two half crossings in a row (a crossing is "
        "L / c_L, the solid's elastic wave across the box)", "-",
        min=0.0, min_exclusive=True, max=0.5)
    hold_crossings: float = spec(
        "quasi_static: the longest hold, in wave crossings; a hold that does not settle in "
        "it is counted in the branch's unsettled_holds", "-", min=1.0)
    top_drift_tolerance: float = spec(
        "quasi_static: once settled at rho_max the walls stay at rest until the pressure's "
        "trend (a straight line through its samples over the last few crossings) would move it "
        "by less than this fraction of the fine stairs' drop during the time those stairs "
        "take: a loose granular RVE at rest creeps for tens of crossings, and its creep would "
        "pass for the unloading slope that gives c; the trend and the scatter go into c's "
        "error; 0 = no such wait", "-", min=0.0, max=1.0)
    tangent: bool = spec(
        "quasi_static: at rho_max, once settled, also compute the RVE's static tangent (one "
        "sparse linear solve, fem/tangent.py): c(rho_max) from the walls' stiffness, an "
        "independent check of the c the stairs give (kept as the branch's "
        "top_tangent_sound_speed_m_s and the table's c_tangent)")
    stair_crossings: float = spec(
        "quasi_static: the time the walls take for one stair, in wave crossings (a smooth "
        "triangular velocity pulse)", "-", min=0.1)
    max_stairs: int = spec(
        "quasi_static: at most this many stairs per branch (the fitter continues a branch "
        "that ends under load)", min=2, max=1000)
    workers: int = spec(
        "unloading runs at once, in processes of one thread each (densest first); 0 = one "
        "per CPU (at most one per branch); 1 = one after the other in this process, the "
        "kernels' threads sharing the cores", min=0, max=1024)
    rate_factor: float = spec(
        "continuous: unloading strain rate over the loading one (slower unloading = less "
        "inertia in c)", "-",
        min=0.0, max=10.0, min_exclusive=True)
    end_pressure: float = spec("an unloading run stops when the pressure falls to this",
                               "Pa")
    dwell: float = spec(
        "the walls stop at rho_max and hold for this many elastic-wave crossings of the box "
        "(L / c_L) before unloading, so that the overstress of the loading rate (grain "
        "dynamics, bulk viscosity) relaxes and the branch starts from rest; 0 = turn round "
        "at once", "-", min=0.0)
    mass_scaling: float = spec(
        "quasi-static unloading: selective mass scaling redone on the RVE as it is at rho_max "
        "(tets whose step fell below this fraction of the median tet's get the density that "
        "lifts them to it, never beyond the loading's first step): the branch's states are "
        "equilibria, which the mass does not change, and near full closure a few squashed "
        "tets set a step 3x below the rest's; 0 = the loading's masses", "-", min=0.0,
        max=1.0)
    damping: float = spec(
        "local damping coefficient of the unloading runs (hold and unloading): the unloading "
        "sound speed is the slope of a quasi-static branch, which the undamped RVE, ringing "
        "after the walls turn round, does not give", "-", min=0.0, max=0.95)
    output_steps: int = spec(
        "continuous: steps between history rows of the unloading runs: the elastic part of "
        "an unloading (what gives c) spans a few hundred steps, finer than the loading's "
        "fem.output_steps",
        min=1)
    end_fraction: float = spec(
        "... or when it falls to this fraction of its pressure at rho_max (rattling grains "
        "keep a small residual pressure; the fitter continues a branch linearly to zero)", "-",
        min=0.0, max=0.5)
    equilibrium: str = spec(
        "quasi_static: how each branch point is brought to rest: damped_hold (the unloading's "
        "mass scaling, local damping, a pressure plateau over two half crossings) or "
        "relaxation (dynamic relaxation: fictitious masses, kinetic damping, the "
        "out-of-balance force; simulate/unloading/equilibrium.py)",
        choices=("damped_hold", "relaxation"))
    relaxation_force_tolerance: float = spec(
        "relaxation: a point is at rest when the out-of-balance nodal force is at most this "
        "fraction of the wall force (fem/relaxation.py)", "-", min=0.0, max=1.0,
        min_exclusive=True)
    relaxation_check_crossings: float = spec(
        "relaxation: wave crossings between two checks of the force and the pressure", "-",
        min=0.0, max=2.0, min_exclusive=True)


@dataclass(frozen=True)
class StrengthConfig:
    """Stage 3c, optional: triaxial shear tests of the RVE at each rho_max, for the granular
    strength Y(P) and the shear modulus G(rho) (porous_eos/simulate/triaxial.py)."""

    enabled: bool = spec("run the triaxial tests after the unloadings (build --strength)")
    axial_strain_rate: float = spec(
        "axial (z) strain rate of the shear phase; the lateral walls follow the confinement",
        "1/s", min=0.0, min_exclusive=True)
    max_axial_strain: float = spec(
        "the shear phase ends at this axial strain when the deviator stress has no peak "
        "(ASTM D7181: failure is the peak deviator stress or that at 15 % axial strain)", "-",
        min=0.0, max=0.4, min_exclusive=True)
    peak_drop: float = spec(
        "a peak of the deviator stress counts once it falls this fraction below its largest "
        "value (then the test stops)", "-", min=0.0, max=0.5, min_exclusive=True)
    peak_strain_window: float = spec(
        "... and stays there over this much axial strain (a few grains slipping make q dip "
        "and recover)", "-", min=0.0, max=0.2)
    probe_drop: float = spec(
        "elastic probe at rest: each axis's wall steps out until its stress drops by this "
        "fraction of the pressure (at most a quarter of the grains' yield stress: an elastic "
        "unloading), then back; it gives M and lambda, hence G",
        "-", min=0.0, max=0.3, min_exclusive=True)
    servo_crossings: float = spec(
        "response time of the lateral walls' pressure servo, in crossings of the box by the "
        "RVE's own elastic wave (sqrt(M / rho) from the probe)", "-", min=0.1, max=100.0)
    ramp_strain: float = spec("the axial wall speed ramps up from rest over this strain", "-",
                              min=0.0, max=0.05)
    damping: float = spec(
        "local damping coefficient while settling, probing and shearing (it vanishes in "
        "equilibrium, so the quasi-static stress path is not biased)", "-", min=0.0, max=0.95)


@dataclass(frozen=True)
class SimulationConfig:
    """Stage 3c: the compression protocol (loading, checkpoints, unloading from each rho_max)."""

    mode: str = spec("triaxial: the three walls at x_i = L move; uniaxial: only the x wall",
                     choices=("triaxial", "uniaxial"))
    strain_rate: float = spec("loading strain rate of each moving wall, v = rate x L", "1/s",
                              min=0.0, min_exclusive=True)
    start_ramp_strain: float = spec(
        "the loading's wall speed ramps linearly from rest over the time the walls take for "
        "this strain at full speed (they travel half of it): the cut grain pieces on the walls "
        "are set moving without an impact, and the loosest states are loaded slowest", "-",
        min=0.0, max=0.3)
    ramp_strain: float = spec("strain over which the wall speed changes between loading and "
                              "unloading (no shock)", "-", min=0.0, max=0.1)
    target_density: float = spec("loading stops at this bulk density", "kg/m^3", min=0.0,
                                 min_exclusive=True)
    rho_max: list[float] = spec("peak densities to unload from; empty = unloadings spread evenly "
                                "from the initial to the target density", "kg/m^3")
    unloadings: int = spec("number of peak densities when rho_max is empty", min=0, max=64)
    loading_damping: float = spec(
        "local damping coefficient of the loading run (fem/solver.py: each node's force "
        "reduced by this times its magnitude against the velocity; removes the ringing, "
        "vanishes in equilibrium); 0 = undamped, the paper's set-up", "-", min=0.0, max=0.95)
    checkpoint_seconds: float = spec("wall-clock seconds between checkpoints of the loading run",
                                     "s", min=1.0)
    snapshots: list[float] = spec("bulk densities at which a VTU snapshot is written", "kg/m^3")
    unloading: UnloadingConfig = spec("the unloading runs (rho_max and unloadings above say "
                                      "from where: they shape the loading run's stops)")
    strength: StrengthConfig = spec("triaxial shear tests at each rho_max (Y(P), G(rho))")

    #: keys of the flat layout before the unloading section: refused, naming the new key
    renamed: ClassVar[dict] = {f"unloading_{f.name}": f"unloading.{f.name}"
                               for f in dataclasses.fields(UnloadingConfig)}


@dataclass(frozen=True)
class FitConfig:
    """Stage 4: branches -> EOS tables (porous_eos.fit)."""
    loading_bins: int = spec(
        "the loading history is averaged into this many equal density bins before the "
        "monotone (isotonic + PCHIP) fit", min=10, max=100000)
    sound_speed_drop_fraction: float = spec(
        "c^2 = dP/drho is the least-squares slope over the first X of each unloading branch's "
        "pressure drop (X here); its error compares it with the slope over X/2", "-",
        min=0.0, max=1.0, min_exclusive=True)
    sound_speed_min_points: int = spec(
        "fewest recorded points a sound-speed slope fit uses (more are taken if X holds fewer)",
        min=3)
    sound_speed_source: str = spec(
        "where c(rho_max) comes from: 'stairs' fits the slope of each branch's first stairs; "
        "'tangent' takes the RVE's static tangent at rest (simulation.unloading.tangent), whose "
        "error is the order of the terms it leaves out, P / (2 rho c^2) of c; a branch whose "
        "tangent bulk modulus rho c^2 is below its pressure at rest (a mechanism: the packing "
        "creeps) gives none. With 'tangent' the fine stairs are not needed (stair_drops [0.35])",
        choices=("stairs", "tangent"))
    zero_pressure_fraction: float = spec(
        "an unloading branch counts as unloaded once its pressure is below this fraction of "
        "its peak; a branch ending above it is extended linearly to zero", "-",
        min=0.0, max=0.5, min_exclusive=True)
    extension_density_factor: float = spec(
        "tables extend with the solid's bulk response (c_s = sqrt(K/rho_s)) up to this times "
        "the solid density, when that lies above the last simulated density", "-", min=1.0,
        max=3.0)
    knots: int = spec("points of each hydrocode table (AUTODYN and LS-DYNA allow 10)",
                      min=3, max=100)
    knot_candidates: int = spec(
        "fine grid the knots are chosen from (minimax dynamic programme, cost ~ candidates^3)",
        min=20, max=1000)
    surface_density_points: int = spec("density points of the P(rho, rho_max) surface grid",
                                       min=4, max=2000)
    surface_rho_max_points: int = spec("rho_max points of the P(rho, rho_max) surface grid",
                                       min=2, max=2000)


@dataclass(frozen=True)
class Config:
    packing: PackingConfig = spec("stage 1: random periodic sphere packing")
    mesh: MeshConfig = spec("stage 2: gmsh tetrahedral meshing of each grain")
    material: MaterialConfig = spec("grain material")
    fem: FemConfig = spec("stage 3a: explicit FEM")
    contact: ContactConfig = spec("stage 3b: grain-grain contact")
    simulation: SimulationConfig = spec("stage 3c: compression protocol")
    fit: FitConfig = spec("stage 4: fitting the EOS tables")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    def replace(self, overrides: dict) -> "Config":
        """A new config with ``overrides`` (nested dict) applied and validated."""
        return build_config(merge(self.to_dict(), overrides))


def build_config(data: dict) -> Config:
    """A validated :class:`Config` from a nested dict of every key."""
    config = build(Config, data, "")
    _check_time_step(config)
    _check_interface(config)
    return config


def time_step_factor(max_omega_dt: float) -> float:
    """Largest fem.time_step_safety that keeps the solver stable with the contact when its
    springs obey the cap with beta = max_omega_dt: 1/sqrt(1 + beta^2/4) (the contract in
    :mod:`porous_eos.fem.contact`, which re-exports this)."""
    return 1.0 / math.sqrt(1.0 + 0.25 * max_omega_dt ** 2)


def _check_time_step(config: Config):
    """The one rule that joins two sections: the contact's springs are stable only while the
    step keeps the margin that ``contact.max_omega_dt`` leaves (porous_eos.fem.contact)."""
    largest = time_step_factor(config.contact.max_omega_dt)
    if config.fem.time_step_safety > largest:
        raise ConfigError(
            f"fem.time_step_safety: {config.fem.time_step_safety:g} must be <= {largest:.3f} "
            f"with contact.max_omega_dt {config.contact.max_omega_dt:g} "
            f"(1/sqrt(1 + max_omega_dt^2/4)); lower one of them")


def _check_interface(config: Config):
    """A closure belongs to a layer: u_max without interface_stiffness would be ignored."""
    contact = config.contact
    if contact.interface_closure > 0 and contact.interface_stiffness == 0:
        raise ConfigError(
            f"contact.interface_closure: {contact.interface_closure:g} m needs a rough layer, "
            f"contact.interface_stiffness > 0 Pa/m (it is 0); set it or the closure to 0")


def describe(cls=Config, path: str = "") -> list[tuple[str, str, str]]:
    """(key path, unit, meaning) of every key: the reference table in the README."""
    rows = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        key = f"{path}.{f.name}" if path else f.name
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            rows.extend(describe(tp, key))
        else:
            rows.append((key, f.metadata.get("unit", ""), f.metadata.get("doc", "")))
    return rows
