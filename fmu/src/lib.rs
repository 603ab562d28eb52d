//! The FMI 3.0 C interface of rollgen's FMUs (Model Exchange and Co-Simulation).
//!
//! Every function translates between C and [`rollgen::fmu::Core`], which holds the model and
//! its whole behaviour (tested in rollgen's own tests): no model logic is here. Each body
//! runs under `catch_unwind`, so a fault is an `fmi3Error` with a logged message, never an
//! unwinding into the importer; null instances and arrays of the wrong length are errors.
//! The functions of FMI 3.0 that rollgen's FMUs do not offer (other variable types, FMU
//! states, directional derivatives, clocks, Scheduled Execution) are exported, as the
//! standard asks, and return `fmi3Error` saying so.

#![allow(clippy::missing_safety_doc, clippy::too_many_arguments, non_snake_case)]

mod fmi2;
mod shared;

use rollgen::fmu::Core;
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

type Status = i32;
const OK: Status = 0;
const ERROR: Status = 3;
const FATAL: Status = 4;

type Vr = u32;
type Env = *mut c_void;
type Logger = Option<unsafe extern "C" fn(Env, Status, *const c_char, *const c_char)>;

const MARK: &str = rollgen::fmu::export::LIBRARY_MARK;

/// The text by which `rollgen fmu` knows this library for its own version's.
#[no_mangle]
#[used]
pub static ROLLGEN_FMU_RUNTIME: [u8; MARK.len()] = {
    let mut a = [0u8; MARK.len()];
    let b = MARK.as_bytes();
    let mut i = 0;
    while i < b.len() {
        a[i] = b[i];
        i += 1;
    }
    a
};

/// An instance: the model, how to log, and the importer's choices.
struct Instance {
    name: CString,
    env: Env,
    log: Logger,
    debug: bool,
    resources: std::path::PathBuf,
    token: String,
    core: Core,
    tol: Option<f64>,
}

impl Instance {
    fn log(&self, status: Status, category: &str, msg: &str) {
        if status == OK && !self.debug {
            return;
        }
        log_to(self.log, self.env, &self.name, status, category, msg);
    }
    fn fail(&self, msg: &str) -> Status {
        self.log(ERROR, "logStatusError", msg);
        ERROR
    }
    /// `fmi3OK`, or the error logged.
    fn done(&self, r: Result<(), String>) -> Status {
        r.map_or_else(|e| self.fail(&e), |()| OK)
    }
}

fn log_to(log: Logger, env: Env, name: &CStr, status: Status, category: &str, msg: &str) {
    let _ = name;
    if let Some(f) = log {
        let c = CString::new(category).unwrap_or_default();
        let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the importer's callback, called with valid C strings it may not keep.
        unsafe { f(env, status, c.as_ptr(), m.as_ptr()) };
    }
}

/// Run `f` on the instance, turning a panic into `fmi3Fatal` and a null instance into
/// `fmi3Error`.
unsafe fn with(inst: *mut c_void, f: impl FnOnce(&mut Instance) -> Status) -> Status {
    if inst.is_null() {
        return ERROR;
    }
    let ptr = inst as *mut Instance;
    match catch_unwind(AssertUnwindSafe(|| f(&mut *ptr))) {
        Ok(s) => s,
        Err(p) => {
            let what = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            (*ptr).log(
                FATAL,
                "logStatusFatal",
                &format!("internal error (a bug in rollgen): {what}"),
            );
            FATAL
        }
    }
}

/// A C array as a slice (empty for a null pointer with length 0).
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    (!p.is_null()).then(|| std::slice::from_raw_parts(p, n))
}
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    (!p.is_null()).then(|| std::slice::from_raw_parts_mut(p, n))
}
unsafe fn text(p: *const c_char) -> Option<String> {
    (!p.is_null()).then(|| CStr::from_ptr(p).to_string_lossy().into_owned())
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    inst: *mut c_void,
    on: bool,
    _n: usize,
    _c: *const *const c_char,
) -> Status {
    with(inst, |i| {
        i.debug = on;
        OK
    })
}

unsafe fn instantiate(
    name: *const c_char,
    token: *const c_char,
    resources: *const c_char,
    logging: bool,
    env: Env,
    log: Logger,
) -> *mut c_void {
    let name = text(name).unwrap_or_else(|| "rollgen".into());
    let cname = CString::new(name.replace('\0', " ")).unwrap_or_default();
    let made = catch_unwind(AssertUnwindSafe(|| -> Result<Instance, String> {
        let token = text(token).ok_or("the instantiation token is null")?;
        let res = text(resources)
            .ok_or("the resource path is null: rollgen's FMUs read their model from resources/")?;
        let res = res.strip_prefix("file://").map(str::to_string).unwrap_or(res);
        let core = Core::open(Path::new(&res), &token)?;
        Ok(Instance {
            name: cname.clone(),
            env,
            log,
            debug: logging,
            resources: res.into(),
            token,
            core,
            tol: None,
        })
    }));
    match made {
        Ok(Ok(i)) => Box::into_raw(Box::new(i)) as *mut c_void,
        Ok(Err(e)) => {
            log_to(log, env, &cname, ERROR, "logStatusError", &e);
            std::ptr::null_mut()
        }
        Err(_) => {
            log_to(
                log,
                env,
                &cname,
                FATAL,
                "logStatusFatal",
                "internal error while instantiating (a bug in rollgen)",
            );
            std::ptr::null_mut()
        }
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    name: *const c_char,
    token: *const c_char,
    resources: *const c_char,
    _visible: bool,
    logging: bool,
    env: Env,
    log: Logger,
) -> *mut c_void {
    instantiate(name, token, resources, logging, env, log)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    name: *const c_char,
    token: *const c_char,
    resources: *const c_char,
    _visible: bool,
    logging: bool,
    _event_mode: bool,
    _early_return: bool,
    _required: *const Vr,
    _n_required: usize,
    env: Env,
    log: Logger,
    _update: *const c_void,
) -> *mut c_void {
    instantiate(name, token, resources, logging, env, log)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    name: *const c_char,
    _token: *const c_char,
    _resources: *const c_char,
    _visible: bool,
    _logging: bool,
    env: Env,
    log: Logger,
    _clock: *const c_void,
    _lock: *const c_void,
    _unlock: *const c_void,
) -> *mut c_void {
    let n = CString::new(text(name).unwrap_or_default().replace('\0', " ")).unwrap_or_default();
    log_to(
        log,
        env,
        &n,
        ERROR,
        "logStatusError",
        "rollgen's FMUs offer Model Exchange and Co-Simulation, not Scheduled Execution",
    );
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(inst: *mut c_void) {
    if !inst.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(inst as *mut Instance))));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    inst: *mut c_void,
    tol_defined: bool,
    tol: f64,
    start: f64,
    _stop_defined: bool,
    _stop: f64,
) -> Status {
    with(inst, |i| {
        match shared::setup(&mut i.core, tol_defined.then_some(tol), start) {
            Ok(t) => {
                i.tol = t.or(i.tol);
                OK
            }
            Err(e) => i.fail(&e),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(inst: *mut c_void) -> Status {
    with(inst, |i| match i.core.initialize() {
        Ok(()) => OK,
        Err(e) => i.fail(&e),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(inst: *mut c_void) -> Status {
    with(inst, |_| OK)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(inst: *mut c_void) -> Status {
    with(inst, |_| OK)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(inst: *mut c_void) -> Status {
    with(inst, |i| match Core::open(&i.resources, &i.token) {
        Ok(c) => {
            i.core = c;
            i.tol = None;
            OK
        }
        Err(e) => i.fail(&e),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    inst: *mut c_void,
    vr: *const Vr,
    nvr: usize,
    values: *mut f64,
    nvalues: usize,
) -> Status {
    with(inst, |i| {
        if nvr != nvalues {
            return i.fail(&format!("fmi3GetFloat64: {nvr} value references but room for {nvalues} values (every variable is a scalar)"));
        }
        {
            let r = shared::get_reals(&mut i.core, "fmi3GetFloat64", vr, nvr, values);
            i.done(r)
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    inst: *mut c_void,
    vr: *const Vr,
    nvr: usize,
    values: *const f64,
    nvalues: usize,
) -> Status {
    with(inst, |i| {
        if nvr != nvalues {
            return i.fail(&format!(
                "fmi3SetFloat64: {nvr} value references but {nvalues} values (every variable is a scalar)"
            ));
        }
        {
            let r = shared::set_reals(&mut i.core, "fmi3SetFloat64", vr, nvr, values);
            i.done(r)
        }
    })
}

/// The typed getters and setters of the types rollgen's FMUs have no variables of: an
/// empty call is fine, any value reference is an error.
macro_rules! no_variables {
    ($($get:ident $set:ident $t:ty, $what:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $get(inst: *mut c_void, _vr: *const Vr, nvr: usize, _v: *mut $t, _n: usize) -> Status {
            with(inst, |i| if nvr == 0 { OK } else { i.fail(concat!("this FMU has no ", $what, " variables")) })
        }
        #[no_mangle]
        pub unsafe extern "C" fn $set(inst: *mut c_void, _vr: *const Vr, nvr: usize, _v: *const $t, _n: usize) -> Status {
            with(inst, |i| if nvr == 0 { OK } else { i.fail(concat!("this FMU has no ", $what, " variables")) })
        }
    )*};
}
no_variables! {
    fmi3GetFloat32 fmi3SetFloat32 f32, "Float32";
    fmi3GetInt8 fmi3SetInt8 i8, "Int8";
    fmi3GetUInt8 fmi3SetUInt8 u8, "UInt8";
    fmi3GetInt16 fmi3SetInt16 i16, "Int16";
    fmi3GetUInt16 fmi3SetUInt16 u16, "UInt16";
    fmi3GetInt32 fmi3SetInt32 i32, "Int32";
    fmi3GetUInt32 fmi3SetUInt32 u32, "UInt32";
    fmi3GetInt64 fmi3SetInt64 i64, "Int64";
    fmi3GetUInt64 fmi3SetUInt64 u64, "UInt64";
    fmi3GetBoolean fmi3SetBoolean bool, "Boolean";
    fmi3GetString fmi3SetString *const c_char, "String";
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    inst: *mut c_void,
    _vr: *const Vr,
    nvr: usize,
    _s: *mut usize,
    _v: *mut *const u8,
    _n: usize,
) -> Status {
    with(inst, |i| {
        if nvr == 0 {
            OK
        } else {
            i.fail("this FMU has no Binary variables")
        }
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    inst: *mut c_void,
    _vr: *const Vr,
    nvr: usize,
    _s: *const usize,
    _v: *const *const u8,
    _n: usize,
) -> Status {
    with(inst, |i| {
        if nvr == 0 {
            OK
        } else {
            i.fail("this FMU has no Binary variables")
        }
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3GetClock(
    inst: *mut c_void,
    _vr: *const Vr,
    nvr: usize,
    _v: *mut bool,
) -> Status {
    with(inst, |i| {
        if nvr == 0 {
            OK
        } else {
            i.fail("this FMU has no clocks")
        }
    })
}
#[no_mangle]
pub unsafe extern "C" fn fmi3SetClock(
    inst: *mut c_void,
    _vr: *const Vr,
    nvr: usize,
    _v: *const bool,
) -> Status {
    with(inst, |i| {
        if nvr == 0 {
            OK
        } else {
            i.fail("this FMU has no clocks")
        }
    })
}

/// Functions of FMI 3.0 rollgen's FMUs do not offer (their capability flags say so).
macro_rules! unsupported {
    ($($f:ident ( $($a:ident : $t:ty),* );)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $f(inst: *mut c_void, $($a: $t),*) -> Status {
            $(let _ = $a;)*
            with(inst, |i| i.fail(concat!(stringify!($f), " is not offered by rollgen's FMUs")))
        }
    )*};
}
unsupported! {
    fmi3GetNumberOfVariableDependencies(vr: Vr, n: *mut usize);
    fmi3GetVariableDependencies(dep: Vr, e: *mut usize, ind: *mut Vr, ei: *mut usize, k: *mut i32, n: usize);
    fmi3GetFMUState(s: *mut *mut c_void);
    fmi3SetFMUState(s: *mut c_void);
    fmi3FreeFMUState(s: *mut *mut c_void);
    fmi3SerializedFMUStateSize(s: *mut c_void, n: *mut usize);
    fmi3SerializeFMUState(s: *mut c_void, b: *mut u8, n: usize);
    fmi3DeserializeFMUState(b: *const u8, n: usize, s: *mut *mut c_void);
    fmi3GetDirectionalDerivative(u: *const Vr, nu: usize, k: *const Vr, nk: usize, s: *const f64, ns: usize, o: *mut f64, no: usize);
    fmi3GetAdjointDerivative(u: *const Vr, nu: usize, k: *const Vr, nk: usize, s: *const f64, ns: usize, o: *mut f64, no: usize);
    fmi3EnterConfigurationMode();
    fmi3ExitConfigurationMode();
    fmi3GetIntervalDecimal(vr: *const Vr, n: usize, iv: *mut f64, q: *mut i32);
    fmi3GetIntervalFraction(vr: *const Vr, n: usize, c: *mut u64, r: *mut u64, q: *mut i32);
    fmi3GetShiftDecimal(vr: *const Vr, n: usize, s: *mut f64);
    fmi3GetShiftFraction(vr: *const Vr, n: usize, c: *mut u64, r: *mut u64);
    fmi3SetIntervalDecimal(vr: *const Vr, n: usize, iv: *const f64);
    fmi3SetIntervalFraction(vr: *const Vr, n: usize, c: *const u64, r: *const u64);
    fmi3SetShiftDecimal(vr: *const Vr, n: usize, s: *const f64);
    fmi3SetShiftFraction(vr: *const Vr, n: usize, c: *const u64, r: *const u64);
    fmi3EvaluateDiscreteStates();
    fmi3GetOutputDerivatives(vr: *const Vr, n: usize, o: *const i32, v: *mut f64, nv: usize);
    fmi3ActivateModelPartition(clock: Vr, t: f64);
}

#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    inst: *mut c_void,
    need_update: *mut bool,
    terminate: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_defined: *mut bool,
    next_time: *mut f64,
) -> Status {
    with(inst, |_| {
        for p in [
            need_update,
            terminate,
            nominals_changed,
            values_changed,
            next_defined,
        ] {
            if !p.is_null() {
                *p = false;
            }
        }
        if !next_time.is_null() {
            *next_time = 0.0;
        }
        OK
    })
}

// Model Exchange.

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(inst: *mut c_void) -> Status {
    with(inst, |_| OK)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    inst: *mut c_void,
    _no_set: bool,
    enter_event: *mut bool,
    terminate: *mut bool,
) -> Status {
    with(inst, |_| {
        for p in [enter_event, terminate] {
            if !p.is_null() {
                *p = false;
            }
        }
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetTime(inst: *mut c_void, t: f64) -> Status {
    with(inst, |i| {
        let r = shared::set_time(&mut i.core, "fmi3SetTime", t);
        i.done(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(inst: *mut c_void, x: *const f64, n: usize) -> Status {
    with(inst, |i| {
        let r = shared::set_states(&mut i.core, "fmi3SetContinuousStates", x, n);
        i.done(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStates(inst: *mut c_void, x: *mut f64, n: usize) -> Status {
    with(inst, |i| {
        let r = shared::get_states(&i.core, "fmi3GetContinuousStates", x, n);
        i.done(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    inst: *mut c_void,
    dx: *mut f64,
    n: usize,
) -> Status {
    with(inst, |i| {
        let r = shared::derivatives(&mut i.core, "fmi3GetContinuousStateDerivatives", dx, n);
        i.done(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    inst: *mut c_void,
    x: *mut f64,
    n: usize,
) -> Status {
    with(inst, |i| {
        let r = shared::nominals(&i.core, "fmi3GetNominalsOfContinuousStates", x, n);
        i.done(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(inst: *mut c_void, _e: *mut f64, n: usize) -> Status {
    with(inst, |i| {
        if n == 0 {
            OK
        } else {
            i.fail("this FMU has no event indicators")
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(inst: *mut c_void, n: *mut usize) -> Status {
    with(inst, |_| {
        if !n.is_null() {
            *n = 0;
        }
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(inst: *mut c_void, n: *mut usize) -> Status {
    with(inst, |i| {
        if n.is_null() {
            return i.fail("fmi3GetNumberOfContinuousStates: a null pointer");
        }
        *n = i.core.n_states();
        OK
    })
}

// Co-Simulation.

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(inst: *mut c_void) -> Status {
    with(inst, |_| OK)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    inst: *mut c_void,
    t: f64,
    h: f64,
    _no_set: bool,
    event_needed: *mut bool,
    terminate: *mut bool,
    early: *mut bool,
    last: *mut f64,
) -> Status {
    with(inst, |i| {
        for p in [event_needed, terminate, early] {
            if !p.is_null() {
                *p = false;
            }
        }
        let tol = i.tol;
        let r = shared::step(&mut i.core, "fmi3DoStep", t, h, tol);
        if !last.is_null() {
            *last = i.core.t;
        }
        match r {
            Ok(None) => OK,
            Ok(Some(reason)) => {
                i.log(
                    OK,
                    "logEvents",
                    &format!("t = {} s: {reason}; the simulation ends", i.core.t),
                );
                for p in [terminate, early] {
                    if !p.is_null() {
                        *p = true;
                    }
                }
                OK
            }
            Err(e) => i.fail(&e),
        }
    })
}
