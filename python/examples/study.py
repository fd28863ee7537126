"""A notebook-sized study (docs/python.md, "A study"): load the paper scenario, run the
optimizer, plot the front, pick a design and fly it.

    python python/examples/study.py [OUT.png]      # default: front.png
"""

import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import coopnav  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "front.png")

scenario = coopnav.Scenario.load(ROOT / "scenarios" / "paper-3uav.toml")
archive = coopnav.run(scenario, seed=1)
F = archive.objectives  # sensor cost, communication, computation
print(f"{len(archive)} designs, hypervolume {archive.hypervolume():.6g}")

fig, ax = plt.subplots(figsize=(6, 4))
points = ax.scatter(F[:, 0], F[:, 1], c=F[:, 2], cmap="viridis")
fig.colorbar(points, label="computation complexity (weighted)")
ax.set_xlabel("sensor cost")
ax.set_ylabel("communication cost (items/epoch, weighted)")
ax.set_title(f"coopnav front of {scenario.name}, seed 1")

# The cheapest design whose communication is at most the front's median.
limit = sorted(F[:, 1])[len(F) // 2]
pick = min((k for k in range(len(F)) if F[k, 1] <= limit), key=lambda k: F[k, 0])
ax.scatter(F[pick, 0], F[pick, 1], s=160, facecolors="none", edgecolors="red", label="picked")
ax.legend()
fig.tight_layout()
fig.savefig(out, dpi=100)

design = archive[pick]
evaluation = scenario.evaluate(design)
print("picked:", [float(x) for x in F[pick]], [b["architecture"] for b in evaluation["baselines"]])
report = coopnav.simulate(scenario, design, runs=100, seed=1)
for b in report["baselines"]:
    print(
        f"  {b['name']}: predicted worst ratio "
        f"{max(u['predicted_ratio'] for u in b['uavs']):.3f}, simulated "
        f"{max(u['sample_ratio'] for u in b['uavs']):.3f}, verdict {b['verdict']}, "
        f"consistent {b['consistent']}"
    )
design.to_toml("picked.toml", force=True)
