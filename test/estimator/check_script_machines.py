#!/usr/bin/env python3
"""ctest EstimatorScripts.ProtocolRunsPerMachine: the analysis scripts' protocol runs on another machine
(examples/estimator/zbar_scripts.py protocol_runs, which error_budget.py, seed_spread.py, rest_bias.py,
bucket_hold.py, default_design.py, end_hold_check.py and truck_diagnosis.py use with --machine), and
full_scale_kg on a missing or bad machine file (exit 2 naming it).

On zbar-15t they must be the study's runs exactly (names, kg, seeds), so that README's figures from those
scripts stay valid; on the example machines every payload must be the same fraction of full scale as on
zbar-15t (to the kg's rounding) and every name must be the one protocol.py --machine gives its log
(test-truck-KG with the kg simulated), or the scripts would read logs that are not there.
"""
import contextlib
import io
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, os.pardir, os.pardir))
sys.path.insert(0, os.path.join(ROOT, "examples", "estimator"))
import zbar_scripts as zs  # noqa: E402
import seed_spread  # noqa: E402


def fail(msg):
    sys.exit(f"check_script_machines.py: {msg}")


train, held, seeds, labels = zs.protocol_runs(zs.PROTOCOL_FULL_SCALE_KG)
if train != zs.TRAIN_RUNS or [h[0] for h in held] != zs.HELD_OUT or seeds != zs.SEEDS:
    fail(f"zbar-15t's runs changed: {train} {held} {seeds}")
if zs.protocol_runs(zs.full_scale_kg(os.path.join(ROOT, "examples", "machines", "zbar-15t.toml")))[1] != held:
    fail("zbar-15t's machine file does not give the embedded machine's runs")
if seed_spread.fresh_runs(zs.PROTOCOL_FULL_SCALE_KG) != seed_spread.FRESH:
    fail("seed_spread.py's fresh runs on zbar-15t changed")
for name in ("zbar-5t", "zbar-30t"):
    fs = zs.full_scale_kg(os.path.join(ROOT, "examples", "machines", name + ".toml"))
    t, h, s, lab = zs.protocol_runs(fs)
    for (n15, _, kg15, seed15), (n, scenario, kg, seed) in zip(zs.TRAIN_RUNS, t):
        if seed != seed15 or abs(kg / fs - kg15 / zs.PROTOCOL_FULL_SCALE_KG) > 0.5 / fs:
            fail(f"{name}: {n} is {kg} kg, seed {seed}; {n15} is {kg15} kg, seed {seed15}")
        if n != f"train-{scenario}-{kg}":
            fail(f"{name}: {n} is not protocol.py's name for {scenario} at {kg} kg")
    for (n15, _, kg15, seed15, ch15), (n, scenario, kg, seed, ch) in zip(
            [(x[0], x[1], x[2], x[3], x[4]) for x in zs.protocol_runs(zs.PROTOCOL_FULL_SCALE_KG)[1]], h):
        if seed != seed15 or abs(kg / fs - kg15 / zs.PROTOCOL_FULL_SCALE_KG) > 0.5 / fs:
            fail(f"{name}: {n} is {kg} kg, seed {seed}; {n15} is {kg15} kg, seed {seed15}")
        if (ch is None) != (ch15 is None) or (ch and (ch[1] != ch15[1] or
                                                       abs(ch[0] / fs - ch15[0] / zs.PROTOCOL_FULL_SCALE_KG) > 0.5 / fs)):
            fail(f"{name}: {n}'s change of load {ch} is not {ch15}'s fraction")
        if ch is None and n != n15.rsplit("-", 1)[0] + f"-{kg}":
            fail(f"{name}: {n} is not protocol.py's name for {scenario} at {kg} kg")
        if s[n] != seed or not lab[n].endswith(str(kg) if ch is None else f"{kg}->{ch[0]}"):
            fail(f"{name}: {n}'s seed {s[n]} or label {lab[n]!r}")
    for (_, _, kg15, seed15, _, _, _), (n, _, kg, seed, _, _, label) in zip(seed_spread.FRESH, seed_spread.fresh_runs(fs)):
        if seed != seed15 or abs(kg / fs - kg15 / zs.PROTOCOL_FULL_SCALE_KG) > 0.5 / fs or \
                ("change" not in n and (str(kg) not in n or str(kg) not in label)):
            fail(f"{name}: fresh run {n} ({label}) at {kg} kg, seed {seed}")
    print(f"{name}: full scale {fs:g} kg, held-out " + ", ".join(f"{x[0]} ({x[2]} kg)" for x in h))
print("zbar-15t: the study's runs, unchanged")

# A missing or bad machine file: exit 2 naming the file (as the C++ commands do), not a traceback.
with tempfile.TemporaryDirectory() as tmp:
    bad = {"missing.toml": None, "garbage.toml": "not = toml = at all\n", "no-fs.toml": "[machine]\nname = 'x'\n",
           "text-fs.toml": "[machine]\nfull_scale_payload_kg = 'heavy'\n",
           "negative-fs.toml": "[machine]\nfull_scale_payload_kg = -5.0\n"}
    for name, body in bad.items():
        path = os.path.join(tmp, name)
        if body is not None:
            with open(path, "w") as f:
                f.write(body)
        err = io.StringIO()
        try:
            with contextlib.redirect_stderr(err):
                zs.full_scale_kg(path)
        except SystemExit as e:
            if e.code != 2 or path not in err.getvalue():
                fail(f"full_scale_kg({name}): exit {e.code}, message {err.getvalue()!r}; want exit 2 naming the file")
        else:
            fail(f"full_scale_kg({name}) accepted a bad machine file")
print("full_scale_kg: a missing or bad machine file exits 2 naming it")
