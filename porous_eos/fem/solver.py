"""Explicit time integration of the grains: state, step, stop conditions, histories, energies.

One step, from time n to n+1 (central differences, lumped mass, updated Lagrangian):

1. (nodal-averaged pressure tet only) nodal volumes -> nodal pressures;
2. element pass at x^n with v^(n-1/2): stress update over the last step, bulk viscosity, internal
   forces, stable step of every element (element.element_pass);
3. extra force terms (grain-grain contact) add into ``f_extra`` from x^n, v^(n-1/2);
4. the new step dt^(n+1/2) = safety * min element step; failure checks (NaN, inverted element,
   collapsing step) raise :class:`SimulationError` with the history so far kept;
5. walls advance with the programme's velocities at t^(n+1/2);
6. nodal update v^(n+1/2), x^(n+1) with the wall constraints (walls.nodal_update).

Energy bookkeeping (J): ``internal`` = stress work (elastic + plastic), ``plastic`` = plastic
dissipation, ``elastic`` = internal - plastic (recoverable), ``viscous`` = bulk-viscosity work,
``wall_work`` = work of the rigid walls (force x wall velocity), ``contact`` = energy taken up by
the extra force terms (minus their work on the nodes), ``damping`` = energy taken out by the
local damping, ``kinetic`` at n+1/2. The balance
``wall_work + initial_kinetic = kinetic + internal + viscous + contact + damping`` holds to
discretisation error; its relative residual is ``balance_error`` in every history row.

Local damping (``damping``, 0 = none, the default): each node's force component f is reduced by
``damping * |f|`` against the sign of its velocity (Cundall & Strack 1979, the "local damping" of
PFC/UDEC; LS-DYNA's dynamic relaxation plays the same role). It removes the ringing of the RVE
(kinetic energy goes to ``damping``) yet vanishes in static equilibrium whatever the nodes'
velocity, so a slowly driven run converges to the quasi-static answer; mass-proportional damping
would instead resist the walls' motion itself. The protocol (porous_eos.simulate) switches it on
where a quasi-static state is wanted.

Extra force terms (how grain-grain contact plugs in)
----------------------------------------------------
Any object with ``add_forces(x, v, f, dt, time)`` in ``FemSolver(force_terms=[...])``: it reads
x^n and v^(n-1/2) (read-only), *adds* its nodal forces (N) into ``f`` (n_nodes, 3, zero on
entry: the nodal update zeroes it as it takes the forces) and returns nothing; ``dt`` is the
previous step dt^(n-1/2) (0 on the first step). The solver measures the work these forces do
on the nodes (sum f . v_mid dt) itself, so the energy balance closes without the term reporting
anything. A term with internal state (pair lists, a search counter) that must survive a
checkpoint provides ``state_arrays() -> dict`` and ``restore_state(dict)``; the solver stores
them in ``FemState.terms``.

Checkpoint / resume: the state, the recorded rows and the stop conditions are in
:mod:`porous_eos.fem.state`; a solver restored from a saved ``FemState`` continues bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Optional, Protocol

import numba
import numpy as np

from ..errors import SimulationError
from . import element as el
from . import walls as wl
from .material import Material
from .state import ENERGY_NAMES, FemState, RunResult, StepRows, StopWhen
from .threads import ThreadChoice

ELEMENT_TYPES = ("tet4", "tet4_nodal_pressure")
#: the direction each wall pushes the grains along its axis: low walls +e_k, high walls -e_k
_WALL_SIGN = np.array([1.0, -1.0] * 3)
#: below this many tets the kernels run on one thread by default (fem.threads = 0): waking
#: the threads costs more than the work they share
PARALLEL_MIN_TETS = 10000


def _nan_min(a: float, b: float) -> float:
    """min(a, b) that keeps a NaN of either (Python's min drops one in second place), as
    numpy's min does: the failure checks must see it."""
    return b if (b < a or b != b) else a


def limit_to_one_thread() -> None:
    """Cap this thread's kernels at one numba thread (a worker process's initializer). A
    solver keeps the chunks it would use uncapped (FemSolver: the chunks, not the threads, fix
    the force sums), so a capped run gives the uncapped one's results bit for bit."""
    numba.set_num_threads(1)


def kernel_chunks(n_tets: int, fem) -> int:
    """The chunks a solver splits its kernels into: ``fem.threads``, else numba's thread count
    on meshes of at least PARALLEL_MIN_TETS tets (else 1). They fix the order of every sum."""
    return int(fem.threads or
               (numba.config.NUMBA_NUM_THREADS if n_tets >= PARALLEL_MIN_TETS else 1))


class ForceTerm(Protocol):
    """An extra nodal force contribution (e.g. grain-grain contact); see the module doc."""

    def add_forces(self, x: np.ndarray, v: np.ndarray, f: np.ndarray, dt: float,
                   time: float) -> None: ...


# --------------------------------------------------------------------------------------------
# The solver
# --------------------------------------------------------------------------------------------

class FemSolver:
    """Explicit FEM of grain bodies compressed by rigid walls.

    ``mesh`` a GrainMesh, or any object with ``nodes`` (n, 3) m and ``tets`` (m, 4) (and
    optionally ``tet_body``), e.g. ``types.SimpleNamespace(nodes=..., tets=...)`` for plain
    arrays; renumber it first with ``element.renumber_for_locality`` for speed;
    ``material`` a Material or MaterialConfig;
    ``programme`` a WallProgramme; ``fem`` the FemConfig (config section ``fem``). Initial wall
    positions default to the mesh bounding box (give ``wall_lo``/``wall_hi``, e.g. 0 and L
    for the RVE). ``chunks`` splits the work into that many per-thread pieces (default
    fem.threads; 0 = numba's thread count on meshes of >= PARALLEL_MIN_TETS tets, else 1).
    ``force_terms``: extra nodal forces (module doc), e.g. grain-grain contact.
    ``damping``: the local damping coefficient in [0, 1) (module doc); the attribute of the
    same name may be changed between steps.
    """

    def __init__(self, mesh, material, programme: wl.WallProgramme, fem, *,
                 force_terms=(), state: Optional[FemState] = None, chunks: Optional[int] = None,
                 wall_lo=None, wall_hi=None, initial_velocity=None, damping: float = 0.0,
                 density_scale: Optional[np.ndarray] = None):
        if fem.element not in ELEMENT_TYPES:
            raise ValueError(f"fem.element {fem.element!r} not in {ELEMENT_TYPES}")
        self.mesh = mesh
        self.material = material if isinstance(material, Material) \
            else Material.from_config(material)
        self.programme = programme
        self.fem = fem
        self.force_terms = list(force_terms)
        if not 0.0 <= damping < 1.0:
            raise ValueError(f"damping {damping!r} must lie in [0, 1)")
        self.damping = float(damping)
        self.tets = np.ascontiguousarray(mesh.tets, dtype=np.int64)
        # the kernels read the connectivity as int32 where it fits: half the index traffic of
        # the element pass, the one array it streams besides the element state
        self.kernel_tets = self.tets.astype(np.int32) if len(mesh.nodes) < 2**31 else self.tets
        self.tet_body = np.asarray(getattr(mesh, "tet_body", np.zeros(len(self.tets), np.int32)))
        x0 = np.ascontiguousarray(mesh.nodes, dtype=np.float64)
        self.vol0 = el.tet_volumes(x0, self.tets)
        if np.any(self.vol0 <= 0):
            e = int(np.argmin(self.vol0))
            raise SimulationError(f"mesh: element {e} (body {int(self.tet_body[e])}) has volume "
                                  f"{self.vol0[e]:.3g} m^3; tets must be positively oriented")
        self.nodal_vol0 = el.nodal_volumes(x0, self.tets, len(x0))
        # the grains' true mass (the density the run reports) and the lumped mass the dynamics
        # use, which selective mass scaling raises on the few smallest tets (fem.mass_scaling)
        self.grain_mass = float(self.material.density * self.nodal_vol0.sum())
        # density_scale: factors set before (a resumed run that had rescaled, rescale_mass)
        self.density_scale = el.mass_scale_factors(x0, self.tets, fem.mass_scaling) \
            if density_scale is None else np.asarray(density_scale, dtype=np.float64)
        self.mass = self.material.density * el.nodal_volumes(x0, self.tets, len(x0),
                                                             self.density_scale)
        self.added_mass_fraction = float(self.mass.sum()) / self.grain_mass - 1.0
        #: upper bound on the step (s): what another term's stability was sized for
        self.max_time_step = np.inf
        # one chunk per thread numba may use; on small meshes the cost of waking threads
        # exceeds the work, so they run on one. The chunks fix the order of the force sums,
        # hence the result to the last bit: a process capped to fewer threads
        # (numba.set_num_threads) runs the same chunks on them.
        self.n_chunks = int(chunks or kernel_chunks(len(self.tets), fem))
        self.n_threads = max(1, min(self.n_chunks, numba.config.NUMBA_NUM_THREADS))
        # fem.threads = 0: how many of them a step uses is measured as it runs (threads.py)
        self.thread_choice = ThreadChoice(self.n_threads) \
            if fem.threads == 0 and self.n_threads > 1 else None
        self.tet_bounds = el.chunk_bounds(len(self.tets), self.n_chunks)
        self.node_bounds = el.chunk_bounds(len(x0), self.n_chunks)
        self.force_buf = np.zeros((self.n_chunks, len(x0), 3))
        self.f_extra = np.zeros((len(x0), 3))
        self.element_out = np.zeros((self.n_chunks, el.N_ELEMENT_OUT))
        self.nodal_out = np.zeros((self.n_chunks, wl.N_NODAL_OUT))
        self._wall_on_of = None             # the programme _wall_on_floats belongs to
        self.nodal_weight = 1.0 - fem.nodal_pressure_stabilization \
            if fem.element == "tet4_nodal_pressure" else 0.0
        self.p_nodal = np.zeros(len(x0))
        self.vol_buf = np.zeros((self.n_chunks, len(x0))) if self.nodal_weight else None
        self.history = StepRows()
        if state is None:
            lo = np.asarray(wall_lo if wall_lo is not None else x0.min(axis=0), dtype=float)
            hi = np.asarray(wall_hi if wall_hi is not None else x0.max(axis=0), dtype=float)
            v = np.zeros_like(x0) if initial_velocity is None \
                else np.array(initial_velocity, dtype=np.float64).reshape(x0.shape)
            energy = np.zeros(len(ENERGY_NAMES))
            energy[ENERGY_NAMES.index("initial_kinetic")] = 0.5 * np.sum(self.mass[:, None] * v**2)
            energy[ENERGY_NAMES.index("kinetic")] = \
                energy[ENERGY_NAMES.index("initial_kinetic")]
            state = FemState(x=x0.copy(), v=v, stress=np.zeros((6, len(self.tets))),
                             eps_p=np.zeros(len(self.tets)), wall_lo=lo.copy(),
                             wall_hi=hi.copy(), wall_velocity=programme.velocity(0.0),
                             wall_force=np.zeros(wl.N_WALLS), energy=energy)
        self.state = state
        terms, self.force_terms = self.force_terms, []
        for term in terms:
            self.add_force_term(term)

    def rescale_mass(self, density_scale: np.ndarray):
        """New density factors of the tets (selective mass scaling, ``el.mass_scale_factors``)
        from here on. The kinetic energy the new masses carry at the present velocities
        beyond the old is booked as initial kinetic energy, so the energy balance stays closed;
        at the end of a loading the nodes move slowly and the jump is ~1e-6 of the work."""
        self.set_masses(density_scale, self.material.density * el.nodal_volumes(
            self.mesh.nodes, self.tets, len(self.mass), density_scale))

    def set_masses(self, density_scale: np.ndarray, mass: np.ndarray):
        """These tet density factors and nodal masses (kg) from here on, the kinetic energy
        they carry beyond the old ones at the present velocities booked as initial kinetic
        energy (``rescale_mass``; dynamic relaxation's fictitious masses, relaxation.py)."""
        mass = np.asarray(mass, dtype=np.float64)
        jump = 0.5 * float(np.sum((mass - self.mass)[:, None] * self.state.v ** 2))
        self.state.energy[ENERGY_NAMES.index("initial_kinetic")] += jump
        self.state.energy[ENERGY_NAMES.index("kinetic")] += jump
        self.density_scale = np.asarray(density_scale, dtype=np.float64)
        self.mass = mass
        self.added_mass_fraction = float(self.mass.sum()) / self.grain_mass - 1.0

    def add_force_term(self, term):
        """Add an extra force term (module doc); its state is restored from the solver's state
        when that holds one under the term's name (a resumed run)."""
        name = getattr(term, "name", type(term).__name__)
        if name in self.state.terms and hasattr(term, "restore_state"):
            term.restore_state(self.state.terms[name])
        self.force_terms.append(term)

    # ---- measured quantities ------------------------------------------------------------

    def solid_time_step(self) -> float:
        """The solid's proven stable step min(l / c) at the current positions, without bulk
        viscosity or safety factor (s); contact stiffness caps are sized against it."""
        rho = self.material.density * self.density_scale * self.vol0 / \
            el.tet_volumes(self.state.x, self.tets)
        c = np.sqrt(self.material.constrained_modulus / rho)
        return float(np.min(el.characteristic_length(self.state.x, self.tets) / c))

    def box_volume(self) -> float:
        return float(np.prod(self.state.wall_hi - self.state.wall_lo))

    def density(self) -> float:
        """Grain mass over the current box volume (kg/m^3)."""
        return self.grain_mass / self.box_volume()

    def axis_stress(self) -> np.ndarray:
        s = self.state
        return wl.axis_stresses(s.wall_force, s.wall_lo, s.wall_hi, self.programme.active)

    def pressure(self) -> float:
        """Mean of the three compressive wall stresses F_k / A_k (Pa)."""
        return float(self.axis_stress().mean())

    def energies(self) -> dict:
        e = dict(zip(ENERGY_NAMES, self.state.energy.tolist()))
        e["elastic"] = e["internal"] - e["plastic"]
        residual = (e["wall_work"] + e["initial_kinetic"] - e["kinetic"] - e["internal"]
                    - e["viscous"] - e["contact"] - e["damping"])
        scale = max(abs(e["wall_work"]), abs(e["internal"]), e["kinetic"], e["initial_kinetic"],
                    abs(e["contact"]), e["damping"], 1e-300)
        e["balance_error"] = abs(residual) / scale
        return e

    def record(self):
        s = self.state
        row = dict(time=s.time, step=s.step, dt=s.dt, density=self.density(),
                   pressure=self.pressure(), axis_stress=self.axis_stress(),
                   wall_force=s.wall_force, wall_area=wl.wall_areas(s.wall_lo, s.wall_hi),
                   box_size=s.wall_hi - s.wall_lo)
        e = self.energies()
        row.update({k: e[k] for k in ("kinetic", "internal", "elastic", "plastic", "viscous",
                                      "wall_work", "contact", "damping", "balance_error")})
        self.history.append(row)

    def check_energy_balance(self, bound: float | None = None) -> None:
        """Stop with SimulationError (the step, the density, the most compressed element) when
        the energy balance error exceeds ``bound`` (default ``fem.max_energy_error``; None: no
        check). The protocol calls it between its chunks of steps and stairs, not every step:
        in the first steps of an abrupt start the tiny energies give large relative errors."""
        bound = getattr(self.fem, "max_energy_error", None) if bound is None else bound
        balance = self.energies()["balance_error"]
        if bound is not None and balance > bound:
            ratio = el.tet_volumes(self.state.x, self.tets) / self.vol0
            e = int(np.argmin(ratio))
            self._fail(f"energy balance error {balance:.3g} past fem.max_energy_error = "
                       f"{bound:g} (the most compressed element, V/V0 = {ratio[e]:.3g})", e,
                       "lower the wall speed or fem.time_step_safety, or raise "
                       "fem.max_energy_error to accept it")

    # ---- one step ----------------------------------------------------------------------

    def step(self):
        """One time step n -> n+1 (module doc), on ``n_threads`` numba threads, or on one
        where the step times say one is faster (``thread_choice``, fem.threads = 0), or fewer
        where the calling thread is capped (numba.set_num_threads, e.g. a one-thread worker)."""
        previous = numba.get_num_threads()
        try:
            self._threaded_step(previous, previous)
        finally:
            numba.set_num_threads(previous)

    def _threaded_step(self, cap: int, now: int) -> int:
        """One step on the thread count the choice gives, at most ``cap``; ``now`` is the count
        set on entry (numba.set_num_threads is called only to change it). Returns the count
        set on exit."""
        threads = min(self.n_threads, cap)
        choice = self.thread_choice if threads > 1 else None
        if choice is not None:
            threads = min(choice.threads, threads)
        if threads != now:
            numba.set_num_threads(threads)
        start = time.perf_counter()
        try:
            self._step()
        except BaseException:
            # a step cut short may leave extra forces that the nodal update did not take (and
            # zero): the next step must start from none
            self.f_extra.fill(0.0)
            raise
        if choice is not None:
            choice.record(time.perf_counter() - start)
        return threads

    def _step(self):
        s, mat, fem = self.state, self.material, self.fem
        if self.nodal_weight:
            el.volume_pass(s.x, self.kernel_tets, self.vol_buf, self.tet_bounds)
            el.nodal_pressure(self.vol_buf, self.nodal_vol0, mat.bulk_modulus, self.p_nodal)
        el.element_pass(s.x, s.v, self.kernel_tets, self.vol0, s.stress, s.eps_p, self.p_nodal,
                        self.nodal_weight, s.dt, mat.bulk_modulus, mat.shear_modulus,
                        mat.density, mat.yield_stress, mat.hardening,
                        fem.bulk_viscosity_linear, fem.bulk_viscosity_quadratic,
                        self.force_buf, self.tet_bounds, self.element_out,
                        self.density_scale)
        use_extra = bool(self.force_terms)
        if use_extra:      # f_extra is zero here: the nodal update zeroes what it takes
            for term in self.force_terms:
                term.add_forces(s.x, s.v, self.f_extra, s.dt, s.time)
        # the chunks' sums in chunk order, as numpy's sum over the rows adds them; in Python
        # floats: a few chunks, where numpy's per-call cost is most of a small model's step
        rows = self.element_out.tolist()
        work = rows[0][:3]
        min_dt, min_ratio = rows[0][el.OUT_MIN_DT], rows[0][el.OUT_MIN_VOLUME_RATIO]
        for row in rows[1:]:
            work = [w + r for w, r in zip(work, row)]
            min_dt = _nan_min(min_dt, row[el.OUT_MIN_DT])
            min_ratio = _nan_min(min_ratio, row[el.OUT_MIN_VOLUME_RATIO])
        dt_next = min(fem.time_step_safety * min_dt, self.max_time_step)
        self._check(work, min_ratio, dt_next)
        if s.dt_reference == 0.0:
            s.dt_reference = dt_next
        u = self.programme.velocity(s.time + 0.5 * dt_next)
        s.wall_lo += dt_next * u[0::2]
        s.wall_hi += dt_next * u[1::2]
        wall_on = self._wall_on()
        wl.nodal_update(s.x, s.v, self.mass, self.force_buf, self.f_extra, use_extra, s.dt,
                        dt_next, s.wall_lo, s.wall_hi, wall_on, self.node_bounds, self.nodal_out,
                        self.damping)
        rows = self.nodal_out.tolist()
        no = rows[0]
        for row in rows[1:]:
            no = [a + b for a, b in zip(no, row)]
        dt_node = 0.5 * (s.dt + dt_next)
        forces = np.array(no[:wl.N_WALLS]) * wall_on
        u_mid = 0.5 * (s.wall_velocity + u)
        # the low wall pushes along +e_k, the high wall along -e_k; summed in wall order
        wall_power = 0.0
        for p in (_WALL_SIGN * forces * u_mid).tolist():
            wall_power += p
        E = s.energy
        E[0] = no[wl.OUT_KINETIC]
        E[1] += work[0]
        E[2] += work[1]
        E[3] += work[2]
        E[4] += dt_node * wall_power
        E[5] -= no[wl.OUT_EXTRA_WORK]
        E[7] -= no[wl.OUT_DAMPING_WORK]
        if not math.isfinite(no[wl.OUT_KINETIC]):
            self._fail("a node velocity became NaN or infinite", self._bad_element())
        s.wall_force = forces
        s.wall_velocity = u
        s.dt = dt_next
        s.time += dt_next
        s.step += 1

    def _wall_on(self) -> np.ndarray:
        """The programme's active walls as 0/1 floats (the programme may be replaced between
        steps: kept per programme)."""
        if self._wall_on_of is not self.programme:
            self._wall_on_of = self.programme
            self._wall_on_floats = np.array(self.programme.active, dtype=np.float64)
        return self._wall_on_floats

    # ---- failures ------------------------------------------------------------------------

    def _bad_element(self) -> int:
        s = self.state
        bad = ~np.all(np.isfinite(s.stress), axis=0)
        if bad.any():
            return int(np.argmax(bad))
        bad_node = ~np.all(np.isfinite(s.x) & np.isfinite(s.v), axis=1)
        if bad_node.any():
            return int(np.nonzero(np.any(bad_node[self.tets], axis=1))[0][0])
        return -1

    def _fail(self, what: str, element: int, advice: str = ""):
        s = self.state
        where = f"element {element} (body {int(self.tet_body[element])})" if element >= 0 \
            else "the mesh"
        advice = advice or ("lower the wall speed, or fem.time_step_safety, or check the mesh of "
                            "that body")
        self.record()
        err = SimulationError(f"simulation stopped at step {s.step}, t = {s.time:.6g} s, "
                              f"ρ {self.density():.1f} kg/m^3: {where}: {what}; {advice}")
        err.history = self.history
        raise err

    def _check(self, work, min_ratio, dt_next):
        s = self.state
        if min_ratio <= 0.0:      # first: an inverted tet also makes its wave speed NaN
            ratio = el.tet_volumes(s.x, self.tets) / self.vol0
            e = int(np.argmin(ratio))
            self._fail(f"inverted (volume ratio V/V0 = {ratio[e]:.3g})", e)
        if not (all(math.isfinite(w) for w in work) and math.isfinite(dt_next)
                and math.isfinite(min_ratio)):
            self._fail("stress or geometry became NaN or infinite", self._bad_element())
        if s.dt_reference > 0.0 and dt_next < self.fem.min_time_step_ratio * s.dt_reference:
            length = el.characteristic_length(s.x, self.tets)
            e = int(np.argmin(length))
            self._fail(f"time step collapsed to {dt_next:.3g} s (< fem.min_time_step_ratio = "
                       f"{self.fem.min_time_step_ratio:g} of the first step "
                       f"{s.dt_reference:.3g} s); smallest element length {length[e]:.3g} m", e,
                       "lower the wall speed, or refine/repair the mesh of that body")

    # ---- running -------------------------------------------------------------------------

    def run(self, stop: StopWhen) -> RunResult:
        """Step until a condition of ``stop`` holds; can be called again to continue.

        A history row is recorded every ``fem.output_steps`` steps and when the run stops.
        """
        if all(getattr(stop, f.name) is None for f in dataclasses.fields(stop)):
            raise ValueError("StopWhen needs at least one condition")
        if len(self.history) == 0:
            self.record()
        done = 0
        out_every = self.fem.output_steps
        cap = threads = numba.get_num_threads()    # the calling thread's cap, restored after
        try:
            while True:
                reason = self._stop_reason(stop, done)
                if reason:
                    if self.history["step"][-1] != self.state.step:
                        self.record()
                    self._save_terms()
                    return RunResult(reason, done)
                threads = self._threaded_step(cap, threads)
                done += 1
                if self.state.step % out_every == 0:
                    self.record()
        finally:
            numba.set_num_threads(cap)    # also after a step that raised, whatever it had set

    def _stop_reason(self, stop: StopWhen, done: int) -> str:
        if stop.steps is not None and done >= stop.steps:
            return "steps"
        if stop.end_time is not None and self.state.time >= stop.end_time:
            return "end_time"
        if stop.density_at_least is not None and self.density() >= stop.density_at_least:
            return "density"
        if stop.pressure_at_most is not None and done > 0 \
                and self.pressure() <= stop.pressure_at_most:
            return "pressure"
        if stop.predicate is not None and stop.predicate(self):
            return "predicate"
        return ""

    def _save_terms(self):
        for term in self.force_terms:
            if hasattr(term, "state_arrays"):
                name = getattr(term, "name", type(term).__name__)
                self.state.terms[name] = term.state_arrays()

    def checkpoint(self) -> dict:
        """The state as plain arrays (exact), with the term states saved."""
        self._save_terms()
        return self.state.to_arrays()


def simulate(mesh, material, programme, fem, stop: StopWhen, **kwargs):
    """Run a fresh solver to ``stop``; returns (solver, history arrays)."""
    solver = FemSolver(mesh, material, programme, fem, **kwargs)
    solver.run(stop)
    return solver, solver.history.arrays()
