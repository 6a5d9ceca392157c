#!/usr/bin/env python3
"""Identification and the closed loop on drives of other sizes, from independent recordings.

Issue 16's last criterion end to end, per drive: the stand file (`[drive]`: bore, stroke,
valve area, supply, card), `fuzzyc identify plan` for the excitation, `scripts/stand_sim.py`
(an independent model of the same physics, with the stands' sensor noise) for every recording,
`fuzzyc identify` for the drive model, and then the hybrid with that model
(`[controller] model = …`) on the simulated drive over the 28 moves of `scripts/sizes.py`
(starts at 5, 50 and 95 % of the stroke, targets at 10–90 %, both backends), counted by the
bar's one verdict (`meets_bar`). The identified values are compared with the truth.

Drives: `18mm`, `32mm` and `40mm` of `scripts/sizes.py`, and `--n` random drives drawn from
`--seed` by its `random_drive` (bore 18–40 mm, stroke 250–1000 mm, 100–1400 l/min, 0.5–5 kg).

Usage (from the repository root, after `cargo build --release -p fuzzyc`; the pure-Python
response recording takes about a minute per drive, `--jobs` of them at once):

    python3 scripts/identify_sizes.py [--n 6] [--seed 2027] [--only 18mm,32mm,40mm,random]
                                      [--jobs 2] [--keep DIR] [-v]
"""

import argparse
import concurrent.futures
import os
import random
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sizes  # noqa: E402

ROOT = sizes.ROOT
FUZZYC = sizes.FUZZYC
STAND_SIM = os.path.join(ROOT, "scripts", "stand_sim.py")
# The keys the issue gives a tolerance, as (absolute or relative, bound).
TOLERANCES = {"V01": ("rel", 0.05), "V02": ("rel", 0.05), "F_s": ("rel", 0.10),
              "F_c": ("rel", 0.10), "b_v": ("rel", 0.20), "m": ("rel", 0.05),
              "k_conn": ("rel", 0.10), "dz": ("abs", 0.005), "noise_sd": ("rel", 0.10)}

STAND = """[drive]
D = {D!r}
L = {L!r}
A_valve = {A_valve!r}
p_s = {p_s!r}
p_atm = 1.013e5
T_s = 293.15
Ts = 1e-3
n_avg = 8

[recordings]
standstill = "standstill.csv"
charge_1 = "charge1.csv"
charge_2 = "charge2.csv"
friction = "friction.csv"
response = ["response.csv"]
"""


def model_values(path):
    """The numeric keys of a drive model file (its comments dropped)."""
    values = {}
    for line in open(path):
        line = line.split("#", 1)[0].strip()
        if "=" in line:
            key, value = (s.strip() for s in line.split("=", 1))
            try:
                values[key] = float(value)
            except ValueError:
                pass
    return values


def identify(name, drive, seed, work):
    """Recordings, plan and model for one drive in `work`; returns the model's path and the
    worst tolerance ratio (error / tolerance) with its key."""
    os.makedirs(work, exist_ok=True)
    stand = os.path.join(work, "stand.toml")
    with open(stand, "w") as f:
        f.write(STAND.format(**drive))
    plan = os.path.join(work, "plan.csv")
    subprocess.run([FUZZYC, "identify", "plan", stand, "-o", plan], check=True,
                   capture_output=True, text=True)
    sets = [a for k, v in drive.items() for a in ("--set", f"{k}={v}")]
    subprocess.run([sys.executable, STAND_SIM, work, "--plan", plan, "--seed", str(seed)] + sets,
                   check=True, capture_output=True, text=True)
    model = os.path.join(work, "model.toml")
    subprocess.run([FUZZYC, "identify", stand, "-o", model], check=True, capture_output=True,
                   text=True)
    found = model_values(model)
    truth = dict(drive, noise_sd=0.5e-3)
    worst = (0.0, "")
    for key, (kind, bound) in TOLERANCES.items():
        err = found[key] - truth[key]
        ratio = abs(err if kind == "abs" else err / truth[key]) / bound
        worst = max(worst, (ratio, key))
    return model, worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=6)
    ap.add_argument("--seed", type=int, default=2027)
    ap.add_argument("--only", default="18mm,32mm,40mm,random")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--keep", help="write each drive's stand, recordings and model here")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args()
    if not os.access(FUZZYC, os.X_OK):
        sys.exit(f"{FUZZYC}: no fuzzyc there (cargo build --release -p fuzzyc)")
    only = args.only.split(",")
    drives = [(k, v) for k, v in sizes.FIXED.items() if k in only]
    if "random" in only:
        rng = random.Random(args.seed)
        drives += [(f"random {i + 1}", sizes.random_drive(rng)) for i in range(args.n)]
    base = args.keep or tempfile.mkdtemp(prefix="identify_sizes_")

    def one(item):
        i, (name, drive) = item
        work = os.path.join(base, name.replace(" ", "_"))
        return identify(name, drive, args.seed + i, work)

    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        models = list(pool.map(one, enumerate(drives)))
    totals = {}
    for (name, drive), (model, (ratio, key)) in zip(drives, models):
        group = "random" if name.startswith("random") else name
        for b, (p, n, _, _) in sizes.run(name, drive, args.verbose, model).items():
            t = totals.setdefault((group, b), [0, 0])
            t[0] += p
            t[1] += n
        print(f"{'':10s} identified: the worst toleranced key is {key}, at {ratio:.2f} of its "
              f"tolerance")
    for (group, b), (p, n) in totals.items():
        print(f"total {group:7s} {b:5s} {p}/{n}")
    if not args.keep:
        print(f"(recordings and models in {base})")


if __name__ == "__main__":
    main()
