//! FullCar's modelDescription.xml: its units and header, and the variables
//! of [`super::VARS`].

use crate::sim::Sim;
use model_description::{DefaultExperiment, Fmu, Unit};

fn units() -> Vec<Unit> {
    let deg = 180.0 / std::f64::consts::PI;
    vec![
        Unit::si("1", 0, 0, 0, 0),
        Unit::si("s", 0, 0, 1, 0),
        Unit::si("Hz", 0, 0, -1, 0),
        Unit::si("m", 0, 1, 0, 0),
        Unit::si("m/s", 0, 1, -1, 0),
        Unit::si("m/s2", 0, 1, -2, 0),
        Unit::si("rad", 0, 0, 0, 1).shown_in("deg", deg),
        Unit::si("rad/s", 0, 0, -1, 1).shown_in("deg/s", deg),
        Unit::si("rad/s2", 0, 0, -2, 1),
        Unit::deg(),
        Unit::si("kg", 1, 0, 0, 0),
        Unit::si("kg.m2", 1, 2, 0, 0),
        Unit::si("N", 1, 1, -2, 0),
        Unit::si("N.m", 1, 2, -2, 0),
        Unit::si("N.m/rad", 1, 2, -2, -1),
        // the Model Exchange states and derivatives (MODEL.md §13)
        Unit::si("m/s3", 0, 1, -3, 0),
        Unit::si("m2/s3", 0, 2, -3, 0),
        Unit::si("m2/s4", 0, 2, -4, 0),
        Unit::si("N2", 2, 2, -4, 0),
        Unit::si("N2.s", 2, 2, -3, 0),
        Unit::si("N/m", 1, 0, -2, 0),
        Unit::si("N/m3", 1, -2, -2, 0),
        Unit::si("N.s/m", 1, 0, -1, 0),
        // N (s/m)^0.5 has half-integer SI exponents: no BaseUnit can say it
        Unit {
            name: "N.s0.5/m0.5",
            base: None,
            display_units: vec![],
        },
    ]
}

/// The interface of FullCar.fmu, generated from [`super::VARS`].
pub fn model_description() -> Fmu {
    fmi_export::describe_exchange::<Sim>(
        "FullCar",
        "Nonlinear 7-DOF full-car model with a front stabilizer bar (14 states), \
         with its own adaptive Dormand-Prince 5(4) solver (co-simulation) or \
         28 continuous states and 8 event indicators (model exchange)",
        units(),
        DefaultExperiment {
            start_time: 0.0,
            stop_time: 20.0,
            tolerance: 1e-6,
            step_size: 1e-3,
        },
    )
}
