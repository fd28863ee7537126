"""coopnav as a pymoo problem: ``coopnav.pymoo.Problem(scenario)``.

The variables are the genome of docs/spec.md §6 (integers, gene g from 0 to bounds[g] - 1),
the objectives coopnav's three (sensor cost, communication, computation; all minimised), and
the covariance requirement one inequality per baseline: worst ratio - 1 <= 0. pymoo's
NSGA-II or SMS-EMOA then run on coopnav's exact evaluator. This module needs pymoo
(``pip install coopnav[pymoo]``); ``import coopnav`` does not.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.problem import Problem as _PymooProblem

from . import Scenario

__all__ = ["Problem"]


class Problem(_PymooProblem):
    """The design problem of ``scenario`` for pymoo (integer variables, 3 objectives, one
    constraint per baseline)."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        bounds = np.asarray(scenario.genome_bounds(), dtype=int)
        super().__init__(
            n_var=len(bounds),
            n_obj=3,
            n_ieq_constr=len(scenario.baselines),
            xl=np.zeros(len(bounds), dtype=int),
            xu=bounds - 1,
            vtype=int,
        )

    def _evaluate(self, x, out, *args, **kwargs):
        genomes = np.rint(np.atleast_2d(x)).astype(np.int64).tolist()
        objectives, ratios = self.scenario.evaluate_genomes(genomes)
        out["F"] = np.asarray(objectives, dtype=float)
        # An unobservable baseline's ratio is infinite: a violation as large as pymoo holds.
        g = np.asarray(ratios, dtype=float) - 1.0
        out["G"] = np.nan_to_num(g, nan=np.finfo(float).max, posinf=np.finfo(float).max)

    def design(self, genome):
        """The ``coopnav.Design`` of one row of pymoo's X."""
        return self.scenario.decode(np.rint(genome).astype(np.int64).tolist())
