#!/usr/bin/env python3
"""The calibration acceptance run over many seeds, end to end through the zbar command:
simulate measurements of a machine perturbed K times beyond its tolerance, calibrate, and
compare every link length and sensor offset with the truth.

  examples/calibration/coverage.py build/cli/zbar [--seeds 50] [--scale 3] [--poses 12]
      [--kinds point] [--offsets 2.5,-1.5] [extra calibrate options after --]

Prints per length: the largest |error|/std over the seeds, the RMS error, the mean reported
std and their ratio (1 = the reported sigma is the error actually seen), and the residual
RMS after calibration. Errors beyond 3 std are counted against the number a normal error
would give (0.27 %). Exits 1 if any ratio is outside [0.5, 2] or the count of errors beyond
3 std is more than twice the normal expectation plus 3."""
import argparse, json, math, os, subprocess, sys, tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare import true_lengths  # noqa: E402
import tomllib  # noqa: E402

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("zbar")
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--scale", type=float, default=3.0)
    ap.add_argument("--poses", type=int, default=12)
    ap.add_argument("--kinds", default="point")
    ap.add_argument("--offsets", default="2.5,-1.5")
    ap.add_argument("--noise-mm", default="0.02")
    ap.add_argument("--planned", action="store_true", help="measure at the D-optimal poses")
    ap.add_argument("extra", nargs="*")
    a = ap.parse_args()
    offsets = [float(x) for x in a.offsets.split(",")]
    errors, stds, rms, z_max, unid, tol, scales = {}, {}, [], {}, {}, {}, []
    beyond3 = 0
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(1, a.seeds + 1):
            csv, truth, out, rep = (os.path.join(tmp, f) for f in ("m.csv", "t.toml", "a.toml", "r.json"))
            subprocess.run([a.zbar, "simulate-measurements", "--perturb-seed", str(seed), "--perturb-scale",
                            str(a.scale), "--poses", str(a.poses), "--kinds", a.kinds, "--offsets", a.offsets,
                            "--noise-mm", a.noise_mm, "--out", csv, "--truth", truth]
                           + (["--planned"] if a.planned else []),
                           check=True, stdout=subprocess.DEVNULL)
            subprocess.run([a.zbar, "calibrate", csv, "--out", out, "--json", rep] + a.extra, check=True,
                           stdout=subprocess.DEVNULL)
            r = json.load(open(rep))
            t = true_lengths(tomllib.load(open(truth, "rb")))
            items = {k: (v["estimate"] - t[k], v["std"]) for k, v in r["link_lengths_mm"].items()}
            for k, v in r["link_lengths_mm"].items():
                tol[k] = v["tolerance_std"]
            scales.append(r["prior_scale"]["value"])
            for name, true in zip(("boom", "bucket"), offsets):
                o = r["sensor_offsets_mm"][name]
                items["offset:" + name] = (o["estimate"] - true, o["std"])
            for k, (e, s) in items.items():
                errors.setdefault(k, []).append(e)
                stds.setdefault(k, []).append(s)
                z_max[k] = max(z_max.get(k, 0.0), abs(e) / s)
                beyond3 += abs(e) / s > 3
            for k in r["unidentifiable_lengths"]:
                unid[k] = unid.get(k, 0) + 1
            rms.append(r["residual_rms_mm"]["after"] if r["residual_rms_mm"] else r["residual_rms"]["after"])
    ok = True
    print(f"{a.seeds} seeds, {a.poses} {'planned' if a.planned else 'random'} poses of {a.kinds}, machine {a.scale}x beyond tolerance, offsets {a.offsets}")
    print(f"{'quantity':18s} {'max|z|':>7s} {'rms err mm':>11s} {'mean std mm':>12s} {'ratio':>6s}"
          f" {'tolerance std mm':>17s} {'std/tolerance':>14s}")
    for k in errors:
        e, s = errors[k], stds[k]
        rms_err = math.sqrt(sum(x * x for x in e) / len(e))
        mean_std = sum(s) / len(s)
        ratio = rms_err / mean_std
        flag = "" if 0.5 <= ratio <= 2 else "  <-- sigma off by more than a factor 2"
        ok = ok and not flag
        gain = f"{tol[k]:17.4f} {mean_std / tol[k]:14.3f}" if k in tol else f"{'':17s} {'':14s}"
        print(f"{k:18s} {z_max[k]:7.2f} {rms_err:11.4f} {mean_std:12.4f} {ratio:6.2f} {gain}{flag}")
    n = sum(len(e) for e in errors.values())
    expected = 0.0027 * n
    print(f"errors beyond 3 std: {beyond3} of {n} (a normal error gives {expected:.1f})")
    ok = ok and beyond3 <= 2 * expected + 3
    print(f"prior scale used: mean {sum(scales) / len(scales):.3f}, range {min(scales):.3f}..{max(scales):.3f}")
    print(f"residual RMS after: mean {sum(rms) / len(rms):.4f}, max {max(rms):.4f}")
    if unid:
        print("reported unidentifiable (seeds):", ", ".join(f"{k} ({n})" for k, n in unid.items()))
    return 0 if ok else 1

if __name__ == "__main__":
    sys.exit(main())
