//! The configuration of every model and controller the loop builds.

#[allow(
    unused_imports,
    reason = "the parent's imports, glob-imported as one list for the moved code"
)]
use super::*;

/// The configuration of every model and controller the loop builds, open for users who want
/// to change a gain or a filter and see the difference.
#[derive(Debug, Clone, PartialEq)]
pub struct Models {
    /// The vehicle (the scenario's body drag is applied on top).
    pub vehicle: ArDrone,
    /// The air resistance the scenario's [`crate::sim::Drag::Auto`] and
    /// [`crate::sim::Drag::On`] fly with ([`AirResistance::ar_drone_estimate`]).
    pub air_resistance: AirResistance,
    /// The FlightController (realistic mode). Its `local` and `global` loops are also the
    /// loops of perfect mode; its attitude and position filters are replaced by the scenario's
    /// choice, tuned as in `bank`.
    pub flight: FlightConfig,
    /// The filter bank's tunings (also the tunings of the filter fed back in realistic mode).
    pub bank: BankConfig,
    /// Gyro model (realistic mode).
    pub gyro: GyroConfig,
    /// Accelerometer model (realistic mode).
    pub accelerometer: AccelerometerConfig,
    /// Altimeter model (realistic mode).
    pub altimeter: AltimeterConfig,
    /// Kinect model (realistic mode).
    pub kinect: KinectConfig,
    /// Length of the realistic pre-roll, s: before the scenario's time 0 the drone takes off
    /// from the floor below its initial position under the FlightController and settles there
    /// (the thesis' experiments start from a steady hover, section 5.3.3). Not recorded.
    pub preroll_s: f64,
}

impl Models {
    /// The family's defaults as shipped: the thesis' AR.Drone 1 ([`ArDrone::thesis`]),
    /// [`FlightConfig::ardrone`], quad-sensors' identified models, and a bank tuned like the
    /// FlightController's filters.
    pub fn family_defaults() -> Self {
        let flight = FlightConfig::ardrone();
        let mut bank = BankConfig::default();
        if let AttitudeEstimator::HighPass { time_constant_s } = flight.attitude_estimator {
            bank.high_pass_tau_s = time_constant_s;
        }
        if let PositionFilterKind::LowPass {
            position_time_constant_s,
            velocity_time_constant_s,
        } = flight.position_filter
        {
            bank.low_pass_position_tau_s = position_time_constant_s;
            bank.low_pass_velocity_tau_s = velocity_time_constant_s;
        }
        Self {
            vehicle: ArDrone::thesis(),
            air_resistance: AirResistance::ar_drone_estimate(),
            flight,
            bank,
            gyro: GyroConfig::thesis(),
            accelerometer: AccelerometerConfig::ardrone(),
            altimeter: AltimeterConfig::thesis(),
            kinect: KinectConfig::measured(),
            preroll_s: 8.0,
        }
    }

    /// The models of the thesis experiments: [`Models::family_defaults`] with two of the
    /// driver's safety limits opened, because the thesis steps its references:
    ///
    /// - height reference slew rates of 5 m/s, not the shipped 0.5 m/s up and 0.3 m/s down:
    ///   the thesis steps the height reference (eq. 4.1); the shipped ramps alone take 1 s to
    ///   2.3 s for the steps flown (summary rows `perfect, family defaults`);
    /// - attitude set points clamped at 20 degrees instead of the driver's 12: the thesis flies
    ///   15 degree roll and pitch steps (figures 5.10, 5.12).
    ///
    /// The gains are the shipped ones: the thesis prints none, and its claims (the 2 % perfect
    /// circle, the 2 s height steps, the 10 % realistic circle) hold with quad-control's
    /// defaults, integrators included: the height integrator of `LocalConfig::ardrone` (within
    /// 5 cm) and the position loop of `GlobalConfig::ardrone` (1.75 rad/s, damping 0.8,
    /// `ki = 0.05 wn^3` within 0.1 m). Thesis 4.1 finds an integral "usually not necessary,
    /// or much less compared to the other terms": with the integrators held inside their bands
    /// no `ki = 0` is needed to reproduce the experiments (a full-time position integral
    /// would be: it flies the circle wide by `ki kd / kp^2`, see `GlobalConfig::ardrone`).
    pub fn experiments() -> Self {
        let mut m = Self::family_defaults();
        m.flight.climb_rate_m_s = 5.0;
        m.flight.descent_rate_m_s = 5.0;
        m.flight.max_tilt_setpoint_rad = 20_f32.to_radians();
        m
    }

    /// Ideal sensors (perfect mode): no bias, no noise, unit scale, no quantisation, same
    /// rates. Perfect mode applies it itself; a realistic run with ideal sensors (the
    /// identification's noise-free round trip) calls it on its models.
    pub fn ideal_sensors(&mut self) {
        let axis = GyroAxis {
            constant_bias_rad_s: 0.0,
            bias_drift_rad_s2: 0.0,
            angle_random_walk_rad_sqrt_s: 0.0,
            bias_walk: BiasWalk::None,
        };
        self.gyro.axes = [axis; 3];
        self.accelerometer.bias_g = [0.0; 3];
        self.accelerometer.noise_std_g = [0.0; 3];
        self.accelerometer.range_g = None;
        self.accelerometer.lsb_g = None;
        self.altimeter.threshold_m = 0.0;
        self.altimeter.scale = 1.0;
        self.altimeter.offset_m = 0.0;
        self.altimeter.noise_std_m = 0.0;
        self.altimeter.floor_noise_std_m = 0.0;
        let ideal = |_: KinectAxis| KinectAxis {
            scale: 1.0,
            offset_m: 0.0,
            noise_std_m: 0.0,
            min_m: -1.0e3,
            max_m: 1.0e3,
        };
        self.kinect.x = ideal(self.kinect.x);
        self.kinect.y = ideal(self.kinect.y);
    }
}
