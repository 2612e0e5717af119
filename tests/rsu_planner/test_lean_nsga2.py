"""The lean NSGA-II loop against pymoo's own run: equal bit for bit, draw for draw."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.operators.survival.rank_and_crowding import RankAndCrowding
from pymoo.optimize import minimize
from rsu_planner.planner import PM_ETA, SBX_ETA, plan, pymoo_nsga2
from rsu_planner.settings import load_planner_settings, prediction_overrides
from rsu_planner.state import planning_state
from vehicle_sim.parameters import load_drivers
from vehicle_sim.scenario import build_scene, load_scenario

from rsu_planner import lean_nsga2

DRIVERS = load_drivers()
SETTINGS = load_planner_settings(overrides=prediction_overrides(DRIVERS))


class SmallGrid(Problem):
    """Two objectives over a small integer grid, half of it infeasible: duplicates, ties and
    infeasible members in every generation, and a grid the population can exhaust."""

    def __init__(self, high: int):
        super().__init__(n_var=3, n_obj=2, n_ieq_constr=2, xl=np.zeros(3, int), xu=np.full(3, high), vtype=int)

    def evaluate_rows(self, X):
        X = np.asarray(X, float)
        F = np.stack([X[:, 0] + 0.1 * X[:, 2], (X[:, 1] - 3.0) ** 2 - X[:, 0]], axis=1)
        G = np.stack([X[:, 0] + X[:, 1] - 1.5 * X[:, 2] - 4.0, 1.0 - X.sum(axis=1)], axis=1)
        return F, G

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"], out["G"] = self.evaluate_rows(x)


@pytest.mark.parametrize("high, population, generations, seed", [(9, 12, 15, 0), (9, 12, 15, 5), (3, 10, 12, 2)])
def test_lean_run_equals_pymoo_on_a_small_grid(high, population, generations, seed):
    problem = SmallGrid(high)
    reference = minimize(problem, pymoo_nsga2(population), ("n_gen", generations), seed=seed)
    X, F, G, _ = lean_nsga2.minimize(
        problem.evaluate_rows, problem.xl, problem.xu, population, generations, seed, eta_c=SBX_ETA, eta_m=PM_ETA
    )
    assert np.array_equal(X, reference.pop.get("X")) and np.array_equal(F, reference.pop.get("F"))
    assert np.array_equal(G, reference.pop.get("G"))


def test_lean_run_stops_where_pymoo_stops_on_an_exhausted_grid():
    problem = SmallGrid(1)  # 8 points for a population of 6: the offspring cannot be filled
    reference = minimize(problem, pymoo_nsga2(6), ("n_gen", 8), seed=3)
    X, _, _, run = lean_nsga2.minimize(problem.evaluate_rows, problem.xl, problem.xu, 6, 8, 3)
    assert np.array_equal(X, reference.pop.get("X")) and run <= 8


def test_survival_equals_pymoo_rank_and_crowding():
    rng = np.random.default_rng(4)
    for size in (5, 17, 30):
        F = np.round(rng.random((40, 2)), 1)  # rounded: ties and duplicate points
        G = np.stack([rng.random(40) - 0.7, np.zeros(40)], axis=1)
        pop = Population.new(X=np.arange(40)[:, None].astype(float), F=F, G=G)
        problem = Problem(n_var=1, n_obj=2, n_ieq_constr=2)
        kept = RankAndCrowding().do(problem, pop, n_survive=size, random_state=np.random.default_rng(size))
        order, crowding = lean_nsga2.survivors(F, lean_nsga2.violation(G), size, np.random.default_rng(size))
        assert order.tolist() == kept.get("X")[:, 0].astype(int).tolist()
        feasible = lean_nsga2.violation(G)[order] <= 0
        assert np.array_equal(crowding[feasible], kept.get("crowding")[feasible].astype(float))


@pytest.fixture(scope="module")
def state():
    config = load_scenario()
    return planning_state(build_scene(config, DRIVERS), config, SETTINGS)


@pytest.mark.parametrize("seed", [1, 4])
def test_lean_plan_equals_pymoo_plan(state, seed):
    """The plan at t0: the same last population, front, selection and convergence record."""
    settings = {**SETTINGS, "solver": {**SETTINGS["solver"], "seed": seed}}
    lean = plan(state, settings, keep_history=True, optimizer="lean")
    reference = plan(state, settings, keep_history=True, optimizer="pymoo")
    assert np.array_equal(lean.population, reference.population)
    assert np.array_equal(lean.front_objectives, reference.front_objectives)
    assert np.array_equal(lean.selected.decisions, reference.selected.decisions)
    assert lean.evaluations == reference.evaluations and lean.generations == reference.generations
    assert len(lean.history) == len(reference.history) == settings["solver"]["generations"]
    assert all(np.array_equal(a, b) for a, b in zip(lean.history, reference.history, strict=True))


def test_lean_warm_start_equals_pymoo_warm_start(state):
    """A replan's first population (repeated rows among it) and a short budget, as the receding RSU runs."""
    first = plan(state, SETTINGS)
    initial = np.concatenate([first.population[:40], first.population[:5]])
    lean = plan(state, SETTINGS, initial=initial, generations=9, optimizer="lean")
    reference = plan(state, SETTINGS, initial=initial, generations=9, optimizer="pymoo")
    assert np.array_equal(lean.population, reference.population)
    assert lean.evaluations == reference.evaluations


def test_compiled_crowding_distance_is_pymoos():
    """`crowding.crowding_distance` gives pymoo's crowding distances (`get_crowding_function("cd")`,
    what RankAndCrowding uses) bit for bit: fronts of every size, ties within an objective, an
    objective without range, repeated points, infinite values, three objectives."""
    from pymoo.operators.survival.rank_and_crowding.metrics import get_crowding_function
    from rsu_planner.crowding import crowding_distance

    pymoos = get_crowding_function("cd")
    rng = np.random.default_rng(4)
    fronts = [rng.random((n, 2)) for n in range(0, 12)] + [np.round(rng.random((30, 2)), 1) for _ in range(20)]
    fronts += [np.column_stack([rng.random(9), np.full(9, 2.5)]), np.repeat(rng.random((3, 2)), 3, axis=0)]
    fronts += [np.array([[0.0, 1.0], [np.inf, 0.5], [1.0, np.inf], [0.5, 0.5]]), rng.random((15, 3))]
    for F in fronts:
        with np.errstate(invalid="ignore"):  # pymoo's inf - inf, which it maps to 0 as the kernel does
            expected = pymoos.do(F)
        assert np.array_equal(crowding_distance(np.ascontiguousarray(F)), expected, equal_nan=True), F


def _parent_cases(rng):
    """(X, xl, xu, eta): integer grids and real values, equal bounds, equal parents, parents at
    and outside the bounds, one mating and many, one variable and many, several distribution indices."""
    for n_matings, n_var, eta in [(1, 1, 3.0), (3, 4, 3.0), (30, 4, 3.0), (7, 6, 15.0), (50, 2, 20.0), (13, 5, 3.0)]:
        xl = rng.integers(-5, 3, n_var).astype(float)
        xu = xl + rng.integers(0, 12, n_var)  # some bounds equal
        grid = rng.integers(xl, xu + 1, (2, n_matings, n_var)).astype(float)
        real = xl + (xu - xl) * rng.random((2, n_matings, n_var))
        real[1, ::2] = real[0, ::2]  # parents too close to cross
        real[0, 1::3] = xu  # at a bound
        real[1, 2::4] = xl - 1.5  # outside: both repair it
        yield grid, xl, xu, eta
        yield real, xl, xu, eta


def test_compiled_sbx_is_pymoos_cross_sbx_draw_for_draw():
    """`variation.simulated_binary_crossover` gives pymoo's `cross_sbx` children bit for bit and
    leaves the generator where pymoo leaves it (its powers are numpy's, on pymoo's arrays)."""
    from pymoo.operators.crossover.sbx import cross_sbx
    from rsu_planner.variation import simulated_binary_crossover

    for case, (X, xl, xu, eta) in enumerate(_parent_cases(np.random.default_rng(7))):
        for prob_var, prob_bin in [(0.5, 0.5), (0.9, 0.2)]:
            n_matings = X.shape[1]
            mine, theirs = np.random.default_rng(case), np.random.default_rng(case)
            with np.errstate(invalid="ignore"):  # a parent outside its bounds: a power of a negative beta
                expected = cross_sbx(
                    X.copy(), xl, xu, np.full((n_matings, 1), eta), np.full((n_matings, 1), prob_var),
                    np.full((n_matings, 1), prob_bin), random_state=theirs,
                )  # fmt: skip
                children = simulated_binary_crossover(X, xl, xu, eta, prob_var, prob_bin, mine)
            assert np.array_equal(children, expected, equal_nan=True), (case, prob_var)
            assert mine.random() == theirs.random()


def test_compiled_polynomial_mutation_is_pymoos_mut_pm_draw_for_draw():
    """`variation.polynomial_mutation` gives pymoo's `mut_pm` (at_least_once False) bit for bit and
    leaves the generator where pymoo leaves it."""
    from pymoo.operators.mutation.pm import mut_pm
    from rsu_planner.variation import polynomial_mutation

    for case, (X, xl, xu, eta) in enumerate(_parent_cases(np.random.default_rng(8))):
        rows = X.reshape(-1, X.shape[-1])
        for prob in (0.25, 1.0):
            mine, theirs = np.random.default_rng(case), np.random.default_rng(case)
            expected = mut_pm(rows.copy(), xl, xu, np.full(len(rows), eta), np.full(len(rows), prob), False,
                              random_state=theirs)  # fmt: skip
            mutated = polynomial_mutation(rows, xl, xu, eta, prob, mine)
            assert np.array_equal(mutated, expected, equal_nan=True), (case, prob)
            assert mine.random() == theirs.random()
