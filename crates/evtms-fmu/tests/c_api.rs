//! The C API as an importer calls it: several instances at once, logging, errors instead of
//! crashes.

use evtms_fmu::config::Part;
use evtms_fmu::fmi2::{self, fmi2CallbackFunctions};
use evtms_fmu::fmi3;
use evtms_fmu::testing::stage;
use std::ffi::{CStr, CString, c_char, c_void};
use std::sync::Mutex;

static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

unsafe extern "C" fn log3(_env: *mut c_void, status: i32, category: *const c_char, message: *const c_char) {
    let c = unsafe { CStr::from_ptr(category) }.to_string_lossy();
    let m = unsafe { CStr::from_ptr(message) }.to_string_lossy();
    MESSAGES.lock().unwrap().push(format!("{status} {c}: {m}"));
}

fn vr_of(res: &std::path::Path, token: &str, name: &str) -> u32 {
    let inst = evtms_fmu::Instance::new(evtms_fmu::Setup::load(res).unwrap(), token).unwrap();
    inst.vars.list.iter().find(|v| v.name == name).unwrap().vr
}

fn instantiate3(name: &str, res: &std::path::Path, token: &str) -> fmi3::fmi3Instance {
    let (n, t, r) =
        (CString::new(name).unwrap(), CString::new(token).unwrap(), CString::new(res.to_str().unwrap()).unwrap());
    unsafe {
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
    }
}

fn step3(c: fmi3::fmi3Instance, t: f64, h: f64) -> i32 {
    let (mut a, mut b, mut e, mut last) = (false, false, false, 0.0);
    unsafe { fmi3::fmi3DoStep(c, t, h, true, &mut a, &mut b, &mut e, &mut last) }
}

fn get3(c: fmi3::fmi3Instance, vr: u32) -> f64 {
    let mut v = f64::NAN;
    assert_eq!(unsafe { fmi3::fmi3GetFloat64(c, &vr, 1, &mut v, 1) }, fmi3::OK);
    v
}

#[test]
fn two_fmi3_instances_run_side_by_side_without_sharing_state() {
    let (res, token) = stage("B3", Part::Tms, 1e-3, "two3");
    let heat = vr_of(&res, &token, "motor_FL_heat_w");
    let body = vr_of(&res, &token, "motor_FL_body_c");
    let run = |instances: &[(fmi3::fmi3Instance, f64)]| {
        for &(c, _) in instances {
            unsafe {
                assert_eq!(fmi3::fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), fmi3::OK);
                assert_eq!(fmi3::fmi3ExitInitializationMode(c), fmi3::OK);
            }
        }
        for k in 0..200 {
            for &(c, q) in instances {
                assert_eq!(unsafe { fmi3::fmi3SetFloat64(c, &heat, 1, &q, 1) }, fmi3::OK);
                assert_eq!(step3(c, k as f64 * 0.1, 0.1), fmi3::OK);
            }
        }
        instances.iter().map(|&(c, _)| get3(c, body)).collect::<Vec<_>>()
    };
    let alone = instantiate3("alone", &res, &token);
    let solo = run(&[(alone, 2000.0)])[0];
    let a = instantiate3("a", &res, &token);
    let b = instantiate3("b", &res, &token);
    assert!(!a.is_null() && !b.is_null());
    let both = run(&[(a, 2000.0), (b, 4000.0)]);
    assert_eq!(both[0], solo, "an instance beside another computes what it computes alone");
    assert!(both[1] > both[0] + 0.1, "the other instance, with more heat, is warmer: {both:?}");
    unsafe {
        for c in [alone, a, b] {
            assert_eq!(fmi3::fmi3Terminate(c), fmi3::OK);
            fmi3::fmi3FreeInstance(c);
        }
    }
}

#[test]
fn fmi3_wrong_calls_return_errors_and_log_why() {
    let (res, token) = stage("B3", Part::Tms, 1e-3, "err3");
    MESSAGES.lock().unwrap().clear();
    assert!(instantiate3("bad", &res, "{not-the-token}").is_null());
    assert!(
        MESSAGES.lock().unwrap().iter().any(|m| m.contains("instantiation token")),
        "{:?}",
        MESSAGES.lock().unwrap()
    );
    let c = instantiate3("x", &res, &token);
    assert_eq!(step3(c, 0.0, 0.1), fmi3::ERROR, "doStep before initialisation");
    let bad = 100_000u32;
    let mut v = 0.0;
    assert_eq!(unsafe { fmi3::fmi3GetFloat64(c, &bad, 1, &mut v, 1) }, fmi3::ERROR);
    assert_eq!(unsafe { fmi3::fmi3GetFloat64(c, std::ptr::null(), 1, &mut v, 1) }, fmi3::ERROR, "NULL array");
    assert_eq!(unsafe { fmi3::fmi3GetFloat64(c, &bad, 1, &mut v, 2) }, fmi3::ERROR, "nValues mismatch");
    let mut st = std::ptr::null_mut();
    assert_eq!(unsafe { fmi3::fmi3GetFMUState(c, &mut st) }, fmi3::ERROR, "unsupported feature");
    let mut i = 0i32;
    let none: u32 = 1;
    assert_eq!(unsafe { fmi3::fmi3GetInt32(c, &none, 1, &mut i, 1) }, fmi3::ERROR);
    assert_eq!(unsafe { fmi3::fmi3GetInt32(c, std::ptr::null(), 0, &mut i, 0) }, fmi3::OK, "nothing asked");
    let log = MESSAGES.lock().unwrap().clone();
    for want in
        ["fmi3DoStep: do step: not allowed", "no variable with value reference 100000", "is NULL", "fmi3GetFMUState"]
    {
        assert!(log.iter().any(|m| m.contains(want)), "{want:?} not logged: {log:?}");
    }
    unsafe { fmi3::fmi3FreeInstance(c) };
    // a freed or foreign pointer is refused, not followed
    let mut junk = [0u64; 8];
    assert_eq!(step3(junk.as_mut_ptr() as *mut c_void, 0.0, 0.1), fmi3::ERROR);
}

#[test]
fn two_fmi2_instances_and_an_fmi2_run() {
    let (res, token) = stage("B3", Part::Tms, 1e-3, "two2");
    let heat = vr_of(&res, &token, "motor_FL_heat_w");
    let body = vr_of(&res, &token, "motor_FL_body_c");
    let uri = CString::new(format!("file://{}", res.display())).unwrap();
    let guid = CString::new(token.clone()).unwrap();
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let mk = |name: &str| {
        let n = CString::new(name).unwrap();
        unsafe { fmi2::fmi2Instantiate(n.as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0) }
    };
    let (a, b) = (mk("a"), mk("b"));
    assert!(!a.is_null() && !b.is_null());
    let me = CString::new("me").unwrap();
    assert!(
        unsafe { fmi2::fmi2Instantiate(me.as_ptr(), 0, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0) }.is_null(),
        "model exchange"
    );
    for (c, q) in [(a, 1000.0), (b, 3000.0)] {
        unsafe {
            assert_eq!(fmi2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2::OK);
            assert_eq!(fmi2::fmi2EnterInitializationMode(c), fmi2::OK);
            assert_eq!(fmi2::fmi2SetReal(c, &heat, 1, &q), fmi2::OK);
            assert_eq!(fmi2::fmi2ExitInitializationMode(c), fmi2::OK);
        }
    }
    for k in 0..100 {
        for c in [a, b] {
            assert_eq!(unsafe { fmi2::fmi2DoStep(c, k as f64 * 0.1, 0.1, 1) }, fmi2::OK);
        }
    }
    let get = |c| {
        let mut v = 0.0;
        assert_eq!(unsafe { fmi2::fmi2GetReal(c, &body, 1, &mut v) }, fmi2::OK);
        v
    };
    assert!(get(b) > get(a) + 0.1);
    let mut last = 0.0;
    assert_eq!(unsafe { fmi2::fmi2GetRealStatus(a, 2, &mut last) }, fmi2::OK);
    assert!((last - 10.0).abs() < 1e-9);
    assert_eq!(unsafe { fmi2::fmi2DoStep(a, 3.0, 0.1, 1) }, fmi2::ERROR, "wrong time");
    unsafe {
        fmi2::fmi2FreeInstance(a);
        fmi2::fmi2FreeInstance(b);
    }
}
