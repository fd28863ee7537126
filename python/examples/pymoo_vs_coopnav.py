"""pymoo's NSGA-II on coopnav's evaluator against coopnav's own run, at coopnav's default
budget, on the paper scenario and on square-4uav (docs/python.md, "pymoo against coopnav").

    python python/examples/pymoo_vs_coopnav.py [SEEDS...]      # default: seeds 1 2 3

For each scenario and seed: ``coopnav.run`` (default effort), then NSGA-II (population 200,
as ``coopnav run --algorithm nsga2``; integer SBX and polynomial mutation) for as many
analyses as that run made. Both fronts' hypervolumes are measured with pymoo's HV indicator
at coopnav's reference point of the scenario (the one the run's archive records).
"""

import pathlib
import statistics
import sys
import time

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.indicators.hv import HV
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.repair.rounding import RoundingRepair
from pymoo.operators.sampling.rnd import IntegerRandomSampling
from pymoo.optimize import minimize

import coopnav
import coopnav.pymoo

ROOT = pathlib.Path(__file__).resolve().parents[2]


def nsga2_front(scenario, evaluations, seed):
    """The feasible front pymoo's NSGA-II finds in `evaluations` analyses."""
    algorithm = NSGA2(
        pop_size=200,
        sampling=IntegerRandomSampling(),
        crossover=SBX(prob=0.9, eta=3.0, vtype=float, repair=RoundingRepair()),
        mutation=PM(eta=3.0, vtype=float, repair=RoundingRepair()),
        eliminate_duplicates=True,
    )
    problem = coopnav.pymoo.Problem(scenario)
    result = minimize(problem, algorithm, ("n_evals", evaluations), seed=seed)
    if result.F is None:
        return np.empty((0, 3))
    feasible = np.all(np.atleast_2d(result.G) <= 0, axis=1)
    return np.atleast_2d(result.F)[feasible]


def main(seeds):
    for name in ("paper-3uav", "square-4uav"):
        scenario = coopnav.Scenario.load(ROOT / "scenarios" / f"{name}.toml")
        rows = []
        for seed in seeds:
            start = time.perf_counter()
            archive = coopnav.run(scenario, seed=seed)
            run_s = time.perf_counter() - start
            info = archive.run_info
            hv = HV(ref_point=np.array(info["reference_point"]))
            start = time.perf_counter()
            front = nsga2_front(scenario, info["evaluations"], seed)
            nsga2_s = time.perf_counter() - start
            rows.append((hv(archive.objectives), hv(front) if len(front) else 0.0))
            print(
                f"{name} seed {seed}: coopnav.run HV {rows[-1][0]:.6g} ({len(archive)} designs, "
                f"{info['evaluations']} analyses, {run_s:.1f} s; its own HV "
                f"{archive.hypervolume():.6g}); pymoo NSGA-II HV {rows[-1][1]:.6g} "
                f"({len(front)} designs, {nsga2_s:.1f} s)",
                flush=True,
            )
        ours = statistics.median(r[0] for r in rows)
        theirs = statistics.median(r[1] for r in rows)
        print(
            f"{name}: median HV coopnav.run {ours:.6g}, pymoo NSGA-II {theirs:.6g} "
            f"({100 * theirs / ours:.1f} % of coopnav's)"
        )


if __name__ == "__main__":
    main([int(s) for s in sys.argv[1:]] or [1, 2, 3])
