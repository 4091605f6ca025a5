//! The sensors of the loop: sampling the true state, and the recorded sample.

#[allow(
    unused_imports,
    reason = "the parent's imports, glob-imported as one list for the moved code"
)]
use super::*;

impl Simulator {
    pub(super) fn sample_sensors(&mut self, tau: f64) -> Result<(), (&'static str, String)> {
        let mut imu_new = false;
        if self.imu_schedule.due(tau) {
            let w = &self.state.angular_velocity_body_rad_s;
            let rate = [w.x as f32, w.y as f32, w.z as f32];
            if let Reading::Value(g) = self
                .gyro
                .sample(tau, rate)
                .map_err(|e| ("gyro", e.to_string()))?
            {
                self.sensors.gyro = g;
                imu_new = true;
            }
            let f = self.specific_force();
            if let Reading::Value(a) = self
                .accel
                .sample(tau, f)
                .map_err(|e| ("accelerometer", e.to_string()))?
            {
                self.sensors.accel_g = a.specific_force_g;
                self.sensors.accel_m_s2 = a.specific_force_m_s2();
            }
        }
        if self.sonar_due.due(tau) {
            let h = self.state.position_m.z.max(0.0) as f32;
            match self
                .altimeter
                .sample(tau, h)
                .map_err(|e| ("altimeter", e.to_string()))?
            {
                Reading::Value(r) => {
                    let c = &self.altimeter_cfg;
                    self.sensors.sonar_m = Some((r.height_m - c.offset_m) / c.scale);
                    self.sensors.sonar_new = true;
                }
                Reading::OutOfRange => self.sensors.sonar_m = None,
                Reading::NotDue => {}
            }
        }
        let p = &self.state.position_m;
        if self.camera_due.due(tau)
            && let Reading::Value(k) = self
                .kinect
                .sample(tau, [p.x as f32, p.y as f32])
                .map_err(|e| ("camera", e.to_string()))?
        {
            self.camera_queue
                .push_back((tau + self.scenario.config.camera_latency_s, k));
        }
        while let Some(&(t_deliver, raw)) = self.camera_queue.front() {
            if t_deliver > tau + 1e-9 {
                break;
            }
            self.camera_queue.pop_front();
            let fix = [
                self.camera_axes[0].true_position(raw[0]),
                self.camera_axes[1].true_position(raw[1]),
            ];
            self.sensors.camera_m = Some(fix);
            self.sensors.pending_fix = Some(fix);
            self.sensors.camera_fixes += 1;
            if self.run_bank {
                self.bank
                    .camera_fix(tau, raw)
                    .map_err(|e| ("global filter bank", e.to_string()))?;
            }
        }
        if imu_new && self.run_bank {
            let dt = self
                .last_imu_s
                .map_or(1.0 / self.scenario.config.imu_rate_hz, |t0| tau - t0)
                as f32;
            self.last_imu_s = Some(tau);
            if dt > 0.0 {
                self.bank
                    .imu(
                        self.sensors.gyro,
                        self.sensors.accel_m_s2,
                        dt,
                        self.estimate.yaw_rad,
                        [self.estimate.roll_rad, self.estimate.pitch_rad],
                    )
                    .map_err(|e| ("local filter bank", e.to_string()))?;
            }
        }
        Ok(())
    }

    /// The filter bank's outputs, or NaN when the bank does not run.
    fn bank_or_nan<const N: usize>(&self, values: [f64; N]) -> [f64; N] {
        if self.run_bank { values } else { [f64::NAN; N] }
    }

    pub(super) fn sample(&self, t: f64) -> Sample {
        let env = self.envelope();
        let sp = &self.setpoint;
        let nan2 = [f64::NAN; 2];
        let pos_ref = sp.position_m.unwrap_or(nan2);
        let global = sp.position_m.is_some();
        let rotor = match self.input {
            Input::MotorSpeedRadS(w) if self.model.params().motor_time_constant_s.is_none() => w,
            _ => self.state.motor_speed_rad_s,
        };
        let e = &self.estimate;
        Sample {
            t_s: t,
            position_m: env.position_m,
            velocity_m_s: env.velocity_m_s,
            euler_rad: env.euler_rad,
            body_rate_rad_s: env.body_rate_rad_s,
            ref_position_m: [pos_ref[0], pos_ref[1], sp.height_m],
            ref_euler_rad: [sp.roll_rad, sp.pitch_rad, sp.yaw_rad],
            est_position_m: if global {
                [
                    self.est_position[0],
                    self.est_position[1],
                    f64::from(e.height_m),
                ]
            } else {
                [f64::NAN, f64::NAN, f64::from(e.height_m)]
            },
            est_velocity_m_s: [
                self.est_velocity[0],
                self.est_velocity[1],
                f64::from(e.vertical_speed_m_s),
            ],
            est_euler_rad: [
                f64::from(e.roll_rad),
                f64::from(e.pitch_rad),
                f64::from(e.yaw_rad),
            ],
            bank_roll_rad: self.bank_or_nan(self.bank.angles(0)),
            bank_pitch_rad: self.bank_or_nan(self.bank.angles(1)),
            bank_x_m: self.bank_or_nan(self.bank.positions(0)),
            bank_y_m: self.bank_or_nan(self.bank.positions(1)),
            gyro_rad_s: self.sensors.gyro.map(f64::from),
            accel_m_s2: self.sensors.accel_m_s2.map(f64::from),
            sonar_m: self.sensors.sonar_m.map_or(f64::NAN, f64::from),
            camera_m: self.sensors.camera_m.map_or(nan2, |c| c.map(f64::from)),
            camera_fixes: self.sensors.camera_fixes,
            rotor_rad_s: rotor,
            motor_command_rad_s: match self.input {
                Input::MotorSpeedRadS(w) => w,
                Input::Wrench(_) => self.state.motor_speed_rad_s,
            },
        }
    }
}

/// When a quad-sensors sensor of a given rate is next due, by its `SampleClock`'s own
/// arithmetic (due at `t0 + k / rate`, within a millionth of a period; `t0` the first ask), so
/// that the loop asks the altimeter and the camera only then: asked between due times they only
/// answer `NotDue`, so the readings are the same.
#[derive(Debug, Clone, Copy)]
pub(super) struct SensorDue {
    period_s: f64,
    t0_s: f64,
    next_index: u64,
    /// `t0 + next_index * period`, s (NaN before the first ask).
    due_s: f64,
}

impl SensorDue {
    pub(super) fn new(rate_hz: f32) -> Self {
        Self {
            period_s: 1.0 / f64::from(rate_hz),
            t0_s: 0.0,
            next_index: 0,
            due_s: f64::NAN,
        }
    }

    /// Whether the sensor's clock would report a sample due at `t_s` (and advance as it).
    pub(super) fn due(&mut self, t_s: f64) -> bool {
        if self.due_s.is_nan() {
            self.t0_s = t_s;
            self.next_index = 1;
        } else {
            if t_s + 1e-6 * self.period_s < self.due_s {
                return false;
            }
            let k = ((t_s - self.t0_s) / self.period_s + 1e-6).floor();
            self.next_index = (k as u64)
                .saturating_add(1)
                .max(self.next_index.saturating_add(1));
        }
        self.due_s = self.t0_s + self.next_index as f64 * self.period_s;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::SensorDue;
    use quad_sensors::SampleClock;

    /// The replica answers as quad-sensors' own clock at every ask, for the loop's rates and
    /// odd ones, asked every plant tick or at irregular times.
    #[test]
    fn sensor_due_is_the_sensor_clock() {
        for rate in [25.0_f32, 30.0, 7.3, 333.0, 1000.0] {
            for step in [1e-3, 7.7e-4, 0.0123] {
                let mut ours = SensorDue::new(rate);
                let mut theirs = SampleClock::new(rate).unwrap();
                let mut t = 0.0_f64;
                for k in 0..20_000u32 {
                    assert_eq!(
                        ours.due(t),
                        theirs.tick(t).unwrap(),
                        "rate {rate}, ask {k}, t {t}"
                    );
                    t += step * (1.0 + 0.5 * f64::from(k % 3));
                }
            }
            // Asks just before, at and just after the due times (within and beyond the
            // millionth of a period that counts as on time).
            let period = 1.0 / f64::from(rate);
            let mut ours = SensorDue::new(rate);
            let mut theirs = SampleClock::new(rate).unwrap();
            assert!(ours.due(0.0) && theirs.tick(0.0).unwrap());
            for k in 4..5000u32 {
                let nudge = [-3e-6, -5e-7, 0.0, 5e-7][k as usize % 4] * period;
                let t = f64::from(k / 2) * period + nudge;
                assert_eq!(ours.due(t), theirs.tick(t).unwrap(), "rate {rate}, ask {k}");
            }
        }
    }
}
