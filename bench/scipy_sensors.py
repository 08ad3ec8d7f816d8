#!/usr/bin/python3
"""Independent reference of the sensors of docs/measurement-files.md, on bench/scipy_model.py.

Written from docs/model.md and docs/measurement-files.md only, never from the C++ sources, so that
it can check the program's observation chain (tests/reference/sensor_reference_test.py):
  - the model is integrated by scipy_model.simulate (its own solve_ivp, its own event location),
    segment by segment with dense output;
  - an accelerometer at body point (u, v) of the receiver or the slide reads the point's
    acceleration minus gravity on the body axes e_u = (cos phi, -sin phi), e_v = (sin phi, cos phi),
    from q'' solved from A(q) q'' = b(q, q', t) at the sample's own time (the segment holding it:
    a sample at or after an event time is on the segment after it), by the rotating-frame
    formula  a = a_r + U'' e_u + 2 U' de_u/dt + U d2e_u/dt2 + v d2e_v/dt2,  with
    de_u/dt = -phi' e_v, de_v/dt = phi' e_u  (U = u, or u + s on the slide);
  - a declared low-pass is scipy.signal.butter(n, 2 pi f_c, analog=True) as a state-space system,
    settled on the resting reading at t = 0, integrated by solve_ivp on each model segment
    separately (its input is smooth there and jumps only between segments);
  - a delay reads the sensor at t - delay (and a time offset at t + offset); before t = 0 the
    pistol rests (q' = q'' = 0).

Usage:
  /usr/bin/python3 bench/scipy_sensors.py --rate 50000 --duration 0.03 \\
      --acc rcv=receiver,0.01,-0.05 --acc sld=slide,-0.05,0.015 \\
      --channels s,acc.rcv.u,acc.rcv.v,acc.sld.u,acc.sld.v \\
      --lowpass acc.rcv.u=5000,2 --delay acc.sld.v=2e-5 [--time-offset 3e-6] [--declare] \\
      [--sigma acc=9.80665 --sigma s=2e-5 --noise-seed 1] -o record.csv
"""

import argparse
import math
import os
import sys

import numpy as np
from scipy import signal
from scipy.integrate import solve_ivp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scipy_model  # noqa: E402


def state8(seg, t):
    """The full state [q, q'] of a segment's dense output at t."""
    y = seg["sol"](t)
    if seg["mode"] == 1:
        return np.asarray(y[0:8], dtype=float)
    return np.array([y[0], y[1], y[2], 0.0, y[3], y[4], y[5], 0.0])


def qdd_of(model, seg, y8, t):
    """q'' from the equations of motion in force on the segment."""
    q, qd = y8[0:4], y8[4:8]
    P = model.P_s(t - seg["t_shot"]) if seg["pulse"] else 0.0
    A = model.A(q[0], q[3])
    if seg["mode"] == 1:
        return np.linalg.solve(A, model.b_vec(q, qd, P, seg["contact"], seg["front"]))
    b = model.b_vec(q, qd, P, False, False)
    a3 = np.linalg.solve(A[0:3, 0:3], b[0:3])
    return np.array([a3[0], a3[1], a3[2], 0.0])


def channel(model, name, points, y8, qdd):
    """A channel's value at one instant (SI)."""
    phi, x, y, s = y8[0:4]
    dphi, dx, dy, ds = y8[4:8]
    if name in ("phi", "x_r", "y_r", "s"):
        return {"phi": phi, "x_r": x, "y_r": y, "s": s}[name]
    kind, sensor, axis = name.split(".")
    body, u, v = points[sensor]
    e_u = np.array([math.cos(phi), -math.sin(phi)])
    e_v = np.array([math.sin(phi), math.cos(phi)])
    slide = body == "slide"
    U, dU, ddU = (u + s, ds, qdd[3]) if slide else (u, 0.0, 0.0)
    if kind == "marker":
        r = np.array([x, y]) + U * e_u + v * e_v
        return r[0] if axis == "x" else r[1]
    ddphi = qdd[0]
    # Second derivatives of the body axes: d2e_u = -phi'' e_v - phi'^2 e_u, d2e_v = phi'' e_u - phi'^2 e_v.
    acc = (np.array([qdd[1], qdd[2]]) + ddU * e_u + 2.0 * dU * (-dphi * e_v)
           + U * (-ddphi * e_v - dphi * dphi * e_u) + v * (ddphi * e_u - dphi * dphi * e_v))
    f = acc + np.array([0.0, model.g])  # acceleration minus gravity (g downward)
    return float(f @ (e_u if axis == "u" else e_v))


def segment_of(segments, t):
    """The segment holding t: t0 <= t < t1 (the last one also takes its end)."""
    for seg in segments:
        if seg["t0"] <= t < seg["t1"]:
            return seg
    return segments[-1]


def read(model, segments, points, name, times, lowpass=None):
    """The sensor `name` at `times` (s, ascending), through the low-pass (f_c, order) if any."""
    rest = state8(segments[0], segments[0]["t0"])
    rest[4:8] = 0.0
    u_rest = channel(model, name, points, rest, np.zeros(4))

    def u_at(seg, t):
        y8 = state8(seg, t)
        return channel(model, name, points, y8, qdd_of(model, seg, y8, t))

    times = np.asarray(times, dtype=float)
    out = np.empty(len(times))
    if lowpass is None:
        for i, t in enumerate(times):
            out[i] = u_rest if t < 0.0 else u_at(segment_of(segments, t), t)
        return out
    fc, order = lowpass
    A, B, C, D = signal.zpk2ss(*signal.butter(order, 2.0 * math.pi * fc, analog=True, output="zpk"))
    B = B[:, 0]
    xs = np.linalg.solve(A, -B * u_rest)  # settled: 0 = A x + B u_rest
    out[times < 0.0] = u_rest
    for seg in segments:
        if seg["t0"] > times[-1]:
            break
        t0, t1 = seg["t0"], seg["t1"]
        if t1 <= t0:
            continue
        last = seg is segments[-1]
        sel = (times >= t0) & ((times < t1) | last)
        te = times[sel]
        t_stop = min(t1, times[-1])  # nothing is read past the last sample
        if t_stop > t0:
            sol = solve_ivp(lambda t, z: A @ z + B * u_at(seg, t), (t0, t_stop), xs, method="DOP853",
                            dense_output=True, rtol=1e-12, atol=1e-9 * max(1.0, abs(u_rest)))
            xs = sol.y[:, -1]
            if len(te):
                out[sel] = (C @ sol.sol(te))[0] + D[0, 0] * np.array([u_at(seg, t) for t in te])
        elif len(te):  # the last sample at the segment's start
            out[sel] = (C @ xs)[0]
    return out


def parse_pairs(items, conv):
    out = {}
    for item in items or []:
        k, v = item.split("=", 1)
        out[k.strip()] = conv(v.strip())
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rate", type=float, required=True, help="sampling rate (Hz); samples at i / rate")
    ap.add_argument("--duration", type=float, required=True, help="record length (s)")
    ap.add_argument("--acc", action="append", help="NAME=receiver|slide,u,v (m)")
    ap.add_argument("--marker", action="append", help="NAME=receiver|slide,u,v (m)")
    ap.add_argument("--channels", required=True, help="comma-separated channels")
    ap.add_argument("--lowpass", action="append", help="CHANNEL=f_c,order")
    ap.add_argument("--delay", action="append", help="CHANNEL=seconds")
    ap.add_argument("--time-offset", type=float, default=0.0,
                    help="the sample at t holds the sensor at t + offset (s), as recoil synth's")
    ap.add_argument("--declare", action="store_true", help="write the # lowpass / # delay declarations")
    ap.add_argument("--sigma", action="append", help="CHANNEL=sigma, or acc=sigma for every accelerometer (SI)")
    ap.add_argument("--noise-seed", type=int, help="add Gaussian noise of --sigma (numpy default_rng(seed))")
    ap.add_argument("--rtol", type=float, default=1e-12)
    ap.add_argument("--atol", type=float, default=1e-14)
    ap.add_argument("--set", action="append", default=[], help="section.key=value (scipy_model.py)")
    ap.add_argument("--events", action="store_true", help="print the reference's events on stderr")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args(argv)

    params = scipy_model.default_params()
    for s in a.set:
        scipy_model.set_param(params, s)
    model = scipy_model.Model(params)
    points = {}
    for item in (a.acc or []) + (a.marker or []):
        name, rest = item.split("=", 1)
        body, u, v = rest.split(",")
        points[name] = (body, float(u), float(v))
    channels = [c.strip() for c in a.channels.split(",")]
    lowpass = parse_pairs(a.lowpass, lambda v: (float(v.split(",")[0]), int(v.split(",")[1])))
    delay = parse_pairs(a.delay, float)
    sigma = parse_pairs(a.sigma, float)

    n = int(round(a.duration * a.rate)) + 1
    t = np.arange(n) / a.rate
    segments = []
    res = scipy_model.simulate(params, rtol=a.rtol, atol=a.atol, t_out=np.array([0.0]), segments=segments)
    if a.events:
        for name, te in res["events"]:
            print(f"event {name} {te!r}", file=sys.stderr)
    values = [read(model, segments, points, c, t + a.time_offset - delay.get(c, 0.0), lowpass.get(c))
              for c in channels]

    rng = np.random.default_rng(a.noise_seed) if a.noise_seed is not None else None
    lines = [f"# note: bench/scipy_sensors.py reference, noise seed {a.noise_seed}"]
    for name, (body, u, v) in points.items():
        kind = "acc" if any(c.startswith(f"acc.{name}.") for c in channels) else "marker"
        lines.append(f"# {kind}.{name}: {body} {u!r} {v!r}")
    for k, c in enumerate(channels):
        sd = sigma.get(c, sigma.get("acc") if c.startswith("acc.") else None)
        if sd is not None:
            lines.append(f"# sigma.{c}: {sd!r}")
            if rng is not None:
                values[k] = values[k] + sd * rng.standard_normal(n)
        if a.declare and c in lowpass:
            lines.append(f"# lowpass.{c}: {lowpass[c][0]!r} Hz, order {lowpass[c][1]}")
        if a.declare and c in delay:
            lines.append(f"# delay.{c}: {delay[c]!r} s")
    lines.append(",".join(["t"] + channels))
    for i in range(n):
        lines.append(",".join([repr(float(t[i]))] + [repr(float(v[i])) for v in values]))
    with open(a.output, "w") as f:
        f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
