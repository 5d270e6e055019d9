#!/usr/bin/env python3
"""The weighing window on the bucket (`zbar estimate --hold-bucket-mmps V --hold-after-s T`),
scored: `default` without a window (`--hold-bucket-mmps 0`: a trained `default` model carries
one since branch `window`) against the same model with each window, on the protocol's five
held-out runs (plain, with the tare, with the span; training seeds 1 to 3), on `truck-loading`
runs whose load really leaves at the dump, and on the error budget's ideal plants.

    python3 examples/estimator/bucket_hold.py --zbar build/cli/zbar --work protocol-work \
        [--budget budget-work] [--holds 5:1,10:1,10:2,20:2,10:1:675:270:1] [--seeds 1,2,3]

Needs protocol.py's logs and tares in --work (run protocol.py plain, with --tare and with
--span 4000 first) and, for the ideal plants, error_budget.py's in --budget (`--variants
ideal-level,ideal`; skipped when missing). The dump runs are simulated into WORK/dump:
`truck-loading` at 1500, 3436 and 5000 kg with the held-out runs' seeds, `--payload-after 0
--change-at 24` (the first dump starts at 24 s), scored like every log (3 s after the change
left out). Models are trained into WORK/bucket-hold (seeds 2 and 3, and every seed with the
tares and spans; seed 1 plain is protocol.py's model-default.json, the same bytes).

Cells: p95 |error| % FS parked / moving. Per setting and candidate: the five held-out cells
of seed 1, the worst held-out cell over the seeds, how many of the 15 held-out cells (5 runs
x 3 seeds) are better and how many worse than without the window (parked / moving), and the worst of the three
dump runs (seed 1's model).

--machine M: protocol.py --machine M's logs (and error_budget.py --machine M's in --budget); the
dump runs' payloads are the same fractions of M's full scale (22, 51, 74 %). The kg of --holds
(D, d) and --span are used as given, as protocol.py's --span is.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402

run = zs.run
DUMPS = [(kg, 210 + kg // 100) for kg in (1500, 3436, 5000)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--work", default="protocol-work")
    ap.add_argument("--budget", default="budget-work")
    ap.add_argument("--runs", default=zs.RUNS, help=zs.RUNS_HELP)
    ap.add_argument("--holds", default="10:1:0,5:1,10:1,10:2,20:2,10:1:500,10:1:1500",
                    help="V:T[:D[:d:P]] (mm/s : s : kg : kg : s; D the release on a change of load, default zbar's, "
                         "10 %% of full scale; 0 never; d:P the release by persistence, d kg on one side for P s; "
                         "without them none)")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--span", type=float, default=4000.0)
    ap.add_argument("--machine", default="", help=zs.MACHINE_HELP)
    a = ap.parse_args()
    machine = zs.machine_arg(a.machine)
    fs = zs.full_scale_kg(a.machine)
    train_runs, held_runs, SEEDS, labels = zs.protocol_runs(fs)
    TRAIN, HELD_OUT = [r[0] for r in train_runs], [r[0] for r in held_runs]
    out = os.path.join(a.work, "bucket-hold")
    os.makedirs(out, exist_ok=True)
    train = zs.require_protocol_logs(a.work, TRAIN)
    held = zs.require_protocol_logs(a.work, HELD_OUT)
    dump_dir = os.path.join(a.work, "dump")
    os.makedirs(dump_dir, exist_ok=True)
    dumps = []
    for kg, seed in ((zs.protocol_payload(p, fs), seed) for p, seed in DUMPS):
        path = os.path.join(dump_dir, f"test-truck-{kg}-dump.csv")
        if not os.path.exists(path):
            run([a.zbar, "simulate-run", *machine, os.path.join(a.runs, "truck-loading.toml"), "--payload", str(kg),
                 "--payload-after", "0", "--change-at", "24", "--seed", str(seed), "--out", path])
        dumps.append((path, seed))
    holds = [None] + [tuple(float(x) for x in h.split(":")) for h in a.holds.split(",")]
    seeds = [int(s) for s in a.seeds.split(",")]
    settings = {"none": (lambda seed: None, ""), "tare": (lambda seed: os.path.join(a.work, f"tare-{seed}.json"), "-tared"),
                f"span {a.span:g}": (lambda seed: os.path.join(a.work, f"tare-span-{a.span:g}-{seed}.json"),
                                      f"-span{a.span:g}")}

    def score(log, model, hold, tare, tag):
        est = os.path.join(out, f"est-{tag}.csv")
        cmd = [a.zbar, "estimate", *machine, log, "--model", model, "--out", est, "--json", est[:-4] + ".json"]
        if tare:
            cmd += ["--tare", tare]
        if hold:
            cmd += ["--hold-bucket-mmps", f"{hold[0]:g}", "--hold-after-s", f"{hold[1]:g}"]
            if len(hold) > 2:
                cmd += ["--hold-release-kg", f"{hold[2]:g}"]
            # V:T[:D] is the window without the release by persistence (as before it existed);
            # V:T:D:d:P adds it (d kg for P s).
            cmd += ["--hold-persist-kg", f"{hold[3]:g}", "--hold-persist-s", f"{hold[4]:g}"] if len(hold) > 4 \
                else ["--hold-persist-kg", "0"]
        else:  # the baseline without a window (a trained default model now carries one)
            cmd += ["--hold-bucket-mmps", "0"]
        run(cmd)
        s = zs.read_scores(est[:-4] + ".json")
        return s["parked"]["p95_abs_error_pct_fs"], s["moving"]["p95_abs_error_pct_fs"]

    def label(h):
        if h is None:
            return "default"
        release = f"{fs / 10:.0f} kg (10 % FS)" if len(h) < 3 else "never" if h[2] == 0 else f"{h[2]:g} kg"
        persist = f", persist {h[3]:g} kg {h[4]:g} s" if len(h) > 4 else ""
        return f"+ hold {h[0]:g} mm/s, {h[1]:g} s, release {release}{persist}"

    print("| tare | candidate | held-out, seed 1: " + ", ".join(labels[n] for n in HELD_OUT) + " | worst held-out "
          "over the seeds | of the 15 cells, parked / moving | dump runs, worst |")
    print("|---|---|---|---|---|---|")
    for setting, (tare_of, tag) in settings.items():
        if tare_of(SEEDS[HELD_OUT[0]]) and not all(os.path.exists(tare_of(SEEDS[n])) for n in TRAIN + HELD_OUT):
            print(f"| {setting} | (tares missing: run protocol.py with the setting first) |||||")
            continue
        cells = {}  # (hold, seed) -> list of (parked, moving)
        dump_cells = {}
        for seed in seeds:
            model = os.path.join(a.work, "model-default.json") if seed == 1 and not tag else \
                os.path.join(out, f"model-default{tag}-s{seed}.json")
            if not os.path.exists(model):
                cmd = [a.zbar, "train", *machine, *train, "--method", "default", "--split", "half", "--seed", str(seed),
                       "--out", model]
                if tare_of(1):
                    cmd += ["--tares", ",".join(tare_of(SEEDS[n]) for n in TRAIN)]
                run(cmd)
            for h in holds:
                htag = "none" if h is None else "-".join(f"{x:g}" for x in h)
                cells[(h, seed)] = [score(log, model, h, tare_of(SEEDS[n]), f"{setting}-s{seed}-{htag}-{n}")
                                    for n, log in zip(HELD_OUT, held)]
                if seed == seeds[0]:
                    dump_cells[h] = [score(log, model, h, tare_of(s), f"{setting}-s{seed}-{htag}-dump-{i}")
                                     for i, (log, s) in enumerate(dumps)]
        for h in holds:
            first = cells[(h, seeds[0])]
            worst = [(max(c[0] for s in seeds for c in cells[(h, s)])), max(c[1] for s in seeds for c in cells[(h, s)])]
            better = [sum(1 for s in seeds for c, b in zip(cells[(h, s)], cells[(None, s)]) if c[k] < b[k] - 1e-9)
                      for k in (0, 1)]
            worse = [sum(1 for s in seeds for c, b in zip(cells[(h, s)], cells[(None, s)]) if c[k] > b[k] + 1e-9)
                     for k in (0, 1)]
            dw = (max(c[0] for c in dump_cells[h]), max(c[1] for c in dump_cells[h]))
            print(f"| {setting} | {label(h)} | " + ", ".join(f"{c[0]:.2f} / {c[1]:.2f}" for c in first) +
                  f" | {worst[0]:.2f} / {worst[1]:.2f} | " +
                  ("-" if h is None else f"{better[0]} / {better[1]} better, {worse[0]} / {worse[1]} worse") +
                  f" | {dw[0]:.2f} / {dw[1]:.2f} |", flush=True)
    # The error budget's ideal plants (its seed-1 models and logs), plain.
    for v in ("ideal-level", "ideal"):
        model = os.path.join(a.budget, f"model-default-{v}-s1.json")
        logs = [os.path.join(a.budget, v, n + ".csv") for n in HELD_OUT]
        if not os.path.exists(model) or not all(os.path.exists(p) for p in logs):
            print(f"| {v} plant | (run error_budget.py --variants {v} first) |||||")
            continue
        for h in holds:
            htag = "none" if h is None else "-".join(f"{x:g}" for x in h)
            c = [score(log, model, h, None, f"{v}-{htag}-{n}") for n, log in zip(HELD_OUT, logs)]
            print(f"| {v} plant | {label(h)} | " + ", ".join(f"{x[0]:.2f} / {x[1]:.2f}" for x in c) +
                  f" | {max(x[0] for x in c):.2f} / {max(x[1] for x in c):.2f} | - | - |", flush=True)


if __name__ == "__main__":
    main()
