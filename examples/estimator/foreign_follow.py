#!/usr/bin/env python3
"""window_follow.py's question on foreign_plant.py's logs: how fast a `default` model follows a change of load
smaller than its weighing window's release while the bucket moves, and a whole dump.

    python3 examples/estimator/foreign_follow.py --zbar build/cli/zbar --model foreign-work/model-default.json \
        [--work foreign-follow] [--seed 244] [--change 300,400] [--dt 0.01]

`truck-loading` runs of the plant (seed 244 by default) with one change of load each, half-way through the
bucket's first fill (3436 - C -> 3436 kg, the bucket curling) or its first dump (3436 -> 3436 - C, the bucket
rolling out; and 3436 -> 0, a whole dump), the plant printing where those are (--print-events). For each,
with the model's window and without (`--hold-bucket-mmps 0`): the time after the change at which the estimate
first passes half-way to the new load (the brief asks for a change followed within 3 s).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402

PLANT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "foreign_plant.py")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--model", required=True)
    ap.add_argument("--work", default="foreign-follow")
    ap.add_argument("--seed", type=int, default=244)
    ap.add_argument("--change", default="300,400")
    ap.add_argument("--dt", type=float, default=0.01)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    base = 3436.0
    plant = [sys.executable, PLANT, "--scenario", "truck-loading", "--seed", str(a.seed), "--dt", f"{a.dt:g}"]
    events = zs.run(plant + ["--payload", f"{base:g}", "--print-events", "--out",
                             os.path.join(a.work, "events.csv")]).split()
    events = dict(zip(events[0::2][::-1], map(float, events[1::2][::-1])))  # the first of each tag
    changes = [float(c) for c in a.change.split(",")]
    cases = [(f"fill-{c:g}", events["fill"], base - c, base) for c in changes] + \
            [(f"partial-dump-{c:g}", events["dump"], base, base - c) for c in changes] + \
            [("dump", events["dump"], base, 0.0)]
    summary = []
    for name, tc, before, after in cases:
        log = os.path.join(a.work, f"{name}-s{a.seed}-dt{a.dt:g}.csv")
        zs.run(plant + ["--payload", f"{before:g}", "--payload-after", f"{after:g}", "--change-at", f"{tc:.3f}",
                        "--out", log])
        cells = []
        for label, extra in (("without the window", ["--hold-bucket-mmps", "0"]), ("with the window", [])):
            est = os.path.join(a.work, f"est-{name}-{len(extra)}.csv")
            zs.run([a.zbar, "estimate", log, "--model", a.model, "--out", est] + extra)
            rows = zs.read_csv(est)
            mid = 0.5 * (before + after)
            t50 = next((float(r["time_s"]) - tc for r in rows if float(r["time_s"]) >= tc and r["payload_kg"] != ""
                        and (float(r["payload_kg"]) - mid) * (after - before) > 0), None)
            cells.append(f"{label} {'never' if t50 is None else f'{t50:.2f} s'}")
        line = f"{name} ({before:g} -> {after:g} kg at {tc:.2f} s): half-way " + ", ".join(cells)
        print(line)
        summary.append(line)


if __name__ == "__main__":
    main()
