//! Python bindings of the quad family (PyO3): the extension module `quad_sim._native`, which
//! the Python package `quad_sim` re-exports. One file per part of the family; every class and
//! function documents its units; every Rust error becomes a `quad_sim.QuadError` subclass with
//! the Rust message.

mod arrays;
mod dynamics;
mod errors;
mod estimators_angle;
mod estimators_model;
mod estimators_position;
mod flight;
mod identification;
mod regression;
mod replay;
mod sensors;
mod sim;

use pyo3::prelude::*;

/// The quad family from Python: model, sensors, identification, estimators, controller,
/// simulator and replay of the Parrot AR.Drone of Yue Sun's 2012 thesis.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The gravity of the estimators' tilt-to-acceleration model, m/s^2.
    m.add("GRAVITY_M_S2", quad_sim::estimators::GRAVITY_M_S2)?;
    m.add("QuadError", py.get_type::<errors::QuadError>())?;
    m.add("DynamicsError", py.get_type::<errors::DynamicsError>())?;
    m.add("SensorError", py.get_type::<errors::SensorError>())?;
    m.add("AllanError", py.get_type::<errors::AllanError>())?;
    m.add("EstimatorError", py.get_type::<errors::EstimatorError>())?;
    m.add("FlightError", py.get_type::<errors::FlightError>())?;
    m.add("SampleRejected", py.get_type::<errors::SampleRejected>())?;
    m.add("SimError", py.get_type::<errors::SimError>())?;
    m.add("ReplayError", py.get_type::<errors::ReplayError>())?;

    m.add_class::<dynamics::PyPlant>()?;
    m.add_class::<identification::PyAllanDeviation>()?;
    m.add_function(wrap_pyfunction!(identification::identify_gyro_noise, m)?)?;

    m.add_class::<sensors::PyGyroConfig>()?;
    m.add_class::<sensors::PyAccelerometerConfig>()?;
    m.add_class::<sensors::PyAltimeterConfig>()?;
    m.add_class::<sensors::PyKinectConfig>()?;
    m.add_class::<sensors::PyGyro>()?;
    m.add_class::<sensors::PyAccelerometer>()?;
    m.add_class::<sensors::PyAltimeter>()?;
    m.add_class::<sensors::PyKinect>()?;
    m.add_function(wrap_pyfunction!(sensors::specific_force_body, m)?)?;

    m.add_class::<estimators_angle::PyHighPass>()?;
    m.add_class::<estimators_angle::PyComplementary>()?;
    m.add_class::<estimators_angle::PyAlphaComplementary>()?;
    m.add_class::<estimators_angle::PyAngleBiasKalmanConfig>()?;
    m.add_class::<estimators_angle::PyAngleBiasKalman>()?;
    m.add_class::<estimators_angle::PyArDroneKalmanConfig>()?;
    m.add_class::<estimators_angle::PyArDroneKalman>()?;
    m.add_function(wrap_pyfunction!(estimators_angle::accel_tilt, m)?)?;
    m.add_class::<estimators_position::PyLowPass>()?;
    m.add_class::<estimators_position::PyLowPassDerivative>()?;
    m.add_class::<estimators_position::PyLowPassPosition>()?;
    m.add_class::<estimators_position::PyPositionComplementary>()?;
    m.add_class::<estimators_position::PyPositionKalman>()?;
    m.add_class::<estimators_model::PyDragVelocity>()?;
    m.add_class::<estimators_model::PyWindPosition>()?;
    m.add_class::<estimators_model::PyTorqueKalman>()?;
    m.add_class::<estimators_model::PyTorqueComplementary>()?;
    m.add_class::<regression::PyRegression>()?;
    m.add_class::<regression::PyTimedRegression>()?;
    m.add_function(wrap_pyfunction!(
        estimators_position::horizontal_acceleration,
        m
    )?)?;

    m.add_class::<flight::PyFlightConfig>()?;
    m.add_class::<flight::PySetPoints>()?;
    m.add_class::<flight::PyFlightOutput>()?;
    m.add_class::<flight::PyFlightController>()?;

    m.add_class::<sim::PySimRun>()?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::thesis_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(sim::thesis_scenario, m)?)?;
    m.add_class::<replay::PyFlightLog>()?;
    m.add_function(wrap_pyfunction!(replay::write_replay_html, m)?)?;
    m.add_function(wrap_pyfunction!(replay::write_replay_gif, m)?)?;
    Ok(())
}
