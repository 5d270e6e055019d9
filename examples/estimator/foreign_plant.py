#!/usr/bin/env python3
"""A second wheel-loader plant, written apart from simulation/, to judge the estimator on logs it was not fitted to.

It reads only the machine file (TOML: [joints], [bodies.*], [payload], [cylinders.*]) and writes the
log layout `zbar estimate` and `zbar train` read (README "The virtual loader"). No code of simulation/
was read or reused; its models are deliberately different from the virtual loader's:

Kinematics: the Z-bar assembled in closed form from the two cylinder lengths by three circle
intersections (boom about A from |AD| and the boom cylinder B-D; bell crank about E from |EH| and the
bucket cylinder C-H; bucket about F from |FI| and the link |GI|), each keeping the reference pose's
branch. Body-fixed points (bores, centres of gravity, the payload cg) are carried by rigid rotation.

Motion, prescribed (this is a plant, not a solver): the cylinder lengths follow cosine-blended moves
between per-segment targets (raise, lower, curl, dump, holds) at a random speed per move, the machine's
fore-aft speed cosine-blended between segment targets at a bounded acceleration. The front frame heaves
and pitches on a road of 12 cosines (wavelengths 1.5 to 25 m, amplitude 0.25 % of the wavelength^0.8 m,
random phases per seed) seen by two axles 3.3 m apart, through a second-order tyre response (heave
2.5 Hz, damping 0.25; pitch 2.0 Hz, damping 0.2), with a dive of 0.004 rad per m/s^2 of braking.

Inverse dynamics by virtual work: each body's cg position in the world, its second time difference on a
1 kHz grid (central), the partial derivatives of every cg and body angle along each cylinder (central
differences of the closed-form assembly, 0.01 mm), so the boom cylinders' force is
sum_i m_i (a_i + g y) . dr_i/dL_boom + I_i phi_i'' dphi_i/dL_boom with the bucket cylinder held, and
the bucket cylinder's likewise. The payload is a point mass at the machine file's payload cg (on the
bucket). Body inertias, which the machine file does not give: a plate of the body's extent l by 0.35 l,
I = m (l^2 + (0.35 l)^2) / 12.

Friction (the plant's own, not the virtual loader's): a Dahl-type presliding state per cylinder,
z -> F_c(v) sgn(v) over 0.2 mm of travel (so a stopped cylinder keeps the friction it stopped with),
F_c = (1200 N + 1.5 % of the cylinder's load) x (1 + 0.4 exp(-(v / 8 mm/s)^2)) x a factor drawn per run
in [0.8, 1.2], plus 3000 N s/m viscous, per cylinder. Rod-side pressure: 0.3 MPa tank back-pressure, up
to +1.5 MPa while retracting (meter-in) and +0.8 MPa while extending (meter-out); head pressure from the
force balance (at least 0.2 MPa, the rod side then taking the load).

Sensors: pressure transducers with a gain 1 + N(0, 0.4 %) and an offset N(0, 40 kPa) per channel drawn
per seed, white noise 25 kPa at 1 kHz, two first-order anti-alias stages at 4 Hz, 14 bits over 0 to 60
MPa; stroke sensors with white noise 0.05 % and 12 bits over the stroke, same filter; the accelerometer
on the frame at (-500, -800) mm, specific force in frame axes, gain 1 + N(0, 0.5 %), offset N(0, 0.03
m/s^2) per axis, noise 0.08 m/s^2, same filter, 16 bits over +-4 g. Sampled every --dt s (default 0.01);
--jitter-ms J samples each row J * U(-1, 1) ms off its slot and logs that time. --ideal turns friction,
offsets, gains and noise off (the filters and quantisation stay); with it --no-accel makes the road level: no
pitch or heave (the machine still speeds up and slows down, the linkage still moves), so a parked row
of an --ideal --no-accel run is exactly static.

Scenarios (--scenario): transport, transport-raise-lower, truck-loading, parked-raise-lower, and tare (20 s
parked on level ground, boom held at 15 %: the transducers are drawn from the seed alone, so a tare run of
a seed has the same transducers as every other run of that seed); the timing, speeds, heights (the
carry height too, unless --carry-pct) and move speeds are drawn per seed. --payload-after KG --change-at S
changes the load; truck-loading empties the bucket half-way through each dump and fills it again half-way
through the next fill (without --change-at; with it, that change is the only one). Same seed, same bytes.

    python3 examples/estimator/foreign_plant.py --scenario transport-raise-lower --payload 3000 --seed 1 --out f.csv
"""
import argparse
import math
import os
import sys
import tomllib

import numpy as np

G = 9.80665


def fail(message):
    """Bad input: the message on stderr, exit 2 (the project's convention)."""
    print(f"foreign_plant.py: {message}", file=sys.stderr)
    sys.exit(2)


FINE_DT = 0.001  # s, the plant's grid
BODIES = ("boom", "bell_crank", "bucket_link", "bucket")


def rot(pts, ang):
    """Rotates (..., 2) vectors by ang (broadcast) radians."""
    c, s = np.cos(ang), np.sin(ang)
    return np.stack([c * pts[..., 0] - s * pts[..., 1], s * pts[..., 0] + c * pts[..., 1]], axis=-1)


def circle_meet(c1, r1, c2, r2, side):
    """The intersection of circles (c1, r1) and (c2, r2) on the given side (+1/-1) of c1->c2; NaN if none."""
    d = c2 - c1
    dist = np.hypot(d[..., 0], d[..., 1])
    a = (r1 ** 2 - r2 ** 2 + dist ** 2) / (2 * dist)
    h = np.sqrt(r1 ** 2 - a ** 2)  # NaN where the circles do not meet: the pose does not assemble
    u = d / dist[..., None]
    n = np.stack([-u[..., 1], u[..., 0]], axis=-1)
    return c1 + a[..., None] * u + side * h[..., None] * n


def side_of(c1, c2, p):
    d, q = c2 - c1, p - c1
    return np.sign(d[0] * q[1] - d[1] * q[0])


class Machine:
    def __init__(self, path):
        try:
            with open(path, "rb") as f:
                m = tomllib.load(f)
            self._read(m)
        except (OSError, tomllib.TOMLDecodeError) as e:
            fail(f"{path}: {e}")
        except KeyError as e:
            fail(f"{path}: missing field {e}")

    def _read(self, m):
        self.name = m["machine"]["name"]
        self.fs = m["machine"]["full_scale_payload_kg"]
        j = {k: np.array(v, float) for k, v in m["joints"].items()}
        self.j = j
        self.mass = {b: m["bodies"][b]["mass_kg"] for b in BODIES}
        self.cg = {b: np.array(m["bodies"][b]["cg"], float) for b in BODIES}
        self.payload_cg = np.array(m["payload"]["cg"], float)
        self.cyl = m["cylinders"]
        for c in self.cyl.values():
            c["head_mm2"] = math.pi / 4 * c["bore_mm"] ** 2
            c["rod_mm2"] = c["head_mm2"] - math.pi / 4 * c["rod_mm"] ** 2
        pts = {"boom": "ADEF", "bell_crank": "EGH", "bucket_link": "GI", "bucket": "FI"}
        self.inertia = {}
        for b, names in pts.items():
            p = [j[n] for n in names] + [self.cg[b]]
            ext = max(np.hypot(*(a - c)) for a in p for c in p)
            self.inertia[b] = self.mass[b] * ((ext / 1000) ** 2 + (0.35 * ext / 1000) ** 2) / 12
        self.r_ad, self.r_eh = np.hypot(*(j["D"] - j["A"])), np.hypot(*(j["H"] - j["E"]))
        self.r_fi, self.r_gi = np.hypot(*(j["I"] - j["F"])), np.hypot(*(j["I"] - j["G"]))
        self.side_d = side_of(j["A"], j["B"], j["D"])
        self.side_h = side_of(j["E"], j["C"], j["H"])
        self.side_i = side_of(j["F"], j["G"], j["I"])

    def assemble(self, l1, l2):
        """Frame-axes cg positions (mm) of the bodies and the payload, and body angles (rad), for arrays l1, l2."""
        j = self.j
        sh = np.shape(l1)
        A, B, C = (np.broadcast_to(j[k], sh + (2,)) for k in "ABC")
        D = circle_meet(A, self.r_ad, B, np.asarray(l1), self.side_d)
        ang_b = np.arctan2(D[..., 1] - A[..., 1], D[..., 0] - A[..., 0]) - math.atan2(*(j["D"] - j["A"])[::-1])
        on_boom = lambda p: A + rot(np.broadcast_to(p - j["A"], sh + (2,)), ang_b)  # noqa: E731
        E, F = on_boom(j["E"]), on_boom(j["F"])
        H = circle_meet(E, self.r_eh, C, np.asarray(l2), self.side_h)
        ang_c = np.arctan2(H[..., 1] - E[..., 1], H[..., 0] - E[..., 0]) - math.atan2(*(j["H"] - j["E"])[::-1])
        Gp = E + rot(np.broadcast_to(j["G"] - j["E"], sh + (2,)), ang_c)
        I = circle_meet(F, self.r_fi, Gp, self.r_gi, self.side_i)
        ang_k = np.arctan2(I[..., 1] - F[..., 1], I[..., 0] - F[..., 0]) - math.atan2(*(j["I"] - j["F"])[::-1])
        ang_l = np.arctan2(I[..., 1] - Gp[..., 1], I[..., 0] - Gp[..., 0]) - math.atan2(*(j["I"] - j["G"])[::-1])
        cg = {
            "boom": on_boom(self.cg["boom"]),
            "bell_crank": E + rot(np.broadcast_to(self.cg["bell_crank"] - j["E"], sh + (2,)), ang_c),
            "bucket_link": Gp + rot(np.broadcast_to(self.cg["bucket_link"] - j["G"], sh + (2,)), ang_l),
            "bucket": F + rot(np.broadcast_to(self.cg["bucket"] - j["F"], sh + (2,)), ang_k),
            "payload": F + rot(np.broadcast_to(self.payload_cg - j["F"], sh + (2,)), ang_k),
        }
        ang = {"boom": ang_b, "bell_crank": ang_c, "bucket_link": ang_l, "bucket": ang_k}
        return cg, ang

    def cylinder_forces(self, t, l1, l2, pitch, origin, payload_kg):
        """Boom (all cylinders) and bucket cylinder forces, N, by virtual work, on the fine grid.

        origin: (n, 2) world position of the frame's origin, m; pitch: (n,) rad (nose up positive)."""
        cg, ang = self.assemble(l1, l2)
        h = 0.01
        parts = []
        for dl1, dl2 in ((h, 0), (0, h)):
            cp, ap = self.assemble(l1 + dl1, l2 + dl2)
            cm, am = self.assemble(l1 - dl1, l2 - dl2)
            parts.append(({k: (cp[k] - cm[k]) / (2 * h) for k in cp}, {k: (ap[k] - am[k]) / (2 * h) for k in ap}))
        masses = dict(self.mass, payload=payload_kg)
        forces = []
        for dr, dang in parts:
            f = np.zeros_like(t)
            for k, m in masses.items():
                world = origin + rot(cg[k] / 1000.0, pitch)
                acc = np.gradient(np.gradient(world, FINE_DT, axis=0), FINE_DT, axis=0)
                acc[:, 1] += G
                f += m * np.sum(acc * rot(dr[k], pitch), axis=1)
                if k in self.inertia:
                    alpha = np.gradient(np.gradient(ang[k] + pitch, FINE_DT), FINE_DT)
                    f += self.inertia[k] * alpha * dang[k] * 1000.0
            forces.append(f)
        return forces[0], forces[1], cg, ang


def blend(t, knots):
    """A cosine-blended path through knots [(t_start, t_end, value_from, value_to)], constant between moves."""
    y = np.full_like(t, knots[0][2])
    for t0, t1, v0, v1 in knots:
        s = np.clip((t - t0) / max(t1 - t0, 1e-9), 0.0, 1.0)
        y = np.where(t >= t0, v0 + (v1 - v0) * 0.5 * (1 - np.cos(math.pi * s)), y)
    return y


def scenario_segments(name, rng, carry_pct=None):
    """[(duration_s, speed_mps, boom_frac or None, bucket_frac or None[, tag])] drawn for the scenario."""
    u = rng.uniform
    carry, curl = u(0.10, 0.22), u(0.55, 0.7)
    if carry_pct is not None:  # drawn all the same, so that the rest of the run is the seed's
        carry = carry_pct / 100
    if name == "transport":
        v = u(2.5, 4.5)
        segs = [(u(2, 4), 0.0, carry, curl), (u(5, 8), v, None, None)]
        for _ in range(4):
            segs += [(u(8, 15), u(0.7, 1.0) * v, None, None), (u(4, 8), u(0.4, 0.8) * v, None, None)]
        segs += [(u(5, 8), 0.0, None, None), (u(4, 6), 0.0, None, None)]
    elif name == "transport-raise-lower":
        v = u(2.5, 4.5)
        segs = [(u(2, 4), 0.0, carry, curl), (u(5, 8), v, None, None)]
        for _ in range(4):
            segs += [(u(6, 9), v, u(0.55, 0.9), None), (u(3, 6), v, None, None),
                     (u(5, 8), v * u(0.7, 1.0), carry, None), (u(3, 6), v, None, None)]
        segs += [(u(5, 8), 0.0, None, None), (u(4, 6), 0.0, None, None)]
    elif name == "truck-loading":
        segs = [(u(2, 4), 0.0, 0.05, 0.35)]
        for _ in range(2):
            segs += [(u(3, 5), 1.0, None, u(0.6, 0.75), "fill"),  # fill: curl while pushing in
                     (u(3, 5), -u(1.5, 2.5), carry, None),         # reverse
                     (u(6, 9), u(2.0, 3.0), u(0.8, 0.92), None),  # travel raising
                     (u(2, 4), 0.0, None, None),                   # stop at the truck
                     (u(3, 4), 0.0, None, u(0.1, 0.2), "dump"),    # dump
                     (u(4, 6), -u(1.5, 2.5), 0.05, 0.35),          # reverse lowering
                     (u(3, 5), 0.0, None, None)]
    elif name == "parked-raise-lower":
        segs = [(u(3, 5), 0.0, carry, curl)]
        for speed in (0.4, 0.7, 1.0):
            segs += [(u(6, 9), 0.0, u(0.6, 0.9), None), (u(5, 7), 0.0, None, None),
                     (u(6, 9), 0.0, carry, None), (u(5, 7), 0.0, None, None)]
    elif name == "tare":  # the operator's tare: parked on level ground, bucket empty, boom held
        segs = [(20.0, 0.0, 0.15, 0.45)]
    else:
        fail(f"--scenario: '{name}' is not one of transport, transport-raise-lower, truck-loading, "
             "parked-raise-lower, tare")
    return segs


def build_motion(m, segs, rng):
    """Fine-grid time and prescribed paths: boom and bucket lengths (mm), speed (m/s), distance (m), and the
    [(time, tag)] of the tagged segments' bucket moves' mid-points (fill, dump)."""
    events = []
    knots = {"boom": [], "bucket": [], "v": []}
    t = 0.0
    cur = {"boom": None, "bucket": None, "v": 0.0}
    cyl_max = {"boom": rng.uniform(70, 130), "bucket": rng.uniform(60, 110)}  # mm/s peak per run
    for seg in segs:
        dur, v, boom, bucket = seg[:4]
        for key, frac in (("boom", boom), ("bucket", bucket)):
            if frac is None:
                continue
            c = m.cyl[key]
            target = c["retracted_mm"] + frac * c["stroke_mm"]
            if cur[key] is None:
                knots[key].append((0.0, 0.0, target, target))
            else:
                move = max(0.5, math.pi / 2 * abs(target - cur[key]) / (cyl_max[key] * rng.uniform(0.6, 1.0)))
                knots[key].append((t, t + move, cur[key], target))
                dur = max(dur, move + 0.5)
                if key == "bucket" and len(seg) > 4:
                    events.append((t + move / 2, seg[4]))
            cur[key] = target
        ramp = max(0.6, math.pi / 2 * abs(v - cur["v"]) / 1.2)  # peak 1.2 m/s^2
        knots["v"].append((t, t + ramp, cur["v"], v))
        dur = max(dur, ramp + 0.3)
        cur["v"] = v
        t += dur
    tf = np.arange(0.0, t + 1e-9, FINE_DT)
    l1, l2 = blend(tf, knots["boom"]), blend(tf, knots["bucket"])
    speed = blend(tf, knots["v"])
    dist = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * FINE_DT)])
    return tf, l1, l2, speed, dist, events


def second_order_response(x, freq_hz, zeta):
    """Causal response of a unit-gain second-order system to x on the fine grid (convolution with its impulse
    response)."""
    w = 2 * math.pi * freq_hz
    wd = w * math.sqrt(1 - zeta ** 2)
    tt = np.arange(0.0, 8.0 / (zeta * w), FINE_DT)
    h = w ** 2 / wd * np.exp(-zeta * w * tt) * np.sin(wd * tt) * FINE_DT
    pad = np.concatenate([np.full(len(tt), x[0]), x])  # at rest on x[0] before the run
    return np.convolve(pad, h)[len(tt):len(tt) + len(x)] / h.sum()


def first_order_stages(x, cutoff_hz, stages):
    """`stages` first-order low-pass stages (impulse invariant) on the fine grid, started at rest on x[0]."""
    a = 1 - math.exp(-2 * math.pi * cutoff_hz * FINE_DT)
    tt = np.arange(0, int(12 / (2 * math.pi * cutoff_hz) / FINE_DT))
    h = a * (1 - a) ** tt
    y = x
    for _ in range(stages):
        pad = np.concatenate([np.full(len(h), y[0]), y])
        y = np.convolve(pad, h)[len(h):len(h) + len(y)] / h.sum()
    return y


def dahl_friction(x_mm, load_n, rng_scale):
    """Per-step friction (N) of a cylinder at positions x_mm (fine grid), opposing motion, Dahl presliding."""
    v = np.gradient(x_mm, FINE_DT) / 1000.0  # m/s
    fc = (1200.0 + 0.015 * np.abs(load_n)) * (1 + 0.4 * np.exp(-(v / 0.008) ** 2)) * rng_scale
    dx = np.abs(np.diff(x_mm, prepend=x_mm[0]))
    z = np.empty_like(x_mm)
    zk = 0.0
    sv = np.sign(v)
    decay = np.exp(-dx / 0.2)  # presliding over 0.2 mm of travel
    for k in range(len(x_mm)):
        target = fc[k] * sv[k]
        if sv[k] != 0.0:
            zk = target + (zk - target) * decay[k]
        z[k] = zk
    return z + 3000.0 * v


def chamber_pressures(force_n, vel_mps, cyl):
    """Head and rod pressures (MPa) of one cylinder carrying force_n (N), from the rod-side model."""
    p_rod = 0.3 + 1.5 * np.clip(-vel_mps / 0.02, 0, 1) + 0.8 * np.clip(vel_mps / 0.05, 0, 1)
    p_head = (force_n + p_rod * cyl["rod_mm2"]) / cyl["head_mm2"]
    low = p_head < 0.2
    p_head = np.where(low, 0.2, p_head)
    p_rod = np.where(low, (0.2 * cyl["head_mm2"] - force_n) / cyl["rod_mm2"], p_rod)
    return p_head, p_rod


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--machine", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir,
                                                      "machines", "zbar-15t.toml"))
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--payload", type=float, required=True)
    ap.add_argument("--payload-after", type=float, default=None)
    ap.add_argument("--change-at", type=float, default=None)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--dt", type=float, default=0.01, help="sample period, s")
    ap.add_argument("--jitter-ms", type=float, default=0.0)
    ap.add_argument("--ideal", action="store_true", help="no friction, no sensor offsets, gains or noise")
    ap.add_argument("--no-accel", action="store_true", help="with --ideal: a flat road and level frame")
    ap.add_argument("--carry-pct", type=float, default=None,
                    help="the boom's carry height, %% of stroke, instead of one drawn per seed in 10 to 22 %%")
    ap.add_argument("--print-events", action="store_true",
                    help="print the fill and dump mid-points (s) of truck-loading, one 'TAG TIME' a line")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    if not (0.001 <= a.dt <= 0.1):
        fail(f"--dt: {a.dt} must lie in [0.001, 0.1] s")
    if a.jitter_ms < 0 or a.jitter_ms >= 500 * a.dt:
        fail(f"--jitter-ms: {a.jitter_ms} must lie in [0, dt/2)")
    if a.payload < 0 or (a.payload_after is not None and a.payload_after < 0):
        fail("--payload, --payload-after: a payload is a mass, kg >= 0")
    if (a.payload_after is None) != (a.change_at is None):
        fail("--payload-after and --change-at go together")
    m = Machine(a.machine)
    rng = np.random.default_rng(a.seed)
    if a.carry_pct is not None and not (5 <= a.carry_pct <= 50):
        fail(f"--carry-pct: {a.carry_pct} must lie in [5, 50]")
    segs = scenario_segments(a.scenario, rng, a.carry_pct)
    tf, l1, l2, speed, dist, events = build_motion(m, segs, rng)
    n = len(tf)
    if a.print_events:
        for t_event, tag in events:
            print(f"{tag} {t_event:.3f}")
    payload = np.full(n, a.payload)
    # truck-loading: the bucket is emptied half-way through each dump and filled again half-way through
    # the next fill (it starts full: the first fill tops up a loaded bucket).
    for t_event, tag in events if a.change_at is None else []:
        if tag == "dump":
            payload[tf >= t_event] = 0.0
        elif tag == "fill" and t_event > events[0][0]:
            payload[tf >= t_event] = a.payload
    if a.change_at is not None:
        payload[tf >= a.change_at] = a.payload_after

    # The road under the two axles, the tyres' response, and the frame's origin (A) in the world.
    lam = np.exp(rng.uniform(math.log(1.5), math.log(25.0), 12))
    amp, phase = 0.0025 * lam ** 0.8, rng.uniform(0, 2 * math.pi, 12)
    road = lambda s: np.sum(amp * np.cos(2 * math.pi * s[:, None] / lam + phase), axis=1)  # noqa: E731
    front, rear = road(dist + 1.0), road(dist - 2.3)
    accel_x = np.gradient(speed, FINE_DT)
    if (a.ideal and a.no_accel) or a.scenario == "tare":
        pitch, heave = np.zeros(n), np.zeros(n)
    else:
        # Pitch is positive nose-up (x forward, y up, counter-clockwise): braking (accel_x < 0) dives the nose.
        pitch = second_order_response(np.arctan((front - rear) / 3.3) + 0.004 * accel_x, 2.0, 0.2)
        heave = second_order_response(0.5 * (front + rear), 2.5, 0.25)
    origin = np.stack([dist, 1.6 + heave], axis=1)

    # Payload changes are steps: the force balance below takes the payload of each instant.
    f_boom, f_bucket, cg, _ = m.cylinder_forces(tf, l1, l2, pitch, origin, payload)
    if not np.all(np.isfinite(f_boom)) or not np.all(np.isfinite(f_bucket)):
        bad = tf[~np.isfinite(f_boom + f_bucket)][0]
        print(f"foreign_plant.py: the linkage does not assemble at t = {bad:.3f} s", file=sys.stderr)
        sys.exit(3)  # as zbar simulate-run: the run left the assembly range
    v1, v2 = np.gradient(l1, FINE_DT) / 1000, np.gradient(l2, FINE_DT) / 1000
    cb, ck = m.cyl["boom"], m.cyl["bucket"]
    if not a.ideal:
        f_boom = f_boom + cb["count"] * dahl_friction(l1, f_boom / cb["count"], rng.uniform(0.8, 1.2))
        f_bucket = f_bucket + ck["count"] * dahl_friction(l2, f_bucket / ck["count"], rng.uniform(0.8, 1.2))
    bh, br = chamber_pressures(f_boom / cb["count"], v1, cb)
    kh, kr = chamber_pressures(f_bucket / ck["count"], v2, ck)

    # The accelerometer: the specific force at its mounting point, in frame axes.
    mount = origin + rot(np.array([-0.5, -0.8]), pitch)
    f_world = np.gradient(np.gradient(mount, FINE_DT, axis=0), FINE_DT, axis=0)
    f_world[:, 1] += G
    f_frame = rot(f_world, -pitch)

    srng = np.random.default_rng([a.seed, 7])
    clean = a.ideal

    def sense(x, noise, gain_sd, offset_sd, lo, hi, bits):
        gain = 1.0 if clean else 1 + srng.normal(0, gain_sd)
        off = 0.0 if clean else srng.normal(0, offset_sd)
        y = gain * x + off + (0.0 if clean else srng.normal(0, noise, len(x)))
        y = first_order_stages(y, 4.0, 2)
        step = (hi - lo) / 2 ** bits
        return np.clip(lo + np.round((y - lo) / step) * step, lo, hi)

    rows = int(math.floor(tf[-1] / a.dt)) - 1
    ts = np.arange(rows) * a.dt + (rng.uniform(-1, 1, rows) * a.jitter_ms / 1000 if a.jitter_ms else 0.0)
    ts = np.clip(ts, 0, tf[-1])
    at = lambda x: np.interp(ts, tf, x)  # noqa: E731
    kpa = lambda p: sense(p, 0.025, 0.004, 0.040, 0, 60, 14) * 1000  # noqa: E731
    pct = lambda L, c: 100 * (sense(L, 0.0005 * c["stroke_mm"], 0, 0, c["retracted_mm"],  # noqa: E731
                                    c["retracted_mm"] + c["stroke_mm"], 12) - c["retracted_mm"]) / c["stroke_mm"]
    acc = lambda x: sense(x, 0.08, 0.005, 0.03, -4 * G, 4 * G, 16)  # noqa: E731
    cols = {
        "time_s": ts,
        "boom_rod_kPa": at(kpa(br)), "boom_head_kPa": at(kpa(bh)), "boom_pos_pct": at(pct(l1, cb)),
        "bucket_rod_kPa": at(kpa(kr)), "bucket_head_kPa": at(kpa(kh)), "bucket_pos_pct": at(pct(l2, ck)),
        "accel_x_mps2": at(acc(f_frame[:, 0])), "accel_y_mps2": at(acc(f_frame[:, 1])),
        "true_payload_kg": payload[np.clip(np.searchsorted(tf, ts, side="right") - 1, 0, n - 1)],
        "true_boom_cyl_mm": at(l1), "true_bucket_cyl_mm": at(l2), "true_ground_speed_mps": at(speed),
        "true_boom_head_kPa": at(bh * 1000), "true_boom_rod_kPa": at(br * 1000),
        "true_bucket_head_kPa": at(kh * 1000), "true_bucket_rod_kPa": at(kr * 1000),
        "true_accel_x_mps2": at(f_frame[:, 0]), "true_accel_y_mps2": at(f_frame[:, 1]),
        "true_pitch_deg": at(np.degrees(pitch)), "true_boom_vel_mmps": at(v1 * 1000),
        "true_bucket_vel_mmps": at(v2 * 1000),
    }
    cols["true_still"] = ((np.abs(cols["true_ground_speed_mps"]) < 0.01) & (np.abs(cols["true_boom_vel_mmps"]) < 1)
                          & (np.abs(cols["true_bucket_vel_mmps"]) < 1)).astype(float)
    for k, v in cols.items():
        if not np.all(np.isfinite(v)):
            sys.exit(f"internal error: column {k} is not finite")
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        f.write(",".join(cols) + "\n")
        data = np.stack(list(cols.values()), axis=1)
        fmt = ["%.4f"] + ["%.6g"] * (len(cols) - 1)
        np.savetxt(f, data, fmt=fmt, delimiter=",")
    os.replace(tmp, a.out)


if __name__ == "__main__":
    main()
