#!/usr/bin/env python3
"""How much of the robustness sweep's misses the model causes, and how much the law.

Re-runs the runs of docs/robust.csv (made by the robustness sweep of docs/drive.md,
*Robustness*) with the controller's drive model given the simulated drive's own values for
some or all of the envelope's axes, and counts the runs meeting the bar against the sweep's
own verdict (the nominal model). With every axis given, what is left is what the law misses
on a drive it knows.

    cargo build --release -p fuzzyc
    python3 scripts/model_ceiling.py                       # every axis, f64, the sample
    python3 scripts/model_ceiling.py --keys thermo,leak    # only those
    python3 scripts/model_ceiling.py --backend fixed --part corners

Each run is the sweep's scenario (examples/drive/robust.toml without its [envelope]) with the
row's [plant] values, start and step, and a [controller.model] table of the chosen keys;
`fuzzyc sweep` on it gives the bar's verdict (`meets_bar`).
"""
import argparse
import concurrent.futures
import csv
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
# The envelope's axes as drive-model keys (F_c_ratio becomes F_c: a model gives one of them,
# and its F_s may be a given key or the nominal one).
AXES = ["F_s", "F_c", "v_s", "b_v", "V01", "V02", "k_conn", "dz", "p_s", "thermo",
        "friction", "leak", "F_load", "m"]
STRINGS = {"thermo", "friction"}


def scenario(base, row, keys):
    """The sweep's scenario for one row, with the model given `keys` of the drive."""
    plant = []
    for name, value in row.items():
        if name.startswith("plant."):
            key = name[len("plant."):]
            plant.append(f'{key} = "{value}"' if key in STRINGS else f"{key} = {value}")
    text = base.replace('model = "nominal_model.toml"\n', "")
    text = text.replace("[plant]\n", "[plant]\n" + "\n".join(plant) + "\n", 1)
    text = text.replace("m = 2.5\n", "", 1).replace("F_c_ratio = 0.7\n", "", 1)
    text = text.replace("x = 0.25\n", f"x = {row['initial.x']}\n", 1)
    text = text.replace("step = 0.05\n", f"step = {row['reference.step']}\n", 1)
    text = text.replace("[controller]\n", f"[controller]\nbackend = \"{row['controller.backend']}\"\n", 1)
    model = []
    for key in keys:
        if key == "F_c":
            value = float(row["plant.F_s"]) * float(row["plant.F_c_ratio"])
            model.append(f"F_c = {value}")
            if "F_s" not in keys:
                model.append(f"F_s = {row['plant.F_s']}")
        elif key in STRINGS:
            model.append(f'{key} = "{row["plant." + key]}"')
        else:
            model.append(f"{key} = {row['plant.' + key]}")
    return text + "\n[controller.model]\n" + "\n".join(dict.fromkeys(model)) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--csv", default=ROOT / "docs/robust.csv", type=pathlib.Path)
    ap.add_argument("--backend", default="f64", choices=["f64", "fixed"])
    ap.add_argument("--part", default="sample", choices=["sample", "corners"])
    ap.add_argument("--keys", default=",".join(AXES),
                    help="comma-separated model keys to give (default: every axis)")
    ap.add_argument("--bin", default=ROOT / "target/release/fuzzyc", type=pathlib.Path)
    ap.add_argument("--jobs", default=os.cpu_count() or 1, type=int)
    args = ap.parse_args()
    if not os.access(args.bin, os.X_OK):
        sys.exit(f"{args.bin}: no fuzzyc there (cargo build --release -p fuzzyc, or --bin)")
    keys = [k for k in args.keys.split(",") if k]
    unknown = [k for k in keys if k not in AXES]
    if unknown:
        sys.exit(f"model_ceiling.py: not an axis: {', '.join(unknown)} (axes: {', '.join(AXES)})")
    base = (ROOT / "examples/drive/robust.toml").read_text().split("\n[envelope]")[0]
    rows = [r for r in csv.DictReader(open(args.csv))
            if r["controller.backend"] == args.backend
            and r["case"].startswith("sample") == (args.part == "sample")]
    if not rows:
        sys.exit(f"model_ceiling.py: {args.csv} has no {args.backend} {args.part} runs")
    with tempfile.TemporaryDirectory() as tmp:
        def run(item):
            i, row = item
            path = pathlib.Path(tmp) / f"run{i}.toml"
            out = path.with_suffix(".csv")
            path.write_text(scenario(base, row, keys))
            done = subprocess.run([str(args.bin), "sweep", str(path), "--csv", str(out)],
                                  capture_output=True, text=True)
            if done.returncode != 0:
                sys.exit(f"model_ceiling.py: {row['case']}: {done.stderr.strip()}")
            result = next(csv.DictReader(open(out)))
            off = abs(float(result["steady_state_error_m"])) > 1e-3
            return result["meets_bar"] == "1", off, row["meets_bar"] == "1"
        with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
            results = list(pool.map(run, enumerate(rows)))
    meet = sum(m for m, _, _ in results)
    before = sum(b for _, _, b in results)
    gained = sum(m and not b for m, _, b in results)
    lost = sum(b and not m for m, _, b in results)
    off = sum(o for _, o, _ in results)
    print(f"{args.backend} {args.part}, model given {','.join(keys)}: {meet} / {len(results)} "
          f"meet the bar (nominal model {before}: {gained} gained, {lost} lost), "
          f"{off} end more than 1 mm off")


if __name__ == "__main__":
    main()
