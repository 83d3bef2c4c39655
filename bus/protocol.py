# SPDX-License-Identifier: Apache-2.0
"""coloco's domain messages and the keys they travel on (docs/PROTOCOL.md lists them all).

All positions and velocities are in the world frame, x-y(-z) order, SI units; times are
simulated seconds; ``tick`` counts 1 ms ticks. Keys are relative to ``coloco/<run_id>/``.

=========================  ==================  ===============================================
key                        sender → receivers  message
=========================  ==================  ===============================================
``state/agent/<i>``        simhost → agent i   :class:`AgentState` (onboard link)
``cmd/agent/<i>``          agent i → simhost   :class:`CopCommand` (onboard link)
``com/agent/<i>``          agent i → supervisor :class:`ComState` (wireless; also to the other
                           (and agents, in       agents in the homogeneous deployment)
                           homogeneous mode)
``plan/supervisor``        supervisor → agents :class:`PlanMessage` (wireless)
``plan/agent/<i>``         agent i → (log)     :class:`PlanMessage` of agent i's own planner
                                               (homogeneous deployment)
``event/<planner>``        planner → (log)     :class:`PlannerEvent`, every MPC event, solved or not
``truth/world``            simhost → (log)     :class:`WorldTruth`, the full network state
``status/world``           simhost → all       :class:`WorldStatus` at the end of the run
=========================  ==================  ===============================================
"""

from __future__ import annotations

import numpy as np

from coloco.bus.messages import Message, Tolerance, array_field, bounds, message

#: Largest team a message admits (arrays are capped accordingly).
MAX_AGENTS = 64

# -- replay bounds (docs/LOGS.md, "What replay promises across machines") ----------------------------
# A replay on another CPU, or with another numpy, OpenBLAS or PIQP build, takes other floating-point
# paths: BLAS and SIMD kernels round sums in another order (≈ 1e-16 relative per operation), and the
# QP solvers stop anywhere inside their tolerances (PIQP eps_abs 1e-8). Each bound is ≥ 10× the largest
# difference measured across the code paths this machine has (PIQP's generic, AVX2 and AVX-512 builds,
# OpenBLAS kernels; docs/LOGS.md) and ≤ 10 % of the smallest real change of behaviour measured (a
# planner weight changed by 10 %, a controller gain by 1 %).

#: A value that is a function of the tick (times, ages): equal on every machine.
OF_THE_TICK_S = Tolerance(0.0, "s")
OF_THE_TICK_MS = Tolerance(0.0, "ms")
#: Positions and velocities integrated by a world or computed without a solver: rounding only.
INTEGRATED_M = Tolerance(1e-9, "m")
INTEGRATED_M_S = Tolerance(1e-9, "m/s")
#: The supervisory MPC's predicted states (measured spread up to 1.8e-7 on paper-n2; the terminal
#: weight 900 instead of 1000 moves them by 3e-5).
PLANNED_STATE = Tolerance(2e-6, "m, m/s")
#: Its COPs, without their component along the bars: opposite COP shifts of two linked agents along
#: their bar move no COM (the bar force cancels them), so only R = 1e-10 I decides that component,
#: far below the solver's accuracy; it is reported, never compared (docs/SUPERVISOR.md).
PLANNED_COP = Tolerance(2e-6, "m", modulo="bars")
#: The whole-body QP's torques and contact forces (measured spread 2.5e-5 N·m and 5e-5 N; the COM
#: gain 404 instead of 400 moves them by 7e-3 N·m and 2.4e-2 N).
WBC_TORQUE = Tolerance(5e-4, "N·m")
WBC_FORCE = Tolerance(1e-3, "N")


def state_key(agent: int) -> str:
    """``state/agent/<i>`` (1-based agent number)."""
    return f"state/agent/{agent}"


def cmd_key(agent: int) -> str:
    return f"cmd/agent/{agent}"


def com_key(agent: int) -> str:
    return f"com/agent/{agent}"


def agent_role(agent: int) -> str:
    """Role name of agent i (1-based)."""
    return f"agent/{agent}"


def agent_number(name: str) -> int:
    """1-based number of an ``agent/<i>`` role name, or 0 if ``name`` is not an agent's."""
    head, _, tail = name.rpartition("/")
    return int(tail) if head == "agent" and tail.isdigit() else 0


def sent_by_agent(sender: str, agent: int, n_agents: int) -> bool:
    """True if a message claiming to be about ``agent`` (1-based) was sent by that agent's role."""
    return 1 <= agent <= n_agents and agent_number(sender) == agent


PLAN_SUPERVISOR = "plan/supervisor"
TRUTH_WORLD = "truth/world"
STATUS_WORLD = "status/world"


@message
class AgentState(Message):
    """Agent i's reduced-order state as the world measures it (onboard sensing)."""

    TYPE = "coloco/AgentState"
    REPLAY_TOLERANCE = bounds(t=OF_THE_TICK_S, com=INTEGRATED_M, com_vel=INTEGRATED_M_S)
    VERSION = 1
    agent: int
    tick: int  # the state is at time tick · 1 ms
    t: float  # s
    com: np.ndarray = array_field((2,), unit="m")  # COM position (x, y)
    com_vel: np.ndarray = array_field((2,), unit="m/s")


@message
class ComState(Message):
    """Agent i's COM state as it reports it to the planners (wireless)."""

    TYPE = "coloco/ComState"
    REPLAY_TOLERANCE = bounds(t=OF_THE_TICK_S, com=INTEGRATED_M, com_vel=INTEGRATED_M_S)
    VERSION = 1
    agent: int
    t: float  # s, time of the state (not of sending)
    com: np.ndarray = array_field((2,), unit="m")
    com_vel: np.ndarray = array_field((2,), unit="m/s")


@message
class CopCommand(Message):
    """The COP agent i asks the world to apply from now on (held until the next command)."""

    TYPE = "coloco/CopCommand"
    REPLAY_TOLERANCE = bounds(cop=INTEGRATED_M)  # a row of a received plan, sampled: no arithmetic
    VERSION = 1
    agent: int
    sample: int  # the MPC sample this COP belongs to
    cop: np.ndarray = array_field((2,), unit="m")


@message
class PlanMessage(Message):
    """An optimal plan of the supervisory MPC (or of one agent's own planner).

    ``states`` are the predicted network states x_{k+j|k}, j = 0 … N_h, rows
    ``[r_1x, r_1y, …, r_Nx, r_Ny, ṙ_1x, …, ṙ_Ny]``; ``cops`` the optimal COPs u_{k+j|k},
    j = 0 … N_h − 1, rows ``[u_1x, u_1y, …]``; sample j covers simulated time
    ``[(k + j) T_s, (k + j + 1) T_s)``.
    """

    TYPE = "coloco/Plan"
    VERSION = 1
    WALL_CLOCK = frozenset({"event_ms", "solve_ms"})
    REPLAY_TOLERANCE = bounds(sample_time=OF_THE_TICK_S, state_age_ms=OF_THE_TICK_MS,
                              states=PLANNED_STATE, cops=PLANNED_COP)  # fmt: skip
    planner: str  # role name of the planner
    sample: int  # event sample k
    sample_time: float  # T_s, s
    n_agents: int
    status: str  # "solved"
    event_ms: float  # linearise + build + solve, wall ms
    solve_ms: float  # solver call, wall ms
    state_age_ms: float  # oldest input state's age at planning time, simulated ms
    states: np.ndarray = array_field((-1, -1), max_elements=(4 * MAX_AGENTS) * 64, unit="m, m/s")
    cops: np.ndarray = array_field((-1, -1), max_elements=(2 * MAX_AGENTS) * 64, unit="m")


@message
class PlannerEvent(Message):
    """One MPC event of a planner (supervisor or homogeneous agent), for the log."""

    TYPE = "coloco/PlannerEvent"
    VERSION = 1
    WALL_CLOCK = frozenset({"event_ms", "solve_ms"})
    REPLAY_TOLERANCE = bounds(state_age_ms=OF_THE_TICK_MS)
    planner: str
    sample: int
    status: str  # "solved" or PIQP's status name
    event_ms: float  # wall ms; 0 when the QP failed
    solve_ms: float
    state_age_ms: float  # oldest input state's age, simulated ms


def event_key(planner: str) -> str:
    return f"event/{planner}"


@message
class WorldTruth(Message):
    """The reduced-order world's full state after a tick (for the log: ground truth)."""

    TYPE = "coloco/WorldTruth"
    REPLAY_TOLERANCE = bounds(t=OF_THE_TICK_S, x=Tolerance(1e-9, "m, m/s"), cops=INTEGRATED_M,
                              multipliers=Tolerance(1e-7, "N/m"))  # fmt: skip
    VERSION = 1
    tick: int
    t: float
    x: np.ndarray = array_field((-1,), max_elements=4 * MAX_AGENTS, unit="m, m/s")
    cops: np.ndarray = array_field((-1,), max_elements=2 * MAX_AGENTS, unit="m")  # applied over the tick
    multipliers: np.ndarray = array_field((-1,), max_elements=MAX_AGENTS, unit="N/m")


@message
class WorldStatus(Message):
    """End of the run as the world sees it."""

    TYPE = "coloco/WorldStatus"
    VERSION = 1
    tick: int
    outcome: str  # "completed" or the reason the world stopped


# -- full-order world (``world: pybullet``) ------------------------------------------------------

TRUTH_FULL = "truth/full"


def diag_key(agent: int) -> str:
    return f"diag/agent/{agent}"


@message
class FullState(Message):
    """Agent i's full state as the world measures it: Pinocchio convention (q = [xyz, quat xyzw,
    16 joints], v = [linear, angular in the LOCAL base frame, 16 joint rates])."""

    TYPE = "coloco/FullState"
    REPLAY_TOLERANCE = bounds(t=OF_THE_TICK_S, q=Tolerance(1e-9, "m, -, rad"), v=Tolerance(1e-9, "m/s, rad/s"))
    VERSION = 1
    agent: int
    tick: int
    t: float
    q: np.ndarray = array_field((-1,), max_elements=64, unit="m, -, rad")
    v: np.ndarray = array_field((-1,), max_elements=64, unit="m/s, rad/s")


@message
class TorqueCommand(Message):
    """Joint torques agent i asks the world to apply (canonical joint order, N·m), held until replaced."""

    TYPE = "coloco/TorqueCommand"
    REPLAY_TOLERANCE = bounds(tau=WBC_TORQUE)
    VERSION = 1
    agent: int
    tick: int  # tick of the state the torques were computed from
    tau: np.ndarray = array_field((-1,), max_elements=64, unit="N·m")


@message
class AgentDiagnostics(Message):
    """One whole-body controller tick of agent i (for the log and the plots of Figs. 6–8)."""

    TYPE = "coloco/AgentDiagnostics"
    VERSION = 2  # 2: ydot
    WALL_CLOCK = frozenset({"solve_ms", "model_ms", "tick_ms"})
    SOLVER_PATH = frozenset({"iterations"})
    REPLAY_TOLERANCE = bounds(delta_norm=Tolerance(1e-6, "output acceleration"), y=Tolerance(1e-9, "m, rad"),
                              ydot=Tolerance(1e-9, "m/s, rad/s"), com=INTEGRATED_M, com_ref=INTEGRATED_M,
                              forces=WBC_FORCE)  # fmt: skip
    agent: int
    tick: int
    domain: int
    status: str  # PIQP status name
    fallback: bool  # True if the torques are the explicit fallback, not this tick's QP solution
    delta_norm: float  # ‖δ‖, output-acceleration units; −1 when the QP had no solution (fallback tick)
    iterations: int  # PIQP iterations
    solve_ms: float  # wall ms
    model_ms: float  # wall ms of the Pinocchio terms
    tick_ms: float  # wall ms (Pinocchio + build + solve)
    y: np.ndarray = array_field((-1,), max_elements=64, unit="m, rad")  # output errors h0(q) − hd(t)
    ydot: np.ndarray = array_field((-1,), max_elements=64, unit="m/s, rad/s")  # their rates
    com: np.ndarray = array_field((3,), unit="m")  # measured COM
    com_ref: np.ndarray = array_field((3,), unit="m")  # desired COM
    forces: np.ndarray = array_field((-1,), max_elements=64, unit="N")  # QP contact forces, 4 feet × xyz


@message
class FullTruth(Message):
    """The PyBullet world after a tick, for the log: every robot's COM (N × 3, incl. payload) and
    fall state, every bar's pivot forces (B × 2 × 3)."""

    TYPE = "coloco/FullTruth"
    REPLAY_TOLERANCE = bounds(t=OF_THE_TICK_S, com=INTEGRATED_M, fallen=Tolerance(0.0, "-"),
                              bar_forces=Tolerance(1e-6, "N"))  # fmt: skip
    VERSION = 1
    tick: int
    t: float
    com: np.ndarray = array_field((-1,), max_elements=3 * MAX_AGENTS, unit="m")
    fallen: np.ndarray = array_field((-1,), max_elements=MAX_AGENTS)  # 1.0 = fallen
    bar_forces: np.ndarray = array_field((-1,), max_elements=6 * MAX_AGENTS, unit="N")
