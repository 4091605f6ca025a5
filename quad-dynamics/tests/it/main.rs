//! quad-dynamics' integration tests.
//!
//! One test binary for all of them (each former `tests/*.rs` file is a module here): the
//! package's integration tests link once, not once per file. Run one module with
//! `cargo test -p quad-dynamics --test it MODULE::`.

mod air;
mod dynamics;
mod params;
mod rotation;
mod rotor_motor;
mod strategies;
mod wind;
