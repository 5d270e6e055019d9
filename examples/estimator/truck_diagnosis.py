#!/usr/bin/env python3
"""Where `truck-loading`'s error sits: the scored rows of one held-out run split by what the
plant was doing (from the log's truth columns; this is a diagnosis, nothing here reaches an
estimator).

    python3 examples/estimator/truck_diagnosis.py --work protocol-work [--log test-truck-5000]
        [--methods default,dynamic] [--cushion-mm 25] [--bucket-mmps 20] [--boom-accel 100]
        [--recent-s 2] [--machine MACHINE.toml]

Reads WORK/LOG.csv (a protocol.py log with its truth columns) and WORK/est-METHOD-LOG.csv
(protocol.py's estimates; --est for error_budget.py's). Scored rows are those `zbar estimate` scores: served, 3 s or more
after the start and after each change of true_payload_kg; parked when |true_ground_speed_mps|
< 0.1. Classes of a row (each on its own, so they overlap):

- boom end / bucket end: the true cylinder length within --cushion-mm of either end of its
  stroke (--machine's retracted and stroke lengths; the plant's cushion is the last
  25 mm, its [hydraulics] cushion_length_mm);
- bucket moving: |true_bucket_vel_mmps| > --bucket-mmps;
- bucket moved lately: that, on some row of the last --recent-s s (the estimator's three
  input stages at 0.45 Hz delay a step by about 1 s);
- boom accelerating: |d true_boom_vel_mmps / dt| > --boom-accel mm/s^2 (a centred difference
  over 0.1 s);
- after a change: 3 to 3 + --recent-s s after a change of true_payload_kg.

--timeline prints the run second by second instead (mean error per method, the plant's motion).

Per method and segment it prints the rows in and out of each class, their p95 |error| (kg) and
how many of the segment's worst 5 % of rows (|error| at or above the segment's p95) are in the
class.
"""
import argparse
import math
import os
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402

DEFAULT_MACHINE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "machines", "zbar-15t.toml")


def cylinder_ends(machine_path):
    """The machine file's [cylinders.boom] and [cylinders.bucket] (retracted_mm, stroke_mm)."""
    try:
        with open(machine_path, "rb") as f:
            cylinders = tomllib.load(f)["cylinders"]
        return tuple((float(cylinders[c]["retracted_mm"]), float(cylinders[c]["stroke_mm"]))
                     for c in ("boom", "bucket"))
    except (OSError, tomllib.TOMLDecodeError, KeyError, TypeError, ValueError) as e:
        sys.exit(f"truck_diagnosis.py: {machine_path}: no [cylinders.boom] and [cylinders.bucket] "
                 f"retracted_mm and stroke_mm ({type(e).__name__}: {e})")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", default="protocol-work")
    ap.add_argument("--machine", default=DEFAULT_MACHINE,
                    help="the machine file the log was simulated on, for its cylinders' ends "
                         "(default: examples/machines/zbar-15t.toml, the protocol's)")
    ap.add_argument("--log", default="",
                    help="the log's name in WORK (default: the protocol's heaviest truck-loading run on --machine, "
                         "74 %% of its full scale: test-truck-5000 on zbar-15t)")
    ap.add_argument("--methods", default="default,dynamic")
    ap.add_argument("--est", default="{work}/est-{method}-{log}.csv",
                    help="the estimates' paths (error_budget.py's: budget-work/est-VARIANT-{method}-{log}.csv)")
    ap.add_argument("--cushion-mm", type=float, default=25.0)
    ap.add_argument("--bucket-mmps", type=float, default=20.0)
    ap.add_argument("--boom-accel", type=float, default=100.0)
    ap.add_argument("--recent-s", type=float, default=2.0)
    ap.add_argument("--timeline", action="store_true",
                    help="print instead, per second of the log: the mean error of each method and the plant's "
                         "motion (ground speed, boom and bucket cylinder lengths and velocities, truth)")
    ap.add_argument("--ranges", default="", metavar="MODEL.json",
                    help="print instead how many rows of the log lie beyond the model's training range of "
                         "boom_cyl_mm and boom_vel_mmps (the pipeline's filters replayed on the boom stroke column)")
    a = ap.parse_args()
    if not a.log:
        a.log = zs.protocol_runs(zs.full_scale_kg(a.machine))[1][-1][0]
    boom_ends, bucket_ends = cylinder_ends(a.machine)
    log = zs.read_csv(os.path.join(a.work, a.log + ".csv"))
    if a.ranges:
        model = zs.read_json(a.ranges)
        dt, stages = model["sample_period_s"], model.get("input_filter_order", 1)
        ga = 1 - math.exp(-2 * math.pi * model["input_cutoff_hz"] * dt)
        gv = 1 - math.exp(-2 * math.pi * model["velocity_cutoff_hz"] * dt)
        lengths, velocities, st, v, prev = [], [], None, 0.0, 0.0
        for r in log:  # estimator/README.md steps 1 to 3 on the boom stroke (the drawing: no sensor offset)
            x = boom_ends[0] + boom_ends[1] * float(r["boom_pos_pct"]) / 100
            if st is None:
                st, prev = [x] * stages, x
            else:
                for k in range(stages):
                    st[k] += ga * (x - st[k])
                    x = st[k]
                v += gv * ((st[-1] - prev) / dt - v)
                prev = st[-1]
            lengths.append(st[-1])
            velocities.append(v)
        for name, values in (("boom_cyl_mm", lengths), ("boom_vel_mmps", velocities)):
            rng = model["input_scaling"][model["features"].index(name)]
            beyond = sum(1 for x in values if x < rng["min"] or x > rng["max"])
            print(f"{a.log}: {name} {min(values):.0f} to {max(values):.0f} (training range {rng['min']:.0f} to "
                  f"{rng['max']:.0f}): {beyond} of {len(values)} rows beyond it")
        return
    t = [float(r["time_s"]) for r in log]
    truth = [float(r["true_payload_kg"]) for r in log]
    boom = [float(r["true_boom_cyl_mm"]) for r in log]
    bucket = [float(r["true_bucket_cyl_mm"]) for r in log]
    bvel = [float(r["true_boom_vel_mmps"]) for r in log]
    kvel = [float(r["true_bucket_vel_mmps"]) for r in log]
    n = len(log)
    changes = [t[0]] + [t[i] for i in range(1, n) if truth[i] != truth[i - 1]]

    def near_end(length, cyl):
        return min(length - cyl[0], cyl[0] + cyl[1] - length) < a.cushion_mm

    classes = {"boom end": [], "bucket end": [], "bucket moving": [], "bucket moved lately": [],
               "boom accelerating": [], "after a change": []}
    last_bucket_motion = -1e9
    j0 = 0
    for i in range(n):
        if abs(kvel[i]) > a.bucket_mmps:
            last_bucket_motion = t[i]
        while j0 < i and t[j0] < t[i] - 0.05:
            j0 += 1
        j1 = i
        while j1 + 1 < n and t[j1 + 1] <= t[i] + 0.05:
            j1 += 1
        acc = (bvel[j1] - bvel[j0]) / (t[j1] - t[j0]) if t[j1] > t[j0] else 0.0
        since = t[i] - max(c for c in changes if c <= t[i])
        classes["boom end"].append(near_end(boom[i], boom_ends))
        classes["bucket end"].append(near_end(bucket[i], bucket_ends))
        classes["bucket moving"].append(abs(kvel[i]) > a.bucket_mmps)
        classes["bucket moved lately"].append(t[i] - last_bucket_motion <= a.recent_s)
        classes["boom accelerating"].append(abs(acc) > a.boom_accel)
        classes["after a change"].append(len(changes) > 1 and since >= 3.0 and since < 3.0 + a.recent_s and
                                         t[i] - changes[0] >= 3.0 + a.recent_s)
    scored = [t[i] - max(c for c in changes if c <= t[i]) >= 3.0 for i in range(n)]
    if a.timeline:
        methods = a.methods.split(",")
        ests = {m: zs.read_csv(a.est.format(work=a.work, method=m, log=a.log)) for m in methods}
        print("| s | speed m/s | boom mm | boom mm/s | bucket mm | bucket mm/s | " +
              " | ".join(f"{m} mean error kg" for m in methods) + " |")
        print("|---" * (6 + len(methods)) + "|")
        for s in range(int(t[0]), int(t[-1]) + 1):
            idx = [i for i in range(n) if s <= t[i] < s + 1]
            if not idx:
                continue
            mean = lambda xs: sum(xs) / len(xs) if xs else float("nan")  # noqa: E731
            speed = mean([float(log[i]["true_ground_speed_mps"]) for i in idx])
            errs = [mean([float(ests[m][i]["payload_kg"]) - truth[i] for i in idx if ests[m][i]["payload_kg"] != ""])
                    for m in methods]
            print(f"| {s} | {speed:.2f} | {mean([boom[i] for i in idx]):.0f} | {mean([bvel[i] for i in idx]):.0f} | "
                  f"{mean([bucket[i] for i in idx]):.0f} | {mean([kvel[i] for i in idx]):.0f} | " +
                  " | ".join(f"{e:+.0f}" for e in errs) + " |")
        return
    print(f"{a.log}: {n} rows, boom {min(boom):.0f} to {max(boom):.0f} mm (stroke {boom_ends[0]:.0f} to "
          f"{boom_ends[0] + boom_ends[1]:.0f}), bucket {min(bucket):.0f} to {max(bucket):.0f} mm (stroke {bucket_ends[0]:.0f} to "
          f"{bucket_ends[0] + bucket_ends[1]:.0f}), {len(changes) - 1} change(s) of load")
    print("| method | segment | class | rows in / out | p95 \\|error\\| kg in / out | of the worst 5 % rows in the class |")
    print("|---|---|---|---|---|---|")
    for method in a.methods.split(","):
        est = zs.read_csv(a.est.format(work=a.work, method=method, log=a.log))
        err = [None if e["payload_kg"] == "" or not scored[i] else float(e["payload_kg"]) - truth[i]
               for i, e in enumerate(est)]
        for seg, keep in (("parked", lambda r: abs(float(r["true_ground_speed_mps"])) < 0.1),
                          ("moving", lambda r: abs(float(r["true_ground_speed_mps"])) >= 0.1)):
            rows = [i for i in range(n) if err[i] is not None and keep(log[i])]
            p = zs.p95([err[i] for i in rows])
            worst = [i for i in rows if abs(err[i]) >= p]
            print(f"| {method} | {seg} | all | {len(rows)} | {p:.0f} | {len(worst)} |")
            for name, flag in classes.items():
                inn = [err[i] for i in rows if flag[i]]
                out = [err[i] for i in rows if not flag[i]]
                w = sum(1 for i in worst if flag[i])
                pin = f"{zs.p95(inn):.0f}" if inn else "-"
                pout = f"{zs.p95(out):.0f}" if out else "-"
                print(f"| {method} | {seg} | {name} | {len(inn)} / {len(out)} | {pin} / {pout} | {w} of {len(worst)} |")


if __name__ == "__main__":
    main()
