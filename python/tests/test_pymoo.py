"""coopnav.pymoo.Problem: pymoo's NSGA-II runs on coopnav's evaluator, and every point of its
front re-verifies with the CLI."""

import json

import numpy as np
import pytest

import coopnav
from conftest import ROOT, same

pymoo = pytest.importorskip("pymoo")
from pymoo.algorithms.moo.nsga2 import NSGA2  # noqa: E402
from pymoo.operators.crossover.sbx import SBX  # noqa: E402
from pymoo.operators.mutation.pm import PM  # noqa: E402
from pymoo.operators.repair.rounding import RoundingRepair  # noqa: E402
from pymoo.operators.sampling.rnd import IntegerRandomSampling  # noqa: E402
from pymoo.optimize import minimize  # noqa: E402

import coopnav.pymoo  # noqa: E402

PAPER = ROOT / "scenarios" / "paper-3uav.toml"


def test_the_problem_has_the_genome_the_objectives_and_one_constraint_per_baseline():
    scenario = coopnav.Scenario.load(PAPER)
    problem = coopnav.pymoo.Problem(scenario)
    bounds = scenario.genome_bounds()
    assert problem.n_var == len(bounds) and problem.n_obj == 3
    assert problem.n_ieq_constr == len(scenario.baselines) == 2
    assert list(problem.xl) == [0] * len(bounds) and list(problem.xu) == [b - 1 for b in bounds]
    richest = scenario.encode(scenario.richest())
    out = problem.evaluate(np.array([richest]), return_as_dictionary=True)
    e = scenario.evaluate(scenario.richest())
    keys = ("sensor_cost", "communication_cost", "computation_complexity")
    assert list(out["F"][0]) == [e[k] for k in keys]
    assert list(out["G"][0]) == [b["worst_ratio"] - 1 for b in e["baselines"]]


def test_an_nsga2_run_finishes_and_its_front_reverifies(cli, tmp_path):
    scenario = coopnav.Scenario.load(PAPER)
    problem = coopnav.pymoo.Problem(scenario)
    algorithm = NSGA2(
        pop_size=24,
        sampling=IntegerRandomSampling(),
        crossover=SBX(prob=0.9, eta=3.0, vtype=float, repair=RoundingRepair()),
        mutation=PM(eta=3.0, vtype=float, repair=RoundingRepair()),
        eliminate_duplicates=True,
    )
    result = minimize(problem, algorithm, ("n_gen", 10), seed=1, verbose=False)
    assert result.X is not None and len(result.X) > 0
    for x, f, g in zip(np.atleast_2d(result.X), np.atleast_2d(result.F), np.atleast_2d(result.G)):
        path = tmp_path / "point.toml"
        problem.design(x).to_toml(path, force=True)
        checked = json.loads(
            cli("evaluate", "--scenario", PAPER, "--design", path, "--json").stdout
        )
        assert checked["feasible"]
        assert list(f) == [
            checked["sensor_cost"],
            checked["communication_cost"],
            checked["computation_complexity"],
        ]
        assert list(g) == [b["worst_ratio"] - 1 for b in checked["baselines"]]
        assert all(v <= 0 for v in g)
        same(scenario.evaluate(path), checked)
