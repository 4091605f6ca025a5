//! The umbrella package's integration tests: simulator, replay, errata.
//!
//! One test binary for all of them (each former `tests/*.rs` file is a module here): the
//! package's integration tests link once, not once per file. Run one module with
//! `cargo test -p quad-sim --test it MODULE::`.

mod errata;
mod ident;
mod ident_navlog;
mod ident_sim;
mod replay_browser;
mod replay_csv;
mod replay_gif;
mod sim_claims;
mod sim_drag;
mod sim_faults;
mod sim_loop;
mod sim_model_estimators;
mod sim_monte_carlo;
mod sim_trajectories;
