"""Helpers shared by the estimator's example scripts (examples/estimator/*.py and
estimator/firmware/scripts/protocol_firmware.py), one copy instead of one per script.

A script imports it from its own folder, so that it runs from any folder:

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import zbar_scripts as zs
"""
import csv
import json
import os
import subprocess
import sys

# examples/runs of this checkout, found from this file's folder: the scripts' --runs default.
RUNS = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "runs"))
RUNS_HELP = "folder of the scenario files (default: examples/runs of this checkout, from any folder)"

# protocol.py's logs: the six training runs (log name, scenario, payload kg, seed) and the five held-out runs,
# with the seeds it simulates them with.
TRAIN_RUNS = [(f"train-{scenario}-{kg}", scenario, kg, 101 + 2 * i + j)
              for i, kg in enumerate((0, 3945, 5563)) for j, scenario in enumerate(("transport", "transport-raise-lower"))]
TRAIN = [name for name, _, _, _ in TRAIN_RUNS]
HELD_OUT = ["test-trl-3436", "test-trl-change", "test-truck-1500", "test-truck-3436", "test-truck-5000"]
SEEDS = {**{name: seed for name, _, _, seed in TRAIN_RUNS},
         "test-trl-3436": 201, "test-trl-change": 202, "test-truck-1500": 225, "test-truck-3436": 244,
         "test-truck-5000": 260}


# The protocol's payloads are the reference study's, in kg on its machine (zbar-15t's full scale).
PROTOCOL_FULL_SCALE_KG = 6750.0


def full_scale_kg(machine):
    """The full-scale payload of a machine file (the embedded zbar-15t's when machine is empty)."""
    if not machine:
        return PROTOCOL_FULL_SCALE_KG
    import tomllib
    # Bad input exits 2 naming the file, as the C++ commands do, not with a traceback.
    try:
        with open(machine, "rb") as f:
            value = float(tomllib.load(f)["machine"]["full_scale_payload_kg"])
    except OSError as e:
        fail_input(f"{machine}: cannot read the machine file: {e.strerror or e}")
    except tomllib.TOMLDecodeError as e:
        fail_input(f"{machine}: not a TOML machine file: {e}")
    except (KeyError, TypeError):
        fail_input(f"{machine}: no [machine] full_scale_payload_kg")
    except ValueError:
        fail_input(f"{machine}: [machine] full_scale_payload_kg is not a number")
    if not (value > 0.0 and value < float("inf")):
        fail_input(f"{machine}: [machine] full_scale_payload_kg must be a positive number of kg, not {value:g}")
    return value


def fail_input(message):
    """Bad input: the message on stderr prefixed with the script's name, exit 2 (the project's convention)."""
    print(f"{os.path.basename(sys.argv[0]) or 'zbar_scripts'}: {message}", file=sys.stderr)
    sys.exit(2)


def protocol_payload(kg, full_scale):
    """A protocol payload given in kg on the study's machine, as the same fraction of another
    machine's full scale (rounded to the kg); the study's own kg on a machine of its full scale."""
    if full_scale == PROTOCOL_FULL_SCALE_KG:
        return kg
    return int(round(kg * full_scale / PROTOCOL_FULL_SCALE_KG))


def protocol_runs(full_scale):
    """protocol.py's logs on a machine of this full scale, its payloads as the same fractions of it:
    (train, held_out, seeds, labels). train: (name, scenario, kg, seed); held_out: (name, scenario, kg,
    seed, (kg after, change at s) or None); seeds: name -> seed; labels: name -> a short label in kg.
    On a machine of the study's full scale they are TRAIN_RUNS, HELD_OUT and SEEDS, names and all."""
    kg = lambda x: protocol_payload(x, full_scale)  # noqa: E731
    train = [(f"train-{scenario}-{kg(p)}", scenario, kg(p), seed) for _, scenario, p, seed in TRAIN_RUNS]
    held = [(f"test-trl-{kg(3436)}", "transport-raise-lower", kg(3436), 201, None),
            ("test-trl-change", "transport-raise-lower", kg(5563), 202, (kg(2500), 40))]
    held += [(f"test-truck-{kg(p)}", "truck-loading", kg(p), 210 + p // 100, None) for p in (1500, 3436, 5000)]
    seeds = {name: seed for name, _, _, seed in train}
    seeds.update({h[0]: h[3] for h in held})
    labels = {h[0]: f"t-r-l {h[2]}" for h in held[:1]}
    labels[held[1][0]] = f"t-r-l {held[1][2]}->{held[1][4][0]}"
    labels.update({h[0]: f"truck {h[2]}" for h in held[2:]})
    return train, held, seeds, labels


def machine_arg(machine):
    """The `zbar` arguments naming a machine file: none for the embedded zbar-15t (machine empty)."""
    return [machine] if machine else []


MACHINE_HELP = ("machine file the protocol's logs are of (default: the embedded zbar-15t); the payloads are "
                "the study's kg as fractions of its full scale, as protocol.py --machine simulates them")


def run_process(cmd, ok=(0,)):
    """Runs cmd; exits with the command and its stderr unless its exit code is in ok; returns the CompletedProcess."""
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode not in ok:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}")
    return r


def run(cmd):
    """Runs cmd; exits with the command and its stderr unless it exits 0; returns its stdout."""
    return run_process(cmd).stdout


def p95(values):
    """Nearest-rank 95th percentile of |v|, as zbar estimate computes it; nan for no values."""
    a = sorted(abs(v) for v in values)
    if not a:
        return float("nan")
    k = max(1, -(-95 * len(a) // 100))
    return a[k - 1]


def read_csv(path):
    """The rows of a CSV file (a log or an estimate) as dicts by column name."""
    with open(path) as f:
        return list(csv.DictReader(f))


def read_json(path):
    """A JSON document."""
    with open(path) as f:
        return json.load(f)


def read_scores(summary):
    """The "scores" of a `zbar estimate --json` (or `firmware-run --scores`) summary."""
    return read_json(summary)["scores"]


def require_protocol_logs(work, names):
    """Exits unless protocol.py's logs NAME.csv are all in work; returns their paths in order."""
    paths = [os.path.join(work, n + ".csv") for n in names]
    for p in paths:
        if not os.path.exists(p):
            sys.exit(f"{p}: missing; run examples/estimator/protocol.py --work {work} first")
    return paths


def worst_p95_pct_fs(segments):
    """The largest p95 |error| % FS over segment scores (a summary's scores["parked"], ...) with rows; None if none."""
    parts = [p for p in segments if p["rows"] > 0]
    return max(p["p95_abs_error_pct_fs"] for p in parts) if parts else None


def parked_moving_cell(parked, moving, digits=1):
    """"P / M": the worst p95 |error| % FS of the parked and of the moving segment scores, "-" where none has rows."""
    return " / ".join("-" if v is None else f"{v:.{digits}f}" for v in (worst_p95_pct_fs(parked), worst_p95_pct_fs(moving)))


def still_seconds(log):
    """Per log row: how long the machine has been still (true_still) up to this row, in s; None while it moves."""
    out, since = [], None
    for r in log:
        t = float(r["time_s"])
        still = float(r["true_still"]) > 0.5
        since = (since if since is not None else t) if still else None
        out.append(None if since is None else t - since)
    return out


def standing(row, t0, settle_s=3.0):
    """A row a parked scorer keeps: settle_s or more after t0 and |true_ground_speed_mps| < 0.1."""
    return float(row["time_s"]) - t0 >= settle_s and abs(float(row["true_ground_speed_mps"])) < 0.1
