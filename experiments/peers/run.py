#!/usr/bin/python3
"""Study 8: stereoloop's controllers against Optuna's samplers, evaluation for evaluation.

Usage: experiments/peers/run.py [--out DIR] [--quick] [--jobs N] [--seeds K]

Plants (through the Python module, stereoloop.Plant and stereoloop.tune, the engine `tune` runs):
  bm    opencv-bm, the bm-expected-error loop (tune's default for BM): uniquenessRatio 0..50,
        blockSize 7..35, textureThreshold 0..20, speckleWindowSize 0..200 (speckleRange 4);
        predicted-bad-2 subject to predicted-err-2 no higher than at the start.
  sgbm  opencv-sgbm from OpenCV's sample parameters, the same objective (sgbm-expected-error's)
        on four actuators: blockSize 3..15, P2 400..4000, uniquenessRatio 0..30,
        speckleWindowSize 0..200 (P1 200, so P2 > P1 everywhere).
on six shared Middlebury scenes, with five seeds each.

Methods: stereoloop's bayes, nlopt:LN_SBPLX (the presets' controller), ceres-surrogate, es and
nlopt:GN_DIRECT_L, each one `stereoloop.tune(..., budget=100)`; Optuna 3.1's TPE, CMA-ES and random
samplers, each 100 trials of `Plant.evaluate` with the start point enqueued as the first trial (the
point every stereoloop controller measures first). A trial is one evaluation whether or not it
repeats a point; a stereoloop evaluation is one measured point (memo hits are free).

Reported per plant (family x scene): the best cost after 10, 25, 50 and 100 evaluations (mean over
seeds), the evaluations needed to come within 1 % of the best cost any method found on that plant,
the wall time per run, the ground truth (gt-bad-2) at each pick, and bayes's own time against the
matcher's. Writes OUT/report.md, OUT/peers.json and OUT/best_cost.png; every finished run is kept in
OUT/runs/ (written atomically), so a rerun after a kill measures only what is missing.

Optuna is a dependency of this study only: `scripts/setup peers` installs Debian's python3-optuna.
"""
import argparse
import json
import math
import multiprocessing
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                "confidence"))
# Every shared scene with its folder and numDisparities (the confidence study's table).
from scenes import DATA, ROOT, SCENES  # noqa: E402

BUILD = os.environ.get("BUILD_DIR", os.path.join(ROOT, "build"))
sys.path.insert(0, os.path.join(BUILD, "python"))

STUDY_SCENES = ["teddy", "cones", "Aloe", "Cloth3", "Baby1", "Rocks1"]
# Scenes for choosing bayes's defaults (--scenes tuning), none of them a study scene, so that the
# study judges defaults that were not fitted to it.
TUNING_SCENES = ["tsukuba", "venus", "Bowling1", "Lampshade1", "Monopoly", "Flowerpots"]

FAMILIES = {
    "bm": {"matcher": "opencv-bm", "preset": "bm-expected-error", "actuators": None,
           "parameters": {}},
    "sgbm": {"matcher": "opencv-sgbm", "preset": "sgbm-expected-error",
             "actuators": ["blockSize=3:15", "P2=400:4000", "uniquenessRatio=0:30",
                           "speckleWindowSize=0:200"],
             "parameters": {}},
}
STEREOLOOP = ["bayes", "nlopt:LN_SBPLX", "ceres-surrogate", "es", "nlopt:GN_DIRECT_L"]
OPTUNA = ["optuna:tpe", "optuna:cmaes", "optuna:random"]
BUDGETS = [10, 25, 50, 100]
WITHIN = 0.01  # "Within 1 %" of the best known cost: cost <= best + WITHIN * |best|.


def atomic_json(path, value):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(value, f)
    os.replace(tmp, path)


def scene_of(name):
    import stereoloop
    folder, _ = SCENES[name]
    return stereoloop.load_scene(os.path.join(DATA, folder))


def parameters_of(family, scene):
    return dict(FAMILIES[family]["parameters"], numDisparities=SCENES[scene][1])


def controller_of(method):
    """'bayes' -> ('bayes', {}); 'bayes[initial_points=5,xi=0.1]' -> ('bayes', {...})."""
    if "[" not in method:
        return method, {}
    name, rest = method.split("[", 1)
    options = dict(item.split("=", 1) for item in rest.rstrip("]").split(",") if item)
    return name, options


def run_stereoloop(family, scene, method, seed, budget):
    import stereoloop
    fam = FAMILIES[family]
    controller, options = controller_of(method)
    t0 = time.time()
    r = stereoloop.tune(scene_of(scene), fam["matcher"], parameters=parameters_of(family, scene),
                        actuators=fam["actuators"], preset=fam["preset"], controller=controller,
                        options=options, budget=budget, seed=seed, threads=1)
    wall = time.time() - t0
    costs, gt = [], []
    for e in r["trace"]:
        if e["cached"]:
            continue
        costs.append(e["cost"])
        gt.append(e["metrics"].get("gt-bad-2"))
    return {"costs": costs, "gt_bad_2": gt, "wall_seconds": wall,
            "controller_seconds": r.get("controller_seconds"),
            "measuring_seconds": r.get("measuring_seconds")}


def run_optuna(family, scene, method, seed, budget):
    import optuna
    import stereoloop
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    fam = FAMILIES[family]
    t0 = time.time()
    plant = stereoloop.Plant(scene_of(scene), fam["matcher"],
                             parameters=parameters_of(family, scene), actuators=fam["actuators"],
                             preset=fam["preset"], threads=1)
    axes = plant.actuators
    sampler = {"optuna:tpe": lambda: optuna.samplers.TPESampler(seed=seed),
               "optuna:cmaes": lambda: optuna.samplers.CmaEsSampler(seed=seed),
               "optuna:random": lambda: optuna.samplers.RandomSampler(seed=seed)}[method]()
    study = optuna.create_study(sampler=sampler, direction="minimize")
    study.enqueue_trial(plant.start)
    costs, gt = [], []
    measuring = [0.0]

    def objective(trial):
        values = {}
        for a in axes:
            if a["integer"]:
                values[a["name"]] = trial.suggest_int(a["name"], int(a["lo"]), int(a["hi"]),
                                                      step=int(round(a["step"])) or 1)
            else:
                values[a["name"]] = trial.suggest_float(a["name"], a["lo"], a["hi"])
        got = plant.evaluate(values)
        measuring[0] += got["seconds"]
        costs.append(got["cost"])
        gt.append(got["metrics"].get("gt-bad-2"))
        return got["cost"]

    study.optimize(objective, n_trials=budget)
    wall = time.time() - t0
    return {"costs": costs, "gt_bad_2": gt, "wall_seconds": wall,
            "controller_seconds": wall - measuring[0], "measuring_seconds": measuring[0]}


def job(args):
    family, scene, method, seed, budget, out = args
    safe = "".join(c if c.isalnum() or c in "-_.=" else "_" for c in method)
    path = os.path.join(out, "runs", family, scene, f"{safe}-{seed}.json")
    if os.path.exists(path):
        with open(path) as f:
            kept = json.load(f)
        if kept.get("budget") == budget:
            return (family, scene, method, seed), kept
    run = run_optuna if method.startswith("optuna:") else run_stereoloop
    result = run(family, scene, method, seed, budget)
    result["budget"] = budget
    atomic_json(path, result)
    return (family, scene, method, seed), result


def best_after(costs, k):
    """The best cost among the first k evaluations (fewer when the run stopped early)."""
    return min(costs[:k]) if costs else math.inf


def pick_gt(run, k):
    """gt-bad-2 at the best of the first k evaluations."""
    c = run["costs"][:k]
    if not c:
        return math.nan
    j = min(range(len(c)), key=lambda i: c[i])
    v = run["gt_bad_2"][j]
    return math.nan if v is None else v


def evaluations_within(costs, target):
    for i, c in enumerate(costs):
        if c <= target:
            return i + 1
    return None


def mean(v):
    v = [x for x in v if x is not None and math.isfinite(x)]
    return sum(v) / len(v) if v else math.nan


def fmt(v, d=4):
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.{d}f}"


def analyse(runs, families, scenes, methods, seeds, budget):
    out = {"plants": {}, "budgets": BUDGETS}
    for family in families:
        for scene in scenes:
            plant = {}
            all_costs = [c for m in methods for s in seeds for c in runs[(family, scene, m, s)]["costs"]]
            best_known = min(all_costs)
            target = best_known + WITHIN * abs(best_known)
            for m in methods:
                rs = [runs[(family, scene, m, s)] for s in seeds]
                within = [evaluations_within(r["costs"], target) for r in rs]
                plant[m] = {
                    "best": {k: mean([best_after(r["costs"], k) for r in rs]) for k in BUDGETS},
                    "gt_bad_2": {k: mean([pick_gt(r, k) for r in rs]) for k in BUDGETS},
                    "within": {"reached": sum(w is not None for w in within),
                               "mean_evaluations": mean([w for w in within if w is not None])},
                    "wall_seconds": mean([r["wall_seconds"] for r in rs]),
                    "controller_seconds": mean([r.get("controller_seconds") for r in rs]),
                    "measuring_seconds": mean([r.get("measuring_seconds") for r in rs]),
                    # Mean best cost after k evaluations for k = 1..budget (the curves).
                    "curve": [mean([best_after(r["costs"], k) for r in rs])
                              for k in range(1, budget + 1)],
                }
            out["plants"][f"{family}/{scene}"] = {"best_known": best_known, "methods": plant}
    return out


def report(study, methods, seeds):
    lines = ["## Study 8: stereoloop's controllers against Optuna\n",
             f"Seeds {', '.join(map(str, seeds))}; mean over the seeds of the best cost after "
             f"k evaluations (lower is better).\n"]
    plants = study["plants"]
    for k in BUDGETS:
        lines.append(f"\n**After {k} evaluations** (best cost, mean over seeds)\n")
        lines.append("| plant | " + " | ".join(methods) + " |")
        lines.append("|---|" + "---|" * len(methods))
        for name, p in plants.items():
            row = [p["methods"][m]["best"][k] for m in methods]
            low = min(row)
            cells = [("**" + fmt(v) + "**") if v == low else fmt(v) for v in row]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    # The comparisons the controller is judged by.
    ours = next(m for m in methods if m.startswith("bayes"))
    lines.append(f"\n**{ours} against Optuna** (plants where its mean best cost is no worse / "
                 "lower)\n")
    lines.append("| comparison | plants |")
    lines.append("|---|---|")
    n = len(plants)
    for k, other, op in [(25, "optuna:tpe", "<="), (10, "optuna:random", "<"), (10, "optuna:tpe", "<="),
                         (50, "optuna:tpe", "<="), (100, "optuna:tpe", "<="),
                         (25, "optuna:cmaes", "<=")]:
        if k not in BUDGETS or other not in methods:
            continue
        wins = 0
        for p in plants.values():
            a, b = p["methods"][ours]["best"][k], p["methods"][other]["best"][k]
            wins += (a <= b) if op == "<=" else (a < b)
        word = "no worse than" if op == "<=" else "lower than"
        lines.append(f"| after {k}: {ours} {word} {other} | {wins} of {n} |")
    lines.append("\n**Evaluations to come within 1 % of the best cost known on the plant** "
                 "(mean over the seeds that reached it; runs that reached it / seeds)\n")
    lines.append("| plant | " + " | ".join(methods) + " |")
    lines.append("|---|" + "---|" * len(methods))
    for name, p in plants.items():
        cells = []
        for m in methods:
            w = p["methods"][m]["within"]
            cells.append(f"{fmt(w['mean_evaluations'], 1)} ({w['reached']}/{len(seeds)})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    last = BUDGETS[-1]
    lines.append(f"\n**Ground truth at the pick after 25 / {last} evaluations** (gt-bad-2 [%], "
                 "mean over seeds)\n")
    lines.append("| plant | " + " | ".join(methods) + " |")
    lines.append("|---|" + "---|" * len(methods))
    for name, p in plants.items():
        cells = [f"{fmt(p['methods'][m]['gt_bad_2'][25], 2)} / {fmt(p['methods'][m]['gt_bad_2'][last], 2)}"
                 for m in methods]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append(f"\n**Wall time per run of {last} evaluations** [s] (mean over plants and seeds), and "
                 "the method's own time (the wall time less the plant's measuring)\n")
    lines.append("| method | wall [s] | own [s] | own / measuring |")
    lines.append("|---|---|---|---|")
    for m in methods:
        wall = mean([p["methods"][m]["wall_seconds"] for p in plants.values()])
        own = mean([p["methods"][m]["controller_seconds"] for p in plants.values()])
        meas = mean([p["methods"][m]["measuring_seconds"] for p in plants.values()])
        lines.append(f"| {m} | {fmt(wall, 2)} | {fmt(own, 3)} | {fmt(own / meas if meas else math.nan, 3)} |")
    return "\n".join(lines) + "\n"


def plot(study, methods, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("note: no matplotlib: no plot", file=sys.stderr)
        return
    families = sorted({name.split("/")[0] for name in study["plants"]})
    fig, axes = plt.subplots(1, len(families), figsize=(6 * len(families), 4.2), squeeze=False)
    for ax, family in zip(axes[0], families):
        plants = [p for name, p in study["plants"].items() if name.startswith(family + "/")]
        for m in methods:
            # Regret relative to the best known cost of each plant, averaged over the plants.
            curves = []
            for p in plants:
                best = p["best_known"]
                scale = abs(best) if best else 1.0
                curves.append([(c - best) / scale for c in p["methods"][m]["curve"]])
            n = min(len(c) for c in curves)
            avg = [sum(c[i] for c in curves) / len(curves) for i in range(n)]
            style = "-" if not m.startswith("optuna") else "--"
            ax.plot(range(1, n + 1), [max(v, 1e-4) for v in avg], style, label=m,
                    linewidth=2.2 if m.startswith("bayes") else 1.2)
        ax.set_yscale("log")
        ax.set_xlabel("evaluations")
        ax.set_ylabel("gap to the best known cost (relative)")
        ax.set_title(f"{family}: mean over {len(plants)} scenes and the seeds")
        ax.axhline(WITHIN, color="grey", linewidth=0.8, linestyle=":")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path + ".tmp.png", dpi=110)
    os.replace(path + ".tmp.png", path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "peers"))
    ap.add_argument("--quick", action="store_true", help="two scenes, two seeds, budget 25")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--scenes", choices=["study", "tuning"], default="study",
                    help="study: the six study scenes; tuning: six others, on which bayes's "
                         "defaults were chosen")
    ap.add_argument("--budget", type=int, default=0,
                    help="evaluations per run (default 100; 25 with --quick)")
    ap.add_argument("--family", action="append", choices=sorted(FAMILIES))
    ap.add_argument("--method", action="append",
                    help="run these methods only (e.g. bayes, optuna:tpe, 'bayes[xi=0.1]'; "
                         "default: every method of the study)")
    args = ap.parse_args()
    try:
        import optuna  # noqa: F401
    except ImportError:
        sys.exit("experiments/peers/run.py needs Optuna: scripts/setup peers (Debian's python3-optuna)")
    families = args.family or sorted(FAMILIES)
    scenes = (["teddy", "Rocks1"] if args.quick else
              TUNING_SCENES if args.scenes == "tuning" else STUDY_SCENES)
    seeds = list(range(1, (2 if args.quick else args.seeds) + 1))
    budget = args.budget or (25 if args.quick else 100)
    global BUDGETS
    BUDGETS = [k for k in BUDGETS if k <= budget]
    methods = args.method or STEREOLOOP + OPTUNA
    if not any(m.startswith("bayes") for m in methods):
        sys.exit("--method: the report compares bayes with the others; include a bayes method")
    jobs = [(f, s, m, seed, budget, args.out) for f in families for s in scenes for m in methods
            for seed in seeds]
    runs = {}
    t0 = time.time()
    with multiprocessing.Pool(args.jobs) as pool:
        for i, (key, result) in enumerate(pool.imap_unordered(job, jobs)):
            runs[key] = result
            if sys.stderr.isatty():
                left = (time.time() - t0) / (i + 1) * (len(jobs) - i - 1)
                print(f"\r{i + 1}/{len(jobs)} runs, about {left:.0f} s left   ", end="",
                      file=sys.stderr, flush=True)
    if sys.stderr.isatty():
        print(file=sys.stderr)
    study = analyse(runs, families, scenes, methods, seeds, budget)
    study["seeds"] = seeds
    study["methods"] = methods
    atomic_json(os.path.join(args.out, "peers.json"), study)
    text = report(study, methods, seeds)
    with open(os.path.join(args.out, "report.md") + ".tmp", "w") as f:
        f.write(text)
    os.replace(os.path.join(args.out, "report.md") + ".tmp", os.path.join(args.out, "report.md"))
    plot(study, methods, os.path.join(args.out, "best_cost.png"))
    print(text)


if __name__ == "__main__":
    main()
