"""Summarises the front validations of run-all.sh as the Markdown tables of docs/validation.md."""
import json
import statistics
import sys
from pathlib import Path

D = Path(sys.argv[1])
NAMES = ["paper-1", "paper-2", "paper-3", "relay-6uav", "wedge-5uav"]
# formation keeping with the default (relinearising) filters, with the plain EKF, open loop
TRUTHS = ["formation-keeping", "formation-keeping-ekf", "open-loop"]


def load(name, truth):
    return json.loads((D / f"{name}-{truth}.json").read_text())["solutions"]


print("| front | truth, filters | designs | met in simulation | consistent | predicted <= 0.9 and missed | median sim/pred | worst sim/pred |")
print("|---|---|---|---|---|---|---|---|")
for name in NAMES:
    for truth in TRUTHS:
        sols = load(name, truth)
        ratios = [s["simulated_worst_ratio"] / s["predicted_worst_ratio"] for s in sols]
        met = sum(s["requirement_met"] for s in sols)
        consistent = sum(s["consistent"] for s in sols)
        missed = [s["index"] for s in sols
                  if s["predicted_worst_ratio"] <= 0.9 and not s["requirement_met"]]
        print(f"| {name} | {truth} | {len(sols)} | {met} | {consistent} | {len(missed)} {missed if missed else ''} "
              f"| {statistics.median(ratios):.3f} | {max(ratios):.3f} |")

print()
for name in NAMES:
    print(f"### {name}")
    print()
    fk, ol = load(name, "formation-keeping"), load(name, "open-loop")
    base = [b["name"] for b in fk[0]["baselines"]]
    head = "| # | sensor | comm | comp | " + " | ".join(
        f"{b} pred | {b} sim closed | {b} sim open" for b in base) + " | met closed | consistent closed | met open |"
    print(head)
    print("|" + "---|" * (4 + 3 * len(base) + 3))
    for a, b in zip(fk, ol):
        cells = [str(a["index"]), f"{a['sensor_cost']:.0f}", f"{a['communication_cost']:.2f}",
                 f"{a['computation_complexity']:.1f}"]
        for x, y in zip(a["baselines"], b["baselines"]):
            cells += [f"{x['predicted_ratio']:.3f}", f"{x['simulated_ratio']:.3f}", f"{y['simulated_ratio']:.3f}"]
        yn = lambda v: "yes" if v else "NO"
        cells += [yn(a["requirement_met"]), yn(a["consistent"]), yn(b["requirement_met"])]
        print("| " + " | ".join(cells) + " |")
    print()
