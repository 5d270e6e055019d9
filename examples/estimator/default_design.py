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

--machine M: protocol.py --machine M's logs (their names carry the kg simulated).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402  (the shared helpers, beside this script)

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


run = zs.run


def estimate(zbar, work, log, model_args, tag, extra=(), machine=()):
    out = os.path.join(work, f"dd-{tag}-{log}.csv")
    summary = out + ".json"
    run([zbar, "estimate", *machine, os.path.join(work, log + ".csv"), *model_args, "--out", out, "--json", summary, *extra])
    return zs.read_scores(summary), out


def parked_mean_difference(est_a, est_b, log_path):
    """Mean of est_a - est_b over rows a parked scorer would use (still, not settling): here
    simply the rows where both are served and |true_ground_speed_mps| < 0.1 after 3 s."""
    rows, a, b = zs.read_csv(log_path), zs.read_csv(est_a), zs.read_csv(est_b)
    t0 = float(rows[0]["time_s"])
    s, n = 0.0, 0
    for r, ra, rb in zip(rows, a, b):
        if not zs.standing(r, t0):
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
    ap.add_argument("--machine", default="", help=zs.MACHINE_HELP)
    a = ap.parse_args()
    machine = zs.machine_arg(a.machine)
    train_runs, held_runs, _, labels = zs.protocol_runs(zs.full_scale_kg(a.machine))
    TRAIN = [r[0] for r in train_runs]
    HELD_OUT = [(labels[r[0]], r[0]) for r in held_runs]
    logs = zs.require_protocol_logs(a.work, TRAIN)
    zs.require_protocol_logs(a.work, [h for _, h in HELD_OUT])
    picks = [int(i) for i in a.only.split(",")] if a.only else range(len(CANDIDATES))
    print("| candidate | seed | train / validation rmse kg | " + " | ".join(n for n, _ in HELD_OUT) +
          " | per lift (p95 % FS, same order) |")
    print("|---" * (len(HELD_OUT) + 4) + "|")
    static_est = {}
    if a.residual_probe:
        for _, h in HELD_OUT:
            static_est[h] = estimate(a.zbar, a.work, h, ["--method", "static"], "static", machine=machine)
    for i in picks:
        label, features, hidden = CANDIDATES[i]
        for seed in a.seeds.split(","):
            tag = f"c{i}-s{seed}"
            model = os.path.join(a.work, f"dd-model-{tag}.json")
            report = os.path.join(a.work, f"dd-train-{tag}.json")
            run([a.zbar, "train", *machine, *logs, "--method", "default", "--features", features, "--hidden", hidden,
                 "--input-filter-order", "1", "--input-cutoff-hz", "0.25",
                 "--split", "half", "--seed", seed, "--out", model, "--json", report])
            tr = zs.read_json(report)
            cells, lifts, probe = [], [], []
            for _, h in HELD_OUT:
                s, out = estimate(a.zbar, a.work, h, ["--model", model], tag, machine=machine)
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
