//! The FMI 2.0 co-simulation C API (types as in `fmi2TypesPlatform.h` and
//! `fmi2FunctionTypes.h` of the standard).
//!
//! Every function checks its pointers, catches panics and reports errors through the
//! importer's logger. Features the model description does not declare (FMU state, directional
//! derivatives, input derivatives, asynchronous steps) return `fmi2Error` with a message.

#![allow(non_snake_case, non_camel_case_types, clippy::missing_safety_doc)]

use crate::FmuError;
use crate::config::Setup;
use crate::guard::{check_array, guarded, text, uri_to_path};
use crate::instance::Instance;
use std::ffi::{CString, c_char, c_int, c_uint, c_void};

/// `fmi2Component`
pub type fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`
pub type fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`
pub type fmi2FMUstate = *mut c_void;
/// `fmi2ValueReference`
pub type fmi2ValueReference = c_uint;
/// `fmi2Real`
pub type fmi2Real = f64;
/// `fmi2Integer`
pub type fmi2Integer = c_int;
/// `fmi2Boolean`
pub type fmi2Boolean = c_int;
/// `fmi2String`
pub type fmi2String = *const c_char;
/// `fmi2Byte`
pub type fmi2Byte = c_char;

/// `fmi2Status`
pub type fmi2Status = c_int;
/// fmi2OK
pub const OK: fmi2Status = 0;
/// fmi2Warning
pub const WARNING: fmi2Status = 1;
/// fmi2Discard
pub const DISCARD: fmi2Status = 2;
/// fmi2Error
pub const ERROR: fmi2Status = 3;
/// fmi2Fatal
pub const FATAL: fmi2Status = 4;

/// `fmi2Type`: fmi2ModelExchange = 0, fmi2CoSimulation = 1
pub type fmi2Type = c_int;
/// `fmi2StatusKind`
pub type fmi2StatusKind = c_int;

/// `fmi2CallbackLogger` (C-variadic)
pub type fmi2CallbackLogger =
    Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...)>;

/// `fmi2CallbackFunctions`
#[repr(C)]
pub struct fmi2CallbackFunctions {
    /// logger
    pub logger: fmi2CallbackLogger,
    /// allocateMemory
    pub allocateMemory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// freeMemory
    pub freeMemory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// stepFinished
    pub stepFinished: Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>,
    /// componentEnvironment
    pub componentEnvironment: fmi2ComponentEnvironment,
}

const MAGIC: u64 = 0x6576_746d_7366_6d32; // "evtmsfm2"

/// What an `fmi2Component` points to.
pub struct Component {
    magic: u64,
    name: CString,
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    logging_on: bool,
    inst: Instance,
}

impl crate::guard::Component for Component {
    fn is_valid(&self) -> bool {
        self.magic == MAGIC
    }
    fn log_error(&self, msg: &str) {
        self.log(ERROR, "logStatusError", msg);
    }
}

fn with(c: fmi2Component, call: &str, f: impl FnOnce(&mut Component) -> Result<fmi2Status, FmuError>) -> fmi2Status {
    crate::guard::with(c, call, ERROR, f)
}

impl Component {
    fn log(&self, status: fmi2Status, category: &str, msg: &str) {
        if status == OK && !self.logging_on {
            return;
        }
        if let Some(f) = self.logger {
            let cat = CString::new(category).unwrap_or_default();
            let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
            // the message goes through "%s": a '%' in it is not a format directive
            unsafe { f(self.env, self.name.as_ptr(), status, cat.as_ptr(), c"%s".as_ptr(), m.as_ptr()) };
        }
    }
}

/// `fmi2GetTypesPlatform`
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2SetDebugLogging`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    _nCategories: usize,
    _categories: *const fmi2String,
) -> fmi2Status {
    with(c, "fmi2SetDebugLogging", |comp| {
        comp.logging_on = loggingOn != 0;
        Ok(OK)
    })
}

/// `fmi2Instantiate`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let (logger, env) = if functions.is_null() {
        (None, std::ptr::null_mut())
    } else {
        let f = unsafe { &*functions };
        (f.logger, f.componentEnvironment)
    };
    let name = unsafe { text(instanceName) }.unwrap_or_default();
    let cname = CString::new(name.clone()).unwrap_or_default();
    let fail = |msg: &str| {
        if let Some(f) = logger {
            let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
            unsafe { f(env, cname.as_ptr(), ERROR, c"logStatusError".as_ptr(), c"%s".as_ptr(), m.as_ptr()) };
        }
        std::ptr::null_mut()
    };
    if instanceName.is_null() || name.is_empty() {
        return fail("fmi2Instantiate: instanceName is NULL or empty");
    }
    if fmuType != 1 {
        return fail("fmi2Instantiate: this FMU supports co-simulation only (fmuType = fmi2CoSimulation)");
    }
    let Some(guid) = (unsafe { text(fmuGUID) }) else { return fail("fmi2Instantiate: fmuGUID is NULL") };
    let Some(loc) = (unsafe { text(fmuResourceLocation) }) else {
        return fail("fmi2Instantiate: fmuResourceLocation is NULL");
    };
    let built = guarded(|| Setup::load(&uri_to_path(&loc)).and_then(|s| Instance::new(s, &guid)));
    match built {
        Ok(Ok(inst)) => crate::guard::register(Component {
            magic: MAGIC,
            name: cname.clone(),
            logger,
            env,
            logging_on: loggingOn != 0,
            inst,
        }),
        Ok(Err(e)) => fail(&format!("fmi2Instantiate: {e}")),
        Err(p) => fail(&format!("fmi2Instantiate: {p}")),
    }
}

/// `fmi2FreeInstance`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    crate::guard::free::<Component>(c, |comp| comp.magic = 0);
}

/// `fmi2SetupExperiment`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    _stopTimeDefined: fmi2Boolean,
    _stopTime: fmi2Real,
) -> fmi2Status {
    with(c, "fmi2SetupExperiment", |comp| comp.inst.setup_experiment(startTime).map(|_| OK))
}

/// `fmi2EnterInitializationMode`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2EnterInitializationMode", |comp| comp.inst.enter_initialization().map(|_| OK))
}

/// `fmi2ExitInitializationMode`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2ExitInitializationMode", |comp| comp.inst.exit_initialization().map(|_| OK))
}

/// `fmi2Terminate`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2Terminate", |comp| comp.inst.terminate().map(|_| OK))
}

/// `fmi2Reset`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2Reset", |comp| {
        comp.inst.reset();
        Ok(OK)
    })
}

/// `fmi2GetReal`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    with(c, "fmi2GetReal", |comp| unsafe { crate::guard::get_reals(&mut comp.inst, vr, nvr, value) }.map(|_| OK))
}

/// `fmi2SetReal`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    with(c, "fmi2SetReal", |comp| unsafe { crate::guard::set_reals(&mut comp.inst, vr, nvr, value) }.map(|_| OK))
}

macro_rules! no_variables_of_type {
    ($get:ident, $set:ident, $t:ty, $what:literal) => {
        #[doc = concat!("`", stringify!($get), "`: the FMU has no ", $what, " variables")]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            c: fmi2Component,
            _vr: *const fmi2ValueReference,
            nvr: usize,
            _value: *mut $t,
        ) -> fmi2Status {
            with(c, stringify!($get), |_| {
                if nvr == 0 {
                    Ok(OK)
                } else {
                    Err(FmuError::Argument(concat!("this FMU has no ", $what, " variables").into()))
                }
            })
        }
        #[doc = concat!("`", stringify!($set), "`: the FMU has no ", $what, " variables")]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            c: fmi2Component,
            _vr: *const fmi2ValueReference,
            nvr: usize,
            _value: *const $t,
        ) -> fmi2Status {
            with(c, stringify!($set), |_| {
                if nvr == 0 {
                    Ok(OK)
                } else {
                    Err(FmuError::Argument(concat!("this FMU has no ", $what, " variables").into()))
                }
            })
        }
    };
}

no_variables_of_type!(fmi2GetInteger, fmi2SetInteger, fmi2Integer, "Integer");
no_variables_of_type!(fmi2GetBoolean, fmi2SetBoolean, fmi2Boolean, "Boolean");
no_variables_of_type!(fmi2GetString, fmi2SetString, fmi2String, "String");

macro_rules! unsupported {
    ($name:ident ( $($arg:ident : $t:ty),* ) $why:literal) => {
        #[doc = concat!("`", stringify!($name), "`: not supported (", $why, ")")]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: fmi2Component, $($arg: $t),*) -> fmi2Status {
            $(let _ = $arg;)*
            with(c, stringify!($name), |_| Err(FmuError::Argument(concat!("not supported: ", $why).into())))
        }
    };
}

unsupported!(fmi2GetFMUstate(s: *mut fmi2FMUstate) "canGetAndSetFMUstate is false");
unsupported!(fmi2SetFMUstate(s: fmi2FMUstate) "canGetAndSetFMUstate is false");
unsupported!(fmi2FreeFMUstate(s: *mut fmi2FMUstate) "canGetAndSetFMUstate is false");
unsupported!(fmi2SerializedFMUstateSize(s: fmi2FMUstate, size: *mut usize) "canSerializeFMUstate is false");
unsupported!(fmi2SerializeFMUstate(s: fmi2FMUstate, bytes: *mut fmi2Byte, size: usize) "canSerializeFMUstate is false");
unsupported!(fmi2DeSerializeFMUstate(bytes: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate) "canSerializeFMUstate is false");
unsupported!(fmi2GetDirectionalDerivative(u: *const fmi2ValueReference, nu: usize, z: *const fmi2ValueReference, nz: usize, dz: *const fmi2Real, du: *mut fmi2Real) "providesDirectionalDerivative is false");
unsupported!(fmi2SetRealInputDerivatives(vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *const fmi2Real) "canInterpolateInputs is false");
unsupported!(fmi2GetRealOutputDerivatives(vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *mut fmi2Real) "maxOutputDerivativeOrder is 0");
unsupported!(fmi2CancelStep() "doStep never returns fmi2Pending");
unsupported!(fmi2GetStatus(s: fmi2StatusKind, value: *mut fmi2Status) "doStep never returns fmi2Pending");
unsupported!(fmi2GetIntegerStatus(s: fmi2StatusKind, value: *mut fmi2Integer) "no integer status");
unsupported!(fmi2GetStringStatus(s: fmi2StatusKind, value: *mut fmi2String) "doStep never returns fmi2Pending");

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` (kind 2) is the instance's time.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    with(c, "fmi2GetRealStatus", |comp| {
        check_array(value, 1, "value")?;
        if s != 2 {
            return Err(FmuError::Argument(format!("status kind {s}: only fmi2LastSuccessfulTime (2)")));
        }
        unsafe { *value = comp.inst.time() };
        Ok(OK)
    })
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` (kind 3) is false (the model runs as long as asked).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with(c, "fmi2GetBooleanStatus", |_| {
        check_array(value, 1, "value")?;
        if s != 3 {
            return Err(FmuError::Argument(format!("status kind {s}: only fmi2Terminated (3)")));
        }
        unsafe { *value = 0 };
        Ok(OK)
    })
}

/// `fmi2DoStep`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    with(c, "fmi2DoStep", |comp| comp.inst.do_step(currentCommunicationPoint, communicationStepSize).map(|_| OK))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_components_give_errors_not_crashes() {
        unsafe {
            assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 1.0, 1), ERROR);
            assert_eq!(fmi2GetReal(std::ptr::null_mut(), std::ptr::null(), 1, std::ptr::null_mut()), ERROR);
            fmi2FreeInstance(std::ptr::null_mut());
            let nil = fmi2Instantiate(std::ptr::null(), 1, std::ptr::null(), std::ptr::null(), std::ptr::null(), 0, 0);
            assert!(nil.is_null());
        }
        let _ = (WARNING, DISCARD, FATAL);
    }
}
