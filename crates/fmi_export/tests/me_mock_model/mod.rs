//! The mock model of `me_mock.rs` and a small master for it: x' = -k x + u
//! with a time event at t = 1 s (x doubles) and an event indicator x - 1/2,
//! and the calls of the generic C functions of `ffi` and `ffi::me`.
#![allow(dead_code)]

use fmi_export::blob::{BlobError, Reader, Writer};
use fmi_export::ffi::{self, me, Component, FmuState};
use fmi_export::log::CallbackFunctions;
use fmi_export::{EventUpdate, Exchange, Interface, Model, ParamError, Ramp, Var};
use model_description::{DefaultExperiment, Fmu, Unit};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::{LazyLock, Mutex, OnceLock};

pub const OK: c_int = 0;
pub const DISCARD: c_int = 2;
pub const ERROR: c_int = 3;

#[derive(Debug, Clone, Default)]
pub struct Cfg {
    x0: f64,
    k: f64,
}

#[derive(Debug, Clone, Copy, Default)]
pub struct Snap {
    x: f64,
    dx: f64,
}

#[derive(Debug, Clone)]
pub struct Mock {
    cfg: Cfg,
    started: bool,
    t: f64,
    x: f64,
    u: f64,
    /// the time event ahead, if not yet passed
    event_at: Option<f64>,
    completed: u64,
}

pub type Row = Var<Cfg, Snap>;

pub static VARS: LazyLock<Vec<Row>> = LazyLock::new(|| {
    vec![
        Var::time(),
        Var::param("x0", "", None, None, "start", |c| c.x0, |c, v| c.x0 = v),
        Var::param("k", "", Some(0.0), None, "rate", |c| c.k, |c, v| c.k = v),
        Var::input("u", "", 0, "input"),
        Var::state("x", "", "the state", |s| s.x),
        Var::derivative("der_x", "x", "", "its derivative", |s| s.dx),
        Var::output("y", "", "2 x", |s| 2.0 * s.x),
        Var::indicator("z", "", "x - 0.5: an event where x crosses 0.5", |s| {
            s.x - 0.5
        }),
    ]
});

pub fn md() -> Fmu {
    fmi_export::describe_exchange::<Mock>(
        "Mock",
        "x' = -k x + u",
        vec![Unit::si("s", 0, 0, 1, 0)],
        DefaultExperiment {
            start_time: 0.0,
            stop_time: 2.0,
            tolerance: 1e-6,
            step_size: 1e-3,
        },
    )
}

impl Model for Mock {
    type Config = Cfg;
    type Snapshot = Snap;
    type Error = String;
    const NAME: &'static str = "Mock";
    fn vars() -> &'static [Row] {
        &VARS
    }
    fn interface() -> &'static Interface {
        static I: OnceLock<Interface> = OnceLock::new();
        I.get_or_init(|| Interface::new(md().guid()))
    }
    fn new(cfg: Cfg) -> Mock {
        Mock {
            cfg,
            started: false,
            t: 0.0,
            x: 0.0,
            u: 0.0,
            event_at: None,
            completed: 0,
        }
    }
    fn config(&self) -> &Cfg {
        &self.cfg
    }
    fn config_mut(&mut self) -> &mut Cfg {
        &mut self.cfg
    }
    fn start(&mut self, t0: f64) -> Result<(), ParamError> {
        if self.cfg.x0 > 100.0 {
            return Err(ParamError {
                name: "x0",
                value: self.cfg.x0,
                rule: "must be <= 100".into(),
            });
        }
        self.started = true;
        self.t = t0;
        self.x = self.cfg.x0;
        self.event_at = (t0 < 1.0).then_some(1.0);
        Ok(())
    }
    fn is_started(&self) -> bool {
        self.started
    }
    fn t(&self) -> f64 {
        self.t
    }
    fn set_inputs(&mut self, inputs: &[Ramp]) {
        assert!(
            inputs.iter().all(|r| r.slope == 0.0),
            "ME inputs have no slope"
        );
        self.u = inputs[0].value;
    }
    fn advance(&mut self, t_end: f64) -> Result<(), String> {
        self.t = t_end;
        Ok(())
    }
    fn snapshot(&self) -> Snap {
        Snap {
            x: self.x,
            dx: -self.cfg.k * self.x + self.u,
        }
    }
    fn snapshot_is_finite(s: &Snap) -> bool {
        s.x.is_finite() && s.dx.is_finite()
    }
    fn output_derivative(_: &Snap, _: usize) -> Option<f64> {
        None
    }
    fn save(&self, w: &mut Writer) {
        w.bool(self.started);
        w.f64s(&[self.t, self.x, self.u, self.event_at.unwrap_or(-1.0)]);
    }
    fn load(cfg: Cfg, r: &mut Reader) -> Result<Mock, BlobError> {
        let started = r.bool()?;
        let [t, x, u, e] = r.f64s::<4>()?;
        Ok(Mock {
            started,
            t,
            x,
            u,
            event_at: (e >= 0.0).then_some(e),
            ..Mock::new(cfg)
        })
    }
}

impl Exchange for Mock {
    const N_STATES: usize = 1;
    const N_INDICATORS: usize = 1;
    fn start_exchange(&mut self, t0: f64) -> Result<(), ParamError> {
        self.start(t0)
    }
    fn set_time(&mut self, t: f64) {
        self.t = t;
    }
    fn set_states(&mut self, x: &[f64]) {
        self.x = x[0];
    }
    fn states(&self, x: &mut [f64]) {
        x[0] = self.x;
    }
    fn nominals(&self, x: &mut [f64]) {
        x[0] = 1.0;
    }
    fn derivatives(&self, dx: &mut [f64]) {
        dx[0] = self.snapshot().dx;
    }
    fn event_indicators(&self, z: &mut [f64]) {
        z[0] = self.x - 0.5;
    }
    fn update_discrete_states(&mut self) -> EventUpdate {
        let mut up = EventUpdate::default();
        if self.event_at.is_some_and(|e| self.t >= e) {
            self.x *= 2.0;
            self.event_at = None;
        }
        up.next_time = self.event_at;
        up
    }
    fn completed_step(&mut self) {
        self.completed += 1;
    }
}

// ------------------------------------------------------------------ a master

/// (instance name, message) of every message of every instance.
pub static LOG: Mutex<Vec<(String, String)>> = Mutex::new(Vec::new());

pub type FixedLogger = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const c_char,
);

/// Receives the glue's "%s" messages (the glue always passes exactly one
/// string argument, which the x86_64 and AArch64 Linux ABIs pass like a
/// fixed argument; the tests of the workspace rely on the same).
pub unsafe extern "C" fn record(
    _env: *mut c_void,
    name: *const c_char,
    _status: c_int,
    _category: *const c_char,
    format: *const c_char,
    arg: *const c_char,
) {
    // SAFETY: the glue passes NUL-terminated strings valid for this call.
    let (n, f, m) = unsafe {
        (
            CStr::from_ptr(name),
            CStr::from_ptr(format),
            CStr::from_ptr(arg),
        )
    };
    assert_eq!(f.to_bytes(), b"%s");
    let n = n.to_string_lossy().into_owned();
    LOG.lock()
        .unwrap()
        .push((n, m.to_string_lossy().into_owned()));
}

pub fn callbacks() -> CallbackFunctions {
    let mut cb = CallbackFunctions::none();
    // SAFETY: see `record`; both are extern "C" function pointers.
    cb.logger =
        Some(unsafe { std::mem::transmute::<FixedLogger, fmi_export::log::LoggerFn>(record) });
    cb
}

/// The last message of instance `inst` that starts with `func` (the tests
/// run in parallel and share the log; each names its instances).
pub fn last(inst: &str, func: &str) -> String {
    LOG.lock()
        .unwrap()
        .iter()
        .rev()
        .find(|(n, m)| n == inst && m.starts_with(&format!("{func}:")))
        .map(|(_, m)| m.clone())
        .unwrap_or_default()
}

pub struct Inst(pub Component, pub String);

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: a live instance of Mock, freed once.
        unsafe { ffi::free_instance::<Mock>(self.0) }
    }
}

pub fn instantiate(name: &str, fmu_type: c_int) -> Option<Inst> {
    let guid = CString::new(Mock::interface().guid()).unwrap();
    let c_name = CString::new(name).unwrap();
    let cb = callbacks();
    // SAFETY: valid strings and callbacks for the duration of the call.
    let c = unsafe {
        me::instantiate::<Mock>(
            c_name.as_ptr(),
            fmu_type,
            guid.as_ptr(),
            c"file:///".as_ptr(),
            &cb,
            0,
            0,
        )
    };
    (!c.is_null()).then_some(Inst(c, name.to_string()))
}

// All calls below pass live instances and arrays of the stated lengths.
impl Inst {
    pub fn logged(&self, func: &str) -> String {
        last(&self.1, func)
    }
    pub fn setup(&self) -> c_int {
        unsafe { ffi::setup_experiment::<Mock>(self.0, 0, 0.0, 0.0, 0, 0.0) }
    }
    pub fn enter_init(&self) -> c_int {
        unsafe { ffi::enter_initialization_mode::<Mock>(self.0) }
    }
    pub fn exit_init(&self) -> c_int {
        unsafe { ffi::exit_initialization_mode::<Mock>(self.0) }
    }
    pub fn set_real(&self, vr: u32, v: f64) -> c_int {
        unsafe { ffi::set_real::<Mock>(self.0, &vr, 1, &v) }
    }
    pub fn get_real(&self, vr: u32) -> (c_int, f64) {
        let mut v = f64::NAN;
        (unsafe { ffi::get_real::<Mock>(self.0, &vr, 1, &mut v) }, v)
    }
    pub fn new_discrete_states(&self) -> (c_int, me::EventInfoC) {
        let mut e = me::EventInfoC::default();
        (
            unsafe { me::new_discrete_states::<Mock>(self.0, &mut e) },
            e,
        )
    }
    pub fn enter_ct(&self) -> c_int {
        unsafe { me::enter_continuous_time_mode::<Mock>(self.0) }
    }
    pub fn enter_event(&self) -> c_int {
        unsafe { me::enter_event_mode::<Mock>(self.0) }
    }
    pub fn set_time(&self, t: f64) -> c_int {
        unsafe { me::set_time::<Mock>(self.0, t) }
    }
    pub fn set_x(&self, x: &[f64]) -> c_int {
        unsafe { me::set_continuous_states::<Mock>(self.0, x.as_ptr(), x.len()) }
    }
    pub fn x(&self) -> (c_int, f64) {
        let mut x = f64::NAN;
        (
            unsafe { me::get_continuous_states::<Mock>(self.0, &mut x, 1) },
            x,
        )
    }
    pub fn dx(&self) -> (c_int, f64) {
        let mut x = f64::NAN;
        (unsafe { me::get_derivatives::<Mock>(self.0, &mut x, 1) }, x)
    }
    pub fn z(&self) -> (c_int, f64) {
        let mut x = f64::NAN;
        (
            unsafe { me::get_event_indicators::<Mock>(self.0, &mut x, 1) },
            x,
        )
    }
    pub fn nominal(&self) -> (c_int, f64) {
        let mut x = f64::NAN;
        (
            unsafe { me::get_nominals_of_continuous_states::<Mock>(self.0, &mut x, 1) },
            x,
        )
    }
    pub fn completed(&self) -> (c_int, c_int, c_int) {
        let (mut e, mut t) = (-1, -1);
        let s = unsafe { me::completed_integrator_step::<Mock>(self.0, 1, &mut e, &mut t) };
        (s, e, t)
    }
    pub fn terminate(&self) -> c_int {
        unsafe { ffi::terminate::<Mock>(self.0) }
    }
    pub fn do_step(&self) -> c_int {
        unsafe { ffi::do_step::<Mock>(self.0, 0.0, 0.1, 1) }
    }
    pub fn get_state(&self, s: &mut FmuState) -> c_int {
        unsafe { ffi::get_fmu_state::<Mock>(self.0, s) }
    }
    pub fn set_state(&self, s: FmuState) -> c_int {
        unsafe { ffi::set_fmu_state::<Mock>(self.0, s) }
    }
    pub fn serialize(&self, s: FmuState) -> Vec<u8> {
        let mut n = 0;
        assert_eq!(
            unsafe { ffi::serialized_fmu_state_size::<Mock>(self.0, s, &mut n) },
            OK
        );
        let mut b = vec![0u8; n];
        let st = unsafe {
            ffi::serialize_fmu_state::<Mock>(self.0, s, b.as_mut_ptr() as *mut c_char, n)
        };
        assert_eq!(st, OK);
        b
    }
    pub fn deserialize(&self, b: &[u8], s: &mut FmuState) -> c_int {
        unsafe {
            ffi::deserialize_fmu_state::<Mock>(self.0, b.as_ptr() as *const c_char, b.len(), s)
        }
    }
    /// Instantiated → EventMode (fmi2ExitInitializationMode).
    pub fn init(&self) {
        assert_eq!(self.setup(), OK);
        assert_eq!(self.enter_init(), OK);
        assert_eq!(self.exit_init(), OK);
    }
}
