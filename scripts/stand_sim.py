#!/usr/bin/env python3
"""The measuring stands of docs/identify.md, simulated independently of `fuzzyc sim`.

An independent implementation of the same physics (docs/drive-model.md) in plain Python (no
packages): the charge stand (a chamber at its end stop charged from a receiver at supply
pressure through a restriction and a flow meter, energy equation with wall heat transfer), the
force stand (a motor moving the carriage through a compliant force sensor, ports open,
Karnopp stick-slip friction on the Stribeck curve), the carriage at rest, and the positioning
stand (cylinder, proportional valve with lag and dead zone, Sanville flow, energy equation,
end stops, Karnopp friction) replaying an open-loop plan (`fuzzyc identify plan`). It shares
no code with the simulator and integrates differently (fixed-step RK4 / semi-implicit Euler,
exact sticking instead of the simulator's tanh map), so what `fuzzyc identify` finds on its
recordings tests the method, not the simulator against itself.

Sensor noise as on real stands: flow meter 1 % of reading (sd), pressure 0.5 kPa, force 0.2 N,
potentiometer 0.5 mm (sd), all Gaussian from one seeded generator.

    scripts/stand_sim.py OUTDIR [--plan PLAN.csv] [--only charge,friction,standstill,response]
                                [--set KEY=VALUE ...] [--seed N]

writes standstill.csv, charge1.csv, charge2.csv, friction.csv and (with --plan) response.csv
with the truth in truth.toml. Pure Python: the response takes about a minute.
"""

import argparse
import math
import os
import random

TRUTH = dict(
    D=0.04, L=1.0, V01=3.0e-5, V02=3.6e-5, m=3.2, F_s=32.0, F_c=22.0, v_s=0.015, b_v=60.0,
    A_valve=2.3e-5, k_conn=0.55, dz=0.05, tau_v=2.0e-3, p_s=6.513e5, p_atm=1.013e5,
    T_s=293.15, h_w=30.0, noise_sd=0.5e-3, Ts=1e-3,
)
R, K = 287.0, 1.4
RHO0 = 1.185
FLOW_SD, P_SD, F_SD, X_SD = 0.01, 500.0, 0.2, 0.5e-3


def stribeck(t, v):
    q = v / t["v_s"]
    return t["F_c"] + (t["F_s"] - t["F_c"]) * math.exp(-q * q)


# --- the Sanville nozzle, with a linear patch near equal pressures ---------------------------
B_STAR = (2.0 / (K + 1.0)) ** (K / (K - 1.0))
C1 = math.sqrt(K / R * (2.0 / (K + 1.0)) ** ((K + 1.0) / (K - 1.0)))
C2 = math.sqrt(2.0 * K / (R * (K - 1.0)))
R_LIN = 0.995


def psi_turb(r):
    if r <= B_STAR:
        return C1
    return C2 * r ** (1.0 / K) * math.sqrt(max(0.0, 1.0 - r ** ((K - 1.0) / K)))


PSI_LIN = psi_turb(R_LIN) / (1.0 - R_LIN)


def mdot(a, pa, ta, pb, tb):
    """Signed mass flow a → b through area a."""
    if a <= 0.0:
        return 0.0
    if pa >= pb:
        pu, tu, pd, sgn = pa, ta, pb, 1.0
    else:
        pu, tu, pd, sgn = pb, tb, pa, -1.0
    r = pd / pu
    psi = PSI_LIN * (1.0 - r) if r > R_LIN else psi_turb(r)
    return sgn * a * pu / math.sqrt(tu) * psi


# --- stands -----------------------------------------------------------------------------------
def standstill(t, rng, n=3000, x0=0.4213):
    rows = []
    for k in range(n):
        tk = k * t["Ts"]
        rows.append((tk, x0 + 2e-5 * tk + rng.gauss(0.0, X_SD)))
    return ["t", "x_meas"], rows


def charge(t, rng, v0, duration=6.0, t_open=0.2):
    """A chamber of volume v0 from p_atm to p_s through an ISO 6358 restriction."""
    c_res, b_res = 4e-10, 0.3
    dt, every = 1e-4, 10
    ts_ = t["T_s"]
    area_wall = 0.02
    p, temp = t["p_atm"], ts_
    m = p * v0 / (R * temp)
    rows = []

    def flow(p):
        pu, pd = t["p_s"], p
        r = pd / pu
        phi = 1.0 if r <= b_res else math.sqrt(max(0.0, 1.0 - ((r - b_res) / (1 - b_res)) ** 2))
        return c_res * RHO0 * pu * phi  # ANR reference at T_s

    def deriv(p, m, opened):
        q = flow(p) if opened else 0.0
        temp = p * v0 / (m * R)
        heat = t["h_w"] * area_wall * (ts_ - temp)
        return (K * R * ts_ * q + (K - 1.0) * heat) / v0, q

    steps = int(round(duration / dt))
    for i in range(steps + 1):
        tk = i * dt
        opened = tk >= t_open
        dp, q = deriv(p, m, opened)
        if i % every == 0:
            q_slpm = q / RHO0 * 60000.0
            rows.append((tk, q_slpm * (1.0 + rng.gauss(0.0, FLOW_SD)), p + rng.gauss(0.0, P_SD)))
        # RK4 on (p, m)
        k1p, k1m = dp, q
        k2p, k2m = deriv(p + 0.5 * dt * k1p, m + 0.5 * dt * k1m, opened)
        k3p, k3m = deriv(p + 0.5 * dt * k2p, m + 0.5 * dt * k2m, opened)
        k4p, k4m = deriv(p + dt * k3p, m + dt * k3m, opened)
        p += dt / 6.0 * (k1p + 2 * k2p + 2 * k3p + k4p)
        m += dt / 6.0 * (k1m + 2 * k2m + 2 * k3m + k4m)
    return ["t", "q", "p"], rows


def motor_profile():
    """(duration, start speed, end speed) segments of the force stand's motor, per direction."""
    seg = [(0.3, 0.0, 0.0), (1.0, 0.0, 0.04), (0.3, 0.04, 0.04)]
    v = 0.04
    for target, hold in [(0.1, 0.3), (0.2, 0.3), (0.35, 0.25)]:
        seg.append(((target - v) / 2.0, v, target))
        seg.append((hold, target, target))
        v = target
    seg.append((v / 2.0, v, 0.0))
    seg.append((0.3, 0.0, 0.0))
    return seg


def friction(t, rng, x_start=0.1):
    k_c, c_c = 2e6, 2000.0
    dt, every = 1e-5, 100
    m = t["m"]
    xm, vm = x_start, 0.0
    xc, vc = x_start, 0.0
    rows = []
    i = 0
    for direction in (1.0, -1.0):
        for dur, v_a, v_b in motor_profile():
            n = int(round(dur / dt))
            for j in range(n):
                vm_next = direction * (v_a + (v_b - v_a) * (j + 1) / n)
                f = k_c * (xm - xc) + c_c * (vm - vc)
                if i % every == 0:
                    rows.append((i * dt, xm, vm, f + rng.gauss(0.0, F_SD)))
                # Karnopp: stuck while slow and the force is within the breakaway force.
                if abs(vc) < 1e-5 and abs(f) <= t["F_s"]:
                    ac, vc = 0.0, 0.0
                else:
                    if abs(vc) < 1e-5:
                        fr = math.copysign(t["F_s"], f)
                    else:
                        fr = math.copysign(stribeck(t, vc), vc) + t["b_v"] * vc
                    ac = (f - fr) / m
                vc_new = vc + dt * ac
                if vc != 0.0 and vc_new * vc < 0.0:
                    vc_new = 0.0  # a reversal passes through rest
                vc = vc_new
                xc += dt * vc
                xm += dt * 0.5 * (vm + vm_next)
                vm = vm_next
                i += 1
    return ["t", "x", "v", "f"], rows


def response(t, rng, plan):
    """The positioning stand replaying plan [(t, u)] open loop from rest at 30 % of the stroke
    (both chambers vented); x_meas, p1, p2 recorded."""
    x0 = 0.3 * t["L"]
    dt_int = 2e-5
    area = math.pi * t["D"] ** 2 / 4.0
    a_e = t["k_conn"] * t["A_valve"]
    ts_, ps, pa = t["T_s"], t["p_s"], t["p_atm"]
    m_c, L = t["m"], t["L"]
    k_stop, c_stop = 1e7, 5e3

    def vols(x):
        return t["V01"] + area * x, t["V02"] + area * (L - x)

    def deriv(y, u, stuck):
        x, v, p1, p2, m1, m2, s = y
        v1, v2 = vols(x)
        t1, t2 = p1 * v1 / (m1 * R), p2 * v2 / (m2 * R)
        dz = t["dz"]
        se = math.copysign(max(abs(s) - dz, 0.0) / (1.0 - dz), s)
        a_pos, a_neg = a_e * max(se, 0.0), a_e * max(-se, 0.0)
        q_p1 = mdot(a_pos, ps, ts_, p1, t1)
        q_1r = mdot(a_neg, p1, t1, pa, ts_)
        q_p2 = mdot(a_neg, ps, ts_, p2, t2)
        q_2r = mdot(a_pos, p2, t2, pa, ts_)
        out = []
        for (q_in_sup, q_out_ex, p, vol, temp, dvol) in (
            (q_p1, q_1r, p1, v1, t1, area * v),
            (q_p2, q_2r, p2, v2, t2, -area * v),
        ):
            inflow = max(q_in_sup, 0.0) + max(-q_out_ex, 0.0)
            outflow = max(-q_in_sup, 0.0) + max(q_out_ex, 0.0)
            wall = 2.0 * area + math.pi * t["D"] * vol / area
            heat = t["h_w"] * wall * (ts_ - temp)
            dp = (K * R / vol * (inflow * ts_ - outflow * temp) - K * p / vol * dvol
                  + (K - 1.0) / vol * heat)
            out.append((dp, inflow - outflow))
        f_stop = 0.0
        if x < 0.0:
            f_stop = max(0.0, -k_stop * x - c_stop * v)
        elif x > L:
            f_stop = min(0.0, -k_stop * (x - L) - c_stop * v)
        f_net = area * (p1 - p2) + f_stop
        if stuck:
            dv, dx = 0.0, 0.0
        else:
            if abs(v) < 1e-6:
                fr = math.copysign(t["F_s"], f_net)
            else:
                fr = math.copysign(stribeck(t, v), v) + t["b_v"] * v
            dv, dx = (f_net - fr) / m_c, v
        return (dx, dv, out[0][0], out[1][0], out[0][1], out[1][1], (u - s) / t["tau_v"])

    v1, v2 = vols(x0)
    y = [x0, 0.0, pa, pa, pa * v1 / (R * ts_), pa * v2 / (R * ts_), 0.0]
    rows = []
    sub = int(round(t["Ts"] / dt_int))
    for tk, u in plan:
        rows.append((tk, u, y[0] + rng.gauss(0.0, X_SD),
                     y[2] + rng.gauss(0.0, P_SD), y[3] + rng.gauss(0.0, P_SD)))
        for _ in range(sub):
            x, v, p1, p2 = y[0], y[1], y[2], y[3]
            f_stop = 0.0
            if x < 0.0:
                f_stop = max(0.0, -k_stop * x - c_stop * v)
            elif x > L:
                f_stop = min(0.0, -k_stop * (x - L) - c_stop * v)
            f_net = area * (p1 - p2) + f_stop
            stuck = abs(v) < 1e-4 and abs(f_net) <= t["F_s"] and 0.0 <= x <= L
            if stuck:
                y[1] = 0.0
            h = dt_int
            k1 = deriv(y, u, stuck)
            k2 = deriv([a + 0.5 * h * b for a, b in zip(y, k1)], u, stuck)
            k3 = deriv([a + 0.5 * h * b for a, b in zip(y, k2)], u, stuck)
            k4 = deriv([a + h * b for a, b in zip(y, k3)], u, stuck)
            v_old = y[1]
            y = [a + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]
            if v_old != 0.0 and y[1] * v_old < 0.0 and 0.0 <= y[0] <= L:
                y[1] = 0.0  # a reversal passes through rest, where sticking is decided
    return ["t", "u", "x_meas", "p1", "p2"], rows


def write(path, header, rows):
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(f"{v:.9g}" for v in r) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir")
    ap.add_argument("--plan", help="the plan CSV (t,u) for the response recording")
    ap.add_argument("--only", default="standstill,charge,friction,response")
    ap.add_argument("--seed", type=int, default=16)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="another drive: override a key of the truth (D, L, V01, m, F_s, ...)")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    t = dict(TRUTH)
    for kv in args.set:
        k, v = kv.split("=", 1)
        if k not in t:
            ap.error(f"--set {kv}: unknown key (keys: {', '.join(t)})")
        t[k] = float(v)
    only = set(args.only.split(","))
    os.makedirs(args.outdir, exist_ok=True)
    out = lambda name: os.path.join(args.outdir, name)
    if "standstill" in only:
        write(out("standstill.csv"), *standstill(t, rng))
    if "charge" in only:
        write(out("charge1.csv"), *charge(t, rng, t["V01"]))
        write(out("charge2.csv"), *charge(t, rng, t["V02"]))
    if "friction" in only:
        write(out("friction.csv"), *friction(t, rng))
    if "response" in only and args.plan:
        with open(args.plan) as f:
            next(f)
            plan = [tuple(float(c) for c in line.split(",")) for line in f if line.strip()]
        write(out("response.csv"), *response(t, rng, plan))
    with open(out("truth.toml"), "w") as f:
        f.write("# The drive scripts/stand_sim.py simulated (SI units, absolute pressures).\n")
        for k, v in t.items():
            f.write(f"{k} = {v!r}\n")


if __name__ == "__main__":
    main()
