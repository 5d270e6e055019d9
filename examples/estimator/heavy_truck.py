#!/usr/bin/env python3
"""Why `default` is worst on a heavy machine's heavy truck-loading (README "Other machines", "Why
zbar-30t's heavy truck-loading"): per machine, on the protocol's held-out `truck-loading` runs, from
protocol.py --machine M --work W's logs and estimates (a diagnosis; the truth columns reach no estimator).

    python3 examples/estimator/heavy_truck.py --zbar build/cli/zbar \
        --pair p5=examples/machines/zbar-5t.toml --pair p15= --pair p30=examples/machines/zbar-30t.toml [--tare]

--pair WORK=MACHINE (MACHINE empty: the embedded zbar-15t, whose own file examples/machines/zbar-15t.toml
gives its joints and masses). Prints per machine:

1. on the 74 % run, over --from-s to --to-s (the machine braking at the truck with the boom high,
   before the first dump): the plant's pitch (std, deg, and its spectrum's peak, Hz) and the std of
   the `static`, `dynamic` and `default` estimates there (% FS); the frame's pitch acceleration (RMS over
   the run, a second difference of true_pitch_deg) times the lever from the accelerometer (the plant's
   default place, midway between A and B) to the bucket hinge F, in % of g; the bucket's and the
   linkage's mass over full scale;
2. each weighing window of `default` on the 74 % run: its first and last held row and the held
   estimate's error (% FS);
3. per truck run: what `default`'s residual network adds to `dynamic` on the parked rows (the model run
   without its window, `--hold-bucket-mmps 0`), and both methods' mean error there (% FS);
4. per truck run: the parked / moving p95 (% FS, scored as `zbar estimate` scores: rows 3 s or more
   after the start and after each change of load, parked when |true_ground_speed_mps| < 0.1) of
   `default` as it is and with each window latching the mean of the last --latch-s s of the
   unwindowed estimate instead of its last row (a replay: the held rows are the model's own, so the
   releases are left as they were; the first cell is checked against `zbar estimate`'s own p95, to
   0.005 % FS).

With --tare: the tared models and estimates (protocol.py --tare), each log with its seed's tare.

--tare-seed S (after protocol.py --tare): the tare WORK/tare-S.json against what the plant drew for seed S
(`zbar simulate-run MACHINE examples/runs/tare.toml --payload 0 --seed S --json`): the boom force of
the transducers' offsets, of their gain errors at the tare log's true pressures, and of the
accelerometer's vertical gain error on the boom force the machine file predicts (the true force over
the hold), beside the tare's measured offset.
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
ZBAR_15T = os.path.join(HERE, os.pardir, "machines", "zbar-15t.toml")


def values(rows, col="payload_kg"):
    return [float(r[col]) if r[col] != "" else None for r in rows]


def score(log, est, fs):
    """(parked, moving) p95 |error| % FS as zbar estimate scores; None rows are not served."""
    changes = [float(log[0]["time_s"])]
    changes += [float(b["time_s"]) for a, b in zip(log, log[1:]) if a["true_payload_kg"] != b["true_payload_kg"]]
    parked, moving = [], []
    for r, e in zip(log, est):
        if e is None:
            continue
        t = float(r["time_s"])
        if any(0.0 <= t - c < 3.0 for c in changes):
            continue
        (parked if abs(float(r["true_ground_speed_mps"])) < 0.1 else moving).append(e - float(r["true_payload_kg"]))
    return 100 * zs.p95(parked) / fs, 100 * zs.p95(moving) / fs


def windows(status):
    """[first, end) row ranges of the held rows."""
    out, i = [], 0
    while i < len(status):
        if status[i] == "held":
            j = i
            while j < len(status) and status[j] == "held":
                j += 1
            out.append((i, j))
            i = j
        else:
            i += 1
    return out


def tare_check(a, work, machine, mf):
    """The tare of seed a.tare_seed against the plant's drawn transducer errors (see --tare-seed)."""
    seed = a.tare_seed
    path = os.path.join(work, f"tare-{seed}.json")
    if not os.path.exists(path):
        sys.exit(f"heavy_truck.py: {path}: missing; run protocol.py --tare --work {work} first")
    tare = zs.read_json(path)
    summary = os.path.join(work, f"heavy-tare-{seed}.json")
    zs.run([a.zbar, "simulate-run", *machine, os.path.join(a.runs, "tare.toml"), "--payload", "0", "--seed",
            str(seed), "--out", os.path.join(work, f"heavy-tare-{seed}.csv"), "--json", summary])
    err = zs.read_json(summary)["sensor_errors"]
    cyl = mf["cylinders"]["boom"]
    n, bore, rod = cyl.get("count", 1), cyl["bore_mm"] / 1000.0, cyl["rod_mm"] / 1000.0
    a_head, a_rod = n * math.pi / 4 * bore ** 2, n * math.pi / 4 * (bore ** 2 - rod ** 2)
    rows = [r for r in zs.read_csv(os.path.join(work, f"tare-{seed}.csv"))
            if tare["from_s"] <= float(r["time_s"]) <= tare["to_s"]]
    head = sum(float(r["true_boom_head_kPa"]) for r in rows) / len(rows)
    rod_p = sum(float(r["true_boom_rod_kPa"]) for r in rows) / len(rows)
    force = 1e3 * (head * a_head - rod_p * a_rod)
    off = 1e3 * (err["pressure_offset_kPa"]["boom_head"] * a_head - err["pressure_offset_kPa"]["boom_rod"] * a_rod)
    gain = 1e3 * ((err["pressure_gain"]["boom_head"] - 1) * head * a_head - (err["pressure_gain"]["boom_rod"] - 1) * rod_p * a_rod)
    acc = -(err["accel_gain"]["y"] - 1) * force
    print(f"5. tare-{seed}: measured {tare['boom_force_offset_N']:+.0f} N ({tare['payload_kg_equivalent']:+.0f} kg); "
          f"drawn: offsets head {err['pressure_offset_kPa']['boom_head']:+.1f} / rod "
          f"{err['pressure_offset_kPa']['boom_rod']:+.1f} kPa = {off:+.0f} N, pressure gains "
          f"{err['pressure_gain']['boom_head']:.4f} / {err['pressure_gain']['boom_rod']:.4f} = {gain:+.0f} N, "
          f"accelerometer gain {err['accel_gain']['y']:.4f} on the {force / 1e3:.0f} kN boom force = {acc:+.0f} N; "
          f"sum {off + gain + acc:+.0f} N")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--pair", action="append", required=True, metavar="WORK=MACHINE")
    ap.add_argument("--tare", action="store_true")
    ap.add_argument("--from-s", type=float, default=19.5)
    ap.add_argument("--to-s", type=float, default=24.0)
    ap.add_argument("--latch-s", default="0.5,1,1.5")
    ap.add_argument("--tare-seed", type=int, default=None)
    ap.add_argument("--runs", default=zs.RUNS, help=zs.RUNS_HELP)
    a = ap.parse_args()
    tag = "-tared" if a.tare else ""
    for pair in a.pair:
        work, _, machine_path = pair.partition("=")
        fs = zs.full_scale_kg(machine_path)
        machine = zs.machine_arg(machine_path)
        with open(machine_path or ZBAR_15T, "rb") as f:
            mf = tomllib.load(f)
        _, held, seeds, _ = zs.protocol_runs(fs)
        trucks = [h[0] for h in held if h[1] == "truck-loading"]
        heavy = trucks[-1]
        name = mf["machine"].get("name", machine_path or "zbar-15t")
        print(f"## {name} ({work}, full scale {fs:g} kg{', tared' if a.tare else ''})")
        if a.tare_seed is not None:
            tare_check(a, work, machine, mf)

        # 1. the rocking before the first dump, and the unseen pitch acceleration at the bucket
        d = np.genfromtxt(os.path.join(work, heavy + ".csv"), delimiter=",", names=True)
        t = d["time_s"]
        dt = t[1] - t[0]
        m = (t >= a.from_s) & (t < a.to_s)
        pitch = d["true_pitch_deg"][m] - d["true_pitch_deg"][m].mean()
        spec = np.abs(np.fft.rfft(pitch * np.hanning(len(pitch)), n=8192))
        peak = np.fft.rfftfreq(8192, dt)[spec.argmax()]
        th = np.radians(d["true_pitch_deg"])
        alpha_rms = math.sqrt(float(np.mean(np.gradient(np.gradient(th, dt), dt) ** 2)))
        j = mf["joints"]
        lever = math.dist([0.5 * (j["A"][0] + j["B"][0]), 0.5 * (j["A"][1] + j["B"][1])], j["F"]) / 1000.0
        bodies = {k: v["mass_kg"] for k, v in mf.get("bodies", mf).items() if isinstance(v, dict) and "mass_kg" in v}
        stds = []
        for method in ("static", "dynamic", "default"):
            e = np.array([np.nan if v is None else v for v in values(zs.read_csv(
                os.path.join(work, f"est-{method}{tag if method == 'default' else ''}-{heavy}.csv")))]) - d["true_payload_kg"]
            stds.append(f"{method} {100 * np.nanstd(e[m]) / fs:.2f}")
        print(f"1. {heavy}, {a.from_s:g} to {a.to_s:g} s: pitch std {pitch.std():.2f} deg, peak {peak:.2f} Hz; "
              f"estimate std % FS: {', '.join(stds)}; pitch acceleration RMS {alpha_rms:.2f} rad/s^2 x "
              f"{lever:.2f} m to F = {100 * alpha_rms * lever / 9.80665:.1f} % g; bucket "
              f"{bodies.get('bucket', float('nan')) / fs:.2f} FS, linkage {sum(bodies.values()) / fs:.2f} FS")

        # 2. the windows of the heavy run
        log = zs.read_csv(os.path.join(work, heavy + ".csv"))
        est = zs.read_csv(os.path.join(work, f"est-default{tag}-{heavy}.csv"))
        kg, st = values(est), [r["status"] for r in est]
        cells = [f"{float(log[i]['time_s']):.2f}-{float(log[j - 1]['time_s']):.2f} s "
                 f"{100 * (kg[i] - float(log[i]['true_payload_kg'])) / fs:+.1f}" for i, j in windows(st)]
        print(f"2. {heavy}: default's windows, held error % FS: " + "; ".join(cells))

        # 3. and 4., per truck run
        model = os.path.join(work, f"model-default{tag}.json")
        latches = [float(x) for x in a.latch_s.split(",")]
        for n in trucks:
            log = zs.read_csv(os.path.join(work, n + ".csv"))
            est_path = os.path.join(work, f"est-default{tag}-{n}.csv")
            est = zs.read_csv(est_path)
            raw_path = os.path.join(work, f"heavy-nowindow{tag}-{n}.csv")
            tare = ["--tare", os.path.join(work, f"tare-{seeds[n]}.json")] if a.tare else []
            zs.run([a.zbar, "estimate", *machine, os.path.join(work, n + ".csv"), "--model", model,
                    "--hold-bucket-mmps", "0", "--out", raw_path, *tare])
            raw = values(zs.read_csv(raw_path))
            dyn = values(zs.read_csv(os.path.join(work, f"est-dynamic{tag}-{n}.csv")))
            adds, ed, er = [], [], []
            for r, x, y in zip(log, raw, dyn):
                if x is None or y is None or float(r["time_s"]) < 3.0 or abs(float(r["true_ground_speed_mps"])) >= 0.1:
                    continue
                truth = float(r["true_payload_kg"])
                adds.append(x - y)
                ed.append(y - truth)
                er.append(x - truth)
            mean = lambda v: 100 * sum(v) / len(v) / fs  # noqa: E731
            print(f"3. {n}: {len(adds)} parked rows: the network adds {mean(adds):+.2f} % FS; dynamic's mean "
                  f"error {mean(ed):+.2f}, default without its window {mean(er):+.2f}")
            kg, st = values(est), [r["status"] for r in est]
            own = zs.read_scores(est_path + ".json")
            mine = score(log, kg, fs)
            if abs(mine[0] - own["parked"]["p95_abs_error_pct_fs"]) > 5e-3 or \
                    abs(mine[1] - own["moving"]["p95_abs_error_pct_fs"]) > 5e-3:
                sys.exit(f"heavy_truck.py: {est_path}: this scorer gives {mine}, zbar estimate's summary "
                         f"{own['parked']['p95_abs_error_pct_fs']} / {own['moving']['p95_abs_error_pct_fs']}")
            cells = [f"as is {mine[0]:.2f} / {mine[1]:.2f}"]
            for w in latches:
                k = max(1, int(round(w / (float(log[1]["time_s"]) - float(log[0]["time_s"])))))
                alt = list(kg)
                for i, j in windows(st):
                    prev = [x for x in raw[max(0, i - k):i] if x is not None]
                    if prev:
                        alt[i:j] = [sum(prev) / len(prev)] * (j - i)
                sc = score(log, alt, fs)
                cells.append(f"latch {w:g} s {sc[0]:.2f} / {sc[1]:.2f}")
            print(f"4. {n}: default p95 % FS parked / moving: " + ", ".join(cells))


if __name__ == "__main__":
    main()
