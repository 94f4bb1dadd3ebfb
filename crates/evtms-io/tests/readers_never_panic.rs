//! Property tests: the cycle and TMS-table CSV readers and the vehicle TOML loader take any
//! bytes or values and answer a cycle, a table, a vehicle or a one-line error naming the
//! origin, never a panic; what they accept stays within the documented limits.
//!
//! `PROPTEST_CASES=100000 cargo test --release -p evtms-io --test readers_never_panic` runs
//! a longer fuzz (see docs/testing.md).

use evtms_io::cycles::parse_cycle_text;
use evtms_io::limits::{MAX_CYCLE_DURATION_S, MAX_CYCLE_SPEED_KMH};
use evtms_io::tms_inputs::{columns, paper_heat_inputs, parse_tms_inputs};
use evtms_io::vehicle::parse_vehicle;
use proptest::prelude::*;

/// A number field as users (and broken exporters) write them.
fn field() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| v.to_string()),
        (-1e3..1e3f64).prop_map(|v| format!("{v:.3}")),
        (0u32..10_000).prop_map(|v| v.to_string()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just(String::new()),
        Just("\"1,2\"".to_string()),
        "[ -~]{0,6}",
    ]
}

fn csv_text(header: Vec<String>, rows: Vec<Vec<String>>) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&r.join(","));
        s.push('\n');
    }
    s
}

fn one_line(e: &evtms_io::InputError, origin: &str) -> Result<(), TestCaseError> {
    let t = e.to_string();
    prop_assert!(t.starts_with(origin), "names the origin: {}", t);
    prop_assert!(!t.contains('\n'), "one line: {:?}", t);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn cycle_reader_takes_any_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = parse_cycle_text("c.csv", "c", &text) {
            one_line(&e, "c.csv")?;
        }
    }

    #[test]
    fn cycle_reader_takes_any_fields(
        rows in proptest::collection::vec(proptest::collection::vec(field(), 1..4), 0..30),
        grade in any::<bool>(),
    ) {
        let mut header = vec!["time_s".to_string(), "speed_kmh".to_string()];
        if grade {
            header.push("grade_pct".into());
        }
        match parse_cycle_text("c.csv", "c", &csv_text(header, rows)) {
            Ok(c) => {
                let st = c.stats();
                prop_assert!(st.duration_s.is_finite() && st.duration_s <= MAX_CYCLE_DURATION_S);
                prop_assert!(st.v_max.is_finite() && st.v_max * 3.6 <= MAX_CYCLE_SPEED_KMH + 1e-9);
            }
            Err(e) => one_line(&e, "c.csv")?,
        }
    }

    #[test]
    fn tms_table_reader_takes_any_fields(
        rows in proptest::collection::vec(proptest::collection::vec(field(), 9..13), 0..20),
        ambient in any::<bool>(),
    ) {
        let mut header = columns(&paper_heat_inputs());
        if !ambient {
            header.pop();
        }
        match parse_tms_inputs("t.csv", &csv_text(header, rows), 45.0, &paper_heat_inputs()) {
            Ok(t) => {
                prop_assert!(t.time.len() >= 2 && t.time.len() == t.rows.len());
                prop_assert!(t.time.windows(2).all(|w| w[1] > w[0]));
                prop_assert!(t.time[t.time.len() - 1] - t.time[0] <= MAX_CYCLE_DURATION_S);
                for r in &t.rows {
                    prop_assert!(r.heat.iter().all(|q| q.is_finite() && *q >= 0.0));
                    prop_assert!(r.vehicle_speed.is_finite() && r.ambient.is_finite());
                }
            }
            Err(e) => one_line(&e, "t.csv")?,
        }
    }

    #[test]
    fn tms_table_reader_takes_any_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let mut text = columns(&paper_heat_inputs()).join(",");
        text.push('\n');
        text.push_str(&String::from_utf8_lossy(&bytes));
        if let Err(e) = parse_tms_inputs("t.csv", &text, 45.0, &paper_heat_inputs()) {
            one_line(&e, "t.csv")?;
        }
    }

    #[test]
    fn vehicle_loader_takes_any_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = parse_vehicle("v.toml", &text, None) {
            one_line(&e, "v.toml")?;
        }
    }

    #[test]
    fn vehicle_loader_takes_any_values(
        key in proptest::sample::select(vec![
            "mass_kg", "wheel_radius_m", "wheel_inertia_kgm2", "drag_coefficient", "frontal_area_m2",
            "rolling_f0", "rolling_kv_s2_per_m2", "air_density_kg_per_m3", "gravity_m_per_s2",
            "standstill_speed_m_per_s", "nonsense",
        ]),
        value in prop_oneof![
            any::<f64>().prop_map(|v| format!("{v:?}")),
            Just("nan".to_string()),
            Just("inf".to_string()),
            Just("\"text\"".to_string()),
            Just("[1, 2]".to_string()),
            (0.0..10.0f64).prop_map(|v| format!("{v:?}")),
        ],
    ) {
        let text = format!("[vehicle]\n{key} = {value}\n");
        match parse_vehicle("v.toml", &text, None) {
            Ok(v) => {
                let p = &v.vehicle;
                prop_assert!(p.mass_kg.is_finite() && p.mass_kg > 0.0 && p.mass_kg <= 1e5);
                prop_assert!(p.wheel_radius_m > 0.0 && p.wheel_radius_m <= 2.0);
            }
            Err(e) => one_line(&e, "v.toml")?,
        }
    }
}
