#!/usr/bin/env python3
"""Error budget of `default` and `dynamic` on the protocol's held-out runs: what each plant
effect of the virtual loader costs.

For every variant of the plant (one effect switched off through the scenario's own plant
tables, or `--ideal`), re-simulates the protocol's six training runs and five held-out runs
with the protocol's seeds (examples/estimator/protocol.py), trains `default` on that
variant's training runs (first halves, --seed), and scores `default` and `dynamic` on that
variant's held-out runs. Prints, per variant and method, the 95th percentile of |error| in
% of full scale, parked / moving, per held-out run and the worst of the five. The plant's
physics is not changed: a variant sets parameters of the scenario file's [friction] and
[sensors] tables (the same keys a user can set) or passes `zbar simulate-run --ideal`.

    python3 examples/estimator/error_budget.py --zbar build/cli/zbar --work budget-work \
        --real protocol-work [--machine MACHINE.toml]

--machine: another machine than the embedded zbar-15t; its payloads are the study's as fractions of
its full scale and its logs named as protocol.py --machine names them (so --real can reuse them).

--real reuses the protocol's logs (and trains on them again) for the `real` row.

--ends (after a run of the variants) prints instead, per variant and method, on the held-out
`truck-loading` 5000 kg run (74 % of full scale on another machine): the p95 of |error| in kg over the rows with the machine standing
(|true_ground_speed_mps| < 0.1, after the first 3 s) and the boom within 25 mm of the
shortest or the longest length it reaches in that run (true_boom_cyl_mm), and over the other
standing rows.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402  (the shared helpers, beside this script)

NO_FRICTION = "[friction]\nseal_coulomb_N = 0.0\nseal_coulomb_per_force = 0.0\npin_coefficient = 0.0\n"
NO_CAL = ("[sensors]\npressure_offset_sigma_kPa = 0.0\npressure_gain_sigma = 0.0\nstroke_gain_sigma = 0.0\n"
          "accel_offset_sigma_mps2 = 0.0\naccel_gain_sigma = 0.0\n")
NO_NOISE = "[sensors]\npressure_noise_sigma_kPa = 0.0\nstroke_noise_sigma_pct = 0.0\naccel_noise_sigma_mps2 = 0.0\n"
NO_SENSOR = ("[sensors]\npressure_offset_sigma_kPa = 0.0\npressure_gain_sigma = 0.0\nstroke_gain_sigma = 0.0\n"
             "accel_offset_sigma_mps2 = 0.0\naccel_gain_sigma = 0.0\n"
             "pressure_noise_sigma_kPa = 0.0\nstroke_noise_sigma_pct = 0.0\naccel_noise_sigma_mps2 = 0.0\n")
LEVEL = ('class = "D"', 'class = "level"'), ('class = "C"', 'class = "level"')
VARIANTS = {  # name -> (text appended to every scenario file, extra simulate-run flags, text substitutions)
    "real": ("", [], ()),
    "no-coulomb-friction": (NO_FRICTION, [], ()),
    "no-sensor-offsets-gains": (NO_CAL, [], ()),
    "no-sensor-noise": (NO_NOISE, [], ()),
    "no-sensor-errors": (NO_SENSOR, [], ()),
    "ideal": ("", ["--ideal"], ()),
    # ...and the ground's roughness (the road of transport and truck-loading made level).
    # (The end-of-stroke cushions cannot be switched off: with cushion_length_mm = 0 the
    # truck-loading run at 3436 kg hits its stop and stops assembling at 28.9 s.)
    "ideal-level": ("", ["--ideal"], LEVEL),
}


run = zs.run


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--work", default="budget-work")
    ap.add_argument("--runs", default=zs.RUNS, help=zs.RUNS_HELP)
    ap.add_argument("--real", default="", help="the protocol's --work, reused for the `real` variant")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--seed", default="1", help="training seed of `default`")
    ap.add_argument("--json", default="")
    ap.add_argument("--ends", action="store_true")
    ap.add_argument("--machine", default="", help=zs.MACHINE_HELP)
    a = ap.parse_args()
    machine = zs.machine_arg(a.machine)
    TRAIN, held_runs, _, labels = zs.protocol_runs(zs.full_scale_kg(a.machine))
    HELD_OUT = [(labels[n], n, s, kg, seed, ch) for n, s, kg, seed, ch in held_runs]
    heavy = HELD_OUT[-1][1]  # the heaviest truck-loading run, test-truck-5000 on zbar-15t
    if a.ends:
        for v in a.variants.split(","):
            work = a.real if v == "real" and a.real else os.path.join(a.work, v)
            log = zs.read_csv(os.path.join(work, heavy + ".csv"))
            lengths = [float(r["true_boom_cyl_mm"]) for r in log]
            lo, hi = min(lengths), max(lengths)
            for method in ("default", "dynamic"):
                est = zs.read_csv(os.path.join(a.work, f"est-{v}-{method}-{heavy}.csv"))
                near, far = [], []
                for r, e in zip(log, est):
                    if not zs.standing(r, float(log[0]["time_s"])) or e["payload_kg"] == "":
                        continue
                    err = abs(float(e["payload_kg"]) - float(r["true_payload_kg"]))
                    length = float(r["true_boom_cyl_mm"])
                    (near if min(length - lo, hi - length) < 25 else far).append(err)
                p95 = zs.p95
                print(f"| {v} | {method} | {lo:.0f} to {hi:.0f} mm | {len(near)} rows, p95 {p95(near):.0f} kg | "
                      f"{len(far)} rows, p95 {p95(far):.0f} kg |")
        return
    os.makedirs(a.work, exist_ok=True)  # the models and estimates go here, also when --real holds every log
    results = {}
    for v in a.variants.split(","):
        text, flags, subs = VARIANTS[v]
        work = a.real if v == "real" and a.real else os.path.join(a.work, v)
        os.makedirs(work, exist_ok=True)

        def simulate(name, scenario, kg, seed, change=None):
            out = os.path.join(work, name + ".csv")
            if os.path.exists(out):
                return out
            src = os.path.join(a.runs, scenario + ".toml")
            if text or subs:
                src2 = os.path.join(work, scenario + ".toml")
                with open(src) as f:
                    body = f.read()
                for old, new in subs:
                    body = body.replace(old, new)
                with open(src2, "w") as g:
                    g.write(body + "\n" + text)
                src = src2
            cmd = [a.zbar, "simulate-run", *machine, src, "--payload", str(kg), "--seed", str(seed), "--out", out, *flags]
            if change:
                cmd += ["--payload-after", str(change[0]), "--change-at", str(change[1])]
            run(cmd)
            return out

        train = [simulate(n, s, kg, seed) for n, s, kg, seed in TRAIN]
        held = [(label, simulate(n, s, kg, seed, ch)) for label, n, s, kg, seed, ch in HELD_OUT]
        model = os.path.join(a.work, f"model-default-{v}-s{a.seed}.json")
        run([a.zbar, "train", *machine, *train, "--method", "default", "--split", "half", "--seed", a.seed, "--out", model])
        results[v] = {}
        for method, margs in (("default", ["--model", model]), ("dynamic", ["--method", "dynamic"])):
            cells = []
            for label, log in held:
                summary = os.path.join(a.work, f"est-{v}-{method}-{os.path.basename(log)[:-4]}.json")
                run([a.zbar, "estimate", *machine, log, *margs, "--out", summary[:-5] + ".csv", "--json", summary])
                s = zs.read_scores(summary)
                cells.append((s["parked"]["p95_abs_error_pct_fs"], s["moving"]["p95_abs_error_pct_fs"],
                              s["parked"]["mean_error_kg"]))
            results[v][method] = cells
            worst = (max(c[0] for c in cells), max(c[1] for c in cells))
            print(f"| {v} | {method} | " + " | ".join(f"{c[0]:.2f} / {c[1]:.2f}" for c in cells) +
                  f" | {worst[0]:.2f} / {worst[1]:.2f} |", flush=True)
    if a.json:
        if os.path.exists(a.json):  # several invocations (--variants) add to one file
            with open(a.json) as f:
                results = {**json.load(f), **results}
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
