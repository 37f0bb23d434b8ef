//! Road.fmu as Model Exchange through its C ABI: the library `cargo test`
//! builds (`libroad_fmu.so` next to this test) loaded with dlopen, every
//! function resolved with dlsym, driven as a master would. The glue's ME
//! logic is tested on a mock model in `crates/fmi_export/tests/me_mock.rs`;
//! this is the exported library: symbols, the square wave's edges as
//! exact time events, nx = ni = 0, and the call-order table of every ME
//! phase against the standard's masks.
//!
//! Run: `cargo test --release -p road_fmu --test me_glue`.

#![cfg(target_os = "linux")]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::{Mutex, OnceLock};

type Component = *mut c_void;
const OK: c_int = 0;
const ERROR: c_int = 3;

#[repr(C)]
#[derive(Clone, Copy)]
struct Callbacks {
    logger: Option<Logger>,
    allocate: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    env: *mut c_void,
}

/// fmi2EventInfo, field for field.
#[repr(C)]
#[derive(Clone, Copy, Default, Debug)]
struct EventInfo {
    new_discrete_states_needed: c_int,
    terminate_simulation: c_int,
    nominals_changed: c_int,
    values_changed: c_int,
    next_event_time_defined: c_int,
    next_event_time: f64,
}

/// The logger this test provides; the FMU calls it with the literal "%s"
/// and one string argument, which the x86_64 and AArch64 Linux ABIs pass
/// as they pass a fixed sixth argument (as tests/common/mod.rs explains).
type Logger = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const c_char,
);

static LOG: Mutex<Vec<(String, String)>> = Mutex::new(Vec::new());

unsafe extern "C" fn record(
    _env: *mut c_void,
    name: *const c_char,
    _status: c_int,
    _category: *const c_char,
    format: *const c_char,
    arg: *const c_char,
) {
    // SAFETY: the FMU passes NUL-terminated strings valid for this call,
    // and `arg` only with the format "%s" (checked first).
    unsafe {
        assert_eq!(CStr::from_ptr(format).to_bytes(), b"%s");
        let n = CStr::from_ptr(name).to_string_lossy().into_owned();
        let m = CStr::from_ptr(arg).to_string_lossy().into_owned();
        LOG.lock().unwrap().push((n, m));
    }
}

fn last(inst: &str, func: &str) -> String {
    LOG.lock()
        .unwrap()
        .iter()
        .rev()
        .find(|(n, m)| n == inst && m.starts_with(&format!("{func}:")))
        .map(|(_, m)| m.clone())
        .unwrap_or_default()
}

macro_rules! functions {
    ($($name:ident: $ty:ty,)*) => {
        #[allow(non_snake_case)]
        struct Fns { $($name: $ty,)* }
        const NAMES: &[&str] = &[$(stringify!($name)),*];
        fn resolve(h: *mut c_void) -> Fns {
            Fns { $($name: {
                let n = CString::new(stringify!($name)).unwrap();
                // SAFETY: `h` is a live dlopen handle, `n` a C string.
                let p = unsafe { libc::dlsym(h, n.as_ptr()) };
                assert!(!p.is_null(), "{} is not exported", stringify!($name));
                // SAFETY: the library exports this symbol with the FMI 2.0
                // signature `$ty`.
                unsafe { std::mem::transmute::<*mut c_void, $ty>(p) }
            },)* }
        }
    };
}

functions! {
    fmi2Instantiate: unsafe extern "C" fn(*const c_char, c_int, *const c_char, *const c_char, *const Callbacks, c_int, c_int) -> Component,
    fmi2FreeInstance: unsafe extern "C" fn(Component),
    fmi2SetupExperiment: unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> c_int,
    fmi2EnterInitializationMode: unsafe extern "C" fn(Component) -> c_int,
    fmi2ExitInitializationMode: unsafe extern "C" fn(Component) -> c_int,
    fmi2Terminate: unsafe extern "C" fn(Component) -> c_int,
    fmi2GetReal: unsafe extern "C" fn(Component, *const u32, usize, *mut f64) -> c_int,
    fmi2SetReal: unsafe extern "C" fn(Component, *const u32, usize, *const f64) -> c_int,
    fmi2SetInteger: unsafe extern "C" fn(Component, *const u32, usize, *const c_int) -> c_int,
    fmi2DoStep: unsafe extern "C" fn(Component, f64, f64, c_int) -> c_int,
    fmi2CancelStep: unsafe extern "C" fn(Component) -> c_int,
    fmi2GetRealStatus: unsafe extern "C" fn(Component, c_int, *mut f64) -> c_int,
    fmi2GetBooleanStatus: unsafe extern "C" fn(Component, c_int, *mut c_int) -> c_int,
    fmi2GetRealOutputDerivatives: unsafe extern "C" fn(Component, *const u32, usize, *const c_int, *mut f64) -> c_int,
    fmi2SetRealInputDerivatives: unsafe extern "C" fn(Component, *const u32, usize, *const c_int, *const f64) -> c_int,
    fmi2EnterEventMode: unsafe extern "C" fn(Component) -> c_int,
    fmi2NewDiscreteStates: unsafe extern "C" fn(Component, *mut EventInfo) -> c_int,
    fmi2EnterContinuousTimeMode: unsafe extern "C" fn(Component) -> c_int,
    fmi2CompletedIntegratorStep: unsafe extern "C" fn(Component, c_int, *mut c_int, *mut c_int) -> c_int,
    fmi2SetTime: unsafe extern "C" fn(Component, f64) -> c_int,
    fmi2SetContinuousStates: unsafe extern "C" fn(Component, *const f64, usize) -> c_int,
    fmi2GetDerivatives: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int,
    fmi2GetEventIndicators: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int,
    fmi2GetContinuousStates: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int,
    fmi2GetNominalsOfContinuousStates: unsafe extern "C" fn(Component, *mut f64, usize) -> c_int,
}

/// The FMI 2.0 common and co-simulation functions not in [`Fns`]: they must
/// be exported too (FMPy resolves all of them at load).
const OTHER_EXPORTS: &[&str] = &[
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Reset",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2GetStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetStringStatus",
];

struct Lib {
    handle: usize,
    fns: Fns,
}

fn lib() -> &'static Lib {
    static LIB: OnceLock<Lib> = OnceLock::new();
    LIB.get_or_init(|| {
        let exe = std::env::current_exe().unwrap();
        let path = std::env::var_os("ROAD_FMU_LIB")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(|| exe.parent().unwrap().join("libroad_fmu.so"));
        let c = CString::new(path.to_string_lossy().as_bytes()).unwrap();
        // SAFETY: a NUL-terminated path; the library has no initializers.
        let h = unsafe { libc::dlopen(c.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        assert!(!h.is_null(), "dlopen {} failed", path.display());
        Lib {
            handle: h as usize,
            fns: resolve(h),
        }
    })
}

/// One instance, freed on drop.
struct Fmu(Component, &'static str);

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: a live instance, freed once.
        unsafe { (lib().fns.fmi2FreeInstance)(self.0) }
    }
}

fn vr(name: &str) -> u32 {
    road::fmu::vr(name).unwrap()
}

fn instantiate(name: &'static str, fmu_type: c_int) -> Fmu {
    let cb = Callbacks {
        logger: Some(record),
        allocate: None,
        free: None,
        step_finished: None,
        env: std::ptr::null_mut(),
    };
    let guid = CString::new(road::fmu::model_description().guid()).unwrap();
    let n = CString::new(name).unwrap();
    // SAFETY: valid strings and callbacks for the duration of the call.
    let c = unsafe {
        (lib().fns.fmi2Instantiate)(
            n.as_ptr(),
            fmu_type,
            guid.as_ptr(),
            c"file:///".as_ptr(),
            &cb,
            0,
            0,
        )
    };
    assert!(!c.is_null(), "{:?}", last(name, "fmi2Instantiate"));
    Fmu(c, name)
}

// Every call below passes a live instance and arrays of the stated lengths
// (or NULL with length 0).
impl Fmu {
    fn f(&self) -> &'static Fns {
        &lib().fns
    }
    fn logged(&self, func: &str) -> String {
        last(self.1, func)
    }
    /// Square wave of 2 Hz and 5 cm, through EnterInitializationMode.
    fn enter_init(&self) {
        let (f, h) = (2.0, 0.05);
        unsafe {
            assert_eq!((self.f().fmi2SetReal)(self.0, &vr("road_f"), 1, &f), OK);
            assert_eq!((self.f().fmi2SetReal)(self.0, &vr("road_h"), 1, &h), OK);
            assert_eq!(
                (self.f().fmi2SetupExperiment)(self.0, 0, 0.0, 0.0, 0, 0.0),
                OK
            );
            assert_eq!((self.f().fmi2EnterInitializationMode)(self.0), OK);
        }
    }
    fn init(&self) {
        self.enter_init();
        assert_eq!(unsafe { (self.f().fmi2ExitInitializationMode)(self.0) }, OK);
    }
    fn nds(&self) -> (c_int, EventInfo) {
        let mut e = EventInfo::default();
        (
            unsafe { (self.f().fmi2NewDiscreteStates)(self.0, &mut e) },
            e,
        )
    }
    fn z(&self, corner: &str) -> f64 {
        let mut v = f64::NAN;
        let s = unsafe { (self.f().fmi2GetReal)(self.0, &vr(corner), 1, &mut v) };
        assert_eq!(s, OK, "{}", self.logged("fmi2GetReal"));
        v
    }
    fn set_time(&self, t: f64) -> c_int {
        unsafe { (self.f().fmi2SetTime)(self.0, t) }
    }
}

#[test]
fn every_function_is_exported() {
    let h = lib().handle as *mut c_void;
    assert_eq!(NAMES.len() + OTHER_EXPORTS.len(), 44);
    for name in OTHER_EXPORTS {
        let n = CString::new(*name).unwrap();
        // SAFETY: a live handle and a C string.
        assert!(!unsafe { libc::dlsym(h, n.as_ptr()) }.is_null(), "{name}");
    }
}

/// The square wave's edges come as exact time events, and the heights jump
/// there (right-continuous: at the event time they show the new value).
#[test]
fn square_wave_edges_are_time_events() {
    let fmu = instantiate("edges", 0);
    fmu.init();
    let road = road::Road::new(road::RoadParams {
        f: 2.0,
        h: 0.05,
        ..Default::default()
    })
    .unwrap();
    let edges = road.edges_between(0.0, 2.0);
    let (s, e) = fmu.nds();
    assert_eq!(s, OK);
    assert_eq!(e.new_discrete_states_needed, 0);
    assert_eq!(e.next_event_time_defined, 1);
    assert_eq!(e.next_event_time, edges[0].t);
    assert_eq!(unsafe { (fmu.f().fmi2EnterContinuousTimeMode)(fmu.0) }, OK);
    // nx = ni = 0 with NULL is fine; any other count is refused
    unsafe {
        assert_eq!(
            (fmu.f().fmi2GetContinuousStates)(fmu.0, std::ptr::null_mut(), 0),
            OK
        );
        assert_eq!(
            (fmu.f().fmi2SetContinuousStates)(fmu.0, std::ptr::null(), 0),
            OK
        );
        assert_eq!(
            (fmu.f().fmi2GetDerivatives)(fmu.0, std::ptr::null_mut(), 0),
            OK
        );
        assert_eq!(
            (fmu.f().fmi2GetEventIndicators)(fmu.0, std::ptr::null_mut(), 0),
            OK
        );
        assert_eq!(
            (fmu.f().fmi2GetNominalsOfContinuousStates)(fmu.0, std::ptr::null_mut(), 0),
            OK
        );
        let mut x = [0.0];
        assert_eq!(
            (fmu.f().fmi2GetContinuousStates)(fmu.0, x.as_mut_ptr(), 1),
            ERROR
        );
        assert!(fmu.logged("fmi2GetContinuousStates").contains("nx = 1"));
    }
    let mut next = e.next_event_time;
    let mut seen = 0;
    let mut times: Vec<f64> = edges.iter().map(|e| e.t).filter(|&t| t < 1.0).collect();
    times.dedup();
    for t in times {
        assert_eq!(t, next, "the time events are the edges, in order");
        let here: Vec<_> = edges.iter().filter(|e| e.t == t).collect();
        let corner = |j: usize| ["z_fl", "z_fr", "z_rl", "z_rr"][j];
        assert_eq!(fmu.set_time(t - 1e-9), OK);
        for e in &here {
            assert_eq!(fmu.z(corner(e.corner)), -e.value, "before the edge");
        }
        let (mut ev, mut stop) = (-1, -1);
        let s = unsafe { (fmu.f().fmi2CompletedIntegratorStep)(fmu.0, 1, &mut ev, &mut stop) };
        assert_eq!((s, ev, stop), (OK, 0, 0));
        assert_eq!(fmu.set_time(t), OK);
        assert_eq!(unsafe { (fmu.f().fmi2EnterEventMode)(fmu.0) }, OK);
        for e in &here {
            assert_eq!(fmu.z(corner(e.corner)), e.value, "at the edge");
        }
        let (s, e) = fmu.nds();
        assert_eq!((s, e.next_event_time_defined, e.values_changed), (OK, 1, 0));
        assert!(e.next_event_time > t);
        next = e.next_event_time;
        assert_eq!(unsafe { (fmu.f().fmi2EnterContinuousTimeMode)(fmu.0) }, OK);
        seen += 1;
    }
    assert!(seen >= 3, "{seen} edges in 1 s at 2 Hz");
    assert_eq!(unsafe { (fmu.f().fmi2Terminate)(fmu.0) }, OK);
}

/// Every ME function, the CS-only ones and a few common ones, in every
/// phase of a model-exchange instance, against the masks of FMI 2.0 3.2.3
/// (Reference-FMUs' spelling): fmi2OK where allowed, else fmi2Error and a
/// message naming the call and the state (or, for CS-only functions, the
/// kind of instance).
#[test]
fn call_order_table() {
    const I: u32 = 1; // Instantiated
    const N: u32 = 2; // InitializationMode
    const E: u32 = 4; // EventMode
    const C: u32 = 8; // ContinuousTimeMode
    const T: u32 = 16; // Terminated
    type Call = fn(&Fmu) -> c_int;
    let table: &[(&str, u32, Call)] = &[
        ("fmi2EnterEventMode", E | C, |f| unsafe {
            (f.f().fmi2EnterEventMode)(f.0)
        }),
        ("fmi2NewDiscreteStates", E, |f| f.nds().0),
        ("fmi2EnterContinuousTimeMode", E, |f| unsafe {
            (f.f().fmi2EnterContinuousTimeMode)(f.0)
        }),
        ("fmi2CompletedIntegratorStep", C, |f| {
            let (mut a, mut b) = (0, 0);
            unsafe { (f.f().fmi2CompletedIntegratorStep)(f.0, 1, &mut a, &mut b) }
        }),
        ("fmi2SetTime", E | C, |f| f.set_time(0.1)),
        ("fmi2SetContinuousStates", C, |f| unsafe {
            (f.f().fmi2SetContinuousStates)(f.0, std::ptr::null(), 0)
        }),
        ("fmi2GetDerivatives", E | C | T, |f| unsafe {
            (f.f().fmi2GetDerivatives)(f.0, std::ptr::null_mut(), 0)
        }),
        ("fmi2GetEventIndicators", N | E | C | T, |f| unsafe {
            (f.f().fmi2GetEventIndicators)(f.0, std::ptr::null_mut(), 0)
        }),
        ("fmi2GetContinuousStates", N | E | C | T, |f| unsafe {
            (f.f().fmi2GetContinuousStates)(f.0, std::ptr::null_mut(), 0)
        }),
        (
            "fmi2GetNominalsOfContinuousStates",
            I | E | C | T,
            |f| unsafe { (f.f().fmi2GetNominalsOfContinuousStates)(f.0, std::ptr::null_mut(), 0) },
        ),
        ("fmi2GetReal", N | E | C | T, |f| {
            let mut v = 0.0;
            unsafe { (f.f().fmi2GetReal)(f.0, &vr("z_fl"), 1, &mut v) }
        }),
        ("fmi2SetInteger", I | N | E, |f| unsafe {
            (f.f().fmi2SetInteger)(f.0, std::ptr::null(), 0, std::ptr::null())
        }),
        ("fmi2SetReal", I | N | E | C, |f| unsafe {
            (f.f().fmi2SetReal)(f.0, std::ptr::null(), 0, std::ptr::null())
        }),
        ("fmi2Terminate", E | C, |f| unsafe {
            (f.f().fmi2Terminate)(f.0)
        }),
    ];
    let cs_only: &[(&str, Call)] = &[
        ("fmi2DoStep", |f| unsafe {
            (f.f().fmi2DoStep)(f.0, 0.0, 0.1, 1)
        }),
        ("fmi2CancelStep", |f| unsafe { (f.f().fmi2CancelStep)(f.0) }),
        ("fmi2GetRealStatus", |f| {
            let mut v = 0.0;
            unsafe { (f.f().fmi2GetRealStatus)(f.0, 2, &mut v) }
        }),
        ("fmi2GetBooleanStatus", |f| {
            let mut v = 0;
            unsafe { (f.f().fmi2GetBooleanStatus)(f.0, 3, &mut v) }
        }),
        ("fmi2SetRealInputDerivatives", |f| unsafe {
            (f.f().fmi2SetRealInputDerivatives)(
                f.0,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null(),
            )
        }),
        ("fmi2GetRealOutputDerivatives", |f| unsafe {
            (f.f().fmi2GetRealOutputDerivatives)(
                f.0,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null_mut(),
            )
        }),
    ];
    type Reach = fn(&Fmu);
    let phases: &[(u32, &str, Reach)] = &[
        (I, "Instantiated", |_| {}),
        (N, "InitializationMode", |f| f.enter_init()),
        (E, "EventMode", |f| f.init()),
        (C, "ContinuousTimeMode", |f| {
            f.init();
            assert_eq!(unsafe { (f.f().fmi2EnterContinuousTimeMode)(f.0) }, OK);
        }),
        (T, "Terminated", |f| {
            f.init();
            assert_eq!(unsafe { (f.f().fmi2Terminate)(f.0) }, OK);
        }),
    ];
    for &(bit, phase, reach) in phases {
        for &(func, mask, call) in table {
            let f = instantiate("table", 0);
            reach(&f);
            let s = call(&f);
            if mask & bit != 0 {
                assert_eq!(s, OK, "{func} in {phase}: {}", f.logged(func));
            } else {
                assert_eq!(s, ERROR, "{func} in {phase}");
                let m = f.logged(func);
                assert!(
                    m.contains(&format!("illegal call in state {phase}")),
                    "{func}: {m}"
                );
            }
        }
        for &(func, call) in cs_only {
            let f = instantiate("table", 0);
            reach(&f);
            assert_eq!(call(&f), ERROR, "{func} in {phase}");
            let m = f.logged(func);
            assert!(
                m.contains("a Co-Simulation function, and this instance is Model Exchange"),
                "{m}"
            );
        }
    }
}

/// The same library as Co-Simulation: unchanged, and the ME functions are
/// refused by name.
#[test]
fn a_co_simulation_instance_refuses_model_exchange_calls() {
    let fmu = instantiate("cs", 1);
    fmu.init();
    unsafe {
        assert_eq!((fmu.f().fmi2DoStep)(fmu.0, 0.0, 0.25, 1), OK);
    }
    let road = road::Road::new(road::RoadParams {
        f: 2.0,
        h: 0.05,
        ..Default::default()
    })
    .unwrap();
    assert_eq!(fmu.z("z_fl"), road.heights(0.25)[0]);
    assert_eq!(fmu.set_time(0.3), ERROR);
    let m = fmu.logged("fmi2SetTime");
    assert!(
        m.contains("a Model Exchange function, and this instance is Co-Simulation"),
        "{m}"
    );
    assert_eq!(fmu.nds().0, ERROR);
    unsafe {
        assert_eq!(
            (fmu.f().fmi2DoStep)(fmu.0, 0.25, 0.25, 1),
            OK,
            "still usable"
        );
    }
}
