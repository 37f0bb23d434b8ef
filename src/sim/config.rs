//! What a run is given before it starts: the configuration (parameters,
//! road source, integration method, initial state, tolerance) and the
//! external inputs.

use super::*;

/// Road source (Integer parameter `road_mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoadMode {
    /// inputs road_in_* held (or ramped) over a communication step
    External = 0,
    /// square wave of paper Eq. 10
    SquareWave = 1,
}

/// Integration method (Integer parameter `solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// adaptive Dormand-Prince 5(4), error controlled by the tolerance
    Dopri5 = 0,
    /// classical RK4 with the fixed step `rk4_step`
    Rk4 = 1,
}

sim_base::int_enum!(RoadMode, "road_mode", "must be 0 (external) or 1 (square wave)", 0 => External, 1 => SquareWave);
sim_base::int_enum!(Method, "solver", "must be 0 (DOPRI5) or 1 (RK4)", 0 => Dopri5, 1 => Rk4);

/// Everything fixed before a run starts.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub car: CarParams,
    pub road_mode: RoadMode,
    pub wave: SquareWave,
    pub stats_t_start: f64,
    pub solver: Method,
    pub rk4_step: f64,
    /// stop on every damper reversal (root of u-dot_j) instead of stepping over it
    pub damper_events: bool,
    /// take the steps next to a reversal in r = sqrt|t - t*| (with damper_events)
    pub sqrt_substitution: bool,
    /// with the square-wave road, let the solver step past communication
    /// points and read them from its dense output
    pub look_ahead: bool,
    /// integrate the W_k filter and the ride statistics (MODEL.md §12)
    pub ride_metrics: bool,
    /// initial positions and velocities, in state order
    pub x0: [f64; NX],
    /// relative and absolute tolerance (fmi2SetupExperiment)
    pub tolerance: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            car: CarParams::default(),
            road_mode: RoadMode::SquareWave,
            wave: SquareWave::default(),
            stats_t_start: 10.0,
            solver: Method::Dopri5,
            rk4_step: 1e-3,
            damper_events: true,
            sqrt_substitution: false,
            look_ahead: true,
            ride_metrics: true,
            x0: [0.0; NX],
            tolerance: 1e-6,
        }
    }
}

impl Config {
    /// The rules of the physics and of the solver. The FMI layer checks the
    /// ranges its variable table declares as well (`fmi::check_ranges`).
    pub fn validate(&self) -> Result<(), ParamError> {
        use sim_base::check;
        self.car.validate()?;
        if self.road_mode == RoadMode::SquareWave {
            self.wave.validate()?;
        }
        check(
            "stats_t_start",
            self.stats_t_start,
            self.stats_t_start >= 0.0,
            "must be finite and >= 0",
        )?;
        if self.solver == Method::Rk4 {
            check(
                "rk4_step",
                self.rk4_step,
                self.rk4_step > 0.0,
                "must be finite and > 0",
            )?;
        }
        if self.sqrt_substitution && self.damper_events {
            // the r-steps track the maxima of MODEL.md §6 only
            let extra = [
                ("ride_metrics", self.ride_metrics, "false"),
                (
                    "tire_contact",
                    self.car.tire_contact != TireContact::Linear,
                    "0",
                ),
            ];
            for (name, on, off) in extra {
                if on {
                    return Err(ParamError {
                        name: "sqrt_substitution",
                        value: 1.0,
                        rule: format!(
                            "can be true only with {name} = {off} (docs/MODEL.md section 8)"
                        ),
                    });
                }
            }
        }
        for (i, &v) in self.x0.iter().enumerate() {
            check(X0_NAMES[i], v, true, "must be finite")?;
        }
        for (name, v) in [("phi_0", self.x0[PHI]), ("theta_0", self.x0[THETA])] {
            check(name, v, v.abs() <= ANGLE_BOUND, ANGLE_RULE)?;
        }
        check(
            "tolerance",
            self.tolerance,
            self.tolerance > 0.0 && self.tolerance < 1.0,
            "must be in (0, 1)",
        )?;
        Ok(())
    }
}

/// The names of the initial-state parameters, in state order.
pub const X0_NAMES: [&str; NX] = [
    "z_s_0",
    "phi_0",
    "theta_0",
    "z_u_fl_0",
    "z_u_fr_0",
    "z_u_rl_0",
    "z_u_rr_0",
    "dz_s_0",
    "dphi_0",
    "dtheta_0",
    "dz_u_fl_0",
    "dz_u_fr_0",
    "dz_u_rl_0",
    "dz_u_rr_0",
];

/// The rule of [`ANGLE_BOUND`] in error messages.
const ANGLE_RULE: &str = "must be in [-1.5, 1.5] rad";
const _: () = assert!(ANGLE_BOUND == 1.5, "ANGLE_RULE states the bound");

/// External inputs: road heights and actuator forces, each a value and a
/// slope from the time it was given.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    pub road: [Ramp; 4],
    pub f_act: [Ramp; 4],
}

impl Inputs {
    /// Road inputs, then actuator forces.
    pub(super) fn save(&self, w: &mut Writer) {
        for r in self.road.iter().chain(&self.f_act) {
            r.save(w);
        }
    }

    pub(super) fn load(r: &mut Reader) -> Result<Inputs, BlobError> {
        let mut inputs = Inputs::default();
        for k in 0..8 {
            let ramp = Ramp::load(r)?;
            if k < 4 {
                inputs.road[k] = ramp;
            } else {
                inputs.f_act[k - 4] = ramp;
            }
        }
        Ok(inputs)
    }
}
