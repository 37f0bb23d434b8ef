//! FullCar: the nonlinear full-car model with a front stabilizer bar as an
//! FMI 2.0 co-simulation FMU (docs/MODEL.md; the layers in ARCHITECTURE.md).
//!
//! Layers, each readable alone, each depending only on those above it:
//! - [`model`]: the physics of docs/MODEL.md sections 1-3 (no FMI, no solver);
//! - [`modes`]: the linear modes about the static equilibrium (docs/MODEL.md
//!   section 10; nalgebra, no FMI);
//! - [`road`]: the square-wave road of paper Eq. 10 as the solver tracks it;
//! - [`ride`]: the ISO 2631-1 W_k comfort weighting as a linear system;
//! - [`solver`]: Dormand-Prince 5(4) with dense output, RK4, root finders
//!   (no car);
//! - [`sim`]: a run: model + road + solver + events + statistics (no FMI);
//! - [`fmi`]: the variable table behind modelDescription.xml and get/set,
//!   the output snapshot, and the run as a model of the FMI glue crate
//!   `fmi_export` (state machine, get/set, FMU state, C ABI; no springs),
//!   with the C exports.

pub use sim_base::blob;
pub mod fmi;
pub mod model;
pub mod modes;
pub mod ride;
pub mod road;
pub mod sim;
pub mod solver;

pub use fmi::model_description;
