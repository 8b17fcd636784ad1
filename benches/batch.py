"""ns per motor-step of ``stribeck.simulate_batch`` against the same batch loop in NumPy and Numba.

Usage::

    python benches/batch.py [--motors M] [--steps N] [--repeat R] [--no-memory]
                            [--record-motors M] [--record-steps N] [--record-repeat R] [--no-record]

Scenario (no transcendental functions in a step): ``paper_table1()`` as it
comes (free inertia, ideal current source, controller ``"none"`` with
``"dob_rtob"``, ts = 1e-4 s, 10 plant substeps, current limit 2 A), the
inertia spread over +-20 % across ``M`` motors (the observers' ``Jn``
follows each motor's ``J``), a 0.01 N*m pulse over [0.1, 0.2) s, ``N``
steps, ``record="metrics"``.

1. ``simulate_batch`` on 1 and 2 threads: wall time of the Rust loop
   (``result.loop_seconds``, building M configs included); this scenario
   runs in the lane-parallel kernel of ``stribeck-batch`` (AVX-512 or AVX2), bit-identical
   to the core. Then on 1 thread the same pulse given per motor, as a
   ``(M, N)`` array of equal rows (``tau_ext`` of one row per motor: what
   per-motor inputs cost against the shared ``(N,)`` series; the copy of
   the rows into the call is in the loop time).
2. The same loop in NumPy, vectorised over motors (one array op per term,
   plain float64 arrays), and 3. in Numba (``@njit``, one scalar loop per
   motor; 2 threads through ``prange``), optional: skipped if numba is not
   installed (``pip install .[bench]``). Same equations as the core (ideal
   sensor, DOB and RTOB in ``"zoh"`` form sharing one filter, the friction
   model's ramp, the current clamp, the exact ZOH of ``J domega/dt = Kt i -
   B omega -+ Tc + tau`` over a period, in closed form), with the plant's
   substep logic simplified: the whole period is always one exact step with
   the Coulomb torque of the direction of motion (or of the drive at rest); a
   step that crosses zero ends at zero when the net drive cannot break away,
   and a rotor at rest stays there while ``|Kt i + tau| <= Tc``. The core
   takes substeps in those periods instead, so speeds agree to rounding
   (printed), not bit for bit. The metrics kept online are the same few
   (final and peak speed, RTOB error sum of squares and peak, peak current).
4. Recording at memory speed (``benches/_recording.py``): on
   ``--record-motors`` x ``--record-steps`` (default 1000 x 1e4), one
   thread, the batch with ``record="metrics"``, with 4 signals and with
   every signal recorded, against ``np.copyto`` writing as many bytes into
   fresh arrays, rounds interleaved; the ratio (recording - metrics) /
   copyto (target <= 1.5).
5. Memory of ``record="metrics"`` for two step counts, each in a fresh
   process: the growth of its peak RSS over the call (Linux: the peak is
   reset through ``/proc/self/clear_refs`` just before, read from ``VmHWM``
   after) and the peak traced by ``tracemalloc`` (numpy's allocations).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import subprocess
import sys
import time

import numpy as np

import stribeck

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _recording  # noqa: E402  (benches/_recording.py, shared with simulate.py)

try:
    import numba
except ImportError:  # optional, benchmark only
    numba = None


def _setup(motors, steps):
    cfg = stribeck.paper_table1()
    inertia = cfg.motor.inertia * np.linspace(0.8, 1.2, motors)
    tau = stribeck.scenarios.pulse(cfg, steps * cfg.ts)
    return cfg, inertia, tau


def _coefficients(cfg, inertia):
    """Per-motor constants, as the core builds them (f64)."""
    ts, g = cfg.ts, cfg.observer.cutoff
    kt, tc, b = cfg.motor.torque_constant, cfg.friction.coulomb, cfg.friction.viscous
    a = math.exp(-g * ts)
    c = inertia * math.expm1(g * ts) / ts  # pseudo-differentiation gain per motor (Jn = J)
    alpha = b / inertia
    x = alpha * ts
    e = np.exp(-x)
    s1 = -np.expm1(-x) / alpha  # int_0^ts exp(-alpha t) dt
    s2 = np.zeros_like(x)  # int_0^ts s1(t) dt, as a series (ts - s1 cancels)
    term = np.full_like(x, 0.5)
    for n in range(3, 20):
        s2 += term
        term = term * -x / n
    s2 *= ts * ts
    return dict(a=a, b_now=1.0 - a, c=c, kt=kt, inv_kt=1.0 / kt, tc=tc, visc=b, inv_eps=1.0 / cfg.model.zero_speed_band,
                limit=cfg.current_limit, e=e, s1=s1, s2_j=s2 / inertia, s1_j=s1 / inertia)


def numpy_loop(p, tau):
    m = p["c"].shape[0]
    theta, omega, i_prev = np.zeros(m), np.zeros(m), np.zeros(m)
    y, y2 = np.zeros(m), np.zeros(m)
    peak, sq, err_peak, ipeak = np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m)
    a, b_now, c, kt, tc = p["a"], p["b_now"], p["c"], p["kt"], p["tc"]
    for t in tau:
        # controller: DOB, RTOB sharing its filter, compensation, clamp
        vt = c * omega
        y = a * y + b_now * (kt * i_prev + vt)
        dis = y - vt
        fhat = np.clip(omega * p["inv_eps"], -1.0, 1.0) * tc + p["visc"] * omega
        y2 = a * y2 + b_now * fhat
        ext = y2 - dis
        i = np.clip((dis + ext) * p["inv_kt"], -p["limit"], p["limit"])
        # metrics of this sample
        np.maximum(peak, np.abs(omega), out=peak)
        err = ext - t
        sq += err * err
        np.maximum(err_peak, np.abs(err), out=err_peak)
        np.maximum(ipeak, np.abs(i), out=ipeak)
        # plant over the period
        drive = kt * i + t
        heading = np.where(omega != 0.0, omega, drive)
        stuck = (omega == 0.0) & (np.abs(drive) <= tc)
        u = drive - np.where(heading >= 0.0, tc, -tc)
        theta_next = theta + p["s1"] * omega + p["s2_j"] * u
        omega_next = p["e"] * omega + p["s1_j"] * u
        crossed = (omega_next * heading <= 0.0) & (np.abs(drive) <= tc)
        theta = np.where(stuck, theta, theta_next)
        omega = np.where(stuck | crossed, 0.0, omega_next)
        i_prev = i
    return omega, peak, np.sqrt(sq / len(tau)), err_peak, ipeak


if numba is not None:

    @numba.njit(cache=False, fastmath=False)
    def _motor(a, b_now, c, kt, inv_kt, tc, visc, inv_eps, limit, e, s1, s1_j, s2_j, tau):
        theta = omega = i_prev = y = y2 = peak = sq = err_peak = ipeak = 0.0
        for t in tau:
            vt = c * omega
            y = a * y + b_now * (kt * i_prev + vt)
            dis = y - vt
            fhat = min(1.0, max(-1.0, omega * inv_eps)) * tc + visc * omega
            y2 = a * y2 + b_now * fhat
            ext = y2 - dis
            i = min(limit, max(-limit, (dis + ext) * inv_kt))
            peak = max(peak, abs(omega))
            err = ext - t
            sq += err * err
            err_peak = max(err_peak, abs(err))
            ipeak = max(ipeak, abs(i))
            drive = kt * i + t
            heading = omega if omega != 0.0 else drive
            if omega == 0.0 and abs(drive) <= tc:
                i_prev = i
                continue
            u = drive - (tc if heading >= 0.0 else -tc)
            theta = theta + s1 * omega + s2_j * u
            omega_next = e * omega + s1_j * u
            if omega_next * heading <= 0.0 and abs(drive) <= tc:
                omega_next = 0.0
            omega = omega_next
            i_prev = i
        return omega, peak, math.sqrt(sq / len(tau)), err_peak, ipeak

    @numba.njit(parallel=True, cache=False, fastmath=False)
    def numba_loop(a, b_now, c, kt, inv_kt, tc, visc, inv_eps, limit, e, s1, s1_j, s2_j, tau):
        m = c.shape[0]
        out = np.empty((5, m))
        for k in numba.prange(m):
            r = _motor(a, b_now, c[k], kt, inv_kt, tc, visc, inv_eps, limit, e[k], s1[k], s1_j[k], s2_j[k], tau)
            for j in range(5):
                out[j, k] = r[j]
        return out


def _numba_args(p, tau):
    return (p["a"], p["b_now"], p["c"], p["kt"], p["inv_kt"], p["tc"], p["visc"], p["inv_eps"], p["limit"],
            p["e"], p["s1"], p["s1_j"], p["s2_j"], tau)


def _best(fn, repeat):
    times, last = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        last = fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), last


_MEMORY_PROBE = """
import sys, tracemalloc, numpy as np, stribeck
def rss(key):  # kB, from /proc/self/status (Linux)
    return next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith(key))
motors, steps = int(sys.argv[1]), int(sys.argv[2])
cfg = stribeck.paper_table1()
j = cfg.motor.inertia * np.linspace(0.8, 1.2, motors)
tau = stribeck.scenarios.pulse(cfg, steps * cfg.ts)
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")  # reset the peak (VmHWM) to the current RSS
base = rss("VmHWM:")
tracemalloc.start()
stribeck.simulate_batch(cfg, steps * cfg.ts, params={"motor.inertia": j}, tau_ext=tau, record="metrics")
traced = tracemalloc.get_traced_memory()[1]
print(base, rss("VmHWM:"), traced)
"""


def _memory(motors, steps):
    out = subprocess.run([sys.executable, "-c", _MEMORY_PROBE, str(motors), str(steps)], check=True,
                         capture_output=True, text=True).stdout.split()
    base, peak, traced = (int(v) for v in out)
    return base * 1024, peak * 1024, traced


def recording(motors, steps, repeat):
    """Section 4: the cost of recording against np.copyto (see benches/_recording.py)."""
    cfg, inertia, tau = _setup(motors, steps)

    def run(signals):
        record = "full" if signals else "metrics"
        r = stribeck.simulate_batch(cfg, steps * cfg.ts, params={"motor.inertia": inertia}, tau_ext=tau,
                                    record=record, signals=list(signals) if signals else None, threads=1)
        return r.loop_seconds

    print()
    print(f"Recording, {motors} motors x {steps} steps, 1 thread (`loop_seconds`; fresh numpy.empty arrays, "
          f"first touched in the loop):")
    print()
    times = _recording.measure(run, (motors, steps), repeat)
    _recording.report(times, motors * steps, "motor-step", "record='metrics'")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--motors", type=int, default=4000)
    ap.add_argument("--steps", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-memory", action="store_true")
    ap.add_argument("--record-motors", type=int, default=1000)
    ap.add_argument("--record-steps", type=int, default=10_000)
    ap.add_argument("--record-repeat", type=int, default=5)
    ap.add_argument("--no-record", action="store_true")
    args = ap.parse_args(argv)
    motors, steps, repeat = args.motors, args.steps, max(1, args.repeat)
    cfg, inertia, tau = _setup(motors, steps)
    work = motors * steps
    ns = lambda s: s / work * 1e9  # noqa: E731

    print(f"# simulate_batch vs NumPy vs Numba: {motors} motors x {steps} steps, record='metrics'")
    print()
    print(f"- machine: {platform.machine()} / {platform.processor() or '?'} / os.cpu_count() = {os.cpu_count()}; "
          f"Python {platform.python_version()}, numpy {np.__version__}, "
          f"numba {numba.__version__ if numba else 'not installed'}, stribeck {stribeck.__version__} "
          f"({stribeck.build_profile})")
    print(f"- best (median) of {repeat} runs after a warm-up; ns per motor-step = wall time / (motors x steps)")
    print()
    rows = {}

    def batch(threads, torque=tau):
        r = stribeck.simulate_batch(cfg, steps * cfg.ts, params={"motor.inertia": inertia}, tau_ext=torque,
                                    record="metrics", threads=threads)
        return r.loop_seconds, r

    per_motor = np.tile(tau, (motors, 1))
    cases = [(1, tau, ""), (2, tau, ""), (1, per_motor, ", tau_ext per motor")]
    for threads, torque, what in cases:
        batch(threads, torque)
        loops = [batch(threads, torque) for _ in range(repeat)]
        rows[f"simulate_batch, {threads} thread{'s' if threads > 1 else ''}{what}"] = (
            min(s for s, _ in loops), statistics.median(s for s, _ in loops))
        if not what:
            reference = loops[-1][1].metrics
        else:  # equal rows: the shared run, bit for bit
            assert all(np.array_equal(reference[k], loops[-1][1].metrics[k], equal_nan=True) for k in reference)
    del per_motor

    p = _coefficients(cfg, inertia)
    numpy_motors = min(motors, 4000)
    sub = {k: (v[:numpy_motors] if isinstance(v, np.ndarray) else v) for k, v in p.items()}
    numpy_loop(sub, tau[:100])
    best, med, np_out = _best(lambda: numpy_loop(sub, tau), repeat)
    scale = motors / numpy_motors
    rows["NumPy (vectorised over motors), 1 thread"] = (best * scale, med * scale)
    checks = {"NumPy": np_out[0] - reference["final_omega"][:numpy_motors]}

    if numba is not None:
        numba_args = _numba_args(p, tau)
        for threads in (1, 2):
            numba.set_num_threads(threads)
            numba_loop(*numba_args)  # compile / warm up
            best, med, nb_out = _best(lambda: numba_loop(*numba_args), repeat)
            rows[f"Numba (scalar loop per motor), {threads} thread{'s' if threads > 1 else ''}"] = (best, med)
        checks["Numba"] = nb_out[0] - reference["final_omega"]

    base = rows["simulate_batch, 1 thread"][0]
    print("| implementation | ns / motor-step (best) | median | time / simulate_batch 1 thread |")
    print("|---|---:|---:|---:|")
    for name, (best, med) in rows.items():
        print(f"| {name} | {ns(best):.2f} | {ns(med):.2f} | {best / base:.2f}x |")
    two = rows["simulate_batch, 2 threads"][0]
    print()
    print(f"simulate_batch speed-up on 2 threads: {base / two:.2f}x")
    if numpy_motors < motors:
        print(f"(NumPy ran the first {numpy_motors} motors, scaled to {motors})")
    for name, diff in checks.items():
        rel = np.max(np.abs(diff) / np.abs(reference["final_omega"][:diff.size]))
        print(f"{name} final speed vs simulate_batch: max relative difference {rel:.2g}")

    if not args.no_record:
        recording(args.record_motors, args.record_steps, max(1, args.record_repeat))

    if not args.no_memory:
        print()
        print(f"record='metrics' memory for {motors} motors (fresh process each):")
        print()
        print("| steps | RSS before the call | peak RSS during it | growth | tracemalloc peak |")
        print("|---:|---:|---:|---:|---:|")
        for n in (steps, 10 * steps):
            before, peak, traced = _memory(motors, n)
            print(f"| {n} | {before / 2**20:.1f} MiB | {peak / 2**20:.1f} MiB | {(peak - before) / 2**20:.1f} MiB "
                  f"| {traced / 2**20:.2f} MiB |")
        print()
        signals = len(stribeck.batch.SIGNALS)
        print(f"(record='full' of the {signals} signals would need {motors * steps * signals * 8 / 2**30:.2f} GiB "
              f"for {steps} steps and {motors * steps * 10 * signals * 8 / 2**30:.1f} GiB for {10 * steps})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
