r"""Peers (PEERS.md): the same .fmu, the same objective and the same road, optimised by
scipy.optimize.dual_annealing and scipy.optimize.differential_evolution through fmpy, side by
side with our optimiser (`hpis-anneal optimize`, the Rust importer), at equal evaluation budgets.

    target/venv/bin/python fmu-tests/bench/peers.py --fmu target/fmu/hpis.fmu \
        --cli /tmp/target-peers/release/hpis-anneal --out target/peers \
        [--budgets 300,1000] [--layouts S2,S1] [--speeds 10,15,20] [--extra-seeds 2,3,4,5]
        [--stop 120] [--threads 2] [--preset presets/paper.toml] [--penalty step:200]
        [--seeds-at-every-speed] [--render-only] [--merge DIR DIR ...]

PEERS.md shows the results of the run with every option above (about 5.5 min on 2 cores).

The objective is the study's (STUDY.md, `cargo xtask study`): X = [b1, b2, c1, c2] in
b in [0, 3000] kg, c in [0, 10000] N s/m; f(X) = sum over the six `final:rms_*` outputs of
RMS(X)/RMS(S0) + 200 if any index is worse than S0's (the paper's step penalty; `--penalty
graded:W` adds W * sum of max(0, ratio - 1) instead, as `hpis-anneal --penalty graded:W` does). Every
evaluation is one co-simulation of T = 120 s (communication step 1 s; only the final values of
the FMU's own running RMS from t_settle = 5 s are read) on road seed 1, class B, internal road,
at the given speed, with the `paper` preset's vehicle (presets/paper.toml). The S0 baseline is
simulated once per speed by the same fmpy instance.

Budgets are made equal by a counting wrapper around the objective: it counts every call the
peer makes (its local searches' finite-difference gradients included) and raises after N calls;
the best point seen is the result. Besides that, each peer is run with its own defaults, told
the budget the way its API allows:
  - dual_annealing: maxfun = N (it stops itself near N; the wrapper makes it exactly <= N).
  - differential_evolution: popsize 15 (default: 15 * 4 = 60 per generation),
    maxiter = N // 60 - 1 generations, so the generations use 60 * (maxiter + 1) <= N and its
    default polish (L-BFGS-B) gets the remainder, cut at N by the wrapper.
Ours: the CLI with the study's settings (81 starts of the paper's grid, T0 1000, adaptive
cooling, chain length 1, 30 % of the budget for the compass search, search seed 1, 2 threads)
and --budget N, in a fresh output folder each time (no journal to answer from).

Everything is written to --out: results.json (every run), table.md (the table PEERS.md shows),
curves_<layout>_<speed>_<budget>[_seed<k>].csv (best f after each evaluation, three methods) and
curves_*.png when matplotlib happens to be importable (it is not a requirement).
"""
from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import time
import tomllib

# The peers run on one thread, as fmpy drives one instance: keep BLAS from spinning up more.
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
sys.path.insert(0, os.path.dirname(HERE))  # fmu-tests/, for `hpis_names`

from hpis_names import RMS_NAMES  # noqa: E402
PARAMS = ["b1", "b2", "c1", "c2"]
LOWER = [0.0, 0.0, 0.0, 0.0]
UPPER = [3000.0, 3000.0, 10000.0, 10000.0]
STARTS = {"b1": [980, 1960, 2940], "b2": [980, 1960, 2940],
          "c1": [2800, 5600, 8400], "c2": [2800, 5600, 8400]}
METHODS = ["ours", "dual_annealing", "differential_evolution"]


# ----------------------------------------------------------------------------- objective ----
class FmpyObjective:
    """One FMU2Slave instance, reused: fmi2Reset between evaluations (as the Rust importer's
    workers do), fixed settings + X set in the instantiated state, setupExperiment, initialise,
    doStep to the stop time, read the six RMS outputs, terminate."""

    def __init__(self, fmu_path, fixed, stop, comm, penalty="step:200"):
        self.md = read_model_description(fmu_path)
        self.unzipdir = extract(fmu_path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.stop, self.comm = stop, comm
        self.fixed = dict(fixed)
        self.penalty = parse_penalty(penalty)
        self.rms_vrs = [self.vars[n].valueReference for n in RMS_NAMES]
        self.x_vrs = [self.vars[n].valueReference for n in PARAMS]
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName="peers")
        self.slave.instantiate(loggingOn=False)
        self.fresh = True
        self.simulations = 0
        self.baseline = None

    def _typed(self, settings):
        reals, ints, bools = ([], []), ([], []), ([], [])
        for name, value in settings.items():
            v = self.vars[name]
            if v.type == "Real":
                reals[0].append(v.valueReference)
                reals[1].append(float(value))
            elif v.type == "Enumeration":
                if isinstance(value, str):
                    item = next((i for i in v.declaredType.items if i.name == value), None)
                    if item is None:
                        raise ValueError(f"{name} has no item {value!r}")
                    value = int(item.value)
                ints[0].append(v.valueReference)
                ints[1].append(int(value))
            elif v.type == "Integer":
                ints[0].append(v.valueReference)
                ints[1].append(int(value))
            elif v.type == "Boolean":
                bools[0].append(v.valueReference)
                bools[1].append(bool(value) if not isinstance(value, str) else value == "true")
            else:
                raise ValueError(f"{name}: type {v.type} not handled")
        return reals, ints, bools

    def rms(self, overrides=None, x=None):
        """The six final RMS values of one simulation (fixed settings + overrides + X)."""
        s = self.slave
        if not self.fresh:
            s.reset()
        self.fresh = False
        settings = dict(self.fixed)
        settings.update(overrides or {})
        reals, ints, bools = self._typed(settings)
        s.setupExperiment(startTime=0.0, stopTime=self.stop)
        if ints[0]:
            s.setInteger(*ints)
        if bools[0]:
            s.setBoolean(*bools)
        if reals[0]:
            s.setReal(*reals)
        if x is not None:
            s.setReal(self.x_vrs, [float(v) for v in x])
        s.enterInitializationMode()
        s.exitInitializationMode()
        n = int(math.floor(self.stop / self.comm + 1e-9))
        t = 0.0
        for i in range(1, n + 1):
            nxt = self.stop if abs(self.stop - i * self.comm) <= 1e-9 * self.comm else i * self.comm
            s.doStep(currentCommunicationPoint=t, communicationStepSize=nxt - t)
            t = nxt
        if self.stop - t > 1e-9 * self.comm:
            s.doStep(currentCommunicationPoint=t, communicationStepSize=self.stop - t)
        values = s.getReal(self.rms_vrs)
        s.terminate()
        self.simulations += 1
        return values

    def set_baseline(self):
        self.baseline = self.rms({"layout": "S0"})

    def f(self, x):
        """The study's objective: sum of ratios to S0 + the penalty."""
        try:
            values = self.rms(x=x)
        except Exception as e:  # a failed simulation: +inf, as the Rust objective does
            print(f"    simulation failed at {list(x)}: {e}", file=sys.stderr)
            self.fresh = True
            self.slave.freeInstance()
            self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                                   modelIdentifier=self.md.coSimulation.modelIdentifier,
                                   instanceName="peers")
            self.slave.instantiate(loggingOn=False)
            return math.inf
        ratios = [v / b for v, b in zip(values, self.baseline)]
        f = sum(ratios)
        kind, amount = self.penalty
        if kind == "step" and any(r > 1.0 for r in ratios):
            f += amount
        elif kind == "graded":
            f += amount * sum(max(0.0, r - 1.0) for r in ratios)
        return f if math.isfinite(f) else math.inf

    def close(self):
        self.slave.freeInstance()


def parse_penalty(text):
    """`step:P`, `graded:W` or `none`, as the CLI's --penalty."""
    if text == "none":
        return ("none", 0.0)
    kind, amount = text.split(":")
    if kind not in ("step", "graded"):
        raise ValueError(f"--penalty {text!r}: write step:P, graded:W or none")
    return (kind, float(amount))


class BudgetExhausted(Exception):
    pass


class Counted:
    """Counts every call, keeps the best point and the best-f curve, raises after `budget`."""

    def __init__(self, objective, budget):
        self.objective, self.budget = objective, budget
        self.n, self.best_f, self.best_x, self.curve = 0, math.inf, None, []
        self.failed = 0

    def __call__(self, x):
        if self.n >= self.budget:
            raise BudgetExhausted()
        f = self.objective.f(x)
        self.n += 1
        if not math.isfinite(f):
            self.failed += 1
        if f < self.best_f:
            self.best_f, self.best_x = f, [float(v) for v in x]
        self.curve.append(self.best_f)
        # SciPy's minimisers do not like inf; a failed point is just very bad.
        return f if math.isfinite(f) else 1e12


def run_peer(method, objective, budget, seed):
    counted = Counted(objective, budget)
    bounds = list(zip(LOWER, UPPER))
    stop = "budget"
    c0, w0 = time.process_time(), time.perf_counter()
    try:
        if method == "dual_annealing":
            r = so.dual_annealing(counted, bounds, maxfun=budget, rng=seed)
        elif method == "differential_evolution":
            maxiter = max(0, budget // (15 * len(PARAMS)) - 1)
            r = so.differential_evolution(counted, bounds, maxiter=maxiter, rng=seed)
        else:
            raise ValueError(method)
        msg = r.message if isinstance(r.message, str) else "; ".join(r.message)
        stop = f"own: {msg}"
    except BudgetExhausted:
        stop = "budget (counting wrapper)"
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    return dict(method=method, budget=budget, best_f=counted.best_f,
                x=dict(zip(PARAMS, counted.best_x)), evaluations=counted.n,
                failed=counted.failed, wall=wall, cpu=cpu, stop=stop, curve=counted.curve)


# -------------------------------------------------------------------------------- ours ------
def run_ours(cli, fmu, fixed, layout, budget, stop_time, comm, seed, threads, out_dir, penalty):
    if os.path.exists(out_dir):
        shutil.rmtree(out_dir)  # a fresh journal: every evaluation is really simulated
    cmd = [cli, "optimize", "--fmu", fmu]
    for p, lo, hi in zip(PARAMS, LOWER, UPPER):
        cmd += ["--param", f"{p}={lo:g}:{hi:g}"]
    for p in PARAMS:
        cmd += ["--start", f"{p}=" + ",".join(str(v) for v in STARTS[p])]
    for name, value in fixed.items():
        cmd += ["--set", f"{name}={value}"]
    cmd += ["--set", f"layout={layout}", "--baseline", "layout=S0", "--penalty", penalty]
    for n in RMS_NAMES:
        cmd += ["--objective", f"final:{n}"]
    cmd += ["--start", "0", "--stop", f"{stop_time:g}", "--step", f"{comm:g}",
            "--chain-length", "1", "--polish-fraction", "0.3",
            "--seed", str(seed), "--threads", str(threads), "--budget", str(budget),
            "--out", out_dir]
    c0 = os.times()
    w0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - w0
    c1 = os.times()
    if p.returncode != 0:
        raise RuntimeError(f"hpis-anneal failed ({p.returncode}):\n{p.stderr}")
    with open(os.path.join(out_dir, "result.json")) as fh:
        res = json.load(fh)
    with open(os.path.join(out_dir, "run.json")) as fh:
        run = json.load(fh)
    # best f against (really simulated) evaluations, from convergence.csv
    curve = []
    with open(os.path.join(out_dir, "convergence.csv")) as fh:
        for row in csv.DictReader(fh):
            e, b = int(row["evaluations"]), float(row["best_f"])
            while len(curve) < e:
                curve.append(b)
            if e > 0:
                curve[e - 1] = min(curve[e - 1], b)
    assert run["from_journal"] == 0, "ours must evaluate afresh"
    return dict(method="ours", budget=budget, best_f=res["best"]["f"], x=res["best"]["x"],
                evaluations=res["counts"]["evaluations"], failed=res["counts"]["failed"],
                cache_hits=res["counts"]["cache_hits"], wall=wall,
                cpu=(c1.children_user + c1.children_system) - (c0.children_user + c0.children_system),
                wall_inside=run["wall_seconds"],
                stop=", ".join(f"{k}: {res['stop'][k]}" for k in ("run", "anneal", "polish")
                               if k in res["stop"]), curve=curve,
                command=" ".join(cmd))


# ------------------------------------------------------------------------------ report ------
def fmt_x(x):
    return "(" + ", ".join(f"{x[p]:.0f}" for p in PARAMS) + ")"


def write_curves(path, runs, budget):
    cols = [r["curve"] for r in runs]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["evaluation"] + [f"best_f_{r['method']}" for r in runs])
        for i in range(budget):
            w.writerow([i + 1] + [repr(c[i]) if i < len(c) else "" for c in cols])


def maybe_plot(path, runs, title):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, ax = plt.subplots(figsize=(7, 4.5))
    # The gap above the best of these runs, on log axes: the methods differ by 1e-5 to 1e-1.
    low = min(r["best_f"] for r in runs)
    for r in runs:
        c = np.array(r["curve"]) - low + 1e-6
        ok = c < 100  # before the first point without penalty the curve is off the scale
        x = np.arange(1, len(c) + 1)
        ax.plot(x[ok], c[ok], label=f"{r['method']} ({r['best_f']:.5f})")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("evaluations")
    ax.set_ylabel(f"best f - {low:.5f} + 1e-6")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def best_at(curve, n):
    if not curve:
        return math.inf
    return curve[min(n, len(curve)) - 1]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=os.path.join(ROOT, "target/fmu/hpis.fmu"))
    ap.add_argument("--cli", default="/tmp/target-peers/release/hpis-anneal")
    ap.add_argument("--out", default=os.path.join(ROOT, "target/peers"))
    ap.add_argument("--preset", default=os.path.join(ROOT, "presets/paper.toml"))
    ap.add_argument("--budgets", default="300,1000")
    ap.add_argument("--layouts", default="S2,S1")
    ap.add_argument("--speeds", default="10")
    ap.add_argument("--stop", type=float, default=120.0)
    ap.add_argument("--comm", type=float, default=1.0)
    ap.add_argument("--settle", type=float, default=5.0)
    ap.add_argument("--road-seed", type=int, default=1)
    ap.add_argument("--seed", type=int, default=1, help="search seed of all three methods")
    ap.add_argument("--extra-seeds", default="",
                    help="more search seeds (e.g. 2,3,4,5), run at the first speed only, for the spread")
    ap.add_argument("--seeds-at-every-speed", action="store_true",
                    help="run --extra-seeds at every speed, not only the first")
    ap.add_argument("--penalty", default="step:200", help="step:P, graded:W or none")
    ap.add_argument("--threads", type=int, default=2, help="threads of ours")
    ap.add_argument("--merge", nargs="+", metavar="DIR",
                    help="merge the results.json of these output folders into OUT and render it")
    ap.add_argument("--render-only", action="store_true",
                    help="only rewrite table.md and the PNGs from an existing OUT/results.json")
    args = ap.parse_args()

    if args.merge:
        # Runs made in several invocations (e.g. seeds 1-3 and 4-5) rendered as one benchmark.
        parts = []
        for folder in args.merge:
            with open(os.path.join(folder, "results.json")) as fh:
                parts.append(json.load(fh))
        merged = dict(parts[0], runs=[r for p in parts for r in p["runs"]],
                      checks=[c for p in parts for c in p["checks"]])
        merged["meta"] = dict(parts[0]["meta"], merged_from=args.merge,
                              wall_total=sum(p["meta"]["wall_total"] for p in parts))
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "results.json"), "w") as fh:
            json.dump(merged, fh, indent=1)
        args.render_only = True
    if args.render_only:
        with open(os.path.join(args.out, "results.json")) as fh:
            d = json.load(fh)
        table = render(d["runs"], d["checks"], d["meta"])
        with open(os.path.join(args.out, "table.md"), "w") as fh:
            fh.write(table)
        groups = {}
        for r in d["runs"]:
            groups.setdefault((r["layout"], r["speed"], r["budget"], r["seed"]), []).append(r)
        for (layout, speed, budget, seed), rs in groups.items():
            tag = f"{layout}_{speed:g}_{budget}" + ("" if seed == d["meta"]["seed"] else f"_seed{seed}")
            maybe_plot(os.path.join(args.out, f"curves_{tag}.png"), rs,
                       f"{layout} at {speed:g} m/s, budget {budget}, seed {seed}")
        print(table)
        return

    os.makedirs(args.out, exist_ok=True)
    # One snapshot of the .fmu for all three methods, safe from a rebuild during the run.
    fmu = os.path.abspath(os.path.join(args.out, "hpis.fmu"))
    shutil.copyfile(os.path.abspath(args.fmu), fmu)
    budgets = [int(b) for b in args.budgets.split(",")]
    layouts = args.layouts.split(",")
    speeds = [float(s) for s in args.speeds.split(",")]
    extra = [int(s) for s in args.extra_seeds.split(",") if s.strip()]
    with open(args.preset, "rb") as fh:
        preset = tomllib.load(fh)

    t_start = time.perf_counter()
    load = os.getloadavg()
    meta = dict(python=sys.version.split()[0], scipy=scipy.__version__, fmpy=fmpy.__version__,
                numpy=np.__version__, machine=platform.machine(), cpus=os.cpu_count(),
                cpu_model=cpu_model(), loadavg_start=load, fmu=os.path.abspath(args.fmu),
                fmu_guid=read_model_description(fmu).guid, preset=args.preset,
                fmu_sha256=hashlib.sha256(open(fmu, "rb").read()).hexdigest(),
                penalty=args.penalty, stop=args.stop, comm=args.comm, settle=args.settle, road_seed=args.road_seed,
                seed=args.seed, extra_seeds=extra, threads=args.threads, budgets=budgets,
                argv=sys.argv)
    print(f"load average at start: {load}", file=sys.stderr)
    all_runs, checks, baselines = [], [], {}
    for k, speed in enumerate(speeds):
        fixed = dict(preset)
        fixed.update({"road_source": "internal", "road_class": "B", "seed": args.road_seed,
                      "speed": speed, "t_settle": args.settle})
        seeds = [args.seed] + (extra if k == 0 or args.seeds_at_every_speed else [])
        for layout in layouts:
            obj = FmpyObjective(fmu, dict(fixed, layout=layout), args.stop, args.comm, args.penalty)
            w0 = time.perf_counter()
            obj.set_baseline()
            base_wall = time.perf_counter() - w0
            case = f"{layout}_{speed:g}"
            baselines[case] = dict(rms=list(obj.baseline), wall=base_wall)
            print(f"{case}: S0 baseline {obj.baseline} ({base_wall * 1e3:.1f} ms)", file=sys.stderr)
            for seed in seeds:
                for budget in budgets:
                    tag = f"{case}_{budget}" + ("" if seed == args.seed else f"_seed{seed}")
                    runs = [run_ours(args.cli, fmu, fixed, layout, budget, args.stop, args.comm,
                                     seed, args.threads, os.path.join(args.out, "ours", tag),
                                     args.penalty)]
                    # the fmpy objective at our best X: the two importers must agree
                    f_py = obj.f([runs[0]["x"][p] for p in PARAMS])
                    checks.append(dict(case=case, budget=budget, seed=seed,
                                       f_rust=runs[0]["best_f"], f_fmpy=f_py,
                                       rel=abs(f_py - runs[0]["best_f"]) / abs(runs[0]["best_f"])))
                    for m in METHODS[1:]:
                        runs.append(run_peer(m, obj, budget, seed))
                    for r in runs:
                        r.update(case=case, layout=layout, speed=speed, seed=seed)
                        print(f"  {case} seed {seed} N={budget:<5} {r['method']:<23} f={r['best_f']:.6f} "
                              f"X={fmt_x(r['x'])} evals={r['evaluations']} wall={r['wall']:.2f}s "
                              f"cpu={r['cpu']:.2f}s stop={r['stop']}", file=sys.stderr, flush=True)
                    stem = os.path.join(args.out, f"curves_{tag}")
                    write_curves(stem + ".csv", runs, budget)
                    maybe_plot(stem + ".png", runs,
                               f"{layout} at {speed:g} m/s, budget {budget}, seed {seed}")
                    all_runs.extend(runs)
            obj.close()
    meta["wall_total"] = time.perf_counter() - t_start
    meta["loadavg_end"] = os.getloadavg()
    with open(os.path.join(args.out, "results.json"), "w") as fh:
        json.dump(dict(meta=meta, baselines=baselines, checks=checks, runs=all_runs), fh, indent=1)
    table = render(all_runs, checks, meta)
    with open(os.path.join(args.out, "table.md"), "w") as fh:
        fh.write(table)
    print(table)


def render(runs, checks, meta):
    best_known = {}
    for r in runs:
        best_known[r["case"]] = min(best_known.get(r["case"], math.inf), r["best_f"])
    main_seed = meta["seed"]
    lines = [f"Search seed {main_seed}. gap = best f - the best f any method found for the case "
             "in this run (all budgets and seeds); \"gap <= 1e-3 after\" = evaluations until the "
             "run's best came within 1e-3 of that; \"best f at 300\" reads a budget-1000 run's "
             "curve after 300 evaluations.", "",
             "| case | budget | method | best f | gap | X = (b1, b2, c1, c2) | evaluations | gap <= 1e-3 after | wall [s] | CPU [s] | best f at 300 | stopped by |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        if r["seed"] != main_seed:
            continue
        at300 = f"{best_at(r['curve'], 300):.5f}" if r["budget"] > 300 else ""
        near = next((i + 1 for i, v in enumerate(r["curve"]) if v - best_known[r["case"]] <= 1e-3), None)
        stop = r["stop"].replace("|", "/").replace("['", "").replace("']", "")
        lines.append(
            f"| {r['layout']} {r['speed']:g} m/s | {r['budget']} | {r['method']} | {r['best_f']:.5f} | "
            f"{r['best_f'] - best_known[r['case']]:.5f} | {fmt_x(r['x'])} | {r['evaluations']} | "
            f"{near if near else '-'} | {r['wall']:.2f} | {r['cpu']:.2f} | {at300} | {stop} |")
    seeds = sorted({r["seed"] for r in runs})
    every_speed = len({r["speed"] for r in runs if r["seed"] != main_seed}) > 1
    if len(seeds) > 1:
        lines += ["", f"Over search seeds {', '.join(map(str, seeds))} ({'every speed' if every_speed else 'first speed only'}): best f "
                  "median [min, max], how many seeds came within 1e-3 of the best known, "
                  "mean wall time.", "",
                  "| case | budget | method | median best f | min | max | within 1e-3 | mean wall [s] |",
                  "|---|---|---|---|---|---|---|---|"]
        groups = {}
        for r in runs:
            groups.setdefault((r["case"], r["budget"], r["method"]), []).append(r)
        for (case, budget, method), rs in groups.items():
            if len(rs) < 2:
                continue
            fs = sorted(r["best_f"] for r in rs)
            near = sum(1 for f in fs if f - best_known[case] <= 1e-3)
            lines.append(f"| {case.replace('_', ' ')} m/s | {budget} | {method} | {np.median(fs):.5f} | "
                         f"{fs[0]:.5f} | {fs[-1]:.5f} | {near}/{len(fs)} | "
                         f"{np.mean([r['wall'] for r in rs]):.2f} |")
    top = max(r["budget"] for r in runs)
    marks = [n for n in (100, 200, 300, 500) if n < top]
    if marks:
        lines += ["", f"Anytime: best f minus the best known after N evaluations, read off the "
                  f"budget-{top} runs' curves (median over the seeds run for the case), and the "
                  "evaluations until the best came within 1e-3 of the best known (median; - if "
                  "not in the median run).", "",
                  "| case | method | seeds | " + " | ".join(f"gap at {n}" for n in marks)
                  + f" | gap at {top} | evaluations to 1e-3 |",
                  "|---|---|---|" + "---|" * (len(marks) + 2)]
        groups = {}
        for r in runs:
            if r["budget"] == top:
                groups.setdefault((r["case"], r["method"]), []).append(r)
        for (case, method), rs in groups.items():
            bk = best_known[case]
            gaps = [f"{np.median([best_at(r['curve'], n) - bk for r in rs]):.5f}" for n in marks]
            hits = [next((i + 1 for i, v in enumerate(r["curve"]) if v - bk <= 1e-3), math.inf)
                    for r in rs]
            hit = np.median(hits)
            lines.append(f"| {case.replace('_', ' ')} m/s | {method} | {len(rs)} | "
                         + " | ".join(gaps)
                         + f" | {np.median([r['best_f'] - bk for r in rs]):.5f} | "
                         + (f"{hit:.0f}" if math.isfinite(hit) else "-") + " |")
    budgets = sorted({r["budget"] for r in runs})
    if len(budgets) > 1:
        lines += ["", "Separate runs: best f minus the best known of the run made with each budget "
                  "(median over the seeds run for the case), not a prefix of a longer run.", "",
                  "| case | method | seeds | " + " | ".join(f"budget {b}" for b in budgets) + " |",
                  "|---|---|---|" + "---|" * len(budgets)]
        groups = {}
        for r in runs:
            groups.setdefault((r["case"], r["method"]), {}).setdefault(r["budget"], []).append(r)
        for (case, method), by_budget in groups.items():
            bk = best_known[case]
            cells = [f"{np.median([r['best_f'] - bk for r in by_budget[b]]):.5f}"
                     if b in by_budget else "" for b in budgets]
            lines.append(f"| {case.replace('_', ' ')} m/s | {method} | "
                         f"{len(by_budget[budgets[-1]])} | " + " | ".join(cells) + " |")
        lines += ["", prefix_check(runs, budgets)]
    lines.append("")
    lines.append("fmpy's objective at ours' best X against the Rust importer's f: largest relative "
                 f"difference {max(c['rel'] for c in checks):.1e} over {len(checks)} points.")
    lines.append(f"FMU {meta['fmu']} (GUID {meta['fmu_guid']}, sha256 {meta['fmu_sha256'][:16]}...).")
    lines.append(f"Total wall time {meta['wall_total']:.1f} s; load average (1 min) at start "
                 f"{meta['loadavg_start'][0]:.2f}, at end {meta['loadavg_end'][0]:.2f}.")
    return "\n".join(lines) + "\n"


def prefix_check(runs, budgets):
    """Whether each method's budget-B run is the first B evaluations of its largest-budget run
    (same case and seed): the same best-f curve, evaluation by evaluation."""
    top, by_key, parts = budgets[-1], {}, []
    for r in runs:
        by_key[(r["method"], r["case"], r["seed"], r["budget"])] = r
    for method in METHODS:
        same = total = 0
        for (m, case, seed, b), r in by_key.items():
            long = by_key.get((m, case, seed, top))
            if m != method or b == top or long is None:
                continue
            total += 1
            same += r["curve"] == long["curve"][:len(r["curve"])]
        if total:
            parts.append(f"{method} {same}/{total}")
    return ("Prefix check (a budget-B run's best-f curve equal, evaluation by evaluation, to the "
            f"first evaluations of the budget-{top} run with the same case and seed): "
            + ", ".join(parts) + ".")


def cpu_model():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


if __name__ == "__main__":
    main()
