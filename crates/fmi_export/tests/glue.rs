//! The glue on its own, with a model that is not a car: an oscillator
//! x'' = -w^2 x + u, integrated exactly between communication points for a
//! constant input (so every expected value is a closed form).
//! Checks the parts of [`Instance`] that do not depend on the model: the
//! state machine, all-or-nothing and range-checked sets, input ramps and
//! their derivatives, output derivatives, the communication-point rules,
//! FMU-state copies and the serialized format.

use fmi_export::blob::{BlobError, Reader, Writer};
use fmi_export::instance::{Core, FmiError, Instance, Kind, Phase};
use fmi_export::log::{CallbackFunctions, Logger};
use fmi_export::{real_param, Interface, Model, ParamError, Ramp, Var, VarType};
use std::sync::LazyLock;

#[derive(Debug, Clone, Default, PartialEq)]
struct Cfg {
    w: f64,
    x0: f64,
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Snap {
    x: f64,
    v: f64,
    u: f64,
    /// 2 pi / w, taken at the start
    period: f64,
}

/// x'' = -w^2 x + u, u held per step: x(t) = u/w^2 + A cos(w t) + B sin(w t).
#[derive(Debug, Clone)]
struct Osc {
    cfg: Cfg,
    started: bool,
    t: f64,
    x: f64,
    v: f64,
    u: Ramp,
    /// how often the glue has handed the inputs over
    handed: u32,
}

static VARS: LazyLock<Vec<Var<Cfg, Snap>>> = LazyLock::new(|| {
    vec![
        Var::time(),
        real_param!(
            Cfg,
            "w",
            "1/s",
            Some(0.0),
            Some(100.0),
            "angular frequency",
            w
        ),
        real_param!(Cfg, "x0", "m", None, None, "initial position", x0),
        Var::input("u", "m/s2", 0, "acceleration input"),
        Var::output("x", "m", "position", |s: &Snap| s.x),
        Var::output("v", "m/s", "velocity", |s: &Snap| s.v),
        Var::output("u_applied", "m/s2", "input seen", |s: &Snap| s.u),
        Var::calculated_at_start("period", "s", "2 pi / w, taken at the start", |s: &Snap| {
            s.period
        }),
    ]
});

impl Model for Osc {
    type Config = Cfg;
    type Snapshot = Snap;
    type Error = std::convert::Infallible;
    const NAME: &'static str = "Osc";

    fn vars() -> &'static [Var<Cfg, Snap>] {
        &VARS
    }
    fn interface() -> &'static Interface {
        static INTERFACE: LazyLock<Interface> =
            LazyLock::new(|| Interface::new("{00000000-0000-0000-0000-00000000feed}".into()));
        &INTERFACE
    }
    fn new(cfg: Cfg) -> Osc {
        Osc {
            cfg,
            started: false,
            t: 0.0,
            x: 0.0,
            v: 0.0,
            u: Ramp::default(),
            handed: 0,
        }
    }
    fn config(&self) -> &Cfg {
        &self.cfg
    }
    fn config_mut(&mut self) -> &mut Cfg {
        &mut self.cfg
    }
    fn start(&mut self, t0: f64) -> Result<(), ParamError> {
        if self.cfg.w <= 0.0 {
            return Err(ParamError {
                name: "w",
                value: self.cfg.w,
                rule: "must be > 0".into(),
            });
        }
        self.started = true;
        self.t = t0;
        self.x = self.cfg.x0;
        self.v = 0.0;
        Ok(())
    }
    fn start_warning(&self) -> Option<String> {
        (self.cfg.w > 50.0).then(|| format!("w = {} is fast", self.cfg.w))
    }
    fn is_started(&self) -> bool {
        self.started
    }
    fn t(&self) -> f64 {
        self.t
    }
    fn set_inputs(&mut self, inputs: &[Ramp]) {
        self.u = inputs[0];
        self.handed += 1;
    }
    fn advance(&mut self, t_end: f64) -> Result<(), Self::Error> {
        // exact for a constant input over the step (the ramp's value at its start)
        let (w, u, h) = (self.cfg.w, self.u.at(self.t), t_end - self.t);
        let c = u / (w * w);
        let (a, b) = (self.x - c, self.v / w);
        let (s, co) = (w * h).sin_cos();
        self.x = c + a * co + b * s;
        self.v = w * (-a * s + b * co);
        self.t = t_end;
        Ok(())
    }
    fn snapshot(&self) -> Snap {
        Snap {
            x: self.x,
            v: self.v,
            u: self.u.at(self.t),
            period: if self.started {
                std::f64::consts::TAU / self.cfg.w
            } else {
                0.0
            },
        }
    }
    fn snapshot_is_finite(s: &Snap) -> bool {
        s.x.is_finite() && s.v.is_finite()
    }
    fn output_derivative(s: &Snap, vr: usize) -> Option<f64> {
        match VARS[vr].name {
            "x" => Some(s.v),
            _ => None,
        }
    }
    fn save(&self, w: &mut Writer) {
        w.bool(self.started);
        w.f64s(&[self.t, self.x, self.v]);
    }
    fn load(cfg: Cfg, r: &mut Reader) -> Result<Osc, BlobError> {
        let started = r.bool()?;
        let [t, x, v] = r.f64s()?;
        Ok(Osc {
            cfg,
            started,
            t,
            x,
            v,
            u: Ramp::default(),
            handed: 0,
        })
    }
}

fn vr(name: &str) -> u32 {
    fmi_export::vars::vr_of(&VARS, name).unwrap()
}

fn instance() -> Instance<Osc> {
    let silent = CallbackFunctions::none();
    Instance::new(Logger::new(silent, "osc", false))
}

fn started(w: f64, x0: f64) -> Instance<Osc> {
    let mut i = instance();
    i.setup_experiment(None, 0.0, Some(10.0)).unwrap();
    i.set_values(VarType::Real, &[vr("w"), vr("x0")], &[w, x0])
        .unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

fn get(i: &mut Instance<Osc>, name: &str) -> f64 {
    let mut out = [0.0];
    i.get_values(VarType::Real, &[vr(name)], &mut out).unwrap();
    out[0]
}

#[test]
fn free_oscillation_is_the_closed_form() {
    let (w, x0) = (3.0, 0.2);
    let mut i = started(w, x0);
    let h = 0.01;
    for k in 0..500 {
        i.do_step(k as f64 * h, h).unwrap();
    }
    let t = 500.0 * h;
    assert!((get(&mut i, "time") - t).abs() < 1e-12);
    assert!((get(&mut i, "x") - x0 * (w * t).cos()).abs() < 1e-12);
    assert!((get(&mut i, "v") + x0 * w * (w * t).sin()).abs() < 1e-12);
}

#[test]
fn sets_are_all_or_nothing_and_range_checked() {
    let mut i = instance();
    let before = get_param(&mut i, "x0");
    // the second value is out of range: neither is applied
    let e = i
        .set_values(VarType::Real, &[vr("x0"), vr("w")], &[0.7, 500.0])
        .unwrap_err();
    assert!(matches!(e, FmiError::BadValue { name: "w", .. }), "{e}");
    assert_eq!(get_param(&mut i, "x0"), before);
    let e = i.set_values(VarType::Real, &[vr("x")], &[1.0]).unwrap_err();
    assert!(e.to_string().contains("output"), "{e}");
    let e = i
        .set_values(VarType::Integer, &[vr("w")], &[1.0])
        .unwrap_err();
    assert!(matches!(e, FmiError::WrongType { name: "w", .. }), "{e}");
    let e = i.set_values(VarType::Real, &[99], &[1.0]).unwrap_err();
    assert_eq!(e, FmiError::UnknownVr { vr: 99 });
    // the model's own rule at ExitInitializationMode, by name
    i.enter_initialization_mode().unwrap();
    let e = i.exit_initialization_mode().unwrap_err();
    assert!(matches!(e, FmiError::BadValue { name: "w", .. }), "{e}");
}

fn get_param(i: &mut Instance<Osc>, name: &str) -> f64 {
    // parameters are readable from initialization mode on; read the config directly before
    match VARS[vr(name) as usize].access {
        fmi_export::Access::Param { get, .. } => get(i.core.model.config()),
        _ => unreachable!(),
    }
}

#[test]
fn fixed_parameters_are_refused_after_initialization() {
    let mut i = started(2.0, 0.1);
    let e = i.set_values(VarType::Real, &[vr("w")], &[1.0]).unwrap_err();
    assert!(e.to_string().contains("StepComplete"), "{e}");
    assert_eq!(get(&mut i, "w"), 2.0);
}

#[test]
fn input_ramps_extrapolate_from_the_point_they_were_set() {
    let mut i = started(1.0, 0.0);
    i.do_step(0.0, 0.5).unwrap();
    i.set_values(VarType::Real, &[vr("u")], &[2.0]).unwrap();
    i.set_input_derivatives(&[vr("u")], &[1], &[4.0]).unwrap();
    // at the communication point the ramp reads its value; after a step, value + slope h
    assert_eq!(get(&mut i, "u"), 2.0);
    i.do_step(0.5, 0.25).unwrap();
    assert!((get(&mut i, "u") - 3.0).abs() < 1e-15);
    assert!((get(&mut i, "u_applied") - 3.0).abs() < 1e-15);
    let e = i
        .set_input_derivatives(&[vr("u")], &[2], &[1.0])
        .unwrap_err();
    assert!(e.to_string().contains("order"), "{e}");
    let e = i
        .set_input_derivatives(&[vr("x")], &[1], &[1.0])
        .unwrap_err();
    assert!(e.to_string().contains("inputs"), "{e}");
}

/// An input set once drives every later step (the closed form of a
/// constant forcing), and the model is handed the inputs only at the first
/// doStep after a set, not at every doStep.
#[test]
fn an_input_holds_until_the_next_set() {
    let (w, u) = (2.0, 0.8);
    let mut i = started(w, 0.0);
    assert_eq!(i.core.model.handed, 1, "at exit initialization");
    i.set_values(VarType::Real, &[vr("u")], &[u]).unwrap();
    let h = 0.01;
    for k in 0..300 {
        i.do_step(k as f64 * h, h).unwrap();
    }
    assert_eq!(i.core.model.handed, 2, "once after the set");
    let t = 300.0 * h;
    let c = u / (w * w);
    assert!((get(&mut i, "x") - c * (1.0 - (w * t).cos())).abs() < 1e-12);
    assert_eq!(get(&mut i, "u_applied"), u);
    i.set_values(VarType::Real, &[vr("u")], &[u]).unwrap();
    i.do_step(t, h).unwrap();
    assert_eq!(i.core.model.handed, 3, "again after another set");
}

#[test]
fn output_derivatives_where_the_model_knows_them() {
    let mut i = started(3.0, 0.2);
    i.do_step(0.0, 0.3).unwrap();
    let mut d = [0.0];
    i.get_output_derivatives(&[vr("x")], &[1], &mut d).unwrap();
    assert_eq!(d[0], get(&mut i, "v"));
    let e = i
        .get_output_derivatives(&[vr("v")], &[1], &mut d)
        .unwrap_err();
    assert!(e.to_string().contains("not known"), "{e}");
    let e = i
        .get_output_derivatives(&[vr("w")], &[1], &mut d)
        .unwrap_err();
    assert!(e.to_string().contains("not an output"), "{e}");
}

#[test]
fn communication_points_must_follow_on() {
    let mut i = started(1.0, 0.1);
    i.do_step(0.0, 0.1).unwrap();
    let e = i.do_step(0.3, 0.1).unwrap_err();
    assert!(e.to_string().contains("currentCommunicationPoint"), "{e}");
    for h in [0.0, -0.1, f64::NAN] {
        assert!(i.do_step(0.1, h).is_err(), "h = {h}");
    }
    // past the stop time (10 s)
    let e = i.do_step(0.1, 20.0).unwrap_err();
    assert!(e.to_string().contains("stop time"), "{e}");
    // none of the refused calls moved the instance
    assert!((get(&mut i, "time") - 0.1).abs() < 1e-15);
    assert_eq!(i.core.mode, Phase::StepComplete);
}

#[test]
fn fmu_state_copies_and_blobs_repeat_the_run_bit_for_bit() {
    let mut i = started(2.5, 0.3);
    i.do_step(0.0, 0.4).unwrap();
    i.set_values(VarType::Real, &[vr("u")], &[0.5]).unwrap();
    let copy: Core<Osc> = i.core.clone();
    let blob = i.core.serialize(7, Kind::CoSimulation);
    let run = |i: &mut Instance<Osc>| {
        let mut xs = vec![];
        for k in 0..50 {
            i.do_step(0.4 + k as f64 * 0.01, 0.01).unwrap();
            xs.push(get(i, "x").to_bits());
        }
        xs
    };
    let first = run(&mut i);
    i.core = copy;
    assert_eq!(run(&mut i), first, "restored copy");
    i.core = Core::deserialize(&blob, 7).unwrap().0;
    assert_eq!(run(&mut i), first, "deserialized blob");
    // another interface tag, a flipped bit, a cut: refused with the reason
    assert_eq!(
        Core::<Osc>::deserialize(&blob, 8).err(),
        Some(BlobError::Foreign)
    );
    let mut bad = blob.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 1;
    assert_eq!(
        Core::<Osc>::deserialize(&bad, 7).err(),
        Some(BlobError::Checksum)
    );
    assert!(Core::<Osc>::deserialize(&blob[..blob.len() - 3], 7).is_err());
    // a forged parameter outside its declared range is refused
    let mut forged = i.core.clone();
    forged.model.config_mut().w = 1e6;
    let e = Core::<Osc>::deserialize(&forged.serialize(7, Kind::CoSimulation), 7).err();
    assert!(matches!(e, Some(BlobError::Invalid(_))), "{e:?}");
}

#[test]
fn reset_returns_to_the_start_values() {
    let mut i = started(2.0, 0.4);
    i.do_step(0.0, 1.0).unwrap();
    i.reset();
    assert_eq!(i.core.mode, Phase::Instantiated);
    assert_eq!(i.core.model.config(), &Cfg::default());
    assert!(!i.core.model.is_started());
}

/// A calculated parameter computed at the start reads the start's value,
/// in initialization mode already, and cannot be set; a model's start
/// warning is handed back by ExitInitializationMode, an ordinary start
/// hands back none.
#[test]
fn calculated_at_start_and_start_warnings() {
    let mut i = instance();
    i.set_values(VarType::Real, &[vr("w")], &[60.0]).unwrap();
    i.enter_initialization_mode().unwrap();
    assert_eq!(get(&mut i, "period"), std::f64::consts::TAU / 60.0);
    let e = i
        .set_values(VarType::Real, &[vr("period")], &[1.0])
        .unwrap_err();
    assert!(e.to_string().contains("calculated parameter"), "{e}");
    let warning = i.exit_initialization_mode().unwrap();
    assert_eq!(warning.as_deref(), Some("w = 60 is fast"));
    assert_eq!(get(&mut i, "period"), std::f64::consts::TAU / 60.0);
    let mut i = instance();
    i.set_values(VarType::Real, &[vr("w")], &[2.0]).unwrap();
    i.enter_initialization_mode().unwrap();
    assert_eq!(i.exit_initialization_mode().unwrap(), None);
    assert_eq!(get(&mut i, "period"), std::f64::consts::PI);
}
