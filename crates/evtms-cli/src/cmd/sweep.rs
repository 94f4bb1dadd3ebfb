//! `evtms sweep`: a plan of varied parameters on all cores (crash-safe, resumable), sharded
//! for Slurm or GNU parallel, merged, plotted. `docs/sweeps.md` is the guide.

use crate::UsageError;
use anyhow::Result;
use evtms_study::sweep::plot::{DEFAULT_X, DEFAULT_Y, plot_sweep};
use evtms_study::sweep::rank::{rank, write_rank};
use evtms_study::sweep::slurm::SlurmJob;
use evtms_study::sweep::{Plan, Shard, SweepError, SweepOptions, merge, run_sweep};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Run a sweep plan (TOML) on all cores: one row per run in DIR/results.csv and results.parquet
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    sub: Option<Sub>,
    /// The sweep plan (TOML: [base], [[vary]], mode, samples, seed; see docs/sweeps.md)
    #[arg(value_name = "PLAN.toml", required = true)]
    plan: Option<PathBuf>,
    /// Results folder: results.csv (the journal), results.parquet, sweep.json, plan.toml
    #[arg(long, value_name = "DIR", required_unless_present = "dry_run")]
    out: Option<PathBuf>,
    /// Worker threads (0: all cores)
    #[arg(long, default_value_t = 0, value_name = "N")]
    jobs: usize,
    /// Run only the slice I of N (runs with id mod N = I − 1), for job arrays
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Check the plan, print the run count and an estimate of the time; run nothing
    #[arg(long)]
    dry_run: bool,
    /// Also write every run's time series to DIR/timeseries/run_ID.csv
    #[arg(long)]
    keep_timeseries: bool,
    /// At the end, the figures of `evtms sweep plot` in DIR
    #[arg(long)]
    plot: bool,
}

#[derive(clap::Subcommand)]
enum Sub {
    /// Merge the folders of a sharded sweep into one table (identical to the unsharded sweep's)
    Merge {
        /// The shard folders
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// The merged folder
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Write a Slurm job array (one task per shard) and a merge job after it; print how to submit
    Slurm {
        /// The sweep plan
        #[arg(value_name = "PLAN.toml")]
        plan: PathBuf,
        /// Folder of the scripts, the shard outputs (shard-I) and the merged table (merged)
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Array tasks (shards)
        #[arg(long, value_name = "N")]
        tasks: u64,
        /// Slurm partition (default: the cluster's)
        #[arg(long, value_name = "P")]
        partition: Option<String>,
        /// Time limit of each task, e.g. 00:30:00 (default: the partition's)
        #[arg(long, value_name = "T")]
        time: Option<String>,
        /// Cores of each task
        #[arg(long, default_value_t = 1, value_name = "N")]
        cpus_per_task: u64,
    },
    /// Figures of a finished sweep: scatter and Pareto front of two outputs, response curves (PNG + SVG)
    Plot {
        /// The sweep folder
        #[arg(value_name = "DIR")]
        dir: PathBuf,
        /// Output on the x axis
        #[arg(long, default_value = DEFAULT_X)]
        x: String,
        /// Output on the y axis
        #[arg(long, default_value = DEFAULT_Y)]
        y: String,
    },
    /// The recommendation with its confidence: over the samples of a sweep with a crossed key
    /// (`layout`, cross = true), each option's probability of being the best feasible one, its
    /// rank distribution, the parameters that flip the winner (uncertainty.json and plots)
    Rank {
        /// The sweep folder
        #[arg(value_name = "DIR")]
        dir: PathBuf,
        /// The figure to minimise among feasible runs
        #[arg(long, default_value = DEFAULT_X)]
        by: String,
    },
}

fn sweep_error(e: SweepError) -> anyhow::Error {
    match e {
        SweepError::Input(i) => i.into(),
        SweepError::Io(io) => io.into(),
    }
}

pub fn run(a: Args) -> Result<()> {
    match a.sub {
        Some(Sub::Merge { dirs, out }) => {
            let rows = merge(&dirs, &out).map_err(sweep_error)?;
            outln!(
                "merged {} shard folders into {}: {rows} runs (results.csv, results.parquet)",
                dirs.len(),
                out.display()
            );
            Ok(())
        }
        Some(Sub::Slurm { plan, out, tasks, partition, time, cpus_per_task }) => {
            slurm(&plan, &out, tasks, partition, time, cpus_per_task)
        }
        Some(Sub::Plot { dir, x, y }) => {
            let files = plot_sweep(&dir, &x, &y).map_err(UsageError)?;
            outln!("wrote {}", names(&files));
            Ok(())
        }
        Some(Sub::Rank { dir, by }) => {
            let u = rank(&dir, &by).map_err(UsageError)?;
            let files = write_rank(&dir, &u).map_err(UsageError)?;
            outln!(
                "{} over {} samples: {} is the best feasible option with probability {:.3}",
                u.options_key,
                u.samples,
                u.recommendation,
                u.confidence
            );
            for o in &u.options {
                outln!("  {:10} best {:.3}, feasible {:.3}", o.option, o.p_best, o.p_feasible);
            }
            if let Some(f) = u.flipped_by.first() {
                outln!(
                    "  flipped most by {}: {} wins {:.3} below its median, {:.3} above",
                    f.key,
                    u.recommendation,
                    f.p_win_low,
                    f.p_win_high
                );
            }
            outln!("wrote {}", names(&files));
            Ok(())
        }
        None => sweep(a),
    }
}

fn names(files: &[PathBuf]) -> String {
    files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", ")
}

fn sweep(a: Args) -> Result<()> {
    let plan_path = a.plan.ok_or_else(|| UsageError("give the sweep plan PLAN.toml".into()))?;
    let shard = match &a.shard {
        Some(s) => Shard::parse(s).map_err(UsageError)?,
        None => Shard::ALL,
    };
    let plan = Plan::load(&plan_path)?;
    let base = plan.load_base()?;
    plan.check(&base)?;
    let jobs = if a.jobs == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { a.jobs };
    let shard_runs = shard.runs(plan.runs());
    if a.dry_run {
        let first = (0..plan.runs()).find(|&i| shard.holds(i));
        let per_run = match first {
            Some(id) => {
                let s = plan.scenario(&base, id).map_err(|e| UsageError(format!("{}: {e}", plan.origin)))?;
                let t = Instant::now();
                let r = evtms_study::run::run_scenario(&s.scenario, &mut evtms_solve::NullSink);
                let dt = t.elapsed().as_secs_f64();
                if let Err(e) = r {
                    outln!("run {id} fails: {e}");
                }
                dt
            }
            None => 0.0,
        };
        let est = per_run * shard_runs as f64 / jobs as f64;
        outln!(
            "{}: {} runs{}, about {:.1} s on {jobs} threads ({:.0} ms a run, timed on the first)",
            plan.origin,
            shard_runs,
            if shard == Shard::ALL { String::new() } else { format!(" (shard {shard} of {})", plan.runs()) },
            est,
            per_run * 1e3
        );
        return Ok(());
    }
    let out = a.out.ok_or_else(|| UsageError("give --out DIR".into()))?;
    let opts = SweepOptions { jobs, shard, keep_timeseries: a.keep_timeseries, progress: true, stop: None };
    let r = run_sweep(&plan, &base, &out, &opts).map_err(sweep_error)?;
    outln!(
        "sweep {}: {} runs ({} done before, {} now, {} failed) in {:.1} s, {:.1} runs/s on {jobs} threads; \
         wrote results.csv, results.parquet",
        out.display(),
        r.shard_runs,
        r.resumed,
        r.ran,
        r.failed,
        r.wall_s,
        r.runs_per_s
    );
    if a.plot {
        let files = plot_sweep(&out, DEFAULT_X, DEFAULT_Y).map_err(UsageError)?;
        outln!("wrote {}", names(&files));
    }
    Ok(())
}

fn slurm(
    plan: &Path,
    out: &Path,
    tasks: u64,
    partition: Option<String>,
    time: Option<String>,
    cpus: u64,
) -> Result<()> {
    if !(1..=100_000).contains(&tasks) {
        return Err(UsageError(format!("--tasks {tasks}: must lie in 1…100000")).into());
    }
    if cpus == 0 || cpus > 1024 {
        return Err(UsageError(format!("--cpus-per-task {cpus}: must lie in 1…1024")).into());
    }
    for (name, v) in [("--partition", &partition), ("--time", &time)] {
        if let Some(v) = v
            && (v.is_empty() || !v.chars().all(|c| c.is_ascii_alphanumeric() || "-_:.,".contains(c)))
        {
            return Err(UsageError(format!("{name} {v}: letters, digits and - _ : . , only")).into());
        }
    }
    // refuse a bad plan now, not in every task
    let p = Plan::load(plan)?;
    p.check(&p.load_base()?)?;
    let abs = |x: &Path| std::path::absolute(x).unwrap_or_else(|_| x.to_path_buf());
    let job = SlurmJob {
        evtms: std::env::current_exe()?,
        plan: abs(plan),
        out: abs(out),
        tasks,
        partition,
        time,
        cpus_per_task: cpus,
    };
    let submit = job.write()?;
    outln!(
        "{} runs in {tasks} array tasks: wrote sweep.sbatch, merge.sbatch, submit.sh in {}",
        p.runs(),
        job.out.display()
    );
    outln!("submit with: bash {}", submit.display());
    Ok(())
}
