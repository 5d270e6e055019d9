#!/usr/bin/env python3
"""protocol.py's protocol on logs of foreign_plant.py, a plant written apart from the virtual loader.

Training runs: for each of 0, 3945 and 5563 kg one `transport` and one `transport-raise-lower` run of
foreign_plant.py (seeds 101 to 106); each method trained on their first halves (`zbar train --split
half`) and scored on the second halves. Held-out: `transport-raise-lower` at 3436 kg, the same with 5563
kg dropping to 2500 kg at 40 s, `truck-loading` at 1500, 3436 and 5000 kg (emptied at each dump, filled
again at the next fill), `parked-raise-lower` at 4500 kg. Scores are zbar estimate's own (parked /
moving p95 % FS, leaving out the 3 s after the start and each change of load), the worst run of a set,
as protocol.py prints them.

    python3 examples/estimator/foreign_protocol.py --zbar build/cli/zbar --work foreign-work
    python3 examples/estimator/foreign_protocol.py --zbar build/cli/zbar --work foreign-work-20 --dt 0.02
    python3 examples/estimator/foreign_protocol.py --zbar build/cli/zbar --work foreign-work-j --jitter-ms 2

--tare: every run preceded by the operator's tare on the same transducers (the plant's `tare` scenario, the
same seed), measured by `zbar tare`, given to `zbar train --tares` and `zbar estimate --tare`.
--carry-pct P: every run carries its boom at P % (the plant draws a carry height per seed otherwise, which
tells a network on boom_cyl_mm which training run, so which payload, a row is from).
--ideal passes the plant's --ideal (no friction, no sensor errors) to every run.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402

PLANT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "foreign_plant.py")
METHODS = ["static", "dynamic", "ann3", "hybrid-velocity", "hybrid-accel", "dynamic-net", "default"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--work", default="foreign-work")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--seed", type=int, default=1, help="training seed")
    ap.add_argument("--dt", type=float, default=0.01, help="the plant's sample period, s")
    ap.add_argument("--jitter-ms", type=float, default=0.0, help="the plant's timestamp jitter")
    ap.add_argument("--ideal", action="store_true")
    ap.add_argument("--tare", action="store_true")
    ap.add_argument("--carry-pct", type=float, default=None, help="the plant's --carry-pct for every run but the tare")
    ap.add_argument("--train-args", default="", help="more `zbar train` arguments, space-separated (e.g. "
                    "'--rest-gate-mmps 10'); the models are then named with --tag")
    ap.add_argument("--tag", default="", help="a suffix for the models' and estimates' file names")
    ap.add_argument("--json", default="")
    a = ap.parse_args()
    if a.train_args and not a.tag:
        sys.exit("--train-args: give a --tag too, so that the variant's models do not overwrite the method's own")
    os.makedirs(a.work, exist_ok=True)
    plant_args = ["--dt", f"{a.dt:g}", "--jitter-ms", f"{a.jitter_ms:g}"] + (["--ideal"] if a.ideal else [])
    # The logs are cached by name in --work, so a folder simulated with other plant settings
    # (--dt, --jitter-ms, --ideal, --carry-pct) would be scored as if it were this one's: the
    # folder keeps the settings it was simulated with and refuses others.
    settings = " ".join(plant_args + ([f"--carry-pct {a.carry_pct:g}"] if a.carry_pct is not None else []))
    settings_file = os.path.join(a.work, "plant-settings.txt")
    if os.path.exists(settings_file):
        with open(settings_file) as f:
            before = f.read().strip()
        if before != settings:
            print(f"{sys.argv[0]}: --work {a.work}: its logs were simulated with '{before}', not '{settings}'; "
                  "give another --work folder", file=sys.stderr)
            sys.exit(2)
    else:
        with open(settings_file, "w") as f:
            f.write(settings + "\n")

    tares = {}

    def simulate(name, scenario, kg, seed, after=None, change_at=None):
        out = os.path.join(a.work, name + ".csv")
        if a.tare:
            tare_log, tares[out] = (os.path.join(a.work, f"tare-{seed}.{e}") for e in ("csv", "json"))
            if not os.path.exists(tare_log):
                zs.run([sys.executable, PLANT, "--scenario", "tare", "--payload", "0", "--seed", str(seed),
                        "--out", tare_log, *plant_args])
            zs.run([a.zbar, "tare", tare_log, "--out", tares[out]])
        if not os.path.exists(out):
            cmd = [sys.executable, PLANT, "--scenario", scenario, "--payload", f"{kg:g}", "--seed", str(seed),
                   "--out", out, *plant_args]
            if a.carry_pct is not None:
                cmd += ["--carry-pct", f"{a.carry_pct:g}"]
            if after is not None:
                cmd += ["--payload-after", f"{after:g}", "--change-at", f"{change_at:g}"]
            zs.run(cmd)
        return out

    train_logs = [simulate(name, scenario, kg, seed) for name, scenario, kg, seed in zs.TRAIN_RUNS]
    held_out = {
        "t-r-l 3436 kg": simulate("test-trl-3436", "transport-raise-lower", 3436, 201),
        "t-r-l 5563->2500 kg": simulate("test-trl-change", "transport-raise-lower", 5563, 202, 2500, 40),
    }
    for kg in (1500, 3436, 5000):
        held_out[f"truck {kg} kg"] = simulate(f"test-truck-{kg}", "truck-loading", kg, 210 + kg // 100)
    held_out["parked r-l 4500 kg"] = simulate("test-parked-4500", "parked-raise-lower", 4500, 230)

    results = {}
    for method in a.methods.split(","):
        if method in ("static", "thesis-eq1", "dynamic"):
            model = ["--method", method]
        else:
            tag = ("-tared" if a.tare else "") + a.tag
            path = os.path.join(a.work, f"model-{method}{tag}.json")
            zs.run([a.zbar, "train", *train_logs, "--method", method, "--split", "half", "--seed", str(a.seed),
                    "--out", path, "--json", os.path.join(a.work, f"train-{method}{tag}.json")] +
                   (["--tares", ",".join(tares[l] for l in train_logs)] if a.tare else []) + a.train_args.split())
            model = ["--model", path]
        sets = {"training runs, 2nd halves": [(l, True) for l in train_logs]}
        sets.update({name: [(log, False)] for name, log in held_out.items()})
        results[method] = {}
        for set_name, logs in sets.items():
            merged = {"parked": [], "moving": [], "lifts": [], "parked_mean_kg": []}
            for log, second_half in logs:
                base = os.path.join(a.work, f"est-{method}{'-tared' if a.tare else ''}{a.tag}-{os.path.basename(log)}")
                zs.run([a.zbar, "estimate", log, *model, "--out", base, "--json", base + ".json"] +
                       (["--score-second-half"] if second_half else []) + (["--tare", tares[log]] if a.tare else []))
                s = zs.read_scores(base + ".json")
                merged["parked"].append(s["parked"])
                merged["moving"].append(s["moving"])
                merged["lifts"].append(s["lifts"]["summary"])
            results[method][set_name] = merged
    names = list(next(iter(results.values())).keys())
    print("| method (p95 % FS, parked / moving, worst run) | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for method, sets in results.items():
        cells = [zs.parked_moving_cell(sets[n]["parked"], sets[n]["moving"]) for n in names]
        print(f"| {method} | " + " | ".join(cells) + " |")
    print()
    print("| method: parked mean error kg (per held-out run) | " + " | ".join(names[1:]) + " |")
    print("|---" * len(names) + "|")
    for method, sets in results.items():
        cells = [" ".join(f"{p['mean_error_kg']:+.0f}" for p in sets[n]["parked"] if p["rows"] > 0) or "-"
                 for n in names[1:]]
        print(f"| {method} | " + " | ".join(cells) + " |")
    print()
    print("| method: per lift p95 % FS | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for method, sets in results.items():
        cells = []
        for n in names:
            parts = [p for p in sets[n]["lifts"] if p["rows"] > 0]
            cells.append(f"{max(p['p95_abs_error_pct_fs'] for p in parts):.2f}" if parts else "-")
        print(f"| {method} | " + " | ".join(cells) + " |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
