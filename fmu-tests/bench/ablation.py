#!/usr/bin/env python3
"""Ablation of hpis-anneal on the study's six cases: each improvement off in turn.

Runs `hpis-anneal optimize` with peers.py's settings (the paper's 81 starts, T0 1000,
--chain-length 1, --polish-fraction 0.3, the CLI's default stop rule, 2 threads, search seed 1)
once per (configuration, budget, case) and prints a Markdown table: best f minus the best f of
any run of this script for the case, the evaluations used, the median evaluations until the best
came within 1e-3 of that, and the summed wall time. Standard library only.

    python3 fmu-tests/bench/ablation.py --fmu target/fmu/hpis.fmu \
        --cli target/release/hpis-anneal --out target/ablation --budgets 300,1000
"""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import time
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PARAMS = {"b1": "0:3000", "b2": "0:3000", "c1": "0:10000", "c2": "0:10000"}
STARTS = {"b1": "980,1960,2940", "b2": "980,1960,2940", "c1": "2800,5600,8400",
          "c2": "2800,5600,8400"}
RMS = ["rms_body_acc", "rms_pitch_acc", "rms_sws_front", "rms_sws_rear", "rms_dtl_front",
       "rms_dtl_rear"]
CASES = [("S1", 10), ("S1", 15), ("S1", 20), ("S2", 10), ("S2", 15), ("S2", 20)]
CONFIGS = [("all on", []), ("--no-adaptive", ["--no-adaptive"]),
           ("--no-multistart", ["--no-multistart"]), ("--no-local-search", ["--no-local-search"]),
           ("--no-memory", ["--no-memory"]), ("--no-parallel", ["--no-parallel"])]


def run(a, preset, layout, speed, budget, flags, out):
    if os.path.exists(out):
        shutil.rmtree(out)  # a fresh journal: every evaluation is simulated
    cmd = [a.cli, "optimize", "--fmu", a.fmu]
    for p, box in PARAMS.items():
        cmd += ["--param", f"{p}={box}"]
        if "--no-multistart" not in flags:  # explicit starts need multi-start
            cmd += ["--start", f"{p}={STARTS[p]}"]
    sets = [f"{k}={v}" for k, v in preset.items()] + [
        "road_source=internal", "road_class=B", "seed=1", f"speed={speed}", "t_settle=5",
        f"layout={layout}"]
    for s in sets:
        cmd += ["--set", s]
    cmd += ["--baseline", "layout=S0", "--penalty", a.penalty]
    for n in RMS:
        cmd += ["--objective", f"final:{n}"]
    cmd += ["--start", "0", "--stop", "120", "--step", "1", "--chain-length", "1",
            "--polish-fraction", "0.3", "--seed", "1", "--threads", "2", "--budget", str(budget),
            "--out", out] + flags
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if p.returncode:
        sys.exit(f"hpis-anneal failed ({p.returncode}):\n{p.stderr}")
    with open(os.path.join(out, "result.json")) as fh:
        res = json.load(fh)
    curve = []  # best f after each simulated evaluation
    with open(os.path.join(out, "convergence.csv")) as fh:
        for row in csv.DictReader(fh):
            e, b = int(row["evaluations"]), float(row["best_f"])
            while len(curve) < e:
                curve.append(b)
            if e > 0:
                curve[e - 1] = min(curve[e - 1], b)
    return dict(f=res["best"]["f"], evaluations=res["counts"]["evaluations"], wall=wall,
                curve=curve, stop=res["stop"])


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=os.path.join(ROOT, "target/fmu/hpis.fmu"))
    ap.add_argument("--cli", default=os.path.join(ROOT, "target/release/hpis-anneal"))
    ap.add_argument("--out", default=os.path.join(ROOT, "target/ablation"))
    ap.add_argument("--preset", default=os.path.join(ROOT, "presets/paper.toml"))
    ap.add_argument("--penalty", default="step:200")
    ap.add_argument("--budgets", default="300,1000")
    a = ap.parse_args()
    with open(a.preset, "rb") as fh:
        preset = tomllib.load(fh)
    budgets = [int(b) for b in a.budgets.split(",")]
    runs = {}
    for budget in budgets:
        for name, flags in CONFIGS:
            for layout, speed in CASES:
                tag = f"{name.strip('-').replace(' ', '_')}_{budget}_{layout}_{speed}"
                r = run(a, preset, layout, speed, budget, flags, os.path.join(a.out, tag))
                runs[(name, budget, layout, speed)] = r
                print(f"{name} N={budget} {layout} {speed} m/s: f={r['f']:.6f} "
                      f"evaluations={r['evaluations']} wall={r['wall']:.1f}s", file=sys.stderr)
    best = {}
    for (_, _, layout, speed), r in runs.items():
        best[(layout, speed)] = min(best.get((layout, speed), r["f"]), r["f"])
    lines = ["| configuration | budget | " + " | ".join(f"{l} {s} m/s" for l, s in CASES)
             + " | evaluations used | median evaluations to 1e-3 | wall [s] |",
             "|---|---|" + "---|" * (len(CASES) + 3)]
    for budget in budgets:
        for name, _ in CONFIGS:
            rs = [runs[(name, budget, l, s)] for l, s in CASES]
            gaps = [r["f"] - best[c] for r, c in zip(rs, CASES)]
            hits = sorted(next((i + 1 for i, v in enumerate(r["curve"]) if v <= best[c] + 1e-3),
                               float("inf")) for r, c in zip(rs, CASES))
            med = (hits[2] + hits[3]) / 2
            lines.append(f"| {name} | {budget} | " + " | ".join(f"{g:+.5f}" for g in gaps)
                         + f" | {sum(r['evaluations'] for r in rs)} | "
                         + (f"{med:.0f}" if med != float("inf") else "-")
                         + f" | {sum(r['wall'] for r in rs):.1f} |")
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "ablation.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
