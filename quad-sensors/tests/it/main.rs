//! quad-sensors' integration tests.
//!
//! One test binary for all of them (each former `tests/*.rs` file is a module here): the
//! package's integration tests link once, not once per file. Run one module with
//! `cargo test -p quad-sensors --test it MODULE::`.

mod bad_input;
mod fits_prop;
mod models;
mod round_trip;
mod thesis_fits;
