"""The NSGA-II problem: decision variables on a 0.1 grid, objectives and constraints vectorised.

pymoo sees integers k (decision = k * resolution, paper §IV.C), so sampling, crossover and
mutation stay on the grid (pymoo's integer-variable recipe: IntegerRandomSampling, SBX and
PM with RoundingRepair). `evaluate` is a `Problem` (not an `ElementwiseProblem`): the
whole population is evaluated in one vectorised call. A decision whose bounds coincide (a
replan's wait once the lane change has started) is fixed: pymoo sees only the free ones.
"""

from __future__ import annotations

import time

import numpy as np
from pymoo.core.problem import Problem

from rsu_planner.evaluation import CONSTRAINTS
from rsu_planner.parallel import SplitEvaluator
from rsu_planner.settings import DECISION_NAMES
from rsu_planner.state import PlanningState

RESOLUTION = 0.1  # paper §IV.C: the minimum change unit of every decision variable
STEPS_PER_UNIT = round(1 / RESOLUTION)  # decisions are k / 10, exact to the last digit


def decision_bounds(settings: dict) -> tuple[np.ndarray, np.ndarray]:
    """Integer bounds (in units of RESOLUTION) of the decision variables."""
    bounds = np.array([settings["decisions"][name] for name in DECISION_NAMES])
    return np.rint(bounds[:, 0] / RESOLUTION).astype(int), np.rint(bounds[:, 1] / RESOLUTION).astype(int)


class LaneChangeProblem(Problem):
    """Minimise (J_LC, J_TF) subject to G <= 0 over the free integer-coded decisions."""

    def __init__(self, state: PlanningState, settings: dict, evaluator: SplitEvaluator | None = None):
        low, high = decision_bounds(settings)
        self.free = low < high
        self.fixed_values = low.copy()
        super().__init__(
            n_var=int(self.free.sum()),
            n_obj=2,
            n_ieq_constr=len(CONSTRAINTS),
            xl=low[self.free],
            xu=high[self.free],
            vtype=int,
        )
        self.state = state
        self.settings = settings
        self.evaluator = SplitEvaluator(1) if evaluator is None else evaluator  # 1: every row here
        self.evaluator.bind(state, settings)
        self.evaluations = 0
        self.evaluation_time = 0.0

    def full(self, x: np.ndarray) -> np.ndarray:
        """Integer-coded rows of every decision, (N, 4), from rows of the free ones."""
        x = np.atleast_2d(x)
        out = np.broadcast_to(self.fixed_values, (x.shape[0], self.fixed_values.size)).copy()
        out[:, self.free] = x
        return out

    def evaluate_coded(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(F, G) of integer-coded rows of the free decisions, counted and timed."""
        started = time.perf_counter()
        F, G = self.evaluator(self.full(np.asarray(x)).astype(float) / STEPS_PER_UNIT)
        self.evaluation_time += time.perf_counter() - started
        self.evaluations += len(x)
        return F, G

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"], out["G"] = self.evaluate_coded(x)
