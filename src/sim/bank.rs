//! The filter bank: every local and global filter of chapter 4 run side by side on the same
//! sensor data, for the comparisons of figures 5.9, 5.10 and 5.14. The filters are
//! quad-estimators'; only the plain gyro integral (one line) lives here.

use quad_estimators::{
    AccelTilt, AngleBiasKalman, AngleBiasKalmanConfig, AngleEstimator, AngleFilter, CameraAxis,
    ComplementaryFilter, EstimatorError, HighPassGyroIntegrator, LowPassPositionFilter,
    PositionComplementaryConfig, PositionComplementaryFilter, PositionKalman, PositionKalmanConfig,
    PositionVelocity, horizontal_acceleration,
};

/// Time constants and tunings of the bank's filters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BankConfig {
    /// High-pass gyro integrator time constant tau (4.9), s.
    pub high_pass_tau_s: f32,
    /// Complementary filter time constant tau (4.13), s.
    pub complementary_tau_s: f32,
    /// Local Kalman filter (4.17 to 4.24).
    pub kalman: AngleBiasKalmanConfig,
    /// Global low-pass position time constant tau_1 (4.27), s.
    pub low_pass_position_tau_s: f32,
    /// Global low-pass velocity time constant tau_2 (4.29), s.
    pub low_pass_velocity_tau_s: f32,
    /// Global complementary filter.
    pub position_complementary: PositionComplementaryConfig,
    /// Global Kalman filter (x and y; the camera axes are set from the camera model).
    pub position_kalman: PositionKalmanConfig,
    /// Rotate the acceleration of 4.33 and 4.34 (heading frame: forward, left) by the yaw
    /// into the earth frame before the global filters use it (true, the default). `false`
    /// uses it as printed, which is right only at zero yaw (see `docs/errata.md`).
    pub rotate_acceleration_by_yaw: bool,
}

impl Default for BankConfig {
    fn default() -> Self {
        Self {
            high_pass_tau_s: 2.0,
            complementary_tau_s: 0.5,
            kalman: AngleBiasKalmanConfig::default(),
            // Thesis appendix C: poles of 15 rad/s on position and velocity.
            low_pass_position_tau_s: 1.0 / 15.0,
            low_pass_velocity_tau_s: 1.0 / 15.0,
            position_complementary: PositionComplementaryConfig::default(),
            position_kalman: PositionKalmanConfig::default(),
            rotate_acceleration_by_yaw: true,
        }
    }
}

/// The bank's state: local filters per axis (roll, pitch) and global filters per axis (x, y).
#[derive(Debug, Clone)]
pub(crate) struct FilterBank {
    direct: [f64; 2],
    local: [[AngleFilter; 3]; 2],
    low_pass: [LowPassPositionFilter; 2],
    complementary: [PositionComplementaryFilter; 2],
    kalman: [PositionKalman; 2],
    camera: [CameraAxis; 2],
    rotate: bool,
    /// Acceleration input since the last fix (earth x, y; sum and count).
    accel_sum: [f64; 2],
    accel_n: u32,
    last_fix_s: Option<f64>,
}

impl FilterBank {
    pub(crate) fn new(
        c: &BankConfig,
        camera: [CameraAxis; 2],
        imu_period_s: f32,
    ) -> Result<Self, EstimatorError> {
        let local = || -> Result<[AngleFilter; 3], EstimatorError> {
            Ok([
                AngleFilter::HighPass(HighPassGyroIntegrator::with_sample_period(
                    c.high_pass_tau_s,
                    imu_period_s,
                )?),
                AngleFilter::Complementary(ComplementaryFilter::with_sample_period(
                    c.complementary_tau_s,
                    imu_period_s,
                )?),
                AngleFilter::Kalman(AngleBiasKalman::with_sample_period(c.kalman, imu_period_s)?),
            ])
        };
        let lp =
            || LowPassPositionFilter::new(c.low_pass_position_tau_s, c.low_pass_velocity_tau_s);
        let pc = || PositionComplementaryFilter::new(c.position_complementary);
        let pk = |axis: CameraAxis| {
            PositionKalman::new(PositionKalmanConfig {
                camera: axis,
                ..c.position_kalman
            })
        };
        Ok(Self {
            direct: [0.0; 2],
            local: [local()?, local()?],
            low_pass: [lp()?, lp()?],
            complementary: [pc()?, pc()?],
            kalman: [pk(camera[0])?, pk(camera[1])?],
            camera,
            rotate: c.rotate_acceleration_by_yaw,
            accel_sum: [0.0; 2],
            accel_n: 0,
            last_fix_s: None,
        })
    }

    /// Start every global filter at a known position (the drone starts hovering there).
    pub(crate) fn start_at(&mut self, position_m: [f64; 2]) -> Result<(), EstimatorError> {
        for (i, p) in position_m.iter().enumerate() {
            let e = PositionVelocity {
                position_m: *p as f32,
                velocity_m_s: 0.0,
            };
            self.low_pass[i].reset(e)?;
            self.complementary[i].reset(e)?;
            self.kalman[i].reset(e, 0.05, 0.05)?;
        }
        Ok(())
    }

    /// One IMU sample: gyro (rad/s, body), accelerometer (specific force, body, m/s^2), the
    /// yaw used to rotate the acceleration into the earth frame (rad), and the fed-back roll
    /// and pitch (rad) for the global acceleration estimate (4.33, 4.34).
    pub(crate) fn imu(
        &mut self,
        gyro: [f32; 3],
        accel: [f32; 3],
        dt_s: f32,
        yaw_rad: f32,
        tilt_rad: [f32; 2],
    ) -> Result<(), EstimatorError> {
        let tilt = AccelTilt::from_accel(accel[0], accel[1], accel[2])?;
        let meas = [tilt.roll_rad, tilt.pitch_rad];
        let mut next = self.local;
        for (filters, (rate, angle)) in next.iter_mut().zip(gyro.iter().zip(meas)) {
            for f in filters {
                f.update_angle(*rate, angle, dt_s)?;
            }
        }
        self.local = next;
        for (d, rate) in self.direct.iter_mut().zip(gyro) {
            *d += f64::from(rate) * f64::from(dt_s);
        }
        let [a_f, a_l] = horizontal_acceleration(tilt_rad[1], tilt_rad[0], accel[0], accel[1]);
        let (s, c) = if self.rotate {
            yaw_rad.sin_cos()
        } else {
            (0.0, 1.0)
        };
        self.accel_sum[0] += f64::from(c * a_f - s * a_l);
        self.accel_sum[1] += f64::from(s * a_f + c * a_l);
        self.accel_n += 1;
        Ok(())
    }

    /// One camera fix: the raw reading (camera units, before calibration) at time `t_s`.
    pub(crate) fn camera_fix(
        &mut self,
        t_s: f64,
        reading_m: [f32; 2],
    ) -> Result<(), EstimatorError> {
        let accel = if self.accel_n > 0 {
            [
                (self.accel_sum[0] / f64::from(self.accel_n)) as f32,
                (self.accel_sum[1] / f64::from(self.accel_n)) as f32,
            ]
        } else {
            [0.0; 2]
        };
        let dt = self.last_fix_s.map_or(1.0 / 30.0, |t0| (t_s - t0) as f32);
        if dt > 0.0 {
            for i in 0..2 {
                let p = self.camera[i].true_position(reading_m[i]);
                self.low_pass[i].update(p, dt)?;
                self.complementary[i].update(p, accel[i], dt)?;
                self.kalman[i].update(reading_m[i], accel[i], dt)?;
            }
        }
        self.last_fix_s = Some(t_s);
        self.accel_sum = [0.0; 2];
        self.accel_n = 0;
        Ok(())
    }

    /// Roll (axis 0) or pitch (1) of each local filter, in the order of
    /// [`super::LocalFilter::ALL`], rad.
    pub(crate) fn angles(&self, axis: usize) -> [f64; 4] {
        let l = &self.local[axis];
        [
            self.direct[axis],
            f64::from(l[0].angle_rad()),
            f64::from(l[1].angle_rad()),
            f64::from(l[2].angle_rad()),
        ]
    }

    /// Earth x (axis 0) or y (1) of each global filter, in the order of
    /// [`super::GlobalFilter::ALL`], m.
    pub(crate) fn positions(&self, axis: usize) -> [f64; 3] {
        [
            f64::from(self.low_pass[axis].estimate().position_m),
            f64::from(self.complementary[axis].estimate().position_m),
            f64::from(self.kalman[axis].estimate().position_m),
        ]
    }
}
