#!/usr/bin/env python3
"""Design study of the `default` estimator on the protocol's logs (run protocol.py first).

For each candidate (the residual network's features, hidden width, seed), trains
`zbar train --method default --split half` on the protocol's six training runs and scores
`zbar estimate --model` on the five held-out runs; prints the 95th percentile of |error|
in % of full scale, parked / moving, per held-out run, the p95 of the per-lift error over
the raises of each run, and the training report's rmse. Uses only the logs protocol.py
wrote (the held-out runs are never trained on).

    python3 examples/estimator/default_design.py --zbar build/cli/zbar --work protocol-work

--residual-probe also prints, per held-out run, the mean over the parked scored rows of
what the network adds to `static_kg` (the model's estimate minus `static`'s), beside the
static inverse's own mean error there: a network that learned the training runs'
transducer errors adds a run-specific offset that does not carry to a new machine.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

TRAIN = ["train-transport-0", "train-transport-raise-lower-0", "train-transport-3945",
         "train-transport-raise-lower-3945", "train-transport-5563", "train-transport-raise-lower-5563"]
HELD_OUT = [("t-r-l 3436", "test-trl-3436"), ("t-r-l 5563->2500", "test-trl-change"),
            ("truck 1500", "test-truck-1500"), ("truck 3436", "test-truck-3436"), ("truck 5000", "test-truck-5000")]
DEFAULT6 = "static_kg,boom_cyl_mm,bucket_cyl_mm,boom_vel_mmps,boom_rod_kPa,accel_x_mps2"
CANDIDATES = [  # (label, features, hidden)
    ("default as on main (6 inputs, 8)", DEFAULT6, "8"),
    ("without bucket_cyl_mm (5, 8)", "static_kg,boom_cyl_mm,boom_vel_mmps,boom_rod_kPa,accel_x_mps2", "8"),
    ("without bucket_cyl_mm, boom_rod_kPa (4, 8)", "static_kg,boom_cyl_mm,boom_vel_mmps,accel_x_mps2", "8"),
    ("static_kg, boom_vel, boom_cyl (3, 4)", "static_kg,boom_vel_mmps,boom_cyl_mm", "4"),
    ("static_kg, boom_vel (2, 3)", "static_kg,boom_vel_mmps", "3"),
    ("static_kg, boom_vel, boom_cyl, accel_x (4, 4)", "static_kg,boom_vel_mmps,boom_cyl_mm,accel_x_mps2", "4"),
    ("static_kg, boom_vel, boom_cyl (3, 8)", "static_kg,boom_vel_mmps,boom_cyl_mm", "8"),
    ("static_kg, boom_vel, boom_cyl (3, 2)", "static_kg,boom_vel_mmps,boom_cyl_mm", "2"),
]


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}")
    return r.stdout


def estimate(zbar, work, log, model_args, tag, extra=()):
    out = os.path.join(work, f"dd-{tag}-{log}.csv")
    summary = out + ".json"
    run([zbar, "estimate", os.path.join(work, log + ".csv"), *model_args, "--out", out, "--json", summary, *extra])
    with open(summary) as f:
        return json.load(f)["scores"], out


def parked_mean_difference(est_a, est_b, log_path):
    """Mean of est_a - est_b over rows a parked scorer would use (still, not settling): here
    simply the rows where both are served and |true_ground_speed_mps| < 0.1 after 3 s."""
    with open(log_path) as f:
        rows = list(csv.DictReader(f))
    with open(est_a) as f:
        a = list(csv.DictReader(f))
    with open(est_b) as f:
        b = list(csv.DictReader(f))
    t0 = float(rows[0]["time_s"])
    s, n = 0.0, 0
    for r, ra, rb in zip(rows, a, b):
        if float(r["time_s"]) - t0 < 3 or abs(float(r["true_ground_speed_mps"])) >= 0.1:
            continue
        if ra["payload_kg"] == "" or rb["payload_kg"] == "":
            continue
        s += float(ra["payload_kg"]) - float(rb["payload_kg"])
        n += 1
    return s / n if n else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--work", default="protocol-work")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--only", default="", help="comma-separated candidate indices (default: all)")
    ap.add_argument("--residual-probe", action="store_true")
    a = ap.parse_args()
    logs = [os.path.join(a.work, n + ".csv") for n in TRAIN]
    for p in logs + [os.path.join(a.work, h + ".csv") for _, h in HELD_OUT]:
        if not os.path.exists(p):
            sys.exit(f"{p}: missing; run examples/estimator/protocol.py --work {a.work} first")
    picks = [int(i) for i in a.only.split(",")] if a.only else range(len(CANDIDATES))
    print("| candidate | seed | train / validation rmse kg | " + " | ".join(n for n, _ in HELD_OUT) +
          " | per lift (p95 % FS, same order) |")
    print("|---" * (len(HELD_OUT) + 4) + "|")
    static_est = {}
    if a.residual_probe:
        for _, h in HELD_OUT:
            static_est[h] = estimate(a.zbar, a.work, h, ["--method", "static"], "static")
    for i in picks:
        label, features, hidden = CANDIDATES[i]
        for seed in a.seeds.split(","):
            tag = f"c{i}-s{seed}"
            model = os.path.join(a.work, f"dd-model-{tag}.json")
            report = os.path.join(a.work, f"dd-train-{tag}.json")
            run([a.zbar, "train", *logs, "--method", "default", "--features", features, "--hidden", hidden,
                 "--input-filter-order", "1", "--input-cutoff-hz", "0.25",
                 "--split", "half", "--seed", seed, "--out", model, "--json", report])
            with open(report) as f:
                tr = json.load(f)
            cells, lifts, probe = [], [], []
            for _, h in HELD_OUT:
                s, out = estimate(a.zbar, a.work, h, ["--model", model], tag)
                cells.append(f"{s['parked']['p95_abs_error_pct_fs']:.2f} / {s['moving']['p95_abs_error_pct_fs']:.2f}")
                lifts.append(f"{s['lifts']['summary']['p95_abs_error_pct_fs']:.2f}")
                if a.residual_probe:
                    ss, sout = static_est[h]
                    d = parked_mean_difference(out, sout, os.path.join(a.work, h + ".csv"))
                    probe.append(f"{h}: net adds {d:+.0f} kg parked, static's mean error "
                                 f"{ss['parked']['mean_error_kg']:+.0f} kg, model's {s['parked']['mean_error_kg']:+.0f}")
            print(f"| {label} | {seed} | {tr['train_rmse_kg']:.0f} / {tr['validation_rmse_kg']:.0f} | " +
                  " | ".join(cells) + " | " + ", ".join(lifts) + " |")
            for p in probe:
                print("    " + p)
            sys.stdout.flush()


if __name__ == "__main__":
    main()
