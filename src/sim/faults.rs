//! Fault injection (issue 20): sensor, navboard and motor faults on the realistic loop, applied
//! to what the FlightController is given (the sample, the fix) and to what the motors deliver,
//! each over a window of scenario time. Seeded: random faults draw from the run's seed.
//!
//! Sources of the catalogue: the thesis names the sonar's range (invalid below about 0.26 m, up
//! to 6 m), the Kinect's habit of focusing on different parts of the body (outliers) and the
//! navboard's jittering `dt` (0 or large); the AR.Drone's gyro reads +-2000 deg/s and its
//! accelerometer +-2 G (its data sheets, `shared/reference/ardrone-driver-interface.md`); PX4's
//! simulator injects the same kinds on command (sensor off, stuck, garbage; motor off).

use quad_control::{ImuSample, PositionFix};
use serde::{Deserialize, Serialize};

/// The AR.Drone gyro's full scale, rad/s (2000 deg/s).
pub const GYRO_FULL_SCALE_RAD_S: f32 = 2000.0 * core::f32::consts::PI / 180.0;
/// The AR.Drone accelerometer's full scale, G.
pub const ACCEL_FULL_SCALE_G: f32 = 2.0;

/// One fault, active from `from_s` for `duration_s` of scenario time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fault {
    /// Start, s of scenario time (finite).
    pub from_s: f64,
    /// Duration, s (finite, >= 0).
    pub duration_s: f64,
    /// What goes wrong.
    pub kind: FaultKind,
}

/// The fault catalogue of issue 20.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultKind {
    /// The sonar gives no new height.
    SonarDropout,
    /// Every new height reads `height_m` (a single reading when the window holds one: the
    /// 0.26 m floor, the 6 m ceiling, or a multipath jump).
    SonarSpike {
        /// The reading, m, in `[0, 10]`.
        height_m: f64,
    },
    /// The sonar repeats the last height it gave before the fault.
    SonarStuck,
    /// Every gyro sample has `rate_rad_s` added (body p, q, r), then the full scale applies.
    GyroSpike {
        /// Added rate, rad/s per axis, each within `+-100`.
        rate_rad_s: [f64; 3],
    },
    /// The gyro saturates at its +-2000 deg/s full scale (the rates the controller sees are
    /// clamped to it).
    GyroSaturation,
    /// The accelerometer clips at +-2 G per axis.
    AccelClip,
    /// Motor vibration on the accelerometer: zero-mean noise of `std_g` per axis (seeded).
    AccelVibration {
        /// Standard deviation, G, in `[0, 10]`.
        std_g: f64,
    },
    /// Each fix is off by `offset_m` in a random direction with probability `probability`
    /// (seeded): the Kinect focusing on another part of the body.
    CameraOutliers {
        /// Distance of an outlier from the true fix, m, in `[0, 10]`.
        offset_m: f64,
        /// Share of fixes that are outliers, in `[0, 1]`.
        probability: f64,
    },
    /// The camera gives no fix.
    CameraOutage,
    /// Each fix is held back by a random delay up to `max_s` (seeded, uniform; in whole
    /// controller samples, and never overtaking the fix before it): latency jitter.
    CameraJitter {
        /// Longest extra delay, s, in `[0, 1]`.
        max_s: f64,
    },
    /// Navboard samples are lost: the controller gets none ([`quad_control::FlightController::reject_sample`]).
    NavboardLost,
    /// The navboard reports `dt_s` for each sample (0 and 0.05 s are the thesis' cases; the
    /// controller refuses a `dt` outside its range).
    NavboardDt {
        /// The reported dt, s, in `[0, 1]`.
        dt_s: f64,
    },
    /// Motor `motor` (0..3: front-left, front-right, rear-right, rear-left) delivers
    /// `thrust_fraction` of its thrust (its speed times the square root: thrust goes with the
    /// square of the speed); 0 is a lost motor.
    MotorWeak {
        /// Motor index, 0..=3.
        motor: usize,
        /// Fraction of the thrust delivered, in `[0, 1]`.
        thrust_fraction: f64,
    },
}

impl Fault {
    fn active(&self, t_s: f64) -> bool {
        t_s >= self.from_s && t_s < self.from_s + self.duration_s
    }

    /// `Err(field)` for a value outside its documented range.
    pub fn validate(&self) -> Result<(), &'static str> {
        let within = |x: f64, lo: f64, hi: f64| x >= lo && x <= hi;
        if !self.from_s.is_finite() {
            return Err("faults.from_s");
        }
        if !within(self.duration_s, 0.0, 1e6) {
            return Err("faults.duration_s");
        }
        let ok = match self.kind {
            FaultKind::SonarSpike { height_m } => within(height_m, 0.0, 10.0),
            FaultKind::GyroSpike { rate_rad_s } => {
                rate_rad_s.iter().all(|r| within(*r, -100.0, 100.0))
            }
            FaultKind::AccelVibration { std_g } => within(std_g, 0.0, 10.0),
            FaultKind::CameraOutliers {
                offset_m,
                probability,
            } => within(offset_m, 0.0, 10.0) && within(probability, 0.0, 1.0),
            FaultKind::CameraJitter { max_s } => within(max_s, 0.0, 1.0),
            FaultKind::NavboardDt { dt_s } => within(dt_s, 0.0, 1.0),
            FaultKind::MotorWeak {
                motor,
                thrust_fraction,
            } => motor < 4 && within(thrust_fraction, 0.0, 1.0),
            _ => true,
        };
        if ok { Ok(()) } else { Err("faults.kind") }
    }
}

/// SplitMix64: the uniform draws of the random faults (seeded from the run's seed) and of the
/// fault experiments' random catalogue.
#[derive(Debug, Clone)]
pub(crate) struct Uniform(pub(crate) u64);

impl Uniform {
    /// A uniform draw in `[0, 1)`.
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        // 53 random bits in [0, 1).
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A standard normal draw (Box-Muller).
    fn normal(&mut self) -> f64 {
        let u = 1.0 - self.next();
        let v = self.next();
        (-2.0 * u.ln()).sqrt() * (core::f64::consts::TAU * v).cos()
    }
}

/// The faults of a run and their state (the stuck sonar's value, the delayed fixes).
#[derive(Debug, Clone)]
pub struct FaultState {
    faults: Vec<Fault>,
    rng: Uniform,
    /// The last height the sonar gave outside a stuck window.
    last_height_m: Option<f32>,
    /// Fixes held back by latency jitter, each with the scenario time it is released, in the
    /// order they came.
    delayed_fixes: std::collections::VecDeque<(f64, PositionFix)>,
}

impl FaultState {
    /// The faults of a run with seed `seed`.
    ///
    /// # Errors
    /// The name of the first field out of its range.
    pub fn new(faults: &[Fault], seed: u64) -> Result<Self, &'static str> {
        for f in faults {
            f.validate()?;
        }
        Ok(Self {
            faults: faults.to_vec(),
            rng: Uniform(seed ^ 0x0fa0_17ed),
            last_height_m: None,
            delayed_fixes: std::collections::VecDeque::new(),
        })
    }

    /// `true` if the run has any fault (then a rejected sample is a fault's effect, not a
    /// failure of the loop).
    pub fn any(&self) -> bool {
        !self.faults.is_empty()
    }

    /// The sensor and navboard faults active at scenario time `t_s` applied to what the
    /// controller is given; `false` when the sample is lost.
    pub fn sample(&mut self, t_s: f64, s: &mut ImuSample, fix: &mut Option<PositionFix>) -> bool {
        let mut delivered = true;
        let mut stuck = false;
        for i in 0..self.faults.len() {
            let f = &self.faults[i];
            if !f.active(t_s) {
                continue;
            }
            match f.kind {
                FaultKind::SonarDropout => s.height_m = None,
                FaultKind::SonarSpike { height_m } => {
                    s.height_m = s.height_m.map(|_| height_m as f32);
                }
                FaultKind::SonarStuck => stuck = true,
                FaultKind::GyroSpike { rate_rad_s } => {
                    for (g, r) in s.gyro_rad_s.iter_mut().zip(rate_rad_s) {
                        *g = (*g + r as f32).clamp(-GYRO_FULL_SCALE_RAD_S, GYRO_FULL_SCALE_RAD_S);
                    }
                }
                FaultKind::GyroSaturation => {
                    for g in &mut s.gyro_rad_s {
                        *g = g.clamp(-GYRO_FULL_SCALE_RAD_S, GYRO_FULL_SCALE_RAD_S);
                    }
                }
                FaultKind::AccelClip => {
                    for a in &mut s.accel_g {
                        *a = a.clamp(-ACCEL_FULL_SCALE_G, ACCEL_FULL_SCALE_G);
                    }
                }
                FaultKind::AccelVibration { std_g } => {
                    for a in &mut s.accel_g {
                        *a += (std_g * self.rng.normal()) as f32;
                    }
                }
                FaultKind::CameraOutliers {
                    offset_m,
                    probability,
                } => {
                    if let Some(p) = fix.as_mut()
                        && self.rng.next() < probability
                    {
                        let a = core::f64::consts::TAU * self.rng.next();
                        p.x_m += (offset_m * a.cos()) as f32;
                        p.y_m += (offset_m * a.sin()) as f32;
                    }
                }
                FaultKind::CameraOutage => *fix = None,
                FaultKind::CameraJitter { max_s } => {
                    if let Some(p) = fix.take() {
                        // Never before the fix ahead of it: the camera's order is kept.
                        let ahead = self.delayed_fixes.back().map_or(t_s, |&(r, _)| r);
                        let release = (t_s + max_s * self.rng.next()).max(ahead);
                        self.delayed_fixes.push_back((release, p));
                    }
                }
                FaultKind::NavboardLost => delivered = false,
                FaultKind::NavboardDt { dt_s } => s.dt_s = dt_s as f32,
                FaultKind::MotorWeak { .. } => {}
            }
        }
        // One held-back fix per sample, the oldest due (a sample carries at most one fix; one
        // that came with it waits behind them).
        if let Some(&(release, p)) = self.delayed_fixes.front()
            && release <= t_s
        {
            if let Some(now) = fix.take() {
                self.delayed_fixes.push_back((t_s, now));
            }
            *fix = Some(p);
            self.delayed_fixes.pop_front();
        }
        if stuck {
            if s.height_m.is_some() {
                s.height_m = self.last_height_m;
            }
        } else if s.height_m.is_some() {
            self.last_height_m = s.height_m;
        }
        delivered
    }

    /// The motor faults active at scenario time `t_s` applied to the commanded speeds, rad/s.
    pub fn motors(&self, t_s: f64, speeds_rad_s: &mut [f64; 4]) {
        for f in &self.faults {
            if let (
                true,
                FaultKind::MotorWeak {
                    motor,
                    thrust_fraction,
                },
            ) = (f.active(t_s), f.kind)
                && let Some(w) = speeds_rad_s.get_mut(motor)
            {
                *w *= thrust_fraction.sqrt();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scenario's `config.faults` in JSON: one entry per fault, the kind tagged by `type`;
    /// a value out of range is refused by name.
    #[test]
    fn faults_read_from_json_and_are_checked() {
        let json = r#"[
            {"from_s": 5.0, "duration_s": 1.0, "kind": {"type": "sonar_dropout"}},
            {"from_s": 2.0, "duration_s": 0.04, "kind": {"type": "sonar_spike", "height_m": 6.0}},
            {"from_s": 0.0, "duration_s": 9.0,
             "kind": {"type": "camera_outliers", "offset_m": 0.3, "probability": 0.01}},
            {"from_s": 3.0, "duration_s": 1.0,
             "kind": {"type": "motor_weak", "motor": 1, "thrust_fraction": 0.7}}
        ]"#;
        let faults: Vec<Fault> = serde_json::from_str(json).unwrap();
        assert_eq!(faults.len(), 4);
        assert_eq!(faults[1].kind, FaultKind::SonarSpike { height_m: 6.0 });
        assert!(FaultState::new(&faults, 1).is_ok());
        let bad = Fault {
            kind: FaultKind::MotorWeak {
                motor: 4,
                thrust_fraction: 0.5,
            },
            ..faults[0].clone()
        };
        assert_eq!(FaultState::new(&[bad], 1).err(), Some("faults.kind"));
    }

    /// Each sensor fault changes what it names, only while active; the stuck sonar repeats the
    /// last height before it; a weak motor's speed goes with the square root of its thrust.
    #[test]
    fn faults_act_on_their_sensor_within_their_window() {
        let faults = [
            Fault {
                from_s: 1.0,
                duration_s: 1.0,
                kind: FaultKind::SonarStuck,
            },
            Fault {
                from_s: 1.0,
                duration_s: 1.0,
                kind: FaultKind::GyroSaturation,
            },
            Fault {
                from_s: 1.0,
                duration_s: 1.0,
                kind: FaultKind::MotorWeak {
                    motor: 2,
                    thrust_fraction: 0.25,
                },
            },
        ];
        let mut st = FaultState::new(&faults, 7).unwrap();
        let sample = |h: f32| ImuSample {
            gyro_rad_s: [50.0, -50.0, 1.0],
            height_m: Some(h),
            ..ImuSample::default()
        };
        let mut fix = None;
        let mut s = sample(0.8);
        assert!(st.sample(0.5, &mut s, &mut fix));
        assert_eq!(s, sample(0.8), "not active yet");
        let mut s = sample(0.9);
        assert!(st.sample(1.5, &mut s, &mut fix));
        assert_eq!(s.height_m, Some(0.8), "stuck at the last height before");
        assert_eq!(
            s.gyro_rad_s,
            [GYRO_FULL_SCALE_RAD_S, -GYRO_FULL_SCALE_RAD_S, 1.0]
        );
        let mut w = [100.0; 4];
        st.motors(1.5, &mut w);
        assert_eq!(w, [100.0, 100.0, 50.0, 100.0]);
        let mut w = [100.0; 4];
        st.motors(2.5, &mut w);
        assert_eq!(w, [100.0; 4], "over");
    }
}
