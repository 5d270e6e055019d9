#!/usr/bin/env python3
"""The fixed-point estimator on one machine: the protocol's held-out logs through the double
pipeline (`zbar estimate`), the host build of the fixed-point core (`zbar firmware-run --host`)
and the AVR in simavr (`zbar firmware-run`), for each method.

Run examples/estimator/protocol.py on the machine first (same --work, same --machine); this
exports each method's parameter set from that machine file (`default` from the protocol's
trained model-default.json) and prints, per method, the worst update's AVR cycles over the
logs, the rows where the AVR and the host build differ (payload or status), and |fixed -
double| in kg (p95 over every row both serve, max, and rows where only one of them has a
payload), as Markdown.

    python3 examples/estimator/protocol.py --machine examples/machines/zbar-5t.toml --work p5 --methods static,default,dynamic
    python3 examples/estimator/machine_firmware.py --machine examples/machines/zbar-5t.toml --work p5
"""
import argparse
import csv
import glob
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import zbar_scripts as zs  # noqa: E402


def read_est(path):
    with open(path, newline="") as f:
        return [(r["payload_kg"], r.get("status", "")) for r in csv.DictReader(f)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--work", required=True, help="the protocol's work folder for this machine")
    ap.add_argument("--machine", default="", help="machine file (default: the embedded zbar-15t)")
    ap.add_argument("--methods", default="static,default,dynamic")
    ap.add_argument("--json", default="", help="also write the figures as JSON here")
    a = ap.parse_args()
    machine = [a.machine] if a.machine else []
    logs = sorted(glob.glob(os.path.join(a.work, "test-*.csv")))
    logs = [l for l in logs if not os.path.basename(l).startswith(("est-", "fw-"))]
    if not logs:
        sys.exit(f"no test-*.csv in {a.work}: run examples/estimator/protocol.py with --work {a.work} first")
    fs = zs.full_scale_kg(a.machine)
    out = {}
    print(f"| method | logs (rows) | AVR cycles max / mean (worst log) | AVR vs host: rows differing | "
          f"fixed - double: p95 / max kg (% FS) | rows only one serves |")
    print("|---|---|---|---|---|---|")
    for method in a.methods.split(","):
        fw = os.path.join(a.work, f"fw-{method}.bin")
        if method in ("static", "thesis-eq1", "dynamic"):
            model = ["--method", method]
        else:
            model = ["--model", os.path.join(a.work, f"model-{method}.json")]
        zs.run([a.zbar, "export-estimator", *machine, *model, "--out", fw])
        cmax = cmean = 0.0
        differ = rows = only_one = 0
        diffs = []
        for log in logs:
            base = os.path.join(a.work, f"fw-{method}-{os.path.basename(log)}")
            zs.run([a.zbar, "estimate", *machine, log, *model, "--out", base + ".double.csv",
                    "--json", base + ".double.json"])
            zs.run([a.zbar, "firmware-run", "--host", fw, log, "--out", base + ".host.csv"])
            zs.run([a.zbar, "firmware-run", fw, log, "--out", base + ".avr.csv", "--json", base + ".timing.json"])
            t = zs.read_json(base + ".timing.json")
            if t["cycles"]["max"] > cmax:
                cmax, cmean = t["cycles"]["max"], t["cycles"]["mean"]
            avr, host, dbl = read_est(base + ".avr.csv"), read_est(base + ".host.csv"), read_est(base + ".double.csv")
            rows += len(avr)
            differ += sum(1 for x, y in zip(avr, host) if x != y) + abs(len(avr) - len(host))
            for (fx, _), (dx, _) in zip(avr, dbl):
                if (fx == "") != (dx == ""):
                    only_one += 1
                elif fx != "":
                    diffs.append(abs(float(fx) - float(dx)))
        p95 = zs.p95(diffs) if diffs else float("nan")
        mx = max(diffs) if diffs else float("nan")
        out[method] = {"logs": len(logs), "rows": rows, "cycles_max": cmax, "cycles_mean": cmean,
                       "avr_host_rows_differing": differ, "fixed_double_p95_kg": p95, "fixed_double_max_kg": mx,
                       "rows_only_one_serves": only_one, "full_scale_kg": fs}
        print(f"| {method} | {len(logs)} ({rows}) | {cmax:,.0f} / {cmean:,.0f} | {differ} | "
              f"{p95:.2f} / {mx:.2f} ({100 * p95 / fs:.3f} / {100 * mx / fs:.3f} %) | {only_one} |")
    if a.json:
        import json
        tmp = a.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(out, f, indent=1)
        os.replace(tmp, a.json)


if __name__ == "__main__":
    main()
