//! FullCar: the nonlinear full-car model with a front stabilizer bar as an
//! FMI 2.0 co-simulation FMU.
//!
//! Layers, each readable alone:
//! - [`model`]: the physics of SPEC section 1 (no FMI, no solver);
//! - [`road`]: the square-wave road of paper Eq. 10;
//! - [`solver`]: Dormand-Prince 5(4) with dense output, and RK4 (no car);
//! - [`sim`]: a run: model + road + solver + permanent-regime statistics;
//! - [`vars`]: the variable table behind modelDescription.xml and get/set;
//! - `fmu`: the run as a model of the FMI glue crate `fmi2_export` (state
//!   machine, get/set, FMU state, C ABI; no springs), and the C exports.

pub use sim_base::blob;
pub mod model;
pub mod road;
pub mod sim;
pub mod solver;
pub mod vars;

mod fmu;

pub use vars::model_description;
