#!/usr/bin/env python3
"""A seeded random sample of drives unlike the controller's nominal model, and moves.

    scripts/drive_sample.py DIR             writes DIR/rNNN_{f64,fixed}.toml (150 drives x 2)
    fuzzyc sim DIR/*.toml --json DIR/metrics.json
    scripts/drive_sample.py --score DIR/metrics.json DIR

Each drive draws F_s 12-28 N with F_c 0.5-0.8 x F_s, v_s 0.01-0.04 m/s, b_v 20-80 N s/m,
V01 and V02 0.5-2 x nominal, k_conn 0.45-0.75, dz 0.02-0.06, p_s 5-7 bar gauge, m 1-4 kg; a
start and a target anywhere in 20-480 mm at least 5 mm apart; the bar's sensor (0.5 mm, n_avg
8) and pre-charge; the hybrid controller with the nominal model. The score is the bar's:
final and last-0.5 s error <= 0.5 mm, overshoot <= 0.5 mm, into +-2 mm within 0.5 s (steps
<= 300 mm with m <= 2.5 kg) or 0.8 s.
"""
import json, os, random, sys, tomllib


def generate(out):
    rng = random.Random(20261224)
    os.makedirs(out, exist_ok=True)
    for i in range(150):
        f_s = rng.uniform(12, 28)
        p = dict(F_s=f_s, F_c=f_s * rng.uniform(0.5, 0.8), v_s=rng.uniform(0.01, 0.04),
                 b_v=rng.uniform(20, 80), V01=1e-5 * rng.uniform(0.5, 2),
                 V02=1e-5 * rng.uniform(0.5, 2), k_conn=rng.uniform(0.45, 0.75),
                 dz=rng.uniform(0.02, 0.06), p_s=1.013e5 + rng.uniform(5e5, 7e5),
                 m=rng.uniform(1, 4))
        x0 = rng.uniform(0.02, 0.48)
        while True:
            x_ref = rng.uniform(0.02, 0.48)
            if abs(x_ref - x0) >= 0.005:
                break
        seed = rng.randint(1, 10**6)
        plant = "\n".join(f"{k} = {v!r}" for k, v in p.items())
        for backend in ["f64", "fixed"]:
            text = (f"[plant]\nnoise_sd = 0.5e-3\nn_avg = 8\nseed = {seed}\n{plant}\n"
                    f"[initial]\nx = {x0!r}\np1 = 4.0e5\np2 = 4.0e5\n"
                    f"[controller]\nkind = \"hybrid\"\nbackend = \"{backend}\"\n"
                    f"[reference]\nx_ref = {x_ref!r}\n[run]\nduration = 2.0\n")
            with open(f"{out}/r{i:03d}_{backend}.toml", "w") as f:
                f.write(text)


def score(metrics, folder):
    res = {"f64": [], "fixed": []}
    for r in json.load(open(metrics)):
        name = os.path.basename(r["scenario"])
        t = tomllib.load(open(os.path.join(folder, name + ".toml"), "rb"))
        step = abs(t["reference"]["x_ref"] - t["initial"]["x"])
        m = t["plant"]["m"]
        s2 = r["settling_time_s"].get("2mm")
        limit = 0.5 if (step <= 0.3 and m <= 2.5) else 0.8
        final, tail, ov = abs(r["steady_state_error_m"]), r["max_tail_error_m"], r["overshoot_m"]
        ok = final <= 5e-4 and tail <= 5e-4 and ov <= 5e-4 and s2 is not None and s2 <= limit
        res[t["controller"]["backend"]].append((ok, final, ov, s2, name, step, m))
    for backend, rows in res.items():
        worst = sorted(rows, key=lambda r: -r[1])[:3]
        print(f"{backend}: {sum(r[0] for r in rows)}/{len(rows)} meet the bar; "
              f"final > 1 mm: {sum(r[1] > 1e-3 for r in rows)}; "
              f"never into +-2 mm: {sum(r[3] is None for r in rows)}; worst final: "
              + ", ".join(f"{r[4]} {r[1] * 1e3:.1f} mm (step {r[5] * 1e3:.0f} mm, {r[6]:.1f} kg)"
                          for r in worst))


if __name__ == "__main__":
    if sys.argv[1] == "--score":
        score(sys.argv[2], sys.argv[3])
    else:
        generate(sys.argv[1])
