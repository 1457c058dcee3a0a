"""Initial guesses of the local planner: braking / PD rollouts and shifted plans."""

from __future__ import annotations

import casadi as ca
import numpy as np

from rattle6d.dynamics import rigid_body as rb
from rattle6d.dynamics.state import rotation_world_body
from rattle6d.planning.local.model import InformationModel


def pd_rollout(
    model: InformationModel,
    x_start: np.ndarray,
    target: np.ndarray | None,
    named: np.ndarray,
    eta: np.ndarray,
    u_max: np.ndarray,
    dt_s: float,
    steps: int,
    period_s: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Roll out a saturated critically damped PD law toward ``target`` (or brake).

    A dynamically consistent start for the NLP (the straight-line guess sends
    fatrop into restoration). ``target=None`` brakes to rest in place.

    Args:
        model: Planner model (its numeric step).
        x_start: Start state.
        target: Target state, or ``None`` to brake.
        named: Named parameters (mass and principal inertia set the gains).
        eta: Parameters the step takes.
        u_max: Input bounds.
        dt_s: Step [s].
        steps: Number of steps.
        period_s: Natural period of the law [s].

    Returns:
        ``(states (steps+1, nx), inputs (steps, nu))``.
    """
    dyn = model.dynamics
    mode = model.mode
    omega = 2 * np.pi / period_s
    mass = named[0]
    inertia = np.asarray(named[mode.moments], dtype=float)
    x = np.asarray(x_start, dtype=float).copy()
    states, inputs = [x.copy()], []
    npos = mode.n_lin
    for _ in range(steps):
        v, w = x[mode.velocity], x[mode.angular_velocity]
        if target is None:
            e_pos, e_att = np.zeros(npos), np.zeros(inertia.size)
            v_ref, w_ref = np.zeros_like(v), np.zeros_like(w)
            kp = 0.0
        else:
            d = dyn.difference(x, target)
            rot = rotation_world_body(mode, x)[:npos, :npos]
            e_pos = rot.T @ d[:npos]
            e_att = d[npos : npos + inertia.size]
            v_ref, w_ref = target[mode.velocity], target[mode.angular_velocity]
            kp = omega**2
        force = mass * (kp * e_pos - 2 * omega * (v - v_ref))
        torque = inertia * (kp * e_att - 2 * omega * (w - w_ref))
        u = np.clip(np.r_[force, torque], -u_max, u_max)
        x = model.dynamics_step(x, u, eta, dt_s)
        states.append(x.copy())
        inputs.append(u)
    return np.array(states), np.array(inputs)


def shifted(
    states: np.ndarray, inputs: np.ndarray, x_start: np.ndarray, model: InformationModel
) -> tuple[np.ndarray, np.ndarray, int]:
    """The previous plan shifted to the stage closest to ``x_start``, padded at the end.

    The closest stage minimises the tangent distance (position and velocity).
    The end is padded with the last state and zero input; stage 0 is replaced
    by ``x_start``.

    Returns:
        ``(states, inputs, shift)``.
    """
    dyn = model.dynamics
    dist = [np.linalg.norm(dyn.difference(s, x_start)) for s in states]
    shift = int(np.argmin(dist))
    n = inputs.shape[0]
    new_states = np.vstack([states[shift:], np.repeat(states[-1:], shift, axis=0)])
    new_inputs = np.vstack([inputs[shift:], np.zeros((shift, inputs.shape[1]))])[:n]
    new_states = new_states[: n + 1].copy()
    new_states[0] = x_start
    return new_states, new_inputs, shift


def pd_rollout_function(
    model: InformationModel, dt_s: float, steps: int, period_s: float
) -> ca.Function:
    """:func:`pd_rollout` toward a target as one CasADi Function (built once, ~10x faster).

    Returns:
        ``(x_start, target, named, eta, u_max) -> (states (nx, steps), inputs (nu, steps))``,
        the states after each step (``x_start`` excluded).
    """
    dyn, mode = model.dynamics, model.mode
    nx = model.nx
    x, target = ca.MX.sym("x", nx), ca.MX.sym("target", nx)
    named, eta = ca.MX.sym("named", dyn.ntheta), ca.MX.sym("eta", model.neta)
    lim = ca.MX.sym("u_max", model.nu)
    omega = 2 * np.pi / period_s
    npos = mode.n_lin
    inertia = named[mode.moments]
    if mode.planar:
        c, s = ca.cos(x[2]), ca.sin(x[2])
        rot = ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))
    else:
        rot = rb.quaternion_to_rotation(x[3:7] / ca.norm_2(x[3:7]))
    d = dyn.difference_fn(x, target)
    e_pos, e_att = rot.T @ d[:npos], d[npos : npos + mode.n_ang]
    v, w = x[mode.velocity], x[mode.angular_velocity]
    v_ref, w_ref = target[mode.velocity], target[mode.angular_velocity]
    force = named[0] * (omega**2 * e_pos - 2 * omega * (v - v_ref))
    torque = inertia * (omega**2 * e_att - 2 * omega * (w - w_ref))
    u = ca.fmin(ca.fmax(ca.vertcat(force, torque), -lim), lim)
    x_next = model.step(x, u, eta, dt_s)
    one = ca.Function("pd_step", [x, target, named, eta, lim], [x_next, u])
    return one.mapaccum("pd_rollout", steps, [0], [0])
