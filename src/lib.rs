#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
#![cfg_attr(docsrs, feature(doc_cfg))]

pub use quad_control as control;
pub use quad_dynamics as dynamics;
pub use quad_estimators as estimators;
pub use quad_sensors as sensors;

pub mod ident;
pub mod replay;
pub mod sim;
