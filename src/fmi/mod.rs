//! FullCar as a model of the FMI glue ([`fmi_export`]): the run ([`Sim`])
//! behind the variable table ([`VARS`]), with the output snapshot and the
//! modelDescription.xml generated from the table. This layer is all the
//! FMI glue sees of the car, and all the car sees of FMI.

mod describe;
mod snapshot;
mod table;
mod table_me;

pub use describe::model_description;
pub use snapshot::{Derived, Snapshot};
pub use table::{by_name, check_ranges, set_parameter, vr, Access, Var, STATE_NAMES, VARS};

use crate::sim::{Config, Inputs, Sim, SimError, N_INDICATORS, N_STATES};
use fmi_export::{EventUpdate, Exchange, Interface, Model};
use sim_base::blob::{BlobError, Reader, Writer};
use sim_base::{ParamError, Ramp};
use std::sync::OnceLock;

impl Model for Sim {
    type Config = Config;
    type Snapshot = Snapshot;
    type Error = SimError;
    const NAME: &'static str = "FullCar";

    fn vars() -> &'static [Var] {
        &VARS
    }

    fn interface() -> &'static Interface {
        static INTERFACE: OnceLock<Interface> = OnceLock::new();
        INTERFACE.get_or_init(|| Interface::new(model_description().guid()))
    }

    fn new(cfg: Config) -> Sim {
        Sim::new(cfg)
    }

    fn config(&self) -> &Config {
        &self.cfg
    }

    fn config_mut(&mut self) -> &mut Config {
        &mut self.cfg
    }

    /// The experiment tolerance is the solver's (MODEL.md §8, section 3).
    fn set_tolerance(&mut self, tol: f64) {
        self.cfg.tolerance = tol;
    }

    /// The ranges the table declares, then the physics' own rules.
    fn start(&mut self, t0: f64) -> Result<(), ParamError> {
        check_ranges(&self.cfg)?;
        Sim::start(self, t0)
    }

    /// Why the linear modes read 0, if they do (MODEL.md §10).
    fn start_warning(&self) -> Option<String> {
        self.modes().warning().map(String::from)
    }

    fn is_started(&self) -> bool {
        Sim::is_started(self)
    }

    fn t(&self) -> f64 {
        Sim::t(self)
    }

    /// Slots 0..3 are road_in_fl..rr, 4..7 f_act_fl..rr (the `input!` rows).
    fn set_inputs(&mut self, inputs: &[Ramp]) {
        let mut x = Inputs::default();
        for (k, r) in inputs.iter().enumerate() {
            match k {
                0..4 => x.road[k] = *r,
                _ => x.f_act[k - 4] = *r,
            }
        }
        Sim::set_inputs(self, x);
    }

    fn advance(&mut self, t_end: f64) -> Result<(), SimError> {
        Sim::advance(self, t_end)
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot::of(self)
    }

    fn refresh_snapshot(&self, s: &mut Snapshot) {
        s.refresh(self);
    }

    fn snapshot_is_finite(s: &Snapshot) -> bool {
        s.is_finite()
    }

    /// The state and the statistics: what the outputs are computed from.
    fn is_finite(&self) -> bool {
        Sim::is_finite(self)
    }

    /// Positions and velocities: the state derivative (Eq. 5-7).
    fn output_derivative(s: &Snapshot, vr: usize) -> Option<f64> {
        let name = VARS.get(vr)?.name;
        let i = STATE_NAMES.iter().position(|&n| n == name)?;
        Some(s.derived().dx[i])
    }

    /// The tolerance is not a table parameter, so it is saved here.
    fn save(&self, w: &mut Writer) {
        w.f64(self.cfg.tolerance);
        Sim::save(self, w);
    }

    fn load(mut cfg: Config, r: &mut Reader) -> Result<Sim, BlobError> {
        cfg.tolerance = r.f64()?;
        Sim::load(cfg, r)
    }

    fn summary(&self) -> Option<String> {
        let c = self.counters();
        if let Some(m) = self.exchange() {
            return Some(format!(
                "model exchange: {} points handed over, {} derivative evaluations, {} events",
                c.accepted,
                c.nfev,
                m.events()
            ));
        }
        Some(format!(
            "solver statistics: {} accepted steps, {} rejected steps, {} right-hand-side evaluations",
            c.accepted, c.rejected, c.nfev
        ))
    }
}

/// Model Exchange (SPEC 2.1, MODEL.md §13): the run of `sim/exchange.rs`.
/// Every call but the start is a no-op on a co-simulation run, which the
/// glue never makes.
impl Exchange for Sim {
    const N_STATES: usize = N_STATES;
    const N_INDICATORS: usize = N_INDICATORS;

    fn start_exchange(&mut self, t0: f64) -> Result<(), ParamError> {
        check_ranges(&self.cfg)?;
        Sim::start_exchange(self, t0)
    }

    fn set_time(&mut self, t: f64) {
        if let Some(m) = self.exchange_mut() {
            m.set_time(t);
        }
    }

    fn set_states(&mut self, x: &[f64]) {
        if let Some(m) = self.exchange_mut() {
            m.set_states(x);
        }
    }

    fn states(&self, x: &mut [f64]) {
        if let Some(m) = self.exchange() {
            x.copy_from_slice(m.states());
        }
    }

    fn nominals(&self, x: &mut [f64]) {
        x.copy_from_slice(&crate::sim::ExchangeRun::nominals());
    }

    fn derivatives(&self, dx: &mut [f64]) {
        if let Some(m) = self.exchange() {
            dx.copy_from_slice(&m.derivatives());
        }
    }

    fn event_indicators(&self, z: &mut [f64]) {
        if let Some(m) = self.exchange() {
            z.copy_from_slice(&m.event_indicators());
        }
    }

    fn update_discrete_states(&mut self) -> EventUpdate {
        let Some(m) = self.exchange_mut() else {
            return EventUpdate::default();
        };
        EventUpdate {
            next_time: m.update().next_time,
            terminate: false,
        }
    }

    fn completed_step(&mut self) {
        if let Some(m) = self.exchange_mut() {
            m.completed_step();
        }
    }
}

fmi_export::export_fmi2_me!(Sim);
fmi_export::export_fmi3!(Sim);
