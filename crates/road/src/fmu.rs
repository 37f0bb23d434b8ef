//! The Road FMU's face to the FMI glue ([`fmi_export`]): its variable
//! table (value reference = row index; it also writes modelDescription.xml)
//! and the [`Model`] adapter. The road itself ([`crate::Road`]) knows
//! nothing of FMI; the cdylib crate `road_fmu` exports this model.
//!
//! The road has no inputs and no solver: a doStep moves the time, and the
//! outputs are the heights under the four wheels at the communication point
//! (right-continuous at square-wave edges), with their time derivatives
//! through fmi2GetRealOutputDerivatives, so that a master can hand FullCar
//! ramps (fmi2SetRealInputDerivatives) instead of steps.
//!
//! As Model Exchange the road has no continuous states and no event
//! indicators: the master sets the time, and the square wave's edges are
//! time events (nextEventTime, exact), so that a master integrating a car
//! on this road stops on them. The bump and the random road are smooth
//! and need none.

use crate::{BumpSide, Kind, Road, RoadParams, MAX_HARMONICS};
use fmi_export::blob::{BlobError, Reader, Writer};
use fmi_export::{
    int_param, real_param, EventUpdate, Exchange, Interface, Model, ParamError, Var, VarType,
};
use model_description::{DefaultExperiment, Fmu, Unit};
use std::sync::{LazyLock, OnceLock};

/// What the outputs read.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Snapshot {
    /// heights fl, fr, rl, rr \[m\]
    pub z: [f64; 4],
    /// their time derivatives \[m/s\]
    pub dz: [f64; 4],
    /// distance travelled by the front axle, v t \[m\]
    pub x_front: f64,
    /// its derivative, the speed v \[m/s\]
    pub v: f64,
}

type Row = Var<RoadParams, Snapshot>;

macro_rules! param {
    ($($t:tt)+) => { real_param!(RoadParams, $($t)+) };
}

/// An Integer row for an enumeration field, through its index.
fn enumeration(
    name: &'static str,
    n: u32,
    description: &'static str,
    get: fn(&RoadParams) -> f64,
    set: fn(&mut RoadParams, f64),
) -> Row {
    Var {
        ty: VarType::Integer,
        ..Var::param(
            name,
            "",
            Some(0.0),
            Some(f64::from(n - 1)),
            description,
            get,
            set,
        )
    }
}

const KINDS: [Kind; 3] = [Kind::SquareWave, Kind::Bump, Kind::Iso8608];
const SIDES: [BumpSide; 3] = [BumpSide::Both, BumpSide::Left, BumpSide::Right];

const POS: Option<f64> = Some(0.0);

/// Output row names of the heights, in corner order.
const Z_NAMES: [&str; 4] = ["z_fl", "z_fr", "z_rl", "z_rr"];

/// The table. Its order is the value-reference order.
pub static VARS: LazyLock<Vec<Row>> = LazyLock::new(|| {
    vec![
        Var::time(),
        enumeration(
            "road_kind",
            3,
            "Profile: 0 = square wave of paper Eq. 10 (in time), 1 = 1-cos bump, 2 = ISO 8608 random road (in distance)",
            |c| KINDS.iter().position(|&k| k == c.kind).unwrap_or(0) as f64,
            |c, v| c.kind = KINDS[v as usize],
        ),
        param!("road_h", "m", Some(-1.0), Some(1.0), "Square-wave amplitude h, Eq. 10", h),
        param!("road_f", "Hz", POS, Some(1000.0), "Square-wave frequency f, Eq. 10; > 0", f),
        param!("road_alpha", "deg", Some(-360.0), Some(360.0), "Square-wave phase alpha of the right wheels, Eq. 10", alpha_deg),
        param!("road_beta", "deg", Some(-360.0), Some(360.0), "Square-wave phase beta of the rear wheels, Eq. 10", beta_deg),
        param!("bump_height", "m", Some(-1.0), Some(1.0), "Bump height H (negative: a pothole)", bump_height),
        param!("bump_length", "m", POS, Some(1000.0), "Bump length L along the road; > 0", bump_length),
        param!("bump_x0", "m", POS, None, "Distance of the bump's start from the front axle's start position; >= 0", bump_x0),
        enumeration(
            "bump_side",
            3,
            "Tracks with the bump: 0 = both, 1 = left, 2 = right",
            |c| SIDES.iter().position(|&s| s == c.bump_side).unwrap_or(0) as f64,
            |c, v| c.bump_side = SIDES[v as usize],
        ),
        int_param!(RoadParams, "iso_class", 0.0, 7.0, "ISO 8608 road class: 0 = A (very good) ... 7 = H (very poor)", iso_class),
        int_param!(RoadParams, "seed", 0.0, f64::from(i32::MAX), "Seed of the random phases (same seed, same road)", seed),
        param!("n_min", "1/m", POS, None, "Lowest spatial frequency of the random road [cycles/m]; > 0", n_min),
        param!("n_max", "1/m", POS, None, "Highest spatial frequency of the random road [cycles/m]; > n_min", n_max),
        int_param!(RoadParams, "harmonics", 1.0, f64::from(MAX_HARMONICS), "Number of cosines per track of the random road", harmonics),
        param!("fade_in", "m", POS, None, "Length over which the random road rises smoothly from 0; >= 0", fade_in),
        param!("v", "m/s", POS, Some(1000.0), "Vehicle speed; the rear wheels follow the front ones (a + b)/v later; > 0", v),
        param!("wheelbase", "m", POS, Some(100.0), "Wheelbase a + b (FullCar's default: 1.4 + 1.7 m); > 0", wheelbase),
        param!("track", "m", POS, Some(100.0), "Track width s; the left and right tracks are independent profiles; > 0", track),
        Var::output(Z_NAMES[0], "m", "Road height under the front-left wheel", |o: &Snapshot| o.z[0]),
        Var::output(Z_NAMES[1], "m", "Road height under the front-right wheel", |o: &Snapshot| o.z[1]),
        Var::output(Z_NAMES[2], "m", "Road height under the rear-left wheel", |o: &Snapshot| o.z[2]),
        Var::output(Z_NAMES[3], "m", "Road height under the rear-right wheel", |o: &Snapshot| o.z[3]),
        Var::output("x_front", "m", "Distance travelled by the front axle, v t", |o: &Snapshot| o.x_front),
    ]
});

/// The interface of Road.fmu, generated from [`VARS`].
pub fn model_description() -> Fmu {
    fmi_export::describe_exchange::<RoadFmu>(
        "Road",
        "Road profile under the four wheels of a car: the square wave of paper Eq. 10, \
         a 1-cos bump, or a seeded ISO 8608 random road, with the wheelbase delay",
        vec![
            Unit::si("s", 0, 0, 1, 0),
            Unit::si("Hz", 0, 0, -1, 0),
            Unit::si("m", 0, 1, 0, 0),
            Unit::si("m/s", 0, 1, -1, 0),
            Unit::si("1/m", 0, -1, 0, 0),
            Unit::deg(),
        ],
        DefaultExperiment {
            start_time: 0.0,
            stop_time: 20.0,
            tolerance: 1e-6,
            step_size: 1e-3,
        },
    )
}

/// Value reference of a Road variable by name.
pub fn vr(name: &str) -> Option<u32> {
    fmi_export::vars::vr_of(&VARS, name)
}

/// A Road run: the parameters, the road built from them at start, the time.
#[derive(Debug, Clone)]
pub struct RoadFmu {
    params: RoadParams,
    road: Option<Road>,
    t: f64,
    /// communication steps, or completed integrator steps in Model Exchange
    steps: u64,
    /// started as Model Exchange
    exchange: bool,
}

impl Model for RoadFmu {
    type Config = RoadParams;
    type Snapshot = Snapshot;
    type Error = std::convert::Infallible;
    const NAME: &'static str = "Road";

    fn vars() -> &'static [Row] {
        &VARS
    }

    fn interface() -> &'static Interface {
        static INTERFACE: OnceLock<Interface> = OnceLock::new();
        INTERFACE.get_or_init(|| Interface::new(model_description().guid()))
    }

    fn new(params: RoadParams) -> RoadFmu {
        RoadFmu {
            params,
            road: None,
            t: 0.0,
            steps: 0,
            exchange: false,
        }
    }

    fn config(&self) -> &RoadParams {
        &self.params
    }

    fn config_mut(&mut self) -> &mut RoadParams {
        &mut self.params
    }

    /// Builds the profile (for ISO 8608: draws the phases from the seed).
    fn start(&mut self, t0: f64) -> Result<(), ParamError> {
        let road = Road::new(self.params.clone())?;
        self.road = Some(road);
        self.t = t0;
        self.steps = 0;
        self.exchange = false;
        Ok(())
    }

    fn is_started(&self) -> bool {
        self.road.is_some()
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn set_inputs(&mut self, _inputs: &[fmi_export::Ramp]) {}

    fn advance(&mut self, t_end: f64) -> Result<(), Self::Error> {
        self.t = t_end;
        self.steps += 1;
        Ok(())
    }

    fn snapshot(&self) -> Snapshot {
        match &self.road {
            Some(r) => Snapshot {
                z: r.heights(self.t),
                dz: r.rates(self.t),
                x_front: self.params.v * self.t,
                v: self.params.v,
            },
            None => Snapshot::default(),
        }
    }

    fn snapshot_is_finite(s: &Snapshot) -> bool {
        [s.x_front, s.v]
            .iter()
            .chain(&s.z)
            .chain(&s.dz)
            .all(|v| v.is_finite())
    }

    fn output_derivative(s: &Snapshot, vr: usize) -> Option<f64> {
        let name = VARS.get(vr)?.name;
        match name {
            "x_front" => Some(s.v),
            _ => Z_NAMES.iter().position(|&n| n == name).map(|j| s.dz[j]),
        }
    }

    /// The profile is rebuilt from the parameters on load (deterministic).
    fn save(&self, w: &mut Writer) {
        w.bool(self.road.is_some());
        w.f64(self.t);
        w.u64(self.steps);
        w.bool(self.exchange);
    }

    fn load(params: RoadParams, r: &mut Reader) -> Result<RoadFmu, BlobError> {
        let started = r.bool()?;
        let t = r.f64()?;
        let steps = r.u64()?;
        let exchange = r.bool()?;
        if !t.is_finite() {
            return Err(BlobError::Invalid("time"));
        }
        let road = if started {
            Some(Road::new(params.clone()).map_err(|_| BlobError::Invalid("parameter set"))?)
        } else {
            None
        };
        Ok(RoadFmu {
            params,
            road,
            t,
            steps,
            exchange,
        })
    }

    fn summary(&self) -> Option<String> {
        let what = if self.exchange {
            "completed integrator steps"
        } else {
            "communication steps"
        };
        Some(format!("{} {what}", self.steps))
    }
}

impl RoadFmu {
    /// The first road edge strictly after the current time, if the profile
    /// has edges (the square wave: every corner has one per half period).
    fn next_edge(&self) -> Option<f64> {
        let road = self.road.as_ref()?;
        if road.params().kind != Kind::SquareWave {
            return None;
        }
        let period = 1.0 / self.params.f;
        road.edges_between(self.t, self.t + period)
            .into_iter()
            .map(|e| e.t)
            .find(|&te| te > self.t)
    }
}

impl Exchange for RoadFmu {
    const N_STATES: usize = 0;
    const N_INDICATORS: usize = 0;

    fn start_exchange(&mut self, t0: f64) -> Result<(), ParamError> {
        self.start(t0)?;
        self.exchange = true;
        Ok(())
    }

    fn set_time(&mut self, t: f64) {
        self.t = t;
    }

    fn set_states(&mut self, _x: &[f64]) {}
    fn states(&self, _x: &mut [f64]) {}
    fn nominals(&self, _x: &mut [f64]) {}
    fn derivatives(&self, _dx: &mut [f64]) {}
    fn event_indicators(&self, _z: &mut [f64]) {}

    /// The heights are right-continuous: at an edge they already show the
    /// value after it; the event only schedules the next one.
    fn update_discrete_states(&mut self) -> EventUpdate {
        EventUpdate {
            next_time: self.next_edge(),
            ..EventUpdate::default()
        }
    }

    fn completed_step(&mut self) {
        self.steps += 1;
    }
}
