#!/usr/bin/env python3
"""A log with every transducer reading replaced by what its 12-bit code decodes to.

The same conversion as `zbar firmware-run` with `zbar export-estimator`'s default spans
(pressures -2500..37500 kPa, strokes -5..105 %, accelerations +-4 g): rounded to the nearest
code, held at 0 and 4095. `zbar estimate` on the result is the double-precision estimator on
the firmware's inputs, which separates the core's arithmetic from the input resolution.

    python3 estimator/firmware/scripts/quantize.py LOG.csv LOG-12bit.csv
"""
import csv
import sys

SPANS = {"boom_head_kPa": (-2500.0, 37500.0), "boom_rod_kPa": (-2500.0, 37500.0),
         "bucket_head_kPa": (-2500.0, 37500.0), "bucket_rod_kPa": (-2500.0, 37500.0),
         "boom_pos_pct": (-5.0, 105.0), "bucket_pos_pct": (-5.0, 105.0),
         "accel_x_mps2": (-39.2266, 39.2266), "accel_y_mps2": (-39.2266, 39.2266)}


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__)
    with open(argv[1], newline="") as f, open(argv[2] + ".tmp", "w", newline="") as g:
        r = csv.DictReader(f)
        w = csv.DictWriter(g, r.fieldnames)
        w.writeheader()
        for row in r:
            for k, (lo, hi) in SPANS.items():
                if row.get(k, "") != "":
                    code = min(max(round((float(row[k]) - lo) / (hi - lo) * 4095), 0), 4095)
                    row[k] = repr(lo + code * (hi - lo) / 4095)
            w.writerow(row)
    import os
    os.replace(argv[2] + ".tmp", argv[2])


if __name__ == "__main__":
    main(sys.argv)
