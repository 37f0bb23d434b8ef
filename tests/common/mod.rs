//! A minimal FMI 2.0 co-simulation master for the ABI tests: loads the built
//! `fullcar` cdylib with dlopen, resolves all 34 common and co-simulation
//! functions with dlsym, and wraps an instance in a small safe struct
//! ([`Fmu`]) whose logger records every message in a thread-safe list.
//!
//! Nothing here knows the Rust side of the crate: every call goes through the
//! C ABI exactly as a C master (FMPy, libcosim, ...) would make it.

#![allow(dead_code)] // not every test binary uses every helper

pub mod fmi3;
pub mod helpers;
pub mod me;

use std::collections::HashSet;
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

pub type Component = *mut c_void;
pub type FmuState = *mut c_void;
pub type Status = c_int;
pub type Vr = c_uint;

pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;

pub const MODEL_EXCHANGE: c_int = 0;
pub const CO_SIMULATION: c_int = 1;

/// fmi2StatusKind
pub const DO_STEP_STATUS: c_int = 0;
pub const PENDING_STATUS: c_int = 1;
pub const LAST_SUCCESSFUL_TIME: c_int = 2;
pub const TERMINATED: c_int = 3;

/// fmi2CallbackLogger as the standard declares it: printf-style and variadic.
pub type LoggerFn =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// The non-variadic function this master actually provides as the logger.
type FixedLoggerFn = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const c_char,
);

/// fmi2CallbackFunctions, field for field (FMI 2.0, 2.1.5).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct CallbackFunctions {
    pub logger: Option<LoggerFn>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

// ------------------------------------------------------------------ the library

macro_rules! fmi_functions {
    ($($name:ident : $ty:ty,)*) => {
        /// Every FMI 2.0 common and co-simulation function of the library.
        #[allow(non_snake_case)]
        pub struct Fns {
            $(pub $name: $ty,)*
        }

        /// Their C names, in the order of the standard's headers.
        pub const FUNCTION_NAMES: &[&str] = &[$(stringify!($name)),*];

        impl Fns {
            pub fn resolve(handle: *mut c_void) -> Result<Fns, String> {
                Ok(Fns {
                    $($name: {
                        let p = symbol(handle, stringify!($name))?;
                        // SAFETY: `p` is the non-NULL address of the exported function of this
                        // name; the library declares it with the standard FMI 2.0 signature,
                        // which is `$ty` (function pointers and data pointers have the same size
                        // on every platform this test runs on).
                        unsafe { std::mem::transmute::<*mut c_void, $ty>(p) }
                    },)*
                })
            }
        }
    };
}

fmi_functions! {
    fmi2GetTypesPlatform: unsafe extern "C" fn() -> *const c_char,
    fmi2GetVersion: unsafe extern "C" fn() -> *const c_char,
    fmi2SetDebugLogging: unsafe extern "C" fn(Component, c_int, usize, *const *const c_char) -> Status,
    fmi2Instantiate: unsafe extern "C" fn(
        *const c_char, c_int, *const c_char, *const c_char, *const CallbackFunctions, c_int, c_int,
    ) -> Component,
    fmi2FreeInstance: unsafe extern "C" fn(Component),
    fmi2SetupExperiment: unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> Status,
    fmi2EnterInitializationMode: unsafe extern "C" fn(Component) -> Status,
    fmi2ExitInitializationMode: unsafe extern "C" fn(Component) -> Status,
    fmi2Terminate: unsafe extern "C" fn(Component) -> Status,
    fmi2Reset: unsafe extern "C" fn(Component) -> Status,
    fmi2GetReal: unsafe extern "C" fn(Component, *const Vr, usize, *mut f64) -> Status,
    fmi2GetInteger: unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> Status,
    fmi2GetBoolean: unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> Status,
    fmi2GetString: unsafe extern "C" fn(Component, *const Vr, usize, *mut *const c_char) -> Status,
    fmi2SetReal: unsafe extern "C" fn(Component, *const Vr, usize, *const f64) -> Status,
    fmi2SetInteger: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int) -> Status,
    fmi2SetBoolean: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int) -> Status,
    fmi2SetString: unsafe extern "C" fn(Component, *const Vr, usize, *const *const c_char) -> Status,
    fmi2GetFMUstate: unsafe extern "C" fn(Component, *mut FmuState) -> Status,
    fmi2SetFMUstate: unsafe extern "C" fn(Component, FmuState) -> Status,
    fmi2FreeFMUstate: unsafe extern "C" fn(Component, *mut FmuState) -> Status,
    fmi2SerializedFMUstateSize: unsafe extern "C" fn(Component, FmuState, *mut usize) -> Status,
    fmi2SerializeFMUstate: unsafe extern "C" fn(Component, FmuState, *mut c_char, usize) -> Status,
    fmi2DeSerializeFMUstate: unsafe extern "C" fn(Component, *const c_char, usize, *mut FmuState) -> Status,
    fmi2GetDirectionalDerivative: unsafe extern "C" fn(
        Component, *const Vr, usize, *const Vr, usize, *const f64, *mut f64,
    ) -> Status,
    fmi2SetRealInputDerivatives: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int, *const f64) -> Status,
    fmi2GetRealOutputDerivatives: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int, *mut f64) -> Status,
    fmi2DoStep: unsafe extern "C" fn(Component, f64, f64, c_int) -> Status,
    fmi2CancelStep: unsafe extern "C" fn(Component) -> Status,
    fmi2GetStatus: unsafe extern "C" fn(Component, c_int, *mut c_int) -> Status,
    fmi2GetRealStatus: unsafe extern "C" fn(Component, c_int, *mut f64) -> Status,
    fmi2GetIntegerStatus: unsafe extern "C" fn(Component, c_int, *mut c_int) -> Status,
    fmi2GetBooleanStatus: unsafe extern "C" fn(Component, c_int, *mut c_int) -> Status,
    fmi2GetStringStatus: unsafe extern "C" fn(Component, c_int, *mut *const c_char) -> Status,
}

/// The loaded library: its dlopen handle and its functions.
pub struct Lib {
    pub path: PathBuf,
    pub handle: *mut c_void,
    pub fns: Fns,
}

// SAFETY: the handle and the function pointers are immutable after loading and the library is
// never unloaded; the FMI functions are safe to call from any thread for distinct instances
// (the FMU has no global mutable state, which the tests check).
unsafe impl Send for Lib {}
// SAFETY: as for Send: shared access only reads the pointers.
unsafe impl Sync for Lib {}

#[cfg(target_os = "macos")]
const LIB_FILE: &str = "libfullcar.dylib";
#[cfg(not(target_os = "macos"))]
const LIB_FILE: &str = "libfullcar.so";

/// Where the library is: `$FULLCAR_LIB` if set (e.g. the `FullCar.so` of a built FMU), else
/// next to the test executable. `cargo test` builds the `fullcar` cdylib into
/// `target/<profile>/deps/` together with the rlib the test links (same sources, same GUID),
/// but it does not copy it up to `target/<profile>/` (only `cargo build` does), so the copy
/// there may be stale: it is only the fallback.
pub fn library_path() -> PathBuf {
    if let Some(p) = std::env::var_os("FULLCAR_LIB") {
        return PathBuf::from(p);
    }
    let exe = std::env::current_exe().expect("path of the test executable");
    let deps = exe
        .parent()
        .expect("the test executable lives in target/<profile>/deps");
    let here = deps.join(LIB_FILE);
    if here.exists() {
        return here;
    }
    deps.parent()
        .map_or(here.clone(), |profile| profile.join(LIB_FILE))
}

fn dl_error() -> String {
    // SAFETY: dlerror returns NULL or a NUL-terminated string valid until the next dl* call on
    // this thread; it is copied at once.
    let e = unsafe { libc::dlerror() };
    if e.is_null() {
        "unknown dl error".into()
    } else {
        // SAFETY: non-NULL, NUL-terminated (see above).
        unsafe { CStr::from_ptr(e) }.to_string_lossy().into_owned()
    }
}

fn symbol(handle: *mut c_void, name: &str) -> Result<*mut c_void, String> {
    let c_name = CString::new(name).expect("symbol names have no NUL");
    // SAFETY: `handle` is a live dlopen handle and `c_name` a NUL-terminated string.
    let p = unsafe { libc::dlsym(handle, c_name.as_ptr()) };
    if p.is_null() {
        Err(format!("symbol {name} not exported: {}", dl_error()))
    } else {
        Ok(p)
    }
}

/// The library, loaded once per test process and never unloaded.
pub fn lib() -> &'static Lib {
    static LIB: OnceLock<Lib> = OnceLock::new();
    LIB.get_or_init(|| {
        let path = library_path();
        assert!(
            path.exists(),
            "{} does not exist: build the cdylib first (`cargo build` / `cargo build --release`; \
             `cargo test` builds it in target/<profile>/ together with the tests), or point \
             FULLCAR_LIB at the library to test",
            path.display()
        );
        let c_path = CString::new(path.to_string_lossy().as_bytes()).expect("path without NUL");
        // SAFETY: `c_path` is a NUL-terminated path; loading runs the library's initializers,
        // which a Rust cdylib without constructors does not have.
        let handle = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        assert!(
            !handle.is_null(),
            "dlopen({}) failed: {}",
            path.display(),
            dl_error()
        );
        let fns = Fns::resolve(handle).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        probe_guid(&fns, &path);
        Lib { path, handle, fns }
    })
}

/// Fails at once, with a clear message, if the library is not the build of these sources
/// (its GUID differs from the one of the `fullcar` rlib linked into the test).
fn probe_guid(fns: &Fns, path: &std::path::Path) {
    let env = Env::new();
    let callbacks = env.callbacks();
    let guid = CString::new(guid()).expect("GUID without NUL");
    // SAFETY: valid NUL-terminated strings and callbacks that outlive the call; the instance,
    // if any, is freed right away.
    let c = unsafe {
        (fns.fmi2Instantiate)(
            c"probe".as_ptr(),
            CO_SIMULATION,
            guid.as_ptr(),
            c"file:///".as_ptr(),
            &callbacks,
            0,
            0,
        )
    };
    assert!(
        !c.is_null(),
        "{} is not a build of these sources (stale? rebuild with `cargo build`): {:#?}",
        path.display(),
        env.sink.take()
    );
    // SAFETY: `c` is the live instance just made, freed once.
    unsafe { (fns.fmi2FreeInstance)(c) };
}

/// Resolves one symbol of the loaded library by name (for the export test).
pub fn resolve(name: &str) -> Result<*mut c_void, String> {
    symbol(lib().handle, name)
}

/// A static string returned by the library (GetVersion, GetTypesPlatform).
pub fn static_str(p: *const c_char) -> String {
    assert!(!p.is_null(), "the FMU returned a NULL string");
    // SAFETY: the FMU returns a pointer to a static NUL-terminated string.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

// ------------------------------------------------------------------ the logger

/// One message the FMU sent to the logger.
#[derive(Debug, Clone, PartialEq)]
pub struct LogMsg {
    pub instance: String,
    pub status: Status,
    pub category: String,
    /// the format argument; FullCar always sends "%s"
    pub format: String,
    /// the formatted message (the one string argument)
    pub message: String,
}

impl LogMsg {
    /// Case-insensitive: does the message contain every word?
    pub fn mentions(&self, words: &[&str]) -> bool {
        let m = self.message.to_lowercase();
        words.iter().all(|w| m.contains(&w.to_lowercase()))
    }
}

/// The messages of one instance, shared with the logger through componentEnvironment.
#[derive(Default)]
pub struct LogSink {
    msgs: Mutex<Vec<LogMsg>>,
}

impl LogSink {
    fn push(&self, m: LogMsg) {
        self.msgs.lock().unwrap_or_else(|e| e.into_inner()).push(m);
    }

    /// All messages so far (and keeps them). Asserts that each came with a "%s" format.
    pub fn messages(&self) -> Vec<LogMsg> {
        let msgs = self.msgs.lock().unwrap_or_else(|e| e.into_inner()).clone();
        for m in &msgs {
            assert_eq!(
                m.format, "%s",
                "the FMU must log through a literal \"%s\" format: {m:?}"
            );
        }
        msgs
    }

    /// All messages so far, and forgets them.
    pub fn take(&self) -> Vec<LogMsg> {
        let msgs = self.messages();
        self.clear();
        msgs
    }

    pub fn clear(&self) {
        self.msgs.lock().unwrap_or_else(|e| e.into_inner()).clear();
    }
}

/// The environments (LogSink addresses) that are alive: the logger only dereferences one of
/// these, so a wrong componentEnvironment from the FMU is recorded, not followed.
fn live_sinks() -> &'static Mutex<HashSet<usize>> {
    static LIVE: OnceLock<Mutex<HashSet<usize>>> = OnceLock::new();
    LIVE.get_or_init(Default::default)
}

/// Messages that arrived with an environment this master never gave out.
pub fn stray_messages() -> &'static Mutex<Vec<LogMsg>> {
    static STRAY: OnceLock<Mutex<Vec<LogMsg>>> = OnceLock::new();
    STRAY.get_or_init(Default::default)
}

fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings valid for the duration of the call.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// The logger. FMI declares fmi2CallbackLogger as variadic (printf style), and stable Rust
/// cannot define a variadic function. FullCar always calls the logger with the literal format
/// "%s" and exactly one `const char*` argument, so this non-variadic function with a sixth
/// `*const c_char` parameter receives the same arguments: on x86_64 System V (and AArch64
/// Linux) variadic and fixed integer/pointer arguments travel in the same registers in the
/// same order, and the callee may ignore %al (the vector-register count of a variadic call).
/// It is NOT compatible on Apple arm64, where variadic arguments go on the stack. The format
/// is checked before the argument is read: anything but "%s" is recorded without reading it.
unsafe extern "C" fn record_log(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    arg: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        let format = lossy(format);
        let message = if format == "%s" {
            lossy(arg)
        } else {
            String::from("<message not read: format is not \"%s\">")
        };
        let msg = LogMsg {
            instance: lossy(instance),
            status,
            category: lossy(category),
            format,
            message,
        };
        let live = live_sinks()
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .contains(&(env as usize));
        if live {
            // SAFETY: `env` is the address of a LogSink that is in `live_sinks`, i.e. owned by
            // an Arc that is still alive (it is removed from the set before it is dropped).
            let sink = unsafe { &*(env as *const LogSink) };
            sink.push(msg);
        } else {
            stray_messages()
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(msg);
        }
    });
}

/// The logger as the variadic type of fmi2CallbackFunctions (see [`record_log`]).
pub fn logger_fn() -> LoggerFn {
    // SAFETY: both are `extern "C"` function pointers of the same size; the calls FullCar makes
    // through the variadic type are ABI-compatible with `record_log` (see its comment).
    unsafe { std::mem::transmute::<FixedLoggerFn, LoggerFn>(record_log) }
}

/// A LogSink registered as a live componentEnvironment; unregistered when dropped.
pub struct Env {
    pub sink: Arc<LogSink>,
}

impl Env {
    pub fn new() -> Env {
        let sink = Arc::new(LogSink::default());
        live_sinks()
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(Arc::as_ptr(&sink) as usize);
        Env { sink }
    }

    pub fn ptr(&self) -> *mut c_void {
        Arc::as_ptr(&self.sink) as *mut c_void
    }

    pub fn callbacks(&self) -> CallbackFunctions {
        CallbackFunctions {
            logger: Some(logger_fn()),
            allocate_memory: Some(libc::calloc),
            free_memory: Some(libc::free),
            step_finished: None,
            component_environment: self.ptr(),
        }
    }
}

impl Default for Env {
    fn default() -> Self {
        Env::new()
    }
}

impl Drop for Env {
    fn drop(&mut self) {
        live_sinks()
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .remove(&(Arc::as_ptr(&self.sink) as usize));
    }
}

// ------------------------------------------------------------------ an instance

pub fn guid() -> String {
    fullcar::model_description().guid()
}

/// A file URI of the directory that holds the library (FullCar does not read resources).
pub fn resource_uri() -> String {
    let dir = lib()
        .path
        .parent()
        .map(|p| p.to_path_buf())
        .unwrap_or_default();
    format!("file://{}", dir.display())
}

/// What fmi2Instantiate gets; `None` strings are passed as NULL.
pub struct InstantiateArgs<'a> {
    pub name: Option<&'a str>,
    pub fmu_type: c_int,
    pub guid: Option<String>,
    pub logging_on: bool,
}

impl Default for InstantiateArgs<'_> {
    fn default() -> Self {
        InstantiateArgs {
            name: Some("car"),
            fmu_type: CO_SIMULATION,
            guid: Some(guid()),
            logging_on: false,
        }
    }
}

/// One FMU instance. Not Send: an instance is driven from one thread, as FMI requires.
pub struct Fmu {
    c: Component,
    pub env: Env,
    /// our copy of the callbacks; scrubbed after instantiate to show that the FMU copied it
    _callbacks: Box<CallbackFunctions>,
}

/// Calls fmi2Instantiate: the instance, or NULL with the messages logged meanwhile.
pub fn try_instantiate(args: InstantiateArgs) -> Result<Fmu, Vec<LogMsg>> {
    let env = Env::new();
    let mut callbacks = Box::new(env.callbacks());
    let name = args
        .name
        .map(|n| CString::new(n).expect("name without NUL"));
    let guid = args
        .guid
        .map(|g| CString::new(g).expect("GUID without NUL"));
    let uri = CString::new(resource_uri()).expect("URI without NUL");
    let opt = |s: &Option<CString>| s.as_ref().map_or(std::ptr::null(), |s| s.as_ptr());
    // SAFETY: every pointer is NULL or a valid NUL-terminated string / struct that outlives the
    // call; the callbacks point to functions and an environment that stay alive while `env`
    // (moved into the Fmu) is.
    let c = unsafe {
        (lib().fns.fmi2Instantiate)(
            opt(&name),
            args.fmu_type,
            opt(&guid),
            uri.as_ptr(),
            &*callbacks,
            0,
            args.logging_on as c_int,
        )
    };
    // The FMU must have copied the struct: a later change of ours must not matter to it.
    *callbacks = CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    if c.is_null() {
        return Err(env.sink.take());
    }
    Ok(Fmu {
        c,
        env,
        _callbacks: callbacks,
    })
}

/// Value reference of a variable by name.
pub fn vr(name: &str) -> Vr {
    fullcar::fmi::vr(name).unwrap_or_else(|| panic!("no variable named {name}"))
}

fn ptr_or_null<T>(s: &[T]) -> *const T {
    if s.is_empty() {
        std::ptr::null()
    } else {
        s.as_ptr()
    }
}

fn mut_ptr_or_null<T>(s: &mut [T]) -> *mut T {
    if s.is_empty() {
        std::ptr::null_mut()
    } else {
        s.as_mut_ptr()
    }
}

impl Fmu {
    /// A co-simulation instance with the right GUID (panics if the FMU refuses).
    pub fn new(name: &str) -> Fmu {
        Self::with_logging(name, false)
    }

    pub fn with_logging(name: &str, logging_on: bool) -> Fmu {
        try_instantiate(InstantiateArgs {
            name: Some(name),
            logging_on,
            ..Default::default()
        })
        .unwrap_or_else(|msgs| panic!("fmi2Instantiate returned NULL: {msgs:#?}"))
    }

    pub fn raw(&self) -> Component {
        self.c
    }

    pub fn sink(&self) -> &LogSink {
        &self.env.sink
    }

    fn f(&self) -> &'static Fns {
        &lib().fns
    }

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> Status {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).expect("category without NUL"))
            .collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `c` is a live instance; `ptrs` holds `len` valid C strings (or is NULL, len 0).
        unsafe {
            (self.f().fmi2SetDebugLogging)(self.c, on as c_int, ptrs.len(), ptr_or_null(&ptrs))
        }
    }

    pub fn setup_experiment(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        // SAFETY: `c` is a live instance; plain values only.
        unsafe {
            (self.f().fmi2SetupExperiment)(
                self.c,
                tolerance.is_some() as c_int,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as c_int,
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_init(&self) -> Status {
        // SAFETY: `c` is a live instance.
        unsafe { (self.f().fmi2EnterInitializationMode)(self.c) }
    }

    pub fn exit_init(&self) -> Status {
        // SAFETY: `c` is a live instance.
        unsafe { (self.f().fmi2ExitInitializationMode)(self.c) }
    }

    pub fn terminate(&self) -> Status {
        // SAFETY: `c` is a live instance.
        unsafe { (self.f().fmi2Terminate)(self.c) }
    }

    pub fn reset(&self) -> Status {
        // SAFETY: `c` is a live instance.
        unsafe { (self.f().fmi2Reset)(self.c) }
    }

    pub fn do_step(&self, t: f64, h: f64) -> Status {
        // SAFETY: `c` is a live instance; plain values only.
        unsafe { (self.f().fmi2DoStep)(self.c, t, h, 1) }
    }

    pub fn cancel_step(&self) -> Status {
        // SAFETY: `c` is a live instance.
        unsafe { (self.f().fmi2CancelStep)(self.c) }
    }

    pub fn get_real(&self, vrs: &[Vr]) -> (Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: `c` is a live instance; both arrays have vrs.len() elements (NULL if 0).
        let s = unsafe {
            (self.f().fmi2GetReal)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                mut_ptr_or_null(&mut out),
            )
        };
        (s, out)
    }

    pub fn get_integer(&self, vrs: &[Vr]) -> (Status, Vec<c_int>) {
        let mut out = vec![i32::MIN; vrs.len()];
        // SAFETY: as in get_real.
        let s = unsafe {
            (self.f().fmi2GetInteger)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                mut_ptr_or_null(&mut out),
            )
        };
        (s, out)
    }

    pub fn get_boolean(&self, vrs: &[Vr]) -> (Status, Vec<c_int>) {
        let mut out = vec![-7; vrs.len()];
        // SAFETY: as in get_real.
        let s = unsafe {
            (self.f().fmi2GetBoolean)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                mut_ptr_or_null(&mut out),
            )
        };
        (s, out)
    }

    pub fn get_string(&self, vrs: &[Vr]) -> Status {
        let mut out = vec![std::ptr::null::<c_char>(); vrs.len()];
        // SAFETY: as in get_real; the returned pointers are not read.
        unsafe {
            (self.f().fmi2GetString)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                mut_ptr_or_null(&mut out),
            )
        }
    }

    pub fn set_real(&self, vrs: &[Vr], values: &[f64]) -> Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: `c` is a live instance; both arrays have vrs.len() elements (NULL if 0).
        unsafe { (self.f().fmi2SetReal)(self.c, ptr_or_null(vrs), vrs.len(), ptr_or_null(values)) }
    }

    pub fn set_integer(&self, vrs: &[Vr], values: &[c_int]) -> Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: as in set_real.
        unsafe {
            (self.f().fmi2SetInteger)(self.c, ptr_or_null(vrs), vrs.len(), ptr_or_null(values))
        }
    }

    pub fn set_boolean(&self, vrs: &[Vr], values: &[c_int]) -> Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: as in set_real.
        unsafe {
            (self.f().fmi2SetBoolean)(self.c, ptr_or_null(vrs), vrs.len(), ptr_or_null(values))
        }
    }

    pub fn set_string(&self, vrs: &[Vr], values: &[&str]) -> Status {
        assert_eq!(vrs.len(), values.len());
        let owned: Vec<CString> = values.iter().map(|v| CString::new(*v).unwrap()).collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: as in set_real; every string is NUL-terminated and outlives the call.
        unsafe { (self.f().fmi2SetString)(self.c, ptr_or_null(vrs), vrs.len(), ptr_or_null(&ptrs)) }
    }

    pub fn set_input_derivatives(&self, vrs: &[Vr], orders: &[c_int], values: &[f64]) -> Status {
        assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        // SAFETY: as in set_real, three arrays of vrs.len() elements.
        unsafe {
            (self.f().fmi2SetRealInputDerivatives)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                ptr_or_null(orders),
                ptr_or_null(values),
            )
        }
    }

    pub fn get_output_derivatives(&self, vrs: &[Vr], orders: &[c_int]) -> (Status, Vec<f64>) {
        assert_eq!(vrs.len(), orders.len());
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: as in get_real, three arrays of vrs.len() elements.
        let s = unsafe {
            (self.f().fmi2GetRealOutputDerivatives)(
                self.c,
                ptr_or_null(vrs),
                vrs.len(),
                ptr_or_null(orders),
                mut_ptr_or_null(&mut out),
            )
        };
        (s, out)
    }

    pub fn get_fmu_state(&self, state: &mut FmuState) -> Status {
        // SAFETY: `c` is a live instance; `state` is a valid FmuState slot.
        unsafe { (self.f().fmi2GetFMUstate)(self.c, state) }
    }

    /// SetFMUstate with any pointer value: the FMU checks it against the states it made and
    /// never dereferences a foreign one.
    pub fn set_fmu_state(&self, state: FmuState) -> Status {
        // SAFETY: `c` is a live instance; `state` is only compared by the FMU unless it made it.
        unsafe { (self.f().fmi2SetFMUstate)(self.c, state) }
    }

    pub fn free_fmu_state(&self, state: &mut FmuState) -> Status {
        // SAFETY: `c` is a live instance; `state` is a valid FmuState slot.
        unsafe { (self.f().fmi2FreeFMUstate)(self.c, state) }
    }

    pub fn get_status(&self, kind: c_int) -> (Status, c_int) {
        let mut v = -7;
        // SAFETY: `c` is a live instance; `v` is a valid out slot.
        let s = unsafe { (self.f().fmi2GetStatus)(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn get_real_status(&self, kind: c_int) -> (Status, f64) {
        let mut v = f64::NAN;
        // SAFETY: as in get_status.
        let s = unsafe { (self.f().fmi2GetRealStatus)(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn get_integer_status(&self, kind: c_int) -> (Status, c_int) {
        let mut v = -7;
        // SAFETY: as in get_status.
        let s = unsafe { (self.f().fmi2GetIntegerStatus)(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn get_boolean_status(&self, kind: c_int) -> (Status, c_int) {
        let mut v = -7;
        // SAFETY: as in get_status.
        let s = unsafe { (self.f().fmi2GetBooleanStatus)(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn get_string_status(&self, kind: c_int) -> Status {
        let mut v: *const c_char = std::ptr::null();
        // SAFETY: as in get_status; the string is not read.
        unsafe { (self.f().fmi2GetStringStatus)(self.c, kind, &mut v) }
    }

    // ---- FMU state serialization, directional derivatives

    /// fmi2SerializedFMUstateSize; the size is `usize::MAX` if the FMU did not write it.
    pub fn serialized_size(&self, state: FmuState) -> (Status, usize) {
        let mut n = usize::MAX;
        // SAFETY: `c` is a live instance; `state` is only compared by the FMU unless it made it;
        // `n` is a valid out slot.
        let s = unsafe { (self.f().fmi2SerializedFMUstateSize)(self.c, state, &mut n) };
        (s, n)
    }

    /// fmi2SerializeFMUstate into `buf` (size = buf.len(); NULL if empty).
    pub fn serialize_into(&self, state: FmuState, buf: &mut [u8]) -> Status {
        // SAFETY: `c` is a live instance; `buf` is writable for buf.len() bytes (or NULL with
        // size 0); `state` is only dereferenced by the FMU if it made it.
        unsafe {
            (self.f().fmi2SerializeFMUstate)(
                self.c,
                state,
                mut_ptr_or_null(buf) as *mut c_char,
                buf.len(),
            )
        }
    }

    /// SerializedFMUstateSize, then SerializeFMUstate: the blob, or the first failing status.
    pub fn serialize(&self, state: FmuState) -> Result<Vec<u8>, Status> {
        let (s, n) = self.serialized_size(state);
        if s != OK {
            return Err(s);
        }
        let mut buf = vec![0u8; n];
        match self.serialize_into(state, &mut buf) {
            OK => Ok(buf),
            s => Err(s),
        }
    }

    /// fmi2DeSerializeFMUstate from `bytes` (NULL if empty) into the slot `state`.
    pub fn deserialize(&self, bytes: &[u8], state: &mut FmuState) -> Status {
        // SAFETY: `c` is a live instance; `bytes` is readable for bytes.len() bytes (or NULL
        // with size 0); `state` is a valid FmuState slot.
        unsafe {
            (self.f().fmi2DeSerializeFMUstate)(
                self.c,
                ptr_or_null(bytes) as *const c_char,
                bytes.len(),
                state,
            )
        }
    }

    /// fmi2GetDirectionalDerivative with arrays of matching lengths (NULL if empty).
    pub fn get_directional_derivative(
        &self,
        unknown: &[Vr],
        known: &[Vr],
        dv_known: &[f64],
    ) -> (Status, Vec<f64>) {
        assert_eq!(known.len(), dv_known.len());
        let mut out = vec![f64::NAN; unknown.len()];
        // SAFETY: `c` is a live instance; every array has the length passed with it.
        let s = unsafe {
            (self.f().fmi2GetDirectionalDerivative)(
                self.c,
                ptr_or_null(unknown),
                unknown.len(),
                ptr_or_null(known),
                known.len(),
                ptr_or_null(dv_known),
                mut_ptr_or_null(&mut out),
            )
        };
        (s, out)
    }

    // ---- conveniences that assert fmi2OK

    /// One Real by name; asserts fmi2OK.
    #[track_caller]
    pub fn real(&self, name: &str) -> f64 {
        let (s, v) = self.get_real(&[vr(name)]);
        assert_eq!(s, OK, "fmi2GetReal({name}): {:#?}", self.sink().messages());
        v[0]
    }

    #[track_caller]
    pub fn integer(&self, name: &str) -> c_int {
        let (s, v) = self.get_integer(&[vr(name)]);
        assert_eq!(
            s,
            OK,
            "fmi2GetInteger({name}): {:#?}",
            self.sink().messages()
        );
        v[0]
    }

    #[track_caller]
    pub fn set(&self, name: &str, value: f64) {
        let s = self.set_real(&[vr(name)], &[value]);
        assert_eq!(
            s,
            OK,
            "fmi2SetReal({name} = {value}): {:#?}",
            self.sink().messages()
        );
    }

    #[track_caller]
    pub fn set_int(&self, name: &str, value: c_int) {
        let s = self.set_integer(&[vr(name)], &[value]);
        assert_eq!(
            s,
            OK,
            "fmi2SetInteger({name} = {value}): {:#?}",
            self.sink().messages()
        );
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: `c` came from fmi2Instantiate and is freed exactly once, here; the sink it
        // logs to is dropped after this (fields drop after `drop`).
        unsafe { (lib().fns.fmi2FreeInstance)(self.c) };
    }
}
