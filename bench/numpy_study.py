#!/usr/bin/env python3
"""A straightforward vectorised NumPy tolerance study of the same Z-bar, for comparison.

Bore model (14 bores, each N(0, sigma^2 I) with sigma = r / sqrt(-2 ln(1 - containment))),
N samples posed at an R x C grid of cylinder lengths (both strokes, ends included), the
lift capacity at each pose from the vertical rates of every CG with respect to the boom
cylinder (virtual work), then per pose the mean and std of every joint and of the lift
capacity. Arrays over all samples at once, one pose at a time: what a NumPy user writes.

    python3 bench/numpy_study.py --samples 100000 --grid 3x3            # the NumPy study alone
    python3 bench/numpy_study.py --compare build/cli/zbar --samples 100000 --grid 3x3
        # both as whole processes, one after the other, and the wall-time ratio
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
MACHINE = os.path.join(HERE, "..", "examples", "machines", "zbar-15t.toml")
G = 9.80665


def load_machine(path):
    import tomllib
    with open(path, "rb") as f:
        return tomllib.load(f)


def numpy_study(samples, rows, cols, seed):
    import numpy as np
    m = load_machine(MACHINE)
    J = {k: np.array(v, dtype=float) for k, v in m["joints"].items()}
    tol = m["tolerance"]
    sigma = tol["radius_mm"] / math.sqrt(-2.0 * math.log(1.0 - tol["containment"]))
    bores = ["FrameA", "FrameB", "FrameC", "BoomA", "BoomD", "BoomE", "BoomF", "BellCrankE", "BellCrankG",
             "BellCrankH", "BucketLinkG", "BucketLinkI", "BucketF", "BucketI"]
    rng = np.random.default_rng(seed)
    dev = rng.normal(0.0, sigma, size=(len(bores), 2, samples))
    b = {name: J[name[-1]][:, None] + dev[k] for k, name in enumerate(bores)}
    bodies = m["bodies"]
    cg = {k: np.array(v["cg"], dtype=float)[:, None] for k, v in bodies.items()}
    mass = {k: v["mass_kg"] for k, v in bodies.items()}
    payload_cg = np.array(m["payload"]["cg"], dtype=float)[:, None]
    boom_cyl, bucket_cyl = m["cylinders"]["boom"], m["cylinders"]["bucket"]
    max_force = boom_cyl["count"] * math.pi / 4.0 * boom_cyl["bore_mm"] ** 2 * boom_cyl["relief_MPa"]

    def local(pivot, driven, points):  # body frame: origin at the pivot, x towards the driven bore
        d = driven - pivot
        length = np.hypot(d[0], d[1])
        u = d / length
        out = [np.stack([(p - pivot)[0] * u[0] + (p - pivot)[1] * u[1],
                         u[0] * (p - pivot)[1] - u[1] * (p - pivot)[0]]) for p in points]
        return length, out

    boom_len, (boom_E, boom_F, boom_cg) = local(b["BoomA"], b["BoomD"], [b["BoomE"], b["BoomF"], cg["boom"]])
    bc_len, (bc_G, bc_cg) = local(b["BellCrankE"], b["BellCrankH"], [b["BellCrankG"], cg["bell_crank"]])
    bk_len, (bk_cg, bk_pay) = local(b["BucketF"], b["BucketI"], [cg["bucket"], payload_cg])
    ln_len, (ln_cg,) = local(b["BucketLinkG"], b["BucketLinkI"], [cg["bucket_link"]])

    def branch(p1, p2, x):
        return 1.0 if (p2[0] - p1[0]) * (x[1] - p1[1]) - (p2[1] - p1[1]) * (x[0] - p1[0]) > 0 else -1.0

    br_boom, br_bc, br_bk = branch(J["A"], J["B"], J["D"]), branch(J["E"], J["C"], J["H"]), branch(J["F"], J["G"], J["I"])

    def dyad(p1, r1, p2, r2, s):
        d = p2 - p1
        dd = d[0] ** 2 + d[1] ** 2
        a = 0.5 * (r1 * r1 - r2 * r2 + dd)
        h2 = r1 * r1 * dd - a * a
        ok = (dd > 0) & (h2 > 0)
        h = np.sqrt(np.where(ok, h2, 1.0))
        return np.stack([p1[0] + d[0] * a / dd - d[1] * s * h / dd, p1[1] + d[1] * a / dd + d[0] * s * h / dd]), ok

    def place(o, u, l):
        return np.stack([o[0] + u[0] * l[0] - u[1] * l[1], o[1] + u[1] * l[0] + u[0] * l[1]])

    def perp(v):
        return np.stack([-v[1], v[0]])

    def dot(a, c):
        return a[0] * c[0] + a[1] * c[1]

    A, B, C = b["FrameA"], b["FrameB"], b["FrameC"]
    results = []
    for r in range(rows):
        for c in range(cols):
            Lb = boom_cyl["retracted_mm"] + (boom_cyl["stroke_mm"] * r / (rows - 1) if rows > 1 else 0.5 * boom_cyl["stroke_mm"])
            Lk = bucket_cyl["retracted_mm"] + (bucket_cyl["stroke_mm"] * c / (cols - 1) if cols > 1 else 0.5 * bucket_cyl["stroke_mm"])
            D, ok1 = dyad(A, boom_len, B, Lb, br_boom)
            u = (D - A) / boom_len
            E, F, cgb = place(A, u, boom_E), place(A, u, boom_F), place(A, u, boom_cg)
            H, ok2 = dyad(E, bc_len, C, Lk, br_bc)
            u = (H - E) / bc_len
            Gp, cgc = place(E, u, bc_G), place(E, u, bc_cg)
            I, ok3 = dyad(F, bk_len, Gp, ln_len, br_bk)
            u = (I - F) / bk_len
            cgk, pay = place(F, u, bk_cg), place(F, u, bk_pay)
            u = (I - Gp) / ln_len
            cgl = place(Gp, u, ln_cg)
            ok = ok1 & ok2 & ok3
            # Rates with respect to the boom cylinder, the bucket cylinder held.
            w_boom = Lb / ((D - A)[0] * (D - B)[1] - (D - A)[1] * (D - B)[0])
            vE, vF = perp(E - A) * w_boom, perp(F - A) * w_boom
            w_bc = -dot(H - C, vE) / dot(H - C, perp(H - E))
            vG = vE + perp(Gp - E) * w_bc
            w_bk = -dot(I - Gp, vF - vG) / dot(I - Gp, perp(I - F))
            vI = vF + perp(I - F) * w_bk
            w_ln = dot(perp(I - Gp), vI - vG) / (ln_len * ln_len)
            rate = (mass["boom"] * (cgb - A)[0] * w_boom + mass["bell_crank"] * (vE[1] + (cgc - E)[0] * w_bc)
                    + mass["bucket_link"] * (vG[1] + (cgl - Gp)[0] * w_ln) + mass["bucket"] * (vF[1] + (cgk - F)[0] * w_bk))
            per_kg = (vF[1] + (pay - F)[0] * w_bk) * G
            lift = (max_force - rate * G) / per_kg
            keep = ok & (per_kg > 1e-9)
            joints = np.stack([A, B, C, D, E, F, Gp, H, I])[:, :, ok]
            results.append((Lb, Lk, ok.mean(), joints.mean(axis=2), joints.std(axis=2, ddof=1),
                            lift[keep].mean(), lift[keep].std(ddof=1)))
    return results


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=100000)
    ap.add_argument("--grid", default="3x3")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--compare", metavar="ZBAR", help="also run `ZBAR study` on the same grid and print the ratio")
    a = ap.parse_args()
    rows, cols = (int(x) for x in a.grid.split("x"))
    if not a.compare:
        t0 = time.perf_counter()
        res = numpy_study(a.samples, rows, cols, a.seed)
        for Lb, Lk, frac, mean, std, lift_mean, lift_std in res:
            print(f"{Lb:9.3f} {Lk:9.3f} assembled {frac:.4f} F std {std[5][0]:.4f} {std[5][1]:.4f} "
                  f"lift {lift_mean:.1f} +/- {lift_std:.3f} kg")
        print(f"numpy compute {time.perf_counter() - t0:.3f} s", file=sys.stderr)
        return
    with tempfile.TemporaryDirectory() as tmp:
        def run(cmd):
            # Wall time, and the CPU time (user + system) of the process: on a shared machine
            # the CPU times are the steadier comparison.
            t0, c0 = time.perf_counter(), os.times()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            c1 = os.times()
            run.cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
            return time.perf_counter() - t0
        t_zbar = run([a.compare, "study", "--samples", str(a.samples), "--grid", a.grid, "--seed", str(a.seed),
                      "--json", os.path.join(tmp, "s.json")])
        c_zbar = run.cpu
        t_numpy = run([sys.executable, os.path.abspath(__file__), "--samples", str(a.samples), "--grid", a.grid,
                       "--seed", str(a.seed)])
        c_numpy = run.cpu
    print(f"zbar study  {t_zbar:.3f} s wall, {c_zbar:.3f} s CPU (whole process: every statistic, DLM, JSON)")
    print(f"numpy study {t_numpy:.3f} s wall, {c_numpy:.3f} s CPU (whole process: poses, lift capacity, mean and std)")
    print(f"ratio numpy / zbar = {t_numpy / t_zbar:.1f} (wall), {c_numpy / c_zbar:.1f} (CPU)")


if __name__ == "__main__":
    main()
