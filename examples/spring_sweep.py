#!/usr/bin/env python3
"""Spring-rate sweep with the recoil Python module: a notebook-style script (cells marked `# %%`).

How stiff should the recoil spring be? Sweep its rate k over the 500-3200 N/m estimate of the
P-64 default, simulate one shot at each, and plot peak climb, slide travel, the time back in
battery and the slide's stroke over time.

    PYTHONPATH=build/python python3 examples/spring_sweep.py [--points 8] [-o spring_sweep.png]
"""
# %% Setup
import argparse

import matplotlib.pyplot as plt
import numpy as np

import recoil

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("config", nargs="?", help="configuration TOML (default: the embedded P-64)")
ap.add_argument("--points", type=int, default=8, help="spring rates in the sweep (default 8)")
ap.add_argument("--k-min", type=float, default=500.0, help="lowest spring rate, N/m (default 500)")
ap.add_argument("--k-max", type=float, default=3200.0, help="highest spring rate, N/m (default 3200)")
ap.add_argument("-o", "--output", default="spring_sweep.png", help="figure to write (default spring_sweep.png)")
args = ap.parse_args()

# %% The sweep: one shot per spring rate
rates = np.linspace(args.k_min, args.k_max, args.points)
runs = [recoil.simulate(args.config, set={"spring.k": float(k)}, shots=1, dt_out=2e-5) for k in rates]
metric = lambda name: np.array([r["metrics"][name] for r in runs])  # noqa: E731
phi_max_deg = np.degrees(metric("phi_max"))
s_peak_mm = 1e3 * metric("s_peak")
t_battery_ms = 1e3 * metric("t_battery")

print(f"{'k (N/m)':>10} {'phi_max (deg)':>14} {'s_peak (mm)':>12} {'t_battery (ms)':>15}")
for row in zip(rates, phi_max_deg, s_peak_mm, t_battery_ms):
    print(f"{row[0]:10.1f} {row[1]:14.4f} {row[2]:12.3f} {row[3]:15.3f}")

# %% Plot: the metrics against k, and the slide's stroke over the first 40 ms
fig, ax = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
ax[0, 0].plot(rates, phi_max_deg, "o-")
ax[0, 0].set(xlabel="spring rate k (N/m)", ylabel="peak climb phi_max (deg)")
ax[0, 1].plot(rates, s_peak_mm, "o-", color="C1")
ax[0, 1].set(xlabel="spring rate k (N/m)", ylabel="peak slide travel s_peak (mm)")
ax[1, 0].plot(rates, t_battery_ms, "o-", color="C2")
ax[1, 0].set(xlabel="spring rate k (N/m)", ylabel="back in battery t_battery (ms)")
for k, r in zip(rates, runs):
    ts = r["timeseries"]
    window = ts["t"] <= 0.04
    ax[1, 1].plot(1e3 * ts["t"][window], 1e3 * ts["s"][window], label=f"k = {k:.0f} N/m")
ax[1, 1].set(xlabel="time t (ms)", ylabel="slide travel s (mm)")
ax[1, 1].legend(fontsize="small")
fig.suptitle("Recoil spring rate sweep: " + runs[0]["run"]["title"])
for a in ax.flat:
    a.grid(alpha=0.3)
fig.savefig(args.output, dpi=120)
print(f"wrote {args.output}")
