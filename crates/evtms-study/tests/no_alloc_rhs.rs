//! Right-hand sides never allocate: counted with a global allocator.

use evtms_core::system::{OdeSystem, Scheduled};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // per thread: the tests of this file run in parallel
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwarding to the system allocator with the caller's layout.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: forwarding to the system allocator that made this allocation.
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static A: Counting = Counting;

fn count<F: FnMut()>(mut f: F) -> usize {
    let before = ALLOCS.with(|c| c.get());
    for _ in 0..100 {
        f();
    }
    ALLOCS.with(|c| c.get()) - before
}

#[test]
fn rhs_of_drive_and_network_do_not_allocate() {
    let cfg = evtms_io::vehicle::VehicleConfig::builtin();
    let mut drive =
        evtms_core::powertrain::CycleDrive::new(cfg.drive_model(), evtms_io::cycles::builtin_cycle("artemis").unwrap());
    drive.enter_interval(200.0);
    let mut x = drive.initial_state();
    x[0] = 10.0;
    let mut dx = vec![0.0; x.len()];
    assert_eq!(count(|| drive.rhs(200.5, &x, &mut dx)), 0, "drive rhs allocated");
    for name in evtms_io::layouts::builtin_layout_names() {
        let l = evtms_io::layouts::load_layout(name, None).unwrap().layout;
        let sys = evtms_study::hydraulics::HydraulicSystem { net: l.network(), temp_k: 318.15 };
        let mut x = sys.net.initial_state(0.5);
        x[0] = 1e-4;
        let mut dx = vec![0.0; x.len()];
        assert_eq!(count(|| sys.rhs(0.0, &x, &mut dx)), 0, "{name}: network rhs allocated");
    }
}

#[test]
fn coupled_model_steps_without_allocating() {
    use evtms_core::system::Observed;
    let vehicle = evtms_io::vehicle::VehicleConfig::builtin();
    let cycle = evtms_io::cycles::builtin_cycle("artemis").unwrap();
    for name in evtms_io::layouts::builtin_layout_names() {
        let l = evtms_io::layouts::load_layout(name, None).unwrap().layout;
        let (mut m, x) = evtms_study::run::build(&l, &vehicle, &cycle, &Default::default());
        m.enter_interval(500.0);
        let mut dx = vec![0.0; x.len()];
        let mut ft = vec![0.0; x.len()];
        let mut out = vec![0.0; m.output_names().len()];
        m.rhs(500.3, &x, &mut dx);
        let f0 = dx.clone();
        assert_eq!(count(|| m.rhs(500.5, &x, &mut dx)), 0, "{name}: coupled rhs allocated");
        assert_eq!(count(|| m.time_derivative(500.5, &x, &f0, &mut ft)), 0, "{name}: time derivative allocated");
        assert_eq!(count(|| m.observe(500.5, &x, &mut out)), 0, "{name}: observe allocated");
        assert_eq!(count(|| _ = m.enter_interval(600.0)), 0, "{name}: enter_interval allocated");
    }
}

#[test]
fn fixed_steps_do_not_allocate_even_during_a_jacobian_refresh() {
    use evtms_solve::{FixedOptions, FixedStepper};
    let vehicle = evtms_io::vehicle::VehicleConfig::builtin();
    let cycle = evtms_io::cycles::builtin_cycle("wltc").unwrap();
    let l = evtms_io::layouts::load_layout("B3", None).unwrap().layout;
    let (mut m, mut x) = evtms_study::run::build(&l, &vehicle, &cycle, &Default::default());
    m.enter_interval(600.0);
    // a short refresh period: the counted steps cover colour evaluations and refactorisations
    let mut st = FixedStepper::new(&m, FixedOptions { jacobian_period: 20, ..FixedOptions::default() });
    st.prepare(&m, 600.0, &x).unwrap();
    let mut t = 600.0;
    let n = count(|| {
        for _ in 0..200 {
            assert!(st.step(&m, t, &mut x));
            t += 1e-3;
        }
    });
    assert_eq!(n, 0, "fixed steps allocated");
    assert!(st.stats().factorizations >= 9, "refreshes happened: {:?}", st.stats());
}
