#!/usr/bin/env python3
"""Would holding the estimate while the boom is at an end of its stroke help? (run protocol.py first)

On the protocol's held-out logs and its EST.csv files: the rows whose logged boom stroke
(`boom_pos_pct`, what the controller reads) is within --band-mm of either end of the boom
cylinder's stroke (its end cushion is the last 25 mm), and for those rows the 95th
percentile of |error| of the estimate as it is and of the estimate held at its last value
from before the boom entered the band (causal: the hold uses only earlier rows). Every
served row of the run, parked or moving, settling or not, is counted: this asks how much
there is to gain, not how a method scores.

    python3 examples/estimator/end_hold_check.py --work protocol-work [--machine M]

--machine M: protocol.py --machine M's logs, and M's boom stroke unless --stroke-mm is given.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402  (the shared helpers, beside this script)



def p95(values):
    # Not zbar estimate's nearest rank (zs.p95): the value at index floor(0.95 (n - 1)) of the sorted values,
    # as this script's published figures were computed; kept so that they stay as they are.
    if not values:
        return None
    values = sorted(values)
    return values[int(0.95 * (len(values) - 1))]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", default="protocol-work")
    ap.add_argument("--methods", default="static,default,dynamic-net")
    ap.add_argument("--band-mm", type=float, default=25.0, help="the band at each end of the stroke, mm")
    ap.add_argument("--stroke-mm", type=float, default=None,
                    help="the boom cylinder's stroke (default: --machine's [cylinders.boom] stroke_mm; zbar-15t: 1010)")
    ap.add_argument("--machine", default="", help=zs.MACHINE_HELP)
    a = ap.parse_args()
    HELD_OUT = [r[0] for r in zs.protocol_runs(zs.full_scale_kg(a.machine))[1]]
    if a.stroke_mm is None:
        a.stroke_mm = 1010.0
        if a.machine:
            import tomllib
            with open(a.machine, "rb") as f:
                a.stroke_mm = float(tomllib.load(f)["cylinders"]["boom"]["stroke_mm"])
    band_pct = 100.0 * a.band_mm / a.stroke_mm
    print(f"| run | method | rows in the {a.band_mm:g} mm bands / served rows | p95 \\|error\\| kg there, as is | held |")
    print("|---|---|---|---|---|")
    for name in HELD_OUT:
        rows = zs.read_csv(os.path.join(a.work, name + ".csv"))
        for method in a.methods.split(","):
            path = os.path.join(a.work, f"est-{method}-{name}.csv")
            if not os.path.exists(path):
                sys.exit(f"{path}: missing; run examples/estimator/protocol.py --work {a.work} first")
            est = zs.read_csv(path)
            as_is, held, served = [], [], 0
            last = None
            for r, e in zip(rows, est):
                if e["payload_kg"] == "":
                    continue
                served += 1
                kg, truth, pos = float(e["payload_kg"]), float(r["true_payload_kg"]), float(r["boom_pos_pct"])
                if pos < band_pct or pos > 100.0 - band_pct:
                    as_is.append(abs(kg - truth))
                    if last is not None:
                        held.append(abs(last - truth))
                else:
                    last = kg
            fmt = lambda v: "-" if v is None else f"{v:.0f}"
            print(f"| {name} | {method} | {len(as_is)} / {served} | {fmt(p95(as_is))} | {fmt(p95(held))} |")


if __name__ == "__main__":
    main()
