//! `evtms fmu`: the TMS model (or the whole car) as an FMI 2.0 / 3.0 co-simulation FMU.

use super::conditions::ConditionArgs;
use crate::UsageError;
use crate::output::{ScratchDir, write_file_whole};
use anyhow::{Context, Result};
use evtms_fmu::config::{Conditions, DriveInput, FmuConfig, Part, model_identifier, new_token};
use evtms_fmu::package::{self, Package, PackageError};
use evtms_fmu::variables::Causality;
use evtms_io::layouts::load_layout;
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
    #[arg(long, default_value_t = 1.0, value_name = "MS", allow_hyphen_values = true)]
    step_ms: f64,
    /// Default experiment stop time written to the model description [s]
    #[arg(long, default_value_t = 2075.0, value_name = "S", allow_hyphen_values = true)]
    stop_time_s: f64,
    /// The FMU's shared library (default: libevtms_fmu.so next to the evtms executable)
    #[arg(long, value_name = "FILE")]
    lib: Option<PathBuf>,
    /// Print the FMU's variables (value reference, causality, variability, unit, meaning) and stop
    #[arg(long)]
    list: bool,
    /// Replace an existing FMU file
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    conditions: ConditionArgs,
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
        Some(p) => Ok(evtms_io::limits::read_toml_file(&p)?),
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
        && !a.list
    {
        check_output(o, a.force)?;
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
        (Some(p), Part::Full) => Some(evtms_io::limits::read_toml_file(p)?),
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
        model_identifier,
        layout_name: loaded.layout.name.clone(),
        step_s: a.step_ms * 1e-3,
        conditions: Conditions::from_run(&cond),
    };
    let pkg = Package { config, layout_text: loaded.text.clone(), components_text: components, vehicle_text };
    // the resources, staged and loaded exactly as an instance will load them
    let stage = std::env::temp_dir().join(format!("evtms-fmu-{}", std::process::id()));
    crate::interrupt::register(&stage);
    let _cleanup = ScratchDir(stage.clone());
    let inst = package::stage(&pkg, &stage).map_err(package_error)?;
    let vars = &inst.vars;
    if a.list {
        outln!("{:>4}  {:<34} {:<11} {:<10} {:<7} description", "vr", "name", "causality", "variab.", "unit");
        for v in &vars.list {
            let (c, var) = (v.causality.name(), v.variability.name());
            let start = v.start.map(|s| format!(" (start {s})")).unwrap_or_default();
            outln!("{:>4}  {:<34} {:<11} {:<10} {:<7} {}{start}", v.vr, v.name, c, var, v.unit, v.description);
        }
        return Ok(());
    }
    let Some(output) = &a.output else { return Err(UsageError("-o FILE.fmu is required".into()).into()) };
    let plat = package::platform(a.fmi).map_err(package_error)?;
    let lib = find_library(a.lib.as_deref())?;
    let bytes = package::archive(&pkg, &inst, &stage, &lib, a.stop_time_s).map_err(package_error)?;
    write_file_whole(output, &bytes)?;
    let n = |c: Causality| vars.list.iter().filter(|v| v.causality == c).count();
    outln!(
        "wrote {}: FMI {}.0 co-simulation, {} part {}, {} inputs, {} parameters, {} outputs, internal step {} ms, binaries/{plat}",
        output.display(),
        a.fmi,
        pkg.config.layout_name,
        part.name(),
        n(Causality::Input),
        n(Causality::Parameter),
        n(Causality::Output),
        a.step_ms
    );
    Ok(())
}

/// A packaging error: bad input (exit code 2) or a file that could not be written (1).
fn package_error(e: PackageError) -> anyhow::Error {
    match e {
        PackageError::Input(m) => UsageError(m).into(),
        e => e.into(),
    }
}

/// Checks `-o FILE.fmu` before any work: a file name ending in .fmu, in an existing folder,
/// not a folder itself, not an existing file unless `force`.
fn check_output(o: &Path, force: bool) -> Result<(), UsageError> {
    let shown = o.display();
    if o.is_dir() {
        return Err(UsageError(format!("-o {shown}: is a folder; give the FMU's file name (NAME.fmu)")));
    }
    if o.extension().and_then(|e| e.to_str()) != Some("fmu") {
        return Err(UsageError(format!("-o {shown}: an FMU file name ends in .fmu")));
    }
    let parent = o.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !parent.is_dir() {
        return Err(UsageError(format!("-o {shown}: the folder {} does not exist", parent.display())));
    }
    if o.exists() && !force {
        return Err(UsageError(format!("-o {shown}: the file exists; give --force to replace it")));
    }
    Ok(())
}
