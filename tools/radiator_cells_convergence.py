#!/usr/bin/env python3
"""Convergence of the radiator's cell count (issue 11 point 4, docs/validation.md).

Runs every layout over both cycles with `[radiator.thermal] cells = N` for N = 1, 2, 4, …
(a copy of resources/components.toml per N) and prints, for each N, the largest change of
any reported temperature (`evtms run --json` keys ending in `_c`) when N is doubled, and its
largest difference from the finest N.

Usage: tools/radiator_cells_convergence.py [EVTMS] [MAX_N]   (default: target/release/evtms, 64)
"""
import json, os, re, subprocess, sys, tempfile

EVTMS = sys.argv[1] if len(sys.argv) > 1 else "target/release/evtms"
MAX_N = int(sys.argv[2]) if len(sys.argv) > 2 else 64
LAYOUTS, CYCLES = ["A1", "A2", "B1", "B2", "B3"], ["wltc", "artemis"]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BASE = open(os.path.join(ROOT, "resources", "components.toml")).read()


def temps(d, path=""):
    """Every reported temperature of a summary, by its path."""
    out = {}
    for k, v in d.items():
        p = f"{path}.{k}" if path else k
        if isinstance(v, dict):
            out.update(temps(v, p))
        elif k.endswith("_c") and k != "ambient_c" and isinstance(v, (int, float)):
            out[p] = v
    return out


def run(n, tmp):
    lib = re.sub(r"(?m)^\s*cells\s*=.*\n", "", BASE)
    lib = lib.replace("[radiator.thermal]\n", f"[radiator.thermal]\ncells = {n}\n", 1)
    f = os.path.join(tmp, f"components_{n}.toml")
    open(f, "w").write(lib)
    res, cost = {}, {}
    for lay in LAYOUTS:
        for cyc in CYCLES:
            s = json.loads(subprocess.check_output([EVTMS, "run", "--layout", lay, "--cycle", cyc, "--components", f, "--json"]))
            res[(lay, cyc)] = temps(s)
            cost[(lay, cyc)] = s["solver"]["rhs_evals"]
    return res, cost


with tempfile.TemporaryDirectory() as tmp:
    ns, n = [], 1
    while n <= MAX_N:
        ns.append(n)
        n *= 2
    runs = {n: run(n, tmp) for n in ns}
print("| N → 2N | largest change of a reported temperature (K) | where | B3/WLTC rhs evaluations at N |")
print("|---|---:|---|---:|")
for a, b in zip(ns, ns[1:]):
    worst, where = 0.0, ""
    for case, t in runs[a][0].items():
        for k, v in t.items():
            d = abs(runs[b][0][case][k] - v)
            if d > worst:
                worst, where = d, f"{case[0]}/{case[1]} {k}"
    print(f"| {a} → {b} | {worst:.3f} | {where} | {runs[a][1][('B3', 'wltc')]} |")
print()
fine = runs[ns[-1]][0]
for a in ns[:-1]:
    worst, where = max((abs(runs[a][0][case][k] - v), f"{case[0]}/{case[1]} {k}") for case, t in fine.items() for k, v in t.items())
    print(f"N = {a}: largest difference from N = {ns[-1]}: {worst:.3f} K ({where})")
print()
print("| layout/cycle | warmest motor °C at N = " + ", ".join(map(str, ns)) + " | warmest inverter °C |")
print("|---|---|---|")
for case in runs[1][0]:
    m = " / ".join(f"{runs[n][0][case]['motor_temp_max_c']:.2f}" for n in ns)
    i = " / ".join(f"{runs[n][0][case]['inverter_temp_max_c']:.2f}" for n in ns)
    print(f"| {case[0]}/{case[1]} | {m} | {i} |")
