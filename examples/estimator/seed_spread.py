#!/usr/bin/env python3
"""`default`'s dependence on its training seed, and what reduces it (README, "Seed sensitivity").

Each candidate is `zbar train --method default` on the protocol's six training runs (first
halves; run protocol.py first, with --tare for --tare here) with extra training options, for
every seed; each model is scored on the protocol's five held-out runs (p95 |error| % FS,
parked and moving). Per candidate and held-out cell: the median and the worst over the
seeds, and the training time (/usr/bin/time: wall and user seconds, median over the seeds).
The candidates use only what training already has: the training rows and their validation
blocks (the held-out runs are scored, never used to choose).

    python3 examples/estimator/seed_spread.py --zbar build/cli/zbar --work protocol-work --out seed-work

--only 0,1: those candidates (by index); --seeds 1,2,3,4,5 (the default); --json FILE writes
every score; --fresh scores on five other held-out runs (FRESH below: other payloads and seeds,
simulated once into OUT/fresh), a check that a choice made on the protocol's held-out runs
holds on runs it was not made on. The table is printed as each candidate finishes. --machine
M: protocol.py --machine M's logs (their names carry the kg simulated), the fresh runs' payloads
the same fractions of M's full scale.
"""
import argparse
import json
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402  (the shared helpers, beside this script)

CANDIDATES = [  # label, extra train arguments (each explicit: default's own is --ensemble 2 --weight-decay 1e-3)
    ("single network (default before, --ensemble 1 --weight-decay 0)", ["--ensemble", "1", "--weight-decay", "0"]),
    ("--ensemble 2", ["--ensemble", "2", "--weight-decay", "0"]),
    ("--ensemble 3", ["--ensemble", "3", "--weight-decay", "0"]),
    ("--ensemble 3 --hidden 3", ["--ensemble", "3", "--hidden", "3", "--weight-decay", "0"]),
    ("--hidden 8 (one network, --ensemble 2's size)", ["--ensemble", "1", "--hidden", "8", "--weight-decay", "0"]),
    ("--weight-decay 1e-5", ["--ensemble", "1", "--weight-decay", "1e-5"]),
    ("--weight-decay 1e-4", ["--ensemble", "1", "--weight-decay", "1e-4"]),
    ("--weight-decay 3e-4", ["--ensemble", "1", "--weight-decay", "3e-4"]),
    ("--weight-decay 1e-3", ["--ensemble", "1", "--weight-decay", "1e-3"]),
    ("--seed-candidates 5 (best 1 of 5 by validation)", ["--ensemble", "1", "--seed-candidates", "5", "--weight-decay", "0"]),
    ("--ensemble 2 --seed-candidates 4 (best 2 of 4)", ["--ensemble", "2", "--seed-candidates", "4", "--weight-decay", "0"]),
    ("--ensemble 3 --seed-candidates 6 (best 3 of 6)", ["--ensemble", "3", "--seed-candidates", "6", "--weight-decay", "0"]),
    ("--ensemble 2 --weight-decay 1e-4", ["--ensemble", "2", "--weight-decay", "1e-4"]),
    ("--ensemble 2 --weight-decay 1e-3 (default now)", ["--ensemble", "2", "--weight-decay", "1e-3"]),
    ("--ensemble 3 --weight-decay 1e-3", ["--ensemble", "3", "--weight-decay", "1e-3"]),
    ("--ensemble 4 --hidden 2", ["--ensemble", "4", "--hidden", "2", "--weight-decay", "0"]),
    ("--ensemble 5 --hidden 2", ["--ensemble", "5", "--hidden", "2", "--weight-decay", "0"]),
]
# --fresh: five held-out runs that no choice of this script's candidates was made on (the same
# scenarios at other payloads, seeds 901 to 905), in place of the protocol's five, in its order:
# log name, scenario, payload kg, seed, payload after and the change's time (s), label; kg on
# zbar-15t (its full scale, 6750 kg), scaled to another machine's full scale (fresh_runs).
FRESH = [("fresh-trl-2800", "transport-raise-lower", 2800, 901, None, None, "trl 2800"),
         ("fresh-trl-change", "transport-raise-lower", 4800, 902, 1800, 40, "trl 4800->1800"),
         ("fresh-truck-2200", "truck-loading", 2200, 903, None, None, "truck 2200"),
         ("fresh-truck-4000", "truck-loading", 4000, 904, None, None, "truck 4000"),
         ("fresh-truck-5400", "truck-loading", 5400, 905, None, None, "truck 5400")]


def fresh_runs(full_scale):
    """FRESH on a machine of this full scale: names and labels carry the kg simulated (FRESH itself on zbar-15t)."""
    kg = lambda x: x if x is None else zs.protocol_payload(x, full_scale)  # noqa: E731
    out = []
    for name, scenario, p, seed, after, change_at, label in FRESH:
        if "change" not in name:
            name, label = name.replace(str(p), str(kg(p))), label.replace(str(p), str(kg(p)))
        else:
            label = label.replace(f"{p}->{after}", f"{kg(p)}->{kg(after)}")
        out.append((name, scenario, kg(p), seed, kg(after), change_at, label))
    return out


def timed(cmd):
    """Runs cmd under /usr/bin/time; returns (wall s, user s)."""
    r = zs.run_process(["/usr/bin/time", "-f", "TIME %e %U", *cmd])
    line = [l for l in r.stderr.splitlines() if l.startswith("TIME ")][-1]
    _, wall, user = line.split()
    return float(wall), float(user)


def print_candidate(label, rows):
    med = statistics.median
    cells = []
    for i in range(len(rows[0]["held_out"])):
        p = [r["held_out"][i][0] for r in rows]
        m = [r["held_out"][i][1] for r in rows]
        cells.append(f"{med(p):.2f} / {max(p):.2f}; {med(m):.2f} / {max(m):.2f}")
    wp = [max(c[0] for c in r["held_out"]) for r in rows]
    wm = [max(c[1] for c in r["held_out"]) for r in rows]
    wall = med(r["train_wall_s"] for r in rows)
    user = med(r["train_user_s"] for r in rows)
    print(f"| {label} | " + " | ".join(cells) + f" | {med(wp):.2f} / {max(wp):.2f}; {med(wm):.2f} / {max(wm):.2f} "
          f"| {wall:.1f} / {user:.1f} |", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--work", default="protocol-work", help="protocol.py's --work (its logs and tares)")
    ap.add_argument("--out", default="seed-work", help="models and estimates go here")
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--only", default="")
    ap.add_argument("--json", default="")
    ap.add_argument("--tare", action="store_true", help="every log with its seed's tare (after protocol.py --tare)")
    ap.add_argument("--fresh", action="store_true",
                    help="score on five fresh held-out runs (simulated into OUT/fresh once) instead of the protocol's")
    ap.add_argument("--runs", default=zs.RUNS, help=zs.RUNS_HELP)
    ap.add_argument("--machine", default="", help=zs.MACHINE_HELP)
    a = ap.parse_args()
    machine = zs.machine_arg(a.machine)
    fs = zs.full_scale_kg(a.machine)
    train_runs, held_runs, seeds, labels = zs.protocol_runs(fs)
    TRAIN, HELD_OUT = [r[0] for r in train_runs], [r[0] for r in held_runs]
    if a.fresh and a.tare:
        sys.exit("seed_spread.py: --fresh has no tares (the fresh runs' seeds have no tare logs); give one or the other")
    os.makedirs(a.out, exist_ok=True)
    train = zs.require_protocol_logs(a.work, TRAIN)
    if a.fresh:
        fresh = os.path.join(a.out, "fresh")
        os.makedirs(fresh, exist_ok=True)
        held_out = []
        for name, scenario, kg, seed, after, change_at, label in fresh_runs(fs):
            path = os.path.join(fresh, name + ".csv")
            if not os.path.exists(path):
                cmd = [a.zbar, "simulate-run", *machine, os.path.join(a.runs, scenario + ".toml"), "--payload", str(kg),
                       "--seed", str(seed), "--out", path]
                if after is not None:
                    cmd += ["--payload-after", str(after), "--change-at", str(change_at)]
                zs.run(cmd)
            held_out.append((name, path, label))
    else:
        held_out = [(h, p, labels[h].replace("t-r-l", "trl"))
                    for h, p in zip(HELD_OUT, zs.require_protocol_logs(a.work, HELD_OUT))]

    def tare_of(name):
        p = os.path.join(a.work, f"tare-{seeds[name]}.json")
        if not os.path.exists(p):
            sys.exit(f"{p}: missing; run protocol.py --tare --work {a.work} first")
        return p
    tag_tare = "-tared" if a.tare else ""
    picks = [int(i) for i in a.only.split(",")] if a.only else range(len(CANDIDATES))
    print("p95 |error| % FS over seeds " + a.seeds + (" (tared)" if a.tare else "") +
          ": each cell parked median / worst; moving median / worst")
    print()
    print("| candidate | " + " | ".join(label for _, _, label in held_out) +
          " | worst of the 5 runs | train s, wall / user (median) |")
    print("|---" * (len(held_out) + 3) + "|")
    results = []
    for i in picks:
        label, extra = CANDIDATES[i]
        rows = []
        for seed in a.seeds.split(","):
            tag = f"c{i}-s{seed}{tag_tare}"
            model = os.path.join(a.out, f"model-{tag}.json")
            tares = ["--tares", ",".join(tare_of(n) for n in TRAIN)] if a.tare else []
            wall, user = timed([a.zbar, "train", *machine, *train, "--method", "default", "--split", "half", "--seed", seed,
                                "--out", model, *extra, *tares])
            cells = []
            for h, log, _ in held_out:
                out = os.path.join(a.out, f"est-{tag}-{h}.csv")
                zs.run([a.zbar, "estimate", *machine, log, "--model", model, "--out", out,
                        "--json", out + ".json"] + (["--tare", tare_of(h)] if a.tare else []))
                s = zs.read_scores(out + ".json")
                cells.append((s["parked"]["p95_abs_error_pct_fs"], s["moving"]["p95_abs_error_pct_fs"]))
            rows.append({"candidate": label, "seed": seed, "held_out": cells, "train_wall_s": wall,
                         "train_user_s": user})
        print_candidate(label, rows)
        results += rows
    if a.json:
        tmp = a.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(results, f, indent=1)
        os.replace(tmp, a.json)


if __name__ == "__main__":
    main()
