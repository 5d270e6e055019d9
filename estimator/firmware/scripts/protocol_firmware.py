#!/usr/bin/env python3
"""The protocol's accuracy table again, with the firmware's own estimates.

Run examples/estimator/protocol.py first: it writes the logs, the trained models and the
double-precision scores (`zbar estimate --json`) into its work folder. This script then, for
every method, exports the parameter set (`zbar export-estimator`, the trained model or the
parameter-free method), runs every test log through the firmware on the simulated ATmega2560
(`zbar firmware-run`, which scores its estimates the way `zbar estimate` does: the same
segments, the same settle windows, the second halves of the training runs), and prints the
table beside the double-precision figures: the 95th percentile of |error| in % of full scale,
parked / moving, the worst run of each set, as protocol.py's compact table has them; and the
worst cycles per update of each method over all its logs.

With --tare (or --span KG), run after protocol.py with the same option: each log's machine has
its own tare (protocol.py's tare-SEED.json, or tare-span-KG-SEED.json), so each log gets its own
parameter set, `zbar export-estimator --tare` of that tare and the tared model
(model-METHOD-tared.json, model-METHOD-spanKG.json), beside protocol.py's tared double figures.

    python3 estimator/firmware/scripts/protocol_firmware.py --zbar build/cli/zbar --work protocol-work
    python3 estimator/firmware/scripts/protocol_firmware.py ... --tare; ... --span 4000
"""
import argparse
import json
import os
import sys

# The shared helpers of the estimator's example scripts, found from this script's folder.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, os.pardir, os.pardir,
                                "examples", "estimator"))
import zbar_scripts as zs  # noqa: E402

METHODS = ["thesis-eq1", "static", "ann3", "hybrid-velocity", "hybrid-accel", "default", "dynamic", "dynamic-net"]
TRAIN = zs.TRAIN
HELD_OUT = dict(zip(["transport-raise-lower 3436 kg", "transport-raise-lower 5563->2500 kg", "truck-loading 1500 kg",
                     "truck-loading 3436 kg", "truck-loading 5000 kg"], zs.HELD_OUT))


run = zs.run


def cell(scores):
    return zs.parked_moving_cell([s["parked"] for s in scores], [s["moving"] for s in scores])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--zbar", default="build/cli/zbar")
    ap.add_argument("--work", default="protocol-work", help="protocol.py's work folder")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--json", default="", help="also write every score as JSON here")
    ap.add_argument("--tare", action="store_true", help="protocol.py --tare's work: each log with its machine's tare")
    ap.add_argument("--span", type=float, default=0.0, help="protocol.py --span KG's work (implies --tare)")
    a = ap.parse_args()
    if a.span < 0:
        sys.exit("--span: the test weight must be positive kg")
    a.tare = a.tare or a.span > 0
    tag = f"-span{a.span:g}" if a.span > 0 else "-tared" if a.tare else ""

    def tare_of(log):
        seed = zs.SEEDS[log]
        path = os.path.join(a.work, f"tare-span-{a.span:g}-{seed}.json" if a.span > 0 else f"tare-{seed}.json")
        if not os.path.exists(path):
            sys.exit(f"{path}: missing; run examples/estimator/protocol.py with the same --tare / --span first")
        return path
    fw = os.path.join(a.work, "firmware")
    os.makedirs(fw, exist_ok=True)
    sets = {"training runs, 2nd halves": [(t, True) for t in TRAIN]}
    sets.update({name: [(log, False)] for name, log in HELD_OUT.items()})

    results, cycles = {}, {}
    for method in a.methods.split(","):
        params = os.path.join(fw, f"params-{method}{tag}.bin")
        model = os.path.join(a.work, f"model-{method}{tag}.json")
        src = ["--model", model] if os.path.exists(model) else ["--method", method]
        if not a.tare:
            run([a.zbar, "export-estimator", *src, "--out", params])
        results[method] = {}
        cycles[method] = 0
        for set_name, logs in sets.items():
            double, firmware = [], []
            for log, second_half in logs:
                csv = os.path.join(a.work, log + ".csv")
                double.append(zs.read_scores(os.path.join(a.work, f"est-{method}{tag}-{log}.csv.json")))
                base = os.path.join(fw, f"est-{method}{tag}-{log}")
                if a.tare:  # this log's machine: its own tare in its own set
                    params = os.path.join(fw, f"params-{method}{tag}-{log}.bin")
                    run([a.zbar, "export-estimator", *src, "--tare", tare_of(log), "--out", params])
                cmd = [a.zbar, "firmware-run", params, csv, "--out", base + ".csv", "--json", base + "-timing.json",
                       "--scores", base + "-scores.json"]
                if second_half:
                    cmd.append("--score-second-half")
                run(cmd)
                firmware.append(zs.read_scores(base + "-scores.json"))
                cycles[method] = max(cycles[method], zs.read_json(base + "-timing.json")["cycles"]["max"])
            results[method][set_name] = {"double": double, "firmware": firmware}

    names = list(sets.keys())
    print("| method: p95 % FS parked / moving, double -> firmware | " + " | ".join(names) +
          " | max cycles per update |")
    print("|---" * (len(names) + 2) + "|")
    for method, by_set in results.items():
        cells = [f"{cell(r['double'])} -> {cell(r['firmware'])}" for r in by_set.values()]
        print(f"| {method} | " + " | ".join(cells) + f" | {cycles[method]:,} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"results": results, "cycles_max": cycles}, f, indent=1)


if __name__ == "__main__":
    main()
