//! Hostile but realistic use of the `evtms` command line (issue 15): crashes, memory without
//! bound, lost or mixed results, hangs, wrong exit codes, unclear messages. Every case
//! asserts the exit code, the key words of the one-line message and the state of the output
//! folder. Every run is bounded: 3 GiB of address space (`ulimit -v`) and a timeout, so a
//! regression fails instead of hanging or swapping CI.
//!
//! The topics are in `tests/hostile/`; this file holds the harness.

#[path = "hostile/components.rs"]
mod components;
#[path = "hostile/cycles.rs"]
mod cycles;
#[path = "hostile/fmu.rs"]
mod fmu;
#[path = "hostile/inputs.rs"]
mod inputs;
#[path = "hostile/layouts.rs"]
mod layouts;
#[path = "hostile/outputs.rs"]
mod outputs;
#[path = "hostile/stdout.rs"]
mod stdout;
#[path = "hostile/xil_outputs.rs"]
mod xil_outputs;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Address space of one `evtms` run \[KiB\] (3 GiB).
const MEMORY_KIB: u64 = 3 << 20;
/// Time one failing `evtms` run may take \[s\].
const QUICK_S: u64 = 20;

/// What a run gave.
#[derive(Debug)]
pub struct Ran {
    /// exit code (`None`: ended by a signal)
    pub code: Option<i32>,
    /// stdout
    pub stdout: String,
    /// stderr
    pub stderr: String,
    /// wall time
    pub wall: Duration,
}

/// How to run one case.
pub struct Run<'a> {
    args: Vec<String>,
    cwd: Option<&'a Path>,
    stdout: Option<Stdio>,
    timeout_s: u64,
    file_blocks: Option<u64>,
}

/// A run of `evtms args`.
pub fn run<S: AsRef<str>>(args: &[S]) -> Run<'static> {
    Run {
        args: args.iter().map(|s| s.as_ref().to_string()).collect(),
        cwd: None,
        stdout: None,
        timeout_s: QUICK_S,
        file_blocks: None,
    }
}

impl<'a> Run<'a> {
    /// stdout goes to `s` (e.g. `/dev/full`) instead of a pipe.
    pub fn stdout(mut self, s: Stdio) -> Self {
        self.stdout = Some(s);
        self
    }
    /// Limits every file it writes to `blocks` (of the shell's `ulimit -f`), with SIGXFSZ
    /// ignored: a write past it fails with "File too large", as on a full disk.
    pub fn file_limit(mut self, blocks: u64) -> Self {
        self.file_blocks = Some(blocks);
        self
    }
    /// Allows `s` seconds.
    pub fn timeout(mut self, s: u64) -> Self {
        self.timeout_s = s;
        self
    }
    /// Starts it, bounded in memory; the child and its command.
    pub fn spawn(self) -> std::process::Child {
        let mut c = Command::new("sh");
        c.arg("-c")
            .arg(match self.file_blocks {
                Some(b) => format!("ulimit -v {MEMORY_KIB}; ulimit -f {b}; trap '' XFSZ; exec \"$0\" \"$@\""),
                None => format!("ulimit -v {MEMORY_KIB}; exec \"$0\" \"$@\""),
            })
            .arg(env!("CARGO_BIN_EXE_evtms"))
            .args(&self.args)
            .stdin(Stdio::null())
            .stderr(Stdio::piped())
            .stdout(self.stdout.unwrap_or_else(Stdio::piped));
        if let Some(d) = self.cwd {
            c.current_dir(d);
        }
        c.spawn().expect("start evtms")
    }
    /// Runs it to its end (or kills it at the timeout and fails the test).
    pub fn go(self) -> Ran {
        let (args, limit) = (self.args.join(" "), self.timeout_s);
        if std::env::var_os("HOSTILE_LIST").is_some() {
            // `HOSTILE_LIST=1 cargo test … -- --nocapture | grep -c '^case: '` counts the cases
            println!("case: evtms {args}");
        }
        let start = Instant::now();
        let child = self.spawn();
        wait_bounded(child, limit, &args, start)
    }
}

/// Waits for `child`, killing it after `limit_s` seconds (and failing).
pub fn wait_bounded(mut child: std::process::Child, limit_s: u64, what: &str, start: Instant) -> Ran {
    use std::io::Read;
    // read the pipes on threads: a chatty child must not block on a full pipe
    let mut out = child.stdout.take();
    let mut err = child.stderr.take();
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(o) = out.as_mut() {
            let _ = o.read_to_string(&mut s);
        }
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(e) = err.as_mut() {
            let _ = e.read_to_string(&mut s);
        }
        s
    });
    let status = loop {
        if let Some(st) = child.try_wait().expect("wait") {
            break st;
        }
        if start.elapsed() > Duration::from_secs(limit_s) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("`evtms {what}` took more than {limit_s} s: killed (a hang)");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Ran { code: status.code(), stdout: t_out.join().unwrap(), stderr: t_err.join().unwrap(), wall: start.elapsed() }
}

impl Ran {
    /// Asserts exit code `code`, no panic, one line on stderr holding every word of `words`.
    #[track_caller]
    pub fn fails(&self, code: i32, words: &[&str]) -> &Self {
        let err = &self.stderr;
        assert_eq!(self.code, Some(code), "exit code; stderr: {err}");
        assert!(!err.contains("panicked") && !err.contains("RUST_BACKTRACE"), "a panic: {err}");
        assert!(!err.contains("ZipWriter"), "a debug print: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "one line expected: {err}");
        assert!(err.starts_with("evtms: error: ") || err.starts_with("error: "), "our format: {err}");
        for w in words {
            assert!(err.contains(w), "`{w}` not in: {err}");
        }
        self
    }
    /// Asserts a usage error (exit code 2) naming every word.
    #[track_caller]
    pub fn usage(&self, words: &[&str]) -> &Self {
        self.fails(2, words)
    }
    /// Asserts success.
    #[track_caller]
    pub fn ok(&self) -> &Self {
        assert_eq!(self.code, Some(0), "stderr: {}", self.stderr);
        assert!(!self.stderr.contains("panicked"), "{}", self.stderr);
        self
    }
}

/// A fresh, empty folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("evtms-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `text` to `dir/name`; its path as text.
pub fn put(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// The names in a folder (sorted), hidden ones included.
pub fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| r.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// Asserts that `dir` holds nothing but `keep` (no temporaries, locks or partial files).
#[track_caller]
pub fn only(dir: &Path, keep: &[&str]) {
    let mut want: Vec<String> = keep.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(names(dir), want, "contents of {}", dir.display());
}

/// A path as text.
pub fn s(p: &Path) -> String {
    p.display().to_string()
}
