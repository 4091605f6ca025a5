//! Physical allocation: thrust (N) and torques (N m) to rotor speeds through the allocation
//! matrix of quad-dynamics (eq. 2.18), with the same priority saturation as the RPM mixer.

#[allow(
    unused_imports,
    reason = "Float is needed for the libm build, std has inherent methods"
)]
use num_traits::Float;

use quad_dynamics::Allocation;

use crate::mixer::{
    ChannelCommand, ChannelLimits, MixError, MixOutput, MotorLimits, SIGNS, YAW_SIGN, prioritize,
};
use crate::util::{clamp_ordered, map4};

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
    /// The entries of `M^-1` (X geometry: `+-1/(4b)`, `+-1/(4k)`, `+-1/(4d)`), read once from
    /// [`Allocation::inverse_matrix`] so that no step recomputes the inverse.
    inverse: InverseEntries,
}

/// Magnitudes of the columns of `M^-1`; the signs per motor are those of the RPM mixer
/// (checked in [`PhysicalAllocator::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct InverseEntries {
    thrust: f32,
    tilt: f32,
    yaw: f32,
}

impl InverseEntries {
    /// Reads the inverse allocation matrix; `None` unless it has the X structure of eq. 2.18
    /// with the motor signs of [`crate::mix_rpm`] and finite entries.
    fn of(allocation: &Allocation<f32>) -> Option<Self> {
        // Column by column (thrust, roll, pitch, yaw), each one entry per motor; read as arrays,
        // not by indexing the matrix (no bounds-check panic path in firmware).
        let [thrust, roll, pitch, yaw]: [[f32; 4]; 4] = allocation.inverse_matrix().into();
        let e = Self {
            thrust: thrust[0],
            tilt: roll[0].abs(),
            yaw: yaw[0].abs(),
        };
        let ok = thrust
            .iter()
            .zip(&roll)
            .zip(&pitch)
            .zip(&yaw)
            .zip(&SIGNS)
            .all(|((((&t, &r), &p), &y), &(rs, ps, ys))| {
                t == e.thrust && r == rs * e.tilt && p == ps * e.tilt && y == ys * e.yaw
            })
            && [e.thrust, e.tilt, e.yaw].iter().all(|v| v.is_finite());
        ok.then_some(e)
    }
}

impl PhysicalAllocator {
    /// An allocator for a geometry and rotor speed limits (rad/s).
    ///
    /// # Errors
    /// [`MixError::InvalidLimits`] if the limits (or their squares) are out of range;
    /// [`MixError::InvalidGeometry`] if the inverse allocation has non-finite entries, or if
    /// the wrench of rotors within the limits could overflow f32 (every entry of the
    /// allocation matrix times four times the squared top speed must be finite, so that the
    /// achieved wrench the allocator reports back to the PIDs always is).
    pub fn new(allocation: Allocation<f32>, limits: MotorLimits) -> Result<Self, MixError> {
        limits.validate()?;
        let squared = MotorLimits {
            min: limits.min * limits.min,
            max: limits.max * limits.max,
        };
        squared.validate()?;
        let inverse = InverseEntries::of(&allocation).ok_or(MixError::InvalidGeometry)?;
        let largest_entry = allocation
            .matrix()
            .iter()
            .fold(0.0f32, |m, e| if e.abs() > m { e.abs() } else { m });
        if !(largest_entry * 4.0 * squared.max).is_finite() {
            return Err(MixError::InvalidGeometry);
        }
        Ok(Self {
            allocation,
            limits,
            squared,
            inverse,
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
        Ok(self.allocate_finite(demand))
    }

    /// [`PhysicalAllocator::allocate`] for a demand the caller knows to be finite. A call (not
    /// inlined): the rotor-speed mixer is the common configuration, and the step inlines only
    /// that one.
    #[inline(never)]
    pub(crate) fn allocate_finite(&self, demand: &ChannelCommand) -> MixOutput {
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
        // W = M^-1 [F, tau_r, tau_p, tau_y], column by column (the same products as
        // `Allocation::speed_squared_from_wrench`, without rebuilding M^-1 per call).
        let inv = &self.inverse;
        let rp = map4(SIGNS, |(r, p, _)| {
            r * inv.tilt * roll + p * inv.tilt * pitch
        });
        let yw = map4(YAW_SIGN, |y| y * inv.yaw * yaw);
        let t = inv.thrust * thrust;
        let squared = prioritize(t, &rp, &yw, self.squared);
        let motors = map4(squared, |w| {
            clamp_ordered(w.sqrt(), self.limits.min, self.limits.max)
        });
        let w = a.wrench_from_speed_squared(&squared);
        let achieved = ChannelCommand {
            thrust: w.thrust_n,
            roll: w.torque_n_m.x,
            pitch: w.torque_n_m.y,
            yaw: w.torque_n_m.z,
        };
        MixOutput {
            motors,
            achieved,
            limits: ChannelLimits::of(demand, &achieved),
        }
    }
}
