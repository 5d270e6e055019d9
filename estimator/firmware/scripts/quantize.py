#!/usr/bin/env python3
"""A log with every transducer reading replaced by what its 12-bit code decodes to.

The same conversion as `zbar firmware-run` with `zbar export-estimator`'s default spans
(pressures -2500..37500 kPa, strokes -5..105 %, accelerations +-4 g): rounded to the nearest
code, held at 0 and 4095. `zbar estimate` on the result is the double-precision estimator on
the firmware's inputs, which separates the core's arithmetic from the input resolution.

    python3 estimator/firmware/scripts/quantize.py LOG.csv LOG-12bit.csv [CHANNEL]

With CHANNEL (boom_pos_pct, ...) only that channel is replaced, the others stay as logged:
the firmware's difference from `zbar estimate` split by channel. Prints each replaced
channel's mean (decoded - logged) over the rows.
"""
import csv
import sys

SPANS = {"boom_head_kPa": (-2500.0, 37500.0), "boom_rod_kPa": (-2500.0, 37500.0),
         "bucket_head_kPa": (-2500.0, 37500.0), "bucket_rod_kPa": (-2500.0, 37500.0),
         "boom_pos_pct": (-5.0, 105.0), "bucket_pos_pct": (-5.0, 105.0),
         "accel_x_mps2": (-39.2266, 39.2266), "accel_y_mps2": (-39.2266, 39.2266)}


def main(argv):
    if len(argv) not in (3, 4):
        sys.exit(__doc__)
    spans = SPANS
    if len(argv) == 4:
        if argv[3] not in SPANS:
            print(f"quantize.py: CHANNEL '{argv[3]}': one of {', '.join(SPANS)}", file=sys.stderr)
            sys.exit(2)
        spans = {argv[3]: SPANS[argv[3]]}
    shift = {k: 0.0 for k in spans}
    rows = 0
    with open(argv[1], newline="") as f, open(argv[2] + ".tmp", "w", newline="") as g:
        r = csv.DictReader(f)
        w = csv.DictWriter(g, r.fieldnames)
        w.writeheader()
        for row in r:
            rows += 1
            for k, (lo, hi) in spans.items():
                if row.get(k, "") != "":
                    code = min(max(round((float(row[k]) - lo) / (hi - lo) * 4095), 0), 4095)
                    decoded = lo + code * (hi - lo) / 4095
                    shift[k] += decoded - float(row[k])
                    row[k] = repr(decoded)
            w.writerow(row)
    import os
    os.replace(argv[2] + ".tmp", argv[2])
    for k in spans:
        print(f"{k}: mean decoded - logged {shift[k] / max(rows, 1):+.4f}")


if __name__ == "__main__":
    main(sys.argv)
