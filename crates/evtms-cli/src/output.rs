//! Writing results, all or nothing: output sets (folders renamed into place as a whole),
//! files under temporary names, JSON summaries, and a checked stdout.

use crate::UsageError;
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Creates (if needed) the output directory given with `--out`.
pub fn out_dir(dir: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(dir)
        .map_err(|e| UsageError(format!("{}: cannot create output directory: {e}", dir.display())))?;
    Ok(dir.to_path_buf())
}

/// Writes `value` as pretty JSON to `path` (via a temporary file and a rename).
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    write_file_whole(path, (text + "\n").as_bytes())
}

/// Writes text to `path` atomically.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    write_file_whole(path, text.as_bytes())
}

/// A scratch directory, removed (with everything in it) when dropped, however the command ends.
pub struct ScratchDir(pub PathBuf);

impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes formatted text to stdout, checked: a full or broken stdout is an error naming it
/// (exit code 1), never a panic.
pub fn print_fmt(args: std::fmt::Arguments) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_fmt(args).and_then(|_| out.flush()).map_err(|e| anyhow::anyhow!("stdout: cannot write: {e}"))
}

/// The file in every output folder that marks it as evtms results (and says whose).
pub const MARKER: &str = ".evtms-output.json";

/// Temporary output folders and the folders they stand for, for messages.
static SHOWN_AS: std::sync::Mutex<Vec<(String, String)>> = std::sync::Mutex::new(Vec::new());

fn shown_as(tmp: &Path, dir: &Path) {
    let mut v = SHOWN_AS.lock().unwrap_or_else(|p| p.into_inner());
    v.push((tmp.display().to_string(), dir.display().to_string()));
}

/// `message` with every temporary output folder replaced by the folder it stands for: an
/// error while writing `.o.evtms-tmp-7/timeseries.csv` is reported as `o/timeseries.csv`.
pub fn as_shown(message: &str) -> String {
    let v = SHOWN_AS.lock().unwrap_or_else(|p| p.into_inner());
    v.iter().fold(message.to_string(), |m, (tmp, dir)| m.replace(tmp.as_str(), dir))
}

/// A set of outputs written as a whole: into a temporary folder beside `DIR`, renamed to
/// `DIR` by [`OutputSet::commit`]. A lock file beside `DIR` keeps a second writer out; a
/// folder holding an earlier run's results is refused unless `force`, which replaces the
/// whole set; a non-empty folder that holds no evtms results is always refused. Dropped
/// without a commit (an error, a panic), the temporaries are removed; a signal removes them
/// too (see [`crate::interrupt`]).
pub struct OutputSet {
    dir: PathBuf,
    tmp: PathBuf,
    lock: PathBuf,
    committed: bool,
}

fn sibling(dir: &Path, name: &std::ffi::OsStr, suffix: &str) -> PathBuf {
    let mut n = std::ffi::OsString::from(".");
    n.push(name);
    n.push(suffix);
    dir.with_file_name(n)
}

/// Whether process `pid` exists.
fn alive(pid: i32) -> bool {
    // SAFETY: signal 0 only checks that the process exists and may be signalled.
    pid > 0
        && (unsafe { libc::kill(pid, 0) } == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM))
}

impl OutputSet {
    /// Starts an output set for `dir` (see the type).
    pub fn begin(dir: &Path, force: bool) -> Result<Self> {
        let shown = dir.display();
        let Some(name) = dir.file_name() else {
            return Err(UsageError(format!("--out {shown}: give the output folder by name")).into());
        };
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent)
            .map_err(|e| UsageError(format!("{shown}: cannot create output directory: {e}")))?;
        let dir = dir.to_path_buf();
        let lock = sibling(&dir, name, ".evtms-lock");
        Self::take_lock(&dir, &lock)?;
        // from here on, dropping `set` removes the lock (and the temporary folder)
        let mut set = Self {
            tmp: sibling(&dir, name, &format!(".evtms-tmp-{}", std::process::id())),
            dir,
            lock,
            committed: false,
        };
        set.check_existing(force)?;
        crate::interrupt::register(&set.tmp);
        crate::interrupt::remove(&set.tmp);
        shown_as(&set.tmp, &set.dir);
        std::fs::create_dir(&set.tmp)
            .map_err(|e| UsageError(format!("{shown}: cannot create output directory ({}: {e})", set.tmp.display())))?;
        set.committed = false;
        Ok(set)
    }

    fn take_lock(dir: &Path, lock: &Path) -> Result<()> {
        use std::io::Write;
        for _ in 0..2 {
            match std::fs::OpenOptions::new().write(true).create_new(true).open(lock) {
                Ok(mut f) => {
                    crate::interrupt::register(lock);
                    let _ = writeln!(f, "{}", std::process::id());
                    return Ok(());
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(lock).unwrap_or_default();
                    let young = std::fs::metadata(lock)
                        .and_then(|m| m.modified())
                        .ok()
                        .and_then(|t| t.elapsed().ok())
                        .is_some_and(|a| a.as_secs() < 10);
                    match text.trim().parse::<i32>() {
                        Ok(pid) if alive(pid) => {
                            return Err(UsageError(format!(
                                "{}: another evtms (pid {pid}) is writing this folder (lock file {})",
                                dir.display(),
                                lock.display()
                            ))
                            .into());
                        }
                        Err(_) if young => {
                            return Err(UsageError(format!(
                                "{}: another evtms is writing this folder (lock file {})",
                                dir.display(),
                                lock.display()
                            ))
                            .into());
                        }
                        // the writer is gone: a stale lock
                        _ => {
                            let _ = std::fs::remove_file(lock);
                        }
                    }
                }
                Err(e) => {
                    return Err(UsageError(format!("{}: cannot create output directory: {e}", dir.display())).into());
                }
            }
        }
        Err(UsageError(format!("{}: cannot take the lock file {}", dir.display(), lock.display())).into())
    }

    fn check_existing(&self, force: bool) -> Result<()> {
        let shown = self.dir.display();
        let Ok(meta) = std::fs::symlink_metadata(&self.dir) else { return Ok(()) };
        if !meta.is_dir() {
            return Err(UsageError(format!("{shown}: exists and is not a folder")).into());
        }
        let mut entries =
            std::fs::read_dir(&self.dir).map_err(|e| UsageError(format!("{shown}: cannot read the folder: {e}")))?;
        if entries.next().is_none() {
            return Ok(());
        }
        if !self.dir.join(MARKER).is_file() {
            return Err(UsageError(format!(
                "{shown}: the folder is not empty and holds no evtms results; give a new or empty folder"
            ))
            .into());
        }
        if !force {
            return Err(UsageError(format!(
                "{shown}: holds the results of an earlier run; give --force to replace them, or another folder"
            ))
            .into());
        }
        Ok(())
    }

    /// The folder to write the outputs into (the temporary one).
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Puts the set in place as a whole: marks it, then renames it to `DIR` (an earlier set
    /// there is moved aside first and removed after).
    pub fn commit(mut self, command: &str) -> Result<()> {
        let marker = serde_json::json!({
            "written_by": format!("evtms {}", env!("CARGO_PKG_VERSION")),
            "command": command,
            "pid": std::process::id(),
        });
        write_json(&self.tmp.join(MARKER), &marker)?;
        let name = self.dir.file_name().unwrap_or_default().to_owned();
        let old = sibling(&self.dir, &name, &format!(".evtms-old-{}", std::process::id()));
        let mut registry = crate::interrupt::hold();
        let non_empty = std::fs::read_dir(&self.dir).is_ok_and(|mut d| d.next().is_some());
        if non_empty {
            std::fs::rename(&self.dir, &old)
                .with_context(|| format!("{}: cannot move the earlier results aside", self.dir.display()))?;
            registry.push(old.clone());
        }
        if let Err(e) = std::fs::rename(&self.tmp, &self.dir) {
            if non_empty {
                let _ = std::fs::rename(&old, &self.dir);
                registry.retain(|p| p != &old);
            }
            return Err(anyhow::anyhow!("{}: cannot put the outputs in place: {e}", self.dir.display()));
        }
        registry.retain(|p| p != &self.tmp);
        self.committed = true;
        drop(registry);
        if non_empty {
            crate::interrupt::remove(&old);
            crate::interrupt::unregister(&old);
        }
        Ok(())
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        if !self.committed {
            crate::interrupt::remove(&self.tmp);
            crate::interrupt::unregister(&self.tmp);
        }
        let _ = std::fs::remove_file(&self.lock);
        crate::interrupt::unregister(&self.lock);
    }
}

/// Writes `bytes` to `path` as a whole: under a temporary name beside it (removed on an
/// error or a signal), then renamed.
pub fn write_file_whole(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".partial-{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    crate::interrupt::register(&tmp);
    let r = std::fs::write(&tmp, bytes).map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display())).and_then(
        |_| std::fs::rename(&tmp, path).map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display())),
    );
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    crate::interrupt::unregister(&tmp);
    r
}

/// Refuses a time series of more than [`MAX_OUTPUT_ROWS`] rows (`duration_s` at `sample_hz`)
/// before the run.
pub fn check_rows(duration_s: f64, sample_hz: f64) -> Result<(), UsageError> {
    use evtms_io::limits::MAX_OUTPUT_ROWS;
    if duration_s * sample_hz > MAX_OUTPUT_ROWS {
        return Err(UsageError(format!(
            "--sample-hz {sample_hz}: {duration_s:.0} s at {sample_hz} Hz gives more than {MAX_OUTPUT_ROWS:.0} rows of \
             time series (the limit, docs/limits.md); lower --sample-hz"
        )));
    }
    Ok(())
}
