"""The Python face of the bindings: exceptions with the Rust messages, array shapes and the NaN
conventions, stepwise objects agreeing with the array runs, configurations, the simulator's
inputs and outputs, the replay writer, and the stubs matching the module."""

import ast
import json
import math
import pathlib

import numpy as np
import pytest

import quad_sim as q
from quad_sim import _native

DT = 0.005


def test_errors_are_quad_errors_with_the_rust_message():
    assert issubclass(q.QuadError, ValueError)
    for cls in (q.SensorError, q.AllanError, q.EstimatorError, q.FlightError, q.SimError, q.ReplayError):
        assert issubclass(cls, q.QuadError)
    assert issubclass(q.SampleRejected, q.FlightError)
    with pytest.raises(q.EstimatorError, match="time_constant_s"):
        q.HighPassGyroIntegrator(-1.0)
    with pytest.raises(q.AllanError, match="NaN|finite"):
        q.AllanDeviation([0.0, float("nan"), 1.0, 2.0], 100.0)
    cfg = q.FlightConfig()
    cfg.nominal_dt_s = -1.0
    with pytest.raises(q.FlightError, match="nominal_dt_s"):
        q.FlightController(cfg)
    with pytest.raises(q.SimError, match="duration_s"):
        q.simulate({"name": "x"})


def test_refused_sample_leaves_the_filter_unchanged_and_names_the_sample():
    k = q.AngleBiasKalman(sample_period_s=DT)
    k.step(0.1, 0.0)
    before = (k.angle_rad, k.bias_rad_s, k.covariance)
    with pytest.raises(q.EstimatorError):
        k.update(0.0, 0.0, -1.0)
    assert (k.angle_rad, k.bias_rad_s, k.covariance) == before
    with pytest.raises(q.EstimatorError, match="sample 2"):
        q.ComplementaryFilter(1.0, DT).run([0.0, 0.0, float("inf")], [0.0, 0.0, 0.0])


def test_flight_controller_rejection_carries_the_output():
    fc = q.FlightController()
    sp = q.SetPoints(height_m=1.0)
    good = fc.step((0, 0, 0), (0, 0, 1), DT, 0.27, sp)
    assert good.mode == "take_off"
    with pytest.raises(q.SampleRejected, match="dt") as e:
        fc.step((0, 0, 0), (0, 0, 1), 5.0, None, sp)
    assert e.value.output.rejected_in_a_row == 1
    assert e.value.output.motor_pwm == good.motor_pwm
    assert fc.step((0, 0, 0), (0, 0, 1), DT, None, sp).rejected_in_a_row == 0
    fc.kill()
    assert fc.mode == "motors_off"


def test_flight_config_holds_the_ardrone_defaults_and_changes():
    c = q.FlightConfig.ardrone()
    assert c.attitude_estimator == {"kind": "high_pass", "time_constant_s": 2.0}
    assert c.position_filter["kind"] == "low_pass"
    assert c.nominal_dt_s == pytest.approx(0.005)
    assert math.degrees(c.max_tilt_setpoint_rad) == pytest.approx(12.0, rel=1e-6)
    c.use_kalman()
    c.use_kalman_position(measurement_std_m=0.03)
    c.set_pid("height", kp=1.5 * c.pid("height")["kp"])
    c.validate()
    assert c.attitude_estimator["kind"] == "kalman"
    assert c.position_filter["measurement_std_m"] == pytest.approx(0.03)
    with pytest.raises(ValueError, match="channel"):
        c.pid("thrust")
    # A configuration is a value: changing it after building a controller changes nothing there.
    fc = q.FlightController(c)
    c.use_high_pass(1.0)
    assert fc.step((0, 0, 0), (0, 0, 1), DT).mode == "motors_off"


@pytest.mark.parametrize(
    "make",
    [
        lambda: q.ComplementaryFilter(0.5, DT),
        lambda: q.AlphaComplementaryFilter(0.5, DT),
        lambda: q.AngleBiasKalman(sample_period_s=DT),
        lambda: q.ArDroneKalman(sample_period_s=DT),
    ],
)
def test_angle_filter_run_equals_its_steps(make):
    rng = np.random.default_rng(5)
    rate = 0.02 + 0.01 * rng.standard_normal(500)
    accel = 0.1 + 0.05 * rng.standard_normal(500)
    accel[::3] = np.nan
    out = make().run(rate, accel)
    angles = out[0] if isinstance(out, tuple) else out
    f = make()
    stepped = [f.predict(w, DT) if np.isnan(a) else f.step(w, a) for w, a in zip(rate, accel)]
    np.testing.assert_array_equal(angles, stepped)
    # A scalar dt and an array of the same dt take the `update` path, identical to each other.
    g, h = make(), make()
    by_scalar = g.run(rate, accel, DT)
    by_array = h.run(rate, accel, np.full(500, DT))
    np.testing.assert_array_equal(np.asarray(by_scalar), np.asarray(by_array))


def test_run_without_a_period_needs_dt():
    with pytest.raises(q.EstimatorError, match="sample_period_s"):
        q.ComplementaryFilter(0.5).run([0.0], [float("nan")])
    assert q.ComplementaryFilter(0.5).run([0.0, 0.0], [0.1, 0.1], DT).shape == (2,)


def test_position_filters_and_first_order_filters():
    z = np.linspace(0.0, 1.0, 200)
    z[1::2] = np.nan
    p, v = q.LowPassPositionFilter(0.05, 0.1, DT).run(z)
    assert p.shape == v.shape == (200,) and np.isfinite(p).all()
    p2, v2 = q.PositionComplementaryFilter(sample_period_s=DT).run(z, np.zeros(200))
    assert np.isfinite(v2).all()
    lp = q.LowPass.from_alpha(0.9, DT)
    y = lp.run(np.ones(100))
    assert y[-1] == pytest.approx(1.0, abs=1e-3) and lp.output == y[-1]
    d = q.TimedRegressionDerivative(3).run(2.0 * np.arange(10) * 0.04, 0.04)
    assert np.isnan(d[0]) and d[-1] == pytest.approx(2.0, rel=1e-5)
    with pytest.raises(q.EstimatorError, match="window"):
        q.RegressionDerivative(0.04, window=9)


def test_tilt_and_horizontal_acceleration():
    roll, pitch = q.accel_tilt([[0.0, math.sin(0.1), math.cos(0.1)]])
    assert roll[0] == pytest.approx(0.1, rel=1e-6) and pitch[0] == pytest.approx(0.0, abs=1e-7)
    a = q.horizontal_acceleration([0.1], [0.0], [-0.2], [0.0])
    assert a.shape == (1, 2) and a[0, 0] == pytest.approx(0.1 * q.GRAVITY_M_S2 - 0.2, rel=1e-6)


def test_plant_falls_and_hovers_as_newton_says():
    plant = q.Plant()
    plant.set_state(position_m=[0.0, 0.0, 10.0])
    plant.step([0.0] * 4, 0.5)
    # Free fall from rest with the rotors stopped: z = z0 - g t^2 / 2 (RK4 is exact on it).
    assert plant.state["position_m"][2] == pytest.approx(10.0 - 0.5 * plant.gravity_m_s2 * 0.25, abs=1e-9)
    plant.hover([1.0, 2.0, 1.5])
    w = plant.hover_speed_rad_s
    states = plant.run(np.full((1000, 4), w), 1e-3)
    np.testing.assert_allclose(states["position_m"], np.tile([1.0, 2.0, 1.5], (1000, 1)), atol=1e-9)
    with pytest.raises(q.DynamicsError):
        plant.step([w] * 4, -1.0)
    assert plant.state["position_m"] == pytest.approx([1.0, 2.0, 1.5], abs=1e-9)


def test_sensor_models_generate_arrays_and_agree_with_sample():
    t = np.arange(400) * DT
    readings, due = q.Gyro(seed=3).run(t, np.zeros((400, 3)))
    assert readings.shape == (400, 3) and due.all()
    g = q.Gyro(seed=3)
    np.testing.assert_array_equal(readings, [g.sample(ti, (0, 0, 0)) for ti in t])
    h, due = q.Altimeter(seed=1).run(t, np.full(400, 1.0))
    assert due.sum() == pytest.approx(400 * DT * 25, abs=1)
    assert np.isnan(h[~due]).all() and h[due].mean() == pytest.approx(1.2256 - 0.0441, abs=0.01)
    fixes, due = q.Kinect(seed=1).run(t, np.tile([0.0, 0.0], (400, 1)))
    assert due.any() and np.isnan(fixes).all(), "outside the Kinect's area: no fix"
    with pytest.raises(q.SensorError, match="sample 1"):
        q.Gyro().run([0.1, 0.0], np.zeros((2, 3)))
    cfg = q.AccelerometerConfig.ardrone()
    cfg.lsb_g = None
    a, _ = q.Accelerometer(cfg, seed=2).run(t, q.specific_force_body(np.zeros((400, 3)), np.zeros((400, 3))))
    assert a[:, 2].mean() == pytest.approx(1.0, abs=1e-3)


def test_gyro_config_round_trips_the_thesis_values():
    c = q.GyroConfig.thesis()
    assert c.bias_averaging_time_s == pytest.approx([30.0, 3.0, 3.0])
    c.bias_averaging_time_s = [0.0, 0.0, 0.0]
    c.rate_random_walk_rad_s_sqrt_s = [1e-5, 0.0, 0.0]
    c.validate()
    assert q.Gyro(c).config.rate_random_walk_rad_s_sqrt_s[0] == pytest.approx(1e-5)
    c.angle_random_walk_rad_sqrt_s = [-1.0, 0.0, 0.0]
    with pytest.raises(q.SensorError):
        c.validate()


def test_allan_deviation_of_white_noise():
    rng = np.random.default_rng(1)
    sigma, rate = 0.01, 100.0
    curve = q.AllanDeviation(sigma * rng.standard_normal(100_000), rate)
    # White noise: sigma(tau) = sigma / sqrt(tau * rate); at m = 1 within a few % for 1e5 samples.
    assert curve.deviation[0] == pytest.approx(sigma, rel=0.02)
    noise = q.identify_gyro_noise(curve)
    assert noise["angle_random_walk"]["value"] == pytest.approx(sigma / math.sqrt(rate), rel=0.05)
    assert set(curve.to_dict()) == {"tau_s", "averaging_factor", "deviation", "clusters"}
    assert len(q.AllanDeviation(np.ones(64), 1.0, grid=[1, 2, 3])) == 3


def test_simulate_takes_a_dict_or_json_and_returns_numpy_columns(tmp_path):
    scenario = q.thesis_scenario("hover", duration_s=1.0)
    run = q.simulate(scenario)
    again = q.simulate(json.dumps(scenario))
    assert run.completed and run.outcome == "completed"
    log = run.log
    assert list(log) == q.SimRun.columns()
    np.testing.assert_array_equal(log["z_m"], again.log["z_m"])
    assert log["z_m"] == pytest.approx(np.full_like(log["z_m"], scenario["initial_position_m"][2]), abs=0.05)
    assert run.scenario == scenario
    run.write_csv(tmp_path / "hover.csv")
    header = (tmp_path / "hover.csv").read_text().splitlines()[0]
    assert header.split(",") == q.SimRun.columns()
    realistic = q.simulate(q.thesis_scenario("hover", mode="realistic", seed=2, duration_s=1.0), models="family_defaults", flight=q.FlightConfig())
    assert realistic.completed
    with pytest.raises(ValueError, match="models"):
        q.simulate(scenario, models="other")


def test_replay_writer(tmp_path):
    run = q.simulate(q.thesis_scenario("circle", laps=0.5))
    log = run.to_flight_log("circle")
    assert len(log) == len(run.log["t_s"])
    q.write_replay_html(tmp_path / "r.html", [log], title="a circle")
    assert "a circle" in (tmp_path / "r.html").read_text()
    frames = q.write_replay_gif(tmp_path / "r.gif", [log], max_frames=10)
    assert 2 <= frames <= 10 and (tmp_path / "r.gif").read_bytes()[:6] == b"GIF89a"
    cols = log.to_dict()
    built = q.FlightLog("copy", cols["time_s"], cols["position_m"], cols["attitude_rad"], camera_fix_m=cols["camera_fix_m"])
    np.testing.assert_array_equal(built.to_dict()["camera_fix_m"], cols["camera_fix_m"])
    log.write_csv(tmp_path / "log.csv")
    np.testing.assert_array_equal(q.FlightLog.read_csv(tmp_path / "log.csv").to_dict()["position_m"], cols["position_m"])
    with pytest.raises(q.ReplayError, match="sample 1"):
        q.FlightLog("bad", [0.0, 0.0], np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        q.FlightLog("bad", [0.0], np.zeros((1, 2)), np.zeros((1, 3)))


def test_model_based_estimators_over_arrays_and_stepwise():
    # Cruising forward at 1 m/s through still air at hover thrust (the Rust doc example): the
    # pitch whose gravity share balances the drag; the accelerometer reads the drag alone.
    total = 4.0 * 3054.4
    k = 0.2 / 0.4305 / total * total
    pitch = math.asin(k * 1.0 / 9.81)
    n = 400
    accel = np.tile([-k, 0.0, 9.81], (n, 1))
    angles = np.tile([0.0, pitch], (n, 1))
    rates = np.zeros((n, 3))
    v = q.DragVelocityFilter().run(accel, angles, rates, np.zeros(n), np.full(n, total), DT)
    assert v.shape == (n, 2)
    assert abs(v[-1, 0] - 1.0) < 0.05
    stepwise = q.DragVelocityFilter()
    for i in range(n):
        u = stepwise.update(accel[i], angles[i], rates[i], 0.0, total, DT)
    assert u == (v[-1, 0], v[-1, 1])
    assert stepwise.air_velocity_body_m_s == u
    with pytest.raises(q.EstimatorError, match="sample 3"):
        bad = angles.copy()
        bad[3, 0] = float("nan")
        q.DragVelocityFilter().run(accel, bad, rates, np.zeros(n), np.full(n, total), DT)

    # The wind: dead-reckoning on an air velocity of -2 m/s along x while the fixes stand still.
    w = q.WindPositionFilter()
    m = 4000
    fixes = np.zeros((m, 2))
    fixes[1::6] = np.nan  # some samples without a fix
    pos, wind = w.run(np.tile([-2.0, 0.0], (m, 1)), fixes, DT)
    assert pos.shape == wind.shape == (m, 2)
    assert abs(wind[-1, 0] - 2.0) < 0.05 and abs(wind[-1, 1]) < 0.05
    assert w.wind_m_s == (wind[-1, 0], wind[-1, 1])

    # Attitude from the torque: held at 0.1 rad of roll at rest, the accelerometer's angle wins
    # in the long run (the Rust doc example of the complementary form).
    c = q.TorqueAttitudeComplementary(0.02, 1.0, 4.0)
    z = np.zeros((20000, 2))
    held = np.tile([0.1, 0.0], (20000, 1))
    a = c.run(z, z, held, DT)
    assert abs(a[-1, 0] - 0.1) < 1e-3
    kf = q.TorqueAttitudeKalman()
    b = kf.run(z[:500], z[:500], held[:500], DT, drag_accel_xy_m_s2=z[:500], drag_rate_per_s=np.ones(500))
    assert b.shape == (500, 2) and np.all(np.isfinite(b))
    one = q.TorqueAttitudeKalman()
    for i in range(500):
        r = one.update(z[i], z[i], held[i], DT, drag_accel_xy_m_s2=z[i], drag_rate_per_s=1.0)
    assert r == (b[-1, 0], b[-1, 1])
    with pytest.raises(ValueError, match="both"):
        q.TorqueAttitudeKalman().run(z, z, held, DT, drag_accel_xy_m_s2=z)


def test_model_based_runs_take_any_array_layout():
    # The array runs borrow C-contiguous (n, K) inputs and copy the others: a Fortran-ordered
    # array and a strided view give the results of their C-ordered copies, bit for bit.
    rng = np.random.default_rng(3)
    n = 300
    accel = np.column_stack([0.1 * rng.standard_normal(n), 0.1 * rng.standard_normal(n), np.full(n, 9.81)])
    angles = 0.02 * rng.standard_normal((n, 2))
    wide = np.zeros((n, 6))
    wide[:, ::2] = 0.01 * rng.standard_normal((n, 3))
    rates = wide[:, ::2]  # a strided view, not contiguous
    assert not rates.flags.c_contiguous
    total = np.full(n, 4.0 * 3054.4)
    plain = q.DragVelocityFilter().run(accel, angles, np.ascontiguousarray(rates), np.zeros(n), total, DT)
    other = q.DragVelocityFilter().run(np.asfortranarray(accel), np.asfortranarray(angles), rates, np.zeros(n), total, DT)
    assert np.array_equal(plain, other)
    alpha = rng.standard_normal((n, 2))
    c = q.TorqueAttitudeKalman().run(alpha, angles, angles, DT)
    f = q.TorqueAttitudeKalman().run(np.asfortranarray(alpha), angles.T.copy().T, angles, DT)
    assert np.array_equal(c, f)


def test_stubs_match_the_module():
    stub = ast.parse((pathlib.Path(q.__file__).parent / "_native.pyi").read_text())
    classes = {n.name: n for n in stub.body if isinstance(n, ast.ClassDef)}
    functions = {n.name for n in stub.body if isinstance(n, ast.FunctionDef)}
    functions |= {n.target.id for n in stub.body if isinstance(n, ast.AnnAssign)}
    public = {name for name in dir(_native) if not name.startswith("_")}
    stubbed = {name for name in set(classes) | functions if not name.startswith("_")}
    assert public == stubbed
    for name, node in classes.items():
        if name.startswith("_") or issubclass(getattr(_native, name), BaseException):
            continue
        members = set()
        for cls in [node] + [classes[b.id] for b in node.bases if isinstance(b, ast.Name) and b.id in classes]:
            members |= {m.name for m in cls.body if isinstance(m, ast.FunctionDef)}
            members |= {m.target.id for m in cls.body if isinstance(m, ast.AnnAssign)}
        runtime = getattr(_native, name)
        for m in members:
            assert hasattr(runtime, m), f"{name}.{m} is in the stubs, not in the module"
        for m in dir(runtime):
            if not m.startswith("_"):
                assert m in members, f"{name}.{m} is in the module, not in the stubs"
