//! The FMI 3.0 C ABI of FullCar and Road, in one test binary (each file
//! linked on its own cost CI a fat-LTO link apiece):
//! - [`abi`]: co-simulation and model exchange bit-identical to FMI 2.0,
//!   FMU states and their blobs;
//! - [`machine`]: every function in every state against the standard's
//!   state machine;
//! - [`input`]: bad input, each refused with a message;
//! - [`road`]: Road's library, and Road feeding FullCar;
//! - [`fuzz`]: random call sequences.
//!
//! Run: `cargo test --release --test fmi3` (one part: `-- machine::`).

#[path = "../common/mod.rs"]
mod common;

mod abi;
mod fuzz;
mod input;
mod machine;
mod road;
