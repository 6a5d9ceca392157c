#!/usr/bin/env python3
"""Retargets: a new target while the carriage still moves (issue 15, point 0).

`fuzzyc sweep --vary` cannot draw a `[reference] steps` table, so this script draws the sample
itself and runs each draw through `fuzzyc sweep` (one run, `--vary run.duration=...`), which
gives the bar's one verdict (`meets_bar`, `fuzzyc::sim::bar`) and the metrics of the last move.
The drive and sensor are examples/drive/moves.toml's (the spec plant, noise 0.5 mm averaged
over 8 samples, the hybrid controller with its defaults and the nominal model).

Each draw: a start anywhere in 20-480 mm; a first target 5-400 mm away (log-uniform, either
sign); a second target 5-400 mm from the first, set at a time drawn from 20-500 ms (while the
first move is under way, or just after it); payload 0.5-5 kg; a noise seed. A run lasts 2 s
after the retarget. The step the bar's settling limit is read for is the second target minus
the start (as `fuzzyc sweep` reports it).

Usage (from the repository root, after `cargo build --release -p fuzzyc`):

    python3 scripts/retarget.py [--n 300] [--seed 7] [-v]

Prints, per backend, the runs meeting the whole bar, ending more than 1 mm off, touching a
stop the target is not at, and holding quietly; `-v` lists the misses.

Some retargets cannot meet the bar's 0.5 mm overshoot with any controller: the carriage
already runs toward a new target that lies within its stopping distance. Each miss is checked
for that: the plant's state in the period the new target is set (position, speed, chamber
pressures, spool, read from the run's trace) is run on in open loop with the valve at full
scale against the motion until the carriage stops (`fuzzyc sim`, the same plant; the chambers
start at the supply temperature, which the scenario's `[initial]` cannot set). A miss whose
carriage stops more than 0.5 mm past the new target under that braking is counted as
"unreachable", and the runs meeting the bar are also given out of the draws left.
"""

import argparse
import csv
import io
import os
import random
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FUZZYC = os.path.join(ROOT, "target", "release", "fuzzyc")
MODEL = os.path.join(ROOT, "examples", "drive", "nominal_model.toml")
# The bar's overshoot limit (`fuzzyc::sim::bar`), m.
BAR_OVERSHOOT = 0.5e-3


def draw_target(rnd, x):
    """A target 5-400 mm from `x` (log-uniform, either sign) inside 10-490 mm."""
    while True:
        t = x + rnd.choice([-1.0, 1.0]) * 10 ** rnd.uniform(-2.3, -0.4)
        if 0.01 <= t <= 0.49:
            return t


def draws(n, seed):
    rnd = random.Random(seed)
    for _ in range(n):
        x0 = rnd.uniform(0.02, 0.48)
        a = draw_target(rnd, x0)
        t1 = rnd.uniform(0.02, 0.5)
        b = draw_target(rnd, a)
        yield x0, a, t1, b, round(rnd.uniform(0.5, 5.0), 1), rnd.randint(1, 100000)


def scenario(x0, a, t1, b, m, seed, backend):
    return f"""[plant]
noise_sd = 0.5e-3
n_avg = 8
m = {m}
seed = {seed}
[initial]
x = {x0:.4f}
p1 = 4.0e5
p2 = 4.0e5
[controller]
kind = "hybrid"
backend = "{backend}"
model = "{MODEL}"
[reference]
steps = [[0.0, {a:.4f}], [{t1:.3f}, {b:.4f}]]
[run]
duration = {t1 + 2.0:.3f}
"""


def trace(path, out):
    """The run's trace (`fuzzyc sim --csv`), as dicts of floats."""
    subprocess.run(
        [FUZZYC, "sim", path, "--csv", out, "--json", os.devnull],
        capture_output=True, text=True, check=True,
    )
    with open(out) as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def full_brake_overshoot(path, b, m, tmp):
    """How far past `b` (m) the carriage stops when, from the state in the period the new
    target `b` is set, the valve is driven to full scale against the motion (0 when the
    carriage is not moving toward `b` then)."""
    rows = trace(path, os.path.join(tmp, "run.csv"))
    at = next(r for r in rows if r["x_ref"] == rows[-1]["x_ref"])
    toward = 1.0 if b > at["x"] else -1.0
    if toward * at["v"] <= 1e-3:
        return 0.0
    brake = os.path.join(tmp, "brake.toml")
    with open(brake, "w") as f:
        f.write(f"""[plant]
m = {m}
[initial]
x = {at["x"]!r}
v = {at["v"]!r}
p1 = {at["p1"]!r}
p2 = {at["p2"]!r}
spool = {at["spool"]!r}
[controller]
kind = "open_loop"
u = {-toward}
[run]
duration = 0.5
""")
    stop = at["x"]
    for r in trace(brake, os.path.join(tmp, "brake.csv")):
        stop = r["x"]
        if toward * r["v"] <= 0.0:
            break
    return max(0.0, toward * (stop - b))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("-v", action="store_true", help="list the misses")
    args = ap.parse_args()
    if args.n < 1:
        ap.error(f"--n {args.n}: at least one draw")
    if not os.path.exists(FUZZYC):
        sys.exit(f"{FUZZYC} not found: run `cargo build --release -p fuzzyc` first")
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "retarget.toml")
        for backend in ["f64", "fixed"]:
            met = off = stop = quiet = unreachable = 0
            misses = []
            for x0, a, t1, b, m, seed in draws(args.n, args.seed):
                with open(path, "w") as f:
                    f.write(scenario(x0, a, t1, b, m, seed, backend))
                out = subprocess.run(
                    [FUZZYC, "sweep", path, "--vary", f"run.duration={t1 + 2.0:.3f}"],
                    capture_output=True, text=True, check=True,
                ).stdout
                r = next(csv.DictReader(io.StringIO(out)))
                ok = r["meets_bar"] == "1"
                met += ok
                off += abs(float(r["steady_state_error_m"])) > 1e-3
                stop += int(r["stray_stop_periods"]) > 0
                hf, hp = r["hold_open_fraction"], r["hold_peak_u"]
                quiet += hf != "" and float(hf) <= 0.02 and float(hp) <= 0.3
                if not ok:
                    braked = full_brake_overshoot(path, b, m, tmp)
                    unreachable += braked > BAR_OVERSHOOT
                    misses.append(
                        f"  {x0:.4f} -> {a:.4f}, at {t1:.3f} s -> {b:.4f}, {m} kg, seed {seed}:"
                        f" overshoot {float(r['overshoot_m']) * 1e3:.2f} mm (full braking"
                        f" {braked * 1e3:.2f} mm), final"
                        f" {float(r['steady_state_error_m']) * 1e3:.2f} mm, into ±2 mm"
                        f" {r['settle_2mm_s'] or 'never'}"
                    )
            print(
                f"{backend}: {met} of {args.n} meet the whole bar, {off} end more than 1 mm"
                f" off, {stop} touch a stop the target is not at, {quiet} hold quietly;"
                f" {unreachable} misses overshoot more than 0.5 mm under full braking"
                f" (unreachable), {met} of the {args.n - unreachable} other draws meet the bar"
            )
            if args.v:
                print("\n".join(misses))


if __name__ == "__main__":
    main()
