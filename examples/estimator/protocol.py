#!/usr/bin/env python3
"""The reference study's protocol on the virtual loader, for every estimator method.

Training runs: for each of 0, 3945 and 5563 kg (on another machine than the study's
6750 kg one, the same fractions of its full scale) one `transport` and one
`transport-raise-lower` run; each method is trained on the first half of each run
(`zbar train --split half`) and tested on the second halves (`--score-second-half`).
Held-out runs that training never saw: `transport-raise-lower` at 3436 kg, the same with
the load changed partway (5563 -> 2500 kg: a partial dump), and `truck-loading` at several
payloads. Scores leave out the 3 s after the start and after each change of load.

Prints a Markdown table (mean error, standard deviation and 95th percentile of |error|,
kg and % of full scale, parked and moving rows apart) and writes every log, model and
summary under --work (default ./protocol-work; large: keep it out of git).

    python3 examples/estimator/protocol.py --zbar build/cli/zbar

With --tare, every run is preceded by the operator's tare on the same machine: the same
seed (so the same transducers: their offsets and gains are drawn from the seed alone) in
examples/runs/tare.toml (parked, bucket empty, boom held), measured by `zbar tare` and
given to `zbar train --tares` and `zbar estimate --tare`. Everything else is the study's
protocol, unchanged.

With --span KG (implies --tare), the operator also lifts a known test weight of KG kg and
holds it the way the tare holds the empty bucket (examples/runs/tare.toml with --payload
KG, the same seed: the same transducers); `zbar tare EMPTY.csv --span LOADED.csv
--known-payload-kg KG` measures the boom force's gain beside its offset, and the estimator
divides by it. The test weight is an operator's known mass, not a truth column.

With --rich, a second, richer training protocol beside the study's (use another --work):
eight more training runs, also trained on their first halves: `static-raise-lower` (parked,
boom raised and lowered at three speeds) at 0, 1500, 3000, 4500 and 5000 kg and
`transport-raise-lower` at 1000, 2000 and 4500 kg, seeds 301 to 308. The held-out runs are
the study's, unchanged; `truck-loading` stays out of training, a manoeuvre never seen.

--ensemble K, --weight-decay LAMBDA and --hidden W,... are passed to every `zbar train` (README, "Seed
sensitivity"); models keep their names, so use another --work for another setting.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402  (the shared helpers, beside this script)

STUDY = {  # the reference study's figures (95 % of |error|, % of full scale), for beside ours
    "thesis-eq1": "8 (kinematic model)",
    "static": "-",
    "ann3": "worse than 8 (network alone)",
    "hybrid-velocity": "3.47",
    "hybrid-accel": "1.96",
    "default": "target 1",
    "dynamic": "-",
    "dynamic-net": "target 1",
}
METHODS = ["thesis-eq1", "static", "ann3", "hybrid-velocity", "hybrid-accel", "default", "dynamic", "dynamic-net"]


run = zs.run


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--work", default="protocol-work")
    ap.add_argument("--runs", default=zs.RUNS, help=zs.RUNS_HELP)
    ap.add_argument("--machine", default="", help="machine file (default: the embedded zbar-15t)")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--seed", type=int, default=1, help="training seed")
    ap.add_argument("--json", default="", help="also write every score as JSON here")
    ap.add_argument("--tare", action="store_true", help="tare every run first (an empty parked hold, same machine)")
    ap.add_argument("--span", type=float, default=0.0,
                    help="with a span: a known test weight (kg) held like the tare, for the gain (implies --tare)")
    ap.add_argument("--rich", action="store_true", help="eight more training runs (a second protocol; not the study's)")
    ap.add_argument("--hold-bucket-mmps", type=float, default=None,
                    help="score every method with zbar estimate's weighing window on the bucket at this speed "
                         "(default 1 s after, release 10 %% of full scale; 0: none, also not default's own, "
                         "which a trained default model carries); the training is unchanged")
    ap.add_argument("--ensemble", type=int, default=0,
                    help="zbar train --ensemble K for every trained method (README, \"Seed sensitivity\"; "
                         "default: zbar train's own)")
    ap.add_argument("--weight-decay", type=float, default=None, help="zbar train --weight-decay LAMBDA likewise")
    ap.add_argument("--hidden", default="", help="zbar train --hidden W,... likewise (with --methods default)")
    a = ap.parse_args()
    train_extra = (["--ensemble", str(a.ensemble)] if a.ensemble else []) + \
        (["--weight-decay", f"{a.weight_decay:g}"] if a.weight_decay is not None else []) + \
        (["--hidden", a.hidden] if a.hidden else [])
    if a.span < 0:
        sys.exit("--span: the test weight must be positive kg")
    if a.span > 0:
        a.tare = True
    os.makedirs(a.work, exist_ok=True)
    machine = [a.machine] if a.machine else []
    # The study's payloads are kg on a 6750 kg machine: on another machine the same fractions
    # of its full scale (the runs' names carry the kg simulated; the seeds stay the study's).
    fs = zs.full_scale_kg(a.machine)
    kg = lambda x: zs.protocol_payload(x, fs)  # noqa: E731

    tares = {}  # log -> its tare document

    def simulate(name, scenario, payload, seed, after=None, change_at=None):
        out = os.path.join(a.work, name + ".csv")
        if a.tare:
            tare_log = os.path.join(a.work, f"tare-{seed}.csv")
            if not os.path.exists(tare_log):
                run([a.zbar, "simulate-run", *machine, os.path.join(a.runs, "tare.toml"), "--payload", "0",
                     "--seed", str(seed), "--out", tare_log])
            if a.span > 0:
                span_log = os.path.join(a.work, f"span-{a.span:g}-{seed}.csv")
                if not os.path.exists(span_log):
                    run([a.zbar, "simulate-run", *machine, os.path.join(a.runs, "tare.toml"), "--payload",
                         f"{a.span:g}", "--seed", str(seed), "--out", span_log])
                tares[out] = os.path.join(a.work, f"tare-span-{a.span:g}-{seed}.json")
                run([a.zbar, "tare", *machine, tare_log, "--span", span_log, "--known-payload-kg", f"{a.span:g}",
                     "--out", tares[out]])
            else:
                tares[out] = os.path.join(a.work, f"tare-{seed}.json")
                run([a.zbar, "tare", *machine, tare_log, "--out", tares[out]])
        if not os.path.exists(out):
            cmd = [a.zbar, "simulate-run", *machine, os.path.join(a.runs, scenario + ".toml"),
                   "--payload", str(payload), "--seed", str(seed), "--out", out]
            if after is not None:
                cmd += ["--payload-after", str(after), "--change-at", str(change_at)]
            run(cmd)
        return out

    train_logs = [simulate(f"train-{scenario}-{kg(p)}", scenario, kg(p), seed) for _, scenario, p, seed in zs.TRAIN_RUNS]
    if a.rich:
        seed = 300
        for scenario, p in [("static-raise-lower", 0), ("static-raise-lower", 1500), ("static-raise-lower", 3000),
                            ("static-raise-lower", 4500), ("static-raise-lower", 5000),
                            ("transport-raise-lower", 1000), ("transport-raise-lower", 2000),
                            ("transport-raise-lower", 4500)]:
            seed += 1
            train_logs.append(simulate(f"train-{scenario}-{kg(p)}", scenario, kg(p), seed))
    held_out = {
        f"transport-raise-lower {kg(3436)} kg": simulate(f"test-trl-{kg(3436)}", "transport-raise-lower", kg(3436), 201),
        f"transport-raise-lower {kg(5563)}->{kg(2500)} kg": simulate("test-trl-change", "transport-raise-lower", kg(5563),
                                                                     202, after=kg(2500), change_at=40),
    }
    for p in (1500, 3436, 5000):
        held_out[f"truck-loading {kg(p)} kg"] = simulate(f"test-truck-{kg(p)}", "truck-loading", kg(p), 210 + p // 100)

    results = {}
    for method in a.methods.split(","):
        model = []
        tag = f"-span{a.span:g}" if a.span > 0 else "-tared" if a.tare else ""
        hold = ["--hold-bucket-mmps", f"{a.hold_bucket_mmps:g}"] if a.hold_bucket_mmps is not None else []
        est_tag = tag + (f"-hold{a.hold_bucket_mmps:g}" if hold else "")
        if method not in ("static", "thesis-eq1", "dynamic"):
            path = os.path.join(a.work, f"model-{method}{tag}.json")
            run([a.zbar, "train", *machine, *train_logs, "--method", method, "--split", "half", "--seed",
                 str(a.seed), "--out", path, "--json", os.path.join(a.work, f"train-{method}{tag}.json")] +
                (["--tares", ",".join(tares[l] for l in train_logs)] if a.tare else []) + train_extra)
            model = ["--model", path]
        else:
            model = ["--method", method]
        sets = {"training runs, second halves": [(l, True) for l in train_logs]}
        for name, log in held_out.items():
            sets[name] = [(log, False)]
        results[method] = {}
        for set_name, logs in sets.items():
            merged = {}
            for log, second_half in logs:
                summary = os.path.join(a.work, f"est-{method}{est_tag}-{os.path.basename(log)}.json")
                cmd = [a.zbar, "estimate", *machine, log, *model, "--out",
                       os.path.join(a.work, f"est-{method}{est_tag}-{os.path.basename(log)}"), "--json", summary, *hold]
                if a.tare:
                    cmd += ["--tare", tares[log]]
                if second_half:
                    cmd.append("--score-second-half")
                run(cmd)
                s = zs.read_scores(summary)
                for seg in ("parked", "moving"):
                    merged.setdefault(seg, []).append(s[seg])
                merged.setdefault("lifts", []).append(s["lifts"]["summary"])
            results[method][set_name] = merged
    print("| method | test | segment (lifts: the raise-averaged weight, one per raise) | rows | mean kg | std kg "
          "| p95 kg (worst run) | p95 % FS | study p95 % FS |")
    print("|---|---|---|---|---|---|---|---|---|")
    for method, sets in results.items():
        for set_name, merged in sets.items():
            for seg in ("parked", "moving", "lifts"):
                parts = [p for p in merged[seg] if p["rows"] > 0]
                if not parts:
                    continue
                rows = sum(p["rows"] for p in parts)
                mean = sum(p["mean_error_kg"] * p["rows"] for p in parts) / rows
                std = max(p["std_kg"] for p in parts) if len(parts) == 1 else \
                    (sum((p["std_kg"] ** 2 + (p["mean_error_kg"] - mean) ** 2) * p["rows"] for p in parts) / rows) ** 0.5
                p95 = max(p["p95_abs_error_kg"] for p in parts)  # the worst run's 95th percentile
                pct = max(p["p95_abs_error_pct_fs"] for p in parts)
                print(f"| {method} | {set_name} | {seg} | {rows} | {mean:+.1f} | {std:.1f} | {p95:.1f} | {pct:.2f} | "
                      f"{STUDY.get(method, '-')} |")
    # The compact view: p95 of |error| in % of full scale, parked / moving, the worst run of each set.
    print()
    names = list(next(iter(results.values())).keys())
    print("| method (p95 % FS, parked / moving) | " + " | ".join(names) + " | study |")
    print("|---" * (len(names) + 2) + "|")
    for method, sets in results.items():
        cells = [zs.parked_moving_cell(sets[n]["parked"], sets[n]["moving"]) for n in names]
        print(f"| {method} | " + " | ".join(cells) + f" | {STUDY.get(method, '-')} |")
    # The study's chapter 6 on the training set (the six training runs' first halves together):
    # the fraction of ambiguous rows without and with the fore-aft acceleration among the inputs.
    combined = os.path.join(a.work, "training-set.csv")
    with open(combined, "w") as out:
        for i, log in enumerate(train_logs):
            with open(log) as f:
                lines = f.read().splitlines()
            body = lines[1:1 + (len(lines) - 1) // 2]
            if i == 0:
                out.write(lines[0] + "\n")
            out.write("\n".join(body) + "\n")
    print()
    print("| training set (first halves), radius 0.02, jump 0.1 | ambiguous rows |")
    print("|---|---|")
    base = "boom_head_kPa,boom_rod_kPa,boom_pos_pct,bucket_pos_pct"
    for label, inputs in (("pressures + strokes", base), ("+ accel_x_mps2", base + ",accel_x_mps2")):
        out = os.path.join(a.work, f"ambiguity-{len(inputs)}.json")
        run([a.zbar, "ambiguity", combined, "--inputs", inputs, "--output", "true_payload_kg", "--json", out])
        r = zs.read_json(out)
        print(f"| {label} | {100 * r['ambiguous_fraction']:.2f}% ({r['ambiguous_rows']} of {r['rows']}, "
              f"{r['pair_count']} pairs) |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
