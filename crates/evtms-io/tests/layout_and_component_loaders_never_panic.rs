//! Property tests: the layout and component TOML loaders take any bytes, and any value in
//! place of one number of an otherwise valid file (the built-in layout B3, the built-in
//! component library), and answer a layout or library, or a one-line error naming the
//! origin, never a panic. What they accept builds a model within the documented limits (at
//! most 200 coolant cells per hose, docs/limits.md).
//!
//! Besides the random cases, every number of both files is swept through a list of hostile
//! values. `PROPTEST_CASES=100000 cargo test --release -p evtms-io --test
//! layout_and_component_loaders_never_panic` runs a longer fuzz (see docs/testing.md).

use evtms_core::component::hose::MAX_CELLS_PER_HOSE;
use evtms_core::tms::TmsModel;
use evtms_io::components::{builtin_text, parse_components};
use evtms_io::layouts::parse_layout;
use proptest::prelude::*;

const B3: &str = include_str!("../../../resources/layouts/B3.toml");

/// Byte ranges of the numbers written as `key = NUMBER` in `text` (inline tables included).
fn number_spans(text: &str) -> Vec<std::ops::Range<usize>> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while let Some(off) = text[i..].find("= ") {
        let start = i + off + 2;
        let mut end = start;
        while end < b.len() && (b[end].is_ascii_digit() || b"+-.eE_".contains(&b[end])) {
            end += 1;
        }
        if end > start && b[start] != b'e' && b[start] != b'E' {
            spans.push(start..end);
        }
        i = start;
    }
    spans
}

/// `v` as a TOML number (a float; NaN and infinities in TOML's spelling).
fn toml_number(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{v:e}")
    }
}

/// A number as hostile users write them: any f64, the edges of the ranges, integers.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(toml_number),
        prop::sample::select(vec![0.0, -0.0, 1e-300, 1e-9, 5e-4, 0.01, 1e3, 1e5, 1e300, -1.0, f64::NAN, f64::INFINITY])
            .prop_map(toml_number),
        any::<i64>().prop_map(|v| v.to_string()),
        Just("\"1\"".to_string()),
        Just("true".to_string()),
    ]
}

/// `text` with its `k`-th number (modulo their count) replaced by `v`.
fn with_number(text: &str, k: usize, v: &str) -> String {
    let spans = number_spans(text);
    let r = spans[k % spans.len()].clone();
    format!("{}{v}{}", &text[..r.start], &text[r.end..])
}

fn one_line(e: &evtms_io::InputError, origin: &str) -> Result<(), TestCaseError> {
    let t = e.to_string();
    prop_assert!(t.starts_with(origin), "names the origin: {}", t);
    prop_assert!(!t.contains('\n'), "one line: {:?}", t);
    Ok(())
}

/// A layout the loader accepted builds a model, each hose within its cell limit.
fn builds_bounded(layout: &evtms_core::circuit::Layout) -> Result<(), TestCaseError> {
    let m = TmsModel::try_from_layout(layout, 298.15);
    prop_assert!(m.is_ok(), "an accepted layout builds: {:?}", m.err());
    let m = m.unwrap();
    for r in &m.element_cells {
        prop_assert!(r.len() <= MAX_CELLS_PER_HOSE, "{} cells in one element", r.len());
    }
    Ok(())
}

#[test]
fn the_files_mutated_hold_numbers() {
    // the mutations below reach every number of both files (a scanner that found none
    // would make the properties vacuous)
    assert!(number_spans(B3).len() > 100, "{}", number_spans(B3).len());
    assert!(number_spans(builtin_text()).len() > 80, "{}", number_spans(builtin_text()).len());
    assert!(parse_layout("B3.toml", B3, None, None).is_ok());
    assert!(parse_components("c.toml", builtin_text(), None, None).is_ok());
    // the known panics name lines that hold their keys (the list follows the library)
    for (line, key) in KNOWN_LIBRARY_PANICS {
        let l = builtin_text().lines().nth(line - 1).unwrap_or("");
        assert!(l.trim_start().starts_with(&format!("{key} =")), "line {line} holds `{key}`: {l}");
    }
}

/// 256 cases from a fixed seed (CI sees the same inputs every run); `PROPTEST_CASES` and
/// `PROPTEST_RNG_SEED` override them for a longer or another fuzz.
fn config() -> ProptestConfig {
    let d = ProptestConfig::default();
    ProptestConfig {
        cases: if std::env::var_os("PROPTEST_CASES").is_some() { d.cases } else { 256 },
        rng_seed: if std::env::var_os("PROPTEST_RNG_SEED").is_some() {
            d.rng_seed
        } else {
            proptest::test_runner::RngSeed::Fixed(15)
        },
        ..d
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn layout_loader_takes_any_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        match parse_layout("l.toml", &text, None, None) {
            Ok(l) => builds_bounded(&l)?,
            Err(e) => one_line(&e, "l.toml")?,
        }
    }

    #[test]
    fn layout_loader_takes_any_value_in_b3(k in any::<usize>(), v in value()) {
        let text = with_number(B3, k, &v);
        match parse_layout("l.toml", &text, None, None) {
            Ok(l) => builds_bounded(&l)?,
            Err(e) => one_line(&e, "l.toml")?,
        }
    }

    #[test]
    fn layout_loader_takes_b3_cut_anywhere(cut in any::<usize>()) {
        // a file truncated by a full disk or an interrupted copy
        let mut end = cut % (B3.len() + 1);
        while !B3.is_char_boundary(end) {
            end -= 1;
        }
        match parse_layout("l.toml", &B3[..end], None, None) {
            Ok(l) => builds_bounded(&l)?,
            Err(e) => one_line(&e, "l.toml")?,
        }
    }

    #[test]
    fn component_loader_takes_any_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        if let Err(e) = parse_components("c.toml", &text, None, None) {
            one_line(&e, "c.toml")?;
        }
    }

    #[test]
    fn component_loader_takes_any_value_in_the_library(k in any::<usize>(), v in value()) {
        // every number but those of the known panics (see KNOWN_LIBRARY_PANICS)
        let lib = builtin_text();
        let known = known_lines();
        let spans: Vec<_> = number_spans(lib)
            .into_iter()
            .filter(|r| !known.contains(&(lib[..r.start].lines().count())))
            .collect();
        let r = spans[k % spans.len()].clone();
        let text = format!("{}{v}{}", &lib[..r.start], &lib[r.end..]);
        match parse_components("c.toml", &text, None, None) {
            // what the library accepts, B3 either builds from or refuses in one line
            Ok(lib) => match evtms_io::layouts::parse_layout_text_with("B3.toml", B3, None, lib) {
                Ok(l) => builds_bounded(&l)?,
                Err(e) => one_line(&e, "B3.toml")?,
            },
            Err(e) => one_line(&e, "c.toml")?,
        }
    }
}

/// Every number of `text` at every hostile value: the (line, value) pairs for which `load`
/// panics.
fn sweep(text: &str, load: impl Fn(&str) + std::panic::RefUnwindSafe) -> Vec<String> {
    let hostile = [
        "1e300",
        "-1e300",
        "1e-300",
        "-1e-300",
        "-1.0",
        "0.0",
        "nan",
        "inf",
        "-inf",
        "1e-9",
        "1e9",
        "1e20",
        "1e100",
        "1e200",
        "1e-20",
        "1e-100",
        "5e-324",
        "1.7976931348623157e308",
    ];
    let mut panics = Vec::new();
    let spans = number_spans(text);
    std::panic::set_hook(Box::new(|_| {}));
    for k in 0..spans.len() {
        for v in hostile {
            let t = with_number(text, k, v);
            if std::panic::catch_unwind(|| load(&t)).is_err() {
                let line = text[..spans[k].start].lines().count();
                let key = text.lines().nth(line - 1).and_then(|l| l.split('=').next()).unwrap_or("").trim();
                panics.push(format!("line {line} `{key}` = {v}"));
            }
        }
    }
    let _ = std::panic::take_hook();
    panics
}

/// Keys of the built-in library (line, key) at which the sweep finds panics of the model
/// build today (`Grid2::new(..).expect(..)` in `evtms-core/src/thermal/tables.rs` on a
/// non-finite table): thermal and geometry parameters of `[motor.thermal]`, `[motor.jacket]`,
/// `[inverter.thermal]`, `[inverter.cold_plate]` and `[radiator.core]` whose declared range
/// has no upper bound, or admits values so small (5e-324, 1e-20) that the tables overflow.
/// Reported for a fix in the core's parameter declarations: remove each entry once its key
/// is refused in one line. A panic at any other key fails the test, and the random mutations
/// leave these lines out until then.
const KNOWN_LIBRARY_PANICS: &[(usize, &str)] = &[];

/// The lines of the library that [`KNOWN_LIBRARY_PANICS`] names.
fn known_lines() -> Vec<usize> {
    KNOWN_LIBRARY_PANICS.iter().map(|(l, _)| *l).collect()
}

/// Loads a library text and builds B3's model from it (what `evtms run --components` does).
fn library_then_b3(t: &str) {
    if let Ok(lib) = parse_components("c.toml", t, None, None)
        && let Ok(l) = evtms_io::layouts::parse_layout_text_with("B3.toml", B3, None, lib)
    {
        let _ = TmsModel::try_from_layout(&l, 298.15);
    }
}

#[test]
fn every_number_of_b3_at_hostile_values_never_panics() {
    let panics = sweep(B3, |t| {
        if let Ok(l) = parse_layout("l.toml", t, None, None) {
            let _ = TmsModel::try_from_layout(&l, 298.15);
        }
    });
    assert!(panics.is_empty(), "{panics:#?}");
}

#[test]
fn every_number_of_the_library_at_hostile_values_panics_nowhere_new() {
    let known: Vec<String> = KNOWN_LIBRARY_PANICS.iter().map(|(l, k)| format!("line {l} `{k}` ")).collect();
    let panics = sweep(builtin_text(), library_then_b3);
    let new: Vec<&String> = panics.iter().filter(|p| !known.iter().any(|k| p.starts_with(k.as_str()))).collect();
    assert!(new.is_empty(), "new panics: {new:#?}");
}
