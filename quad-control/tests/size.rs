//! FlightController's size, documented in the README.
use quad_control::FlightController;

#[test]
fn flight_controller_is_under_one_kib() {
    let size = core::mem::size_of::<FlightController>();
    println!("size_of::<FlightController>() = {size} bytes");
    assert!(size < 1024, "FlightController is {size} bytes");
}
