#!/usr/bin/env python3
"""The smaller figures of README "A plant we did not write", each from foreign_plant.py's logs.

    python3 examples/estimator/foreign_checks.py --zbar build/cli/zbar --work foreign-work [--work20 foreign-20]

--work is a foreign_protocol.py work folder run with --tare (its logs, tare logs and model-default.json);
--work20 one run with --dt 0.02 (its model-default.json), for the fixed-point core at 0.02 s. Prints:
1. `static` and `dynamic` on an --ideal `transport-raise-lower` 3436 kg run (seed 201), on the road and on
   level ground (--no-accel): what the frame's pitch costs the moving rows;
2. the frame's pitch acceleration, RMS, on the 3945 kg `transport` training run above 2 m/s;
3. the tare's boom force offset against the truth (the logged less the true pressures, over the tare's rows);
4. the statics check's teeth: the plant's payload cg moved 20 mm forward, `static` on its ideal parked rows;
5. the fixed-point core (`zbar export-estimator`, `zbar firmware-run`, host build and simavr) against
   `zbar estimate` on two held-out logs;
6. a logger that drops rows: 1 % and 5 % of two held-out logs' rows removed at random (seed 1), `dynamic`
   and `default` (the estimator takes the log's median period, so a gap is one long step).
"""
import argparse
import math
import os
import sys
import tomllib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
PLANT = os.path.join(HERE, "foreign_plant.py")
MACHINE = os.path.join(HERE, os.pardir, "machines", "zbar-15t.toml")


def scores(zbar, log, out, *args):
    zs.run([zbar, "estimate", log, *args, "--out", out, "--json", out + ".json"])
    return zs.read_scores(out + ".json")


def cell(s):
    """'P / M': a summary's parked and moving p95 |error| % FS."""
    return f"{s['parked']['p95_abs_error_pct_fs']:.2f} / {s['moving']['p95_abs_error_pct_fs']:.2f}"


def settled_parked_errors(log, est):
    rows, e = zs.read_csv(log), zs.read_csv(est)
    still = zs.still_seconds(rows)
    return [float(x["payload_kg"]) - float(r["true_payload_kg"]) for r, x, s in zip(rows, e, still)
            if s is not None and s >= 3.0 and x["payload_kg"]]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--work", required=True)
    ap.add_argument("--work20", default="")
    a = ap.parse_args()
    out = os.path.join(a.work, "checks")
    os.makedirs(out, exist_ok=True)
    plant = [sys.executable, PLANT]

    print("1. ideal transport-raise-lower 3436 kg, seed 201: p95 % FS parked / moving")
    for label, extra in (("on the road", []), ("level ground", ["--no-accel"])):
        log = os.path.join(out, f"ideal-trl-{len(extra)}.csv")
        zs.run(plant + ["--scenario", "transport-raise-lower", "--payload", "3436", "--seed", "201", "--ideal",
                        "--out", log, *extra])
        cells = []
        for method in ("static", "dynamic"):
            s = scores(a.zbar, log, log + f"-{method}.csv", "--method", method)
            cells.append(f"{method} {cell(s)}")
        print(f"   {label}: " + ", ".join(cells))

    d = np.genfromtxt(os.path.join(a.work, "train-transport-3945.csv"), delimiter=",", names=True)
    fast = d["true_ground_speed_mps"] > 2.0
    dt = float(np.median(np.diff(d["time_s"])))
    alpha = np.gradient(np.gradient(np.radians(d["true_pitch_deg"]), dt), dt)
    print(f"2. pitch acceleration RMS above 2 m/s, transport 3945 kg: {np.sqrt(np.mean(alpha[fast] ** 2)):.2f} rad/s^2")

    print("3. the tare's boom force offset against the truth")
    with open(MACHINE, "rb") as f:
        cyl = tomllib.load(f)["cylinders"]["boom"]
    a_head = math.pi / 4 * cyl["bore_mm"] ** 2
    a_rod = a_head - math.pi / 4 * cyl["rod_mm"] ** 2
    for seed in (201, 202, 244):
        tare = zs.read_json(os.path.join(a.work, f"tare-{seed}.json"))
        t = np.genfromtxt(os.path.join(a.work, f"tare-{seed}.csv"), delimiter=",", names=True)
        t = t[(t["time_s"] >= tare["from_s"]) & (t["time_s"] <= tare["to_s"])]
        truth = cyl["count"] * (np.mean(t["boom_head_kPa"] - t["true_boom_head_kPa"]) * a_head -
                                np.mean(t["boom_rod_kPa"] - t["true_boom_rod_kPa"]) * a_rod) / 1000.0
        print(f"   seed {seed}: tare {tare['boom_force_offset_N']:.0f} N, transducers {truth:.0f} N, "
              f"apart {abs(tare['boom_force_offset_N'] - truth):.0f} N")

    print("4. static on ideal level parked rows (parked-raise-lower 4000 kg, seed 5): p95 |error| kg")
    with open(MACHINE) as f:
        text = f.read()
    moved = os.path.join(out, "payload-cg-moved.toml")
    with open(moved, "w") as f:
        f.write(text.replace("cg = [3550.0, 420.0]", "cg = [3570.0, 420.0]"))
    for label, machine in (("the machine file", MACHINE), ("payload cg 20 mm forward in the plant only", moved)):
        log = os.path.join(out, f"ideal-parked-{os.path.basename(machine)}.csv")
        zs.run(plant + ["--machine", machine, "--scenario", "parked-raise-lower", "--payload", "4000", "--seed", "5",
                        "--ideal", "--no-accel", "--out", log])
        zs.run([a.zbar, "estimate", log, "--method", "static", "--out", log + "-est.csv"])
        e = settled_parked_errors(log, log + "-est.csv")
        print(f"   {label}: {zs.p95(e):.2f} kg, mean {sum(e) / len(e):+.2f} kg")

    print("5. the fixed-point core against zbar estimate, default, p95 % FS parked / moving")
    for work, rows_name in ((a.work, "10 ms"), (a.work20, "20 ms")):
        if not work:
            continue
        params = os.path.join(out, f"params-{rows_name.split()[0]}.bin")
        zs.run([a.zbar, "export-estimator", "--model", os.path.join(work, "model-default.json"), "--out", params])
        for name in ("test-trl-3436", "test-truck-3436"):
            log = os.path.join(work, name + ".csv")
            ref = scores(a.zbar, log, os.path.join(out, f"ref-{rows_name[:2]}-{name}.csv"),
                         "--model", os.path.join(work, "model-default.json"))
            cells = [f"reference {cell(ref)}"]
            for label, extra in (("host", ["--host"]), ("simavr", [])):
                sc = os.path.join(out, f"fw-{label}-{rows_name[:2]}-{name}.json")
                zs.run([a.zbar, "firmware-run", params, log, "--out", sc + ".csv", "--scores", sc, *extra])
                s = zs.read_scores(sc)
                cells.append(f"{label} {cell(s)}")
            print(f"   {rows_name} {name}: " + ", ".join(cells))

    print("6. rows dropped at random, p95 % FS parked / moving")
    for name in ("test-trl-3436", "test-truck-3436"):
        with open(os.path.join(a.work, name + ".csv")) as f:
            lines = f.read().splitlines()
        for drop in (0.0, 0.01, 0.05):
            rng = np.random.default_rng(1)
            kept = [lines[0]] + [l for l in lines[1:] if rng.random() >= drop]
            log = os.path.join(out, f"dropped-{drop:g}-{name}.csv")
            with open(log, "w") as f:
                f.write("\n".join(kept) + "\n")
            cells = []
            for label, args in (("dynamic", ["--method", "dynamic"]),
                                ("default", ["--model", os.path.join(a.work, "model-default.json")])):
                s = scores(a.zbar, log, log + f"-{label}.csv", *args)
                cells.append(f"{label} {cell(s)}")
            print(f"   {name}, {100 * drop:g} % dropped: " + ", ".join(cells))


if __name__ == "__main__":
    main()
