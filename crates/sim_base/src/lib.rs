//! The vocabulary that the models (FullCar, Road) and the FMI glue share,
//! with no FMI in it, so that physics, road and solver depend on this crate
//! and never on the glue:
//! - [`ParamError`]: a refused parameter, by name, value and rule;
//! - [`Ramp`]: an input value with a slope from the time it was set;
//! - [`blob`]: the framed, checksummed format of saved runs;
//! - [`square`]: the square-wave road of paper Eq. 10 (docs/MODEL.md
//!   section 4), one implementation for FullCar's edges and Road.fmu.

pub mod blob;
mod param;
mod ramp;
pub mod square;

pub use param::{check, ParamError};
pub use ramp::Ramp;
