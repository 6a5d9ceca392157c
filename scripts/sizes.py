#!/usr/bin/env python3
"""The hybrid controller on drives of other sizes, each with the TRUE drive as its model.

Isolates the controller from identification: for each drive the scenario's `[plant]` and its
`[controller.model]` hold the same physics, so what misses is the controller's design for that
size. Per drive, `fuzzyc sweep` runs both backends over 28 moves across the stroke (starts at
5, 50 and 95 % of the stroke, targets at 10, 30, 50, 70 and 90 %; the 0 mm move is left out),
2 s runs, 0.5 mm sensor noise behind the 8-sample filter, and counts `meets_bar` (the bar's one
verdict, `fuzzyc::sim::bar`).

Drives:
  * `18mm`, `32mm`: docs/identify.md, *Other sizes* (the `--set` values of the stand
    simulation there);
  * `40mm`: the identify example's truth (examples/identify/plan_run.toml);
  * `random`: `--n` drives drawn from `--seed` (bore 18–40 mm, stroke 250–1000 mm, valve
    area ∝ bore² within 100–1400 l/min, moving mass 0.5–5 kg, friction ∝ bore, dead volumes
    ∝ bore², supply 5.5–7 bar gauge).

Usage (from the repository root, after `cargo build --release -p fuzzyc`):

    python3 scripts/sizes.py [--n 20] [--seed 2026] [--only 18mm,32mm,40mm,random] [-v]

Prints one line per drive and the totals per backend.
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

# 1400 l/min is 2.3e-5 m² of orifice (the example's valve), 700 l/min the MPYE's 1.163e-5.
AREA_PER_LMIN = 2.3e-5 / 1400.0

FIXED = {
    "18mm": dict(D=0.018, L=0.25, A_valve=0.58e-5, p_s=7.013e5, m=1.0, F_s=14, F_c=9,
                 v_s=0.02, b_v=25, V01=0.5e-5, V02=0.6e-5, k_conn=0.5, dz=0.045,
                 tau_v=1.6e-3),
    "32mm": dict(D=0.032, L=0.75, A_valve=1.66e-5, p_s=7.013e5, m=2.0, F_s=24, F_c=16,
                 v_s=0.02, b_v=45, V01=2e-5, V02=2.4e-5, k_conn=0.62, dz=0.035,
                 tau_v=1.6e-3),
    "40mm": dict(D=0.04, L=1.0, V01=3.0e-5, V02=3.6e-5, m=3.2, F_s=32.0, F_c=22.0,
                 v_s=0.015, b_v=60.0, A_valve=2.3e-5, k_conn=0.55, dz=0.05, tau_v=2.0e-3,
                 p_s=6.513e5),
}


def sig(x, n=4):
    return float(f"{x:.{n}g}")


def random_drive(rng):
    d = rng.uniform(0.018, 0.040)
    bore = d / 0.025
    area = 1.163e-5 * bore * bore * rng.uniform(0.8, 1.2)
    area = min(max(area, 100 * AREA_PER_LMIN), 1400 * AREA_PER_LMIN)
    f_s = 20.0 * bore * rng.uniform(0.8, 1.25)
    return dict(
        D=sig(d),
        L=sig(rng.uniform(0.25, 1.0), 3),
        A_valve=sig(area),
        p_s=sig(1.013e5 + rng.uniform(5.5e5, 7.0e5)),
        m=sig(rng.uniform(0.5, 5.0), 3),
        F_s=sig(f_s),
        F_c=sig(f_s * rng.uniform(0.55, 0.8)),
        v_s=sig(rng.uniform(0.01, 0.035), 3),
        b_v=sig(40.0 * bore * rng.uniform(0.7, 1.4)),
        V01=sig(1e-5 * bore * bore * rng.uniform(0.6, 1.6)),
        V02=sig(1e-5 * bore * bore * rng.uniform(0.6, 1.6)),
        k_conn=sig(rng.uniform(0.5, 0.7), 3),
        dz=sig(rng.uniform(0.03, 0.05), 3),
        tau_v=sig(rng.uniform(1.4e-3, 2.2e-3), 3),
    )


def scenario(drive, model=None):
    """The closed loop on `drive`: its own physics as the controller's model, or the drive
    model file `model` (an absolute path) instead."""
    keys = "\n".join(f"{k} = {v!r}" for k, v in drive.items())
    p0 = sig(0.5 * (drive["p_s"] + 1.013e5))
    controller = (f"model = {str(model)!r}\n" if model
                  else f"\n[controller.model]\n{keys}\nnoise_sd = 0.5e-3\n")
    return (
        f"[plant]\n{keys}\nnoise_sd = 0.5e-3\nn_avg = 8\n\n"
        f"[initial]\nx = {sig(0.05 * drive['L'])}\np1 = {p0}\np2 = {p0}\n\n"
        f"[controller]\nkind = \"hybrid\"\n{controller}\n"
        f"[reference]\nx_ref = {sig(0.5 * drive['L'])}\n\n[run]\nduration = 2.0\n"
    )


def run(name, drive, verbose, model=None):
    l = drive["L"]
    starts = ",".join(repr(sig(f * l)) for f in (0.05, 0.5, 0.95))
    targets = ",".join(repr(sig(f * l)) for f in (0.1, 0.3, 0.5, 0.7, 0.9))
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(scenario(drive, model))
        path = f.name
    try:
        out = subprocess.run(
            [FUZZYC, "sweep", path, "--vary", "controller.backend=f64,fixed",
             "--vary", f"initial.x={starts}", "--vary", f"reference.x_ref={targets}"],
            check=True, capture_output=True, text=True).stdout
    finally:
        os.unlink(path)
    rows = [r for r in csv.DictReader(io.StringIO(out)) if float(r["step_m"]) != 0.0]
    result = {}
    for b in ("f64", "fixed"):
        rs = [r for r in rows if r["controller.backend"] == b]
        miss = [r for r in rs if r["meets_bar"] != "1"]
        # The settling limit for moves over 500 mm (1.2 s) is not in `sim::bar`
        # (0.8 s): count how many misses only that would forgive.
        lenient = sum(
            1 for r in miss
            if abs(float(r["step_m"])) > 0.5 and r["settle_2mm_s"]
            and float(r["settle_2mm_s"]) <= 1.2
            and abs(float(r["steady_state_error_m"])) <= 0.5e-3
            and float(r["max_tail_error_m"]) <= 0.5e-3 and float(r["overshoot_m"]) <= 0.5e-3)
        result[b] = (len(rs) - len(miss), len(rs), lenient, miss)
    line = " ".join(f"{b} {p}/{n}" + (f" (+{x} at 1.2 s)" if x else "")
                    for b, (p, n, x, _) in result.items())
    desc = f"D={drive['D']*1e3:.1f} L={drive['L']*1e3:.0f} m={drive['m']} " \
           f"A_valve={drive['A_valve']:.3g} F_s={drive['F_s']}"
    print(f"{name:10s} {desc:55s} {line}", flush=True)
    if verbose:
        for b, (_, _, _, miss) in result.items():
            for r in miss:
                st = r["settle_2mm_s"] or "never"
                print(f"    {b:5s} {float(r['initial.x'])*1e3:6.1f} -> "
                      f"{float(r['reference.x_ref'])*1e3:6.1f} mm: final "
                      f"{abs(float(r['steady_state_error_m']))*1e3:.2f} tail "
                      f"{float(r['max_tail_error_m'])*1e3:.2f} over "
                      f"{float(r['overshoot_m'])*1e3:.2f} mm settle {st}")
    return result


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--only", default="18mm,32mm,40mm,random")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args()
    if not os.path.exists(FUZZYC):
        sys.exit(f"{FUZZYC} missing: cargo build --release -p fuzzyc")
    only = args.only.split(",")
    drives = [(k, v) for k, v in FIXED.items() if k in only]
    if "random" in only:
        rng = random.Random(args.seed)
        drives += [(f"random {i + 1}", random_drive(rng)) for i in range(args.n)]
    totals = {}
    for name, drive in drives:
        group = "random" if name.startswith("random") else name
        for b, (p, n, x, _) in run(name, drive, args.verbose).items():
            t = totals.setdefault((group, b), [0, 0, 0])
            t[0] += p
            t[1] += n
            t[2] += x
    for (group, b), (p, n, x) in totals.items():
        print(f"total {group:7s} {b:5s} {p}/{n}" + (f" (+{x} with 1.2 s over 500 mm)" if x else ""))


if __name__ == "__main__":
    main()
