#!/usr/bin/env python3
"""ctest ForeignPlant.InversesOnItsIdealRuns: `zbar estimate --method static` on parked rows of
examples/estimator/foreign_plant.py (a plant written apart from simulation/) gives the payload it was run with,
and `--method dynamic` does on the rows where its boom moves.

With --ideal (no friction, no transducer offsets, gains or noise) the plant's boom force on a held boom is the
virtual-work statics of its own closed-form assembly, so the static inverse must return the payload up to the
plant's quantisation: 14 bits over 60 MPa is 3.7 kPa a pressure step, so a boom force within
2 x 0.5 x 3.7 kPa x (head + rod area) = 94 N, at most 2.1 kg at the boom's payload lever (45 to 48 N/kg over
the stroke); 12 bits of stroke (0.25 mm) move the lever by less. Bound: 0.1 % of full scale (6.75 kg) on the
95th percentile, 0.05 % on the mean, over rows still for 3 s or more (the static method's input low-pass has
settled). The observed figures are a quarter of the bound or less (README "A plant we did not write").

On the level run, `--method dynamic` on the rows where the boom moves (|true_boom_vel_mmps| > 1, 3 s after the
start): the plant's inverse dynamics against the estimator's, two independent codes. What they leave apart: the
estimator differentiates the filtered strokes once and twice (backward differences) where the plant takes
central differences of the exact path, and the machine file gives no inertias, so the estimator omits the
bodies' I alpha that the plant has (boom 1430 kg m^2). Observed 4.9 kg p95 (0.07 % FS; `static` there: 109 kg,
1.6 %, which is what the bound must tell apart); bound 0.2 % FS (13.5 kg).
"""
import argparse
import csv
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, os.pardir, os.pardir))
PLANT = os.path.join(ROOT, "examples", "estimator", "foreign_plant.py")
FULL_SCALE_KG = 6750.0


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--zbar", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    failed = False
    cases = [("level, 10 ms", ["--no-accel", "--dt", "0.01"], 4000.0),
             ("on the road's pitch (accelerometer), 20 ms, jittered 3 ms",
              ["--dt", "0.02", "--jitter-ms", "3"], 2500.0)]
    for i, (label, extra, kg) in enumerate(cases):
        log, est = os.path.join(a.work, f"foreign-{i}.csv"), os.path.join(a.work, f"foreign-{i}-est.csv")
        run([sys.executable, PLANT, "--scenario", "parked-raise-lower", "--payload", f"{kg:g}", "--seed", str(5 + i),
             "--ideal", "--out", log, *extra])
        run([a.zbar, "estimate", log, "--method", "static", "--out", est])
        with open(log) as f:
            rows = list(csv.DictReader(f))
        with open(est) as f:
            estimates = list(csv.DictReader(f))
        if len(rows) != len(estimates):
            sys.exit(f"{est}: {len(estimates)} rows for a log of {len(rows)}")
        errors, since = [], None
        for r, e in zip(rows, estimates):
            t = float(r["time_s"])
            since = (since if since is not None else t) if float(r["true_still"]) > 0.5 else None
            if since is not None and t - since >= 3.0:
                if e["payload_kg"] == "":
                    sys.exit(f"{est}: a parked row not served ({e['status']}) at {t} s")
                errors.append(float(e["payload_kg"]) - float(r["true_payload_kg"]))
        if len(errors) < 500:
            sys.exit(f"{label}: only {len(errors)} settled parked rows")
        a95 = sorted(abs(x) for x in errors)[int(0.95 * len(errors))]
        mean = sum(errors) / len(errors)
        ok = a95 <= 0.001 * FULL_SCALE_KG and abs(mean) <= 0.0005 * FULL_SCALE_KG
        failed |= not ok
        print(f"{label}: static, {len(errors)} settled parked rows, mean {mean:+.2f} kg, p95 |error| {a95:.2f} kg "
              f"({100 * a95 / FULL_SCALE_KG:.4f} % FS) {'ok' if ok else 'FAILED (bounds 6.75 kg, mean 3.375 kg)'}")
        if i == 0:
            dyn = os.path.join(a.work, f"foreign-{i}-dynamic.csv")
            run([a.zbar, "estimate", log, "--method", "dynamic", "--out", dyn])
            with open(dyn) as f:
                moving = [float(e["payload_kg"]) - float(r["true_payload_kg"]) for r, e in zip(rows, csv.DictReader(f))
                          if abs(float(r["true_boom_vel_mmps"])) > 1 and float(r["time_s"]) > 3 and e["payload_kg"]]
            if len(moving) < 500:
                sys.exit(f"{label}: only {len(moving)} rows with the boom moving")
            m95 = sorted(abs(x) for x in moving)[int(0.95 * len(moving))]
            ok = m95 <= 0.002 * FULL_SCALE_KG
            failed |= not ok
            print(f"{label}: dynamic, {len(moving)} rows with the boom moving, p95 |error| {m95:.2f} kg "
                  f"({100 * m95 / FULL_SCALE_KG:.3f} % FS) {'ok' if ok else 'FAILED (bound 13.5 kg)'}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
