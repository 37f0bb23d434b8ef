//! The rows Model Exchange adds to the table (docs/MODEL.md §13): the
//! continuous states beyond the 14 of the car (the W_k filter and the
//! quadratures of the RMS statistics) and the derivatives that are no
//! output already. The derivative rows of the whole table, in table order,
//! are the state vector of `sim::ExchangeRun`: the positions' are the
//! velocity outputs, the body velocities' the acceleration outputs, and
//! these rows follow them in the order of the run's layout (checked by the
//! tests below).

use super::table::Var;
use super::Snapshot;
use crate::model::{NX, VEL, Z_U};

/// The states after the 14 of the car, in the run's order (what the
/// table must name, for the test below).
#[cfg(test)]
pub const EXT_NAMES: [&str; 14] = [
    "wk_1",
    "wk_2",
    "wk_3",
    "wk_4",
    "wk_5",
    "wk_6",
    "wk_7",
    "wk_8",
    "int_a_z_s2",
    "int_a_w2",
    "int_f_tire2_fl",
    "int_f_tire2_fr",
    "int_f_tire2_rl",
    "int_f_tire2_rr",
];

const EXT_UNITS: [&str; 14] = [
    "m/s2", "m/s2", "m/s2", "m/s2", "m/s2", "m/s2", "m/s2", "m/s2", "m2/s3", "m2/s3", "N2.s",
    "N2.s", "N2.s", "N2.s",
];

const EXT_DER_UNITS: [&str; 14] = [
    "m/s3", "m/s3", "m/s3", "m/s3", "m/s3", "m/s3", "m/s3", "m/s3", "m2/s4", "m2/s4", "N2", "N2",
    "N2", "N2",
];

/// One state row and one derivative row per index of `ext`.
macro_rules! ext_rows {
    ($($k:literal => $state:literal, $der:literal, $desc:literal;)*) => {
        (
            [$(Var::state($state, EXT_UNITS[$k], $desc, |o: &Snapshot| o.ext[$k]),)*],
            [$(Var::derivative(
                $der,
                $state,
                EXT_DER_UNITS[$k],
                concat!("Time derivative of ", $state, " (Model Exchange)"),
                |o: &Snapshot| o.state_derivatives()[NX + $k],
            ),)*],
        )
    };
}

/// The derivatives of the wheel velocities (the body's are a_z_s, a_phi,
/// a_theta), from the same forces as those.
macro_rules! wheel_acc_rows {
    ($($j:literal => $name:literal, $of:literal;)*) => {
        [$(Var::derivative(
            $name,
            $of,
            "m/s2",
            concat!("Wheel acceleration, the time derivative of ", $of, " (Eq. 6)"),
            |o: &Snapshot| o.derived().dx[Z_U + VEL + $j],
        ),)*]
    };
}

/// The event indicators, in the run's order (`sim::indicators`).
macro_rules! indicator_rows {
    ($($k:literal => $name:literal, $unit:literal, $desc:literal;)*) => {
        [$(Var::indicator($name, $unit, $desc, |o: &Snapshot| o.indicators()[$k]),)*]
    };
}

/// The rows, to be appended to the table.
pub fn rows() -> Vec<Var> {
    let wheels = wheel_acc_rows!(
        0 => "der(dz_u_fl)", "dz_u_fl";
        1 => "der(dz_u_fr)", "dz_u_fr";
        2 => "der(dz_u_rl)", "dz_u_rl";
        3 => "der(dz_u_rr)", "dz_u_rr";
    );
    let (states, derivatives) = ext_rows!(
        0 => "wk_1", "der(wk_1)", "ISO 2631-1 W_k filter state 1 (high pass 0.4 Hz; MODEL.md 12)";
        1 => "wk_2", "der(wk_2)", "ISO 2631-1 W_k filter state 2 (high pass 0.4 Hz)";
        2 => "wk_3", "der(wk_3)", "ISO 2631-1 W_k filter state 3";
        3 => "wk_4", "der(wk_4)", "ISO 2631-1 W_k filter state 4";
        4 => "wk_5", "der(wk_5)", "ISO 2631-1 W_k filter state 5";
        5 => "wk_6", "der(wk_6)", "ISO 2631-1 W_k filter state 6";
        6 => "wk_7", "der(wk_7)", "ISO 2631-1 W_k filter state 7 (low pass 100 Hz)";
        7 => "wk_8", "der(wk_8)", "ISO 2631-1 W_k filter state 8 (low pass 100 Hz)";
        8 => "int_a_z_s2", "der(int_a_z_s2)", "int a_z_s^2 dt over [stats_t_start, t] (for a_z_s_rms)";
        9 => "int_a_w2", "der(int_a_w2)", "int a_w^2 dt over [stats_t_start, t], a_w the W_k-weighted a_z_s (for a_z_s_wrms)";
        10 => "int_f_tire2_fl", "der(int_f_tire2_fl)", "int F_t^2 dt over [stats_t_start, t], corner fl (for f_tire_dyn_rms_fl)";
        11 => "int_f_tire2_fr", "der(int_f_tire2_fr)", "int F_t^2 dt over [stats_t_start, t], corner fr";
        12 => "int_f_tire2_rl", "der(int_f_tire2_rl)", "int F_t^2 dt over [stats_t_start, t], corner rl";
        13 => "int_f_tire2_rr", "der(int_f_tire2_rr)", "int F_t^2 dt over [stats_t_start, t], corner rr";
    );
    let indicators = indicator_rows!(
        0 => "ind_du_fl", "m/s", "Event indicator: deflection rate du_fl/dt, 0 at a damper reversal (Model Exchange)";
        1 => "ind_du_fr", "m/s", "Event indicator: deflection rate du_fr/dt";
        2 => "ind_du_rl", "m/s", "Event indicator: deflection rate du_rl/dt";
        3 => "ind_du_rr", "m/s", "Event indicator: deflection rate du_rr/dt";
        4 => "ind_lift_fl", "N", "Event indicator: k_tire v_fl - L0_fl, 0 at lift-off and touchdown with tire_contact = 1 (1 with the linear tire; MODEL.md 11)";
        5 => "ind_lift_fr", "N", "Event indicator: k_tire v_fr - L0_fr";
        6 => "ind_lift_rl", "N", "Event indicator: k_tire v_rl - L0_rl";
        7 => "ind_lift_rr", "N", "Event indicator: k_tire v_rr - L0_rr";
    );
    let mut v = Vec::new();
    v.extend(states);
    v.extend(wheels);
    v.extend(derivatives);
    v.extend(indicators);
    v
}

#[cfg(test)]
mod tests {
    use super::EXT_NAMES;
    use crate::fmi::{STATE_NAMES, VARS};
    use crate::sim::N_STATES;

    /// The derivative rows in table order name the run's states in the
    /// run's order: the order fmi2GetContinuousStates hands them over.
    #[test]
    fn the_derivative_rows_follow_the_state_layout() {
        let states: Vec<&str> = VARS.iter().filter_map(|v| v.derivative_of).collect();
        let layout: Vec<&str> = STATE_NAMES.iter().chain(&EXT_NAMES).copied().collect();
        assert_eq!(layout.len(), N_STATES);
        assert_eq!(states, layout);
    }
}
