"""Minimum-time parameterisation of a given joint-space path (CasADi + IPOPT).

The convex formulation of Verscheure et al. (2009): along a path q(s), s in [0, 1], the torque is
tau = m(s) s_ddot + c(s) s_dot^2 + g(s) with m = M(q) q', c = M(q) q'' + C(q, q') q' and g = G(q),
linear in a = s_ddot and b = s_dot^2. On a grid s_0..s_G with b_i at the points and a_i
constant on each interval (b_{i+1} = b_i + 2 a_i ds_i), the duration
sum 2 ds_i / (sqrt(b_i) + sqrt(b_{i+1})) is convex in b and every constraint is linear: the
torque limits (times a margin) at each grid point and the velocity limits q'^2 b <= qd_max^2.
The path is the not-a-knot cubic spline through the waypoints over their normalised chord
length, the same interpolation as toppra's ``SplineInterpolator``, so the two can be compared.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import casadi
import numpy as np
from scipy.interpolate import CubicSpline

from puma_gym import formulas
from puma_gym.planning.results import PlanResult, PlanStatus, ipopt_options, path_parameter_trajectory, solve_nlp
from puma_gym.robot import Puma
from puma_gym.trajectories import JOINT, Trajectory
from puma_gym.validation import check_count, check_rows, is_real


@dataclass(frozen=True)
class PathOptions:
    """Options of the minimum-time path parameterisation.

    Attributes:
        gridpoints: number of grid points G + 1 along s (default: max(101, 2 x waypoints)).
        torque_margin: plan within this fraction of the torque limits.
        max_iterations, tolerance: IPOPT's iteration limit and convergence tolerance.
    """

    gridpoints: int | None = None
    torque_margin: float = 0.95
    max_iterations: int = 500
    tolerance: float = 1e-9

    def __post_init__(self) -> None:
        if self.gridpoints is not None:
            object.__setattr__(self, "gridpoints", check_count(self.gridpoints, "gridpoints", 3))
        if not (is_real(self.torque_margin) and 0.0 < self.torque_margin <= 1.0):
            raise ValueError(f"torque_margin must be in (0, 1], got {self.torque_margin!r}")
        object.__setattr__(self, "max_iterations", check_count(self.max_iterations, "max_iterations"))
        if not (is_real(self.tolerance) and 0.0 < self.tolerance < 1.0):
            raise ValueError(f"tolerance must be a number in (0, 1), got {self.tolerance!r}")
        # Plain floats: the NLP cache is keyed by them.
        object.__setattr__(self, "torque_margin", float(self.torque_margin))
        object.__setattr__(self, "tolerance", float(self.tolerance))


class JointPath:
    """A geometric joint path q(s), s in [0, 1]: the not-a-knot cubic spline through waypoints.

    The waypoints sit at ``knots`` along s: given, or by default spaced by their chord length in
    joint space, normalised to [0, 1]; toppra's ``SplineInterpolator`` takes the same knots.
    """

    def __init__(self, waypoints: np.ndarray, knots: np.ndarray | None = None) -> None:
        points, single = check_rows(waypoints, "path_q", 3)
        if single or len(points) < 2:
            raise ValueError(f"path_q must be (N >= 2, 3) joint angles, got shape {np.shape(waypoints)}")
        chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
        if not np.all(np.diff(chord) > 0.0):
            raise ValueError("path_q must not repeat a waypoint (the path would stop and reverse there)")
        if knots is None:
            knots = chord / chord[-1]
        knots = np.asarray(knots, dtype=np.float64)
        valid = knots.shape == (len(points),) and knots[0] == 0.0 and knots[-1] == 1.0 and np.all(np.diff(knots) > 0)
        if not valid:
            raise ValueError(f"knots must be {len(points)} strictly increasing values from 0 to 1")
        self.waypoints = points
        self.knots = knots
        self.length = float(chord[-1])  # rad, chord length in joint space
        bc = "not-a-knot" if len(points) > 3 else "natural"
        self._spline = CubicSpline(self.knots, points, bc_type=bc)
        self._first, self._second = self._spline.derivative(1), self._spline.derivative(2)

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q(s), q'(s), q''(s), each (len(s), 3)."""
        return self._spline(s), self._first(s), self._second(s)


class ParameterizedPath(Trajectory):
    """A joint path followed with the time law s(t): q = q(s), qd = q' s_dot, qdd = q'' s_dot^2 + q' s_ddot."""

    def __init__(self, path: JointPath, law: Trajectory) -> None:
        super().__init__(law.duration, JOINT)
        self.path, self.law = path, law

    def _evaluate_one(self, t: float) -> tuple[list[float], list[float], list[float]]:
        q, qd, qdd = self._evaluate_many(np.array([t]))
        return q[0].tolist(), qd[0].tolist(), qdd[0].tolist()

    def _evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s, sd, sdd = (v[:, :1] for v in self.law._evaluate_many(t))
        q, first, second = self.path(np.clip(s[:, 0], 0.0, 1.0))
        return q, first * sd, second * sd**2 + first * sdd


@dataclass(frozen=True)
class PathPlanResult(PlanResult):
    """A ``PlanResult`` of a path parameterisation, plus the path and its time law.

    Attributes:
        s, sd, sdd: (G + 1,) the path parameter at the grid, its rate (1/s) and the constant
            acceleration of the interval starting there (1/s^2).
        path: the ``JointPath`` that was parameterised.
    """

    s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sdd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    path: JointPath | None = None
    _law: Trajectory | None = field(default=None, repr=False, compare=False)

    def path_parameter(self) -> Trajectory:
        """s(t) in [0, 1] as a PATH trajectory (exact: piecewise quadratic in t)."""
        if not self.success or self._law is None:
            raise ValueError(f"no time law: the plan ended with status {self.status.name} ({self.message})")
        return self._law


def _coefficients(robot: Puma, q: np.ndarray, first: np.ndarray, second: np.ndarray):
    """m, c, g of tau = m s_ddot + c s_dot^2 + g at each grid point, each (G + 1, 3).

    One vectorised pass of the model's formulas over the grid (the NUMPY backend): m = M(q) q',
    g = G(q) and c = ID(q, q', q'') - G(q) = M q'' + C(q, q') q'.
    """
    p = robot.params
    kin = formulas.kinematics(p, list(q.T), formulas.NUMPY)
    mass = formulas.mass_matrix_at(p, kin)
    m = np.stack(formulas.matvec_3x3(mass, list(first.T)), axis=1)
    g = np.stack(np.broadcast_arrays(*formulas.gravity_at(p, kin)), axis=1)
    c = np.stack(formulas.inverse_dynamics_at(p, kin, list(first.T), list(second.T)), axis=1) - g
    return m, c, g


@functools.lru_cache(maxsize=16)
def _path_solver(count: int, max_iterations: int, tolerance: float):
    """The parameterisation NLP for a grid of ``count`` points, built once (CasADi Function reuse).

    Parameters: ds (G), then m, c, g (each 3 (G + 1), joint-major) and 1 / allowed torque (3).
    Variables: b at the interior grid points (b = 0 at both ends: rest to rest) and a on every
    interval; the ends enter as constants, so sqrt(b) is never differentiated at 0.
    """
    intervals = count - 1
    b_inner = casadi.MX.sym("b", count - 2)
    a = casadi.MX.sym("a", intervals)
    ds = casadi.MX.sym("ds", intervals)
    m, c, g = (casadi.MX.sym(name, count, 3) for name in ("m", "c", "g"))
    inverse_allowed = casadi.MX.sym("inverse_allowed", 3)
    b = casadi.vertcat(0.0, b_inner, 0.0)
    duration = casadi.sum1(2.0 * ds / (casadi.sqrt(b[:-1]) + casadi.sqrt(b[1:])))
    a_stage = casadi.vertcat(a, a[-1])  # the last grid point takes the last interval's acceleration
    torque = [(m[:, j] * a_stage + c[:, j] * b + g[:, j]) * inverse_allowed[j] for j in range(3)]
    parameters = casadi.vertcat(ds, casadi.vec(m), casadi.vec(c), casadi.vec(g), inverse_allowed)
    return casadi.nlpsol(
        "min_time_path",
        "ipopt",
        {
            "x": casadi.vertcat(b_inner, a),
            "p": parameters,
            "f": duration,
            "g": casadi.vertcat(b[1:] - b[:-1] - 2.0 * ds * a, *torque),
        },
        ipopt_options(max_iterations, tolerance),
    )


def min_time_path(
    robot: Puma, path_q: np.ndarray, knots: np.ndarray | None = None, **options: object
) -> PathPlanResult:
    """The fastest rest-to-rest traversal of the joint path through ``path_q`` (N, 3) rad.

    ``knots`` place the waypoints along s in [0, 1] (default: normalised chord length).
    ``options`` are the fields of ``PathOptions`` (gridpoints, torque_margin, max_iterations,
    tolerance). The duration is the optimum of the discretised problem on that grid.

    Returns:
        A ``PathPlanResult``: SOLVED with the grid nodes, ``trajectory()`` and ``path_parameter()``,
        or INFEASIBLE / MAX_ITERATIONS / FAILED with a message. Never raises from inside IPOPT.

    Raises:
        ValueError: for a malformed path, waypoints outside the joint limits, or bad options.
    """
    if not isinstance(robot, Puma):
        raise ValueError(f"robot must be a Puma, got {type(robot).__name__}")
    settings = PathOptions(**options)
    path = JointPath(path_q, knots)
    limits = robot.joint_limits
    outside = np.flatnonzero(np.any((path.waypoints < limits[:, 0]) | (path.waypoints > limits[:, 1]), axis=1))
    if outside.size:
        k = outside[0]
        raise ValueError(
            f"path_q[{k}] = {path.waypoints[k].tolist()} lies outside the joint limits {limits.tolist()} rad"
        )
    count = settings.gridpoints or max(101, 2 * len(path.waypoints))
    grid = np.linspace(0.0, 1.0, count)
    q, first, second = path(grid)
    m, c, g = _coefficients(robot, q, first, second)
    allowed = settings.torque_margin * robot.torque_limits
    if np.any(np.abs(g) > allowed):
        i, joint = np.unravel_index(np.argmax(np.abs(g) / allowed), g.shape)
        return PathPlanResult.failure(
            PlanStatus.INFEASIBLE,
            f"the torque limits at margin {settings.torque_margin} cannot hold the arm against gravity at "
            f"s = {grid[i]:.3f}: joint {joint} needs {abs(g[i, joint]):.2f} N m, allowed {allowed[joint]:.2f} N m",
        )

    intervals = count - 1
    ds = np.diff(grid)
    speed_cap = np.min(robot.velocity_limits**2 / np.maximum(first**2, 1e-300), axis=1)
    guess_b = 0.5 * np.minimum(speed_cap[1:-1], 1.0)
    parameters = np.concatenate([ds, m.T.ravel(), c.T.ravel(), g.T.ravel(), 1.0 / allowed])
    outcome = solve_nlp(
        _path_solver(count, settings.max_iterations, settings.tolerance),
        p=parameters,
        x0=np.concatenate([guess_b, np.zeros(intervals)]),
        lbx=np.concatenate([np.zeros(count - 2), np.full(intervals, -np.inf)]),
        ubx=np.concatenate([speed_cap[1:-1], np.full(intervals, np.inf)]),
        lbg=np.concatenate([np.zeros(intervals), -np.ones(3 * count)]),
        ubg=np.concatenate([np.zeros(intervals), np.ones(3 * count)]),
    )
    failure = outcome.failure(PathPlanResult)
    if failure is not None:
        return failure
    values, message, iterations, elapsed = outcome.values, outcome.message, outcome.iterations, outcome.solve_time
    squared = np.concatenate([[0.0], np.maximum(values[: count - 2], 0.0), [0.0]])
    # s_ddot from the b grid itself (equal to the solver's a up to its tolerance), so that s(t)
    # passes every grid point and ends exactly at s = 1.
    acceleration = np.diff(squared) / (2.0 * ds)
    sd = np.sqrt(squared)
    times = np.concatenate([[0.0], np.cumsum(2.0 * ds / (sd[:-1] + sd[1:]))])
    sdd = np.concatenate([acceleration, acceleration[-1:]])
    law = path_parameter_trajectory(times, grid, sd, sdd)
    return PathPlanResult(
        status=PlanStatus.SOLVED,
        message=message,
        times=times,
        q=q,
        qd=first * sd[:, None],
        qdd=second * squared[:, None] + first * sdd[:, None],
        tau=m * sdd[:, None] + c * squared[:, None] + g,
        duration=float(times[-1]),
        iterations=iterations,
        solve_time=elapsed,
        _trajectory=ParameterizedPath(path, law),
        s=grid,
        sd=sd,
        sdd=sdd,
        path=path,
        _law=law,
    )


__all__ = ["JointPath", "ParameterizedPath", "PathOptions", "PathPlanResult", "min_time_path"]
