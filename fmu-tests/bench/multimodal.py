r"""The multimodal problem of PEERS.md: rastrigin.fmu (crates/rastrigin-fmu, a shifted,
anisotropic Rastrigin function of x1..x4, global minimum f = 0 at (1.3, -2.1, 3.7, 31.4), about
14 000 local minima in the box) optimised by our optimiser (`hpis-anneal optimize`, the Rust
importer, the command line's defaults, and with --no-multistart), scipy.optimize.dual_annealing and
scipy.optimize.differential_evolution (through fmpy), at equal evaluation budgets, over search
seeds 1..10.

    cargo xtask test-fmus                  # target/fmu/rastrigin.fmu
    target/venv/bin/python fmu-tests/bench/multimodal.py --fmu target/fmu/rastrigin.fmu \
        --cli target/release/hpis-anneal --out target/multimodal \
        [--budgets 1000,3000,10000,30000] [--seeds 1,...,10] [--render-only]

Every budget is a separate run of each method (ours plans its schedule and stop rule over the
budget). The peers get the budget as in peers.py: a counting wrapper raises after N calls (the
finite-difference gradients of their local searches included); dual_annealing(maxfun=N);
differential_evolution(maxiter=N // 60 - 1) (popsize 15 x 4). Success = best f <= 1e-3 (the
lowest local minimum other than the global one is about 0.5).

Writes OUT/results.json (every run, with its best-f curve), OUT/table.md, and OUT/anytime.png
(the median over seeds of best f against evaluations at the largest budget) when matplotlib is
importable (not a requirement).
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import time

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np
import scipy
import scipy.optimize as so
import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PARAMS = ["x1", "x2", "x3", "x4"]
# Ours with the command line's defaults, and with one chain from the box's centre instead of the
# 81-point start grid (the multi-start spreads the budget over 81 chains).
OURS = {"ours": [], "ours --no-multistart": ["--no-multistart"]}
METHODS = list(OURS) + ["dual_annealing", "differential_evolution"]
SUCCESS = 1e-3  # f at the global minimum is 0


class Objective:
    """One FMU2Slave, reset between evaluations: set X, initialise, one step of 1 s, read f."""

    def __init__(self, fmu_path):
        md = read_model_description(fmu_path)
        vrs = {v.name: v for v in md.modelVariables}
        self.bounds = [(float(vrs[p].min), float(vrs[p].max)) for p in PARAMS]
        self.x_vrs = [vrs[p].valueReference for p in PARAMS]
        self.f_vr = [vrs["f"].valueReference]
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu_path),
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName="multimodal")
        self.slave.instantiate(loggingOn=False)
        self.fresh = True

    def f(self, x):
        s = self.slave
        if not self.fresh:
            s.reset()
        self.fresh = False
        s.setupExperiment(startTime=0.0, stopTime=1.0)
        s.setReal(self.x_vrs, [float(v) for v in x])
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
        value = s.getReal(self.f_vr)[0]
        s.terminate()
        return value


class BudgetExhausted(Exception):
    pass


class Counted:
    """Counts every call, keeps the best point and the best-f curve, raises after `budget`."""

    def __init__(self, objective, budget):
        self.objective, self.budget = objective, budget
        self.n, self.best_f, self.best_x, self.curve = 0, math.inf, None, []

    def __call__(self, x):
        if self.n >= self.budget:
            raise BudgetExhausted()
        f = self.objective.f(x)
        self.n += 1
        if f < self.best_f:
            self.best_f, self.best_x = f, [float(v) for v in x]
        self.curve.append(self.best_f)
        return f


def run_peer(method, objective, budget, seed):
    counted = Counted(objective, budget)
    w0 = time.perf_counter()
    try:
        if method == "dual_annealing":
            so.dual_annealing(counted, objective.bounds, maxfun=budget, rng=seed)
        else:
            maxiter = max(0, budget // (15 * len(PARAMS)) - 1)
            so.differential_evolution(counted, objective.bounds, maxiter=maxiter, rng=seed)
    except BudgetExhausted:
        pass
    return dict(method=method, best_f=counted.best_f, x=counted.best_x,
                evaluations=counted.n, wall=time.perf_counter() - w0, curve=counted.curve)


def run_ours(cli, fmu, bounds, budget, seed, out_dir, variant="ours"):
    if os.path.exists(out_dir):
        shutil.rmtree(out_dir)  # no journal to answer from
    cmd = [cli, "optimize", "--fmu", fmu, "--objective", "final:f", "--seed", str(seed),
           "--threads", "1", "--budget", str(budget), "--out", out_dir] + OURS[variant]
    for p, (lo, hi) in zip(PARAMS, bounds):
        cmd += ["--param", f"{p}={lo:g}:{hi:g}"]
    w0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - w0
    if p.returncode != 0:
        raise RuntimeError(f"hpis-anneal failed ({p.returncode}):\n{p.stderr}")
    with open(os.path.join(out_dir, "result.json")) as fh:
        res = json.load(fh)
    curve = []
    with open(os.path.join(out_dir, "convergence.csv")) as fh:
        for row in csv.DictReader(fh):
            e, b = int(row["evaluations"]), float(row["best_f"])
            while len(curve) < e:
                curve.append(b)
            if e > 0:
                curve[e - 1] = min(curve[e - 1], b)
    return dict(method=variant, best_f=res["best"]["f"], x=[res["best"]["x"][p] for p in PARAMS],
                evaluations=res["counts"]["evaluations"], wall=wall, curve=curve,
                stop=res["stop"].get("why", ""))


def reached(curve, level=SUCCESS):
    return next((i + 1 for i, v in enumerate(curve) if v <= level), None)


def render(runs, meta):
    budgets = sorted({r["budget"] for r in runs})
    seeds = sorted({r["seed"] for r in runs})
    lines = [f"Search seeds {seeds[0]}-{seeds[-1]} ({len(seeds)} seeds); every budget a separate "
             "run. success = best f <= 1e-3 (global minimum 0); \"evaluations to 1e-3\" = median "
             "over the successful seeds of the evaluation at which the best first came within "
             "1e-3 [min, max].", "",
             "| budget | method | median best f | min | max | success | evaluations to 1e-3 | evaluations used (median) | mean wall [s] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for b in budgets:
        for m in METHODS:
            rs = [r for r in runs if r["budget"] == b and r["method"] == m]
            if not rs:
                continue
            fs = [r["best_f"] for r in rs]
            hits = [h for h in (reached(r["curve"]) for r in rs) if h is not None]
            hit = (f"{np.median(hits):.0f} [{min(hits)}, {max(hits)}]" if hits else "-")
            lines.append(f"| {b} | {m} | {np.median(fs):.3g} | {min(fs):.3g} | {max(fs):.3g} | "
                         f"{sum(f <= SUCCESS for f in fs)}/{len(fs)} | {hit} | "
                         f"{np.median([r['evaluations'] for r in rs]):.0f} | "
                         f"{np.mean([r['wall'] for r in rs]):.2f} |")
    top = budgets[-1]
    marks = [n for n in (300, 1000, 3000, 10000) if n < top]
    lines += ["", f"Anytime, from the budget-{top} runs: median over seeds of the best f after N "
              "evaluations (the prefix of a longer run, not a run with budget N).", "",
              "| method | " + " | ".join(f"N = {n}" for n in marks) + f" | N = {top} |",
              "|---|" + "---|" * (len(marks) + 1)]
    for m in METHODS:
        rs = [r for r in runs if r["budget"] == top and r["method"] == m]
        if rs:
            cells = [np.median([r["curve"][min(n, len(r["curve"])) - 1] for r in rs])
                     for n in marks + [top]]
            lines.append(f"| {m} | " + " | ".join(f"{c:.3g}" for c in cells) + " |")
    lines += ["", f"fmpy's f at ours' best x against the Rust importer's: largest relative "
              f"difference {meta['check_rel_max']:.1e} over {meta['checks']} points (absolute "
              f"{meta['check_abs_max']:.1e}).",
              f"Total wall time {meta['wall_total']:.1f} s; load average (1 min) at start "
              f"{meta['loadavg_start'][0]:.2f}, at end {meta['loadavg_end'][0]:.2f}."]
    return "\n".join(lines) + "\n"


def maybe_plot(path, runs):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    top = max(r["budget"] for r in runs)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for m in METHODS:
        rs = [r for r in runs if r["budget"] == top and r["method"] == m]
        if not rs:
            continue
        # A run that stopped early keeps its answer to the end of the axis.
        c = np.array([r["curve"] + [r["curve"][-1]] * (top - len(r["curve"])) for r in rs])
        ax.plot(np.arange(1, top + 1), np.maximum(np.median(c, axis=0), 1e-9), label=m)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("evaluations")
    ax.set_ylabel(f"best f (median over {len(rs)} seeds; global minimum 0)")
    ax.set_title(f"rastrigin.fmu, budget {top}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=os.path.join(ROOT, "target/fmu/rastrigin.fmu"))
    ap.add_argument("--cli", default=os.path.join(ROOT, "target/release/hpis-anneal"))
    ap.add_argument("--out", default=os.path.join(ROOT, "target/multimodal"))
    ap.add_argument("--budgets", default="1000,3000,10000,30000")
    ap.add_argument("--seeds", default="1,2,3,4,5,6,7,8,9,10")
    ap.add_argument("--render-only", action="store_true",
                    help="only rewrite table.md (and anytime.png) from OUT/results.json")
    args = ap.parse_args()
    if args.render_only:
        with open(os.path.join(args.out, "results.json")) as fh:
            d = json.load(fh)
        runs, meta = d["runs"], d["meta"]
    else:
        os.makedirs(args.out, exist_ok=True)
        fmu = os.path.abspath(os.path.join(args.out, "rastrigin.fmu"))
        shutil.copyfile(os.path.abspath(args.fmu), fmu)
        obj = Objective(fmu)
        meta = dict(python=sys.version.split()[0], scipy=scipy.__version__, fmpy=fmpy.__version__,
                    numpy=np.__version__, cpus=os.cpu_count(), machine=platform.machine(),
                    loadavg_start=os.getloadavg(), fmu_guid=read_model_description(fmu).guid,
                    argv=sys.argv)
        t0 = time.perf_counter()
        runs, rel, absd = [], [], []
        for budget in [int(b) for b in args.budgets.split(",")]:
            for seed in [int(s) for s in args.seeds.split(",")]:
                ours = [run_ours(args.cli, fmu, obj.bounds, budget, seed,
                                 os.path.join(args.out, "ours", f"{budget}_seed{seed}_{k}"), v)
                        for k, v in enumerate(OURS)]
                for r in ours:
                    f_py = obj.f(r["x"])
                    absd.append(abs(f_py - r["best_f"]))
                    rel.append(absd[-1] / max(abs(r["best_f"]), 1e-300))
                peers = [run_peer(m, obj, budget, seed) for m in METHODS[len(OURS):]]
                for r in ours + peers:
                    r.update(budget=budget, seed=seed)
                    print(f"N={budget:<6} seed {seed:<2} {r['method']:<23} f={r['best_f']:.4g} "
                          f"evals={r['evaluations']} wall={r['wall']:.2f}s", file=sys.stderr,
                          flush=True)
                    runs.append(r)
        meta.update(wall_total=time.perf_counter() - t0, loadavg_end=os.getloadavg(),
                    checks=len(rel), check_rel_max=max(rel), check_abs_max=max(absd))
        with open(os.path.join(args.out, "results.json"), "w") as fh:
            json.dump(dict(meta=meta, runs=runs), fh)
    table = render(runs, meta)
    with open(os.path.join(args.out, "table.md"), "w") as fh:
        fh.write(table)
    maybe_plot(os.path.join(args.out, "anytime.png"), runs)
    print(table)


if __name__ == "__main__":
    main()
