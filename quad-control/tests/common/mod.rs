//! The closed loop of the FlightController tests: the quad-dynamics plant with ideal sensors
//! derived from the true state (gyro = body rates, accelerometer = specific force, altimeter =
//! height at 25 Hz, camera fixes at 25 Hz).
#![allow(dead_code, reason = "each test crate uses a part of the shared loop")]

use quad_control::{FlightController, FlightOutput, ImuSample, PositionFix, SetPoints};
use quad_dynamics::{ArDrone, Input, Model, State};

pub(crate) const DT: f64 = 0.005;
pub(crate) const G: f64 = 9.81;

pub(crate) struct Sim {
    pub(crate) model: Model,
    pub(crate) state: State,
    pub(crate) input: Input,
    pub(crate) k: u64,
    /// Added to the roll and pitch gyro readings, rad/s.
    pub(crate) gyro_bias_rad_s: f64,
    /// Each motor's speed is multiplied by this before it reaches the plant (a weak motor:
    /// thrust goes with the square of the speed; a lost one: 0).
    pub(crate) motor_speed_gain: [f64; 4],
}

impl Sim {
    pub(crate) fn on_ground() -> Self {
        Self {
            model: Model::new(ArDrone::thesis()).unwrap(),
            state: State::default(),
            input: Input::MotorSpeedRadS([0.0; 4]),
            k: 0,
            gyro_bias_rad_s: 0.0,
            motor_speed_gain: [1.0; 4],
        }
    }

    pub(crate) fn on_ground_now(&self) -> bool {
        self.state.position_m.z <= 0.0
    }

    pub(crate) fn sense(&self) -> ImuSample {
        let mut w = self.state.angular_velocity_body_rad_s;
        w.x += self.gyro_bias_rad_s;
        w.y += self.gyro_bias_rad_s;
        let f = if self.on_ground_now() {
            resting_level_g()
        } else {
            let f = self.model.specific_force_body(&self.state, &self.input);
            [f.x / G, f.y / G, f.z / G]
        };
        ImuSample {
            gyro_rad_s: [w.x as f32, w.y as f32, w.z as f32],
            accel_g: f.map(|x| x as f32),
            height_m: (self.k.is_multiple_of(8)).then_some(self.state.position_m.z as f32),
            dt_s: DT as f32,
        }
    }

    pub(crate) fn advance(&mut self, out: &FlightOutput) {
        let w = out.motor_speed_rad_s.map(f64::from);
        let g = self.motor_speed_gain;
        self.input = Input::MotorSpeedRadS([w[0] * g[0], w[1] * g[1], w[2] * g[2], w[3] * g[3]]);
        self.state = self.model.step(&self.state, &self.input, DT).unwrap();
        if self.state.position_m.z < 0.0 {
            // Ground contact: at rest, level.
            let keep = self.state.position_m;
            self.state = State {
                position_m: keep,
                ..State::default()
            };
            self.state.position_m.z = 0.0;
        }
        self.k += 1;
    }

    pub(crate) fn fix(&self) -> Option<PositionFix> {
        // Camera fixes at 25 Hz.
        (self.k % 8 == 4).then(|| PositionFix {
            x_m: self.state.position_m.x as f32,
            y_m: self.state.position_m.y as f32,
        })
    }
}

/// What the accelerometer reads at rest on level ground: +1 G up.
pub(crate) fn resting_level_g() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

pub(crate) fn run(
    fc: &mut FlightController,
    sim: &mut Sim,
    sp: &SetPoints,
    seconds: f64,
) -> FlightOutput {
    let mut last = fc.output();
    for _ in 0..(seconds / DT).round() as usize {
        let fix = sim.fix();
        last = fc.step(&sim.sense(), sp, fix.as_ref()).unwrap();
        sim.advance(&last);
    }
    last
}
