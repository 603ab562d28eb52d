//! The FMI 2.0 C interface (Model Exchange and Co-Simulation), for importers that read only
//! 2.0 (Simulink's FMU block, older tools): the same [`Core`] as FMI 3.0, other types and
//! calling conventions (`fmi2Boolean` is an `int`, the logger is variadic, the resources are a
//! `file://` URI). A `[[stop]]` ending a Co-Simulation step is `fmi2Discard` with
//! `fmi2Terminated` true, as the standard has it.

use super::{shared, text};
use rollgen::fmu::Core;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

type Status = c_int;
const OK: Status = 0;
const DISCARD: Status = 2;
const ERROR: Status = 3;
const FATAL: Status = 4;
type Boolean = c_int;
type Logger =
    Option<unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...)>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Callbacks {
    logger: Logger,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    env: *mut c_void,
}

/// `fmi2EventInfo`.
#[repr(C)]
pub struct EventInfo {
    new_discrete_states_needed: Boolean,
    terminate_simulation: Boolean,
    nominals_changed: Boolean,
    values_changed: Boolean,
    next_event_time_defined: Boolean,
    next_event_time: f64,
}

struct Instance {
    name: CString,
    log: Logger,
    env: *mut c_void,
    debug: bool,
    resources: PathBuf,
    token: String,
    core: Core,
    tol: Option<f64>,
    terminated: bool,
}

fn log_to(log: Logger, env: *mut c_void, name: &CStr, status: Status, category: &str, msg: &str) {
    if let Some(f) = log {
        let c = CString::new(category).unwrap_or_default();
        let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the importer's printf-style logger, given "%s" and our text.
        unsafe { f(env, name.as_ptr(), status, c.as_ptr(), c"%s".as_ptr(), m.as_ptr()) };
    }
}

impl Instance {
    fn fail(&self, msg: &str) -> Status {
        log_to(self.log, self.env, &self.name, ERROR, "logStatusError", msg);
        ERROR
    }
    /// `fmi2OK`, or the error logged.
    fn done(&self, r: Result<(), String>) -> Status {
        r.map_or_else(|e| self.fail(&e), |()| OK)
    }
    fn info(&self, msg: &str) {
        if self.debug {
            log_to(self.log, self.env, &self.name, OK, "logEvents", msg);
        }
    }
}

unsafe fn with(c: *mut c_void, f: impl FnOnce(&mut Instance) -> Status) -> Status {
    if c.is_null() {
        return ERROR;
    }
    let ptr = c as *mut Instance;
    match catch_unwind(AssertUnwindSafe(|| f(&mut *ptr))) {
        Ok(s) => s,
        Err(_) => {
            let i = &*ptr;
            log_to(
                i.log,
                i.env,
                &i.name,
                FATAL,
                "logStatusFatal",
                "internal error (a bug in rollgen)",
            );
            FATAL
        }
    }
}

use rollgen::fmu::path_of_uri as path_of;

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    on: Boolean,
    _n: usize,
    _cats: *const *const c_char,
) -> Status {
    with(c, |i| {
        i.debug = on != 0;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    name: *const c_char,
    kind: c_int,
    guid: *const c_char,
    resources: *const c_char,
    functions: *const Callbacks,
    _visible: Boolean,
    logging: Boolean,
) -> *mut c_void {
    let (log, env) = if functions.is_null() {
        (None, std::ptr::null_mut())
    } else {
        ((*functions).logger, (*functions).env)
    };
    let cname =
        CString::new(text(name).unwrap_or_else(|| "rollgen".into()).replace('\0', " ")).unwrap_or_default();
    let made = catch_unwind(AssertUnwindSafe(|| -> Result<Instance, String> {
        if kind != 0 && kind != 1 {
            return Err(format!(
                "fmi2Instantiate: fmuType {kind} is neither Model Exchange (0) nor Co-Simulation (1)"
            ));
        }
        let token = text(guid).ok_or("the GUID is null")?;
        let uri = text(resources)
            .ok_or("the resource location is null: rollgen's FMUs read their model from resources/")?;
        let res = path_of(&uri);
        let core = Core::open(&res, &token)?;
        Ok(Instance {
            name: cname.clone(),
            log,
            env,
            debug: logging != 0,
            resources: res,
            token,
            core,
            tol: None,
            terminated: false,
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
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(c as *mut Instance))));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    tol_defined: Boolean,
    tol: f64,
    start: f64,
    _stop_defined: Boolean,
    _stop: f64,
) -> Status {
    with(c, |i| {
        match shared::setup(&mut i.core, (tol_defined != 0).then_some(tol), start) {
            Ok(t) => {
                i.tol = t.or(i.tol);
                OK
            }
            Err(e) => i.fail(&e),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {
    with(c, |_| OK)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {
    with(c, |i| match i.core.initialize() {
        Ok(()) => OK,
        Err(e) => i.fail(&e),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Status {
    with(c, |_| OK)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Status {
    with(c, |i| match Core::open(&i.resources, &i.token) {
        Ok(core) => {
            i.core = core;
            i.tol = None;
            i.terminated = false;
            OK
        }
        Err(e) => i.fail(&e),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const u32, nvr: usize, values: *mut f64) -> Status {
    with(c, |i| {
        let r = shared::get_reals(&mut i.core, "fmi2GetReal", vr, nvr, values);
        i.done(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const f64,
) -> Status {
    with(c, |i| {
        let r = shared::set_reals(&mut i.core, "fmi2SetReal", vr, nvr, values);
        i.done(r)
    })
}

macro_rules! no_variables2 {
    ($($get:ident $set:ident $t:ty, $what:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $get(c: *mut c_void, _vr: *const u32, nvr: usize, _v: *mut $t) -> Status {
            with(c, |i| if nvr == 0 { OK } else { i.fail(concat!("this FMU has no ", $what, " variables")) })
        }
        #[no_mangle]
        pub unsafe extern "C" fn $set(c: *mut c_void, _vr: *const u32, nvr: usize, _v: *const $t) -> Status {
            with(c, |i| if nvr == 0 { OK } else { i.fail(concat!("this FMU has no ", $what, " variables")) })
        }
    )*};
}
no_variables2! {
    fmi2GetInteger fmi2SetInteger c_int, "Integer";
    fmi2GetBoolean fmi2SetBoolean Boolean, "Boolean";
    fmi2GetString fmi2SetString *const c_char, "String";
}

macro_rules! unsupported2 {
    ($($f:ident ( $($a:ident : $t:ty),* );)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $f(c: *mut c_void, $($a: $t),*) -> Status {
            $(let _ = $a;)*
            with(c, |i| i.fail(concat!(stringify!($f), " is not offered by rollgen's FMUs")))
        }
    )*};
}
unsupported2! {
    fmi2GetFMUstate(s: *mut *mut c_void);
    fmi2SetFMUstate(s: *mut c_void);
    fmi2FreeFMUstate(s: *mut *mut c_void);
    fmi2SerializedFMUstateSize(s: *mut c_void, n: *mut usize);
    fmi2SerializeFMUstate(s: *mut c_void, b: *mut u8, n: usize);
    fmi2DeSerializeFMUstate(b: *const u8, n: usize, s: *mut *mut c_void);
    fmi2GetDirectionalDerivative(u: *const u32, nu: usize, k: *const u32, nk: usize, dk: *const f64, du: *mut f64);
    fmi2SetRealInputDerivatives(vr: *const u32, n: usize, o: *const c_int, v: *const f64);
    fmi2GetRealOutputDerivatives(vr: *const u32, n: usize, o: *const c_int, v: *mut f64);
    fmi2CancelStep();
    fmi2GetStatus(k: c_int, s: *mut Status);
    fmi2GetIntegerStatus(k: c_int, v: *mut c_int);
    fmi2GetStringStatus(k: c_int, v: *mut *const c_char);
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, v: *mut f64) -> Status {
    with(c, |i| {
        // fmi2LastSuccessfulTime = 2.
        if kind != 2 || v.is_null() {
            return i.fail("fmi2GetRealStatus: only fmi2LastSuccessfulTime");
        }
        *v = i.core.t;
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, kind: c_int, v: *mut Boolean) -> Status {
    with(c, |i| {
        // fmi2Terminated = 3.
        if kind != 3 || v.is_null() {
            return i.fail("fmi2GetBooleanStatus: only fmi2Terminated");
        }
        *v = i.terminated as Boolean;
        OK
    })
}

// Model Exchange.

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(c: *mut c_void) -> Status {
    with(c, |_| OK)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: *mut c_void, info: *mut EventInfo) -> Status {
    with(c, |i| {
        if info.is_null() {
            return i.fail("fmi2NewDiscreteStates: a null event info");
        }
        *info = EventInfo {
            new_discrete_states_needed: 0,
            terminate_simulation: 0,
            nominals_changed: 0,
            values_changed: 0,
            next_event_time_defined: 0,
            next_event_time: 0.0,
        };
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: *mut c_void) -> Status {
    with(c, |_| OK)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: *mut c_void,
    _no_set: Boolean,
    enter: *mut Boolean,
    term: *mut Boolean,
) -> Status {
    with(c, |_| {
        for p in [enter, term] {
            if !p.is_null() {
                *p = 0;
            }
        }
        OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: *mut c_void, t: f64) -> Status {
    with(c, |i| {
        let r = shared::set_time(&mut i.core, "fmi2SetTime", t);
        i.done(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: *mut c_void, x: *const f64, n: usize) -> Status {
    with(c, |i| {
        let r = shared::set_states(&mut i.core, "fmi2SetContinuousStates", x, n);
        i.done(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: *mut c_void, x: *mut f64, n: usize) -> Status {
    with(c, |i| {
        let r = shared::get_states(&i.core, "fmi2GetContinuousStates", x, n);
        i.done(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDerivatives(c: *mut c_void, dx: *mut f64, n: usize) -> Status {
    with(c, |i| {
        let r = shared::derivatives(&mut i.core, "fmi2GetDerivatives", dx, n);
        i.done(r)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(c: *mut c_void, _e: *mut f64, n: usize) -> Status {
    with(c, |i| {
        if n == 0 {
            OK
        } else {
            i.fail("this FMU has no event indicators")
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(c: *mut c_void, x: *mut f64, n: usize) -> Status {
    with(c, |i| {
        let r = shared::nominals(&i.core, "fmi2GetNominalsOfContinuousStates", x, n);
        i.done(r)
    })
}

// Co-Simulation.

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_set: Boolean) -> Status {
    with(c, |i| {
        let tol = i.tol;
        match shared::step(&mut i.core, "fmi2DoStep", t, h, tol) {
            Ok(None) => OK,
            Ok(Some(reason)) => {
                i.info(&format!("t = {} s: {reason}; the simulation ends", i.core.t));
                i.terminated = true;
                DISCARD
            }
            Err(e) => i.fail(&e),
        }
    })
}
