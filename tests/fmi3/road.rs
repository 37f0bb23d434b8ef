//! Road.fmu's library (crates/road_fmu, `libroad_fmu.so`, built by
//! `cargo test --workspace` or `cargo build -p road_fmu`) through FMI 3.0:
//! all 75 symbols, a co-simulation run bit-identical to its FMI 2.0 run, and
//! Road feeding FullCar (Road's z_* outputs into FullCar's road_in_* with
//! road_mode = 0, both in FMI 3.0) equal to the bit to the same coupling in
//! FMI 2.0.
//!
//! Run: `cargo test --release --workspace --test fmi3 -- road::` (or build road_fmu first).

use crate::common::fmi3::*;
use crate::common::helpers::*;
use crate::common::*;
use std::ffi::CString;
use std::sync::OnceLock;

const ROAD_FILE: &str = "libroad_fmu.so";

/// Road's library: its FMI 2.0 and FMI 3.0 functions.
struct RoadLib {
    fns2: Fns,
    fns3: &'static Fns3,
}

// SAFETY: as for crate::common::Lib: immutable function pointers of a library never unloaded.
unsafe impl Send for RoadLib {}
// SAFETY: as for Send.
unsafe impl Sync for RoadLib {}

fn road_lib() -> &'static RoadLib {
    static LIB: OnceLock<RoadLib> = OnceLock::new();
    LIB.get_or_init(|| {
        let exe = std::env::current_exe().expect("the test executable");
        let deps = exe.parent().expect("target/<profile>/deps");
        let path = [deps.join(ROAD_FILE), deps.join("..").join(ROAD_FILE)]
            .into_iter()
            .find(|p| p.exists())
            .unwrap_or_else(|| {
                panic!(
                    "{ROAD_FILE} is not built next to {}: `cargo test --workspace` or \
                     `cargo build --release -p road_fmu` builds it",
                    deps.display()
                )
            });
        let c_path = CString::new(path.to_string_lossy().as_bytes()).unwrap();
        // SAFETY: a NUL-terminated path; the library has no initializers.
        let handle = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        assert!(!handle.is_null(), "dlopen({}) failed", path.display());
        let lib = RoadLib {
            fns2: Fns::resolve(handle).unwrap_or_else(|e| panic!("{e}")),
            fns3: Box::leak(Box::new(
                Fns3::resolve(handle).unwrap_or_else(|e| panic!("{e}")),
            )),
        };
        // a stale library has another GUID: say so at once
        let probe = try_instantiate3(
            lib.fns3,
            Kind3::CoSimulation,
            Args3 {
                token: Some(road_guid()),
                ..Default::default()
            },
        );
        assert!(
            probe.is_ok(),
            "{} is not a build of these sources: {:?}",
            path.display(),
            probe.err()
        );
        lib
    })
}

fn road_guid() -> String {
    road::fmu::model_description().guid()
}

fn rvr(name: &str) -> Vr {
    road::fmu::vr(name).unwrap_or_else(|| panic!("Road has no variable {name}"))
}

const Z: [&str; 4] = ["z_fl", "z_fr", "z_rl", "z_rr"];

fn road_outputs() -> Vec<Vr> {
    Z.iter().chain(&["x_front"]).map(|n| rvr(n)).collect()
}

/// A Road co-simulation instance of FMI 2.0, through Road's own fmi2 functions.
struct Road2 {
    c: Component,
    env: Env,
}

impl Road2 {
    fn new() -> Road2 {
        let env = Env::new();
        let callbacks = env.callbacks();
        let guid = CString::new(road_guid()).unwrap();
        let f = &road_lib().fns2;
        // SAFETY: valid strings and callbacks that outlive the call (the FMU copies them).
        let c = unsafe {
            (f.fmi2Instantiate)(
                c"road2".as_ptr(),
                CO_SIMULATION,
                guid.as_ptr(),
                c"file:///".as_ptr(),
                &callbacks,
                0,
                0,
            )
        };
        assert!(!c.is_null(), "{:#?}", env.sink.take());
        let road = Road2 { c, env };
        let (f, c) = (&road_lib().fns2, road.c);
        // SAFETY: `c` is the live instance just made; plain values and one-element arrays.
        unsafe {
            assert_eq!((f.fmi2SetInteger)(c, &rvr("road_kind"), 1, &2), OK);
            assert_eq!((f.fmi2SetupExperiment)(c, 1, 1e-6, 0.0, 1, 20.0), OK);
            assert_eq!((f.fmi2EnterInitializationMode)(c), OK);
            assert_eq!(
                (f.fmi2ExitInitializationMode)(c),
                OK,
                "{:#?}",
                road.env.sink.messages()
            );
        }
        road
    }

    fn outputs(&self) -> Vec<f64> {
        let vrs = road_outputs();
        let mut v = vec![f64::NAN; vrs.len()];
        // SAFETY: live instance; both arrays have vrs.len() elements.
        let s = unsafe {
            (road_lib().fns2.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr())
        };
        assert_eq!(s, OK);
        v
    }

    fn step(&self, t: f64, h: f64) {
        // SAFETY: live instance.
        assert_eq!(unsafe { (road_lib().fns2.fmi2DoStep)(self.c, t, h, 1) }, OK);
    }
}

impl Drop for Road2 {
    fn drop(&mut self) {
        // SAFETY: freed once, here.
        unsafe { (road_lib().fns2.fmi2FreeInstance)(self.c) };
    }
}

fn road3() -> Fmu3 {
    let r = Fmu3::of(road_lib().fns3, Kind3::CoSimulation, "road3", road_guid());
    ok3(
        &r,
        r.set_i32(&[rvr("road_kind")], &[2]),
        "fmi3SetInt32(road_kind)",
    );
    r.initialize();
    r
}

fn outputs3(r: &Fmu3) -> Vec<f64> {
    let (s, v) = r.get_f64(&road_outputs());
    ok3(r, s, "fmi3GetFloat64(Road outputs)");
    v
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn road_exports_all_75_fmi3_functions_and_runs_as_in_fmi2_to_the_bit() {
    let lib = road_lib();
    assert_eq!(FUNCTION_NAMES_3.len(), 75);
    // SAFETY: fmi3GetVersion returns a static string.
    assert_eq!(static_str(unsafe { (lib.fns3.fmi3GetVersion)() }), "3.0");
    let (r2, r3) = (Road2::new(), road3());
    // Road declares no continuous states and no event indicators
    let me = Fmu3::of(lib.fns3, Kind3::ModelExchange, "road-me", road_guid());
    assert_eq!((me.n_states(), me.n_indicators()), ((OK, 0), (OK, 0)));
    let (mut trace2, mut trace3) = (Vec::new(), Vec::new());
    for i in 0..2000 {
        let t = i as f64 * H;
        r2.step(t, H);
        r3.run_h(t, H, 1);
        trace2.extend(bits(&r2.outputs()));
        trace3.extend(bits(&outputs3(&r3)));
    }
    assert_eq!(
        trace2, trace3,
        "Road's outputs over 2 s, FMI 2.0 vs FMI 3.0"
    );
    assert!(
        r2.outputs().iter().take(4).any(|&z| z != 0.0),
        "the road is not flat"
    );
    // a FullCar token is not Road's
    let wrong = try_instantiate3(lib.fns3, Kind3::CoSimulation, Args3::default());
    assert!(wrong.is_err(), "Road accepts FullCar's instantiationToken");
}

/// Road → FullCar at every communication point: Road's z_* at t are FullCar's
/// road_in_* for the step from t. `two`: the same in FMI 2.0. Every Real of
/// FullCar after `n` steps.
fn coupled3(n: usize) -> Vec<(&'static str, u64)> {
    let road = road3();
    let car = Fmu3::cs("car3");
    car.set_int("road_mode", 0);
    car.initialize();
    let inputs: Vec<Vr> = ["road_in_fl", "road_in_fr", "road_in_rl", "road_in_rr"]
        .map(vr)
        .to_vec();
    for i in 0..n {
        let t = i as f64 * H;
        let z = outputs3(&road);
        ok3(
            &car,
            car.set_f64(&inputs, &z[..4]),
            "fmi3SetFloat64(road_in_*)",
        );
        car.run_h(t, H, 1);
        road.run_h(t, H, 1);
    }
    let vrs = vrs_of("Real", None);
    let (s, v) = car.get_f64(&vrs);
    ok3(&car, s, "fmi3GetFloat64");
    vrs.iter().map(|&r| name_of(r)).zip(bits(&v)).collect()
}

fn coupled2(n: usize) -> Vec<(&'static str, u64)> {
    let road = Road2::new();
    let car = Fmu::new("car2");
    car.set_int("road_mode", 0);
    initialize(&car);
    let inputs: Vec<Vr> = ["road_in_fl", "road_in_fr", "road_in_rl", "road_in_rr"]
        .map(vr)
        .to_vec();
    for i in 0..n {
        let t = i as f64 * H;
        let z = road.outputs();
        ok(
            &car,
            car.set_real(&inputs, &z[..4]),
            "fmi2SetReal(road_in_*)",
        );
        run(&car, t, 1);
        road.step(t, H);
    }
    let vrs = vrs_of("Real", None);
    let (s, v) = car.get_real(&vrs);
    ok(&car, s, "fmi2GetReal");
    vrs.iter().map(|&r| name_of(r)).zip(bits(&v)).collect()
}

#[test]
fn road_feeding_fullcar_in_fmi3_is_the_fmi2_coupling_to_the_bit() {
    let (two, three) = (coupled2(3000), coupled3(3000));
    assert_same(&two, &three, "Road -> FullCar, 3 s, FMI 2.0 vs FMI 3.0");
    let z = three
        .iter()
        .find(|(n, _)| *n == "z_u_fl")
        .map(|(_, b)| f64::from_bits(*b));
    assert!(
        z.is_some_and(|z| z != 0.0 && z.is_finite()),
        "the wheel moved: z_u_fl = {z:?}"
    );
}
