"""What the minimum-time planners return, and the cubic they are measured against.

A plan is a typed result with a status, never a bare bool: ``PlanResult`` holds the nodes of the
optimised trajectory (rows = time), the duration, the solver's status and effort, and converts
to a ``Trajectory`` that the envs and controllers can follow.
"""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field

import numpy as np

from puma_gym.robot import Puma
from puma_gym.trajectories import JOINT, PATH, PiecewisePolynomial, Trajectory, cubic, min_duration

# IPOPT's return statuses, grouped into what a caller can act on.
_IPOPT_STATUS = {
    "Solve_Succeeded": "SOLVED",
    "Solved_To_Acceptable_Level": "SOLVED",
    "Infeasible_Problem_Detected": "INFEASIBLE",
    "Maximum_Iterations_Exceeded": "MAX_ITERATIONS",
    "Maximum_CpuTime_Exceeded": "MAX_ITERATIONS",
}


class PlanStatus(enum.Enum):
    """How a planning request ended."""

    SOLVED = "solved"
    INFEASIBLE = "infeasible"
    MAX_ITERATIONS = "max_iterations"
    FAILED = "failed"

    @classmethod
    def from_ipopt(cls, return_status: str) -> PlanStatus:
        return cls[_IPOPT_STATUS.get(return_status, "FAILED")]


@dataclass(frozen=True)
class PlanResult:
    """An optimised trajectory at its nodes (rows = time) and how the solve went.

    Attributes:
        status, message: outcome (``PlanStatus``) and the solver's own words.
        times: (N + 1,) node times, s.
        q, qd, qdd: (N + 1, 3) joint positions (rad), velocities (rad/s), accelerations
            (rad/s^2); qdd at a node is that of the interval starting there (the last node repeats
            the last interval's).
        tau: (N + 1, 3) the motors' torques at the nodes, N m: inverse dynamics, plus the joint
            friction for a plan of the friction plant.
        duration: s (NaN-free: 0 when nothing was solved).
        iterations: solver iterations; solve_time: wall time of the solve, s.
    """

    status: PlanStatus
    message: str
    times: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    duration: float
    iterations: int
    solve_time: float
    _trajectory: Trajectory | None = field(default=None, repr=False, compare=False)

    @property
    def success(self) -> bool:
        return self.status is PlanStatus.SOLVED

    def trajectory(self) -> Trajectory:
        """The plan as a joint-space ``Trajectory`` (exact between nodes, holds the goal after)."""
        if not self.success or self._trajectory is None:
            raise ValueError(f"no trajectory: the plan ended with status {self.status.name} ({self.message})")
        return self._trajectory

    @classmethod
    def failure(cls, status: PlanStatus, message: str, iterations: int = 0, solve_time: float = 0.0) -> PlanResult:
        empty = np.zeros((0, 3))
        return cls(status, message, np.zeros(0), empty, empty, empty, empty, 0.0, iterations, solve_time)


def constant_acceleration_trajectory(times: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> Trajectory:
    """The piecewise-quadratic trajectory through nodes with the acceleration of each interval.

    Exact for a multiple-shooting plan with piecewise-constant acceleration: on interval k,
    q(t) = q_k + qd_k tau + qdd_k tau^2 / 2.
    """
    coefficients = np.stack([q[:-1], qd[:-1], 0.5 * qdd[:-1]], axis=1)
    return PiecewisePolynomial(times - times[0], coefficients, JOINT)


def path_parameter_trajectory(times: np.ndarray, s: np.ndarray, sd: np.ndarray, sdd: np.ndarray) -> Trajectory:
    """s(t) of a path parameterisation with constant s_ddot per interval, as a PATH trajectory."""
    coefficients = np.stack([s[:-1], sd[:-1], 0.5 * sdd[:-1]], axis=1)[:, :, None]
    return PiecewisePolynomial(times - times[0], coefficients, PATH)


def cubic_peak_torque(robot: Puma, q0: np.ndarray, qf: np.ndarray, duration: float, samples: int = 201) -> np.ndarray:
    """Largest |tau| / torque limit per joint along the rest-to-rest cubic of ``duration`` s."""
    trajectory = cubic(q0, qf, duration)
    _, point = trajectory.sample(duration / (samples - 1))
    torques = np.array([robot.inverse_dynamics(*state) for state in zip(point.q, point.qd, point.qdd)])
    return np.max(np.abs(torques), axis=0) / robot.torque_limits


def fastest_feasible_cubic(
    robot: Puma,
    q0: np.ndarray,
    qf: np.ndarray,
    *,
    torque_margin: float = 1.0,
    tolerance: float = 1e-5,
    velocity_limits: bool = True,
) -> float:
    """Shortest duration (s) of a rest-to-rest cubic within the torque limits (times ``torque_margin``)
    and, unless ``velocity_limits`` is False, the velocity limits: the cubic counterpart of the
    minimum-time problem.

    The velocity limits fix a lower bound directly (peak speed 1.5 |D| / tf); above it, bisection on
    the duration against the inverse-dynamics torque sampled along the cubic, up to the computeTf
    duration (doubled until feasible, for starts and goals where it is not), until the bracket is
    ``tolerance`` s wide.

    Raises:
        ValueError: when no cubic is within the torque limits (the arm cannot hold the start or goal).
    """
    distance = np.abs(np.asarray(qf, dtype=float) - np.asarray(q0, dtype=float))
    if not distance.any():
        return 0.0

    def feasible(duration: float) -> bool:
        return not np.any(cubic_peak_torque(robot, q0, qf, duration) > torque_margin)

    upper = min_duration(q0, qf, robot.velocity_limits, robot.acceleration_limits)
    for _ in range(_LONGEST_CUBIC_DOUBLINGS):
        if feasible(upper):
            break
        upper *= 2.0
    else:
        raise ValueError(f"no rest-to-rest cubic stays within the torque limits at margin {torque_margin}")
    lower = float(np.max(1.5 * distance / robot.velocity_limits)) if velocity_limits else 0.0
    if lower > 0.0 and feasible(lower):
        return lower  # the velocity limits bind
    while upper - lower > tolerance:
        middle = 0.5 * (lower + upper)
        if feasible(middle):
            upper = middle
        else:
            lower = middle
    return upper


# Past the computeTf duration times 2^8 only gravity can make a cubic infeasible, which no duration fixes.
_LONGEST_CUBIC_DOUBLINGS = 8


@dataclass(frozen=True)
class SolverOutcome:
    """What a solver call returned, and the failure to report if it did not solve."""

    status: PlanStatus
    message: str
    iterations: int
    solve_time: float
    values: np.ndarray

    def failure(self, result_type: type[PlanResult] = PlanResult) -> PlanResult | None:
        """None when solved with finite values, else the failed ``result_type``."""
        if not all_finite(self.values):
            message = f"the solver returned non-finite values ({self.message})"
            return result_type.failure(PlanStatus.FAILED, message, self.iterations, self.solve_time)
        if self.status is not PlanStatus.SOLVED:
            return result_type.failure(self.status, self.message, self.iterations, self.solve_time)
        return None


# Largest constraint or bound violation accepted from a solve: IPOPT's own constr_viol_tol (its default,
# 1e-4), the feasibility its Solve_Succeeded guarantees (its "acceptable" level allows 1e-2). At 1e-6
# this check refused converged plans that IPOPT had accepted (a torque bound missed by 1.01e-6 N m on
# the goal bank's test pair 229), and the planned baselines then fell back to a slow cubic.
VIOLATION_TOLERANCE = 1e-4


def ipopt_options(max_iterations: int, tolerance: float) -> dict[str, object]:
    """The options every planner passes to ``casadi.nlpsol(..., "ipopt", ...)``: quiet, no exception on failure."""
    return {
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "print_time": False,
        "ipopt.max_iter": max_iterations,
        "ipopt.tol": tolerance,
        "error_on_fail": False,
    }


def fatrop_options(max_iterations: int, tolerance: float, equality: list[bool]) -> dict[str, object]:
    """The options of ``casadi.nlpsol(..., "fatrop", ...)`` for a stage-wise NLP: its stages found from the
    constraint Jacobian's sparsity (``equality`` tags each constraint: True for the dynamics' gaps and
    the other equalities), quiet, no exception on failure."""
    return {
        "structure_detection": "auto",
        "equality": equality,
        "print_time": False,
        "error_on_fail": False,
        "fatrop": {"print_level": 0, "max_iter": max_iterations, "tol": tolerance},
    }


def solver_status(stats: dict[str, object], iteration_limit: int | None = None) -> tuple[PlanStatus, str]:
    """The status and message of a CasADi ``nlpsol``'s ``stats()``: IPOPT's return status by its name;
    FATROP's integer flag, 0 when it converged. FATROP gives one flag for every other ending, so a solve
    that stopped at ``iteration_limit`` (its ``max_iter``) is told apart by its iterations."""
    return_status = stats.get("return_status", "unknown")
    if "fatrop" not in stats:
        return PlanStatus.from_ipopt(str(return_status)), str(return_status)
    if return_status == 0:
        return PlanStatus.SOLVED, "FATROP converged"
    iterations = int(stats.get("iter_count", 0))
    if iteration_limit is not None and iterations >= iteration_limit:
        return PlanStatus.MAX_ITERATIONS, f"FATROP stopped at its iteration limit ({iteration_limit})"
    return PlanStatus.FAILED, f"FATROP stopped after {iterations} iterations (return flag {return_status})"


def solve_nlp(solver, iteration_limit: int | None = None, **arguments: np.ndarray) -> SolverOutcome:
    """Call a CasADi ``nlpsol`` (built with error_on_fail=False) and read its statistics
    (``solver_status``; ``iteration_limit``: the solver's ``max_iter``).

    A solve that the solver calls acceptable but that violates a constraint or bound by more than
    ``VIOLATION_TOLERANCE`` is reported as FAILED, and so is one in which the solver raised (FATROP
    does, error_on_fail or not, when a function returns NaN): the error's last line is the message.
    """
    start = time.perf_counter()
    try:
        solution = solver(**arguments)
    except RuntimeError as error:
        elapsed = time.perf_counter() - start
        message = f"the solver raised: {str(error).strip().splitlines()[-1][:200]}"
        return SolverOutcome(PlanStatus.FAILED, message, 0, elapsed, np.zeros(0))
    elapsed = time.perf_counter() - start
    stats = solver.stats()
    status, return_status = solver_status(stats, iteration_limit)
    values = np.array(solution["x"]).ravel()
    if status is PlanStatus.SOLVED and all_finite(values):
        g = np.array(solution["g"]).ravel()
        violation = max(
            float(np.max(np.maximum(arguments["lbg"] - g, 0.0), initial=0.0)),
            float(np.max(np.maximum(g - arguments["ubg"], 0.0), initial=0.0)),
            float(np.max(np.maximum(arguments["lbx"] - values, 0.0), initial=0.0)),
            float(np.max(np.maximum(values - arguments["ubx"], 0.0), initial=0.0)),
        )
        if violation > VIOLATION_TOLERANCE:
            status, return_status = (
                PlanStatus.FAILED,
                f"{return_status}, but a constraint is violated by {violation:.2e}",
            )
    return SolverOutcome(status, return_status, int(stats.get("iter_count", 0)), elapsed, values)


def all_finite(*values: np.ndarray | float) -> bool:
    """Whether every entry of every array (or number) is finite: a solver's output is checked with it."""
    return all(np.all(np.isfinite(v)) for v in values)
