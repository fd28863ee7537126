"""How far the simulated worst ratio of `coopnav simulate` overstates an exact prediction
from sampling alone (docs/validation.md, finding 4). Standard library only.

A design at its constraint has several UAVs whose true ratio is the same, rho, with equal x
and y variances (the wedge-5uav front: five GNSS-only UAVs, ratio 0.942). The simulation
estimates each UAV's 2x2 position second moment from R runs, each contributing the average
of K effectively independent error samples (the window's epochs are strongly correlated, so
K is small and not known exactly), takes lambda_max of each and the largest over the UAVs.
This prints the mean and median of that estimate divided by rho over many trials.
"""
import math
import random
import statistics


def lambda_max(a, b, c):
    """The largest eigenvalue of [[a, b], [b, c]]."""
    return (a + c) / 2 + math.sqrt(((a - c) / 2) ** 2 + b * b)


def worst_ratio(rng, runs, per_run, uavs, rho):
    worst = 0.0
    for _ in range(uavs):
        a = b = c = 0.0
        for _ in range(runs * per_run):
            x, y = rng.gauss(0, math.sqrt(rho)), rng.gauss(0, math.sqrt(rho))
            a, b, c = a + x * x, b + x * y, c + y * y
        n = runs * per_run
        worst = max(worst, lambda_max(a / n, b / n, c / n))
    return worst


def main():
    rng = random.Random(1)
    rho, trials = 0.942, 200
    print("| runs | samples per run | UAVs | mean / true | median / true |")
    print("|---|---|---|---|---|")
    for runs, per_run, uavs in [(100, 2, 5), (100, 3, 5), (100, 5, 5), (100, 3, 1),
                                (400, 3, 5), (1600, 3, 5)]:
        est = [worst_ratio(rng, runs, per_run, uavs, rho) / rho for _ in range(trials)]
        print(f"| {runs} | {per_run} | {uavs} | {statistics.mean(est):.3f} | "
              f"{statistics.median(est):.3f} |")


if __name__ == "__main__":
    main()
