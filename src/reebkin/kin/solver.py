"""Damped Newton least squares (Levenberg-Marquardt) on any parameterisation.

Used by the articulated fits (:mod:`reebkin.kin.refine`) and by the starting
shapes of their rigid groups (:mod:`reebkin.kin.articulation`); the state is
anything the caller's ``advance`` can step.
"""

import numpy as np

__all__ = ["levenberg_marquardt"]

# Below this length (m) a vector has no direction.
_TINY = 1e-9
# Damping of the first step, in Marquardt's scaling (the diagonal of J^T J, which weighs the
# root's metres against the rotations' radians), and the damping past which no descent is
# left to find: the fit sits at a minimum to working precision.
_DAMPING_START = 1e-3
_DAMPING_MAX = 1e10
# Damping never drops below this, so that a step stays defined where the Hessian is singular
# (a link's twist about its own axis moves nothing but the subtree its children could turn).
_DAMPING_MIN = 1e-9


def levenberg_marquardt(evaluate, advance, state, *, step_tol, cost_rtol, max_steps,
                         cost_tol=0.0):
    """The state that minimises ``|r|^2`` by damped Newton steps from `state`.

    ``evaluate(state)`` gives (points, residuals r, Jacobian J of r in the
    step, second-order part S of the Hessian or None) and
    ``advance(state, step)`` the state after a step. The model Hessian
    ``J^T J + S`` (Gauss-Newton where S is None) is taken with its
    eigenvalues by magnitude, in Marquardt's scaling, plus the damping: a
    saddle-free Newton step (Dauphin et al. 2014), which leaves a saddle
    along its negative curvature instead of crawling from it. The damping
    follows the gain ratio of each step (Nielsen 1999), which keeps it from
    swinging between accepted and rejected steps. Stops once a step moves
    no point by more than `step_tol`, lowers the cost by less than
    `cost_rtol` of it, or brings it to `cost_tol`; or after `max_steps`.
    """
    x, r, jac, curv = evaluate(state)
    cost = r @ r
    damping, grow = _DAMPING_START, 2.0
    for _ in range(max_steps):
        grad = jac.T @ r
        if cost <= cost_tol or not np.any(grad):
            break
        gauss = jac.T @ jac
        hess = gauss if curv is None else gauss + curv
        diag = np.diag(gauss)
        scale = np.sqrt(np.maximum(diag, _TINY * max(np.max(diag), _TINY)))
        eig, vec = np.linalg.eigh(hess / np.outer(scale, scale))
        along = vec.T @ (grad / scale)
        while damping <= _DAMPING_MAX:
            step = -(vec @ (along / (np.abs(eig) + damping))) / scale
            new = advance(state, step)
            x_new, r_new, jac_new, curv_new = evaluate(new)
            cost_new = r_new @ r_new
            predicted = -(2.0 * grad @ step + step @ hess @ step)
            if cost_new < cost and predicted > 0.0:
                break
            damping *= grow
            grow *= 2.0
        else:
            break
        gain = (cost - cost_new) / predicted
        damping = max(damping * max(1.0 / 3.0, 1.0 - (2.0 * gain - 1.0) ** 3), _DAMPING_MIN)
        grow = 2.0
        moved = np.max(np.abs(x_new - x))
        drop = cost - cost_new
        state, x, r, jac, curv, cost = new, x_new, r_new, jac_new, curv_new, cost_new
        if moved <= step_tol or drop <= cost_rtol * (cost + drop):
            break
    return state, x
