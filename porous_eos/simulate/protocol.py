"""The protocol from the config: the peak densities ρmax and the wall programmes of the loading,
the continuous unloading and the quasi-static stairs. Every programme of walls moving at a
constant speed is built by :meth:`WallProgramme.triaxial`; this module gives it the speed."""

from __future__ import annotations

import numpy as np

from ..errors import UserError
from ..fem.walls import WallProgramme


def peak_densities(sim, initial_density: float) -> list[float]:
    """The ρmax list: as configured, or ``sim.unloadings`` values spread evenly above the
    initial density up to the target (the last one is the end of the loading run)."""
    if sim.rho_max:
        values = sorted(float(r) for r in sim.rho_max)
        for r in values:
            if not initial_density < r <= sim.target_density:
                raise UserError(
                    f"simulation.rho_max: {r:g} kg/m^3 must lie above the initial density "
                    f"{initial_density:.1f} and at most simulation.target_density "
                    f"{sim.target_density:g}")
        return values
    if sim.unloadings == 0:
        return []
    return [float(r) for r in np.linspace(initial_density, sim.target_density,
                                          sim.unloadings + 1)[1:]]


def solid_wall_box(mesh) -> tuple[np.ndarray, np.ndarray]:
    """Walls start on the faces of the periodic cell [0, L]^3, which the grain pieces fill."""
    return np.zeros(3), np.full(3, mesh.box_length)


def moving_axes(sim) -> tuple[int, ...]:
    return (0, 1, 2) if sim.mode == "triaxial" else (0,)


def wall_programme(sim, box_length: float, speed_factor: float = 1.0, start_time: float = 0.0,
                   direction: float = 1.0, start_velocity=None) -> WallProgramme:
    """Walls at x_i = L moving inward (``direction`` +1) or outward (-1) at ε̇ L: from
    ``start_velocity`` (default at rest) at ``start_time``, ramped linearly over the time the
    walls take for ``ramp_strain``, then constant."""
    speed = sim.strain_rate * box_length * speed_factor
    ramp = sim.ramp_strain / (sim.strain_rate * speed_factor)
    return WallProgramme.triaxial(direction * speed, ramp, axes=moving_axes(sim),
                                  start_time=start_time, start_velocity=start_velocity)


def loading_programme(sim, box_length: float) -> WallProgramme:
    """The loading run's walls: in at ε̇ L, from rest over the time they take for
    ``start_ramp_strain`` at full speed. Starting at full speed drives the grain pieces cut by
    the walls into the packing as an impact (a pressure spike in the first rows, then an
    overstress while the loose packing is set moving); the ramp gives the loosest states the
    lowest rates."""
    speed = sim.strain_rate * box_length
    return WallProgramme.triaxial(speed, sim.start_ramp_strain / sim.strain_rate,
                                  axes=moving_axes(sim))


def crossing_time(box_length: float, material) -> float:
    """One crossing of the box by the solid's elastic wave, L / c_L (s): the time unit of the
    holds (the granular wave is slower, so a hold spans fewer of its crossings)."""
    return box_length / np.sqrt(material.constrained_modulus / material.density)


def unloading_programme(sim, box_length: float, material, start_time: float,
                        start_velocity) -> tuple[WallProgramme, float]:
    """The walls of a continuous unloading run and the time they start to unload (s): from
    ``start_velocity`` at ``start_time`` to rest over the ramp, ``unloading.dwell`` wave
    crossings at rest, then out to the unloading velocity over the ramp. No dwell: straight
    from the loading velocity to the unloading one (:func:`wall_programme`)."""
    unloading = sim.unloading
    if unloading.dwell <= 0:
        return wall_programme(sim, box_length, unloading.rate_factor, start_time=start_time,
                              direction=-1.0, start_velocity=start_velocity), start_time
    out = wall_programme(sim, box_length, unloading.rate_factor, direction=-1.0)
    crossing = crossing_time(box_length, material)
    # no ramp configured: a change of velocity within a millionth of a crossing
    ramp = max(sim.ramp_strain / (sim.strain_rate * unloading.rate_factor), 1e-6 * crossing)
    stop = start_time + ramp
    release = stop + unloading.dwell * crossing
    rest = np.zeros(6)
    times = [start_time, stop, release, release + ramp]
    velocities = [np.asarray(start_velocity, float), rest, rest, out.velocities[-1]]
    return WallProgramme(np.array(times), np.vstack(velocities)), release


def stop_programme(state, unloading, crossing: float) -> WallProgramme:
    """The walls of ``state`` (a FemState) decelerating linearly to rest over
    ``unloading.stop_crossings`` wave crossings (within a millionth of a crossing at 0): how
    an unloading, and a triaxial test, start from a ρmax state."""
    ramp = max(unloading.stop_crossings, 1e-6) * crossing
    return WallProgramme(np.array([state.time, state.time + ramp]),
                         np.vstack([state.wall_velocity, np.zeros(6)]))


def wall_pulse(start_time: float, duration: float, distances) -> WallProgramme:
    """Each wall moved by its ``distances`` (6, m, signed along +e_k) in a triangular velocity
    pulse over ``duration`` (rest at both ends, no shock)."""
    v = 2.0 * np.asarray(distances, dtype=np.float64) / duration
    rest = np.zeros(6)
    return WallProgramme(np.array([start_time, start_time + 0.5 * duration,
                                   start_time + duration]), np.vstack([rest, v, rest]))


def stair_programme(sim, start_time: float, duration: float, box_size, density: float,
                    new_density: float) -> WallProgramme:
    """Moving walls out so that the bulk density goes from ``density`` to ``new_density``, in
    one :func:`wall_pulse`."""
    axes = moving_axes(sim)
    stretch = (density / new_density) ** (1.0 / len(axes))
    distances = np.zeros(6)
    for k in axes:
        distances[2 * k + 1] = box_size[k] * (stretch - 1.0)
    return wall_pulse(start_time, duration, distances)
