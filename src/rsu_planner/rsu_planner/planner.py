"""`plan()`: NSGA-II over the lane-change decisions, the Pareto front, selection and baseline.

Selection (paper §V.B): the feasible front point nearest the origin in (J_LC, J_TF), the
tangent circle's point; the baseline "existing algorithm" is the leftmost feasible point
(minimum J_LC). A weighted-sum rule (J_LC + w J_TF) is offered too; w = 0 is the baseline.
A problem without any feasible candidate returns status INFEASIBLE naming the binding
constraints; nothing raises.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.repair.rounding import RoundingRepair
from pymoo.operators.sampling.rnd import IntegerRandomSampling
from pymoo.optimize import minimize
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from rsu_planner import lean_nsga2
from rsu_planner.evaluation import CONSTRAINTS
from rsu_planner.parallel import SplitEvaluator
from rsu_planner.problem import STEPS_PER_UNIT, LaneChangeProblem
from rsu_planner.state import PlanningState

STATUS_OK, STATUS_INFEASIBLE = "OK", "INFEASIBLE"
# crossover and mutation distribution indices: pymoo's integer-variable example values
SBX_ETA, PM_ETA = 3.0, 3.0


@dataclass
class Choice:
    """One front member: decisions [wait, duration, v_end, distance_offset] and (J_LC, J_TF)."""

    decisions: np.ndarray
    j_lc: float
    j_tf: float

    @property
    def total(self) -> float:
        return self.j_lc + self.j_tf

    @property
    def norm(self) -> float:
        """|(J_LC, J_TF)|: for the selected point, the radius of the paper's tangent circle."""
        return float(np.hypot(self.j_lc, self.j_tf))


@dataclass
class PlanResult:
    status: str
    reason: str
    front_decisions: np.ndarray  # (P, 4), sorted by J_LC
    population: np.ndarray  # (pop, 4): the last population's decisions (a replan's warm start)
    front_objectives: np.ndarray  # (P, 2)
    selected: Choice | None
    baseline: Choice | None
    selected_index: int
    baseline_index: int
    rule: str
    weight: float
    evaluations: int
    wall_time: float  # s
    evaluation_time: float  # s inside the vectorised evaluation
    history: list[np.ndarray] = field(default_factory=list)  # feasible front per generation (if kept)
    generations: int = 0  # NSGA-II generations run (fewer than asked where a wall-clock cap ended them)

    @property
    def improvement(self) -> float:
        """(baseline total - selected total) / baseline total, the paper's reduction (fraction)."""
        if self.selected is None or self.baseline is None or self.baseline.total == 0:
            return float("nan")
        return (self.baseline.total - self.selected.total) / self.baseline.total


def non_dominated(objectives: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated rows (pymoo's fast non-dominated sort, first front)."""
    if len(objectives) == 0:
        return np.array([], dtype=int)
    return NonDominatedSorting().do(objectives, only_non_dominated_front=True)


def select(objectives: np.ndarray, rule: str, weight: float = 1.0) -> int:
    """Index into `objectives` (a front) chosen by the rule; ties go to the smaller J_LC."""
    j_lc, j_tf = objectives[:, 0], objectives[:, 1]
    if rule == "min_norm":
        score = np.hypot(j_lc, j_tf)
    elif rule == "leftmost":
        score = j_lc
    elif rule == "weighted_sum":
        score = j_lc + weight * j_tf
    else:
        raise ValueError(f"unknown selection rule {rule!r}")
    best = np.flatnonzero(score <= score.min() + 1e-12)
    return int(best[np.argmin(j_lc[best])])


def infeasible_reason(constraints: np.ndarray, state: PlanningState) -> str:
    """Which constraints no candidate satisfied (the binding ones), in words."""

    def describe(k: int) -> str:
        committed = ", ".join(str(c.vehicle_id) for c in state.committed) or "none"
        return CONSTRAINTS[k][1].format(leader=state.leader_id, follower=state.follower_ids[0], committed=committed)

    names = [describe(k) for k in np.flatnonzero(np.all(constraints > 0, axis=0))]
    if not names:  # every constraint was met by someone, never all at once: name the most violated
        share = np.mean(constraints > 0, axis=0)
        names = [describe(k) for k in np.argsort(-share)[:2] if share[k] > 0]
        return "no candidate met every constraint; most often violated: " + "; ".join(names)
    return "for every candidate tried: " + "; ".join(names)


def pymoo_nsga2(population: int, initial: np.ndarray | None = None) -> NSGA2:
    """pymoo's NSGA2 on the integer grid (its integer-variable recipe), `initial` rows or random first."""
    return NSGA2(
        pop_size=population,
        sampling=IntegerRandomSampling() if initial is None else initial,
        crossover=SBX(prob=1.0, eta=SBX_ETA, vtype=float, repair=RoundingRepair()),
        mutation=PM(prob=1.0, eta=PM_ETA, vtype=float, repair=RoundingRepair()),
        eliminate_duplicates=True,
    )


def plan(
    state: PlanningState,
    settings: dict,
    keep_history: bool = False,
    evaluator: SplitEvaluator | None = None,
    initial: np.ndarray | None = None,
    generations: int | None = None,
    optimizer: str | None = None,
    max_wall_ms: float = 0.0,
) -> PlanResult:
    """Run NSGA-II (fixed seed) and pick the selected and baseline plans from the feasible front.

    `evaluator` shares each population's evaluation with worker processes (the same result).
    `initial` (population rows of [wait, duration, v_end, distance_offset]) replaces the random
    first population: a warm start; `generations` overrides the solver's. `optimizer` (default
    `solver.optimizer`): `lean` (`lean_nsga2`: pymoo's NSGA-II on plain arrays) or `pymoo` (its
    NSGA2 and `minimize`): the same run bit for bit, `lean` in less time. `max_wall_ms` > 0 (lean
    only) stops it after the first generation that ends past that much wall time: a
    deployment's cap, never a simulation's.
    """
    started = time.perf_counter()
    solver = settings["solver"]
    problem = LaneChangeProblem(state, settings, evaluator)
    coded = None
    if initial is not None:
        coded = np.rint(np.asarray(initial, float) * STEPS_PER_UNIT).astype(int)[:, problem.free]
        coded = np.clip(coded, problem.xl, problem.xu)
    n_gen = solver["generations"] if generations is None else generations
    history: list[np.ndarray] = []
    optimizer = solver["optimizer"] if optimizer is None else optimizer
    if max_wall_ms > 0 and optimizer != "lean":
        raise ValueError("max_wall_ms needs the lean optimizer")
    if optimizer == "lean":
        deadline = started + max_wall_ms / 1e3 if max_wall_ms > 0 else None
        record = (lambda X, F, G: history.append(_feasible_objectives(F, G))) if keep_history else None
        Xc, F, G, n_gen = lean_nsga2.minimize(
            problem.evaluate_coded, problem.xl, problem.xu, solver["population"], n_gen, solver["seed"], coded,
            SBX_ETA, PM_ETA, deadline, record,
        )  # fmt: skip
    else:
        algorithm = pymoo_nsga2(solver["population"], coded)
        extra = {"callback": _FrontRecorder(history)} if keep_history else {}
        result = minimize(problem, algorithm, ("n_gen", n_gen), seed=solver["seed"], verbose=False, **extra)
        Xc, F, G = result.pop.get("X"), result.pop.get("F"), result.pop.get("G")
    X = problem.full(Xc).astype(float) / STEPS_PER_UNIT
    feasible = np.all(G <= 0, axis=1)
    rule, weight = settings["selection"]["rule"], settings["selection"]["weight"]
    common = dict(
        rule=rule,
        weight=weight,
        evaluations=problem.evaluations,
        wall_time=time.perf_counter() - started,
        evaluation_time=problem.evaluation_time,
        history=history,
        generations=n_gen,
    )
    if not feasible.any():
        return PlanResult(
            STATUS_INFEASIBLE,
            infeasible_reason(G, state),
            np.empty((0, 4)),
            X,
            np.empty((0, 2)),
            None,
            None,
            -1,
            -1,
            **common,
        )
    Xf, Ff = X[feasible], F[feasible]
    front = non_dominated(Ff)
    front = front[np.lexsort((Ff[front, 1], Ff[front, 0]))]
    Xf, Ff = Xf[front], Ff[front]
    # identical objectives from distinct decisions: keep the first, the front lists points
    _, unique = np.unique(np.round(Ff, 12), axis=0, return_index=True)
    keep = np.sort(unique)
    Xf, Ff = Xf[keep], Ff[keep]
    chosen = select(Ff, rule, weight)
    base = select(Ff, "leftmost")
    common["wall_time"] = time.perf_counter() - started
    return PlanResult(
        STATUS_OK,
        "",
        Xf,
        X,
        Ff,
        Choice(Xf[chosen], *Ff[chosen]),
        Choice(Xf[base], *Ff[base]),
        chosen,
        base,
        **common,
    )


class _FrontRecorder:
    """pymoo callback: the feasible objectives of each generation's population."""

    def __init__(self, history: list[np.ndarray]):
        self.history = history

    def __call__(self, algorithm) -> None:
        self.history.append(_feasible_objectives(algorithm.pop.get("F"), algorithm.pop.get("G")))


def _feasible_objectives(F: np.ndarray, G: np.ndarray) -> np.ndarray:
    """A generation's record for the convergence study: its feasible members' objectives."""
    return F[np.all(G <= 0, axis=1)].copy()
