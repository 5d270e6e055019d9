#!/usr/bin/env python3
"""Calibration's gain for the payload estimator: the chain tolerance -> calibration -> estimator.

For each of --machines machines drawn from the drawing's tolerance at --scales (default 3x
and 1x): the true machine and its measurements (`zbar simulate-measurements --perturb-seed S
--perturb-scale K --offsets B,K --truth TRUE.toml`, points D to I at 12 random poses, 0.02 mm
noise; stroke-sensor offsets drawn per machine, sigma --offset-sigma mm), the machine as
calibrated from them (`zbar calibrate`), and that true machine simulated by the virtual
loader (`zbar simulate-run --as-built TRUE.toml`) on the parked `static-raise-lower`
scenario at each of --payloads. The estimator (`--method static`, the exact quasi-static
inverse, whose error shows geometry directly) is given (a) the drawing, (b) the calibrated
machine, (c) the true machine itself (the floor: what no calibration can remove).

Two plants: `real` (the virtual loader as it is: pressure transducer offsets and gains drawn
per run, seal and pin friction) and `ideal` (`--ideal`: no transducer errors, no static or
Coulomb friction; the stroke-sensor offsets of the machine file stay), which shows the
geometry's and the stroke offsets' part alone.

Scored rows: `parked` as zbar estimate scores them (every row of this parked run after the
first 3 s, boom moves included), and `held` (rows with true_still = 1: the boom at rest, where
statics is exact). Each cell: the 95th percentile of |error| in % of full scale, per machine
(over its payloads' rows together), then the median and the largest over the machines.

    python3 examples/estimator/calibration_gain.py --zbar build/cli/zbar --work gain-work
    python3 examples/estimator/calibration_gain.py --machine examples/machines/zbar-5t.toml --work gain-5t

With --span KG, every run is preceded by the operator's tare and span on the same machine
(examples/runs/tare.toml empty and with a KG kg test weight, --as-built TRUE.toml, the run's
seed: the same transducers), measured by `zbar tare MACHINE tare.csv --span span.csv
--known-payload-kg KG` with the machine file the estimator is given, and passed to
`zbar estimate --tare`: what the transducers' offsets and gains leave once an operator has
measured them. The `default` model stays the one trained without tares.

Prints Markdown tables (per machine with --per-machine) and writes everything under --work; with
--machine every file's name there starts with a hash of the machine file, so another machine (or an
edited one) in the same --work simulates anew instead of reusing the other's logs.
"""
import argparse
import hashlib
import json
import os
import random
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402  (the shared helpers, beside this script)


run = zs.run_process
p95 = zs.p95


def median(v):
    s = sorted(v)
    n = len(s)
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def read_rows(log_path, est_paths, settle_s, still_s):
    """Per estimate file: (parked errors, settled errors, parked differences to the first file) in kg.

    Errors are estimate - truth on rows after the first settle_s; settled rows are parked rows
    on which the machine has been still (true_still) for still_s or more, so that the input
    filter has settled too; the differences are this estimate minus the first file's (the
    estimator given the true machine) on the same row: the part the machine file makes.
    """
    log = zs.read_csv(log_path)
    ests = [zs.read_csv(p) for p in est_paths]
    out = [([], [], []) for _ in est_paths]
    still_s_of = zs.still_seconds(log)
    for i, lr in enumerate(log):
        if not zs.standing(lr, 0.0, settle_s):
            continue
        if any(e[i]["status"] != "ok" for e in ests):
            continue
        truth = float(lr["true_payload_kg"])
        ref = float(ests[0][i]["payload_kg"])
        for k, e in enumerate(ests):
            v = float(e[i]["payload_kg"])
            out[k][0].append(v - truth)
            if still_s_of[i] is not None and still_s_of[i] >= still_s:
                out[k][1].append(v - truth)
            out[k][2].append(v - ref)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--work", default="gain-work")
    ap.add_argument("--runs", default=zs.RUNS, help=zs.RUNS_HELP)
    ap.add_argument("--scenario", default="static-raise-lower")
    ap.add_argument("--machines", type=int, default=20)
    ap.add_argument("--scales", default="3,1")
    ap.add_argument("--machine", default="", help="the drawing, a machine file (default: the embedded zbar-15t)")
    ap.add_argument("--payloads", default="",
                    help="kg (default 1500,4500 on zbar-15t; on another machine the same fractions of its full scale)")
    ap.add_argument("--plants", default="real,ideal")
    ap.add_argument("--offset-sigma", type=float, default=2.0, help="stroke-sensor offsets drawn with this sigma, mm")
    ap.add_argument("--methods", default="static,default",
                    help="static, and default with one model trained on the drawing (the protocol's six training "
                         "runs, first halves, seed 1)")
    ap.add_argument("--still-s", type=float, default=4.0,
                    help="settled rows: the machine still for at least this long (s)")
    ap.add_argument("--per-machine", action="store_true", help="also print every machine's row")
    ap.add_argument("--json", default="", help="also write every figure as JSON here")
    ap.add_argument("--span", type=float, default=0.0,
                    help="tare and span every run first with a known test weight of this many kg")
    a = ap.parse_args()
    if a.span < 0:
        sys.exit("--span: the test weight must be positive kg")
    os.makedirs(a.work, exist_ok=True)
    started = time.time()
    scales = [float(s) for s in a.scales.split(",")]
    drawing = [a.machine] if a.machine else []
    fs_drawing = zs.full_scale_kg(a.machine)
    # Every file under --work is cached by name, and every one depends on the drawing: another
    # --machine (or an edited one) in the same folder must simulate anew, so the names carry a
    # hash of the machine file (the embedded zbar-15t's keep their names).
    if a.machine:
        with open(a.machine, "rb") as f:
            machine_key = "m" + hashlib.sha1(f.read()).hexdigest()[:10] + "-"
    else:
        machine_key = ""

    def work(name):
        return os.path.join(a.work, machine_key + name)

    payloads = ([float(p) for p in a.payloads.split(",")] if a.payloads else
                [float(zs.protocol_payload(p, fs_drawing)) for p in (1500, 4500)])
    plants = a.plants.split(",")
    fs_kg = None
    givens = ["drawing", "calibrated", "true"]
    methods = a.methods.split(",")
    method_args = {"static": ["--method", "static"]}
    if "default" in methods:
        # One model for every machine of the design, trained on the drawing, as a maker would.
        logs = []
        for name, scenario, kg, seed in zs.TRAIN_RUNS:
            log = work(name + ".csv")
            if not os.path.exists(log):
                run([a.zbar, "simulate-run", *drawing, os.path.join(a.runs, scenario + ".toml"), "--payload",
                     str(zs.protocol_payload(kg, fs_drawing)), "--seed", str(seed), "--out", log])
            logs.append(log)
        model = work("model-default.json")
        if not os.path.exists(model):
            run([a.zbar, "train", *drawing, *logs, "--method", "default", "--split", "half", "--seed", "1", "--out", model])
        method_args["default"] = ["--model", model]
    results = []  # one dict per (scale, machine, plant)
    for scale in scales:
        for seed in range(1, a.machines + 1):
            tag = f"k{scale:g}-s{seed}"
            rng = random.Random(1000 * seed + int(10 * scale))
            offsets = (round(rng.gauss(0.0, a.offset_sigma), 3), round(rng.gauss(0.0, a.offset_sigma), 3))
            meas = work(tag + "-measurements.csv")
            truth = work(tag + "-true.toml")
            calibrated = work(tag + "-calibrated.toml")
            cal_json = work(tag + "-calibration.json")
            if not os.path.exists(calibrated):
                run([a.zbar, "simulate-measurements", *drawing, "--perturb-seed", str(seed), "--perturb-scale", f"{scale:g}",
                     "--poses", "12", "--offsets", f"{offsets[0]},{offsets[1]}", "--out", meas, "--truth", truth])
                r = run([a.zbar, "calibrate", *drawing, meas, "--out", calibrated, "--json", cal_json], ok=(0, 4))
                if r.returncode == 4:
                    print(f"# {tag}: calibration reported a misfit; machine left out", file=sys.stderr)
                    continue
            machine_files = {"drawing": drawing, "calibrated": [calibrated], "true": [truth]}
            for plant in plants:
                per = {(m, g): ([], [], []) for m in methods for g in givens}
                for j, payload in enumerate(payloads):
                    log = work(f"{tag}-{plant}-{payload:g}.csv")
                    if not os.path.exists(log):
                        cmd = [a.zbar, "simulate-run", *drawing, os.path.join(a.runs, a.scenario + ".toml"), "--as-built", truth,
                               "--payload", f"{payload:g}", "--seed", str(100 * seed + j + 1), "--out", log]
                        run(cmd + (["--ideal"] if plant == "ideal" else []))
                    tare_args = {g: [] for g in givens}
                    if a.span > 0:
                        holds = []
                        for kg in (0.0, a.span):
                            hold = work(f"{tag}-{plant}-{payload:g}-hold-{kg:g}.csv")
                            if not os.path.exists(hold):
                                cmd = [a.zbar, "simulate-run", *drawing, os.path.join(a.runs, "tare.toml"), "--as-built", truth,
                                       "--payload", f"{kg:g}", "--seed", str(100 * seed + j + 1), "--out", hold]
                                run(cmd + (["--ideal"] if plant == "ideal" else []))
                            holds.append(hold)
                        for g in givens:
                            tare = work(f"{tag}-{plant}-{payload:g}-tare-{g}.json")
                            run([a.zbar, "tare", *machine_files[g], holds[0], "--span", holds[1],
                                 "--known-payload-kg", f"{a.span:g}", "--out", tare])
                            tare_args[g] = ["--tare", tare]
                    for m in methods:
                        ests = []
                        for g in ["true", "drawing", "calibrated"]:
                            suffix = f"-span{a.span:g}" if a.span > 0 else ""
                            est = work(f"{tag}-{plant}-{payload:g}-{m}-{g}{suffix}.csv")
                            summary = est[:-4] + ".json"
                            run([a.zbar, "estimate", *machine_files[g], log, *method_args[m], *tare_args[g], "--out",
                                 est, "--json", summary])
                            if fs_kg is None:
                                fs_kg = zs.read_json(summary)["full_scale_kg"]
                            ests.append(est)
                        parts = read_rows(log, ests, 3.0, a.still_s)
                        for g, part in zip(["true", "drawing", "calibrated"], parts):
                            for k in range(3):
                                per[(m, g)][k].extend(part[k])
                for m in methods:
                  row = {"method": m, "scale": scale, "seed": seed, "plant": plant, "offsets_mm": offsets}
                  for g in givens:
                    q = per[(m, g)]
                    row[g] = {"parked_p95_pct_fs": 100.0 * p95(q[0]) / fs_kg,
                              "settled_p95_pct_fs": 100.0 * p95(q[1]) / fs_kg,
                              "settled_mean_kg": sum(q[1]) / max(1, len(q[1])),
                              "machine_file_p95_pct_fs": 100.0 * p95(q[2]) / fs_kg,
                              "parked_rows": len(q[0]), "settled_rows": len(q[1])}
                  results.append(row)
    elapsed = time.time() - started

    print(f"`{a.scenario}` at {', '.join(f'{p:g}' for p in payloads)} kg"
          + (f", each run after a tare and a {a.span:g} kg span" if a.span > 0 else "") + "; "
          f"{a.machines} machines per scale; p95 |error| in % of the {fs_kg:g} kg full scale, "
          f"per machine, then median / largest over the machines\n")
    print("| method | tolerance | plant | rows | estimator given the drawing | the calibrated machine | the true machine |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    kinds = [("parked", "parked_p95_pct_fs", "error, parked"),
             ("settled", "settled_p95_pct_fs", f"error, still {a.still_s:g} s"),
             ("machine file", "machine_file_p95_pct_fs", "minus true machine's, parked")]
    for m in methods:
     for scale in scales:
        for plant in plants:
            rs = [r for r in results if r["method"] == m and r["scale"] == scale and r["plant"] == plant]
            if not rs:
                continue
            for _, key, label in kinds:
                cells = []
                for g in givens:
                    v = [r[g][key] for r in rs]
                    cells.append(f"{median(v):.3f} / {max(v):.3f}")
                print(f"| {m} | {scale:g}x ({len(rs)} machines) | {plant} | {label} | " + " | ".join(cells) + " |")
    for m in methods:
     for scale in scales:
        for plant in plants:
            rs = [r for r in results if r["method"] == m and r["scale"] == scale and r["plant"] == plant]
            if rs:
                n_settled = sum(r["calibrated"]["settled_p95_pct_fs"] < r["drawing"]["settled_p95_pct_fs"] for r in rs)
                n_file = sum(r["calibrated"]["machine_file_p95_pct_fs"] < r["drawing"]["machine_file_p95_pct_fs"] for r in rs)
                print(f"\n{m}, {scale:g}x, {plant}: the calibrated machine beats the drawing on {n_file} of {len(rs)} machines "
                      f"(machine file's part), on {n_settled} of {len(rs)} (settled rows against truth)", end="")
    print(f"\n\nruntime {elapsed:.0f} s wall")
    if a.per_machine:
        print("\n| method | tolerance | machine | plant | stroke offsets (mm) | machine file's part p95, drawing | calibrated "
              "| settled p95, drawing | calibrated | true | settled mean error, drawing (kg) | calibrated (kg) | true (kg) |")
        print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for r in results:
            d, c, t = r["drawing"], r["calibrated"], r["true"]
            print(f"| {r['method']} | {r['scale']:g}x | {r['seed']} | {r['plant']} | {r['offsets_mm'][0]:+.2f}, {r['offsets_mm'][1]:+.2f} | "
                  f"{d['machine_file_p95_pct_fs']:.3f} | {c['machine_file_p95_pct_fs']:.3f} | "
                  f"{d['settled_p95_pct_fs']:.3f} | {c['settled_p95_pct_fs']:.3f} | {t['settled_p95_pct_fs']:.3f} | "
                  f"{d['settled_mean_kg']:+.1f} | {c['settled_mean_kg']:+.1f} | {t['settled_mean_kg']:+.1f} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"runtime_s": elapsed, "full_scale_kg": fs_kg, "machines": results}, f, indent=1)


if __name__ == "__main__":
    main()
