"""stribeck.identify.inverse_dynamics on real logs: identifiability, pooled runs, velocity input.

Oracles: the simulated motor's known parameters, independent least-squares fits
written here (scipy filtfilt, np.linalg.lstsq), and the HSM150 author's J0.
"""

import json
import math
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

import stribeck
from stribeck import cli, identify, io, scenarios
from stribeck.identify.identifiability import solve

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
HSM = DATA / "HSM150" / "Identification"
TABLE1 = stribeck.paper_table1()
J, B, TC = 9.1e-5, 2e-5, 4e-3
KT = TABLE1.motor.torque_constant


def rel(a, b):
    return abs(a / b - 1.0)


def run(mean, duration=4.0, tau_ext=0.0, inertia=J):
    """The simulated motor in a velocity loop around ``mean`` rad/s: one direction when |mean| > 45."""
    kp = inertia * 80.0 / KT
    cfg = replace(TABLE1, motor=replace(TABLE1.motor, inertia=inertia),
                  friction=stribeck.Friction(coulomb=TC, viscous=B), controller="velocity", compensation="none",
                  velocity_pid=stribeck.Pid(kp=kp, ki=10 * kp), current_limit=None)
    ref = (scenarios.sine(cfg, duration, amplitude=30, frequency=1.0)
           + scenarios.sine(cfg, duration, amplitude=15, frequency=3.7, phase=1.0) + mean)
    return stribeck.simulate(cfg, duration, omega_ref=ref, tau_ext=tau_ext)


def fit_quietly(*args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", identify.IdentifiabilityWarning)
        return identify.inverse_dynamics(*args, **kw)


# --- identifiability -----------------------------------------------------------------------------


def test_one_direction_gives_coulomb_plus_offset_and_nan_for_each_with_a_warning():
    r = run(60.0, tau_ext=-1e-3)  # 15..105 rad/s: forward only; offset = -tau_ext
    with pytest.warns(identify.IdentifiabilityWarning, match="move forward .* only"):
        fit = identify.inverse_dynamics(r.t, r.theta, r.i_ref, gain=KT, delay=0.5)
    assert fit.directions == (1,)
    assert math.isnan(fit["coulomb"]) and math.isnan(fit["offset"])
    assert math.isnan(fit.stderr[fit.names.index("coulomb")])
    assert "forward" in fit.reasons["offset"] and "coulomb + offset" in fit.reasons["coulomb"]
    assert fit.identified == ("inertia", "viscous")
    (combo,) = fit.combinations
    assert combo.name == "coulomb + offset" and combo.coefficients == {"coulomb": 1.0, "offset": 1.0}
    assert combo.value == pytest.approx(TC + 1e-3, rel=1e-3)
    assert fit["coulomb + offset"] == combo.value == pytest.approx(fit.levels["coulomb_positive"][0], rel=1e-12)
    assert math.isnan(fit.levels["coulomb_negative"][0])
    assert rel(fit["inertia"], J) < 1e-3 and rel(fit["viscous"], B) < 5e-3
    assert math.isinf(fit.condition_number) or fit.condition_number > 1e6
    assert fit.kept_condition_number < 100
    table = fit.table()
    assert "| coulomb | nan | nan | NaN | no: only coulomb + offset is determined |" in table
    assert "| coulomb + offset |" in table and "yes (combination)" in table
    with pytest.raises(ValueError, match="do not determine coulomb_negative"):
        fit.friction
    # the same data in the other direction: the combination is coulomb - offset
    back = run(-60.0, tau_ext=-1e-3)
    with pytest.warns(identify.IdentifiabilityWarning):
        fit = identify.inverse_dynamics(back.t, back.theta, back.i_ref, gain=KT, delay=0.5, asymmetric=True)
    assert fit.combinations[0].name == "coulomb - offset"
    assert fit.combinations[0].value == pytest.approx(TC - 1e-3, rel=1e-3)
    assert "no samples" in fit.reasons["viscous"] and fit["viscous_negative"] == pytest.approx(B, rel=5e-3)


def test_both_directions_identify_everything_without_a_warning():
    r = run(0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = identify.inverse_dynamics(r.t, r.theta, r.i_ref, gain=KT, delay=0.5, min_speed=0.5)
    assert fit.reasons == {} and fit.combinations == () and fit.directions == (1, -1)
    assert np.all(np.isfinite(fit.stderr))
    assert fit.levels["coulomb_positive"][0] == pytest.approx(fit["coulomb"] + fit["offset"], rel=1e-12)


@settings(max_examples=25, deadline=None)
@given(n=st.integers(30, 200), seed=st.integers(0, 2**31), k=st.floats(-3.0, 3.0).filter(lambda x: abs(x) > 0.1))
def test_an_exactly_dependent_column_is_regrouped_and_the_rest_match_lstsq(n, seed, k):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    W = np.column_stack([X, k * X[:, 1]])  # column 3 = k * column 1
    theta = rng.normal(size=4)
    y = W @ theta + 0.01 * rng.normal(size=n)
    s = solve(W, y, ["a", "b", "c", "d"])
    reduced, *_ = np.linalg.lstsq(X, y, rcond=None)  # the oracle: the independent columns alone
    assert s.values[0] == pytest.approx(reduced[0], rel=1e-9, abs=1e-12)
    assert math.isnan(s.values[1]) and math.isnan(s.values[3])
    (combo,) = s.combinations
    assert combo.coefficients == pytest.approx({"b": 1.0, "d": k}, rel=1e-9)
    assert combo.value == pytest.approx(reduced[1], rel=1e-9, abs=1e-12)
    value, sd = s.functional({"b": 1.0, "d": k})
    assert value == pytest.approx(reduced[1], rel=1e-9, abs=1e-12) and sd == pytest.approx(combo.stderr)
    assert all(math.isnan(x) for x in s.functional({"b": 1.0}))  # b alone is not determined
    r = y - X @ reduced
    cov = float(r @ r) / (n - 3) * np.linalg.inv(X.T @ X)
    assert s.stderr[2] == pytest.approx(math.sqrt(cov[2, 2]), rel=1e-9)


@pytest.mark.skipif(not HSM.is_dir(), reason="../shared/data is not beside the clone")
def test_hsm150_single_run_warns_and_reports_no_meaningless_error():
    log = io.load_log(HSM / "idf_pos_0.065_1.mat", {"position": "data:2", "drive": "data:4"}, time="data:0")
    with pytest.warns(identify.IdentifiabilityWarning, match="coulomb"):
        fit = identify.inverse_dynamics(log, cutoff_hz=20.0)
    assert math.isnan(fit["coulomb"]) and math.isnan(fit["offset"])
    assert 0.02 < fit["coulomb + offset"] < 0.06  # the forward level, N*m
    assert np.isfinite(fit.stderr[:2]).all()


# --- pooled runs ---------------------------------------------------------------------------------


def independent_pooled_fit(runs, cutoff, ts, per_run=False):
    """A separate implementation: butter/filtfilt (ba form), np.diff derivatives, stacked lstsq."""
    b, a = scipy.signal.butter(4, cutoff, fs=1 / ts)
    rows, ys = [], []
    for k, (t, q, u) in enumerate(runs):
        qf = scipy.signal.filtfilt(b, a, q)
        v = np.diff(qf, prepend=qf[0]) / ts
        v = 0.5 * (v + np.roll(v, -1))  # centred
        acc = np.gradient(v, ts)
        s = scipy.signal.filtfilt(b, a, np.sign(v))
        y = scipy.signal.filtfilt(b, a, u)
        edge = min(int(math.ceil(5 / (cutoff * ts))), len(t) // 4)
        keep = np.arange(edge, len(t) - edge, max(1, int(1 / (4 * ts * cutoff))))
        offsets = np.zeros((len(keep), len(runs) if per_run else 1))
        offsets[:, k if per_run else 0] = 1.0
        rows.append(np.column_stack([acc[keep], v[keep], s[keep], offsets]))
        ys.append(y[keep])
    return np.linalg.lstsq(np.vstack(rows), np.concatenate(ys), rcond=None)[0]


def test_two_runs_in_opposite_directions_pool_to_the_truth_and_each_alone_cannot():
    fwd, back = run(60.0, tau_ext=-1e-3), run(-60.0, tau_ext=-1e-3)
    runs = [(r.t, r.theta, KT * r.i_ref) for r in (fwd, back)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = identify.inverse_dynamics(runs, delay=0.5)
    assert rel(fit["inertia"], J) < 1e-3 and rel(fit["viscous"], B) < 5e-3
    assert rel(fit["coulomb"], TC) < 5e-3 and rel(fit["offset"], 1e-3) < 2e-2
    assert fit.run_names == ("run 0", "run 1") and fit.directions == (1, -1)
    assert len(fit.cross_validation) == 2
    # leaving a run out leaves one direction: the other run's Coulomb/offset split is unknown
    assert all(math.isnan(e) for e in fit.cross_validation)
    with pytest.warns(identify.IdentifiabilityWarning):
        alone = identify.inverse_dynamics(*runs[0], delay=0.5)
    assert math.isnan(alone["coulomb"])


def test_pooled_runs_match_an_independent_stacked_fit_and_cross_validate():
    rs = [run(0.0, duration=3.0), run(10.0, duration=3.0, tau_ext=-5e-4), run(-10.0, duration=3.0)]
    runs = [(r.t, r.theta, KT * r.i_ref) for r in rs]
    fit = identify.inverse_dynamics(runs, cutoff_hz=50.0)
    oracle = independent_pooled_fit(runs, 50.0, TABLE1.ts)
    np.testing.assert_allclose(fit.values, oracle, rtol=2e-3)
    assert all(e < 0.05 for e in fit.cross_validation)
    assert fit.cross_validation[0] == pytest.approx(
        identify.inverse_dynamics(runs[1:], cutoff_hz=50.0).validate(*runs[0]), rel=1e-9)
    per = identify.inverse_dynamics(runs, cutoff_hz=50.0, offset="per_run")
    oracle = independent_pooled_fit(runs, 50.0, TABLE1.ts, per_run=True)
    np.testing.assert_allclose(per.values, oracle, rtol=2e-3, atol=2e-5)
    assert per["offset_1"] - per["offset_0"] == pytest.approx(5e-4, rel=0.05)
    assert all(e < 0.05 for e in per.cross_validation)
    assert per.cross_validation[1] == pytest.approx(
        identify.inverse_dynamics([runs[0], runs[2]], cutoff_hz=50.0, offset="per_run").validate(*runs[1]), rel=1e-9)
    # a list of logs is the same as a list of tuples
    logs = [io.Log(t=r.t, signals={"position": r.theta, "drive": r.i_ref}, scalars={"gain": KT}, path=Path(f"r{k}"))
            for k, r in enumerate(rs)]
    np.testing.assert_array_equal(identify.inverse_dynamics(logs, cutoff_hz=50.0).values, fit.values)


def test_velocity_instead_of_position_gives_the_same_fit():
    r = run(0.0)
    by_position = identify.inverse_dynamics(r.t, r.theta, r.i_ref, gain=KT, delay=0.5, min_speed=0.5)
    by_velocity = identify.inverse_dynamics(r.t, velocity=r.omega, drive=r.i_ref, gain=KT, delay=0.5, min_speed=0.5)
    np.testing.assert_allclose(by_velocity.values, by_position.values, rtol=2e-3, atol=1e-5 * TC)  # the offset is 0
    assert rel(by_velocity["inertia"], J) < 1e-3 and rel(by_velocity["coulomb"], TC) < 5e-3


def test_pooled_refusals():
    r = run(0.0, duration=1.0)
    with pytest.raises(ValueError, match="offset = 'each' is not known"):
        identify.inverse_dynamics(r.t, r.theta, r.i_ref, offset="each")
    with pytest.raises(ValueError, match="exactly one of position and velocity"):
        identify.inverse_dynamics(r.t, r.theta, r.i_ref, velocity=r.omega)
    with pytest.raises(ValueError, match="position, drive and velocity go in them"):
        identify.inverse_dynamics([(r.t, r.theta, r.i_ref)], r.theta)
    with pytest.raises(ValueError, match="must have keys t, drive"):
        identify.inverse_dynamics([{"t": r.t, "position": r.theta}])
    with pytest.raises(ValueError, match=r"position is constant \(every sample = 0\): the log does not move"):
        identify.inverse_dynamics(r.t, np.zeros_like(r.t), r.i_ref)
    with pytest.raises(ValueError, match="cutoff_hz = 'best' is not known"):
        identify.inverse_dynamics(r.t, r.theta, r.i_ref, cutoff_hz="best")


def test_the_old_cutoff_name_still_works_with_a_deprecation_warning():
    r = run(0.0, duration=3.0)
    new = identify.inverse_dynamics(r.t, r.theta, r.i_ref, gain=KT, cutoff_hz=50.0, sensitivity=False)
    assert new.cutoff == 50.0  # the result keeps its field, in Hz
    with pytest.warns(DeprecationWarning, match=r"cutoff=\.\.\.\) is deprecated: .* in Hz, is cutoff_hz"):
        old = identify.inverse_dynamics(r.t, r.theta, r.i_ref, gain=KT, cutoff=50.0, sensitivity=False)
    np.testing.assert_array_equal(old.values, new.values)
    with pytest.raises(TypeError, match="both cutoff_hz and its deprecated name cutoff"):
        identify.inverse_dynamics(r.t, r.theta, r.i_ref, cutoff_hz=50.0, cutoff=50.0)


def hsm150_logs():
    cols = {"position": "data:2", "drive": "data:4"}  # the torque command, as the author's identification
    return [io.load_log(p, cols, time="data:0") for p in sorted(HSM.glob("idf_*.mat"))]


@pytest.mark.skipif(not HSM.is_dir(), reason="../shared/data is not beside the clone")
def test_hsm150_all_twelve_runs_give_the_authors_inertia_and_a_coulomb_level_per_direction():
    logs = hsm150_logs()
    assert len(logs) == 12
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # both directions together: everything is determined
        fit = identify.inverse_dynamics(logs, cutoff_hz=20.0)
    assert rel(fit["inertia"], 1.2153e-4) < 0.03  # the author's J0 (PROVENANCE.md)
    for name in ("coulomb_positive", "coulomb_negative"):
        value, sd = fit.levels[name]
        assert 0.005 < value < 0.06 and 0 < sd < 0.05 * value
    assert fit.levels["coulomb_positive"][0] > fit.levels["coulomb_negative"][0]  # strongly asymmetric
    oracle = independent_pooled_fit([(g.t, g["position"], g["drive"]) for g in logs], 20.0, 1e-3)
    np.testing.assert_allclose(fit.values, oracle, rtol=0.01)
    assert len(fit.cross_validation) == 12 and max(fit.cross_validation) < 0.15


@pytest.mark.skipif(not HSM.is_dir(), reason="../shared/data is not beside the clone")
def test_identify_hsm150_runs_by_glob_from_the_command_line(tmp_path):
    cli.main(["identify", str(HSM / "idf_*.mat"), "--time", "data:0", "--position", "data:2", "--drive", "data:4",
              "--cutoff", "20", "--out", str(tmp_path)])
    report = json.loads((tmp_path / "fit.json").read_text())
    assert len(report["logs"]) == 12
    fit = report["inverse_dynamics"]
    assert fit["runs"] == 12 and rel(fit["inertia"], 1.2153e-4) < 0.03
    assert len(fit["leave_one_run_out_relative_error"]) == 12
    md = (tmp_path / "fit.md").read_text()
    assert "| coulomb_negative |" in md and "identifiable" in md


def test_identify_one_direction_from_the_command_line_says_what_is_not_determined(tmp_path):
    r = run(60.0, duration=2.0)
    cli.write_csv(r, tmp_path / "fwd.csv")
    with pytest.warns(identify.IdentifiabilityWarning):
        cli.main(["identify", str(tmp_path / "f*.csv"), "--position", "theta", "--drive", "i_ref", "--gain",
                  str(KT), "--delay", "0.5", "--out", str(tmp_path / "out")])
    report = json.loads((tmp_path / "out" / "fit.json").read_text())["inverse_dynamics"]
    assert report["coulomb"] is None and "forward" in report["not_identifiable"]["offset"]
    assert report["combinations"]["coulomb + offset"]["value"] == pytest.approx(TC, rel=2e-3)
    md = (tmp_path / "out" / "fit.md").read_text()
    assert "| offset | nan | nan | NaN | no: the data move forward (v > 0) only" in md
    with pytest.raises(SystemExit, match="matches no file"):
        cli.main(["identify", str(tmp_path / "none*.csv"), "--position", "theta", "--drive", "i_ref"])


# --- the rack and pinion: two files, two rates, velocity only -------------------------------------

RACK = DATA / "KonradMnich_rack_pinion_friction"


@pytest.mark.skipif(not RACK.is_dir(), reason="../shared/data is not beside the clone")
def test_rack_and_pinion_gives_a_positive_coulomb_level_and_the_mass_of_an_independent_fit():
    log = io.load_log([
        io.File(RACK / "a3MR.csv", {"velocity": "Analog 1"}, time="Time", time_scale=1e-3, skip=3,
                scale={"velocity": -0.02 / 60}),
        io.File(RACK / "a3NI.csv", {"force": 1}, time=0, skip=3, offset=0.004, scale={"force": -200.0}),
    ])
    force = log["force"] - log["force"][:10].mean()  # the load cell's zero, at rest (the author's step)
    with pytest.warns(identify.IdentifiabilityWarning, match="forward"):
        fit = identify.inverse_dynamics(log.t, velocity=log["velocity"], drive=force, cutoff_hz=30.0)
    assert fit.directions == (1,) and fit["coulomb + offset"] > 0
    assert fit.combinations[0].stderr < 0.5 * fit["coulomb + offset"]
    # independent: a 2nd-order Butterworth in ba form, forwards and backwards; first differences;
    # F = M a + B v + c over the moving samples (one direction: Coulomb and offset are one constant)
    ts = log.ts
    b, a = scipy.signal.butter(2, 30.0, fs=1 / ts)
    v = scipy.signal.filtfilt(b, a, log["velocity"])
    f = scipy.signal.filtfilt(b, a, force)
    acc = np.diff(v) / ts
    vm, fm = 0.5 * (v[1:] + v[:-1]), 0.5 * (f[1:] + f[:-1])
    moving = (vm > 0.05) & (np.arange(len(vm)) > 50) & (np.arange(len(vm)) < len(vm) - 50)
    X = np.column_stack([acc, vm, np.ones_like(vm)])[moving]
    mass, viscous, level = np.linalg.lstsq(X, fm[moving], rcond=None)[0]
    assert rel(fit["inertia"], mass) < 0.05
    assert 20 < mass < 30  # the author's reduced mass is 24.7 kg
    assert fit.sensitivity.spread["inertia"] < 0.05
    assert fit.sensitivity.quantities["coulomb + offset"][2] == fit["coulomb + offset"]


# --- the README's recipes, run on the real data ----------------------------------------------------


def readme_recipes():
    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = text[text.index("Least squares on logged motion"):text.index("The same from the command line")]
    blocks = section.split("```python\n")[1:]
    return "".join(b[: b.index("```")] for b in blocks)


@pytest.mark.skipif(not (DATA / "EMPS").is_dir() or not HSM.is_dir() or not RACK.is_dir(),
                    reason="../shared/data is not beside the clone")
def test_readme_recipes_run_and_give_the_figures_they_state(capsys):
    code = readme_recipes()
    assert 'DATA = Path("data")' in code
    scope = {}
    exec(compile(code.replace('DATA = Path("data")', f"DATA = Path({str(DATA)!r})"), "README.md", "exec"), scope)
    emps, hsm, pinion = scope["emps"], scope["hsm"], scope["pinion"]
    assert "| inertia | 95.108" in capsys.readouterr().out
    np.testing.assert_allclose([emps[n] for n in ("inertia", "viscous", "coulomb", "offset")],
                               [95.11, 203.5, 20.39, -3.17], rtol=5e-4, atol=5e-3)
    assert scope["emps_check"] == pytest.approx(0.061, abs=5e-4)
    assert hsm["inertia"] == pytest.approx(1.197e-4, rel=1e-3) and hsm["viscous"] == pytest.approx(1.131e-4, rel=1e-3)
    assert scope["hsm_levels"]["coulomb_positive"][0] == pytest.approx(0.0337, abs=5e-5)
    assert scope["hsm_levels"]["coulomb_negative"][0] == pytest.approx(0.0153, abs=5e-5)
    assert max(s for _, s in scope["hsm_levels"].values()) < 8e-5
    assert min(scope["hsm_cv"]) == pytest.approx(0.020, abs=5e-4) and max(scope["hsm_cv"]) == pytest.approx(
        0.094, abs=5e-4)
    assert pinion["inertia"] == pytest.approx(25.39, abs=0.005) and pinion["viscous"] == pytest.approx(30.9, abs=0.05)
    combo = pinion.combinations[0]
    assert combo.name == "coulomb + offset" and combo.value == pytest.approx(23.5, abs=0.05)
    assert combo.stderr == pytest.approx(3.0, abs=0.05)
    assert pinion.sensitivity.cutoffs[0] == 7.5 and pinion.sensitivity.cutoffs[-1] == 120.0
    assert pinion.sensitivity.spread["inertia"] == pytest.approx(0.007, abs=5e-4)
    assert emps.sensitivity.spread["inertia"] == pytest.approx(0.0027, abs=5e-5)
    iv = scope["emps_iv"]
    np.testing.assert_allclose([iv[n] for n in ("inertia", "viscous", "coulomb", "offset")],
                               [95.14, 203.4, 20.40, -3.17], rtol=5e-4, atol=5e-3)
    assert iv.validate(scope["run"]) < 0.045 and iv.sensitivity.spread["inertia"] == pytest.approx(0.0031, abs=5e-5)
    h = hsm.sensitivity.quantities["inertia"]
    assert h[0] == pytest.approx(1.295e-4, rel=1e-3) and h[-1] == pytest.approx(0.517e-4, rel=1e-3)
    auto = scope["hsm_auto"]
    assert auto.cutoff == pytest.approx(7.27, abs=0.01) and auto["inertia"] == pytest.approx(1.274e-4, rel=1e-3)
    assert auto["viscous"] == pytest.approx(1.144e-4, rel=1e-3)
    assert auto.levels["coulomb_positive"][0] == pytest.approx(0.0334, abs=5e-5)
    assert auto.levels["coulomb_negative"][0] == pytest.approx(0.0150, abs=5e-5)


def test_identify_with_a_velocity_column_from_the_command_line(tmp_path):
    r = run(0.0, duration=2.0)
    cli.write_csv(r, tmp_path / "run.csv")
    cli.main(["identify", str(tmp_path / "run.csv"), "--velocity", "omega", "--drive", "i_ref", "--gain", str(KT),
              "--delay", "0.5", "--min-speed", "0.5", "--out", str(tmp_path / "out")])
    report = json.loads((tmp_path / "out" / "fit.json").read_text())["inverse_dynamics"]
    assert report["inertia"] == pytest.approx(J, rel=1e-3) and report["coulomb"] == pytest.approx(TC, rel=5e-3)
    with pytest.raises(SystemExit, match="--position or --velocity, not both"):
        cli.main(["identify", str(tmp_path / "run.csv"), "--velocity", "omega", "--position", "theta",
                  "--drive", "i_ref"])


# --- the cutoff: cross-validated choice, sensitivity, figure ----------------------------------------


def quantised_run(seed=1):
    """Table I in a velocity loop, 4000-count encoder: the angle the controller sees is quantised."""
    kp = J * 80.0 / KT
    cfg = replace(TABLE1, motor=replace(TABLE1.motor, inertia=J), friction=stribeck.Friction(coulomb=TC, viscous=B),
                  controller="velocity", compensation="none", velocity_pid=stribeck.Pid(kp=kp, ki=10 * kp),
                  current_limit=None,
                  sensor=stribeck.Sensor(counts_per_revolution=4000, velocity="difference", seed=seed))
    ref = scenarios.sine(cfg, 4.0, amplitude=30, frequency=1.0) + scenarios.sine(cfg, 4.0, amplitude=15,
                                                                                  frequency=3.7, phase=1.0)
    return stribeck.simulate(cfg, 4.0, omega_ref=ref)


def test_auto_cutoff_avoids_the_quantisation_noise_that_biases_the_inertia():
    r = quantised_run()
    fit = identify.inverse_dynamics(r.t, r.theta_meas, r.i_ref, gain=KT, delay=0.5, min_speed=0.5, cutoff_hz="auto")
    choice = fit.cutoff_choice
    assert fit.cutoff == choice.cutoff == choice.candidates[np.nanargmin(choice.errors)]
    assert choice.candidates[0] == pytest.approx(50.0) and choice.candidates[-1] == pytest.approx(1000.0)
    assert choice.folds == 5  # one run: each fifth held out in turn
    assert rel(fit["inertia"], J) < 0.01 and rel(fit["viscous"], B) < 0.01 and rel(fit["coulomb"], TC) < 0.01
    # at the top of the grid the differentiated quantisation noise pulls the inertia far down
    top = identify.inverse_dynamics(r.t, r.theta_meas, r.i_ref, gain=KT, delay=0.5, min_speed=0.5,
                                    cutoff_hz=choice.candidates[-1], sensitivity=False)
    assert top["inertia"] < 0.5 * J
    assert choice.errors[-1] > 2 * choice.errors.min()


def test_sensitivity_refits_at_a_factor_of_four_either_way():
    r = quantised_run()
    fit = identify.inverse_dynamics(r.t, r.theta_meas, r.i_ref, gain=KT, delay=0.5, min_speed=0.5, cutoff_hz=100.0)
    s = fit.sensitivity
    np.testing.assert_allclose(s.cutoffs, [25.0, 50.0, 100.0, 200.0, 400.0])
    np.testing.assert_array_equal(s.values[2], fit.values)
    other = identify.inverse_dynamics(r.t, r.theta_meas, r.i_ref, gain=KT, delay=0.5, min_speed=0.5, cutoff_hz=400.0,
                                      sensitivity=False)
    np.testing.assert_allclose(s.values[4], other.values, rtol=1e-12)
    assert s.spread["inertia"] == pytest.approx(np.max(np.abs(s.values[:, 0] / fit["inertia"] - 1)), rel=1e-12)
    assert s.quantities["coulomb_positive"][4] == pytest.approx(other.levels["coulomb_positive"][0], rel=1e-12)
    # near Nyquist the multiples that do not fit are left out
    near = identify.inverse_dynamics(r.t, r.theta_meas, r.i_ref, gain=KT, delay=0.5, min_speed=0.5, cutoff_hz=2000.0)
    np.testing.assert_allclose(near.sensitivity.cutoffs, [500.0, 1000.0, 2000.0, 4000.0])
    assert identify.inverse_dynamics(r.t, r.theta_meas, r.i_ref, gain=KT, cutoff_hz=100.0,
                                     sensitivity=False).sensitivity is None


def test_identification_figure_shows_residuals_and_the_sensitivity():
    from stribeck import plot

    r = quantised_run()
    fit = identify.inverse_dynamics(r.t, r.theta_meas, r.i_ref, gain=KT, delay=0.5, min_speed=0.5, cutoff_hz=100.0)
    fig, artists = plot.identification(fit)
    top, middle, bottom = fig.axes
    np.testing.assert_array_equal(middle.lines[0].get_ydata(), fit.residuals)
    assert len(bottom.lines) == len(fit.identified) + 1  # one per parameter, and the cutoff marker
    one_way = run(60.0, duration=2.0)
    with pytest.warns(identify.IdentifiabilityWarning):
        forward = identify.inverse_dynamics(one_way.t, one_way.theta, one_way.i_ref, gain=KT, delay=0.5)
    labels = [line.get_label() for line in plot.identification(forward)[0].axes[2].lines[:-1]]
    assert labels == ["inertia", "viscous", "coulomb + offset"]  # the combination in place of its terms
    for line in bottom.lines[:-1]:
        x, y = line.get_data()
        assert y[list(x).index(100.0)] == pytest.approx(1.0)  # each relative to its value at the fit's cutoff
    assert bottom.get_xscale() == "log"
    with pytest.raises(ValueError, match="a sequence of 3 Axes"):
        plot.identification(fit, ax=top)


@pytest.mark.skipif(not HSM.is_dir(), reason="../shared/data is not beside the clone")
def test_auto_cutoff_on_hsm150_from_the_command_line(tmp_path):
    logs = hsm150_logs()
    fit = identify.inverse_dynamics(logs, cutoff_hz="auto")
    assert fit.cutoff_choice.folds == 12
    assert 5.0 <= fit.cutoff <= 25.0 and rel(fit["inertia"], 1.2153e-4) < 0.06
    cli.main(["identify", str(HSM / "idf_*.mat"), "--time", "data:0", "--position", "data:2", "--drive", "data:4",
              "--cutoff", "auto", "--out", str(tmp_path)])
    report = json.loads((tmp_path / "fit.json").read_text())["inverse_dynamics"]
    assert report["cutoff_Hz"] == fit.cutoff and report["inertia"] == pytest.approx(fit["inertia"], rel=1e-12)
    assert report["cutoff_sensitivity"]["cutoffs_Hz"][0] == pytest.approx(fit.cutoff / 4)


# --- closed loop: IDIM-IV ---------------------------------------------------------------------------

M, FV, FC, OFF, G = 95.0, 200.0, 20.0, -3.0, 35.0  # an EMPS-like drive, N and m
KP, KV, TS = 160.0, 243.0, 1e-3


def emps_like_plant(reference, noise):
    """The rigid body in closed loop, written independently of the package: the exact solution of
    M v' = F - Fv v over ten substeps a sample (F = G u - offset - Fc sgn v), through each zero of the
    speed, where it sticks while the drive cannot overcome Coulomb friction. The controller sees the noisy position."""
    sub = 10
    h = TS / sub
    q = v = 0.0
    logged, drive_log, past = np.empty(len(reference)), np.empty(len(reference)), []
    for k, ref in enumerate(reference):
        meas = q + noise[k]
        logged[k] = meas
        speed = (meas - past[0]) / (2 * TS) if len(past) == 2 else 0.0
        past = (past + [meas])[-2:]
        u = max(-10.0, min(10.0, KP * KV * (ref - meas) - KV * speed))
        drive_log[k] = u
        force = G * u - OFF
        for _ in range(sub):
            left = h
            while left > 0 and not (v == 0.0 and abs(force) <= FC):
                d = math.copysign(1.0, v if v != 0.0 else force)
                vinf = (force - FC * d) / FV
                vn = vinf + (v - vinf) * math.exp(-FV * left / M)
                tz = -M / FV * math.log(vinf / (vinf - v)) if v != 0.0 and vn * v < 0 else left
                q += vinf * tz + (v - vinf) * M / FV * (1 - math.exp(-FV * tz / M))
                v = 0.0 if tz < left else vn
                left -= tz
    return logged, drive_log


def emps_like_reference(n=15000):
    t = np.arange(n) * TS
    return t, (0.1 * np.sin(2 * np.pi * 0.4 * t) + 0.04 * np.sin(2 * np.pi * 1.7 * t + 1)
               + 0.01 * np.sin(2 * np.pi * 4.1 * t))


def test_iv_removes_the_inertia_bias_that_coloured_noise_in_the_loop_gives_least_squares():
    t, ref = emps_like_reference()
    truth = np.array([M, FV, FC, OFF])
    ls_err, iv_err = [], []
    for seed in range(6):
        rng = np.random.default_rng(seed)
        noise = 1e-5 * scipy.signal.lfilter([1.0], [1.0, -0.9], rng.normal(size=len(t)))  # coloured, 23 um rms
        q, u = emps_like_plant(ref, noise)
        kw = dict(gain=G, delay=0.5, min_speed=0.01, sensitivity=False)
        ls = identify.inverse_dynamics(t, q, u, **kw)
        iv = identify.inverse_dynamics(t, q, u, method="iv", reference=ref,
                                       controller=identify.CascadeController(kp=KP, kv=KV, ts=TS, limit=10.0), **kw)
        assert iv.method == "iv" and 1 <= iv.iterations < 20 and ls.iterations == 0
        ls_err.append(ls.values / truth - 1)
        iv_err.append(iv.values / truth - 1)
    ls_err, iv_err = np.array(ls_err), np.array(iv_err)
    ls_bias, iv_bias = ls_err[:, 0].mean(), iv_err[:, 0].mean()
    ls_se = ls_err[:, 0].std(ddof=1) / math.sqrt(len(ls_err))
    assert ls_bias < -10 * ls_se  # least squares underestimates the inertia, well beyond its scatter
    assert abs(iv_bias) < 0.2 * abs(ls_bias)
    # the other parameters: IV no worse than LS, and both near the truth
    for j in (1, 2, 3):
        assert abs(iv_err[:, j].mean()) < abs(ls_err[:, j].mean()) + 2 * iv_err[:, j].std(ddof=1) / math.sqrt(6)
    assert np.all(np.abs(iv_err[:, :3].mean(axis=0)) < 0.02)


def test_iv_without_noise_is_least_squares_and_refusals():
    t, ref = emps_like_reference(6000)
    q, u = emps_like_plant(ref, np.zeros_like(t))
    ctl = identify.CascadeController(kp=KP, kv=KV, ts=TS, limit=10.0)
    kw = dict(gain=G, delay=0.5, min_speed=0.01, sensitivity=False)
    ls = identify.inverse_dynamics(t, q, u, **kw)
    iv = identify.inverse_dynamics(t, q, u, method="iv", reference=ref, controller=ctl, **kw)
    np.testing.assert_allclose(iv.values, ls.values, rtol=2e-3)
    np.testing.assert_allclose(iv.values[:3], [M, FV, FC], rtol=5e-3)
    # the package's simulation of the same loop follows the independent one
    qs, _, us = identify.simulate_rigid_body(t, ref, ctl, gain=G, inertia=M, viscous=FV, coulomb=FC, offset=OFF)
    assert np.sqrt(np.mean((qs - q) ** 2)) < 1e-3 * np.sqrt(np.mean(q**2))
    with pytest.raises(ValueError, match="needs controller"):
        identify.inverse_dynamics(t, q, u, method="iv", reference=ref, **kw)
    with pytest.raises(ValueError, match=r"needs reference: one array per run \(1\)"):
        identify.inverse_dynamics(t, q, u, method="iv", controller=ctl, **kw)
    with pytest.raises(ValueError, match="reference must have the length of its run"):
        identify.inverse_dynamics(t, q, u, method="iv", reference=ref[:-1], controller=ctl, **kw)
    with pytest.raises(ValueError, match="reference and controller are for method = 'iv'"):
        identify.inverse_dynamics(t, q, u, reference=ref, **kw)
    with pytest.raises(ValueError, match="method = 'ml' is not known"):
        identify.inverse_dynamics(t, q, u, method="ml", **kw)
    with pytest.raises(ValueError, match=r"kv = -1 is out of range"):
        identify.CascadeController(kp=KP, kv=-1, ts=TS)
    with pytest.raises(ValueError, match=r"inertia = -1(\.0)? is out of range"):
        identify.simulate_rigid_body(t, ref, ctl, gain=G, inertia=-1.0, viscous=FV, coulomb=FC)


@pytest.mark.skipif(not (DATA / "EMPS").is_dir(), reason="../shared/data is not beside the clone")
def test_emps_iv_beside_least_squares():
    cols = {"position": "qm", "drive": "vir", "gain": "gtau", "reference": "qg", "kp": "kp", "kv": "kv"}
    est = io.load_log(DATA / "EMPS" / "DATA_EMPS.mat", cols)
    ctl = identify.CascadeController(kp=est["kp"], kv=est["kv"], ts=est.ts, limit=10.0)
    # the controller structure of PROVENANCE.md reproduces the logged drive from the logged positions
    # (after its first two samples, whose speed estimate needs positions from before the log)
    ctl.reset()
    replay = np.array([ctl.step(g, q) for g, q in zip(est["reference"], est["position"])])
    misfit = (replay - est["drive"])[2:]
    assert np.sqrt(np.mean(misfit**2)) < 0.005 * np.sqrt(np.mean(est["drive"] ** 2))
    ls = identify.inverse_dynamics(est)
    iv = identify.inverse_dynamics(est, method="iv", reference=est["reference"], controller=ctl)
    np.testing.assert_allclose(iv.values, ls.values, rtol=5e-3)  # the encoder's noise is small on EMPS
    val = io.load_log(DATA / "EMPS" / "DATA_EMPS_PULSES.mat", cols)
    assert iv.validate(val) < 0.065 and iv.iterations >= 1


@pytest.mark.skipif(not RACK.is_dir(), reason="../shared/data is not beside the clone")
def test_rack_from_the_command_line_fails_with_a_message_or_fits_the_velocity(tmp_path, capsys):
    common = ["identify", str(RACK / "a3MR.csv"), "--time", "Time", "--time-scale", "1e-3", "--skip", "3",
              "--out", str(tmp_path)]
    with pytest.raises(SystemExit, match="stribeck: error: a3MR.csv: no steady state found in 1 log"):
        cli.main([*common, "--speed", "Analog 1", "--torque", "Analog 2"])
    with pytest.raises(SystemExit, match=r"stribeck: error: a3MR\.csv: --cutoff 5000(\.0)? is out of range"):
        cli.main([*common, "--velocity", "Analog 1", "--drive", "Analog 2", "--cutoff", "5000"])
    # the servo's own torque trace (% of rated, by the look of it) against its speed: the inertia in those units
    with pytest.warns(identify.IdentifiabilityWarning):
        cli.main([*common, "--velocity", "Analog 1", "--drive", "Analog 2", "--cutoff", "30"])
    report = json.loads((tmp_path / "fit.json").read_text())["inverse_dynamics"]
    assert report["inertia"] is not None and report["coulomb"] is None


@pytest.mark.skipif(not RACK.is_dir(), reason="../shared/data is not beside the clone")
def test_rack_two_files_from_the_command_line_through_a_json_list(tmp_path):
    spec = [
        {"path": str(RACK / "a3MR.csv"), "columns": {"v": "Analog 1"}, "time": "Time", "time_scale": 1e-3,
         "skip": 3, "scale": {"v": -0.02 / 60}},
        {"path": str(RACK / "a3NI.csv"), "columns": {"f": 1}, "time": 0, "skip": 3, "offset": 0.004,
         "scale": {"f": -200.0}},
    ]
    (tmp_path / "rack.json").write_text(json.dumps(spec))
    with pytest.warns(identify.IdentifiabilityWarning):
        cli.main(["identify", str(tmp_path / "rack.json"), "--velocity", "v", "--drive", "f", "--cutoff", "30",
                  "--linear", "--out", str(tmp_path / "out")])
    report = json.loads((tmp_path / "out" / "fit.json").read_text())["inverse_dynamics"]
    log = io.load_log([io.File(**{**e, "path": Path(e["path"])}) for e in spec])
    with pytest.warns(identify.IdentifiabilityWarning):
        fit = identify.inverse_dynamics(log.t, velocity=log["v"], drive=log["f"], cutoff_hz=30.0)
    assert report["inertia"] == fit["inertia"] and 24 < fit["inertia"] < 27
    # without the load cell's zero taken off, the constant carries it: coulomb + offset = level + zero
    assert report["combinations"]["coulomb + offset"]["value"] == pytest.approx(
        23.46 - 200 * np.mean(np.genfromtxt(RACK / "a3NI.csv", delimiter=",", skip_header=4)[:10, 1]), abs=0.5)
    (tmp_path / "bad.json").write_text(json.dumps([{"path": "x.csv", "colums": {}}]))
    with pytest.raises(SystemExit, match="bad.json: .*unexpected keyword argument 'colums'"):
        cli.main(["identify", str(tmp_path / "bad.json"), "--velocity", "v", "--drive", "f"])
    with pytest.raises(SystemExit, match=r"velocity = 'w': no signal 'w' in rack.json; it has \['f', 'v'\]"):
        cli.main(["identify", str(tmp_path / "rack.json"), "--velocity", "w", "--drive", "f"])


@pytest.mark.skipif(not (DATA / "EMPS").is_dir(), reason="../shared/data is not beside the clone")
def test_emps_iv_from_the_command_line(tmp_path):
    emps = DATA / "EMPS" / "DATA_EMPS.mat"
    common = ["identify", str(emps), "--position", "qm", "--drive", "vir", "--gain", "gtau", "--linear",
              "--out", str(tmp_path)]
    cli.main([*common, "--method", "iv", "--reference", "qg", "--kp", "kp", "--kv", "kv", "--limit", "10"])
    report = json.loads((tmp_path / "fit.json").read_text())["inverse_dynamics"]
    cols = {"position": "qm", "drive": "vir", "gain": "gtau", "reference": "qg", "kp": "kp", "kv": "kv"}
    log = io.load_log(emps, cols)
    fit = identify.inverse_dynamics(log, method="iv", reference=log["reference"],
                                    controller=identify.CascadeController(kp=log["kp"], kv=log["kv"], ts=log.ts,
                                                                          limit=10.0))
    assert report["method"] == "iv" and report["iv_iterations"] == fit.iterations
    assert report["inertia"] == fit["inertia"] and report["coulomb"] == fit["coulomb"]
    with pytest.raises(SystemExit, match="--method iv needs --reference, --kp and --kv"):
        cli.main([*common, "--method", "iv", "--reference", "qg"])
