# SPDX-License-Identifier: Apache-2.0
"""coloco's domain messages and the keys they travel on.

All positions and velocities are in the world frame, x-y(-z) order, SI units; times are
simulated seconds; ``tick`` counts 1 ms ticks. Keys are relative to ``coloco/<run_id>/``.

Which key carries which message, from which role to which, over which link, is written once, in
:data:`TOPICS` (the table at the end of this module); the roles subscribe to their rows of it
(:func:`subscriptions`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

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


# -- distributed deployments (``deployment: distributed``): agent ↔ neighbour links ------------------

#: A local QP's predictions and COPs (measured spread across PIQP builds and OpenBLAS kernels 1.1e-11 m,
#: m/s; the agreement weight 90 instead of 100 moves them by 1.9e-2, docs/LOGS.md). Unlike the supervisor's
#: COPs they have no null space: one agent's QP has a unique optimum.
LOCAL_STATE = Tolerance(2e-6, "m, m/s")
LOCAL_COP = Tolerance(2e-6, "m")
#: The bar forces an agent estimates from its own and its neighbours' predictions (measured spread 1.3e-9 N;
#: the agreement weight 90 instead of 100 moves them by 4.5 N).
LOCAL_BAR_FORCE = Tolerance(1e-3, "N")
#: An agent's side of each bar's multiplier, [P, h] per stage (a distributed paper-n3 walk, 8 domains, replayed
#: under two other OpenBLAS kernels: spread 2.4e-11; the agreement weight 9 instead of 10 moves them by 7.4e-2).
LOCAL_BAR_BELIEF = Tolerance(1e-3, "m², N·m")


def neighbour_plan_key(agent: int) -> str:
    """``nplan/agent/<i>``: agent i's prediction for its graph neighbours (1-based agent number)."""
    return f"nplan/agent/{agent}"


@message
class NeighbourPlan(Message):
    """What agent i sends its graph neighbours after its event (one-step-delay protocol,
    :mod:`coloco.supervisor.distributed`).

    ``states`` are its own predicted states x_{k+j|k}, j = 0 … N_h, rows ``[r_x, r_y, ṙ_x, ṙ_y]``;
    ``cops`` its planned COPs, j = 0 … N_h − 1; ``bar_edges`` the 1-based numbers of its incident
    edges (graph order) and ``bar_forces`` the force each of those bars exerts on it per stage, rows
    ``[F_x, F_y]`` edge after edge (len(bar_edges) · N_h rows); ``bar_beliefs`` per bar and stage its side
    of the bar's multiplier, rows ``[P, h]`` (m², N·m; :func:`coloco.supervisor.distributed.bar_messages`)
    in the same order, or no rows (the Jacobi force estimate).
    """

    TYPE = "coloco/NeighbourPlan"
    VERSION = 2
    WALL_CLOCK = frozenset({"event_ms", "solve_ms"})
    REPLAY_TOLERANCE = bounds(sample_time=OF_THE_TICK_S, states=LOCAL_STATE, cops=LOCAL_COP,
                              bar_edges=Tolerance(0.0, "-"), bar_forces=LOCAL_BAR_FORCE,
                              bar_beliefs=LOCAL_BAR_BELIEF)  # fmt: skip
    agent: int  # sender, 1-based
    sample: int  # event sample k
    sample_time: float  # T_s, s
    event_ms: float  # the local event, wall ms
    solve_ms: float  # PIQP's solve, wall ms
    states: np.ndarray = array_field((-1, 4), max_elements=4 * 65, unit="m, m/s")
    cops: np.ndarray = array_field((-1, 2), max_elements=2 * 64, unit="m")
    bar_edges: np.ndarray = array_field((-1,), max_elements=MAX_AGENTS)
    bar_forces: np.ndarray = array_field((-1, 2), max_elements=2 * 64 * MAX_AGENTS, unit="N")
    bar_beliefs: np.ndarray = array_field((-1, 2), max_elements=2 * 64 * MAX_AGENTS, unit="m², N·m")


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


# -- node–edge ADMM (``deployment: admm``) -------------------------------------------------------------

#: ADMM's iterates, consensus targets and residuals (measured spread across PIQP builds and OpenBLAS kernels:
#: positions 1.7e-12 m, forces 1.5e-11 m/s², directions 5e-15, residuals ≤ 1.2e-12; ρ_r 90 instead of 100 or
#: the terminal weight 900 instead of 1000 moves them by ≥ 4.7e-4 m, 6.6e-3 m/s², 2e-4, 4e-4 m: docs/LOGS.md).
ADMM_POSITION = Tolerance(2e-6, "m")
ADMM_FORCE = Tolerance(2e-5, "m/s²")
ADMM_DIRECTION = Tolerance(2e-6, "-")
ADMM_RESIDUAL_M = Tolerance(2e-5, "m")
ADMM_RESIDUAL_FORCE = Tolerance(2e-4, "m/s²")


def admm_target_key(agent: int) -> str:
    """``atarget/agent/<i>``: the consensus targets of the bars agent i hosts, for their other ends."""
    return f"atarget/agent/{agent}"


def admm_iterate_key(agent: int) -> str:
    """``aiterate/agent/<i>``: agent i's node iterate, for the hosts of its other bars."""
    return f"aiterate/agent/{agent}"


def admm_event_key(agent: int) -> str:
    return f"admm/agent/{agent}"


@message
class ADMMTargets(Message):
    """One ADMM iteration's consensus targets from the host (a bar's first agent) to the bars' other ends
    (:class:`coloco.supervisor.admm.EdgeTarget`, one per bar): ``edges`` and ``receivers`` 1-based, and per
    bar N_h rows of ``positions`` (z − y, m), ``force`` (ζ − η, m/s²) and ``directions`` (n̂ from a to b)."""

    TYPE = "coloco/ADMMTargets"
    VERSION = 1
    REPLAY_TOLERANCE = bounds(edges=Tolerance(0.0, "-"), receivers=Tolerance(0.0, "-"), positions=ADMM_POSITION,
                              force=ADMM_FORCE, directions=ADMM_DIRECTION)  # fmt: skip
    agent: int  # the host, 1-based
    sample: int  # event sample k
    iteration: int  # 0 … K − 1
    edges: np.ndarray = array_field((-1,), max_elements=MAX_AGENTS)
    receivers: np.ndarray = array_field((-1,), max_elements=MAX_AGENTS)
    positions: np.ndarray = array_field((-1, 2), max_elements=2 * 64 * MAX_AGENTS, unit="m")
    force: np.ndarray = array_field((-1,), max_elements=64 * MAX_AGENTS, unit="m/s²")
    directions: np.ndarray = array_field((-1, 2), max_elements=2 * 64 * MAX_AGENTS)


@message
class ADMMIterate(Message):
    """One ADMM iteration's node iterate (:class:`coloco.supervisor.admm.NodeIterate`) for the hosts of the
    sender's bars: its predicted positions r_1 … r_{N_h} (m) and, per bar of ``edges`` (1-based), N_h rows of
    its copy of the bar force τ (m/s²)."""

    TYPE = "coloco/ADMMIterate"
    VERSION = 1
    REPLAY_TOLERANCE = bounds(positions=ADMM_POSITION, edges=Tolerance(0.0, "-"), force=ADMM_FORCE)
    agent: int  # the node, 1-based
    sample: int
    iteration: int
    positions: np.ndarray = array_field((-1, 2), max_elements=2 * 64, unit="m")
    edges: np.ndarray = array_field((-1,), max_elements=MAX_AGENTS)
    force: np.ndarray = array_field((-1,), max_elements=64 * MAX_AGENTS, unit="m/s²")


@message
class ADMMEvent(Message):
    """One agent's ADMM event, for the log: the node iterations it completed before the plan was due, and
    per completed iteration the residuals of the bars it hosts (root of the sum of squares over them):
    primal ``‖r − z‖`` (m) and ``|τ − ζ|`` (m/s²), dual ``ρ_r‖Δz‖`` and ``ρ_τ‖Δζ‖``."""

    TYPE = "coloco/ADMMEvent"
    VERSION = 1
    WALL_CLOCK = frozenset({"event_ms", "solve_ms"})
    REPLAY_TOLERANCE = bounds(primal_m=ADMM_RESIDUAL_M, primal_force=ADMM_RESIDUAL_FORCE,
                              dual_m=Tolerance(5e-4, "1/m"), dual_force=Tolerance(2e-4, "s²/m"))  # fmt: skip
    planner: str
    sample: int
    status: str  # "solved", "partial" (fewer than K iterations in time) or PIQP's status name
    iterations: int  # node iterations completed
    skipped_updates: int  # hosted bar updates still waiting for an end's iterate at the deadline
    event_ms: float  # sum over the node iterations, wall ms
    solve_ms: float
    primal_m: np.ndarray = array_field((-1,), max_elements=1024, unit="m")
    primal_force: np.ndarray = array_field((-1,), max_elements=1024, unit="m/s²")
    dual_m: np.ndarray = array_field((-1,), max_elements=1024)
    dual_force: np.ndarray = array_field((-1,), max_elements=1024)


# -- the topic table: every key, its message type, sender, receivers and link ---------------------

#: Link classes: ``onboard`` (world ↔ its own robot's controller), ``wireless`` (between robots and the
#: supervisor), ``log`` (no subscriber: for the recorder, which gets every message).
Link = Literal["onboard", "wireless", "log"]
World = Literal["lip", "pybullet"]
Deployment = Literal["leader", "homogeneous", "distributed", "admm"]
BOTH_WORLDS: tuple[World, ...] = ("lip", "pybullet")
ALL_DEPLOYMENTS: tuple[Deployment, ...] = ("leader", "homogeneous", "distributed", "admm")
#: The deployments in which every agent reports its COM state and plans are team plans.
BOTH_DEPLOYMENTS: tuple[Deployment, ...] = ("leader", "homogeneous")
#: The deployments the full-order world runs (all of them since session 12's full-order ADMM agent).
FULL_DEPLOYMENTS: tuple[Deployment, ...] = ALL_DEPLOYMENTS


@dataclass(frozen=True)
class Topic:
    """One row of :data:`TOPICS`.

    ``key`` and the role names may hold ``<i>`` (an agent's number) or ``<planner>`` (``supervisor``
    or ``agent/<i>``); a receiver ``agent/<i>`` is the agent of the same number as in the key, ``agent/*``
    every agent, ``agent/<neighbour>`` the agents joined to agent ``<i>`` by an edge of the team graph (a
    role never receives its own messages). The recorder receives every key and is not listed.
    """

    key: str
    message: type[Message]
    sender: str
    receivers: tuple[str, ...]
    link: Link
    worlds: tuple[World, ...] = BOTH_WORLDS
    deployments: tuple[Deployment, ...] = BOTH_DEPLOYMENTS


TOPICS: tuple[Topic, ...] = (
    Topic("state/agent/<i>", AgentState, "simhost", ("agent/<i>",), "onboard", ("lip",), ALL_DEPLOYMENTS),
    Topic("state/agent/<i>", FullState, "simhost", ("agent/<i>",), "onboard", ("pybullet",), FULL_DEPLOYMENTS),
    Topic("cmd/agent/<i>", CopCommand, "agent/<i>", ("simhost",), "onboard", ("lip",), ALL_DEPLOYMENTS),
    Topic("cmd/agent/<i>", TorqueCommand, "agent/<i>", ("simhost",), "onboard", ("pybullet",), FULL_DEPLOYMENTS),
    Topic("com/agent/<i>", ComState, "agent/<i>", ("supervisor",), "wireless", deployments=("leader",)),
    Topic("com/agent/<i>", ComState, "agent/<i>", ("agent/*",), "wireless", deployments=("homogeneous",)),
    Topic(PLAN_SUPERVISOR, PlanMessage, "supervisor", ("agent/*",), "wireless", deployments=("leader",)),
    Topic("plan/agent/<i>", PlanMessage, "agent/<i>", (), "log", deployments=("homogeneous",)),
    Topic("nplan/agent/<i>", NeighbourPlan, "agent/<i>", ("agent/<neighbour>",), "wireless", BOTH_WORLDS,
          ("distributed",)),
    Topic("atarget/agent/<i>", ADMMTargets, "agent/<i>", ("agent/<neighbour>",), "wireless", BOTH_WORLDS,
          ("admm",)),
    Topic("aiterate/agent/<i>", ADMMIterate, "agent/<i>", ("agent/<neighbour>",), "wireless", BOTH_WORLDS,
          ("admm",)),
    Topic("admm/agent/<i>", ADMMEvent, "agent/<i>", (), "log", BOTH_WORLDS, ("admm",)),
    Topic("event/<planner>", PlannerEvent, "<planner>", (), "log", deployments=ALL_DEPLOYMENTS),
    Topic("diag/agent/<i>", AgentDiagnostics, "agent/<i>", (), "log", ("pybullet",), FULL_DEPLOYMENTS),
    Topic(TRUTH_WORLD, WorldTruth, "simhost", (), "log", ("lip",), ALL_DEPLOYMENTS),
    Topic(TRUTH_FULL, FullTruth, "simhost", (), "log", ("pybullet",), FULL_DEPLOYMENTS),
    Topic(STATUS_WORLD, WorldStatus, "simhost", (), "log", deployments=ALL_DEPLOYMENTS),
)


def topics(world: World, deployment: Deployment) -> list[Topic]:
    """The rows of :data:`TOPICS` that a run of this world and deployment uses."""
    return [t for t in TOPICS if world in t.worlds and deployment in t.deployments]


def subscriptions(role: str, world: World, deployment: Deployment, neighbours: Sequence[int] = ()) -> list[str]:
    """The key expressions role ``role`` (``simhost``, ``supervisor``, ``agent/<i>``) subscribes to, in
    table order: the keys whose receivers name it. ``neighbours``: the 1-based numbers of the agents an
    agent role shares an edge of the team graph with (for the ``agent/<neighbour>`` rows)."""
    i = agent_number(role)
    out: list[str] = []
    for t in topics(world, deployment):
        if role in t.receivers or (i and "agent/*" in t.receivers):
            out.append(t.key.replace("<i>", "*"))
        elif i and "agent/<i>" in t.receivers:
            out.append(t.key.replace("<i>", str(i)))
        elif i and "agent/<neighbour>" in t.receivers:
            out += [t.key.replace("<i>", str(j)) for j in sorted(neighbours)]
    return out


def topic_of(key: str, world: World, deployment: Deployment) -> Topic | None:
    """The row a concrete key (``cmd/agent/2``, ``event/supervisor``, …) belongs to, if any."""
    for t in topics(world, deployment):
        head, _, tail = t.key.partition("<")
        if tail == "":
            if key == t.key:
                return t
        elif key.startswith(head) and _fills(t.key, key):
            return t
    return None


def _fills(pattern: str, key: str) -> bool:
    """Does ``key`` fill ``pattern``'s ``<i>`` (a number ≥ 1) or ``<planner>`` (a planner's role name)?"""
    head = pattern.partition("<")[0]
    rest = key[len(head) :]
    if pattern.endswith("<i>"):
        return rest.isdigit() and int(rest) >= 1
    return rest == "supervisor" or agent_number(rest) >= 1
