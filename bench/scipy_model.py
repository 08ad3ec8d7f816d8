#!/usr/bin/python3
"""Independent reference implementation of docs/model.md with scipy.

Written from docs/model.md, docs/parameters.md and the seed paper (section 5) only, never from the
C++ sources, so that it can cross-check them (bench/compare_scipy.py).

Model (SI units throughout), q = [phi, x_r, y_r, s]:
  free slide (4 DOF):   A(q) q'' = b(q, q', t)       A: paper section 5; b: docs/model.md
                                                     (corrected b3: 2 m_s phi' s' cos phi)
  locked slide (3 DOF): A[0:3,0:3](phi, s=0) q3'' = b[0:3](s = s' = 0)
  breech force:  P_s(tau) = P_max (tau/t_m) exp(1 - tau/t_m) for 0 < tau <= t_e, Q = kappa_Q P_s
  unlock at tau_u with P_s(tau_u) = F_0; return to battery at s = 0 from above, perfectly
  plastic: v3+ = A33^-1 (A[0:3, 0:4] q'-).
The contact regions (backstop s >= s_max - e_1, front zone s < e_2) are discrete flags set at
the switching events; the integrator is restarted at every event and breakpoint.

Usage:
  /usr/bin/python3 bench/scipy_model.py --shots 4 --rtol 1e-10 --atol 1e-12 --dt-out 1e-5 -o out.csv
  ... --set spring.F_0=0 --set breech.P_max=10320 --energy --metrics
"""

import argparse
import copy
import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

G = 9.81  # m/s^2 (docs/parameters.md)
# The return-to-battery event (s = 0 from above) is armed once s has risen to S_ARM after
# unlocking: at unlock s = s' = 0 and s'' can be slightly negative for a fraction of a
# microsecond (P_s has only just reached F_0 while the receiver is pushed forward by
# F_0 - Q), so s dips by ~1e-13 m before the slide moves rearward; that dip is not a return.
S_ARM = 1e-9  # m

# Embedded P-64 defaults (docs/parameters.md), sections as in docs/interface.md.
DEFAULTS = {
    "pistol": {"m_r": 0.420, "m_s": 0.240, "J_r": 7.0e-4, "J_s": 5.0e-4,
               "a": 0.035, "b": -0.015, "c": 0.005},
    "spring": {"k": 1000.0, "F_0": 40.0},
    "slide": {"s_max": 0.030, "e_1": 0.002, "e_2": 0.002,
              "k_c1": 5.0e7, "b_c1": 1500.0, "b_c2": 150.0},
    "hand": {"k_hx": 1000.0, "k_hy": 5000.0, "k_hphi": 20.0,
             "b_hx": 200.0, "b_hy": 150.0, "b_hphi": 0.5},
    "breech": {"model": "pulse", "P_max": 8600.0, "t_m": 1.1e-4, "t_e": 3.75e-4,
               "kappa_Q": 0.12},
    "series": {"shots": 1, "interval": 0.25},
    "solver": {"rtol": 1e-8, "atol": 1e-10},
}

COLUMNS = ["t", "phi", "x_r", "y_r", "s", "x_s", "y_s", "dphi", "dx_r", "dy_r", "ds",
           "F_h", "F_v", "M_h", "P_s", "Q", "mode"]

# A few units accepted in --set values ("30 mm", "8.6 kN").
_UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "s": 1.0, "ms": 1e-3, "us": 1e-6, "kg": 1.0,
          "g": 1e-3, "N": 1.0, "kN": 1e3, "N/m": 1.0, "kN/m": 1e3, "rad": 1.0,
          "deg": math.pi / 180.0, "MPa": 1e6}


def default_params():
    return copy.deepcopy(DEFAULTS)


def set_param(params, assignment):
    """Apply 'section.key=value' to params (in place)."""
    if "=" not in assignment or "." not in assignment.split("=", 1)[0]:
        raise ValueError(f"--set expects section.key=value, got '{assignment}'")
    lhs, val = assignment.split("=", 1)
    sec, key = lhs.strip().split(".", 1)
    if sec not in params or key not in params[sec]:
        raise ValueError(f"unknown key '{lhs}'")
    old = params[sec][key]
    if isinstance(old, str):
        params[sec][key] = val.strip()
        return
    parts = val.strip().split()
    x = float(parts[0])
    if len(parts) == 2:
        if parts[1] not in _UNITS:
            raise ValueError(f"unknown unit in '{assignment}'")
        x *= _UNITS[parts[1]]
    elif len(parts) > 2:
        raise ValueError(f"bad value in '{assignment}'")
    params[sec][key] = int(x) if isinstance(old, int) and key == "shots" else x


class Model:
    """Flat, read-only view of the parameters plus the physics (mass matrix, forces)."""

    def __init__(self, params):
        p = params
        for sec in ("pistol", "spring", "slide", "hand", "breech"):
            for k, v in p[sec].items():
                setattr(self, k, v)
        if p["breech"]["model"] != "pulse":
            raise ValueError("only breech.model = \"pulse\" is implemented here")
        self.shots = int(p["series"]["shots"])
        self.interval = float(p["series"]["interval"])
        self.g = G
        self.M = self.m_r + self.m_s
        self.J = self.J_r + self.J_s
        self.s_c = self.s_max - self.e_1  # backstop contact begins here

    # --- breech force -------------------------------------------------------------
    def P_s(self, tau):
        if tau <= 0.0 or tau > self.t_e:
            return 0.0
        r = tau / self.t_m
        return self.P_max * r * math.exp(1.0 - r)

    def tau_unlock(self):
        """First tau in (0, t_e] with P_s(tau) = F_0, or None if P_s never reaches F_0."""
        if self.F_0 <= 0.0:
            return 0.0
        t_peak = min(self.t_m, self.t_e)  # P_s rises monotonically on (0, t_m]
        f = lambda tau: self.P_max * (tau / self.t_m) * math.exp(1.0 - tau / self.t_m) - self.F_0
        if f(t_peak) < 0.0:
            return None
        return brentq(f, 0.0, t_peak, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)

    # --- mass matrix (paper sec. 5) ----------------------------------------------------
    def A(self, phi, s):
        c, sn = math.cos(phi), math.sin(phi)
        m, bs, a = self.m_s, self.b + s, self.a
        A12 = m * (a * c - bs * sn)
        A13 = -m * (bs * c + a * sn)
        A14 = m * a
        return np.array([[self.J + m * (bs * bs + a * a), A12, A13, A14],
                         [A12, self.M, 0.0, m * c],
                         [A13, 0.0, self.M, -m * sn],
                         [A14, m * c, -m * sn, m]])

    # --- force vector (docs/model.md) --------------------------------------------------------
    def b_vec(self, q, qd, P, in_contact, in_front):
        phi, x, y, s = q
        dphi, dx, dy, ds = qd
        c, sn = math.cos(phi), math.sin(phi)
        m, bs, a = self.m_s, self.b + s, self.a
        F = P - self.kappa_Q * P  # P_s - Q
        b1 = (-2.0 * m * bs * dphi * ds + m * self.g * (bs * c + a * sn)
              + (a - self.c) * F - self.k_hphi * phi - self.b_hphi * dphi)
        b2 = (2.0 * m * dphi * ds * sn + m * (bs * c + a * sn) * dphi * dphi
              + F * c - self.k_hx * x - self.b_hx * dx)
        b3 = (2.0 * m * dphi * ds * c + m * (a * c - bs * sn) * dphi * dphi
              - self.M * self.g - F * sn - self.k_hy * y - self.b_hy * dy)
        Fc = 0.0
        if in_contact:
            Fc += -self.k_c1 * (s - self.s_c) - self.b_c1 * ds
        if in_front:
            Fc += -self.b_c2 * ds
        b4 = Fc + m * bs * dphi * dphi + m * self.g * sn - (self.F_0 + self.k * s) + P
        return np.array([b1, b2, b3, b4])

    def initial_state(self):
        """Static equilibrium in battery: x_r0 = 0, y_r0 = -(m_r+m_s) g / k_hy, phi0 from
        k_hphi phi0 = m_s g (b cos phi0 + a sin phi0)."""
        f = lambda p: self.k_hphi * p - self.m_s * self.g * (self.b * math.cos(p) + self.a * math.sin(p))
        phi0 = brentq(f, -1.0, 1.0, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
        return np.array([phi0, 0.0, -self.M * self.g / self.k_hy, 0.0, 0.0, 0.0, 0.0, 0.0])

    # --- energy bookkeeping (check only) -----------------------------------------------
    def kinetic(self, y8):
        qd = y8[4:8]
        return 0.5 * qd @ self.A(y8[0], y8[3]) @ qd

    def potential(self, y8, in_contact):
        phi, x, y, s = y8[0:4]
        y_s = y - (self.b + s) * math.sin(phi) + self.a * math.cos(phi)
        V = (self.m_r * self.g * y + self.m_s * self.g * y_s
             + 0.5 * (self.k_hx * x * x + self.k_hy * y * y + self.k_hphi * phi * phi)
             + 0.5 * self.k * s * s + self.F_0 * s)
        if in_contact:
            V += 0.5 * self.k_c1 * (s - self.s_c) ** 2
        return V


def _rhs_free(model, t_shot, pulse, in_contact, in_front, energy):
    A_of, b_of, Ps = model.A, model.b_vec, model.P_s

    def f(t, y):
        q, qd = y[0:4], y[4:8]
        P = Ps(t - t_shot) if pulse else 0.0
        qdd = np.linalg.solve(A_of(q[0], q[3]), b_of(q, qd, P, in_contact, in_front))
        out = np.empty(len(y))
        out[0:4] = qd
        out[4:8] = qdd
        if energy:
            out[8:] = _powers(model, y, P, in_contact, in_front)
        return out
    return f


def _rhs_locked(model, t_shot, pulse, energy):
    A_of, b_of, Ps = model.A, model.b_vec, model.P_s

    def f(t, y):
        q = np.array([y[0], y[1], y[2], 0.0])
        qd = np.array([y[3], y[4], y[5], 0.0])
        P = Ps(t - t_shot) if pulse else 0.0
        A = A_of(q[0], 0.0)
        b = b_of(q, qd, P, False, False)
        qdd = np.linalg.solve(A[0:3, 0:3], b[0:3])
        out = np.empty(len(y))
        out[0:3] = y[3:6]
        out[3:6] = qdd
        if energy:
            y8 = np.array([y[0], y[1], y[2], 0.0, y[3], y[4], y[5], 0.0])
            out[6:] = _powers(model, y8, P, False, False)
        return out
    return f


def _powers(model, y8, P, in_contact, in_front):
    """[power of P_s, power of Q, dissipated power] (W)."""
    phi, x, y, s, dphi, dx, dy, ds = y8[0:8]
    c, sn = math.cos(phi), math.sin(phi)
    v_bore_receiver = (model.a - model.c) * dphi + c * dx - sn * dy  # receiver bore point along i2
    W_P = P * (v_bore_receiver + ds)
    W_Q = -model.kappa_Q * P * v_bore_receiver
    D = model.b_hphi * dphi ** 2 + model.b_hx * dx ** 2 + model.b_hy * dy ** 2
    if in_contact:
        D += model.b_c1 * ds ** 2
    if in_front:
        D += model.b_c2 * ds ** 2
    return np.array([W_P, W_Q, D])


def _ev(fun, terminal, direction):
    fun.terminal = terminal
    fun.direction = direction
    return fun


class OutOfBattery(RuntimeError):
    pass


def simulate(params, shots=None, rtol=None, atol=None, t_out=None, dt_out=1e-5,
             method="DOP853", energy=False, max_step=np.inf, lockup="momentum", segments=None):
    """Run the firing series.

    Returns dict: columns (name -> ndarray on t_out), events (list of (name, t)),
    nfev (RHS evaluations), extrema (non-terminal extremum events), energy (if requested).
    t_out defaults to k*dt_out over [0, shots*interval]. Raises OutOfBattery.
    lockup="momentum" is docs/model.md; "velocity" (keep phi', x_r', y_r', drop s') exists only
    to diagnose other implementations, it is not the model.
    segments: a list to which every integrated segment is appended as a dict (t0, t1, its dense
    output sol(t) of the segment's state (6 components locked, 8 free), mode, pulse, t_shot,
    contact, front): the equations in force on [t0, t1) (bench/scipy_sensors.py).
    """
    model = Model(params)
    nshots = int(shots if shots is not None else model.shots)
    rtol = float(rtol if rtol is not None else params["solver"]["rtol"])
    atol = float(atol if atol is not None else params["solver"]["atol"])
    T_end = nshots * model.interval
    if t_out is None:
        n = int(round(T_end / dt_out))
        t_out = np.arange(n + 1) * dt_out
    t_out = np.asarray(t_out, dtype=float)

    tau_u = model.tau_unlock()
    # Breakpoints: (time, order, kind, shot index); order resolves coincident times.
    bps = []
    for k in range(nshots):
        tk = k * model.interval
        bps.append((tk, 0, "shot", k))
        if tau_u is not None and tau_u <= model.t_e:
            bps.append((tk + tau_u, 1, "unlock", k))
        bps.append((tk + model.t_e, 2, "bullet_exit", k))
    bps.append((T_end, 3, "end", -1))
    bps.sort()

    y = model.initial_state()          # full 8-state [q, q']
    mode = 0                           # 0 locked, 1 free
    in_contact = in_front = False
    armed = False                      # battery event armed once s reached S_ARM
    has_front = model.e_2 > 0.0        # e_2 = 0: no front zone at all
    pulse = False
    t_shot = 0.0
    shot_idx = -1
    t = 0.0
    events = []
    extrema = []                       # (kind, t, value, shot)
    nfev = 0
    nseg = 0
    E = np.zeros(3)                    # accumulated [W_P, W_Q, D] (energy mode)
    lockup_loss = 0.0
    E0 = model.kinetic(y) + model.potential(y, False) if energy else 0.0

    out = np.full((len(t_out), 16), np.nan)  # columns after t
    gi = 0                                   # next grid index to fill

    def record_samples(ts, ys8, m_, P_vals):
        phi, x, yr, s, dphi, dx, dy, ds = ys8
        c, sn = np.cos(phi), np.sin(phi)
        cols = [phi, x, yr, s,
                x + (model.b + s) * c + model.a * sn,
                yr - (model.b + s) * sn + model.a * c,
                dphi, dx, dy, ds,
                model.k_hx * x + model.b_hx * dx,
                model.k_hy * yr + model.b_hy * dy,
                model.k_hphi * phi + model.b_hphi * dphi,
                P_vals, model.kappa_Q * P_vals, np.full_like(phi, m_)]
        return np.vstack(cols).T

    bp_i = 0
    while True:
        # Process all breakpoints due at t.
        while bp_i < len(bps) and bps[bp_i][0] <= t:
            tb, _, kind, k = bps[bp_i]
            bp_i += 1
            if kind == "end":
                break
            if kind == "shot":
                if mode != 0:
                    raise OutOfBattery(f"out of battery at shot {k + 1}, t = {tb:.6g} s")
                pulse, t_shot, shot_idx = True, tb, k
            elif kind == "unlock":
                mode = 1
                in_contact = y[3] >= model.s_c
                in_front = has_front and y[3] < model.e_2
                armed = False
            elif kind == "bullet_exit":
                pulse = False
            events.append((kind, tb))
        if t >= T_end or bp_i >= len(bps):
            break
        t_next = bps[bp_i][0]

        # Events for the current region.
        evs, names = [], []
        if mode == 1:
            sc, e2 = model.s_c, model.e_2
            if in_contact:
                evs.append(_ev(lambda t_, y_: y_[3] - sc, True, -1)); names.append("backstop_release")
            else:
                evs.append(_ev(lambda t_, y_: y_[3] - sc, True, +1)); names.append("backstop_contact")
            if in_front:
                evs.append(_ev(lambda t_, y_: y_[3] - e2, True, +1)); names.append("front_zone_exit")
            elif has_front:
                evs.append(_ev(lambda t_, y_: y_[3] - e2, True, -1)); names.append("front_zone_entry")
            if armed:
                evs.append(_ev(lambda t_, y_: y_[3], True, -1)); names.append("battery")
            else:
                evs.append(_ev(lambda t_, y_: y_[3] - S_ARM, True, +1)); names.append("arm")
            evs.append(_ev(lambda t_, y_: y_[7], False, -1)); names.append("max_travel")
            i_dphi, i_dx = 4, 5
            y0 = y.copy()
            f = _rhs_free(model, t_shot, pulse, in_contact, in_front, energy)
        else:
            i_dphi, i_dx = 3, 4
            y0 = np.array([y[0], y[1], y[2], y[4], y[5], y[6]])
            f = _rhs_locked(model, t_shot, pulse, energy)
        evs.append(_ev(lambda t_, y_, i=i_dphi: y_[i], False, -1)); names.append("phi_peak")
        evs.append(_ev(lambda t_, y_, i=i_dx: y_[i], False, -1)); names.append("x_r_peak")
        if energy:
            y0 = np.concatenate([y0, np.zeros(3)])

        # Grid points inside [t, t_next) (the last segment also takes t_next = T_end); t_next
        # itself is always evaluated, it gives the end state when no terminal event occurs.
        last = t_next >= T_end
        gj = gi
        while gj < len(t_out) and (t_out[gj] < t_next or (last and t_out[gj] <= t_next)):
            gj += 1
        t_grid = t_out[gi:gj]
        appended = not (len(t_grid) and t_grid[-1] == t_next)
        t_eval = np.append(t_grid, t_next) if appended else t_grid
        if t_eval[0] < t:  # guard against round-off at the segment start
            t_eval = np.maximum(t_eval, t)

        sol = solve_ivp(f, (t, t_next), y0, method=method, t_eval=t_eval,
                        events=evs, rtol=rtol, atol=atol, max_step=max_step,
                        dense_output=segments is not None)
        nseg += 1
        if sol.status < 0:
            raise RuntimeError(f"integration failed after t = {t}: {sol.message}")
        nfev += sol.nfev

        # End state of the segment: the terminal event, else the breakpoint t_next.
        term_name = None
        for j, nm in enumerate(names):
            if evs[j].terminal and len(sol.t_events[j]):
                t_end_seg = float(sol.t_events[j][0])
                yend = sol.y_events[j][0].copy()
                term_name = nm
        for j, nm in enumerate(names):
            if not evs[j].terminal:
                for te, ye in zip(sol.t_events[j], sol.y_events[j]):
                    idx = {"phi_peak": 0, "x_r_peak": 1, "max_travel": 3}[nm]
                    extrema.append((nm, float(te), float(ye[idx]), shot_idx))
        if term_name is None:
            t_end_seg = float(t_next)
            if sol.t[-1] != t_next:
                raise RuntimeError(f"segment did not reach t = {t_next}")
            yend = sol.y[:, -1].copy()
            nkeep = len(t_grid)
        else:
            nkeep = int(np.count_nonzero(sol.t[:len(t_grid)] < t_end_seg)) if len(sol.t) else 0
            nkeep = min(nkeep, len(t_grid))

        if segments is not None:
            segments.append({"t0": t, "t1": t_end_seg, "sol": sol.sol, "mode": mode, "pulse": pulse,
                             "t_shot": t_shot, "contact": in_contact, "front": in_front})

        # Samples on the output grid.
        if nkeep:
            ts, ys = sol.t[:nkeep], sol.y[:, :nkeep]
            if mode == 1:
                ys8 = ys[0:8]
            else:
                z = np.zeros(len(ts))
                ys8 = np.vstack([ys[0], ys[1], ys[2], z, ys[3], ys[4], ys[5], z])
            P_vals = np.array([model.P_s(tt - t_shot) if pulse else 0.0 for tt in ts])
            out[gi:gi + nkeep] = record_samples(ts, ys8, mode, P_vals)
            gi += nkeep

        # Map the end state back to the full 8-state.
        if mode == 1:
            y = yend[0:8].copy()
            if energy:
                E += yend[8:11]
        else:
            y = np.array([yend[0], yend[1], yend[2], 0.0, yend[3], yend[4], yend[5], 0.0])
            if energy:
                E += yend[6:9]
        t = t_end_seg

        # Switching events: flip region flags, or lock up.
        if term_name is not None:
            if term_name != "arm":
                events.append((term_name, t))
            if term_name == "backstop_contact":
                in_contact = True
            elif term_name == "backstop_release":
                in_contact = False
            elif term_name == "arm":
                armed = True
            elif term_name == "front_zone_exit":
                in_front = False
            elif term_name == "front_zone_entry":
                in_front = True
            elif term_name == "battery":
                T_minus = model.kinetic(y) if energy else 0.0
                A = model.A(y[0], 0.0)
                p3 = A[0:3, :] @ y[4:8]
                v3 = np.linalg.solve(A[0:3, 0:3], p3) if lockup == "momentum" else y[4:7]
                y = np.array([y[0], y[1], y[2], 0.0, v3[0], v3[1], v3[2], 0.0])
                if energy:
                    lockup_loss += T_minus - model.kinetic(y)
                mode, in_contact, in_front, armed = 0, False, False, False

    cols = {"t": t_out}
    for j, name in enumerate(COLUMNS[1:]):
        cols[name] = out[:, j]
    res = {"columns": cols, "events": events, "nfev": nfev, "segments": nseg,
           "extrema": extrema, "tau_unlock": tau_u, "rtol": rtol, "atol": atol,
           "phi0": model.initial_state()[0]}
    if energy:
        E1 = model.kinetic(y) + model.potential(y, in_contact)
        W_P, W_Q, D = E
        res["energy"] = {"E0": E0, "E_end": E1, "W_P": W_P, "W_Q": W_Q, "dissipated": D,
                         "lockup_loss": lockup_loss,
                         "residual": (E1 - E0) - (W_P + W_Q - D - lockup_loss)}
    return res


def metrics(res, params, shots):
    """Per-shot figures used by the docs/parameters.md checks (from events, extremum events, grid)."""
    c = res["columns"]
    t = c["t"]
    interval = params["series"]["interval"]
    t_e = params["breech"]["t_e"]
    out = []
    ev = res["events"]
    for k in range(shots):
        tk = k * interval
        i0 = int(np.searchsorted(t, tk - 1e-12))
        phi_pre, x_pre = c["phi"][i0], c["x_r"][i0]
        win = (t >= tk) & (t < tk + interval)
        ext = [e for e in res["extrema"] if e[3] == k]
        phi_pk = max([e[2] for e in ext if e[0] == "phi_peak"] + [c["phi"][win].max()])
        t_phi = [e[1] for e in ext if e[0] == "phi_peak" and e[2] == phi_pk]
        x_pk = max([e[2] for e in ext if e[0] == "x_r_peak"] + [c["x_r"][win].max()])
        s_pk = [(e[2], e[1]) for e in ext if e[0] == "max_travel"]
        s_pk = max(s_pk) if s_pk else (c["s"][win].max(), float("nan"))
        batt = [te for nm, te in ev if nm == "battery" and tk <= te < tk + interval]
        out.append({
            "shot": k + 1, "x_r_before": x_pre, "phi_pre": phi_pre,
            "phi_max": phi_pk - phi_pre, "t_phi_max": (t_phi[0] - tk) if t_phi else float("nan"),
            "x_r_max": x_pk - x_pre, "s_peak": s_pk[0], "t_s_peak": s_pk[1] - tk,
            "t_battery": (batt[0] - tk) if batt else float("nan"),
        })
    return out


def exit_state(params, rtol=1e-10, atol=1e-12):
    """x_r and phi change from the pre-shot state at the first bullet exit (exact time)."""
    te = params["breech"]["t_e"]
    r = simulate(params, shots=1, rtol=rtol, atol=atol, t_out=np.array([0.0, te]))
    c = r["columns"]
    return c["x_r"][1] - c["x_r"][0], c["phi"][1] - c["phi"][0]


def write_npy(path, cols):
    """The columns as recoil's .npy: a structured array, doubles, mode int8."""
    a = np.empty(len(cols["t"]), dtype=[(n, "|i1" if n == "mode" else "<f8") for n in COLUMNS])
    for n in COLUMNS:
        a[n] = cols[n]
    np.save(path, a)


def write_csv(path, cols):
    if path is not None and path.endswith(".npy"):
        return write_npy(path, cols)
    data = np.vstack([cols[n] for n in COLUMNS]).T
    fh = sys.stdout if path in (None, "-") else open(path, "w")
    try:
        fh.write(",".join(COLUMNS) + "\n")
        for row in data:
            fh.write(",".join("%.17g" % v if j < 16 else "%d" % v for j, v in enumerate(row)) + "\n")
    finally:
        if fh is not sys.stdout:
            fh.close()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--shots", type=int, default=None)
    ap.add_argument("--rtol", type=float, default=None)
    ap.add_argument("--atol", type=float, default=None)
    ap.add_argument("--dt-out", type=float, default=1e-5)
    ap.add_argument("--method", default="DOP853", choices=["DOP853", "RK45"])
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    ap.add_argument("-o", "--output", default=None, help="CSV file (default stdout); NAME.npy: a NumPy array")
    ap.add_argument("--energy", action="store_true", help="print the energy balance")
    ap.add_argument("--metrics", action="store_true", help="print per-shot metrics")
    args = ap.parse_args(argv)
    params = default_params()
    try:
        for s in args.set:
            set_param(params, s)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    shots = args.shots if args.shots is not None else int(params["series"]["shots"])
    t0 = time.perf_counter()
    try:
        res = simulate(params, shots=shots, rtol=args.rtol, atol=args.atol,
                       dt_out=args.dt_out, method=args.method, energy=args.energy)
    except OutOfBattery as e:
        print(f"error: {e}", file=sys.stderr)
        return 3
    wall = time.perf_counter() - t0
    write_csv(args.output, res["columns"])
    for name, te in res["events"]:
        print(f"event {name:18s} t = {te:.12g} s", file=sys.stderr)
    print(f"rhs_evaluations {res['nfev']}  segments {res['segments']}  wall_time_s {wall:.3f}",
          file=sys.stderr)
    if args.metrics:
        for m in metrics(res, params, shots):
            print("shot %d: x_r before %.4f mm, peak climb %.4f deg at %.3f ms, x_r max %.4f mm, "
                  "s peak %.4f mm at %.4f ms, battery %.4f ms"
                  % (m["shot"], m["x_r_before"] * 1e3, math.degrees(m["phi_max"]),
                     m["t_phi_max"] * 1e3, m["x_r_max"] * 1e3, m["s_peak"] * 1e3,
                     m["t_s_peak"] * 1e3, m["t_battery"] * 1e3), file=sys.stderr)
    if args.energy:
        e = res["energy"]
        print("energy: E_end-E0 %.12g J, W_P %.12g J, W_Q %.12g J, dissipated %.12g J, "
              "lock-up loss %.12g J, residual %.3e J" % (e["E_end"] - e["E0"], e["W_P"], e["W_Q"],
                                                       e["dissipated"], e["lockup_loss"], e["residual"]),
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
