//! The logMessage callback of the FMI 3.0 test master: (status, category,
//! message) per instanceEnvironment; messages with an unknown environment are
//! kept apart ([`stray3`]).

use super::super::{lossy, Status};
use super::LogMessageFn;
use std::collections::HashSet;
use std::ffi::{c_char, c_void};
use std::sync::{Arc, Mutex, OnceLock};

/// One message of fmi3LogMessageCallback.
#[derive(Debug, Clone, PartialEq)]
pub struct Msg3 {
    pub status: Status,
    pub category: String,
    pub message: String,
}

impl Msg3 {
    /// Case-insensitive: does the message contain every word?
    pub fn mentions(&self, words: &[&str]) -> bool {
        let m = self.message.to_lowercase();
        words.iter().all(|w| m.contains(&w.to_lowercase()))
    }
}

/// The messages of one instanceEnvironment.
#[derive(Default)]
pub struct Sink3 {
    msgs: Mutex<Vec<Msg3>>,
}

impl Sink3 {
    pub fn messages(&self) -> Vec<Msg3> {
        self.msgs.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    pub fn take(&self) -> Vec<Msg3> {
        std::mem::take(&mut *self.msgs.lock().unwrap_or_else(|e| e.into_inner()))
    }

    pub fn clear(&self) {
        self.take();
    }
}

/// The environments alive: the callback only follows one of these.
fn live3() -> &'static Mutex<HashSet<usize>> {
    static LIVE: OnceLock<Mutex<HashSet<usize>>> = OnceLock::new();
    LIVE.get_or_init(Default::default)
}

/// Messages that came with an environment this master never gave out (or NULL).
pub fn stray3() -> &'static Mutex<Vec<Msg3>> {
    static STRAY: OnceLock<Mutex<Vec<Msg3>>> = OnceLock::new();
    STRAY.get_or_init(Default::default)
}

unsafe extern "C" fn record3(
    env: *mut c_void,
    status: Status,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        let msg = Msg3 {
            status,
            category: lossy(category),
            message: lossy(message),
        };
        let live = live3()
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .contains(&(env as usize));
        if live {
            // SAFETY: `env` is the address of a Sink3 in `live3`, owned by an Arc that is
            // alive (removed from the set before it is dropped).
            let sink = unsafe { &*(env as *const Sink3) };
            sink.msgs
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(msg);
        } else {
            stray3().lock().unwrap_or_else(|e| e.into_inner()).push(msg);
        }
    });
}

/// A Sink3 registered as a live instanceEnvironment; unregistered when dropped.
pub struct Env3 {
    pub sink: Arc<Sink3>,
}

impl Env3 {
    /// Not inlined, so that tools/valgrind.supp's harness-live-sinks-set (which names
    /// `common::*Env*::new`) covers this set too.
    #[inline(never)]
    pub fn new() -> Env3 {
        let sink = Arc::new(Sink3::default());
        live3()
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(Arc::as_ptr(&sink) as usize);
        Env3 { sink }
    }

    pub fn ptr(&self) -> *mut c_void {
        Arc::as_ptr(&self.sink) as *mut c_void
    }

    pub fn callback() -> Option<LogMessageFn> {
        Some(record3)
    }
}

impl Default for Env3 {
    fn default() -> Self {
        Env3::new()
    }
}

impl Drop for Env3 {
    fn drop(&mut self) {
        live3()
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .remove(&(Arc::as_ptr(&self.sink) as usize));
    }
}
