"""Minimum-time point-to-point motion on the full rigid-body dynamics (CasADi + IPOPT, or FATROP).

From rest (or a given velocity) at q0 to rest at qf, subject to the torque limits (times a
margin), the velocity limits (unless turned off) and the joint limits, with free final time. Transcription: direct
multiple shooting with piecewise-constant joint acceleration on N equal intervals, integrated exactly
(q_{k+1} = q_k + h qd_k + h^2/2 a_k, qd_{k+1} = qd_k + h a_k), the torque of the CasADi model
(``puma_gym.symbolic``: the formulas that the tests prove equal to MuJoCo's), plus the joint
friction of the friction plant if asked (``formulas.joint_friction``), bounded at both ends of
every interval. The NLP is one interval's SX function mapped over the N intervals, its numeric
options (torque margin, friction scale and smoothing, torque-rate weight) parameters; its functions
are compiled C, cached per machine (``planning.compiled``: a new process loads them in milliseconds
instead of building the NLP), or without a compiler evaluated by CasADi. Each solve is
warm-started from the computeTf cubic.

``solver="fatrop"`` solves the same transcription with FATROP, which factorises the KKT system
stage by stage (a Riccati recursion) instead of as one sparse matrix. It needs the NLP written in
stages (``stage_function``): the variables ordered x_0, u_0, x_1, u_1, ..., x_N with the state
x_k = (q_k, qd_k, T_k) and the control u_k = qdd_k, the duration a state that every stage carries
(T_{k+1} = T_k), each stage's dynamics x_{k+1} - F(x_k, u_k) = 0 followed by its torque bounds,
written on its own variables (the torque at the interval's end at the integrated state F(x_k, u_k)).
The torque-rate penalty couples neighbouring stages' controls and is IPOPT's alone.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi
import numpy as np

from puma_gym import formulas
from puma_gym.models import FRICTION_SCALE_RANGE
from puma_gym.parameters import PumaParameters
from puma_gym.planning.compiled import ipopt_solver, nlp_solver
from puma_gym.planning.results import (
    PlanResult,
    PlanStatus,
    constant_acceleration_trajectory,
    fatrop_options,
    ipopt_options,
    solve_nlp,
)
from puma_gym.robot import Puma
from puma_gym.symbolic import casadi_model
from puma_gym.trajectories import cubic, hold, min_duration
from puma_gym.validation import check_count, check_finite, check_vector

# rad/s: the Coulomb friction's sign is planned as tanh(qd / FRICTION_SMOOTHING). Sharper moves the
# optimum by less than the solver's scatter and costs IPOPT iterations (18 at 0.01, 51 at 0.001 for home -> ready).
FRICTION_SMOOTHING = 0.01
# The NLP's parameters: the torques' scale (3), the friction scale, its smoothing, the torque-rate weight.
PARAMETERS = 6
# Bump when the NLP's formulation changes: the compiled libraries of the old one are then not loaded.
FORMULATION = 1
# The NLP solvers the planner can use (``PointToPointOptions.solver``).
SOLVERS = ("ipopt", "fatrop")
# 1/s: FATROP minimises this times the duration. Its barrier parameter only decreases (IPOPT's adaptive
# rule is not in it), and with the duration's own gradient (1) the barrier's pull left the duration
# up to 5e-4 of itself long at tolerance 1e-6; at 10 it is within 1e-4 and the slowest solves of 20
# random goals took 128 iterations instead of 208 (at 100: 1e-6, but twice the iterations home -> ready).
FATROP_DURATION_WEIGHT = 10.0
# FATROP's stage: the state x_k = (q_k, qd_k, T_k) and the control u_k = qdd_k.
STATE, CONTROL = 7, 3


@dataclass(frozen=True)
class PointToPointOptions:
    """Options of the minimum-time point-to-point problem.

    Attributes:
        intervals: N, the number of shooting intervals.
        torque_margin: plan within this fraction of the torque limits (headroom for a tracker).
        torque_rate_weight: weight of the torque-jump penalty sum(((tau_k+ - tau_k-) / limit)^2) / N,
            added to the duration (s) against bang-bang chatter; 0 turns it off.
        max_iterations: IPOPT's iteration limit.
        tolerance: IPOPT's convergence tolerance (1e-6 moves the duration by about 1e-5 of itself from 1e-8).
        velocity_limits: bound the joint speeds by the robot's velocity limits (the trajectory
            generators' limits); False leaves only the torque and joint limits, the arm's physical ones.
        friction_scale: the motors also overcome the model file's joint friction times this, in
            ``FRICTION_SCALE_RANGE`` (0: the rigid-body arm alone): the plan of the friction plant,
            its torques ``inverse_dynamics + formulas.joint_friction``.
        friction_smoothing: eps, rad/s, of the Coulomb friction's smooth sign tanh(qd / eps).
        solver: "ipopt" (the default) or "fatrop", the structure-exploiting interior-point solver
            (the same problem in stages: ``stage_function``); FATROP has no torque-rate penalty.
    """

    intervals: int = 100
    torque_margin: float = 0.95
    torque_rate_weight: float = 0.0
    max_iterations: int = 500
    tolerance: float = 1e-6
    velocity_limits: bool = True
    friction_scale: float = 0.0
    friction_smoothing: float = FRICTION_SMOOTHING
    solver: str = "ipopt"

    def __post_init__(self) -> None:
        for name, minimum in (("intervals", 2), ("max_iterations", 1)):
            object.__setattr__(self, name, check_count(getattr(self, name), name, minimum))
        margin, weight, tolerance = (
            check_finite(getattr(self, name), name) for name in ("torque_margin", "torque_rate_weight", "tolerance")
        )
        if not 0.0 < margin <= 1.0:
            raise ValueError(f"torque_margin must be in (0, 1], got {margin!r}")
        if not weight >= 0.0:
            raise ValueError(f"torque_rate_weight must be >= 0, got {weight!r}")
        if not 0.0 < tolerance < 1.0:
            raise ValueError(f"tolerance must be in (0, 1), got {tolerance!r}")
        if not isinstance(self.velocity_limits, bool):
            raise ValueError(f"velocity_limits must be True or False, got {self.velocity_limits!r}")
        for name, value in (("torque_margin", margin), ("torque_rate_weight", weight), ("tolerance", tolerance)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "friction_scale", FRICTION_SCALE_RANGE.check(self.friction_scale, "friction_scale"))
        smoothing = check_finite(self.friction_smoothing, "friction_smoothing")
        if not smoothing > 0.0:
            raise ValueError(f"friction_smoothing must be > 0 rad/s, got {smoothing!r}")
        object.__setattr__(self, "friction_smoothing", smoothing)
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {', '.join(map(repr, SOLVERS))}, got {self.solver!r}")
        if self.solver == "fatrop" and weight > 0.0:
            raise ValueError(
                "torque_rate_weight > 0 needs solver='ipopt': the torque-jump penalty couples neighbouring "
                "stages' controls, which FATROP's stage structure cannot hold"
            )


class PointToPointPlanner:
    """The minimum-time NLP for one robot and set of options, built once and solved many times."""

    def __init__(self, robot: Puma, options: PointToPointOptions | None = None) -> None:
        if not isinstance(robot, Puma):
            raise ValueError(f"robot must be a Puma, got {type(robot).__name__}")
        self.robot = robot
        self.options = options or PointToPointOptions()
        self._build()

    def _build(self) -> None:
        n, robot, options = self.options.intervals, self.robot, self.options
        # One interval's constraints as an SX function, mapped over the N intervals: the NLP's functions
        # are one loop (C code that compiles in seconds, ``planning.compiled``), not N copies.
        interval = interval_function(robot, n)
        duration = casadi.MX.sym("T")
        q = casadi.MX.sym("q", 3, n + 1)
        qd = casadi.MX.sym("qd", 3, n + 1)
        qdd = casadi.MX.sym("qdd", 3, n)
        # The options that are numbers are the NLP's parameters, so one compiled NLP serves them all.
        parameters = casadi.MX.sym("p", PARAMETERS)
        torque_scale, friction, smoothing = parameters[:3], parameters[3], parameters[4]
        gaps, scaled, tau_start, tau_end = interval.map(n)(
            duration, q[:, :-1], qd[:, :-1], q[:, 1:], qd[:, 1:], qdd, torque_scale, friction, smoothing
        )
        # The planner's own layout of the variables (both solvers' bounds, first guess and result are
        # written in it): the duration, the nodes' q and qd, the intervals' accelerations.
        variables = casadi.vertcat(duration, casadi.vec(q), casadi.vec(qd), casadi.vec(qdd))
        self._parameters = np.concatenate(
            [
                1.0 / (options.torque_margin * robot.torque_limits),
                [options.friction_scale, options.friction_smoothing, options.torque_rate_weight],
            ]
        )
        key = {"problem": "min_time_point_to_point", "version": FORMULATION, "robot": robot.params, "intervals": n}
        if options.solver == "fatrop":
            self._nlp = _fatrop_nlp(robot, options, key)
        else:
            rate = options.torque_rate_weight > 0.0
            objective = duration
            if rate:
                limits = casadi.repmat(casadi.DM(1.0 / robot.torque_limits), 1, n - 1)
                jumps = (tau_start[:, 1:] - tau_end[:, :-1]) * limits
                objective = objective + parameters[5] * casadi.sumsqr(jumps) / n
            constraints = casadi.vertcat(casadi.vec(gaps), casadi.vec(scaled))
            nlp = {"x": variables, "p": parameters, "f": objective, "g": constraints}
            self._nlp = _ipopt_nlp(nlp, options, {**key, "torque_rate": rate})
        self._solver = self._nlp.solver
        self._torques = casadi.Function("node_torques", [variables, parameters], [tau_start, tau_end])
        limits = robot.joint_limits
        speed = robot.velocity_limits if options.velocity_limits else np.full(3, np.inf)
        lower = np.concatenate([[1e-3], np.tile(limits[:, 0], n + 1), np.tile(-speed, n + 1)])
        upper = np.concatenate([[60.0], np.tile(limits[:, 1], n + 1), np.tile(speed, n + 1)])
        rest = np.zeros((3, n + 1), dtype=bool)
        rest[:, [0, n]] = True  # start and end at rest
        velocity_lower, velocity_upper = lower[1 + 3 * (n + 1) :], upper[1 + 3 * (n + 1) :]
        velocity_lower[rest.T.ravel()] = 0.0
        velocity_upper[rest.T.ravel()] = 0.0
        self._variable_lower = np.concatenate([lower, np.full(3 * n, -np.inf)])
        self._variable_upper = np.concatenate([upper, np.full(3 * n, np.inf)])

    def initial_guess(self, q0: np.ndarray, qf: np.ndarray) -> np.ndarray:
        """The decision vector of the computeTf cubic (feasible by the limits' design), sampled at the nodes."""
        n = self.options.intervals
        duration = min_duration(q0, qf, self.robot.velocity_limits, self.robot.acceleration_limits)
        point = cubic(q0, qf, duration).at(np.linspace(0.0, duration, n + 1))
        acceleration = np.diff(point.qd, axis=0) / (duration / n)
        return np.concatenate([[duration], point.q.ravel(), point.qd.ravel(), acceleration.ravel()])

    def solve(
        self, q0: np.ndarray, qf: np.ndarray, *, qd0: np.ndarray | None = None, friction_scale: float | None = None
    ) -> PlanResult:
        """The minimum-time motion from q0 to rest at qf (rad); see ``PlanResult``.

        ``qd0``: the joint velocity at q0, rad/s (None: at rest, the rest-to-rest motion). A moving
        start is what an arm that drifted before its first torque (an action delay), or one that
        replans in mid-motion, begins from. ``friction_scale``: this solve's, in
        ``FRICTION_SCALE_RANGE`` (None: the options'); the same compiled NLP, its friction a parameter.

        Raises:
            ValueError: for q0 or qf of the wrong shape, not finite, or outside the joint limits,
                or a qd0 that is not 3 finite numbers.
        """
        q0, qf = self.robot.check_configuration(q0, "q0"), self.robot.check_configuration(qf, "qf")
        velocity = np.zeros(3) if qd0 is None else check_vector(qd0, "qd0", 3)
        parameters = self._parameters.copy()
        if friction_scale is not None:
            parameters[3] = FRICTION_SCALE_RANGE.check(friction_scale, "friction_scale")
        moving = bool(np.any(velocity != 0.0))
        if np.array_equal(q0, qf) and not moving:
            return _hold_result(self.robot, q0)
        limit = self.options.torque_margin * self.robot.torque_limits
        for name, q in (("start", q0), ("goal", qf)):
            needed = np.abs(self.robot.gravity(q))
            if (name == "goal" or not moving) and np.any(needed > limit):
                joint = int(np.argmax(needed / limit))
                return PlanResult.failure(
                    PlanStatus.INFEASIBLE,
                    f"the torque limits at margin {self.options.torque_margin} cannot hold the arm at the {name}: "
                    f"joint {joint} needs {needed[joint]:.2f} N m against gravity, allowed {limit[joint]:.2f} N m",
                )
        # The endpoints are pinned through the variable bounds (held exactly: below).
        lower, upper = self._variable_lower.copy(), self._variable_upper.copy()
        n = self.options.intervals
        for node, q in ((0, q0), (n, qf)):
            lower[1 + 3 * node : 4 + 3 * node] = q
            upper[1 + 3 * node : 4 + 3 * node] = q
        start_velocity = slice(1 + 3 * (n + 1), 4 + 3 * (n + 1))
        lower[start_velocity], upper[start_velocity] = velocity, velocity
        nlp = self._nlp
        outcome = solve_nlp(
            nlp.solver,
            iteration_limit=self.options.max_iterations,
            x0=self.initial_guess(q0, qf)[nlp.gather],
            lbx=np.where(nlp.copies, -np.inf, lower[nlp.gather]),
            ubx=np.where(nlp.copies, np.inf, upper[nlp.gather]),
            lbg=nlp.constraint_lower,
            ubg=nlp.constraint_upper,
            p=parameters,
        )
        failure = outcome.failure()
        if failure is not None:
            return failure
        # IPOPT takes the pinned variables out of the problem; FATROP keeps them as equality constraints,
        # met to its tolerance (5e-10 rad): set to their values, the endpoints hold exactly for both.
        values = np.where(lower == upper, lower, outcome.values[nlp.scatter])
        return self._result(values, parameters, outcome.message, outcome.iterations, outcome.solve_time)

    def solver_stats(self) -> dict[str, object]:
        """The last solve's statistics as CasADi reports them (``nlpsol``'s ``stats()``: the solver's
        return status and iterations, and ``t_wall_nlp_*``, the wall time in each NLP function, s;
        FATROP's own timings under "fatrop")."""
        return dict(self._solver.stats())

    def _result(
        self, variables: np.ndarray, parameters: np.ndarray, message: str, iterations: int, elapsed: float
    ) -> PlanResult:
        n = self.options.intervals
        duration = float(variables[0])
        q = variables[1 : 1 + 3 * (n + 1)].reshape(n + 1, 3)
        qd = variables[1 + 3 * (n + 1) : 1 + 6 * (n + 1)].reshape(n + 1, 3)
        qdd = variables[1 + 6 * (n + 1) :].reshape(n, 3)
        tau_start, tau_end = (np.array(t).T for t in self._torques(variables, parameters))
        times = np.linspace(0.0, duration, n + 1)
        trajectory = constant_acceleration_trajectory(times, q, qd, np.vstack([qdd, qdd[-1:]]))
        return PlanResult(
            status=PlanStatus.SOLVED,
            message=message,
            times=times,
            q=q,
            qd=qd,
            qdd=np.vstack([qdd, qdd[-1:]]),
            tau=np.vstack([tau_start, tau_end[-1:]]),
            duration=duration,
            iterations=iterations,
            solve_time=elapsed,
            _trajectory=trajectory,
        )


def interval_function(robot: Puma, intervals: int) -> casadi.Function:
    """One shooting interval of the minimum-time problem, an SX function.

    Inputs: the duration T (s), the nodes' (q, qd) at the interval's start and end, its joint
    acceleration (3,), the torques' scale 1 / (margin * limits) (3,), the friction scale and its
    smoothing (rad/s). Outputs: the exact integration's gaps (6,: zero when the nodes connect), the
    scaled torques at both ends (6,: within [-1, 1]), and the torques at the start and end (3, each,
    N m: ``inverse_dynamics`` plus the friction plant's ``formulas.joint_friction``).
    """
    model = casadi_model(robot)
    duration = casadi.SX.sym("T")
    q0, qd0, q1, qd1, acceleration, scale = (casadi.SX.sym(name, 3) for name in ("q0", "qd0", "q1", "qd1", "a", "s"))
    friction, smoothing = casadi.SX.sym("friction"), casadi.SX.sym("smoothing")
    h = duration / intervals

    def losses(qd: casadi.SX) -> casadi.SX:
        elements = [qd[i] for i in range(3)]
        return casadi.vertcat(*formulas.joint_friction(robot.params, elements, friction, smoothing, casadi))

    tau_start = model.inverse_dynamics(q0, qd0, acceleration) + losses(qd0)
    tau_end = model.inverse_dynamics(q1, qd1, acceleration) + losses(qd1)
    gaps = casadi.vertcat(q1 - q0 - h * qd0 - 0.5 * h**2 * acceleration, qd1 - qd0 - h * acceleration)
    return casadi.Function(
        "interval",
        [duration, q0, qd0, q1, qd1, acceleration, scale, friction, smoothing],
        [gaps, casadi.vertcat(tau_start * scale, tau_end * scale), tau_start, tau_end],
    )


def stage_function(robot: Puma, intervals: int) -> casadi.Function:
    """One stage of the stage-wise (FATROP) transcription, an SX function of that stage's variables only.

    Inputs: the state x_k = (q_k, qd_k, T) (7,: rad, rad/s, and the duration in s, which every stage
    carries), the control u_k = qdd_k (3,: the interval's joint acceleration, rad/s^2), the torques'
    scale 1 / (margin * limits) (3,), the friction scale and its smoothing (rad/s). Outputs: the next state
    F(x_k, u_k) (7,: the exact integration over T / N, the duration passed on) and the scaled torques
    at both ends of the interval (6,: within [-1, 1]), ``interval_function``'s, the end's at F(x_k, u_k)
    rather than at x_{k+1}: the same at a solution, and no constraint then reaches into the next stage.
    """
    interval = interval_function(robot, intervals)
    state, acceleration, scale = casadi.SX.sym("x", STATE), casadi.SX.sym("u", CONTROL), casadi.SX.sym("s", 3)
    friction, smoothing = casadi.SX.sym("friction"), casadi.SX.sym("smoothing")
    q, qd, duration = state[:3], state[3:6], state[6]
    h = duration / intervals
    q_end, qd_end = q + h * qd + 0.5 * h**2 * acceleration, qd + h * acceleration
    _, scaled, _, _ = interval(duration, q, qd, q_end, qd_end, acceleration, scale, friction, smoothing)
    return casadi.Function(
        "stage",
        [state, acceleration, scale, friction, smoothing],
        [casadi.vertcat(q_end, qd_end, duration), scaled],
    )


@dataclass(frozen=True)
class _SolverNlp:
    """A compiled NLP and how its variables map to the planner's layout (T, q (N+1, 3), qd (N+1, 3),
    qdd (N, 3), flattened by rows).

    Attributes:
        solver: the ``nlpsol``.
        gather: (n_x,) for each of the solver's variables, its index in the planner's layout.
        scatter: (1 + 9 N + 6,) for each variable of the planner's layout, its index among the solver's.
        copies: (n_x,) the solver's variables that repeat another (FATROP's per-stage durations past
            the first): unbounded, their equality constraints hold them to the first.
        constraint_lower, constraint_upper: the constraints' bounds.
    """

    solver: casadi.Function
    gather: np.ndarray
    scatter: np.ndarray
    copies: np.ndarray
    constraint_lower: np.ndarray
    constraint_upper: np.ndarray


def _ipopt_nlp(nlp: dict[str, casadi.MX], options: PointToPointOptions, key: dict[str, object]) -> _SolverNlp:
    """IPOPT on the planner's own layout: all the gaps (6 N), then all the scaled torques (6 N)."""
    n = options.intervals
    # The adaptive barrier update needs fewer iterations on this problem.
    solver_options = {**ipopt_options(options.max_iterations, options.tolerance), "ipopt.mu_strategy": "adaptive"}
    solver = ipopt_solver("min_time_point_to_point", nlp, solver_options, key)
    identity = np.arange(nlp["x"].numel())
    lower, upper = np.concatenate([np.zeros(6 * n), -np.ones(6 * n)]), np.concatenate([np.zeros(6 * n), np.ones(6 * n)])
    return _SolverNlp(solver, identity, identity, np.zeros(identity.size, dtype=bool), lower, upper)


def _fatrop_nlp(robot: Puma, options: PointToPointOptions, key: dict[str, object]) -> _SolverNlp:
    """FATROP on the stage-wise NLP: variables (x_0, u_0, ..., x_{N-1}, u_{N-1}, x_N), constraints
    (x_1 - F(x_0, u_0), torques of stage 0, ..., x_N - F(x_{N-1}, u_{N-1}), torques of stage N-1)."""
    n = options.intervals
    # Stage k's variables (x_k, u_k) are column k; the last state x_N has no control.
    stages = casadi.MX.sym("w", STATE + CONTROL, n)
    last = casadi.MX.sym("x_N", STATE)
    parameters = casadi.MX.sym("p", PARAMETERS)
    following, scaled = stage_function(robot, n).map(n)(
        stages[:STATE, :], stages[STATE:, :], parameters[:3], parameters[3], parameters[4]
    )
    # x_{k+1} - F(x_k, u_k): the +identity on x_{k+1} that FATROP's structure detection looks for.
    gaps = casadi.horzcat(stages[:STATE, 1:], last) - following
    nlp = {
        "x": casadi.vertcat(casadi.vec(stages), last),
        "p": parameters,
        "f": FATROP_DURATION_WEIGHT * stages[STATE - 1, 0],
        "g": casadi.vec(casadi.vertcat(gaps, scaled)),
    }
    equality = ([True] * STATE + [False] * 6) * n
    solver_options = fatrop_options(options.max_iterations, options.tolerance, equality)
    solver = nlp_solver("min_time_point_to_point_fatrop", "fatrop", nlp, solver_options, key)
    gather = _stage_gather(n)
    scatter = np.empty(1 + 9 * n + 6, dtype=int)
    scatter[gather] = np.arange(gather.size)
    scatter[0] = STATE - 1  # the duration: stage 0's, the one that keeps the bounds
    copies = gather == 0
    copies[STATE - 1] = False
    # Per stage: its gaps (= 0), then its scaled torques (within [-1, 1]).
    lower = np.tile(np.concatenate([np.zeros(STATE), -np.ones(6)]), n)
    upper = np.tile(np.concatenate([np.zeros(STATE), np.ones(6)]), n)
    return _SolverNlp(solver, gather, scatter, copies, lower, upper)


def _stage_gather(intervals: int) -> np.ndarray:
    """For each variable of the stage-wise NLP, its index in the planner's layout: (10 N + 7,)."""
    n = intervals
    node = np.arange(n + 1)[:, None] * 3 + np.arange(3)
    q, qd, qdd = 1 + node, 1 + 3 * (n + 1) + node, 1 + 6 * (n + 1) + node[:-1]
    duration = np.zeros((n + 1, 1), dtype=int)
    stages = np.hstack([q[:-1], qd[:-1], duration[:-1], qdd])
    return np.concatenate([stages.ravel(), q[-1], qd[-1], duration[-1]])


def _hold_result(robot: Puma, q: np.ndarray) -> PlanResult:
    """A zero-length move: duration 0 and a trajectory that holds q."""
    zeros = np.zeros((1, 3))
    tau = robot.gravity(q)[None]
    return PlanResult(
        PlanStatus.SOLVED, "zero-length move", np.zeros(1), q[None], zeros, zeros, tau, 0.0, 0, 0.0, hold(q)
    )


@functools.lru_cache(maxsize=8)
def _planner(params: PumaParameters, options: PointToPointOptions) -> PointToPointPlanner:
    return PointToPointPlanner(Puma.from_parameters(params), options)


def point_to_point_planner(robot: Puma, **options: object) -> PointToPointPlanner:
    """The planner of (``robot``, ``PointToPointOptions(**options)``), built once per process and
    reused (what ``min_time_point_to_point`` solves with): for solves with a moving start or their
    own friction (``PointToPointPlanner.solve``'s ``qd0`` and ``friction_scale``).

    Raises:
        ValueError: for a robot that is not a ``Puma``, or bad options.
    """
    if not isinstance(robot, Puma):
        raise ValueError(f"robot must be a Puma, got {type(robot).__name__}")
    return _planner(robot.params, PointToPointOptions(**options))


def min_time_point_to_point(robot: Puma, q0: np.ndarray, qf: np.ndarray, **options: object) -> PlanResult:
    """The minimum-time rest-to-rest motion of ``robot`` from q0 to qf (rad).

    ``options`` are the fields of ``PointToPointOptions`` (intervals, torque_margin,
    torque_rate_weight, max_iterations, tolerance, velocity_limits, friction_scale,
    friction_smoothing, solver). The planner of a (robot, options) pair is built on the first call and
    reused (loading its cached compiled NLP takes milliseconds; the first time on a machine it is
    compiled, a few seconds; without a compiler CasADi builds it, about a second).

    Returns:
        A ``PlanResult``: ``status`` SOLVED with the nodes and ``trajectory()``, or INFEASIBLE,
        MAX_ITERATIONS or FAILED with a message. Never raises from inside the solver, never NaN.

    Raises:
        ValueError: for bad q0/qf (shape, NaN, outside the joint limits) or bad options.
    """
    return point_to_point_planner(robot, **options).solve(q0, qf)
