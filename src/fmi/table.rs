//! The one table of FullCar's variables. Its order gives each variable its
//! value reference (the index); it generates modelDescription.xml
//! ([`super::model_description`]) and drives fmi2Get*/fmi2Set* in the FMI
//! glue. Parameter start values are read from [`Config::default`], so no
//! value reference and no default is written twice.

use super::Snapshot;
use crate::model::{TireContact, ANGLE_BOUND, FL, FR, NX, PHI, RL, RR, THETA, VEL, Z_S, Z_U};
use crate::sim::{Config, Method, RoadMode, N_MAX, X0_NAMES};
use std::sync::LazyLock;

/// A row of FullCar's table (the glue's row type for this model).
pub type Var = fmi_export::Var<Config, Snapshot>;
/// How the glue reaches a FullCar variable.
pub type Access = fmi_export::Access<Config, Snapshot>;

/// State names in state order (positions then velocities).
pub const STATE_NAMES: [&str; NX] = [
    "z_s", "phi", "theta", "z_u_fl", "z_u_fr", "z_u_rl", "z_u_rr", "dz_s", "dphi", "dtheta",
    "dz_u_fl", "dz_u_fr", "dz_u_rl", "dz_u_rr",
];

macro_rules! param {
    ($($t:tt)+) => { fmi_export::real_param!(Config, $($t)+) };
}

/// An Integer parameter that selects an enumeration.
macro_rules! enum_param {
    ($($t:tt)+) => { fmi_export::enum_param!(Config, $($t)+) };
}

/// A Boolean parameter.
macro_rules! flag_param {
    ($($t:tt)+) => { fmi_export::flag_param!(Config, $($t)+) };
}

macro_rules! output {
    ($name:literal, $unit:literal, $desc:literal, |$o:ident| $e:expr) => {
        Var::output($name, $unit, $desc, |$o: &Snapshot| $e)
    };
}

macro_rules! input {
    ($name:literal, $unit:literal, $k:expr, $desc:literal) => {
        Var::input($name, $unit, $k, $desc)
    };
}

/// The linear modes of MODEL.md §10 (calculated parameters, computed at
/// fmi2ExitInitializationMode): `mode_f_*`, then `mode_zeta_*`, then
/// `mode_dof_*`, each numbered 1..7 in ascending frequency.
macro_rules! mode_rows {
    ($($k:literal => $n:literal),*) => {
        [
            $(Var::calculated_at_start(
                concat!("mode_f_", $n),
                "Hz",
                concat!("Frequency abs(lambda)/(2 pi) of linear mode ", $n, " (ascending) about the static equilibrium; 0 if an eigenvalue is real (overdamped)"),
                |o: &Snapshot| o.modes.f($k),
            ),)*
            $(Var::calculated_at_start(
                concat!("mode_zeta_", $n),
                "1",
                concat!("Damping ratio -Re(lambda)/abs(lambda) of linear mode ", $n, "; 0 if an eigenvalue is real (overdamped)"),
                |o: &Snapshot| o.modes.zeta($k),
            ),)*
            $(Var::calculated_at_start(
                concat!("mode_dof_", $n),
                "",
                concat!("Coordinate with the largest kinetic-energy share of linear mode ", $n, ": 1 z_s, 2 phi, 3 theta, 4-7 z_u_fl..z_u_rr (ties to the lower); 0 if overdamped"),
                |o: &Snapshot| o.modes.dof($k) as f64,
            )
            .integer(),)*
        ]
    };
}

const POS: Option<f64> = Some(0.0);

/// Shows an angle in degrees in tools that honour displayUnit.
fn in_deg(v: Var) -> Var {
    let shown = if v.unit == "rad/s" { "deg/s" } else { "deg" };
    v.shown_in(shown)
}

/// The table. Its order is the value-reference order.
pub static VARS: LazyLock<Vec<Var>> = LazyLock::new(|| {
    let mut v = vec![Var::time()];
    v.extend([
        param!("m_s", "kg", POS, None, "Sprung (body) mass m_s; must be > 0 (Table 1)", car.m_s),
        param!("I_phi", "kg.m2", POS, None, "Roll moment of inertia I_phi; must be > 0 (Table 1)", car.i_phi),
        param!("I_theta", "kg.m2", POS, None, "Pitch moment of inertia I_theta; must be > 0 (Table 1)", car.i_theta),
        param!("m_u_front", "kg", POS, None, "Front unsprung (wheel) mass; must be > 0 (Table 1)", car.m_u_front),
        param!("m_u_rear", "kg", POS, None, "Rear unsprung (wheel) mass; must be > 0 (Table 1)", car.m_u_rear),
        param!("k_lin_front", "N/m", POS, None, "Front linear spring rate K^l, Eq. 1; >= 0", car.k_lin_front),
        param!("k_lin_rear", "N/m", POS, None, "Rear linear spring rate K^l, Eq. 1; >= 0", car.k_lin_rear),
        param!("k_nl_front", "N/m3", POS, None, "Front cubic spring rate K^nl, Eq. 1; >= 0", car.k_nl_front),
        param!("k_nl_rear", "N/m3", POS, None, "Rear cubic spring rate K^nl, Eq. 1; >= 0", car.k_nl_rear),
        param!("c_lin_front", "N.s/m", POS, None, "Front linear damping C^l, Eq. 2; > |c_asym_front|", car.c_lin_front),
        param!("c_lin_rear", "N.s/m", POS, None, "Rear linear damping C^l, Eq. 2; > |c_asym_rear|", car.c_lin_rear),
        param!("c_nl_front", "N.s0.5/m0.5", POS, None, "Front square-root damping C^nl, Eq. 2; >= 0", car.c_nl_front),
        param!("c_nl_rear", "N.s0.5/m0.5", POS, None, "Rear square-root damping C^nl, Eq. 2; >= 0", car.c_nl_rear),
        param!("c_asym_front", "N.s/m", None, None, "Front damper asymmetry C^y, Eq. 2; |c_asym_front| < c_lin_front", car.c_asym_front),
        param!("c_asym_rear", "N.s/m", None, None, "Rear damper asymmetry C^y, Eq. 2; |c_asym_rear| < c_lin_rear", car.c_asym_rear),
        param!("k_tire_front", "N/m", POS, None, "Front tire stiffness K^t, Eq. 3; >= 0", car.k_tire_front),
        param!("k_tire_rear", "N/m", POS, None, "Rear tire stiffness K^t, Eq. 3; >= 0", car.k_tire_rear),
        param!("a", "m", POS, None, "Distance from the centre of gravity to the front axle; > 0", car.a),
        param!("b", "m", POS, None, "Distance from the centre of gravity to the rear axle; > 0", car.b),
        param!("s", "m", POS, None, "Track width; > 0", car.s),
        param!("k_bar_ref", "N.m/rad", POS, None, "Reference torsional rate K_f s^2 of the front bar, Eq. 8; >= 0", car.k_bar_ref),
        param!("sigma", "1", POS, None, "Bar stiffness ratio sigma = K_t/(K_f s^2), Eq. 8 (1 = 100 %); >= 0", car.sigma),
        Var::calculated(
            "k_bar",
            "N.m/rad",
            "Torsional rate of the front bar k_bar = sigma * k_bar_ref, Eq. 9",
            |c| c.car.k_bar(),
        ),
        enum_param!("road_mode", RoadMode::External as i32 as f64, RoadMode::SquareWave as i32 as f64, "Road: 1 = square wave of Eq. 10, 0 = external inputs road_in_*", road_mode),
        param!("road_h", "m", Some(-1.0), Some(1.0), "Square-wave amplitude H, Eq. 10", wave.h),
        param!("road_f", "Hz", POS, Some(1000.0), "Square-wave frequency F, Eq. 10; > 0", wave.f),
        param!("road_alpha", "deg", Some(-360.0), Some(360.0), "Phase alpha of the right wheels, Eq. 10", wave.alpha_deg),
        param!("road_beta", "deg", Some(-360.0), Some(360.0), "Phase beta of the rear wheels, Eq. 10", wave.beta_deg),
        param!("stats_t_start", "s", POS, None, "Start of the permanent-regime window of the statistics; >= 0", stats_t_start),
        enum_param!("solver", Method::Dopri5 as i32 as f64, Method::Rk4 as i32 as f64, "Integrator: 0 = adaptive Dormand-Prince 5(4) at the experiment tolerance, 1 = fixed-step RK4", solver),
        param!("rk4_step", "s", Some(1e-7), Some(1.0), "Step of the fixed-step RK4 integrator (solver = 1); in (0, 1]", rk4_step),
        flag_param!("damper_events", "Stop the adaptive solver on every damper reversal (root of du_j/dt), where the square-root damper term is not smooth", damper_events),
        flag_param!("sqrt_substitution", "With damper_events: integrate the steps next to a reversal t* in r = sqrt|t - t*|, where the solution is smooth again", sqrt_substitution),
        flag_param!("look_ahead", "Square-wave road: the solver may step past communication points and reads them from its dense output (restarting exactly at a point where an input changes); false: every step ends on the next communication point", look_ahead),
    ]);
    let x0_desc = [
        "Initial body heave",
        "Initial body roll",
        "Initial body pitch",
        "Initial front-left wheel heave",
        "Initial front-right wheel heave",
        "Initial rear-left wheel heave",
        "Initial rear-right wheel heave",
        "Initial body heave velocity",
        "Initial body roll rate",
        "Initial body pitch rate",
        "Initial front-left wheel velocity",
        "Initial front-right wheel velocity",
        "Initial rear-left wheel velocity",
        "Initial rear-right wheel velocity",
    ];
    for i in 0..NX {
        let unit = STATE_UNITS[i];
        let mut p = param!("x0", "m", None, None, "", x0[0]);
        p.name = X0_NAMES[i];
        p.unit = unit;
        p.description = x0_desc[i];
        p.access = X0_ACCESS[i];
        // the model's own scale: beyond these the run is no car any more
        let bound = match unit {
            "rad" => ANGLE_BOUND,
            "m" => 1.0,
            _ => 50.0,
        };
        p.min = Some(-bound);
        p.max = Some(bound);
        if unit.starts_with("rad") {
            p = in_deg(p);
        }
        v.push(p);
    }
    v.extend([
        input!(
            "road_in_fl",
            "m",
            0,
            "External road height under the front-left wheel (road_mode = 0)"
        ),
        input!(
            "road_in_fr",
            "m",
            1,
            "External road height under the front-right wheel (road_mode = 0)"
        ),
        input!(
            "road_in_rl",
            "m",
            2,
            "External road height under the rear-left wheel (road_mode = 0)"
        ),
        input!(
            "road_in_rr",
            "m",
            3,
            "External road height under the rear-right wheel (road_mode = 0)"
        ),
        input!(
            "f_act_fl",
            "N",
            4,
            "Actuator force at the front-left corner, body up and wheel down"
        ),
        input!(
            "f_act_fr",
            "N",
            5,
            "Actuator force at the front-right corner, body up and wheel down"
        ),
        input!(
            "f_act_rl",
            "N",
            6,
            "Actuator force at the rear-left corner, body up and wheel down"
        ),
        input!(
            "f_act_rr",
            "N",
            7,
            "Actuator force at the rear-right corner, body up and wheel down"
        ),
    ]);
    v.extend([
        output!("z_s", "m", "Body heave Z_s, positive up", |o| o.x[Z_S]),
        in_deg(output!(
            "phi",
            "rad",
            "Body roll phi, positive raises the left side",
            |o| o.x[PHI]
        )),
        in_deg(output!(
            "theta",
            "rad",
            "Body pitch theta, positive lowers the front",
            |o| o.x[THETA]
        )),
        output!("z_u_fl", "m", "Front-left wheel heave, positive up", |o| o
            .x[Z_U + FL]),
        output!("z_u_fr", "m", "Front-right wheel heave, positive up", |o| o
            .x[Z_U + FR]),
        output!("z_u_rl", "m", "Rear-left wheel heave, positive up", |o| o.x
            [Z_U + RL]),
        output!("z_u_rr", "m", "Rear-right wheel heave, positive up", |o| o
            .x[Z_U + RR]),
        // the velocities and the body accelerations are the derivatives of
        // the states before them (Model Exchange, table_me.rs)
        output!("dz_s", "m/s", "Body heave velocity", |o| o.x[Z_S + VEL]).derivative_of("z_s"),
        in_deg(output!("dphi", "rad/s", "Body roll rate", |o| o.x[PHI + VEL])).derivative_of("phi"),
        in_deg(output!("dtheta", "rad/s", "Body pitch rate", |o| o.x[THETA + VEL]))
            .derivative_of("theta"),
        output!("dz_u_fl", "m/s", "Front-left wheel velocity", |o| o.x
            [Z_U + FL + VEL])
        .derivative_of("z_u_fl"),
        output!("dz_u_fr", "m/s", "Front-right wheel velocity", |o| o.x
            [Z_U + FR + VEL])
        .derivative_of("z_u_fr"),
        output!("dz_u_rl", "m/s", "Rear-left wheel velocity", |o| o.x
            [Z_U + RL + VEL])
        .derivative_of("z_u_rl"),
        output!("dz_u_rr", "m/s", "Rear-right wheel velocity", |o| o.x
            [Z_U + RR + VEL])
        .derivative_of("z_u_rr"),
        output!("a_z_s", "m/s2", "Body heave acceleration (Eq. 5)", |o| o
            .derived()
            .acc[0])
        .derivative_of("dz_s"),
        output!("a_phi", "rad/s2", "Body roll acceleration (Eq. 5)", |o| o
            .derived()
            .acc[1])
        .derivative_of("dphi"),
        output!(
            "a_theta",
            "rad/s2",
            "Body pitch acceleration (Eq. 5)",
            |o| o.derived().acc[2]
        )
        .derivative_of("dtheta"),
        output!(
            "road_fl",
            "m",
            "Road height applied under the front-left wheel",
            |o| o.road[FL]
        ),
        output!(
            "road_fr",
            "m",
            "Road height applied under the front-right wheel",
            |o| o.road[FR]
        ),
        output!(
            "road_rl",
            "m",
            "Road height applied under the rear-left wheel",
            |o| o.road[RL]
        ),
        output!(
            "road_rr",
            "m",
            "Road height applied under the rear-right wheel",
            |o| o.road[RR]
        ),
        output!(
            "defl_fl",
            "m",
            "Front-left suspension deflection u, positive = extension",
            |o| o.derived().defl[FL]
        ),
        output!(
            "defl_fr",
            "m",
            "Front-right suspension deflection u, positive = extension",
            |o| o.derived().defl[FR]
        ),
        output!(
            "defl_rl",
            "m",
            "Rear-left suspension deflection u, positive = extension",
            |o| o.derived().defl[RL]
        ),
        output!(
            "defl_rr",
            "m",
            "Rear-right suspension deflection u, positive = extension",
            |o| o.derived().defl[RR]
        ),
        output!(
            "f_tire_fl",
            "N",
            "Front-left tire force k_tire (z_u - z_road), Eq. 3 (positive = tire stretched)",
            |o| o.derived().f_tire[FL]
        ),
        output!(
            "f_tire_fr",
            "N",
            "Front-right tire force k_tire (z_u - z_road), Eq. 3 (positive = tire stretched)",
            |o| o.derived().f_tire[FR]
        ),
        output!(
            "f_tire_rl",
            "N",
            "Rear-left tire force k_tire (z_u - z_road), Eq. 3 (positive = tire stretched)",
            |o| o.derived().f_tire[RL]
        ),
        output!(
            "f_tire_rr",
            "N",
            "Rear-right tire force k_tire (z_u - z_road), Eq. 3 (positive = tire stretched)",
            |o| o.derived().f_tire[RR]
        ),
        output!(
            "m_bar",
            "N.m",
            "Front stabilizer-bar moment M, Eq. 4/9",
            |o| o.derived().m_bar
        ),
        output!("z_s_max", "m", "max |z_s| over [stats_t_start, t]", |o| o
            .stats
            .max[0]),
        in_deg(output!(
            "phi_max",
            "rad",
            "max |phi| over [stats_t_start, t]",
            |o| o.stats.max[1]
        )),
        in_deg(output!(
            "theta_max",
            "rad",
            "max |theta| over [stats_t_start, t]",
            |o| o.stats.max[2]
        )),
        output!(
            "z_u_max_fl",
            "m",
            "max |z_u_fl| over [stats_t_start, t]",
            |o| o.stats.max[3]
        ),
        output!(
            "z_u_max_fr",
            "m",
            "max |z_u_fr| over [stats_t_start, t]",
            |o| o.stats.max[4]
        ),
        output!(
            "z_u_max_rl",
            "m",
            "max |z_u_rl| over [stats_t_start, t]",
            |o| o.stats.max[5]
        ),
        output!(
            "z_u_max_rr",
            "m",
            "max |z_u_rr| over [stats_t_start, t]",
            |o| o.stats.max[N_MAX - 1]
        ),
        output!(
            "a_z_s_rms",
            "m/s2",
            "RMS of the body heave acceleration over [stats_t_start, t]",
            |o| o.stats.a_z_s_rms
        ),
        output!(
            "solver_steps",
            "",
            "Accepted solver steps since initialization",
            |o| o.counters.accepted as f64
        )
        .integer(),
        output!(
            "solver_rejected",
            "",
            "Rejected solver steps since initialization",
            |o| o.counters.rejected as f64
        )
        .integer(),
        output!(
            "solver_nfev",
            "",
            "Right-hand-side evaluations since initialization",
            |o| o.counters.nfev as f64
        )
        .integer(),
    ]);
    // appended, so that no value reference above changes
    v.extend(mode_rows!(
        0 => "1", 1 => "2", 2 => "3", 3 => "4", 4 => "5", 5 => "6", 6 => "7"
    ));
    // tire contact (MODEL.md §11) and ride metrics (§12), appended too
    v.extend([
        enum_param!("tire_contact", TireContact::Linear as i32 as f64, TireContact::Unilateral as i32 as f64, "Tire law: 0 = linear k_tire v, as the paper (may pull the wheel down); 1 = unilateral min(k_tire v, L0): the wheel leaves the road", car.tire_contact),
        param!("g", "m/s2", POS, None, "Gravity, for the static wheel loads L0 of tire_contact = 1 and tire_load_*; > 0", car.g),
        flag_param!("ride_metrics", "Integrate the ISO 2631-1 W_k filter and the ride statistics a_z_s_wrms, f_tire_dyn_rms_*, defl_max_* (false: they read 0 and cost nothing)", ride_metrics),
    ]);
    v.extend(corner_outputs!(
        "tire_load_",
        "N",
        "Total vertical tire load L0 - F_t (>= 0 with tire_contact = 1)",
        |o, j| o.derived().tire_load[j]
    ));
    v.extend(corner_outputs!(
        "tire_load_min_",
        "N",
        "min of the tire load L0 - F_t over [stats_t_start, t]",
        |o, j| o.stats.tire_load_min[j]
    ));
    v.extend(corner_outputs!(
        "airborne_time_",
        "s",
        "Time with zero tire load over [stats_t_start, t] (0 with tire_contact = 0)",
        |o, j| o.stats.airborne_time[j]
    ));
    v.push(output!(
        "a_z_s_wrms",
        "m/s2",
        "RMS of the ISO 2631-1 W_k-weighted body heave acceleration over [stats_t_start, t] (ride_metrics)",
        |o| o.stats.a_z_s_wrms
    ));
    v.extend(corner_outputs!(
        "f_tire_dyn_rms_",
        "N",
        "RMS of the dynamic tire force F_t over [stats_t_start, t] (ride_metrics)",
        |o, j| o.stats.f_tire_dyn_rms[j]
    ));
    v.extend(corner_outputs!(
        "defl_max_",
        "m",
        "max |u| of the suspension deflection over [stats_t_start, t] (ride_metrics)",
        |o, j| o.stats.defl_max[j]
    ));
    // the states and derivatives of Model Exchange, appended too
    v.extend(super::table_me::rows());
    v
});

/// Four output rows `$prefix` fl, fr, rl, rr, whose value `$e` reads
/// corner `$j` of the snapshot `$o`.
macro_rules! corner_outputs {
    ($prefix:literal, $unit:literal, $desc:literal, |$o:ident, $j:ident| $e:expr) => {
        [
            corner_outputs!(@row $prefix, "fl", FL, $unit, $desc, |$o, $j| $e),
            corner_outputs!(@row $prefix, "fr", FR, $unit, $desc, |$o, $j| $e),
            corner_outputs!(@row $prefix, "rl", RL, $unit, $desc, |$o, $j| $e),
            corner_outputs!(@row $prefix, "rr", RR, $unit, $desc, |$o, $j| $e),
        ]
    };
    (@row $prefix:literal, $corner:literal, $k:expr, $unit:literal, $desc:literal, |$o:ident, $j:ident| $e:expr) => {
        Var::output(
            concat!($prefix, $corner),
            $unit,
            concat!($desc, ", corner ", $corner),
            |$o: &Snapshot| {
                let $j = $k;
                $e
            },
        )
    };
}
use corner_outputs;

const STATE_UNITS: [&str; NX] = [
    "m", "rad", "rad", "m", "m", "m", "m", "m/s", "rad/s", "rad/s", "m/s", "m/s", "m/s", "m/s",
];

macro_rules! x0_access {
    ($($i:literal),*) => {
        [$(Access::Param { get: |c: &Config| c.x0[$i], set: |c: &mut Config, v: f64| c.x0[$i] = v }),*]
    };
}
const X0_ACCESS: [Access; NX] = x0_access!(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13);

/// Value reference of a variable by name (for tests and tools).
pub fn vr(name: &str) -> Option<u32> {
    fmi_export::vars::vr_of(&VARS, name)
}

/// A table row by name.
pub fn by_name(name: &str) -> Option<&'static Var> {
    VARS.iter().find(|v| v.name == name)
}

/// Sets a parameter by name, as a master would before initialization:
/// a value outside the row's declared range is refused.
pub fn set_parameter(cfg: &mut Config, name: &str, value: f64) -> Result<(), String> {
    let row = by_name(name);
    match row.map(|v| v.access) {
        Some(Access::Param { set, .. }) => {
            let row = row.expect("the row just found");
            if !row.admits(value) {
                return Err(format!("{name} = {value:?} {}", row.range_rule()));
            }
            set(cfg, value);
            Ok(())
        }
        Some(_) => Err(format!("{name} is not a parameter")),
        None => Err(format!("no variable named {name}")),
    }
}

/// Every parameter within the min/max its row declares.
pub fn check_ranges(cfg: &Config) -> Result<(), crate::model::ParamError> {
    fmi_export::vars::check_ranges(&VARS, cfg)
}
