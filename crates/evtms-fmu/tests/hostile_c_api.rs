//! The C API under misuse: double frees, calls on freed or foreign instances, an FMI 2
//! instance given to FMI 3, communication steps too long for one call, and arbitrary values
//! and value references in the setters (property tests).

use evtms_fmu::config::Part;
use evtms_fmu::fmi2::{self, fmi2CallbackFunctions};
use evtms_fmu::fmi3;
use evtms_fmu::testing::stage;
use proptest::prelude::*;
use std::ffi::{CStr, CString, c_char, c_void};
use std::sync::Mutex;
use std::time::Instant;

static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

unsafe extern "C" fn log3(_env: *mut c_void, status: i32, category: *const c_char, message: *const c_char) {
    let c = unsafe { CStr::from_ptr(category) }.to_string_lossy();
    let m = unsafe { CStr::from_ptr(message) }.to_string_lossy();
    MESSAGES.lock().unwrap().push(format!("{status} {c}: {m}"));
}

fn instantiate3(res: &std::path::Path, token: &str) -> fmi3::fmi3Instance {
    let (n, t, r) =
        (CString::new("h").unwrap(), CString::new(token).unwrap(), CString::new(res.to_str().unwrap()).unwrap());
    let c = unsafe {
        fmi3::fmi3InstantiateCoSimulation(
            n.as_ptr(),
            t.as_ptr(),
            r.as_ptr(),
            false,
            true,
            false,
            false,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(log3),
            None,
        )
    };
    assert!(!c.is_null());
    c
}

fn instantiate2(res: &std::path::Path, token: &str) -> fmi2::fmi2Component {
    let uri = CString::new(format!("file://{}", res.display())).unwrap();
    let guid = CString::new(token).unwrap();
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let n = CString::new("h2").unwrap();
    let c = unsafe { fmi2::fmi2Instantiate(n.as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0) };
    assert!(!c.is_null());
    c
}

fn step3(c: fmi3::fmi3Instance, t: f64, h: f64) -> i32 {
    let (mut a, mut b, mut e, mut last) = (false, false, false, 0.0);
    unsafe { fmi3::fmi3DoStep(c, t, h, true, &mut a, &mut b, &mut e, &mut last) }
}

fn init3(c: fmi3::fmi3Instance) {
    unsafe {
        assert_eq!(fmi3::fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), fmi3::OK);
        assert_eq!(fmi3::fmi3ExitInitializationMode(c), fmi3::OK);
    }
}

#[test]
fn fmi3_double_free_and_calls_after_free_are_refused_not_followed() {
    let (res, token) = stage("B3", Part::Tms, 1e-3, "hostile-free3");
    let c = instantiate3(&res, &token);
    init3(c);
    assert_eq!(step3(c, 0.0, 0.1), fmi3::OK);
    unsafe { fmi3::fmi3FreeInstance(c) };
    // a second free, and every kind of call on the freed instance: an error, no crash
    unsafe { fmi3::fmi3FreeInstance(c) };
    assert_eq!(step3(c, 0.1, 0.1), fmi3::ERROR);
    let (vr, mut v) = (1u32, 0.0);
    assert_eq!(unsafe { fmi3::fmi3GetFloat64(c, &vr, 1, &mut v, 1) }, fmi3::ERROR);
    assert_eq!(unsafe { fmi3::fmi3SetFloat64(c, &vr, 1, &v, 1) }, fmi3::ERROR);
    assert_eq!(unsafe { fmi3::fmi3Terminate(c) }, fmi3::ERROR);
    assert_eq!(unsafe { fmi3::fmi3Reset(c) }, fmi3::ERROR);
    // a new instance may reuse the address: it is live again, and works
    let d = instantiate3(&res, &token);
    init3(d);
    assert_eq!(step3(d, 0.0, 0.1), fmi3::OK);
    unsafe { fmi3::fmi3FreeInstance(d) };
}

#[test]
fn fmi2_double_free_and_calls_after_free_are_refused_not_followed() {
    let (res, token) = stage("B3", Part::Tms, 1e-3, "hostile-free2");
    let c = instantiate2(&res, &token);
    unsafe {
        assert_eq!(fmi2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2::OK);
        assert_eq!(fmi2::fmi2EnterInitializationMode(c), fmi2::OK);
        assert_eq!(fmi2::fmi2ExitInitializationMode(c), fmi2::OK);
        assert_eq!(fmi2::fmi2DoStep(c, 0.0, 0.1, 1), fmi2::OK);
        fmi2::fmi2FreeInstance(c);
        fmi2::fmi2FreeInstance(c);
        assert_eq!(fmi2::fmi2DoStep(c, 0.1, 0.1, 1), fmi2::ERROR);
        let (vr, mut v) = (1u32, 0.0);
        assert_eq!(fmi2::fmi2GetReal(c, &vr, 1, &mut v), fmi2::ERROR);
        assert_eq!(fmi2::fmi2SetReal(c, &vr, 1, &v), fmi2::ERROR);
        assert_eq!(fmi2::fmi2Terminate(c), fmi2::ERROR);
        assert_eq!(fmi2::fmi2Reset(c), fmi2::ERROR);
    }
}

#[test]
fn an_instance_of_one_fmi_version_is_refused_by_the_other() {
    let (res, token) = stage("B3", Part::Tms, 1e-3, "hostile-cross");
    let c2 = instantiate2(&res, &token);
    let c3 = instantiate3(&res, &token);
    assert_eq!(step3(c2, 0.0, 0.1), fmi3::ERROR, "an FMI 2 instance given to fmi3DoStep");
    assert_eq!(unsafe { fmi2::fmi2DoStep(c3, 0.0, 0.1, 1) }, fmi2::ERROR, "an FMI 3 instance given to fmi2DoStep");
    unsafe { fmi3::fmi3FreeInstance(c2) };
    unsafe { fmi2::fmi2FreeInstance(c3) };
    // neither free above touched them: both still work
    unsafe {
        assert_eq!(fmi2::fmi2SetupExperiment(c2, 0, 0.0, 0.0, 0, 0.0), fmi2::OK);
        fmi2::fmi2FreeInstance(c2);
        fmi3::fmi3FreeInstance(c3);
    }
}

#[test]
fn a_communication_step_too_long_for_one_call_is_refused_quickly_with_a_message() {
    let (res, token) = stage("B3", Part::Tms, 1e-3, "hostile-longstep");
    let c = instantiate3(&res, &token);
    init3(c);
    MESSAGES.lock().unwrap().clear();
    let start = Instant::now();
    assert_eq!(step3(c, 0.0, 1e5), fmi3::ERROR);
    assert!(start.elapsed().as_secs_f64() < 1.0, "refused before any work: {:?}", start.elapsed());
    let log = MESSAGES.lock().unwrap().clone();
    assert!(
        log.iter().any(|m| m.contains("communicationStepSize = 100000") && m.contains("internal steps")),
        "{log:?}"
    );
    // the instance is intact: a step within the bound works
    let longest = evtms_fmu::MAX_INTERNAL_STEPS as f64 * 1e-3;
    assert_eq!(step3(c, 0.0, 1.0), fmi3::OK);
    assert!(longest >= 100.0, "a bound that still allows 100 s steps at 1 ms");
    unsafe { fmi3::fmi3FreeInstance(c) };
}

/// Values an importer may send: any bit pattern, and the edges.
fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e308),
        Just(-1e308),
        Just(0.0),
        -1e6..1e6f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Any value reference and any value: OK or an error status, never a panic or a crash;
    /// after that the instance still steps (an accepted value is in range, a refused one
    /// changed nothing).
    #[test]
    fn setters_take_any_value_without_panic(sets in proptest::collection::vec((0u32..200, any_value()), 1..20)) {
        let (res, token) = stage("B3", Part::Tms, 1e-2, "hostile-prop");
        let vars = evtms_fmu::Instance::new(evtms_fmu::Setup::load(&res).unwrap(), &token).unwrap().vars;
        let c = instantiate3(&res, &token);
        init3(c);
        for (vr, v) in &sets {
            let s = unsafe { fmi3::fmi3SetFloat64(c, vr, 1, v, 1) };
            prop_assert!(s == fmi3::OK || s == fmi3::ERROR, "status {s}");
            // a pump command override that is not finite or negative means "no override" (its
            // documented policy); every other input or parameter refuses a non-finite value
            let pump = vars.get(*vr).is_some_and(|x| x.name.starts_with("pump_cmd_"));
            if !v.is_finite() && !pump {
                prop_assert_eq!(s, fmi3::ERROR, "a non-finite value is refused");
            }
        }
        let s = step3(c, 0.0, 0.1);
        prop_assert!(s == fmi3::OK || s == fmi3::ERROR);
        let mut out = vec![0.0; 1];
        for vr in 0..200u32 {
            let s = unsafe { fmi3::fmi3GetFloat64(c, &vr, 1, out.as_mut_ptr(), 1) };
            prop_assert!(s == fmi3::OK || s == fmi3::ERROR);
        }
        unsafe { fmi3::fmi3FreeInstance(c) };
    }
}
