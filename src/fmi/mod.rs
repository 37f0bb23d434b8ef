//! The FMI 2.0 co-simulation layer: [`instance`] holds the state machine and
//! get/set in safe Rust, `ffi` exports the C functions, [`log`] wraps the
//! master's logger. Nothing here knows what a spring is.

mod ffi;
pub mod instance;
pub mod log;
