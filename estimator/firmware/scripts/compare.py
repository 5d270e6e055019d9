#!/usr/bin/env python3
"""Scores estimate files against a log's true_payload_kg and against each other.

usage: compare.py LOG.csv FULL_SCALE_KG NAME=EST.csv [NAME=EST.csv ...]

Prints, per estimate file, the 95th percentile and mean of |estimate - truth| (kg and % of
full scale) over the rows where every file has a payload, and the 95th percentile, the
largest and the signed mean of (this file - first file) (the fixed point's added error when
the first is `zbar estimate`; the signed mean shows a bias the p95 hides).
"""
import csv
import sys


def column(path, name):
    with open(path, newline="") as f:
        return [row[name] for row in csv.DictReader(f)]


def p95(values):
    s = sorted(values)
    return s[int(0.95 * (len(s) - 1))]


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    truth = [float(v) for v in column(argv[1], "true_payload_kg")]
    fs = float(argv[2])
    named = [a.split("=", 1) for a in argv[3:]]
    est = {n: column(p, "payload_kg") for n, p in named}
    rows = [i for i in range(len(truth)) if all(est[n][i] != "" for n, _ in named)]
    first = named[0][0]
    print(f"{len(rows)} of {len(truth)} rows scored")
    print("| estimates | p95 abs error kg | % FS | mean abs error kg | p95 abs difference from " + first +
          " kg | max abs difference kg | mean difference kg |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for n, _ in named:
        err = [abs(float(est[n][i]) - truth[i]) for i in rows]
        signed = [float(est[n][i]) - float(est[first][i]) for i in rows]
        diff = [abs(d) for d in signed]
        print(f"| {n} | {p95(err):.1f} | {100 * p95(err) / fs:.2f} | {sum(err) / len(err):.1f} | {p95(diff):.2f} | "
              f"{max(diff):.2f} | {sum(signed) / len(signed):+.2f} |")


if __name__ == "__main__":
    main(sys.argv)
