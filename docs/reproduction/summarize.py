#!/usr/bin/env python3
"""Prints the tables of docs/paper-reproduction.md from the files run-all.sh writes.
Per-baseline communication/computation come from `coopnav evaluate --json` on each solution."""
import csv, json, subprocess, statistics, sys

B = "./target/release/coopnav"
D = "docs/reproduction"
S = "scenarios/paper-3uav.toml"
ARCH = ["fully-decentralized", "locally-decentralized", "locally-centralized", "fully-centralized"]

def per_baseline(path, size):
    out = []
    for k in range(1, size + 1):
        r = subprocess.run([B, "evaluate", "--scenario", S, "--design", path, "--index", str(k), "--json"],
                           capture_output=True, check=True, text=True)
        out.append(json.loads(r.stdout))
    return out

t5 = list(csv.DictReader(open("assets/paper-table5.csv")))
t6 = {r["architecture"]: r for r in csv.DictReader(open("assets/paper-table6.csv"))}
keys = ["sensor_cost", "communication_cost", "computation_complexity"]
print("| operator | seed | wall s | evaluations | feasible % | accepted % | insertions | archive | hypervolume | cost range | comm range | comp range |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
rows = {}
for nb in ["adaptive", "paper"]:
    for seed in range(1, 6):
        j = json.load(open(f"{D}/{nb}-{seed}.json"))
        wall = open(f"{D}/{nb}-{seed}.time").read().strip().splitlines()[-1]
        rg = j["ranges"]
        rows[(nb, seed)] = j
        print(f"| {nb} | {seed} | {wall} | {j['evaluations']} | {100*j['feasible_rate']:.2f} | {100*j['acceptance_rate']:.2f} | {j['insertions']} | {j['archive_size']} | {j['hypervolume']:.4e} | "
              f"{rg['sensor_cost'][0]:g}–{rg['sensor_cost'][1]:g} | {rg['communication_cost'][0]:.2f}–{rg['communication_cost'][1]:.2f} | {rg['computation_complexity'][0]:.1f}–{rg['computation_complexity'][1]:.1f} |")
v = {k: [float(r[k]) for r in t5] for k in keys}
print(f"| paper (Table 5) | – | – | – | – | – | – | 38 | – | {min(v[keys[0]]):g}–{max(v[keys[0]]):g} | {min(v[keys[1]]):.1f}–{max(v[keys[1]]):.1f} | {min(v[keys[2]]):.1f}–{max(v[keys[2]]):.1f} |")
print()
print("| operator | seed | " + " | ".join(f"B1 {a} | B2 {a}" for a in ARCH) + " |")
print("|---|---|" + "---|" * 8)
for (nb, seed), j in rows.items():
    c = [j["baselines"][b]["architectures"][a] for a in ARCH for b in range(2)]
    print(f"| {nb} | {seed} | " + " | ".join(str(x) for x in c) + " |")
print("| paper (Table 6) | – | " + " | ".join(f"{t6[a]['baseline1_cruise']} | {t6[a]['baseline2_approach']}" for a in ARCH) + " |")
print()
print("Remark 1 (mean per-baseline communication / computation over the archive, cruise vs approach):")
print()
print("| operator | seed | comm cruise | comm approach | comp cruise | comp approach | Remark 1 holds |")
print("|---|---|---|---|---|---|---|")
for (nb, seed), j in rows.items():
    ev = per_baseline(f"{D}/{nb}-{seed}.toml", j["archive_size"])
    m = [[statistics.mean(e["baselines"][b][k] for e in ev) for b in range(2)] for k in ["communication_cost", "computation_complexity"]]
    holds = m[0][1] >= m[0][0] and m[1][1] >= m[1][0]
    print(f"| {nb} | {seed} | {m[0][0]:.2f} | {m[0][1]:.2f} | {m[1][0]:.1f} | {m[1][1]:.1f} | {'yes' if holds else 'no'} |")
