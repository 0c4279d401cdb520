"""Velocity control toward a point: braking-limited speeds and pure pursuit (unicycle, plain floats).

Shared by the robot interface's path tracker (:mod:`semnav.robot.commands`) and the simulator's
stand-in for a navigation stack (:mod:`semnav.sim.continuous`), so both drive alike. Planar frame
of the caller: metres, radians CCW; velocities forward m/s and yaw rate rad/s.
"""

from __future__ import annotations

import math


def approach_speed(remaining: float, vmax: float, decel: float, dt: float) -> float:
    """Signed speed toward a target ``remaining`` away (metres or radians): at most ``vmax``, slow enough
    to brake at ``decel`` before it, and no faster than landing on it in one ``dt`` step.

    >>> approach_speed(1.0, 0.5, 1.0, 0.05), approach_speed(-0.01, 0.5, 1.0, 0.05)
    (0.5, -0.2)
    """
    a = abs(remaining)
    v = min(vmax, math.sqrt(2.0 * decel * a), a / dt if dt > 0 else vmax)
    return math.copysign(v, remaining)


def pursuit_twist(x: float, y: float, yaw: float, target: tuple[float, float], to_end_m: float, vmax: float,
                  wmax: float, decel: float, angular_decel: float, rotate_in_place_rad: float,
                  dt: float) -> tuple[float, float]:
    """(v, w) from pose ``(x, y, yaw)`` toward the lookahead point ``target``, stopping ``to_end_m`` ahead.

    Turns in place while ``target`` is more than ``rotate_in_place_rad`` off the heading; else drives at
    a braking-limited speed scaled by the cosine of the heading error, on pure pursuit's arc
    (curvature ``2 sin(alpha) / distance``), the yaw rate within ``wmax``.
    """
    dx, dy = target[0] - x, target[1] - y
    dist = math.hypot(dx, dy)
    if dist < 1e-3:
        return 0.0, 0.0
    alpha = (math.atan2(dy, dx) - yaw + math.pi) % (2.0 * math.pi) - math.pi
    if abs(alpha) > rotate_in_place_rad:
        return 0.0, approach_speed(alpha, wmax, angular_decel, dt)
    v = max(approach_speed(to_end_m, vmax, decel, dt), 0.0) * max(math.cos(alpha), 0.0)
    w = 2.0 * v * math.sin(alpha) / dist
    return v, max(-wmax, min(wmax, w))


__all__ = ["approach_speed", "pursuit_twist"]
