//! Random FMI 3.0 call sequences (proptest, fixed seed) on co-simulation and
//! model-exchange instances of FullCar, against a shadow of the FMI 3.0
//! state machine: a call the state does not allow returns fmi3Error, any
//! fmi3Error (and only it, or fmi3Fatal) leaves the instance Terminated, a
//! call that succeeds moves it as the standard says, no fmi3OK read gives
//! a NaN, every message comes with its instanceEnvironment, nothing
//! crashes, and every instance (with its FMU states) can be freed.
//!
//! `cargo test --release --test fmi3 -- fuzz::`; FULLCAR_FUZZ3_CASES sets the
//! number of sequences per kind (default 300, 60 in a debug build).

use crate::common::fmi3::*;
use crate::common::helpers::vrs_of;
use crate::common::*;
use fullcar::sim::{N_INDICATORS, N_STATES};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum St {
    Instantiated,
    Init,
    Step,
    Discarded,
    Event,
    Continuous,
    Terminated,
}

use St::*;

#[derive(Debug, Clone)]
enum Op {
    EnterInit(Option<f64>),
    ExitInit,
    EnterEventMode,
    EnterContinuous,
    Update,
    Completed,
    SetTime(f64),
    SetStates(usize, f64),
    GetArrays(usize),
    DoStep(u8, f64),
    Terminate,
    Reset,
    SetInput(f64),
    SetParameter(f64),
    GetAll,
    SaveState,
    RestoreState,
    ReloadState(Option<usize>),
}

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(1e-3),
        Just(0.05),
        Just(-2.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(1e300),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    let n = prop_oneof![4 => Just(N_STATES), 1 => Just(0usize), 1 => Just(N_STATES + 1)];
    prop_oneof![
        3 => prop_oneof![Just(None), Just(Some(1e-6)), Just(Some(-1.0))].prop_map(Op::EnterInit),
        3 => Just(Op::ExitInit),
        2 => Just(Op::EnterEventMode),
        3 => Just(Op::EnterContinuous),
        3 => Just(Op::Update),
        3 => Just(Op::Completed),
        2 => value().prop_map(Op::SetTime),
        2 => (n.clone(), value()).prop_map(|(n, v)| Op::SetStates(n, v)),
        2 => n.prop_map(Op::GetArrays),
        6 => (0u8..3, prop_oneof![Just(1e-3), Just(0.02), Just(0.3), Just(-1e-3), Just(f64::NAN)])
            .prop_map(|(t, h)| Op::DoStep(t, h)),
        1 => Just(Op::Terminate),
        5 => Just(Op::Reset),
        2 => value().prop_map(Op::SetInput),
        1 => value().prop_map(Op::SetParameter),
        2 => Just(Op::GetAll),
        1 => Just(Op::SaveState),
        1 => Just(Op::RestoreState),
        1 => prop_oneof![Just(None), (0usize..200).prop_map(Some)].prop_map(Op::ReloadState),
    ]
}

/// One instance and its shadow.
struct Case {
    fmu: Fmu3,
    me: bool,
    st: St,
    t: f64,
    saved: Option<(FmuState, St, f64)>,
}

fn fail(msg: String) -> Result<(), TestCaseError> {
    Err(TestCaseError::fail(msg))
}

impl Case {
    /// The states `op` is legal in (FMI 3.0, as tests/fmi3/machine.rs tables them), for
    /// this kind of instance; `None`: refused whatever the state.
    fn legal(&self, op: &Op) -> Option<&'static [St]> {
        const ANY: &[St] = &[
            Instantiated,
            Init,
            Step,
            Discarded,
            Event,
            Continuous,
            Terminated,
        ];
        const ARRAYS: &[St] = &[Init, Event, Continuous, Terminated];
        let (me, cs) = (self.me, !self.me);
        match op {
            Op::EnterInit(_) => Some(&[Instantiated]),
            Op::ExitInit => Some(&[Init]),
            Op::EnterEventMode if me => Some(&[Continuous]),
            Op::EnterContinuous | Op::Update if me => Some(&[Event]),
            Op::Completed if me => Some(&[Continuous]),
            Op::SetTime(_) if me => Some(&[Event, Continuous]),
            Op::SetStates(..) if me => Some(&[Continuous]),
            Op::GetArrays(_) if me => Some(ARRAYS),
            Op::DoStep(..) if cs => Some(&[Step]),
            Op::Terminate => Some(&[Step, Discarded, Event, Continuous]),
            Op::SetInput(_) => Some(&[Instantiated, Init, Step, Event, Continuous]),
            Op::SetParameter(_) => Some(&[Instantiated, Init, Step, Event]),
            Op::Reset | Op::GetAll | Op::SaveState | Op::RestoreState | Op::ReloadState(_) => {
                Some(ANY)
            }
            _ => None,
        }
    }

    /// Makes the call; the status and, for fmi3OK, the state it leads to.
    fn call(&mut self, op: &Op) -> Result<(Status, St), TestCaseError> {
        let f = &self.fmu;
        let next = |s: Status, to: St| (s, to);
        Ok(match *op {
            Op::EnterInit(tol) => next(f.enter_init(tol, 0.0, Some(20.0)), Init),
            Op::ExitInit => next(f.exit_init(), if self.me { Event } else { Step }),
            Op::EnterEventMode => next(f.enter_event_mode(), Event),
            Op::EnterContinuous => next(f.enter_continuous_time_mode(), Continuous),
            Op::Update => {
                let (s, u) = f.update_discrete_states();
                if s == OK && u.next_event_time_defined && u.next_event_time.is_nan() {
                    fail(format!("nextEventTime NaN: {u:?}"))?;
                }
                next(s, self.st)
            }
            Op::Completed => next(f.completed_integrator_step().0, self.st),
            Op::SetTime(v) => next(f.set_time(self.t + v), self.st),
            Op::SetStates(n, v) => {
                let (_, mut x) = f.get_states(N_STATES);
                x.resize(n, v);
                if let Some(x0) = x.first_mut() {
                    *x0 += v;
                }
                next(f.set_states(&x), self.st)
            }
            Op::GetArrays(n) => {
                let mut worst = OK;
                for (s, v) in [f.get_states(n), f.get_derivatives(n), f.get_nominals(n)]
                    .into_iter()
                    .chain([f.get_event_indicators(n.min(N_INDICATORS))])
                {
                    if s == OK && v.iter().any(|x| x.is_nan()) {
                        fail(format!("a NaN with fmi3OK: {v:?}"))?;
                    }
                    if s != OK {
                        // the first error terminates; what follows is checked by the shadow
                        return Ok((s, self.st));
                    }
                    worst = worst.max(s);
                }
                next(worst, self.st)
            }
            Op::DoStep(which, h) => {
                let t = [self.t, 0.0, self.t + 1.0][which as usize];
                let (s, out) = f.do_step(t, h);
                if s == OK || s == DISCARD {
                    if out.event_handling_needed || out.early_return {
                        fail(format!("fmi3DoStep outputs {out:?}"))?;
                    }
                    if out.terminate_simulation != (s == DISCARD) {
                        fail(format!("terminateSimulation with status {s}: {out:?}"))?;
                    }
                    self.t = out.last_successful_time;
                }
                next(s, if s == DISCARD { Discarded } else { Step })
            }
            Op::Terminate => next(f.terminate(), Terminated),
            Op::Reset => {
                self.t = 0.0;
                next(f.reset(), Instantiated)
            }
            Op::SetInput(v) => next(f.set_f64(&[vr("road_in_fl")], &[v]), self.st),
            Op::SetParameter(v) => next(f.set_i32(&[vr("road_mode")], &[v as i32]), self.st),
            Op::GetAll => {
                let (s, v) = f.get_f64(&vrs_of("Real", None));
                if s == OK && v.iter().any(|x| x.is_nan()) {
                    fail("fmi3GetFloat64 gave a NaN with fmi3OK".into())?;
                }
                next(s, self.st)
            }
            Op::SaveState => {
                let mut slot = self.saved.map_or(std::ptr::null_mut(), |s| s.0);
                let s = f.get_fmu_state(&mut slot);
                if s == OK {
                    self.saved = Some((slot, self.st, self.t));
                }
                next(s, self.st)
            }
            Op::RestoreState => match self.saved {
                Some((p, st, t)) => {
                    let s = f.set_fmu_state(p);
                    if s == OK {
                        self.t = t;
                    }
                    next(s, st)
                }
                None => next(f.set_fmu_state(std::ptr::null_mut()), self.st),
            },
            Op::ReloadState(cut) => match self.saved {
                Some((p, _, _)) => {
                    let mut blob = f
                        .serialize(p)
                        .map_err(|s| TestCaseError::fail(format!("serialize: {s}")))?;
                    if let Some(c) = cut {
                        blob.truncate(c % blob.len());
                    }
                    let mut slot = p;
                    let s = f.deserialize(&blob, &mut slot);
                    if s == OK && slot != p {
                        fail("fmi3DeserializeFMUState did not reuse the slot".into())?;
                    }
                    next(s, self.st)
                }
                None => next(
                    f.deserialize(&[1, 2, 3], &mut std::ptr::null_mut()),
                    self.st,
                ),
            },
        })
    }

    fn apply(&mut self, op: &Op) -> Result<(), TestCaseError> {
        let legal = self.legal(op).is_some_and(|l| l.contains(&self.st));
        self.fmu.sink().clear();
        let (status, to) = self.call(op)?;
        let msgs = self.fmu.sink().take();
        if !legal && status != ERROR {
            return fail(format!(
                "{op:?} in {:?}: status {status}, fmi3Error expected",
                self.st
            ));
        }
        match status {
            OK | WARNING => self.st = to,
            DISCARD if matches!(op, Op::DoStep(..)) => self.st = Discarded,
            ERROR => {
                if !msgs.iter().any(|m| m.status == ERROR) {
                    return fail(format!("{op:?}: fmi3Error without a message"));
                }
                self.st = Terminated;
            }
            s => return fail(format!("{op:?} in {:?}: status {s}", self.st)),
        }
        Ok(())
    }

    /// Out of Terminated (most random calls end there): fmi3Reset and initialization.
    fn recover(&mut self) -> Result<(), TestCaseError> {
        if self.st != Terminated {
            return Ok(());
        }
        let f = &self.fmu;
        if f.reset() != OK || f.enter_init(Some(1e-6), 0.0, Some(20.0)) != OK || f.exit_init() != OK
        {
            return fail(format!(
                "no way out of Terminated: {:#?}",
                f.sink().messages()
            ));
        }
        self.st = if self.me { Event } else { Step };
        self.t = 0.0;
        Ok(())
    }

    fn finish(mut self) -> Result<(), TestCaseError> {
        // the shadow agrees with the instance: a function legal only in Terminated's
        // complement says the state's name when refused
        if self.st == Terminated {
            let s = self.fmu.exit_init();
            let named = self
                .fmu
                .sink()
                .take()
                .iter()
                .any(|m| m.mentions(&["state Terminated"]));
            if s != ERROR || !named {
                return fail("the shadow says Terminated, the instance does not".into());
            }
        }
        if let Some((mut p, _, _)) = self.saved.take() {
            if p.is_null() || self.fmu.free_fmu_state(&mut p) != OK {
                return fail("fmi3FreeFMUState of a state it made".into());
            }
        }
        Ok(())
    }
}

fn cases() -> u32 {
    std::env::var("FULLCAR_FUZZ3_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(if cfg!(debug_assertions) { 60 } else { 300 })
}

fn run(me: bool) {
    let config = Config {
        cases: cases(),
        failure_persistence: None,
        max_shrink_iters: 1000,
        ..Config::default()
    };
    let seed = [if me { 3u8 } else { 7u8 }; 32];
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed));
    let tally = std::cell::RefCell::new([0usize; 7]);
    let result = runner.run(
        &prop::collection::vec((prop::bool::weighted(0.6), op()), 1..30),
        |ops| {
            let fmu = if me {
                Fmu3::me("fuzz3")
            } else {
                Fmu3::cs("fuzz3")
            };
            let mut case = Case {
                fmu,
                me,
                st: Instantiated,
                t: 0.0,
                saved: None,
            };
            for (recover, op) in &ops {
                if *recover {
                    case.recover()?;
                }
                case.apply(op)?;
                tally.borrow_mut()[case.st as usize] += 1;
            }
            case.finish()?;
            if !stray3().lock().unwrap().is_empty() {
                return fail("a message came without its instanceEnvironment".into());
            }
            Ok(())
        },
    );
    println!(
        "fmi3 fuzz ({}): {} cases; shadow states seen {:?}",
        if me { "ME" } else { "CS" },
        cases(),
        tally.borrow()
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn random_fmi3_call_sequences_on_co_simulation_instances() {
    run(false);
}

#[test]
fn random_fmi3_call_sequences_on_model_exchange_instances() {
    run(true);
}
