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

/// Everything fixed before a run starts.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub car: CarParams,
    /// 1 = square wave, 0 = external (stored as given, checked by `validate`)
    pub road_mode: i32,
    pub wave: SquareWave,
    pub stats_t_start: f64,
    /// 0 = DOPRI5, 1 = RK4
    pub solver: i32,
    pub rk4_step: f64,
    /// stop on every damper reversal (root of u-dot_j) instead of stepping over it
    pub damper_events: bool,
    /// take the steps next to a reversal in r = sqrt|t - t*| (with damper_events)
    pub sqrt_substitution: bool,
    /// with the square-wave road, let the solver step past communication
    /// points and read them from its dense output
    pub look_ahead: bool,
    /// initial positions and velocities, in state order
    pub x0: [f64; NX],
    /// relative and absolute tolerance (fmi2SetupExperiment)
    pub tolerance: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            car: CarParams::default(),
            road_mode: 1,
            wave: SquareWave::default(),
            stats_t_start: 10.0,
            solver: 0,
            rk4_step: 1e-3,
            damper_events: true,
            sqrt_substitution: false,
            look_ahead: true,
            x0: [0.0; NX],
            tolerance: 1e-6,
        }
    }
}

impl Config {
    pub fn validate(&self) -> Result<(), ParamError> {
        use sim_base::check;
        self.car.validate()?;
        let mode = self.road_mode as f64;
        check(
            "road_mode",
            mode,
            matches!(self.road_mode, 0 | 1),
            "must be 0 (external) or 1 (square wave)",
        )?;
        if self.road_mode == 1 {
            self.wave.validate()?;
        }
        check(
            "stats_t_start",
            self.stats_t_start,
            self.stats_t_start >= 0.0,
            "must be finite and >= 0",
        )?;
        check(
            "solver",
            self.solver as f64,
            matches!(self.solver, 0 | 1),
            "must be 0 (DOPRI5) or 1 (RK4)",
        )?;
        // every range the variable table declares (min/max of modelDescription.xml),
        // finiteness included
        crate::vars::check_ranges(self)?;
        for (name, v) in [("phi_0", self.x0[PHI]), ("theta_0", self.x0[THETA])] {
            check(name, v, v.abs() < 1.5, "must be in (-1.5, 1.5) rad")?;
        }
        check(
            "tolerance",
            self.tolerance,
            self.tolerance > 0.0 && self.tolerance < 1.0,
            "must be in (0, 1)",
        )?;
        Ok(())
    }

    pub(super) fn road_mode(&self) -> RoadMode {
        if self.road_mode == 0 {
            RoadMode::External
        } else {
            RoadMode::SquareWave
        }
    }

    pub(super) fn method(&self) -> Method {
        if self.solver == 1 {
            Method::Rk4
        } else {
            Method::Dopri5
        }
    }
}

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
