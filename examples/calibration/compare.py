#!/usr/bin/env python3
"""Compares a calibration report (zbar calibrate --json) with the true machine
(zbar simulate-measurements --truth): each link length's error in units of its reported std."""
import json, math, sys, tomllib

BORES = {"frame": "ABC", "boom": "ADEF", "bell_crank": "EGH", "bucket_link": "GI", "bucket": "FI"}

def bore_positions(machine):
    joints = machine["joints"]
    out = {}
    for body, labels in BORES.items():
        for j in labels:
            out[(body, j)] = machine.get("bores", {}).get(body, {}).get(j, joints[j])
    return out

def true_lengths(machine):
    p = bore_positions(machine)
    out = {}
    for body, labels in BORES.items():
        for a in range(len(labels)):
            for b in range(a + 1, len(labels)):
                pa, pb = p[(body, labels[a])], p[(body, labels[b])]
                out[f"{body}:{labels[a]}-{labels[b]}"] = math.dist(pa, pb)
    return out

def main():
    report = json.load(open(sys.argv[1]))
    truth = tomllib.load(open(sys.argv[2], "rb"))
    offsets = [float(x) for x in sys.argv[3].split(",")] if len(sys.argv) > 3 else None
    t = true_lengths(truth)
    print(f"{'length':18s} {'error mm':>10s} {'std mm':>9s} {'z':>7s}")
    for key, L in report["link_lengths_mm"].items():
        err = L["estimate"] - t[key]
        print(f"{key:18s} {err:10.4f} {L['std']:9.4f} {err / L['std']:7.2f}")
    if offsets:
        for name, true in zip(("boom", "bucket"), offsets):
            o = report["sensor_offsets_mm"][name]
            err = o["estimate"] - true
            print(f"offset {name:11s} {err:10.4f} {o['std']:9.4f} {err / o['std']:7.2f}")

if __name__ == "__main__":
    main()
