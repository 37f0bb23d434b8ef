//! A minimal FMI 3.0 master for the ABI tests: all 75 functions of
//! fmi3Functions.h resolved with dlsym from a loaded library (FullCar's, the
//! same one the FMI 2.0 tests load, or Road's), a logMessage callback that
//! records (status, category, message) per instanceEnvironment, and
//! [`Fmu3`], a safe wrapper of one instance of either kind. Every call
//! goes through the C ABI as a C importer makes it; the signatures are the
//! ones of the Reference-FMUs' include/fmi3FunctionTypes.h.

use super::{guid, lib, symbol, Component, FmuState, Status, Vr, ERROR, OK};
use std::ffi::{c_char, c_int, c_void, CString};
use std::sync::OnceLock;

/// fmi3Boolean is C `bool`: one byte, 0 or 1.
pub type Bool = bool;

/// fmi3LogMessageCallback.
pub type LogMessageFn = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);
type Opaque = Option<unsafe extern "C" fn()>;
type Get<T> = unsafe extern "C" fn(Component, *const Vr, usize, *mut T, usize) -> Status;
type Set<T> = unsafe extern "C" fn(Component, *const Vr, usize, *const T, usize) -> Status;
type Plain = unsafe extern "C" fn(Component) -> Status;
type Array = unsafe extern "C" fn(Component, *mut f64, usize) -> Status;
type Deriv = unsafe extern "C" fn(
    Component,
    *const Vr,
    usize,
    *const Vr,
    usize,
    *const f64,
    usize,
    *mut f64,
    usize,
) -> Status;

macro_rules! fmi3_functions {
    ($($name:ident : $ty:ty,)*) => {
        /// Every FMI 3.0 function of a library.
        #[allow(non_snake_case)]
        pub struct Fns3 {
            $(pub $name: $ty,)*
        }

        /// Their C names, in the order of fmi3Functions.h.
        pub const FUNCTION_NAMES_3: &[&str] = &[$(stringify!($name)),*];

        impl Fns3 {
            /// Every symbol of `handle`, or the first one missing.
            pub fn resolve(handle: *mut c_void) -> Result<Fns3, String> {
                Ok(Fns3 {
                    $($name: {
                        let p = symbol(handle, stringify!($name))?;
                        // SAFETY: `p` is the non-NULL address of the exported function of
                        // this name, which fmi3FunctionTypes.h declares with the C type `$ty`.
                        unsafe { std::mem::transmute::<*mut c_void, $ty>(p) }
                    },)*
                })
            }
        }
    };
}

fmi3_functions! {
    fmi3GetVersion: unsafe extern "C" fn() -> *const c_char,
    fmi3SetDebugLogging: unsafe extern "C" fn(Component, Bool, usize, *const *const c_char) -> Status,
    fmi3InstantiateModelExchange: unsafe extern "C" fn(
        *const c_char, *const c_char, *const c_char, Bool, Bool, *mut c_void, Option<LogMessageFn>,
    ) -> Component,
    fmi3InstantiateCoSimulation: unsafe extern "C" fn(
        *const c_char, *const c_char, *const c_char, Bool, Bool, Bool, Bool, *const Vr, usize,
        *mut c_void, Option<LogMessageFn>, Opaque,
    ) -> Component,
    fmi3InstantiateScheduledExecution: unsafe extern "C" fn(
        *const c_char, *const c_char, *const c_char, Bool, Bool, *mut c_void, Option<LogMessageFn>,
        Opaque, Opaque, Opaque,
    ) -> Component,
    fmi3FreeInstance: unsafe extern "C" fn(Component),
    fmi3EnterInitializationMode: unsafe extern "C" fn(Component, Bool, f64, f64, Bool, f64) -> Status,
    fmi3ExitInitializationMode: Plain,
    fmi3EnterEventMode: Plain,
    fmi3Terminate: Plain,
    fmi3Reset: Plain,
    fmi3GetFloat32: Get<f32>,
    fmi3GetFloat64: Get<f64>,
    fmi3GetInt8: Get<i8>,
    fmi3GetUInt8: Get<u8>,
    fmi3GetInt16: Get<i16>,
    fmi3GetUInt16: Get<u16>,
    fmi3GetInt32: Get<i32>,
    fmi3GetUInt32: Get<u32>,
    fmi3GetInt64: Get<i64>,
    fmi3GetUInt64: Get<u64>,
    fmi3GetBoolean: Get<Bool>,
    fmi3GetString: Get<*const c_char>,
    fmi3GetBinary: unsafe extern "C" fn(Component, *const Vr, usize, *mut usize, *mut *const u8, usize) -> Status,
    fmi3GetClock: unsafe extern "C" fn(Component, *const Vr, usize, *mut Bool) -> Status,
    fmi3SetFloat32: Set<f32>,
    fmi3SetFloat64: Set<f64>,
    fmi3SetInt8: Set<i8>,
    fmi3SetUInt8: Set<u8>,
    fmi3SetInt16: Set<i16>,
    fmi3SetUInt16: Set<u16>,
    fmi3SetInt32: Set<i32>,
    fmi3SetUInt32: Set<u32>,
    fmi3SetInt64: Set<i64>,
    fmi3SetUInt64: Set<u64>,
    fmi3SetBoolean: Set<Bool>,
    fmi3SetString: Set<*const c_char>,
    fmi3SetBinary: unsafe extern "C" fn(Component, *const Vr, usize, *const usize, *const *const u8, usize) -> Status,
    fmi3SetClock: unsafe extern "C" fn(Component, *const Vr, usize, *const Bool) -> Status,
    fmi3GetNumberOfVariableDependencies: unsafe extern "C" fn(Component, Vr, *mut usize) -> Status,
    fmi3GetVariableDependencies: unsafe extern "C" fn(
        Component, Vr, *mut usize, *mut Vr, *mut usize, *mut c_int, usize,
    ) -> Status,
    fmi3GetFMUState: unsafe extern "C" fn(Component, *mut FmuState) -> Status,
    fmi3SetFMUState: unsafe extern "C" fn(Component, FmuState) -> Status,
    fmi3FreeFMUState: unsafe extern "C" fn(Component, *mut FmuState) -> Status,
    fmi3SerializedFMUStateSize: unsafe extern "C" fn(Component, FmuState, *mut usize) -> Status,
    fmi3SerializeFMUState: unsafe extern "C" fn(Component, FmuState, *mut u8, usize) -> Status,
    fmi3DeserializeFMUState: unsafe extern "C" fn(Component, *const u8, usize, *mut FmuState) -> Status,
    fmi3GetDirectionalDerivative: Deriv,
    fmi3GetAdjointDerivative: Deriv,
    fmi3EnterConfigurationMode: Plain,
    fmi3ExitConfigurationMode: Plain,
    fmi3GetIntervalDecimal: unsafe extern "C" fn(Component, *const Vr, usize, *mut f64, *mut c_int) -> Status,
    fmi3GetIntervalFraction: unsafe extern "C" fn(Component, *const Vr, usize, *mut u64, *mut u64, *mut c_int) -> Status,
    fmi3GetShiftDecimal: unsafe extern "C" fn(Component, *const Vr, usize, *mut f64) -> Status,
    fmi3GetShiftFraction: unsafe extern "C" fn(Component, *const Vr, usize, *mut u64, *mut u64) -> Status,
    fmi3SetIntervalDecimal: unsafe extern "C" fn(Component, *const Vr, usize, *const f64) -> Status,
    fmi3SetIntervalFraction: unsafe extern "C" fn(Component, *const Vr, usize, *const u64, *const u64) -> Status,
    fmi3SetShiftDecimal: unsafe extern "C" fn(Component, *const Vr, usize, *const f64) -> Status,
    fmi3SetShiftFraction: unsafe extern "C" fn(Component, *const Vr, usize, *const u64, *const u64) -> Status,
    fmi3EvaluateDiscreteStates: Plain,
    fmi3UpdateDiscreteStates: unsafe extern "C" fn(
        Component, *mut Bool, *mut Bool, *mut Bool, *mut Bool, *mut Bool, *mut f64,
    ) -> Status,
    fmi3EnterContinuousTimeMode: Plain,
    fmi3CompletedIntegratorStep: unsafe extern "C" fn(Component, Bool, *mut Bool, *mut Bool) -> Status,
    fmi3SetTime: unsafe extern "C" fn(Component, f64) -> Status,
    fmi3SetContinuousStates: unsafe extern "C" fn(Component, *const f64, usize) -> Status,
    fmi3GetContinuousStateDerivatives: Array,
    fmi3GetEventIndicators: Array,
    fmi3GetContinuousStates: Array,
    fmi3GetNominalsOfContinuousStates: Array,
    fmi3GetNumberOfEventIndicators: unsafe extern "C" fn(Component, *mut usize) -> Status,
    fmi3GetNumberOfContinuousStates: unsafe extern "C" fn(Component, *mut usize) -> Status,
    fmi3EnterStepMode: Plain,
    fmi3GetOutputDerivatives: unsafe extern "C" fn(Component, *const Vr, usize, *const i32, *mut f64, usize) -> Status,
    fmi3DoStep: unsafe extern "C" fn(Component, f64, f64, Bool, *mut Bool, *mut Bool, *mut Bool, *mut f64) -> Status,
    fmi3ActivateModelPartition: unsafe extern "C" fn(Component, Vr, f64) -> Status,
}

/// FullCar's FMI 3.0 functions, from the library the FMI 2.0 tests load.
pub fn fns3() -> &'static Fns3 {
    static FNS: OnceLock<Fns3> = OnceLock::new();
    FNS.get_or_init(|| Fns3::resolve(lib().handle).unwrap_or_else(|e| panic!("{e}")))
}

mod log;
pub use log::*;

// ------------------------------------------------------------------ instantiation

/// What the instantiate functions get; `None` strings are passed as NULL.
pub struct Args3<'a> {
    pub name: Option<&'a str>,
    pub token: Option<String>,
    pub logging_on: bool,
    pub event_mode_used: bool,
    pub required_intermediate: &'a [Vr],
}

impl Default for Args3<'_> {
    fn default() -> Self {
        Args3 {
            name: Some("car3"),
            token: Some(guid()),
            logging_on: false,
            event_mode_used: false,
            required_intermediate: &[],
        }
    }
}

/// Which fmi3Instantiate function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind3 {
    ModelExchange,
    CoSimulation,
}

/// One FMI 3.0 instance of the library of `fns`. Not Send, as FMI requires.
pub struct Fmu3 {
    c: Component,
    pub env: Env3,
    pub kind: Kind3,
    fns: &'static Fns3,
}

fn opt_ptr(s: &Option<CString>) -> *const c_char {
    s.as_ref().map_or(std::ptr::null(), |s| s.as_ptr())
}

/// fmi3InstantiateModelExchange / CoSimulation: the instance, or the messages of the refusal.
pub fn try_instantiate3(fns: &'static Fns3, kind: Kind3, args: Args3) -> Result<Fmu3, Vec<Msg3>> {
    let env = Env3::new();
    let name = args
        .name
        .map(|n| CString::new(n).expect("name without NUL"));
    let token = args
        .token
        .map(|t| CString::new(t).expect("token without NUL"));
    let res = c"file:///tmp/";
    let req = args.required_intermediate;
    // SAFETY: every pointer is NULL or a valid NUL-terminated string / array that outlives
    // the call; the environment stays alive while `env` (moved into the Fmu3) is.
    let c = unsafe {
        match kind {
            Kind3::ModelExchange => (fns.fmi3InstantiateModelExchange)(
                opt_ptr(&name),
                opt_ptr(&token),
                res.as_ptr(),
                false,
                args.logging_on,
                env.ptr(),
                Env3::callback(),
            ),
            Kind3::CoSimulation => (fns.fmi3InstantiateCoSimulation)(
                opt_ptr(&name),
                opt_ptr(&token),
                res.as_ptr(),
                false,
                args.logging_on,
                args.event_mode_used,
                false,
                ptr_or_null(req),
                req.len(),
                env.ptr(),
                Env3::callback(),
                None,
            ),
        }
    };
    if c.is_null() {
        return Err(env.sink.take());
    }
    Ok(Fmu3 { c, env, kind, fns })
}

pub fn ptr_or_null<T>(s: &[T]) -> *const T {
    if s.is_empty() {
        std::ptr::null()
    } else {
        s.as_ptr()
    }
}

pub fn mut_ptr_or_null<T>(s: &mut [T]) -> *mut T {
    if s.is_empty() {
        std::ptr::null_mut()
    } else {
        s.as_mut_ptr()
    }
}

/// The output arguments of fmi3DoStep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOut {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// The output arguments of fmi3UpdateDiscreteStates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UpdateOut {
    pub discrete_states_need_update: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub values_changed: bool,
    pub next_event_time_defined: bool,
    pub next_event_time: f64,
}

/// Every method: `c` is a live instance of `fns`' library, and every array passed has the
/// length passed with it (NULL when empty), so the SAFETY argument of each call is that one.
impl Fmu3 {
    /// A co-simulation instance of FullCar (panics if refused).
    pub fn cs(name: &str) -> Fmu3 {
        Self::of(fns3(), Kind3::CoSimulation, name, guid())
    }

    /// A model-exchange instance of FullCar (panics if refused).
    pub fn me(name: &str) -> Fmu3 {
        Self::of(fns3(), Kind3::ModelExchange, name, guid())
    }

    pub fn of(fns: &'static Fns3, kind: Kind3, name: &str, token: String) -> Fmu3 {
        let args = Args3 {
            name: Some(name),
            token: Some(token),
            ..Default::default()
        };
        try_instantiate3(fns, kind, args)
            .unwrap_or_else(|m| panic!("fmi3Instantiate{kind:?} returned NULL: {m:#?}"))
    }

    pub fn raw(&self) -> Component {
        self.c
    }

    pub fn f(&self) -> &'static Fns3 {
        self.fns
    }

    pub fn sink(&self) -> &Sink3 {
        &self.env.sink
    }

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> Status {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).unwrap())
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: see the impl.
        unsafe { (self.fns.fmi3SetDebugLogging)(self.c, on, ptrs.len(), ptr_or_null(&ptrs)) }
    }

    pub fn enter_init(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Status {
        // SAFETY: see the impl.
        unsafe {
            (self.fns.fmi3EnterInitializationMode)(
                self.c,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn plain(&self, f: Plain) -> Status {
        // SAFETY: see the impl.
        unsafe { f(self.c) }
    }

    pub fn exit_init(&self) -> Status {
        self.plain(self.fns.fmi3ExitInitializationMode)
    }

    pub fn enter_event_mode(&self) -> Status {
        self.plain(self.fns.fmi3EnterEventMode)
    }

    pub fn enter_continuous_time_mode(&self) -> Status {
        self.plain(self.fns.fmi3EnterContinuousTimeMode)
    }

    pub fn terminate(&self) -> Status {
        self.plain(self.fns.fmi3Terminate)
    }

    pub fn reset(&self) -> Status {
        self.plain(self.fns.fmi3Reset)
    }

    pub fn get_f64(&self, vrs: &[Vr]) -> (Status, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        // SAFETY: see the impl.
        let s = unsafe {
            (self.fns.fmi3GetFloat64)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                mut_ptr_or_null(&mut v),
                v.len(),
            )
        };
        (s, v)
    }

    pub fn get_i32(&self, vrs: &[Vr]) -> (Status, Vec<i32>) {
        let mut v = vec![i32::MIN; vrs.len()];
        // SAFETY: see the impl.
        let s = unsafe {
            (self.fns.fmi3GetInt32)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                mut_ptr_or_null(&mut v),
                v.len(),
            )
        };
        (s, v)
    }

    pub fn get_bool(&self, vrs: &[Vr]) -> (Status, Vec<bool>) {
        let mut v = vec![false; vrs.len()];
        // SAFETY: see the impl.
        let s = unsafe {
            (self.fns.fmi3GetBoolean)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                mut_ptr_or_null(&mut v),
                v.len(),
            )
        };
        (s, v)
    }

    pub fn set_f64(&self, vrs: &[Vr], values: &[f64]) -> Status {
        // SAFETY: see the impl.
        unsafe {
            (self.fns.fmi3SetFloat64)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                ptr_or_null(values),
                values.len(),
            )
        }
    }

    pub fn set_i32(&self, vrs: &[Vr], values: &[i32]) -> Status {
        // SAFETY: see the impl.
        unsafe {
            (self.fns.fmi3SetInt32)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                ptr_or_null(values),
                values.len(),
            )
        }
    }

    pub fn set_bool(&self, vrs: &[Vr], values: &[bool]) -> Status {
        // SAFETY: see the impl.
        unsafe {
            (self.fns.fmi3SetBoolean)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                ptr_or_null(values),
                values.len(),
            )
        }
    }

    pub fn do_step(&self, t: f64, h: f64) -> (Status, StepOut) {
        let (mut e, mut term, mut early, mut last) = (true, true, true, f64::NAN);
        // SAFETY: see the impl; the four outputs are valid slots.
        let s = unsafe {
            (self.fns.fmi3DoStep)(self.c, t, h, true, &mut e, &mut term, &mut early, &mut last)
        };
        let out = StepOut {
            event_handling_needed: e,
            terminate_simulation: term,
            early_return: early,
            last_successful_time: last,
        };
        (s, out)
    }

    pub fn update_discrete_states(&self) -> (Status, UpdateOut) {
        let mut f = [true; 5];
        let mut next = f64::NAN;
        let [a, b, c, d, e] = &mut f;
        // SAFETY: see the impl; the six outputs are valid slots.
        let s = unsafe { (self.fns.fmi3UpdateDiscreteStates)(self.c, a, b, c, d, e, &mut next) };
        let out = UpdateOut {
            discrete_states_need_update: f[0],
            terminate_simulation: f[1],
            nominals_changed: f[2],
            values_changed: f[3],
            next_event_time_defined: f[4],
            next_event_time: next,
        };
        (s, out)
    }

    /// (status, enterEventMode, terminateSimulation)
    pub fn completed_integrator_step(&self) -> (Status, bool, bool) {
        let (mut event, mut stop) = (true, true);
        // SAFETY: see the impl.
        let s =
            unsafe { (self.fns.fmi3CompletedIntegratorStep)(self.c, true, &mut event, &mut stop) };
        (s, event, stop)
    }

    pub fn set_time(&self, t: f64) -> Status {
        // SAFETY: see the impl.
        unsafe { (self.fns.fmi3SetTime)(self.c, t) }
    }

    pub fn set_states(&self, x: &[f64]) -> Status {
        // SAFETY: see the impl.
        unsafe { (self.fns.fmi3SetContinuousStates)(self.c, ptr_or_null(x), x.len()) }
    }

    pub fn array(&self, f: Array, n: usize) -> (Status, Vec<f64>) {
        let mut v = vec![f64::NAN; n];
        // SAFETY: see the impl.
        let s = unsafe { f(self.c, mut_ptr_or_null(&mut v), n) };
        (s, v)
    }

    pub fn get_states(&self, n: usize) -> (Status, Vec<f64>) {
        self.array(self.fns.fmi3GetContinuousStates, n)
    }

    pub fn get_derivatives(&self, n: usize) -> (Status, Vec<f64>) {
        self.array(self.fns.fmi3GetContinuousStateDerivatives, n)
    }

    pub fn get_event_indicators(&self, n: usize) -> (Status, Vec<f64>) {
        self.array(self.fns.fmi3GetEventIndicators, n)
    }

    pub fn get_nominals(&self, n: usize) -> (Status, Vec<f64>) {
        self.array(self.fns.fmi3GetNominalsOfContinuousStates, n)
    }

    pub fn n_states(&self) -> (Status, usize) {
        let mut n = usize::MAX;
        // SAFETY: see the impl.
        let s = unsafe { (self.fns.fmi3GetNumberOfContinuousStates)(self.c, &mut n) };
        (s, n)
    }

    pub fn n_indicators(&self) -> (Status, usize) {
        let mut n = usize::MAX;
        // SAFETY: see the impl.
        let s = unsafe { (self.fns.fmi3GetNumberOfEventIndicators)(self.c, &mut n) };
        (s, n)
    }

    pub fn get_output_derivatives(&self, vrs: &[Vr], orders: &[i32]) -> (Status, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        // SAFETY: see the impl.
        let s = unsafe {
            (self.fns.fmi3GetOutputDerivatives)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                ptr_or_null(orders),
                mut_ptr_or_null(&mut v),
                v.len(),
            )
        };
        (s, v)
    }

    pub fn get_fmu_state(&self, state: &mut FmuState) -> Status {
        // SAFETY: see the impl.
        unsafe { (self.fns.fmi3GetFMUState)(self.c, state) }
    }

    /// Any pointer value: the FMU only follows the states it made.
    pub fn set_fmu_state(&self, state: FmuState) -> Status {
        // SAFETY: see the impl.
        unsafe { (self.fns.fmi3SetFMUState)(self.c, state) }
    }

    pub fn free_fmu_state(&self, state: &mut FmuState) -> Status {
        // SAFETY: see the impl.
        unsafe { (self.fns.fmi3FreeFMUState)(self.c, state) }
    }

    /// fmi3SerializedFMUStateSize and fmi3SerializeFMUState: the blob or the failing status.
    pub fn serialize(&self, state: FmuState) -> Result<Vec<u8>, Status> {
        let mut n = usize::MAX;
        // SAFETY: see the impl.
        let s = unsafe { (self.fns.fmi3SerializedFMUStateSize)(self.c, state, &mut n) };
        if s != OK {
            return Err(s);
        }
        let mut buf = vec![0u8; n];
        // SAFETY: see the impl; `buf` is writable for n bytes.
        let s = unsafe { (self.fns.fmi3SerializeFMUState)(self.c, state, buf.as_mut_ptr(), n) };
        if s == OK {
            Ok(buf)
        } else {
            Err(s)
        }
    }

    pub fn deserialize(&self, bytes: &[u8], state: &mut FmuState) -> Status {
        // SAFETY: see the impl.
        unsafe {
            (self.fns.fmi3DeserializeFMUState)(self.c, ptr_or_null(bytes), bytes.len(), state)
        }
    }

    // ---- conveniences on FullCar's table that assert fmi3OK

    #[track_caller]
    pub fn real(&self, name: &str) -> f64 {
        let (s, v) = self.get_f64(&[super::vr(name)]);
        ok3(self, s, &format!("fmi3GetFloat64({name})"));
        v[0]
    }

    #[track_caller]
    pub fn set(&self, name: &str, value: f64) {
        let s = self.set_f64(&[super::vr(name)], &[value]);
        ok3(self, s, &format!("fmi3SetFloat64({name} = {value})"));
    }

    #[track_caller]
    pub fn set_int(&self, name: &str, value: i32) {
        let s = self.set_i32(&[super::vr(name)], &[value]);
        ok3(self, s, &format!("fmi3SetInt32({name} = {value})"));
    }

    /// fmi3EnterInitializationMode(tol 1e-6, 0..20), fmi3ExitInitializationMode.
    #[track_caller]
    pub fn initialize(&self) {
        ok3(
            self,
            self.enter_init(Some(1e-6), 0.0, Some(20.0)),
            "fmi3EnterInitializationMode",
        );
        ok3(self, self.exit_init(), "fmi3ExitInitializationMode");
    }

    /// `n` fmi3DoSteps of `h` from `t0` (points t0 + i h), each checked; the time reached.
    #[track_caller]
    pub fn run_h(&self, t0: f64, h: f64, n: usize) -> f64 {
        for i in 0..n {
            let t = t0 + i as f64 * h;
            let (s, out) = self.do_step(t, h);
            ok3(self, s, &format!("fmi3DoStep({t}, {h})"));
            let want = StepOut {
                event_handling_needed: false,
                terminate_simulation: false,
                early_return: false,
                last_successful_time: t + h,
            };
            assert_eq!(out, want, "the output arguments of fmi3DoStep({t}, {h})");
        }
        t0 + n as f64 * h
    }
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        // SAFETY: `c` came from fmi3Instantiate* and is freed exactly once, here; the sink
        // it logs to is dropped after this.
        unsafe { (self.fns.fmi3FreeInstance)(self.c) };
    }
}

#[track_caller]
pub fn ok3(fmu: &Fmu3, status: Status, what: &str) {
    assert_eq!(
        status,
        OK,
        "{what} did not return fmi3OK; log: {:#?}",
        fmu.sink().messages()
    );
}

/// Clears the log, makes the call, and asserts fmi3Error plus an error message
/// (logStatusError) that mentions every word.
#[track_caller]
pub fn expect_error3(fmu: &Fmu3, words: &[&str], call: impl FnOnce() -> Status) -> Msg3 {
    fmu.sink().clear();
    let status = call();
    let msgs = fmu.sink().take();
    assert_eq!(
        status, ERROR,
        "expected fmi3Error with a message mentioning {words:?}; log: {msgs:#?}"
    );
    msgs.iter()
        .find(|m| m.status == ERROR && m.category == "logStatusError" && m.mentions(words))
        .cloned()
        .unwrap_or_else(|| panic!("no fmi3Error message mentioning all of {words:?}: {msgs:#?}"))
}

/// The instance is in state Terminated: fmi3ExitInitializationMode (legal only in
/// InitializationMode) is refused naming Terminated. Leaves the instance Terminated.
#[track_caller]
pub fn assert_terminated(fmu: &Fmu3) {
    expect_error3(
        fmu,
        &["fmi3ExitInitializationMode: illegal call in state Terminated"],
        || fmu.exit_init(),
    );
}
