//! `evtms fmu`: the TMS model (or the whole car) as an FMI 2.0 / 3.0 co-simulation FMU.

use super::conditions::ConditionArgs;
use crate::UsageError;
use crate::output::ScratchDir;
use anyhow::{Context, Result};
use evtms_fmu::config::{
    COMPONENTS_FILE, CONFIG_FILE, Conditions, DriveInput, FmuConfig, LAYOUT_FILE, Part, VEHICLE_FILE, model_identifier,
    new_token, write_resources,
};
use evtms_fmu::variables::Causality;
use evtms_fmu::{Instance, Setup, description};
use evtms_io::layouts::load_layout;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Which part of the model the FMU holds.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum PartArg {
    /// hydraulics and thermal network; inputs: heat powers, vehicle speed, ambient
    Tms,
    /// vehicle, e-drives, hydraulics and thermal network; input: the speed set point
    Full,
}

/// What drives the vehicle of part `full`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum DriveInputArg {
    /// a speed set point (the driving cycle) that the driver model follows
    Speed,
    /// the four motor torques and a friction-brake force
    Torque,
}

/// Build a co-simulation FMU (FMI 2.0 or 3.0) of a layout's TMS
#[derive(clap::Args)]
pub struct Args {
    /// Layout: a built-in name (A1 A2 B1 B2 B3) or a layout TOML file
    #[arg(long, value_name = "NAME|FILE")]
    layout: String,
    /// The part of the model in the FMU
    #[arg(long, value_enum, default_value = "tms")]
    part: PartArg,
    /// What drives the vehicle of part full
    #[arg(long, value_enum, default_value = "speed")]
    drive_input: DriveInputArg,
    /// FMI version of the FMU: 2 or 3
    #[arg(long, default_value_t = 3, value_name = "2|3")]
    fmi: u8,
    /// Output file (.fmu)
    #[arg(short = 'o', long = "output", value_name = "FILE.fmu", required_unless_present = "list")]
    output: Option<PathBuf>,
    /// Largest internal integration step [ms] (a communication step is split into equal steps)
    #[arg(long, default_value_t = 1.0, value_name = "MS", allow_negative_numbers = true)]
    step_ms: f64,
    /// Default experiment stop time written to the model description [s]
    #[arg(long, default_value_t = 2075.0, value_name = "S", allow_negative_numbers = true)]
    stop_time_s: f64,
    /// The FMU's shared library (default: libevtms_fmu.so next to the evtms executable)
    #[arg(long, value_name = "FILE")]
    lib: Option<PathBuf>,
    /// Print the FMU's variables (value reference, causality, variability, unit, meaning) and stop
    #[arg(long)]
    list: bool,
    #[command(flatten)]
    conditions: ConditionArgs,
}

/// The platform directory of the binary and the library's file name.
fn platform(fmi: u8) -> Result<&'static str> {
    match (std::env::consts::OS, std::env::consts::ARCH, fmi) {
        ("linux", "x86_64", 2) => Ok("linux64"),
        ("linux", "x86_64", 3) => Ok("x86_64-linux"),
        ("linux", "aarch64", 3) => Ok("aarch64-linux"),
        (os, arch, v) => Err(UsageError(format!(
            "no FMI {v} platform name for {arch}-{os} (supported: x86_64 Linux; aarch64 Linux with FMI 3)"
        ))
        .into()),
    }
}

fn find_library(given: Option<&Path>) -> Result<PathBuf> {
    if let Some(p) = given {
        if p.is_file() {
            return Ok(p.to_path_buf());
        }
        return Err(UsageError(format!("--lib {}: no such file", p.display())).into());
    }
    if let Some(p) = std::env::var_os("EVTMS_FMU_LIB").map(PathBuf::from) {
        if p.is_file() {
            return Ok(p);
        }
        return Err(UsageError(format!("EVTMS_FMU_LIB={}: no such file", p.display())).into());
    }
    let exe = std::env::current_exe().context("finding the evtms executable")?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    // cargo builds the library beside evtms (deps/, as a dependency of evtms; and the
    // top directory with `-p evtms-fmu`): the newer one is the one that matches this evtms
    let newest = [dir.join("libevtms_fmu.so"), dir.join("deps").join("libevtms_fmu.so")]
        .into_iter()
        .filter_map(|p| std::fs::metadata(&p).and_then(|m| m.modified()).ok().map(|t| (t, p)))
        .max_by_key(|(t, _)| *t);
    if let Some((_, p)) = newest {
        return Ok(p);
    }
    Err(UsageError(format!(
        "the FMU library libevtms_fmu.so is not next to {}: build it with `cargo build --release -p evtms-fmu`, or give --lib FILE",
        exe.display()
    ))
    .into())
}

/// Text of the component library the layout uses.
fn components_text(args: &Args, layout_text: &str) -> Result<String> {
    let from_layout = || -> Option<PathBuf> {
        let t: toml::Table = toml::from_str(layout_text).ok()?;
        let p = PathBuf::from(t.get("components")?.as_str()?);
        let base = Path::new(&args.layout).parent().unwrap_or(Path::new("."));
        Some(if p.is_relative() { base.join(p) } else { p })
    };
    match args.conditions.components.clone().or_else(from_layout) {
        Some(p) => {
            std::fs::read_to_string(&p).map_err(|e| UsageError(format!("{}: cannot read: {e}", p.display())).into())
        }
        None => Ok(evtms_io::components::builtin_text().to_string()),
    }
}

pub fn run(a: Args) -> Result<()> {
    let cond = a.conditions.conditions()?;
    if a.fmi != 2 && a.fmi != 3 {
        return Err(UsageError(format!("--fmi {}: must be 2 or 3", a.fmi)).into());
    }
    if !(a.step_ms.is_finite() && (0.1..=100.0).contains(&a.step_ms)) {
        return Err(UsageError(format!("--step-ms {}: must lie in 0.1…100 ms", a.step_ms)).into());
    }
    if !(a.stop_time_s.is_finite() && a.stop_time_s > 0.0) {
        return Err(UsageError(format!("--stop-time-s {}: must be > 0", a.stop_time_s)).into());
    }
    if let Some(o) = &a.output
        && o.extension().and_then(|e| e.to_str()) != Some("fmu")
    {
        return Err(UsageError(format!("-o {}: an FMU file name ends in .fmu", o.display())).into());
    }
    let part = match a.part {
        PartArg::Tms => Part::Tms,
        PartArg::Full => Part::Full,
    };
    let drive_input = match (a.drive_input, part) {
        (DriveInputArg::Speed, _) => DriveInput::Speed,
        (DriveInputArg::Torque, Part::Full) => DriveInput::Torque,
        (DriveInputArg::Torque, Part::Tms) => {
            return Err(UsageError("--drive-input torque: part tms has no vehicle (use --part full)".into()).into());
        }
    };
    let loaded = load_layout(&a.layout, a.conditions.components.as_deref())?;
    let vehicle_text = match (&a.conditions.vehicle, part) {
        (Some(p), Part::Full) => {
            Some(std::fs::read_to_string(p).map_err(|e| UsageError(format!("{}: cannot read: {e}", p.display())))?)
        }
        (Some(_), Part::Tms) => {
            return Err(UsageError("--vehicle: part tms has no vehicle (use --part full)".into()).into());
        }
        _ => None,
    };
    let components = components_text(&a, &loaded.text)?;
    let model_identifier = model_identifier(&loaded.layout.name, part);
    let config = FmuConfig {
        token: new_token(&[&loaded.text, &components, vehicle_text.as_deref().unwrap_or("")]),
        fmi: a.fmi,
        part,
        drive_input,
        model_identifier: model_identifier.clone(),
        layout_name: loaded.layout.name.clone(),
        step_s: a.step_ms * 1e-3,
        conditions: Conditions::from_run(&cond),
    };
    // the resources, staged and loaded exactly as an instance will load them
    let stage = std::env::temp_dir().join(format!("evtms-fmu-{}", std::process::id()));
    let _cleanup = ScratchDir(stage.clone());
    let res = stage.join("resources");
    write_resources(&res, &config, &loaded.text, &components, vehicle_text.as_deref())
        .with_context(|| format!("writing {}", res.display()))?;
    let setup = Setup::load(&res).map_err(|e| {
        UsageError(format!(
            "the FMU resources do not load ({e}); files the layout, components or vehicle refer to are not embedded"
        ))
    })?;
    let inst = Instance::new(setup, &config.token).map_err(|e| UsageError(e.to_string()))?;
    let vars = &inst.vars;
    if a.list {
        println!("{:>4}  {:<34} {:<11} {:<10} {:<7} description", "vr", "name", "causality", "variab.", "unit");
        for v in &vars.list {
            let (c, var) = (v.causality.name(), v.variability.name());
            let start = v.start.map(|s| format!(" (start {s})")).unwrap_or_default();
            println!("{:>4}  {:<34} {:<11} {:<10} {:<7} {}{start}", v.vr, v.name, c, var, v.unit, v.description);
        }
        return Ok(());
    }
    let Some(output) = &a.output else { return Err(UsageError("-o FILE.fmu is required".into()).into()) };
    let plat = platform(a.fmi)?;
    let lib = find_library(a.lib.as_deref())?;
    let xml = match a.fmi {
        2 => description::fmi2(&config, vars, a.stop_time_s),
        _ => description::fmi3(&config, vars, a.stop_time_s),
    };
    let binary = stripped(&lib, &stage)?;
    // the zip, under a temporary name renamed at the end
    let mut tmp = output.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = PathBuf::from(tmp);
    let written = (|| -> Result<()> {
        let file =
            std::fs::File::create(&tmp).map_err(|e| UsageError(format!("{}: cannot create: {e}", tmp.display())))?;
        let mut z = zip::ZipWriter::new(file);
        let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        let mut add = |name: &str, bytes: &[u8], mode: u32| -> Result<()> {
            z.start_file(name, opts.unix_permissions(mode))?;
            z.write_all(bytes)?;
            Ok(())
        };
        add("modelDescription.xml", xml.as_bytes(), 0o644)?;
        add(&format!("binaries/{plat}/{model_identifier}.so"), &binary, 0o755)?;
        for f in [LAYOUT_FILE, COMPONENTS_FILE, VEHICLE_FILE, CONFIG_FILE] {
            let p = res.join(f);
            if p.exists() {
                add(&format!("resources/{f}"), &std::fs::read(&p)?, 0o644)?;
            }
        }
        add("documentation/index.html", description::documentation(&config, vars).as_bytes(), 0o644)?;
        z.finish()?;
        Ok(())
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, output).with_context(|| format!("writing {}", output.display()))?;
    let n = |c: Causality| vars.list.iter().filter(|v| v.causality == c).count();
    println!(
        "wrote {}: FMI {}.0 co-simulation, {} part {}, {} inputs, {} parameters, {} outputs, internal step {} ms, binaries/{plat}",
        output.display(),
        a.fmi,
        config.layout_name,
        part.name(),
        n(Causality::Input),
        n(Causality::Parameter),
        n(Causality::Output),
        a.step_ms
    );
    Ok(())
}

/// The library without debug information when `strip` is at hand (a quarter of the size).
fn stripped(lib: &Path, stage: &Path) -> Result<Vec<u8>> {
    let copy = stage.join("lib.so");
    let ok = std::process::Command::new("strip")
        .arg("--strip-debug")
        .arg("-o")
        .arg(&copy)
        .arg(lib)
        .stderr(std::process::Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    let src = if ok { copy } else { lib.to_path_buf() };
    std::fs::read(&src).with_context(|| format!("reading {}", src.display()))
}
