"""Wall time of one control step: ``stribeck.simulate`` against the same loop in plain Python.

Usage::

    python benches/simulate.py [--steps N] [--repeat R] [--python-steps M] [--no-record]

Scenario: ``paper_table1()`` as it comes (free inertia: controller ``"none"``,
compensation ``"dob_rtob"``, ideal current source, ts = 1e-4 s, 10 plant
substeps, current limit 2 A) under ``scenarios.pulse`` (0.01 N*m from 0.1 s
for 0.1 s), ``N`` control steps (default 1e6, i.e. 100 s).

1. ``stribeck.simulate`` is timed with ``time.perf_counter`` (median over
   ``R`` repeats after one warm-up). ``result.loop_seconds`` is the wall time
   of the Rust loop alone, measured inside the extension (it includes writing
   the 20 recorded signals); ``total - loop`` is the cost of the Python call
   (argument checks, config parsing, array conversion, the result dataclass).
2. The same loop written in plain Python (floats only, no numpy inside the
   loop) runs ``M`` steps (default 20000); its time is scaled per step. It
   mirrors crates/stribeck-core/src: closed_loop.rs (timeline), sensor.rs
   (ideal, no noise), controller.rs (torque mode, dob_rtob, clamp),
   dob.rs/rtob.rs (zoh pseudo-differentiation form), friction.rs (ramp model),
   motor.rs (exact ZOH of the linear part via the same scaled Taylor series,
   Coulomb held per substep, stick / stop-at-zero rule). Its omega trajectory
   is compared with stribeck's.
3. Recording at memory speed (``benches/_recording.py``): the loop with
   ``signals=[]``, with 4 signals and with all of them, against
   ``np.copyto`` writing as many bytes into fresh arrays, rounds
   interleaved; the ratio (recording - no record) / copyto (target <= 1.5).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import sys
import time

import stribeck

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _recording  # noqa: E402  (benches/_recording.py, shared with batch.py)

try:
    import resource
except ImportError:  # not on Windows
    resource = None


def _minor_faults():
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt if resource else 0


# --------------------------------------------------------------------------
# Exact ZOH discretisation, as motor.rs builds it (done once, not timed).
# --------------------------------------------------------------------------


def _matmul(a, b):
    """``a @ b`` with nalgebra's summation order for small static matrices:
    ``c[i][j] = ((a[i][0]*b[0][j] + a[i][1]*b[1][j]) + ...)``."""
    n, m, p = len(a), len(b), len(b[0])
    out = [[0.0] * p for _ in range(n)]
    for i in range(n):
        for j in range(p):
            s = a[i][0] * b[0][j]
            for k in range(1, m):
                s = a[i][k] * b[k][j] + s
            out[i][j] = s
    return out


def _expm(m):
    """motor.rs ``expm``: scale to a row-sum norm <= 1/2, 20 Taylor terms, square back."""
    n = len(m)
    norm = 0.0
    for row in m:
        s = 0.0
        for v in row:
            s += abs(v)
        norm = max(norm, s)
    squarings, scale = 0, 1.0
    while norm * scale > 0.5 and squarings < 64:
        scale *= 0.5
        squarings += 1
    a = [[v * scale for v in row] for row in m]
    term = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
    total = [row[:] for row in term]
    for k in range(1, 21):
        term = [[v / float(k) for v in row] for row in _matmul(term, a)]
        total = [[s + t for s, t in zip(rs, rt)] for rs, rt in zip(total, term)]
    for _ in range(squarings):
        total = _matmul(total, total)
    return total


def _discrete_ideal(inertia, torque_constant, viscous, h):
    """``(phi, gamma)`` of ``[theta, omega]`` over one substep ``h`` for
    ``J domega/dt = Kt*i - B*omega + tau`` (``tau`` = external minus Coulomb),
    from the 6x6 block exponential exactly as motor.rs does it."""
    N = 4
    a = [[0.0] * N for _ in range(N)]
    b = [[0.0] * 2 for _ in range(N)]
    a[0][1] = 1.0
    a[1][1] = -viscous / inertia
    b[1][0] = torque_constant / inertia
    b[1][1] = 1.0 / inertia
    m = [[0.0] * 6 for _ in range(6)]
    for r in range(N):
        for c in range(N):
            m[r][c] = a[r][c] * h
        for c in range(2):
            m[r][N + c] = b[r][c] * h
    e = _expm(m)
    phi = [[e[r][c] for c in range(2)] for r in range(2)]
    gamma = [[e[r][N + c] for c in range(2)] for r in range(2)]
    return phi, gamma


def _discrete_closed_form(inertia, torque_constant, viscous, h):
    """The same matrices in closed form (a cross-check of the Taylor series)."""
    alpha = viscous / inertia
    one_minus_e = -math.expm1(-alpha * h)  # 1 - exp(-alpha*h)
    s1 = one_minus_e / alpha  # int_0^h exp(-alpha*t) dt
    # int_0^h s1(t) dt = (x - 1 + exp(-x))/alpha^2 = h^2 sum_{n>=2} (-x)^(n-2)/n!, x = alpha*h
    # (summed as a series: h - s1 would cancel most of its digits)
    x = alpha * h
    s2, term = 0.0, 0.5
    for n in range(3, 20):
        s2 += term
        term *= -x / n
    s2 *= h * h
    phi = [[1.0, s1], [0.0, 1.0 - one_minus_e]]
    gamma = [[torque_constant / inertia * s2, s2 / inertia], [torque_constant / inertia * s1, s1 / inertia]]
    return phi, gamma


# --------------------------------------------------------------------------
# The plain-Python loop.
# --------------------------------------------------------------------------


def _parameters(cfg):
    """Everything the loop needs, as floats, built as the Rust configs build it."""
    assert cfg.motor.electrical == "ideal" and cfg.controller == "none" and cfg.compensation == "dob_rtob"
    assert cfg.sensor.counts_per_revolution == 0 and cfg.sensor.velocity == "ideal"
    assert cfg.sensor.velocity_filter_cutoff is None and not cfg.sensor.computation_delay
    assert cfg.sensor.current_noise == 0.0 and cfg.sensor.velocity_noise == 0.0
    assert cfg.observer.method == "zoh"
    fr, model = cfg.friction, cfg.model
    for f in (fr, model):  # Coulomb + viscous only: no Stribeck bump
        assert f.static is None and f.static_negative is None
    m = cfg.motor
    ts, substeps = cfg.ts, cfg.substeps
    h = ts / substeps
    j, kt = m.inertia, m.torque_constant

    r = stribeck._native.resolve(cfg)  # the core's defaults (Jn, Ktn, the negative direction, ...)
    p = {}
    # plant friction (magnitudes per direction; breakaway = Coulomb)
    p["tc_pos"], p["tc_neg"] = r["friction.coulomb"], r["friction.coulomb_negative"]
    p["ts_pos"] = p["tc_pos"]
    p["ts_neg"] = p["tc_neg"]
    b_pos, b_neg = r["friction.viscous"], r["friction.viscous_negative"]
    p["b_pos"], p["b_neg"] = b_pos, b_neg
    p["kt"] = kt
    p["forward"] = _discrete_ideal(j, kt, b_pos, h)
    p["backward"] = _discrete_ideal(j, kt, b_neg, h)
    p["substeps"] = substeps
    # observers (dob.rs, zoh): (a, b_now, b_prev, c) as the core discretises them
    jn, ktn = r["observer.nominal_inertia"], r["observer.nominal_torque_constant"]
    p["dob"] = stribeck._native.observer_coefficients(jn, r["observer.cutoff"], ts, "zoh")
    p["rtob"] = stribeck._native.observer_coefficients(jn, r["observer.reaction_cutoff"], ts, "zoh")
    p["ktn"] = ktn
    p["inv_ktn"] = 1.0 / ktn
    # controller's friction model (friction.rs FrictionModel, no Stribeck)
    p["m_tc_pos"], p["m_tc_neg"] = r["friction_model.coulomb"], r["friction_model.coulomb_negative"]
    p["m_b_pos"], p["m_b_neg"] = r["friction_model.viscous"], r["friction_model.viscous_negative"]
    p["inv_eps"] = 1.0 / r["friction_model.zero_speed_band"]
    p["limit"] = r["current_limit"]
    return p


def python_loop(p, tau_ext, steps):
    """``steps`` control periods; returns one tuple per period with the fields
    of closed_loop.rs ``Sample`` that this scenario produces:
    ``(theta, omega, i_ref, tau_dis_hat, tau_ext_hat, tau_fric, tau_ext)``."""
    (f00, f01), (f10, f11) = p["forward"][0]
    (fg00, fg01), (fg10, fg11) = p["forward"][1]
    (r00, r01), (r10, r11) = p["backward"][0]
    (rg00, rg01), (rg10, rg11) = p["backward"][1]
    tc_pos, tc_neg, ts_pos, ts_neg = p["tc_pos"], p["tc_neg"], p["ts_pos"], p["ts_neg"]
    b_pos, b_neg, kt = p["b_pos"], p["b_neg"], p["kt"]
    more = range(1, p["substeps"])
    a_d, bn_d, bp_d, c_d = p["dob"]
    a_r, bn_r, bp_r, c_r = p["rtob"]
    ktn, inv_ktn = p["ktn"], p["inv_ktn"]
    m_tc_pos, m_tc_neg, m_b_pos, m_b_neg, inv_eps = (
        p["m_tc_pos"], p["m_tc_neg"], p["m_b_pos"], p["m_b_neg"], p["inv_eps"],
    )
    limit = p["limit"]
    lo = -limit
    fabs = abs

    theta = omega = 0.0  # plant
    y_d = u_d = y_r = u_r = 0.0  # observers
    previous = 0.0  # i[k-1]
    out = []
    record = out.append
    for k in range(steps):
        tau = tau_ext[k]
        # ---- sensor (ideal, no noise) and controller (controller.rs) ----
        w = omega
        vt = c_d * w
        u = ktn * previous + vt - 0.0
        y_d = a_d * y_d + bn_d * u + bp_d * u_d
        u_d = u
        tau_dis_hat = y_d - vt
        if w >= 0.0:
            mc, mb = m_tc_pos, m_b_pos
        else:
            mc, mb = m_tc_neg, m_b_neg
        ramp = w * inv_eps
        if ramp < -1.0:
            ramp = -1.0
        elif ramp > 1.0:
            ramp = 1.0
        f_hat = ramp * mc + mb * w
        vt = c_r * w
        u = ktn * previous + vt - f_hat
        y_r = a_r * y_r + bn_r * u + bp_r * u_r
        u_r = u
        tau_ext_hat = -(y_r - vt)
        comp = (tau_dis_hat + tau_ext_hat) * inv_ktn
        if comp < lo:
            current = lo
        elif comp > limit:
            current = limit
        else:
            current = comp
        previous = current
        # ---- plant (motor.rs, ideal current source) ----
        i_ref = current + 0.0  # + current noise
        theta0, omega0 = theta, omega
        # first substep: the general rule (stiction, breakaway)
        drive = kt * i_ref + tau
        heading = omega if omega != 0.0 else drive
        if heading >= 0.0:
            breakaway, coulomb, viscous = ts_pos, tc_pos, b_pos
        else:
            breakaway, coulomb, viscous = ts_neg, tc_neg, b_neg
        stuck = omega == 0.0 and fabs(drive) <= breakaway
        if stuck:
            nonlinear = tau_fric = drive
        else:
            nonlinear = coulomb if heading >= 0.0 else -coulomb
            tau_fric = nonlinear + viscous * omega
        v = tau - nonlinear
        if heading >= 0.0:
            nt = fg00 * i_ref + fg01 * v + f00 * theta + f01 * omega
            nw = fg10 * i_ref + fg11 * v + f10 * theta + f11 * omega
        else:
            nt = rg00 * i_ref + rg01 * v + r00 * theta + r01 * omega
            nw = rg10 * i_ref + rg11 * v + r10 * theta + r11 * omega
        if stuck:
            nt, nw = theta, 0.0
        elif nw * heading <= 0.0:
            nw = 0.0
        theta, omega = nt, nw
        # remaining substeps: Coulomb-only sliding input hoisted out
        v = tau - tc_pos
        gf0 = fg00 * i_ref + fg01 * v
        gf1 = fg10 * i_ref + fg11 * v
        v = tau + tc_neg
        gb0 = rg00 * i_ref + rg01 * v
        gb1 = rg10 * i_ref + rg11 * v
        for _ in more:
            if omega > 0.0:
                nw = gf1 + f10 * theta + f11 * omega
                if nw * omega <= 0.0:
                    nw = 0.0
                theta = gf0 + f00 * theta + f01 * omega
                omega = nw
            elif omega < 0.0:
                nw = gb1 + r10 * theta + r11 * omega
                if nw * omega <= 0.0:
                    nw = 0.0
                theta = gb0 + r00 * theta + r01 * omega
                omega = nw
            else:  # at rest: the general rule again
                drive = kt * i_ref + tau
                heading = drive
                breakaway = ts_pos if heading >= 0.0 else ts_neg
                if fabs(drive) <= breakaway:
                    continue  # stuck: theta and omega unchanged
                if heading >= 0.0:
                    v = tau - tc_pos
                    nt = fg00 * i_ref + fg01 * v + f00 * theta + f01 * omega
                    nw = fg10 * i_ref + fg11 * v + f10 * theta + f11 * omega
                else:
                    v = tau + tc_neg
                    nt = rg00 * i_ref + rg01 * v + r00 * theta + r01 * omega
                    nw = rg10 * i_ref + rg11 * v + r10 * theta + r11 * omega
                if nw * heading <= 0.0:
                    nw = 0.0
                theta, omega = nt, nw
        record((theta0, omega0, current, tau_dis_hat, tau_ext_hat, tau_fric, tau))
    return out


# --------------------------------------------------------------------------
# The benchmark.
# --------------------------------------------------------------------------


def _median_time(fn, repeat):
    times, last = [], None
    for _ in range(repeat):
        last = None  # free the previous result before the next run
        t0 = time.perf_counter()
        last = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times, last


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=float, default=1e6, help="control steps for stribeck.simulate (default 1e6)")
    ap.add_argument("--repeat", type=int, default=5, help="timed repeats after one warm-up (default 5)")
    ap.add_argument("--python-steps", type=int, default=20_000, help="control steps of the plain-Python loop")
    ap.add_argument("--no-record", action="store_true", help="skip section 3 (recording against np.copyto)")
    args = ap.parse_args(argv)
    steps = int(args.steps)
    py_steps = min(args.python_steps, steps)
    repeat = max(1, args.repeat)

    t0 = time.perf_counter()
    cfg = stribeck.paper_table1()
    duration = steps * cfg.ts
    tau = stribeck.scenarios.pulse(cfg, duration)
    setup = time.perf_counter() - t0
    assert cfg.steps(duration) == steps and len(tau) == steps

    print(f"# stribeck.simulate vs plain Python: {steps} control steps (ts = {cfg.ts} s, {duration:g} s simulated)")
    print()
    print(f"- machine: {platform.machine()} / processor {platform.processor() or '?'!r} / "
          f"os.cpu_count() = {os.cpu_count()} / {platform.system()} {platform.release()}")
    print(f"- Python {platform.python_version()} ({platform.python_implementation()}), "
          f"stribeck {stribeck.__version__}, build_profile = {stribeck.build_profile}")
    print(f"- scenario: controller={cfg.controller!r}, compensation={cfg.compensation!r}, "
          f"electrical={cfg.motor.electrical!r}, substeps={cfg.substeps}, "
          f"pulse 0.01 N*m over [0.1, 0.2) s; paper_table1() + pulse() took {setup * 1e3:.1f} ms (not timed below)")

    # ---- 1. stribeck.simulate ----
    def run():
        return stribeck.simulate(cfg, duration, tau_ext=tau)

    res = run()  # warm-up
    first_omega = res.omega[:py_steps].tolist()
    res_check = {name: getattr(res, name)[:py_steps].tolist()
                 for name in ("theta", "i_ref", "tau_dis_hat", "tau_ext_hat", "tau_fric")}
    final_omega = float(res.omega[-1])
    del res
    loops, faults = [], []

    def timed():
        f0 = _minor_faults()
        r = run()
        faults.append(_minor_faults() - f0)
        loops.append(r.loop_seconds)
        return r  # freed by _median_time before the next run, outside the timed window

    total_med, totals, last = _median_time(timed, repeat)
    del last
    loop_med = statistics.median(loops)
    overhead = [t - l for t, l in zip(totals, loops)]
    overhead_med = statistics.median(overhead)

    # ---- 2. plain Python ----
    p = _parameters(cfg)
    closed = _discrete_closed_form(cfg.motor.inertia, cfg.motor.torque_constant, cfg.friction.viscous,
                                   cfg.ts / cfg.substeps)
    zoh_err = max(abs(a - b) / max(abs(b), 1e-300)
                  for ma, mb in zip(p["forward"], closed) for ra, rb in zip(ma, mb) for a, b in zip(ra, rb)
                  if b != 0.0 or a != 0.0)
    tau_list = tau[:py_steps].tolist()
    samples = python_loop(p, tau_list, py_steps)  # warm-up and correctness check
    py_med, py_times, _ = _median_time(lambda: python_loop(p, tau_list, py_steps), repeat)

    # ---- check ----
    omega_py = [s[1] for s in samples]
    diff = max(abs(a - b) for a, b in zip(omega_py, first_omega))
    scale = max(abs(b) for b in first_omega)
    identical = sum(a == b for a, b in zip(omega_py, first_omega))
    others = {}
    for idx, name in ((0, "theta"), (2, "i_ref"), (3, "tau_dis_hat"), (4, "tau_ext_hat"), (5, "tau_fric")):
        ref = res_check[name]
        others[name] = (max(abs(s[idx] - r) for s, r in zip(samples, ref)), max(abs(r) for r in ref))

    # ---- report ----
    ns = 1e9
    per = lambda seconds, n: seconds / n * ns  # noqa: E731
    total_ns, loop_ns = per(total_med, steps), per(loop_med, steps)
    py_ns = per(py_med, py_steps)
    print()
    print(f"Median of {repeat} runs after one warm-up (plain Python: {py_steps} steps, scaled per step).")
    print()
    print("| what | ns / control step | total per run |")
    print("|---|---:|---:|")
    print(f"| stribeck.simulate (total, perf_counter) | {total_ns:.1f} | {total_med * 1e3:.1f} ms |")
    print(f"| Rust loop alone (`result.loop_seconds`) | {loop_ns:.1f} | {loop_med * 1e3:.1f} ms |")
    print(f"| Python-call overhead (total - loop) | {per(overhead_med, steps):.1f} "
          f"({overhead_med / loop_med * 100:.1f} % of the loop) | {overhead_med * 1e3:.1f} ms |")
    print(f"| plain-Python loop | {py_ns:.0f} | {py_med * 1e3:.1f} ms for {py_steps} steps |")
    print(f"| ratio plain Python / stribeck.simulate | {py_ns / total_ns:.0f}x "
          f"(vs Rust loop alone: {py_ns / loop_ns:.0f}x) | |")
    print()
    print("runs (s): simulate " + ", ".join(f"{t:.4f}" for t in totals)
          + " | loop " + ", ".join(f"{t:.4f}" for t in loops)
          + " | python " + ", ".join(f"{t:.4f}" for t in py_times))
    if resource:
        print(f"minor page faults per simulate call: {statistics.median(faults):.0f} "
              f"({statistics.median(faults) / steps:.3f} per step). Whether the cost of first touching "
              f"the {len(stribeck.batch.SIGNALS) * 8 * steps / 1e6:.0f} MB of output lands inside loop_seconds (page faults) or "
              f"outside it (zero-filling reused memory) depends on the allocator's state: compare totals.")
    print()
    print(f"Check over the first {py_steps} steps (omega peaks at {scale:.6g} rad/s; "
          f"final omega after {steps} steps: {final_omega:.12g} rad/s):")
    print(f"- omega: max |python - stribeck| = {diff:.3g} rad/s ({diff / scale:.3g} relative), "
          f"{identical}/{py_steps} samples bit-identical")
    for name, (d, s) in others.items():
        print(f"- {name}: max abs diff {d:.3g} (scale {s:.3g})")
    print(f"- ZOH matrices, Taylor series (as motor.rs) vs closed form: max rel diff {zoh_err:.2g}")

    # ---- 3. recording ----
    if not args.no_record:
        def record(signals):
            return stribeck.simulate(cfg, duration, tau_ext=tau, signals=signals).loop_seconds

        print()
        print(f"Recording, {steps} steps (`loop_seconds`; fresh numpy.empty arrays, first touched in the loop):")
        print()
        _recording.report(_recording.measure(record, (steps,), repeat), steps, "step", "signals=[] (no record)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
