"""The bindings give the Rust crates' results: the thesis circle's summary, an Allan deviation
and its noise terms, the Kalman and other estimator runs, the FlightController's commands.

Tolerance 1e-12 (relative, with the same absolute floor for values near zero): the bindings call
the same Rust code with the same inputs on the same machine, so the results are expected to be
bit-identical; 1e-12 is the issue's bound and still fails any real difference (one f32 ulp is
1e-7 relative).
"""

import math

import numpy as np

import quad_sim as q

TOL = 1e-12


def close(actual, expected):
    np.testing.assert_allclose(
        np.asarray(actual, dtype=float), np.asarray(expected, dtype=float), rtol=TOL, atol=TOL
    )


def test_thesis_circle_summary_equals_rust(rust_reference):
    ref = rust_reference["circle"]
    out = q.thesis_experiment("circle", seed=ref["seed"])
    rows, ref_rows = out["summary"]["rows"], ref["summary"]["rows"]
    assert len(rows) == len(ref_rows) > 0
    for row, r in zip(rows, ref_rows):
        for key in ("experiment", "mode", "metric", "unit", "status", "claim"):
            assert row[key] == r[key], (key, row, r)
        if r["value"] is None:
            assert row["value"] is None
        else:
            close(row["value"], r["value"])
    assert out["summary"]["failures"] == ref["summary"]["failures"]
    first = out["runs"][0]
    assert first.name == ref["first_run"]
    close(first.log["x_m"], ref["first_run_x_m"])
    close(first.log["y_m"], ref["first_run_y_m"])


def test_allan_deviation_equals_rust(rust_reference):
    ref = rust_reference["allan"]
    n = len(ref["samples"])
    t = np.arange(n) / ref["rate_hz"]
    readings, due = q.Gyro(q.GyroConfig.thesis(), seed=ref["seed"]).run(t, np.zeros((n, 3)))
    assert due.all()
    close(readings, ref["samples"])
    curve = q.AllanDeviation(readings[:, 0], ref["rate_hz"], grid="decade", points_per_decade=10)
    close(curve.tau_s, ref["tau_s"])
    close(curve.deviation, ref["deviation"])
    noise = curve.identify_gyro_noise()
    for term in ("angle_random_walk", "bias_instability", "rate_random_walk", "rate_ramp"):
        if ref["noise"][term] is None:
            assert noise[term] is None, term
        else:
            for key in ("value", "tau_min_s", "tau_max_s"):
                close(noise[term][key], ref["noise"][term][key])
    close(noise["minimum"]["deviation"], ref["noise"]["minimum_deviation"])


def test_kalman_run_equals_rust(rust_reference):
    ref = rust_reference["estimators"]
    dt = ref["dt_s"]
    rate, accel = np.array(ref["rate_rad_s"]), np.array(ref["accel_angle_rad"], dtype=float)
    assert np.isnan(accel).any(), "the reference must exercise the predict-only samples"
    angle, bias = q.AngleBiasKalman(sample_period_s=dt).run(rate, accel)
    close(angle, ref["kalman_angle_rad"])
    close(bias, ref["kalman_bias_rad_s"])
    driver, _ = q.ArDroneKalman(sample_period_s=dt).run(rate, accel)
    close(driver, ref["driver_kalman_angle_rad"])
    close(q.HighPassGyroIntegrator(2.0, sample_period_s=dt).run(rate), ref["high_pass_angle_rad"])


def test_position_kalman_and_regression_equal_rust(rust_reference):
    ref = rust_reference["estimators"]
    fixes = np.array(ref["position_fix_m"], dtype=float)
    p, v = q.PositionKalman(sample_period_s=ref["dt_s"]).run(fixes, ref["position_accel_m_s2"])
    close(p, ref["position_kalman_m"])
    close(v, ref["position_kalman_m_s"])
    vz = q.RegressionDerivative(0.04, window=3).run(ref["heights_m"])
    expected = np.array(ref["regression_m_s"], dtype=float)
    assert np.isnan(vz[0]) and np.isnan(expected[0])
    close(vz[1:], expected[1:])


def test_flight_controller_steps_equal_rust(rust_reference):
    ref = rust_reference["flight"]
    fc = q.FlightController(q.FlightConfig.ardrone())
    sp = q.SetPoints(height_m=ref["height_setpoint_m"])
    for k, (inp, out) in enumerate(zip(ref["inputs"], ref["outputs"])):
        o = fc.step(inp["gyro_rad_s"], inp["accel_g"], ref["dt_s"], inp["height_m"], sp)
        assert o.motor_pwm == out["motor_pwm"], k
        close(o.motor_fraction, out["motor_fraction"])
        close(o.estimate["roll_rad"], out["roll_rad"])
        close(o.estimate["vertical_speed_m_s"], out["vertical_speed_m_s"])
    assert fc.mode in ("take_off", "flying")
    assert not math.isnan(fc.estimate["height_m"])


def test_plant_equals_rust(rust_reference):
    ref = rust_reference["plant"]
    plant = q.Plant()
    plant.hover(ref["hover_position_m"])
    states = plant.run(ref["motor_speed_rad_s"], ref["dt_s"])
    close(states["position_m"], ref["position_m"])
    close(states["euler_rad"], ref["euler_rad"])
