//! The controller in the loop: perfect mode (quad-control's FlightLoops on the true state) or
//! realistic mode (the FlightController on the sensor samples).

#[allow(
    unused_imports,
    reason = "the parent's imports, glob-imported as one list for the moved code"
)]
use super::*;

/// The controller in the loop.
#[derive(Debug, Clone)]
#[allow(
    clippy::large_enum_variant,
    reason = "one controller per simulator, stored inline to keep the step free of indirection"
)]
pub(super) enum Controller {
    /// Perfect mode: the local and global loops on the true state.
    Perfect {
        loops: FlightLoops,
        global_schedule: Schedule,
        last_global_s: Option<f64>,
    },
    /// Perfect mode with quad-control's geometric (SE(3)) controller on the true state.
    Geometric(GeometricController),
    /// Realistic mode: the FlightController on the sensor samples.
    Realistic(FlightController),
}

/// The FlightConfig of a realistic run: `models.flight` with the scenario's filters, tuned as
/// the bank's.
pub(super) fn flight_config(models: &Models, scenario: &Scenario) -> FlightConfig {
    let b = &models.bank;
    let mut f = models.flight;
    f.nominal_dt_s = (1.0 / scenario.config.controller_rate_hz) as f32;
    f.height_period_s = (1.0 / scenario.config.sonar_rate_hz) as f32;
    f.attitude_estimator = match scenario.local_filter {
        LocalFilter::HighPass => AttitudeEstimator::HighPass {
            time_constant_s: b.high_pass_tau_s,
        },
        // The FlightController has no plain integral: a high-pass with a time constant of
        // 10^4 s is one to within 1e-4 relative over the longest run.
        LocalFilter::DirectIntegration => AttitudeEstimator::HighPass {
            time_constant_s: 1.0e4,
        },
        LocalFilter::Complementary => AttitudeEstimator::Complementary {
            time_constant_s: b.complementary_tau_s,
        },
        LocalFilter::Kalman => AttitudeEstimator::Kalman(b.kalman),
    };
    f.position_filter = match scenario.global_filter {
        GlobalFilter::LowPass => PositionFilterKind::LowPass {
            position_time_constant_s: b.low_pass_position_tau_s,
            velocity_time_constant_s: b.low_pass_velocity_tau_s,
        },
        GlobalFilter::Complementary => PositionFilterKind::Complementary(b.position_complementary),
        // Fixes reach the FlightController calibrated (this edge inverts the camera model),
        // so its Kalman filter's camera is the identity.
        GlobalFilter::Kalman => PositionFilterKind::Kalman(quad_estimators::PositionKalmanConfig {
            camera: CameraAxis::IDENTITY,
            ..b.position_kalman
        }),
    };
    f
}

impl Simulator {
    /// The set point at scenario time `t`; during the pre-roll, the start of the scenario held
    /// level.
    pub(super) fn setpoint_at(&self, t: f64) -> Setpoint {
        let mut sp = self.scenario.reference.setpoint(t.max(0.0));
        if t < 0.0 {
            sp.roll_rad = 0.0;
            sp.pitch_rad = 0.0;
            if let Some(p) = &mut sp.position_m {
                *p = self.start_xy;
            }
            if let Some(v) = &mut sp.velocity_m_s {
                *v = [0.0; 2];
            }
        }
        sp
    }

    /// The reference with its derivatives for the feed-forward and geometric controllers at
    /// scenario time `t`: during the pre-roll, the start held still at the set point's height.
    fn trajectory_at(&self, t: f64, sp: &Setpoint) -> TrajectorySample {
        let still = |[x, y]: [f64; 2]| TrajectorySample {
            position_m: [x as f32, y as f32, sp.height_m as f32],
            yaw_rad: sp.yaw_rad as f32,
            ..TrajectorySample::default()
        };
        if t < 0.0 {
            return still(self.start_xy);
        }
        self.scenario
            .reference
            .trajectory_sample(t)
            .unwrap_or_else(|| still(sp.position_m.unwrap_or(self.start_xy)))
    }

    pub(super) fn control(&mut self, tau: f64, t: f64) -> Result<(), (&'static str, String)> {
        let dt = self
            .last_controller_s
            .map_or(1.0 / self.scenario.config.controller_rate_hz, |t0| tau - t0)
            as f32;
        self.last_controller_s = Some(tau);
        self.setpoint = self.setpoint_at(t);
        if self.at_rest {
            // Motors off on the floor: only the sensors and the filter bank run.
            return Ok(());
        }
        let sp = self.setpoint;
        // The reference's derivatives, for the controllers that use them.
        let reference = (self.scenario.config.position_control != PositionControl::Cascaded)
            .then(|| self.trajectory_at(t, &sp));
        match &mut self.controller {
            Controller::Perfect {
                loops,
                global_schedule,
                last_global_s,
            } => {
                // The control stage of the FlightController on the true state (the position
                // always fresh), at the camera rate for the position loop.
                let e = self.state.euler();
                let w = &self.state.angular_velocity_body_rad_s;
                let v = self.state.velocity_earth_m_s();
                let p = self.state.position_m;
                self.estimate = Estimate {
                    roll_rad: e.roll as f32,
                    pitch_rad: e.pitch as f32,
                    yaw_rad: e.yaw as f32,
                    body_rate_rad_s: [w.x as f32, w.y as f32, w.z as f32],
                    height_m: p.z as f32,
                    vertical_speed_m_s: v.z as f32,
                    position: PositionEstimate {
                        x_m: p.x as f32,
                        y_m: p.y as f32,
                        vx_m_s: v.x as f32,
                        vy_m_s: v.y as f32,
                    },
                    fix_age_s: 0.0,
                };
                self.est_position = [p.x, p.y];
                self.est_velocity = [v.x, v.y];
                let position_dt = match sp.position_m {
                    Some(_) if global_schedule.due(tau) => {
                        let gdt = last_global_s
                            .map_or(1.0 / self.scenario.config.camera_rate_hz, |t0| tau - t0);
                        *last_global_s = Some(tau);
                        Some(gdt as f32)
                    }
                    _ => None,
                };
                let setpoints = SetPoints {
                    height_m: sp.height_m as f32,
                    roll_rad: sp.roll_rad as f32,
                    pitch_rad: sp.pitch_rad as f32,
                    yaw_rad: sp.yaw_rad as f32,
                    position_m: sp.position_m.map(|p| p.map(|v| v as f32)),
                };
                let out = match &reference {
                    Some(r) => loops.step_tracking(&setpoints, r, &self.estimate, position_dt, dt),
                    None => loops.step(&setpoints, &self.estimate, position_dt, dt),
                }
                .map_err(|e| ("control loops", e.to_string()))?;
                self.setpoint.roll_rad = f64::from(out.reference.roll_rad);
                self.setpoint.pitch_rad = f64::from(out.reference.pitch_rad);
                self.input = Input::MotorSpeedRadS(out.mix.motors.map(f64::from));
            }
            Controller::Geometric(c) => {
                let e = self.state.euler();
                let w = &self.state.angular_velocity_body_rad_s;
                let v = self.state.velocity_earth_m_s();
                let p = self.state.position_m;
                let f = |v: f64| v as f32;
                let state = RigidBodyState {
                    position_m: [f(p.x), f(p.y), f(p.z)],
                    velocity_m_s: [f(v.x), f(v.y), f(v.z)],
                    roll_pitch_yaw_rad: [f(e.roll), f(e.pitch), f(e.yaw)],
                    body_rate_rad_s: [f(w.x), f(w.y), f(w.z)],
                };
                self.est_position = [p.x, p.y];
                self.est_velocity = [v.x, v.y];
                let r = reference.unwrap_or_default();
                let out = c
                    .update(&r, &state)
                    .map_err(|e| ("geometric controller", e.to_string()))?;
                self.input = Input::MotorSpeedRadS(out.mix.motors.map(f64::from));
            }
            Controller::Realistic(fc) => {
                let s = &mut self.sensors;
                let mut sample = ImuSample {
                    gyro_rad_s: s.gyro,
                    accel_g: s.accel_g,
                    height_m: s.sonar_m.filter(|_| s.sonar_new),
                    dt_s: dt,
                };
                s.sonar_new = false;
                let mut fix = s
                    .pending_fix
                    .take()
                    .map(|[x, y]| PositionFix { x_m: x, y_m: y });
                let delivered = self.faults.sample(t, &mut sample, &mut fix);
                let setpoints = SetPoints {
                    height_m: sp.height_m as f32,
                    roll_rad: sp.roll_rad as f32,
                    pitch_rad: sp.pitch_rad as f32,
                    yaw_rad: sp.yaw_rad as f32,
                    position_m: sp.position_m.map(|p| p.map(|v| v as f32)),
                };
                if let Some(r) = &reference {
                    // The feed-forward cascade: the reference's derivatives for this step.
                    fc.track(r)
                        .map_err(|e| ("FlightController::track", e.to_string()))?;
                }
                let stepped = if delivered {
                    fc.step(&sample, &setpoints, fix.as_ref())
                } else {
                    Ok(fc.reject_sample())
                };
                let out = match stepped {
                    Ok(out) => out,
                    // A rejected sample is an injected fault's effect (the held command).
                    Err(r) if self.faults.any() => r.output,
                    Err(r) => return Err(("FlightController", r.to_string())),
                };
                let e = out.estimate;
                self.estimate = e;
                self.est_position = [f64::from(e.position.x_m), f64::from(e.position.y_m)];
                self.est_velocity = [f64::from(e.position.vx_m_s), f64::from(e.position.vy_m_s)];
                if sp.position_m.is_some() {
                    // The roll and pitch the local loop flew: the global loop's tilt
                    // references (zero before its first fix, in the take-off, with a stale
                    // fix), as the step reports them. (Without a position set point the
                    // scenario's own set points are recorded, as in the perfect mode.)
                    self.setpoint.roll_rad = f64::from(out.reference.roll_rad);
                    self.setpoint.pitch_rad = f64::from(out.reference.pitch_rad);
                }
                let mut w = out.motor_speed_rad_s.map(f64::from);
                self.faults.motors(t, &mut w);
                self.input = Input::MotorSpeedRadS(w);
            }
        }
        Ok(())
    }
}
