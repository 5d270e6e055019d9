#!/usr/bin/env python3
"""How fast `default` follows a change of load SMALLER than the weighing window's release
(10 % of full scale, 675 kg) while the bucket moves, with its window and without it
(`--hold-bucket-mmps 0`): the brief's "follow a change of load within 3 s".

    python3 examples/estimator/window_follow.py --zbar build/cli/zbar --model MODEL.json \
        [--work window-follow] [--seed 244] [--change 300,400,500] [--hold-persist-kg d --hold-persist-s P]

MODEL.json: a trained `default` model (protocol.py's model-default.json; it carries the
window). Three `truck-loading` runs (seed 244, test-truck-3436's): +change kg at 5 s (the
fill, the bucket curling since 4 s), -change kg at 24 s (a partial dump, the bucket rolling
out), and 3436 -> 0 kg at 24 s (a whole dump, beyond the release). For each: the time after
the change at which the estimate first passes half-way to the new load, the first time after
which it stays within 200 kg of it for 2 s, the held rows and the 1-s means of the estimate.
`--change` takes a list (one fill and one partial dump per size; the whole dump once); the
window is the model's own, its release by persistence replaced by `--hold-persist-kg` /
`--hold-persist-s` when given (`--hold-persist-kg 0`: the window without it). The last lines
are a summary: per change, the half-way times with the window.

--machine M (the model's machine): the runs on M, the base load 3436 kg and the 200 kg band the
same fractions of M's full scale (51 % and 3 %, as protocol.py scales its payloads); --change is kg
on M as given.
"""
import argparse
import csv
import hashlib
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--model", required=True)
    ap.add_argument("--work", default="window-follow")
    ap.add_argument("--runs", default=zs.RUNS, help=zs.RUNS_HELP)
    ap.add_argument("--seed", type=int, default=244)
    ap.add_argument("--change", default="400", help="kg, comma-separated, below the release")
    ap.add_argument("--hold-persist-kg", type=float, help="the window's release by persistence, kg (0: none)")
    ap.add_argument("--hold-persist-s", type=float, help="... for this long, s")
    ap.add_argument("--machine", default="", help="the model's machine file (default: the embedded zbar-15t)")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    machine = zs.machine_arg(a.machine)
    fs = zs.full_scale_kg(a.machine)
    base = float(zs.protocol_payload(3436, fs))
    band = float(zs.protocol_payload(200, fs))
    changes = [float(c) for c in a.change.split(",")]
    cases = [(f"fill-{c:g}", 5.0, base - c, base) for c in changes] + \
            [(f"partial-dump-{c:g}", 24.0, base, base - c) for c in changes] + [("dump", 24.0, base, 0.0)]
    window = []
    if a.hold_persist_kg is not None:
        window += ["--hold-persist-kg", f"{a.hold_persist_kg:g}"]
    if a.hold_persist_s is not None:
        window += ["--hold-persist-s", f"{a.hold_persist_s:g}"]
    summary = []
    for name, tc, before, after in cases:
        scenario = os.path.join(a.runs, "truck-loading.toml")
        args = ["--payload", f"{before:g}", "--payload-after", f"{after:g}", "--change-at", f"{tc:g}",
                "--seed", str(a.seed)]
        # The same scenario file and arguments give the same log: the cached log's name carries
        # a hash of both, so another --runs folder or an edited scenario simulates anew.
        with open(scenario, "rb") as f:
            body = f.read()
        if a.machine:  # and the machine's (zbar-15t's logs keep their names)
            with open(a.machine, "rb") as f:
                body += f.read()
        key = hashlib.sha1(body + " ".join(args).encode()).hexdigest()[:12]
        log = os.path.join(a.work, f"{name}-s{a.seed}-{key}.csv")
        if not os.path.exists(log):
            zs.run([a.zbar, "simulate-run", *machine, scenario, *args, "--out", log])
        print(f"{name}: {before:g} -> {after:g} kg at {tc:g} s")
        for label, extra in (("without the window", ["--hold-bucket-mmps", "0"]), ("with the window", window)):
            est_path = os.path.join(a.work, f"est-{name}-{'nowin' if label.startswith('without') else 'win'}.csv")
            zs.run([a.zbar, "estimate", *machine, log, "--model", a.model, "--out", est_path] + extra)
            est = rows(est_path)
            t = [float(r["time_s"]) for r in est]
            kg = [float(r["payload_kg"]) for r in est]
            st = [r["status"] for r in est]
            mid = 0.5 * (before + after)
            t50 = next((t[i] for i in range(len(t)) if t[i] >= tc and (kg[i] - mid) * (after - before) > 0), None)
            t200 = None
            for i in range(len(t)):
                if t[i] < tc:
                    continue
                j = i
                while j < len(t) and t[j] < t[i] + 2.0 and abs(kg[j] - after) <= band:
                    j += 1
                if j == len(t) or t[j] >= t[i] + 2.0:
                    t200 = t[i]
                    break
            held = [t[i] for i in range(len(t)) if tc <= t[i] < tc + 15.0 and st[i] == "held"]
            means = []
            for k in range(6):
                v = [kg[i] for i in range(len(t)) if tc + k <= t[i] < tc + k + 1 and st[i] in ("ok", "held")]
                means.append(f"{sum(v) / len(v):.0f}" if v else "-")
            since = lambda x: "never" if x is None else f"{x - tc:.2f} s"  # noqa: E731
            span = f" ({held[0]:.2f} to {held[-1]:.2f} s)" if held else ""
            print(f"  {label}: half-way after {since(t50)}, within {band:g} kg for 2 s after {since(t200)}; "
                  f"{len(held)} held rows{span}; 1-s means from the change: {', '.join(means)} kg")
            if label == "with the window":
                summary.append(f"{name}: half-way {since(t50)}, within {band:g} kg for 2 s {since(t200)}")
    print("summary, with the window: " + "; ".join(summary))


if __name__ == "__main__":
    main()
