//! Building the `.fmu` archive: resources staged and loaded exactly as an instance will load
//! them, the model description, the shared library (checked to be an ELF shared object that
//! exports the FMI functions, stripped of debug information when `strip` is at hand) and the
//! documentation, zipped in memory. Writing the archive to its file is the caller's (an
//! all-or-nothing write under a temporary name).

use crate::config::{COMPONENTS_FILE, CONFIG_FILE, FmuConfig, LAYOUT_FILE, VEHICLE_FILE, write_resources};
use crate::{Instance, Setup, description};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Largest shared library packed into an FMU \[bytes\].
pub const MAX_LIBRARY_BYTES: u64 = 512 << 20;

/// The functions a library must export to be packed (both FMI versions are in ours).
pub const REQUIRED_SYMBOLS: [&str; 4] = ["fmi2Instantiate", "fmi2DoStep", "fmi3InstantiateCoSimulation", "fmi3DoStep"];

/// Why an FMU could not be built.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    /// the user's choice cannot be packed (platform, library, resources)
    #[error("{0}")]
    Input(String),
    /// a file could not be read or written
    #[error("{path}: {message}")]
    Io {
        /// the file
        path: String,
        /// what failed
        message: String,
    },
}

impl PackageError {
    fn io(path: &Path, e: impl std::fmt::Display) -> Self {
        Self::Io { path: path.display().to_string(), message: e.to_string() }
    }
}

/// What goes into an FMU: its configuration and the texts of the files it embeds.
#[derive(Debug, Clone)]
pub struct Package {
    /// the configuration (`resources/evtms-fmu.toml`)
    pub config: FmuConfig,
    /// the layout TOML
    pub layout_text: String,
    /// the component library TOML
    pub components_text: String,
    /// the vehicle TOML (part `full` with a user vehicle)
    pub vehicle_text: Option<String>,
}

/// Stages the resources of `pkg` under `stage/resources` and instantiates them as an importer
/// would: the instance gives the variables, and an error means the FMU would not load.
pub fn stage(pkg: &Package, stage: &Path) -> Result<Instance, PackageError> {
    let res = stage.join("resources");
    write_resources(&res, &pkg.config, &pkg.layout_text, &pkg.components_text, pkg.vehicle_text.as_deref())
        .map_err(|e| PackageError::io(&res, e))?;
    let setup = Setup::load(&res).map_err(|e| {
        PackageError::Input(format!(
            "the FMU resources do not load ({e}); files the layout, components or vehicle refer to are not embedded"
        ))
    })?;
    Instance::new(setup, &pkg.config.token).map_err(|e| PackageError::Input(e.to_string()))
}

/// The FMI platform directory of this machine (`binaries/<platform>/`) for FMI version `fmi`.
pub fn platform(fmi: u8) -> Result<&'static str, PackageError> {
    match (std::env::consts::OS, std::env::consts::ARCH, fmi) {
        ("linux", "x86_64", 2) => Ok("linux64"),
        ("linux", "x86_64", 3) => Ok("x86_64-linux"),
        ("linux", "aarch64", 3) => Ok("aarch64-linux"),
        (os, arch, v) => Err(PackageError::Input(format!(
            "no FMI {v} platform name for {arch}-{os} (supported: x86_64 Linux; aarch64 Linux with FMI 3)"
        ))),
    }
}

/// The ELF machine number of this machine's architecture.
fn elf_machine() -> Option<u16> {
    match std::env::consts::ARCH {
        "x86_64" => Some(62),
        "aarch64" => Some(183),
        _ => None,
    }
}

/// Checks that `bytes` (read from `path`) are a 64-bit little-endian ELF shared object of this
/// machine's architecture whose symbol names include [`REQUIRED_SYMBOLS`].
pub fn check_library(path: &Path, bytes: &[u8]) -> Result<(), PackageError> {
    let bad = |why: String| PackageError::Input(format!("--lib {}: {why}", path.display()));
    if bytes.len() < 64 || &bytes[..4] != b"\x7fELF" {
        return Err(bad("not an ELF file (an FMU binary is a shared library, .so)".into()));
    }
    if bytes[4] != 2 || bytes[5] != 1 {
        return Err(bad("not a 64-bit little-endian ELF file".into()));
    }
    let e_type = u16::from_le_bytes([bytes[16], bytes[17]]);
    if e_type != 3 {
        return Err(bad(format!("an ELF file of type {e_type}, not a shared object (type 3, ET_DYN)")));
    }
    let machine = u16::from_le_bytes([bytes[18], bytes[19]]);
    if elf_machine().is_some_and(|m| m != machine) {
        return Err(bad(format!("built for ELF machine {machine}, not for this {}", std::env::consts::ARCH)));
    }
    // the dynamic string table holds each exported name, NUL-terminated after a NUL
    let missing: Vec<&str> = REQUIRED_SYMBOLS
        .iter()
        .copied()
        .filter(|s| {
            let mut needle = vec![0u8];
            needle.extend_from_slice(s.as_bytes());
            needle.push(0);
            !bytes.windows(needle.len()).any(|w| w == needle.as_slice())
        })
        .collect();
    if !missing.is_empty() {
        return Err(bad(format!("does not export the FMI functions ({} missing)", missing.join(", "))));
    }
    Ok(())
}

/// Reads the library at `path` (at most [`MAX_LIBRARY_BYTES`]) and checks it.
pub fn read_library(path: &Path) -> Result<Vec<u8>, PackageError> {
    use std::io::Read;
    let f = std::fs::File::open(path).map_err(|e| PackageError::Input(format!("--lib {}: {e}", path.display())))?;
    let mut bytes = Vec::new();
    f.take(MAX_LIBRARY_BYTES + 1).read_to_end(&mut bytes).map_err(|e| PackageError::io(path, e))?;
    if bytes.len() as u64 > MAX_LIBRARY_BYTES {
        return Err(PackageError::Input(format!(
            "--lib {}: larger than {} MiB, not an FMU library",
            path.display(),
            MAX_LIBRARY_BYTES >> 20
        )));
    }
    check_library(path, &bytes)?;
    Ok(bytes)
}

/// The library without debug information when `strip` is at hand (a quarter of the size),
/// else as it is; `scratch` holds the stripped copy.
fn stripped(lib: &Path, bytes: Vec<u8>, scratch: &Path) -> Vec<u8> {
    let copy: PathBuf = scratch.join("lib.so");
    let ok = std::process::Command::new("strip")
        .arg("--strip-debug")
        .arg("-o")
        .arg(&copy)
        .arg(lib)
        .stderr(std::process::Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    match ok.then(|| std::fs::read(&copy).ok()).flatten() {
        Some(b) if check_library(lib, &b).is_ok() => b,
        _ => bytes,
    }
}

/// The `.fmu` archive of `pkg` as bytes: `modelDescription.xml`, `binaries/<platform>/`,
/// `resources/` (from `stage`, as [`stage`] wrote them) and `documentation/index.html`.
/// `inst` is the instance [`stage`] returned; `lib` the shared library to pack.
pub fn archive(
    pkg: &Package,
    inst: &Instance,
    stage_dir: &Path,
    lib: &Path,
    stop_time_s: f64,
) -> Result<Vec<u8>, PackageError> {
    let plat = platform(pkg.config.fmi)?;
    let binary = stripped(lib, read_library(lib)?, stage_dir);
    let vars = &inst.vars;
    let xml = match pkg.config.fmi {
        2 => description::fmi2(&pkg.config, vars, stop_time_s),
        _ => description::fmi3(&pkg.config, vars, stop_time_s),
    };
    let res = stage_dir.join("resources");
    let mut files: Vec<(String, Vec<u8>, u32)> = vec![
        ("modelDescription.xml".into(), xml.into_bytes(), 0o644),
        (format!("binaries/{plat}/{}.so", pkg.config.model_identifier), binary, 0o755),
    ];
    for f in [LAYOUT_FILE, COMPONENTS_FILE, VEHICLE_FILE, CONFIG_FILE] {
        let p = res.join(f);
        if p.exists() {
            files.push((format!("resources/{f}"), std::fs::read(&p).map_err(|e| PackageError::io(&p, e))?, 0o644));
        }
    }
    files.push(("documentation/index.html".into(), description::documentation(&pkg.config, vars).into_bytes(), 0o644));
    zip_files(&files)
        .map_err(|e| PackageError::Io { path: "(the FMU archive in memory)".into(), message: e.to_string() })
}

/// Zips `(name, bytes, unix mode)` entries, deflated, in memory.
fn zip_files(files: &[(String, Vec<u8>, u32)]) -> zip::result::ZipResult<Vec<u8>> {
    let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (name, bytes, mode) in files {
        z.start_file(name.as_str(), opts.unix_permissions(*mode))?;
        z.write_all(bytes)?;
    }
    Ok(z.finish()?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_an_elf_shared_object_with_the_fmi_functions_is_a_library() {
        let p = Path::new("x.so");
        let e = |b: &[u8]| check_library(p, b).unwrap_err().to_string();
        assert!(e(b"#!/bin/sh\necho hello\n").contains("not an ELF file"));
        let mut elf = vec![0u8; 64];
        elf[..4].copy_from_slice(b"\x7fELF");
        (elf[4], elf[5]) = (2, 1);
        elf[16] = 2; // an executable
        elf[18..20].copy_from_slice(&elf_machine().unwrap_or(62).to_le_bytes());
        assert!(e(&elf).contains("not a shared object"));
        elf[16] = 3;
        assert!(e(&elf).contains("does not export the FMI functions"));
        for s in REQUIRED_SYMBOLS {
            elf.push(0);
            elf.extend_from_slice(s.as_bytes());
        }
        elf.push(0);
        assert!(check_library(p, &elf).is_ok());
    }
}
