//! no_std proof: see Cargo.toml.
#![no_std]

// Name each crate so that it is linked (and its std-freedom checked) even before any item is used.
pub use quad_control as _control;
pub use quad_dynamics as _dynamics;
pub use quad_estimators as _estimators;
pub use quad_sensors as _sensors;

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
    loop {}
}
