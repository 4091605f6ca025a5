//! Physical allocation: thrust (N) and torques (N m) to rotor speeds through the allocation
//! matrix of quad-dynamics (eq. 2.18), with the same priority saturation as the RPM mixer.

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_dynamics::{Allocation, Wrench};

use crate::mixer::{ChannelCommand, ChannelLimits, MixError, MixOutput, MotorLimits, prioritize};

/// Largest wrench component looked at (N, N m); larger demands are scaled down first (they are
/// far beyond any rotor, and the products with the inverse allocation stay finite).
const WRENCH_BOUND: f32 = 1.0e20;

/// Thrust and torques to rotor speeds, the physical alternative to the thesis' RPM-domain mixer.
///
/// `W = M^-1 [F, tau_r, tau_p, tau_y]` with M the allocation matrix of eq. 2.18
/// ([`quad_dynamics::Allocation`], motor shaft speeds), `W_i = Omega_i^2`; saturation on
/// `W_i in [min^2, max^2]` with the priority of [`crate::RpmMixer`] (roll and pitch, then yaw,
/// then thrust): the allocation is linear in W, so the priority algorithm applies unchanged
/// there. Then `Omega_i = sqrt(W_i)`. The achieved wrench is `M W` of the saturated W.
///
/// Units: [`ChannelCommand`] holds thrust in N and torques in N m (body frame, signs as in
/// [`ChannelCommand`]); limits and outputs are rotor speeds in rad/s.
///
/// # Example
/// ```
/// use approx::assert_relative_eq;
/// use quad_control::{ChannelCommand, MotorLimits, PhysicalAllocator};
/// use quad_dynamics::Allocation;
/// let alloc = Allocation::new(1.1317e-7_f32, 3.0039e-9, 0.2).unwrap();
/// let a = PhysicalAllocator::new(alloc, MotorLimits { min: 1500.0, max: 4200.0 }).unwrap();
/// let demand = ChannelCommand { thrust: 4.2, roll: 0.01, pitch: -0.005, yaw: 0.001 };
/// let out = a.allocate(&demand).unwrap();
/// assert_relative_eq!(out.achieved.thrust, 4.2, max_relative = 1e-4);
/// assert_relative_eq!(out.achieved.roll, 0.01, max_relative = 1e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicalAllocator {
    allocation: Allocation<f32>,
    limits: MotorLimits,
    squared: MotorLimits,
}

impl PhysicalAllocator {
    /// An allocator for a geometry and rotor speed limits (rad/s).
    ///
    /// # Errors
    /// [`MixError::InvalidLimits`] if the limits (or their squares) are out of range.
    pub fn new(allocation: Allocation<f32>, limits: MotorLimits) -> Result<Self, MixError> {
        limits.validate()?;
        let squared = MotorLimits {
            min: limits.min * limits.min,
            max: limits.max * limits.max,
        };
        squared.validate()?;
        Ok(Self {
            allocation,
            limits,
            squared,
        })
    }

    /// The rotor speed limits, rad/s.
    #[must_use]
    pub fn limits(&self) -> MotorLimits {
        self.limits
    }

    /// The geometry.
    #[must_use]
    pub fn allocation(&self) -> &Allocation<f32> {
        &self.allocation
    }

    /// Allocates one demand (thrust N, torques N m) to rotor speeds (rad/s).
    ///
    /// # Errors
    /// [`MixError::NonFiniteDemand`].
    pub fn allocate(&self, demand: &ChannelCommand) -> Result<MixOutput, MixError> {
        let finite = [demand.thrust, demand.roll, demand.pitch, demand.yaw]
            .iter()
            .all(|v| v.is_finite());
        if !finite {
            return Err(MixError::NonFiniteDemand);
        }
        let m = demand.roll.abs().max(demand.pitch.abs());
        let s = if m > WRENCH_BOUND {
            WRENCH_BOUND / m
        } else {
            1.0
        };
        let (roll, pitch) = (demand.roll * s, demand.pitch * s);
        let yaw = demand.yaw.clamp(-WRENCH_BOUND, WRENCH_BOUND);
        let thrust = demand.thrust.clamp(-WRENCH_BOUND, WRENCH_BOUND);

        let a = &self.allocation;
        let rp = a.speed_squared_from_wrench(&Wrench::new(0.0, roll, pitch, 0.0));
        let yw = a.speed_squared_from_wrench(&Wrench::new(0.0, 0.0, 0.0, yaw));
        // X geometry: the thrust column of M^-1 is 1/(4b) on every motor.
        let t = thrust / (4.0 * a.thrust_coefficient());
        let squared = prioritize(t, &rp, &yw, self.squared);
        let motors = squared.map(|w| w.sqrt().clamp(self.limits.min, self.limits.max));
        let w = a.wrench_from_speed_squared(&squared);
        let achieved = ChannelCommand {
            thrust: w.thrust_n,
            roll: w.torque_n_m.x,
            pitch: w.torque_n_m.y,
            yaw: w.torque_n_m.z,
        };
        Ok(MixOutput {
            motors,
            achieved,
            limits: ChannelLimits::of(demand, &achieved),
        })
    }
}
