#!/usr/bin/env python3
"""The at-rest bias of `default` (README, "The at-rest bias"): candidate mends, scored on the
protocol's held-out runs and on parked raise/lower logs.

`default`'s residual network takes about 120 kg too much off a parked boom held after a
raise or a lowering: seal friction at rest keeps the sign of the last motion, which none of
its inputs sees. The candidates use only what a controller reads:
  - `boom_last_dir`: a latch of the direction of the last significant boom motion (+1 after
    the filtered boom velocity rose above 5 mm/s, -1 after it fell below -5 mm/s) as a
    fourth input (`zbar train --features dynamic_kg,boom_vel_mmps,boom_cyl_mm,boom_last_dir`);
  - a gate at rest (`zbar train --rest-gate-mmps V`): output = dynamic_kg + g * network with
    g = v^2 / (v^2 + V^2) on the filtered boom velocity, trained with the gate, so that a
    still boom is weighed by the dynamic inverse alone;
  - the same gate also opened by a shaking machine (`--rest-gate-accel A`): g = s^2 / (1 + s^2),
    s^2 = (v / V)^2 + (accel_activity / A)^2, so that travel with the boom held keeps the
    network's correction.
Each candidate is trained on the protocol's six training runs (first halves; run
protocol.py first) for each seed, and scored on (a) the five held-out runs (p95 |error| % FS
parked / moving, the worst of the five, and the per-lift p95), (b) parked `static-raise-lower`
logs of the drawing machine (calibration_gain.py's scenario) at 1500 and 4500 kg, seeds 101,
102, 201, 202, on the `real` and the `ideal` plant: the mean error in kg and the p95 % FS on
the settled rows (parked, the machine still for 4 s), and the p95 on every parked row.

    python3 examples/estimator/rest_bias.py --zbar build/cli/zbar --work protocol-work --parked-work rest-work

--machine M: protocol.py --machine M's logs, and the parked logs simulated on M at the same fractions
of its full scale (22 and 67 %: 1500 and 4500 kg on zbar-15t), scored in % of M's full scale.

--summarize A.json,B.json (files written by --json) prints one row per candidate over its
seeds instead: the worst held-out run's p95 (range over the seeds), how many of the 15
held-out cells (5 runs x 3 seeds) beat `default`'s of the same seed, parked / moving, the
worst per-lift p95, and the parked raise/lower logs' settled mean error (the mean over the
logs; range over the seeds) and worst settled p95.

With --tare (after `protocol.py --tare`) or --span KG (after `protocol.py --span KG`) every
log is given its seed's tare (protocol-work/tare-SEED.json, resp. tare-span-KG-SEED.json) in
training and in estimation, as the protocol does; the parked logs' seeds are among the
protocol's, so their tares are the protocol's too (the same seed: the same transducers).
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402  (the shared helpers, beside this script)

BASE = "dynamic_kg,boom_vel_mmps,boom_cyl_mm"
CANDIDATES = [  # label, extra train arguments
    ("default (dynamic_kg, boom_vel, boom_cyl; 4)", []),
    ("+ boom_last_dir (4 inputs; 4)", ["--features", BASE + ",boom_last_dir"]),
    ("gate 5 mm/s", ["--rest-gate-mmps", "5"]),
    ("gate 10 mm/s", ["--rest-gate-mmps", "10"]),
    ("gate 20 mm/s", ["--rest-gate-mmps", "20"]),
    ("+ boom_last_dir, gate 10 mm/s", ["--features", BASE + ",boom_last_dir", "--rest-gate-mmps", "10"]),
    ("gate 2 mm/s", ["--rest-gate-mmps", "2"]),
    ("gate 1 mm/s", ["--rest-gate-mmps", "1"]),
    ("gate 5 mm/s or 0.25 m/s^2", ["--rest-gate-mmps", "5", "--rest-gate-accel", "0.25"]),
    ("gate 5 mm/s or 0.5 m/s^2", ["--rest-gate-mmps", "5", "--rest-gate-accel", "0.5"]),
    ("gate 5 mm/s or 1 m/s^2", ["--rest-gate-mmps", "5", "--rest-gate-accel", "1"]),
]
PARKED = [(plant, kg, seed) for plant in ("real", "ideal") for kg in (1500, 4500) for seed in (101, 102, 201, 202)]


run = zs.run
p95 = zs.p95


def parked_scores(log_path, est_path, full_scale, still_s=4.0, settle_s=3.0):
    log, est = zs.read_csv(log_path), zs.read_csv(est_path)
    t0 = float(log[0]["time_s"])
    parked, settled = [], []
    for lr, er, still_for in zip(log, est, zs.still_seconds(log)):
        if float(lr["time_s"]) - t0 < settle_s or er["payload_kg"] == "":
            continue
        e = float(er["payload_kg"]) - float(lr["true_payload_kg"])
        parked.append(e)
        if still_for is not None and still_for >= still_s:
            settled.append(e)
    if not settled:  # never still for still_s: no settled figures (None, not nan, in --json)
        return None, None, 100 * p95(parked) / full_scale
    return sum(settled) / len(settled), 100 * p95(settled) / full_scale, 100 * p95(parked) / full_scale


def summarize(label, rows):
    base = {r["seed"]: r for r in rows if r["candidate"].startswith("default")}
    cands = []
    for r in rows:
        if r["candidate"] not in cands:
            cands.append(r["candidate"])

    def rng(v, f="%.2f"):
        return (f % min(v)) + " to " + (f % max(v)) if len(v) > 1 else f % v[0]
    for c in cands:
        rs = [r for r in rows if r["candidate"] == c]
        wp = [max(x[0] for x in r["held_out"]) for r in rs]
        wm = [max(x[1] for x in r["held_out"]) for r in rs]
        lf = [max(r["lifts"]) for r in rs]
        n = sum(len(r["held_out"]) for r in rs)
        cmp = "-"
        if not c.startswith("default") and all(r["seed"] in base for r in rs):
            bp = sum(1 for r in rs for i, x in enumerate(r["held_out"]) if x[0] < base[r["seed"]]["held_out"][i][0])
            bm = sum(1 for r in rs for i, x in enumerate(r["held_out"]) if x[1] < base[r["seed"]]["held_out"][i][1])
            cmp = f"{bp} / {bm} of {n}"
        out = []
        for plant in ("real", "ideal"):
            settled = [[x for x in r["parked"][plant] if x[0] is not None] for r in rs]  # logs with settled rows
            if not all(settled):
                out.append("- (a seed's logs never settled)")
                continue
            means = [sum(m for m, _, _ in v) / len(v) for v in settled]
            worst = [max(sp for _, sp, _ in v) for v in settled]
            out.append(f"{rng(means, '%+.0f')} kg, {rng(worst)}")
        print(f"| {label} | {c} | {rng(wp)} / {rng(wm)} | {cmp} | {rng(lf)} | {out[0]} | {out[1]} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--work", default="protocol-work")
    ap.add_argument("--parked-work", default="rest-work")
    ap.add_argument("--runs", default=zs.RUNS, help=zs.RUNS_HELP)
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--only", default="")
    ap.add_argument("--json", default="")
    ap.add_argument("--tare", action="store_true")
    ap.add_argument("--span", type=float, default=0.0)
    ap.add_argument("--summarize", default="", help="LABEL=A.json+B.json,...: print the summary of saved runs")
    ap.add_argument("--machine", default="", help=zs.MACHINE_HELP)
    a = ap.parse_args()
    machine = zs.machine_arg(a.machine)
    fs = zs.full_scale_kg(a.machine)
    train_runs, held_runs, SEEDS, _ = zs.protocol_runs(fs)
    TRAIN, HELD_OUT = [r[0] for r in train_runs], [r[0] for r in held_runs]
    parked = [(plant, zs.protocol_payload(kg, fs), seed) for plant, kg, seed in PARKED]
    if a.summarize:
        print("| tare | candidate | worst held-out p95 % FS, parked / moving | cells better than default, parked / moving "
              "| worst per lift | raise/lower real: settled mean, worst settled p95 % FS | same, ideal |")
        print("|---|---|---|---|---|---|---|")
        for part in a.summarize.split(","):
            label, files = part.split("=")
            rows = []
            for fn in files.split("+"):
                rows += zs.read_json(fn)
            summarize(label, rows)
        return
    if a.span > 0:
        a.tare = True

    def tare_of(seed):
        if not a.tare:
            return None
        p = os.path.join(a.work, f"tare-span-{a.span:g}-{seed}.json" if a.span > 0 else f"tare-{seed}.json")
        if not os.path.exists(p):
            sys.exit(f"{p}: missing; run protocol.py " + (f"--span {a.span:g}" if a.span > 0 else "--tare") + " first")
        return p
    suffix = f"-span{a.span:g}" if a.span > 0 else "-tared" if a.tare else ""
    os.makedirs(a.parked_work, exist_ok=True)
    train = zs.require_protocol_logs(a.work, TRAIN)
    zs.require_protocol_logs(a.work, HELD_OUT)
    parked_logs = []
    for plant, kg, seed in parked:
        log = os.path.join(a.parked_work, f"srl-{plant}-{kg}-{seed}.csv")
        if not os.path.exists(log):
            run([a.zbar, "simulate-run", *machine, os.path.join(a.runs, "static-raise-lower.toml"), "--payload", str(kg),
                 "--seed", str(seed), "--out", log] + (["--ideal"] if plant == "ideal" else []))
        parked_logs.append((plant, log))
    picks = [int(i) for i in a.only.split(",")] if a.only else range(len(CANDIDATES))
    print("| candidate | seed | held-out p95 % FS parked / moving (5 runs) | worst | per lift, worst | "
          "parked raise/lower real: settled mean kg (range), settled p95, parked p95 (worst) | same, ideal |")
    print("|---|---|---|---|---|---|---|")
    results = []
    for i in picks:
        label, extra = CANDIDATES[i]
        for seed in a.seeds.split(","):
            tag = f"rb{i}-s{seed}{suffix}"
            model = os.path.join(a.parked_work, f"model-{tag}.json")
            tares = ["--tares", ",".join(tare_of(SEEDS[n]) for n in TRAIN)] if a.tare else []
            run([a.zbar, "train", *machine, *train, "--method", "default", "--split", "half", "--seed", seed, "--out", model,
                 *extra, *tares])
            cells, lifts = [], []
            for h in HELD_OUT:
                out = os.path.join(a.parked_work, f"est-{tag}-{h}.csv")
                run([a.zbar, "estimate", *machine, os.path.join(a.work, h + ".csv"), "--model", model, "--out", out,
                     "--json", out + ".json"] + (["--tare", tare_of(SEEDS[h])] if a.tare else []))
                s = zs.read_scores(out + ".json")
                cells.append((s["parked"]["p95_abs_error_pct_fs"], s["moving"]["p95_abs_error_pct_fs"]))
                lifts.append(s["lifts"]["summary"]["p95_abs_error_pct_fs"])
            pk = {"real": [], "ideal": []}
            for (plant, kg, pseed), (_, log) in zip(parked, parked_logs):
                out = os.path.join(a.parked_work, f"est-{tag}-{os.path.basename(log)}")
                # The ideal plant has no transducer errors: no tare is needed (nor given).
                run([a.zbar, "estimate", *machine, log, "--model", model, "--out", out] +
                    (["--tare", tare_of(pseed)] if a.tare and plant == "real" else []))
                pk[plant].append(parked_scores(log, out, fs))
            def pcell(v):
                # A log whose machine is never still for 4 s (zbar-30t's ideal plant at 67 %) has no
                # settled rows: it is left out of the settled figures and counted, not printed as nan.
                means = [m for m, _, _ in v if m is not None]
                unsettled = f" ({len(v) - len(means)} of {len(v)} logs never settled)" if len(means) < len(v) else ""
                if not means:
                    return f"-, -, {max(p for _, _, p in v):.2f}{unsettled}"
                return (f"{sum(means) / len(means):+.0f} ({min(means):+.0f}..{max(means):+.0f}), "
                        f"{max(s for _, s, _ in v if s is not None):.2f}, {max(p for _, _, p in v):.2f}{unsettled}")
            worst = (max(c[0] for c in cells), max(c[1] for c in cells))
            print(f"| {label} | {seed} | " + ", ".join(f"{c[0]:.2f} / {c[1]:.2f}" for c in cells) +
                  f" | {worst[0]:.2f} / {worst[1]:.2f} | {max(lifts):.2f} | {pcell(pk['real'])} | {pcell(pk['ideal'])} |",
                  flush=True)
            results.append({"candidate": label, "seed": seed, "held_out": cells, "lifts": lifts, "parked": pk})
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
