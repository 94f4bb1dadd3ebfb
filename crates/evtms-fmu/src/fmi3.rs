//! The FMI 3.0 co-simulation C API (types as in `fmi3PlatformTypes.h` and
//! `fmi3FunctionTypes.h` of the standard).
//!
//! Every function checks its pointers, catches panics and reports errors through the
//! importer's `logMessage`. Model exchange, scheduled execution, clocks, FMU state and
//! derivatives are not provided: those functions return `fmi3Error` with a message (and the
//! instantiation functions of other interface types return NULL).

#![allow(non_snake_case, non_camel_case_types, clippy::missing_safety_doc)]

use crate::FmuError;
use crate::config::Setup;
use crate::guard::{check_array, guarded, text};
use crate::instance::Instance;
use std::ffi::{CString, c_char, c_int, c_void};

/// `fmi3Instance`
pub type fmi3Instance = *mut c_void;
/// `fmi3InstanceEnvironment`
pub type fmi3InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`
pub type fmi3FMUState = *mut c_void;
/// `fmi3ValueReference`
pub type fmi3ValueReference = u32;
/// `fmi3Float64`
pub type fmi3Float64 = f64;
/// `fmi3Boolean` (C99 `bool`)
pub type fmi3Boolean = bool;
/// `fmi3String`
pub type fmi3String = *const c_char;
/// `fmi3Byte`
pub type fmi3Byte = u8;
/// `fmi3Binary`
pub type fmi3Binary = *const u8;
/// `fmi3Clock`
pub type fmi3Clock = bool;
/// `fmi3IntervalQualifier`
pub type fmi3IntervalQualifier = c_int;
/// `fmi3DependencyKind`
pub type fmi3DependencyKind = c_int;

/// `fmi3Status`
pub type fmi3Status = c_int;
/// fmi3OK
pub const OK: fmi3Status = 0;
/// fmi3Error
pub const ERROR: fmi3Status = 3;

/// `fmi3LogMessageCallback`
pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;
/// `fmi3IntermediateUpdateCallback`
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;

const MAGIC: u64 = 0x6576_746d_7366_6d33; // "evtmsfm3"

/// What an `fmi3Instance` points to.
pub struct Component {
    magic: u64,
    log: fmi3LogMessageCallback,
    env: fmi3InstanceEnvironment,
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

fn with(c: fmi3Instance, call: &str, f: impl FnOnce(&mut Component) -> Result<fmi3Status, FmuError>) -> fmi3Status {
    crate::guard::with(c, call, ERROR, f)
}

impl Component {
    fn log(&self, status: fmi3Status, category: &str, msg: &str) {
        if status == OK && !self.logging_on {
            return;
        }
        if let Some(f) = self.log {
            let cat = CString::new(category).unwrap_or_default();
            let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
            unsafe { f(self.env, status, cat.as_ptr(), m.as_ptr()) };
        }
    }
}

/// `fmi3GetVersion`
#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3SetDebugLogging`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: fmi3Instance,
    loggingOn: fmi3Boolean,
    _nCategories: usize,
    _categories: *const fmi3String,
) -> fmi3Status {
    with(c, "fmi3SetDebugLogging", |comp| {
        comp.logging_on = loggingOn;
        Ok(OK)
    })
}

/// `fmi3InstantiateCoSimulation`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    _nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let fail = |msg: &str| {
        if let Some(f) = logMessage {
            let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
            unsafe { f(instanceEnvironment, ERROR, c"logStatusError".as_ptr(), m.as_ptr()) };
        }
        std::ptr::null_mut()
    };
    let name = unsafe { text(instanceName) }.unwrap_or_default();
    if name.is_empty() {
        return fail("fmi3InstantiateCoSimulation: instanceName is NULL or empty");
    }
    if eventModeUsed {
        return fail("fmi3InstantiateCoSimulation: hasEventMode is false; eventModeUsed must be false");
    }
    let _ = earlyReturnAllowed;
    let Some(token) = (unsafe { text(instantiationToken) }) else {
        return fail("fmi3InstantiateCoSimulation: instantiationToken is NULL");
    };
    let Some(res) = (unsafe { text(resourcePath) }) else {
        return fail("fmi3InstantiateCoSimulation: resourcePath is NULL");
    };
    let built = guarded(|| Setup::load(std::path::Path::new(&res)).and_then(|s| Instance::new(s, &token)));
    match built {
        Ok(Ok(inst)) => crate::guard::register(Component {
            magic: MAGIC,
            log: logMessage,
            env: instanceEnvironment,
            logging_on: loggingOn,
            inst,
        }),
        Ok(Err(e)) => fail(&format!("fmi3InstantiateCoSimulation: {e}")),
        Err(p) => fail(&format!("fmi3InstantiateCoSimulation: {p}")),
    }
}

/// Logs that only co-simulation is provided; NULL.
fn refuse(env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback) -> fmi3Instance {
    if let Some(f) = log {
        unsafe { f(env, ERROR, c"logStatusError".as_ptr(), c"this FMU supports co-simulation only".as_ptr()) };
    }
    std::ptr::null_mut()
}

/// `fmi3InstantiateModelExchange`: not provided (NULL).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    refuse(instanceEnvironment, logMessage)
}

/// `fmi3InstantiateScheduledExecution`: not provided (NULL).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _clockUpdate: *const c_void,
    _lockPreemption: *const c_void,
    _unlockPreemption: *const c_void,
) -> fmi3Instance {
    refuse(instanceEnvironment, logMessage)
}

/// `fmi3FreeInstance`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
    crate::guard::free::<Component>(c, |comp| comp.magic = 0);
}

/// `fmi3EnterInitializationMode`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: fmi3Instance,
    _toleranceDefined: fmi3Boolean,
    _tolerance: fmi3Float64,
    startTime: fmi3Float64,
    _stopTimeDefined: fmi3Boolean,
    _stopTime: fmi3Float64,
) -> fmi3Status {
    with(c, "fmi3EnterInitializationMode", |comp| {
        comp.inst.setup_experiment(startTime)?;
        comp.inst.enter_initialization().map(|_| OK)
    })
}

/// `fmi3ExitInitializationMode`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
    with(c, "fmi3ExitInitializationMode", |comp| comp.inst.exit_initialization().map(|_| OK))
}

/// `fmi3EnterStepMode`: the instance is in step mode after initialisation already.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status {
    with(c, "fmi3EnterStepMode", |comp| {
        if comp.inst.mode() == crate::Mode::Step {
            Ok(OK)
        } else {
            Err(FmuError::State { call: "enter step mode", mode: comp.inst.mode() })
        }
    })
}

/// `fmi3Terminate`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
    with(c, "fmi3Terminate", |comp| comp.inst.terminate().map(|_| OK))
}

/// `fmi3Reset`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
    with(c, "fmi3Reset", |comp| {
        comp.inst.reset();
        Ok(OK)
    })
}

/// `fmi3GetFloat64`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat64(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    with(c, "fmi3GetFloat64", |comp| {
        check_array(vr, nvr, "valueReferences")?;
        check_array(values, nValues, "values")?;
        if nValues != nvr {
            return Err(FmuError::Argument(format!("nValues {nValues} != nValueReferences {nvr} (all scalars)")));
        }
        unsafe { crate::guard::get_reals(&mut comp.inst, vr, nvr, values) }.map(|_| OK)
    })
}

/// `fmi3SetFloat64`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat64(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    with(c, "fmi3SetFloat64", |comp| {
        check_array(vr, nvr, "valueReferences")?;
        check_array(values, nValues, "values")?;
        if nValues != nvr {
            return Err(FmuError::Argument(format!("nValues {nValues} != nValueReferences {nvr} (all scalars)")));
        }
        unsafe { crate::guard::set_reals(&mut comp.inst, vr, nvr, values) }.map(|_| OK)
    })
}

/// `fmi3DoStep`
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DoStep(
    c: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    with(c, "fmi3DoStep", |comp| {
        let r = comp.inst.do_step(currentCommunicationPoint, communicationStepSize);
        unsafe {
            if !eventHandlingNeeded.is_null() {
                *eventHandlingNeeded = false;
            }
            if !terminateSimulation.is_null() {
                *terminateSimulation = false;
            }
            if !earlyReturn.is_null() {
                *earlyReturn = false;
            }
            if !lastSuccessfulTime.is_null() {
                *lastSuccessfulTime = comp.inst.time();
            }
        }
        r.map(|_| OK)
    })
}

macro_rules! no_variables_of_type {
    ($get:ident, $set:ident, $t:ty, $what:literal) => {
        #[doc = concat!("`", stringify!($get), "`: the FMU has no ", $what, " variables")]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            c: fmi3Instance,
            _vr: *const fmi3ValueReference,
            nvr: usize,
            _values: *mut $t,
            _nValues: usize,
        ) -> fmi3Status {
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
            c: fmi3Instance,
            _vr: *const fmi3ValueReference,
            nvr: usize,
            _values: *const $t,
            _nValues: usize,
        ) -> fmi3Status {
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

no_variables_of_type!(fmi3GetFloat32, fmi3SetFloat32, f32, "Float32");
no_variables_of_type!(fmi3GetInt8, fmi3SetInt8, i8, "Int8");
no_variables_of_type!(fmi3GetUInt8, fmi3SetUInt8, u8, "UInt8");
no_variables_of_type!(fmi3GetInt16, fmi3SetInt16, i16, "Int16");
no_variables_of_type!(fmi3GetUInt16, fmi3SetUInt16, u16, "UInt16");
no_variables_of_type!(fmi3GetInt32, fmi3SetInt32, i32, "Int32");
no_variables_of_type!(fmi3GetUInt32, fmi3SetUInt32, u32, "UInt32");
no_variables_of_type!(fmi3GetInt64, fmi3SetInt64, i64, "Int64");
no_variables_of_type!(fmi3GetUInt64, fmi3SetUInt64, u64, "UInt64");
no_variables_of_type!(fmi3GetBoolean, fmi3SetBoolean, fmi3Boolean, "Boolean");
no_variables_of_type!(fmi3GetString, fmi3SetString, fmi3String, "String");

macro_rules! unsupported {
    ($name:ident ( $($arg:ident : $t:ty),* ) $why:literal) => {
        #[doc = concat!("`", stringify!($name), "`: not supported (", $why, ")")]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: fmi3Instance, $($arg: $t),*) -> fmi3Status {
            $(let _ = $arg;)*
            with(c, stringify!($name), |_| Err(FmuError::Argument(concat!("not supported: ", $why).into())))
        }
    };
}

type Vrs = *const fmi3ValueReference;
unsupported!(fmi3GetBinary(vr: Vrs, nvr: usize, sizes: *mut usize, values: *mut fmi3Binary, n: usize) "no Binary variables");
unsupported!(fmi3SetBinary(vr: Vrs, nvr: usize, sizes: *const usize, values: *const fmi3Binary, n: usize) "no Binary variables");
unsupported!(fmi3GetClock(vr: Vrs, nvr: usize, values: *mut fmi3Clock) "no clocks");
unsupported!(fmi3SetClock(vr: Vrs, nvr: usize, values: *const fmi3Clock) "no clocks");
unsupported!(fmi3GetNumberOfVariableDependencies(vr: fmi3ValueReference, n: *mut usize) "dependencies are not provided");
unsupported!(fmi3GetVariableDependencies(dep: fmi3ValueReference, ei: *mut usize, ind: *mut fmi3ValueReference, eii: *mut usize, kinds: *mut fmi3DependencyKind, n: usize) "dependencies are not provided");
unsupported!(fmi3GetFMUState(s: *mut fmi3FMUState) "canGetAndSetFMUState is false");
unsupported!(fmi3SetFMUState(s: fmi3FMUState) "canGetAndSetFMUState is false");
unsupported!(fmi3FreeFMUState(s: *mut fmi3FMUState) "canGetAndSetFMUState is false");
unsupported!(fmi3SerializedFMUStateSize(s: fmi3FMUState, size: *mut usize) "canSerializeFMUState is false");
unsupported!(fmi3SerializeFMUState(s: fmi3FMUState, bytes: *mut fmi3Byte, size: usize) "canSerializeFMUState is false");
unsupported!(fmi3DeserializeFMUState(bytes: *const fmi3Byte, size: usize, s: *mut fmi3FMUState) "canSerializeFMUState is false");
unsupported!(fmi3GetDirectionalDerivative(u: Vrs, nu: usize, k: Vrs, nk: usize, seed: *const f64, ns: usize, sens: *mut f64, nsens: usize) "providesDirectionalDerivatives is false");
unsupported!(fmi3GetAdjointDerivative(u: Vrs, nu: usize, k: Vrs, nk: usize, seed: *const f64, ns: usize, sens: *mut f64, nsens: usize) "providesAdjointDerivatives is false");
unsupported!(fmi3EnterConfigurationMode() "no structural parameters");
unsupported!(fmi3ExitConfigurationMode() "no structural parameters");
unsupported!(fmi3GetIntervalDecimal(vr: Vrs, nvr: usize, iv: *mut f64, q: *mut fmi3IntervalQualifier) "no clocks");
unsupported!(fmi3GetIntervalFraction(vr: Vrs, nvr: usize, c: *mut u64, r: *mut u64, q: *mut fmi3IntervalQualifier) "no clocks");
unsupported!(fmi3GetShiftDecimal(vr: Vrs, nvr: usize, s: *mut f64) "no clocks");
unsupported!(fmi3GetShiftFraction(vr: Vrs, nvr: usize, c: *mut u64, r: *mut u64) "no clocks");
unsupported!(fmi3SetIntervalDecimal(vr: Vrs, nvr: usize, iv: *const f64) "no clocks");
unsupported!(fmi3SetIntervalFraction(vr: Vrs, nvr: usize, c: *const u64, r: *const u64) "no clocks");
unsupported!(fmi3SetShiftDecimal(vr: Vrs, nvr: usize, s: *const f64) "no clocks");
unsupported!(fmi3SetShiftFraction(vr: Vrs, nvr: usize, c: *const u64, r: *const u64) "no clocks");
unsupported!(fmi3EvaluateDiscreteStates() "providesEvaluateDiscreteStates is false");
unsupported!(fmi3UpdateDiscreteStates(a: *mut fmi3Boolean, b: *mut fmi3Boolean, c2: *mut fmi3Boolean, d: *mut fmi3Boolean, e: *mut fmi3Boolean, f: *mut f64) "hasEventMode is false");
unsupported!(fmi3EnterEventMode() "hasEventMode is false");
unsupported!(fmi3EnterContinuousTimeMode() "co-simulation only");
unsupported!(fmi3CompletedIntegratorStep(a: fmi3Boolean, b: *mut fmi3Boolean, d: *mut fmi3Boolean) "co-simulation only");
unsupported!(fmi3SetTime(t: f64) "co-simulation only");
unsupported!(fmi3SetContinuousStates(x: *const f64, n: usize) "co-simulation only");
unsupported!(fmi3GetContinuousStateDerivatives(dx: *mut f64, n: usize) "co-simulation only");
unsupported!(fmi3GetEventIndicators(z: *mut f64, n: usize) "co-simulation only");
unsupported!(fmi3GetContinuousStates(x: *mut f64, n: usize) "co-simulation only");
unsupported!(fmi3GetNominalsOfContinuousStates(x: *mut f64, n: usize) "co-simulation only");
unsupported!(fmi3GetNumberOfEventIndicators(n: *mut usize) "co-simulation only");
unsupported!(fmi3GetNumberOfContinuousStates(n: *mut usize) "co-simulation only");
unsupported!(fmi3GetOutputDerivatives(vr: Vrs, nvr: usize, o: *const i32, v: *mut f64, n: usize) "maxOutputDerivativeOrder is 0");
unsupported!(fmi3ActivateModelPartition(clock: fmi3ValueReference, t: f64) "scheduled execution is not provided");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_instances_give_errors_not_crashes() {
        unsafe {
            assert_eq!(
                fmi3DoStep(
                    std::ptr::null_mut(),
                    0.0,
                    1.0,
                    true,
                    std::ptr::null_mut(),
                    std::ptr::null_mut(),
                    std::ptr::null_mut(),
                    std::ptr::null_mut()
                ),
                ERROR
            );
            fmi3FreeInstance(std::ptr::null_mut());
        }
    }
}
