//! Cycle files: limits on size, rows, duration and speed; sources that never end; malformed
//! text. Each case through `evtms cycles --cycle`, and the limits also through `drive` and
//! `run`, which read cycles the same way.

use super::*;

/// Every command that reads a cycle, with the cycle argument last.
fn readers(cycle: &str) -> Vec<Vec<String>> {
    let v = |a: &[&str]| a.iter().map(|s| s.to_string()).chain([cycle.to_string()]).collect::<Vec<_>>();
    vec![v(&["cycles", "--cycle"]), v(&["drive", "--cycle"]), v(&["run", "--layout", "B3", "--cycle"])]
}

#[test]
fn a_cycle_lasting_1e308_s_is_refused_at_its_line_at_once() {
    let d = scratch("cyc-long");
    let p = put(&d, "long.csv", "time_s,speed_kmh\n0,0\n10,50\n1e308,0\n");
    for args in readers(&p) {
        let r = run(&args).go();
        r.usage(&[&format!("{p}:4:"), "172800 s", "longest"]);
        assert!(r.wall < Duration::from_secs(5), "no hang: {:?}", r.wall);
    }
    // one second over 48 h is refused, 48 h exactly is a cycle
    let over = put(&d, "over.csv", "time_s,speed_kmh\n0,0\n172800.5,0\n");
    run(&["cycles", "--cycle", &over]).go().usage(&[":3:", "48 h"]);
    let at = put(&d, "at.csv", "time_s,speed_kmh\n0,0\n172800,0\n");
    run(&["cycles", "--cycle", &at]).go().ok();
    // the limit counts from the first row, not from zero
    let shifted = put(&d, "shifted.csv", "time_s,speed_kmh\n1e6,0\n1000100,10\n");
    run(&["cycles", "--cycle", &shifted]).go().ok();
}

#[test]
fn a_cycle_speed_of_1e308_is_one_usage_error_naming_file_and_line() {
    let d = scratch("cyc-fast");
    for (name, v) in [("huge.csv", "1e308"), ("over.csv", "500.1"), ("inf.csv", "inf")] {
        let p = put(&d, name, &format!("time_s,speed_kmh\n0,0\n1,{v}\n2,0\n"));
        for args in readers(&p) {
            let r = run(&args).go();
            r.usage(&[&format!("{p}:3:"), "km/h"]);
            assert_eq!(r.stderr.matches("above").count(), 1, "said once: {}", r.stderr);
        }
    }
    let ok = put(&d, "fast.csv", "time_s,speed_kmh\n0,0\n1,500\n");
    run(&["cycles", "--cycle", &ok]).go().ok();
}

#[test]
fn sources_that_never_end_stop_at_the_size_limit() {
    let d = scratch("cyc-endless");
    // /dev/zero, through every reader: the limit, not the memory, ends it
    for args in readers("/dev/zero") {
        let r = run(&args).go();
        r.usage(&["/dev/zero", "64 MiB"]);
    }
    // a FIFO fed without end
    let fifo = d.join("fifo.csv");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let f2 = fifo.clone();
    let feeder = std::thread::spawn(move || {
        use std::io::Write;
        let Ok(mut w) = std::fs::OpenOptions::new().write(true).open(&f2) else { return };
        let _ = w.write_all(b"time_s,speed_kmh\n");
        let row = b"0,0\n".repeat(4096);
        while w.write_all(&row).is_ok() {}
    });
    run(&["cycles", "--cycle", fifo.to_str().unwrap()]).go().usage(&["fifo.csv", "64 MiB"]);
    feeder.join().unwrap();
    // a regular file over the limit is refused before it is read (a sparse file: no disk)
    let big = d.join("big.csv");
    std::fs::File::create(&big).unwrap().set_len(65 << 20).unwrap();
    let r = run(&["cycles", "--cycle", big.to_str().unwrap()]).go();
    r.usage(&["big.csv", "64 MiB"]);
    assert!(r.wall < Duration::from_secs(2), "refused before reading: {:?}", r.wall);
}

#[test]
fn more_rows_than_the_limit_are_refused_at_the_first_row_over() {
    let d = scratch("cyc-rows");
    let mut text = String::from("time_s,speed_kmh\n");
    for k in 0..2_000_001u32 {
        text.push_str(&format!("{},0\n", f64::from(k) * 0.01));
    }
    let p = put(&d, "rows.csv", &text);
    run(&["cycles", "--cycle", &p]).timeout(60).go().usage(&[&format!("{p}:2000002:"), "2000000 data rows"]);
}

#[test]
fn malformed_cycle_text_is_one_usage_error() {
    let d = scratch("cyc-text");
    let cases: &[(&str, &[u8], &[&str])] = &[
        ("empty.csv", b"", &["empty"]),
        ("blank.csv", b"\n\n  \n", &["empty"]),
        ("comments.csv", b"# only\n# comments\n", &["time_s"]),
        ("header_only.csv", b"time_s,speed_kmh\n", &["at least 2 data rows"]),
        ("one_row.csv", b"time_s,speed_kmh\n0,0\n", &["at least 2 data rows"]),
        ("no_time.csv", b"speed_kmh\n0\n1\n", &["missing column `time_s`"]),
        ("unknown_col.csv", b"time_s,speed_kmh,slope\n0,0,0\n1,1,1\n", &[":1:", "unknown column `slope`"]),
        ("nan_time.csv", b"time_s,speed_kmh\n0,0\nNaN,1\n", &[":3:", "finite"]),
        ("neg_inf_time.csv", b"time_s,speed_kmh\n0,0\n-inf,1\n", &[":3:"]),
        ("backwards.csv", b"time_s,speed_kmh\n5,0\n4,1\n", &[":3:", "not after"]),
        ("same_time.csv", b"time_s,speed_kmh\n0,0\n0,1\n", &[":3:", "not after"]),
        ("negative.csv", b"time_s,speed_kmh\n0,0\n1,-0.1\n", &[":3:", "negative"]),
        ("words.csv", b"time_s,speed_kmh\n0,0\n1,fast\n", &[":3:", "`fast`"]),
        ("hex.csv", b"time_s,speed_kmh\n0,0\n1,0x10\n", &[":3:", "not a number"]),
        ("empty_field.csv", b"time_s,speed_kmh\n0,0\n1,\n", &[":3:", "not a number"]),
        ("ragged.csv", b"time_s,speed_kmh\n0,0\n1,2,3\n", &[":3:", "fields"]),
        ("short_row.csv", b"time_s,speed_kmh\n0,0\n1\n", &[":3:", "fields"]),
        ("grade.csv", b"time_s,speed_kmh,grade_pct\n0,0,0\n1,1,101\n", &[":3:", "grade"]),
        ("grade_nan.csv", b"time_s,speed_kmh,grade_pct\n0,0,0\n1,1,NaN\n", &[":3:", "grade_pct"]),
        ("not_utf8.csv", b"time_s,speed_kmh\n0,0\n1,\xff\xfe\n", &[":3:", "UTF-8"]),
        ("nul.csv", b"time_s,speed_kmh\n0,0\n1,\0\n", &[":3:"]),
        ("quoted.csv", b"time_s,speed_kmh\n0,0\n\"1,5\",2\n", &[":3:", "not a number"]),
    ];
    for (name, bytes, words) in cases {
        let p = d.join(name);
        std::fs::write(&p, bytes).unwrap();
        let ps = s(&p);
        let mut w = vec![ps.as_str()];
        w.extend_from_slice(words);
        run(&["cycles", "--cycle", &ps]).go().usage(&w);
    }
    // a folder or a missing file as the cycle
    run(&["cycles", "--cycle", d.to_str().unwrap()]).go().usage(&["directory"]);
    run(&["cycles", "--cycle", "/nonexistent/c.csv"]).go().usage(&["/nonexistent/c.csv", "no such file"]);
    // CRLF line ends and comments are fine
    let p = d.join("crlf.csv");
    std::fs::write(&p, b"# a cycle\r\ntime_s,speed_kmh\r\n0,0\r\n1,10\r\n").unwrap();
    run(&["cycles", "--cycle", &s(&p)]).go().ok();
}
