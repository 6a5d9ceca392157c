#!/usr/bin/env python3
"""How the robustness sweep's overshoots happen: the speed at which each carriage crosses its target.

Re-runs every run of docs/robust.csv that overshoots by more than the bar's 0.5 mm (the
sweep's own scenario, the nominal model, the row's drive, start and step: see
scripts/model_ceiling.py) with `fuzzyc sim --csv`, and reads from the trace the carriage's
speed when it first passes the target, and for moves over 40 mm its speed 15 mm (the far
field's hand-over) and 5 mm before it. A carriage crossing fast was not braked in time, or
swings about the target after it stopped (the reversals within 3 mm count those); one
crossing slowly crept or hopped over.

    cargo build --release -p fuzzyc
    python3 scripts/crossings.py                     # f64, the sample
    python3 scripts/crossings.py --backend fixed --part corners --list
"""
import argparse
import collections
import concurrent.futures
import csv
import os
import pathlib
import subprocess
import sys
import tempfile

from model_ceiling import ROOT, scenario

# The crossing speed's classes, m/s (lower bounds, fastest first).
CLASSES = [("fast (> 0.1 m/s)", 0.1), ("slow (0.02–0.1 m/s)", 0.02), ("creep (< 0.02 m/s)", 0.0)]


def speed_at(trace, direction, remaining):
    """The carriage's speed when its distance to go first falls to `remaining` (m)."""
    for row in trace:
        if direction * (float(row["x_ref"]) - float(row["x"])) <= remaining:
            return abs(float(row["v"]))
    return None


def reversals(trace, near=3e-3, speed=0.05):
    """How often the carriage reverses at more than `speed` (m/s) within `near` (m) of the
    target: a carriage that stopped and then swings about it."""
    count, last = 0, 0
    for row in trace:
        v = float(row["v"])
        if abs(float(row["x_ref"]) - float(row["x"])) < near and abs(v) > speed:
            sign = 1 if v > 0 else -1
            count += last != 0 and sign != last
            last = sign
    return count


def median(values):
    values = sorted(values)
    return values[len(values) // 2] if values else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--csv", default=ROOT / "docs/robust.csv", type=pathlib.Path)
    ap.add_argument("--backend", default="f64", choices=["f64", "fixed"])
    ap.add_argument("--part", default="sample", choices=["sample", "corners"])
    ap.add_argument("--list", action="store_true", help="one line per run as well")
    ap.add_argument("--bin", default=ROOT / "target/release/fuzzyc", type=pathlib.Path)
    ap.add_argument("--jobs", default=os.cpu_count() or 1, type=int)
    args = ap.parse_args()
    if not os.access(args.bin, os.X_OK):
        sys.exit(f"{args.bin}: no fuzzyc there (cargo build --release -p fuzzyc, or --bin)")
    if not args.csv.is_file():
        sys.exit(f"crossings.py: {args.csv}: no such file (the robustness sweep's CSV)")
    base = (ROOT / "examples/drive/robust.toml").read_text().split("\n[envelope]")[0]
    table = csv.DictReader(open(args.csv))
    needed = {"case", "controller.backend", "overshoot_m", "reference.step", "initial.x"}
    missing = needed - set(table.fieldnames or [])
    if missing:
        sys.exit(f"crossings.py: {args.csv}: not a robustness sweep's CSV (no column "
                 f"{', '.join(sorted(missing))})")
    rows = [r for r in table
            if r["controller.backend"] == args.backend
            and r["case"].startswith("sample") == (args.part == "sample")]
    if not rows:
        sys.exit(f"crossings.py: {args.csv} has no {args.backend} {args.part} runs")
    over = [r for r in rows if float(r["overshoot_m"]) > 0.5e-3]
    with tempfile.TemporaryDirectory() as tmp:
        def run(item):
            i, row = item
            path = pathlib.Path(tmp) / f"run{i}.toml"
            out = path.with_suffix(".csv")
            path.write_text(scenario(base, row, []))
            done = subprocess.run([str(args.bin), "sim", str(path), "--csv", str(out)],
                                  capture_output=True, text=True)
            if done.returncode != 0:
                sys.exit(f"crossings.py: {row['case']}: {done.stderr.strip()}")
            trace = list(csv.DictReader(open(out)))
            direction = 1.0 if float(row["reference.step"]) > 0 else -1.0
            speeds = [speed_at(trace, direction, d) for d in (0.015, 0.005, 0.0)]
            return row, speeds, reversals(trace)
        with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
            results = list(pool.map(run, enumerate(over)))
    print(f"{args.backend} {args.part}: {len(over)} of {len(rows)} runs overshoot by more "
          "than 0.5 mm; by the speed at which they first cross the target:")
    long_runs = [r for r in rows if abs(float(r["reference.step"])) > 0.04]
    print(f"  (of all {len(long_runs)} runs over 40 mm: "
          f"{sum(r['plant.thermo'] != 'energy' for r in long_runs)} with isothermal or "
          f"polytropic chambers, {sum(float(r['plant.k_conn']) >= 0.65 for r in long_runs)} "
          "with k_conn ≥ 0.65)")
    groups = collections.defaultdict(list)
    for row, speeds, _ in results:
        v0 = speeds[2] or 0.0
        name = next(n for n, lo in CLASSES if v0 > lo or lo == 0.0)
        groups[name].append((row, speeds))
    for name, _ in CLASSES:
        runs = groups[name]
        if not runs:
            continue
        steps = [abs(float(r["reference.step"])) for r, _ in runs]
        far = [(r, s) for r, s in runs if abs(float(r["reference.step"])) > 0.04]
        soft = sum(r["plant.thermo"] != "energy" for r, _ in far)
        wide = sum(float(r["plant.k_conn"]) >= 0.65 for r, _ in far)
        print(f"  {name}: {len(runs)}, median overshoot "
              f"{median([float(r['overshoot_m']) * 1e3 for r, _ in runs]):.2f} mm; "
              f"{sum(s < 0.02 for s in steps)} steps under 20 mm, {len(far)} over 40 mm")
        if far:
            v15 = [s[0] for _, s in far if s[0] is not None]
            v5 = [s[1] for _, s in far if s[1] is not None]
            print(f"    over 40 mm: speed 15 mm before the target {min(v15):.2f}–{max(v15):.2f} "
                  f"(median {median(v15):.2f}) m/s, 5 mm before {min(v5):.2f}–{max(v5):.2f} "
                  f"(median {median(v5):.2f}); {soft} with isothermal or polytropic chambers, "
                  f"{wide} with k_conn ≥ 0.65")
    swings = [n for _, _, n in results]
    print(f"  {sum(n >= 2 for n in swings)} reverse at more than 0.05 m/s within 3 mm of the "
          f"target twice or more, {sum(n >= 4 for n in swings)} four times or more")
    if args.list:
        for row, speeds, _ in results:
            shown = " ".join("–" if s is None else f"{s:.2f}" for s in speeds)
            print(f"{row['case'].split(' x=')[0]}: step {float(row['reference.step']) * 1e3:.1f} mm, "
                  f"overshoot {float(row['overshoot_m']) * 1e3:.2f} mm, speed at 15 / 5 / 0 mm "
                  f"{shown} m/s, {row['plant.thermo']}, k_conn {row['plant.k_conn']}")


if __name__ == "__main__":
    main()
