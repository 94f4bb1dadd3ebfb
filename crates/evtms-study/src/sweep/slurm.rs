//! The Slurm job-array scripts of a sweep: one array task per shard (`--shard I/N`), then a
//! job that merges the shards once every task has ended well (`afterok`).

use std::path::{Path, PathBuf};

/// What the scripts run and where.
#[derive(Debug, Clone)]
pub struct SlurmJob {
    /// the `evtms` executable the tasks run
    pub evtms: PathBuf,
    /// the plan file
    pub plan: PathBuf,
    /// the folder of the shard outputs, the merged table and the scripts
    pub out: PathBuf,
    /// array tasks (shards)
    pub tasks: u64,
    /// partition (`None`: the cluster's default)
    pub partition: Option<String>,
    /// time limit of each task (`HH:MM:SS`, `None`: the partition's)
    pub time: Option<String>,
    /// cores per task (each task runs its shard on them)
    pub cpus_per_task: u64,
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', r"'\''"))
}

fn header(j: &SlurmJob, name: &str) -> String {
    let mut s = format!("#!/bin/bash\n#SBATCH --job-name={name}\n");
    if let Some(p) = &j.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &j.time {
        s += &format!("#SBATCH --time={t}\n");
    }
    s
}

impl SlurmJob {
    /// The array script: task I runs shard I/N into `OUT/shard-I`.
    pub fn array_script(&self) -> String {
        let logs = self.out.join("logs");
        format!(
            "{}#SBATCH --array=1-{n}\n#SBATCH --cpus-per-task={c}\n#SBATCH --output={log}/shard-%a.out\n\
             set -euo pipefail\n\
             # a task killed and requeued resumes its shard (completed runs are skipped)\n\
             exec {evtms} sweep {plan} --out {out}/shard-\"$SLURM_ARRAY_TASK_ID\" \\\n    \
             --shard \"$SLURM_ARRAY_TASK_ID\"/{n} --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
            header(self, "evtms-sweep"),
            n = self.tasks,
            c = self.cpus_per_task,
            log = logs.display(),
            evtms = quote(&self.evtms),
            plan = quote(&self.plan),
            out = quote(&self.out),
        )
    }

    /// The merge script: every shard folder into `OUT/merged`.
    pub fn merge_script(&self) -> String {
        let shards: Vec<String> = (1..=self.tasks).map(|i| quote(&self.out.join(format!("shard-{i}")))).collect();
        format!(
            "{}#SBATCH --output={log}/merge.out\nset -euo pipefail\nexec {evtms} sweep merge {shards} --out {out}\n",
            header(self, "evtms-sweep-merge"),
            log = self.out.join("logs").display(),
            evtms = quote(&self.evtms),
            shards = shards.join(" "),
            out = quote(&self.out.join("merged")),
        )
    }

    /// The submit script: the array, then the merge after it (`afterok`); prints both job ids.
    pub fn submit_script(&self) -> String {
        format!(
            "#!/bin/bash\n# submits the sweep's job array and the merge that waits for it\nset -euo pipefail\n\
             array=$(sbatch --parsable {a})\nmerge=$(sbatch --parsable --dependency=afterok:\"${{array%%;*}}\" {m})\n\
             echo \"array job $array, merge job $merge: results in {out}\"\n",
            a = quote(&self.out.join("sweep.sbatch")),
            m = quote(&self.out.join("merge.sbatch")),
            out = self.out.join("merged").display(),
        )
    }

    /// Writes `sweep.sbatch`, `merge.sbatch` and `submit.sh` into the output folder (each
    /// whole) and the `logs` folder; returns the submit script's path.
    pub fn write(&self) -> std::io::Result<PathBuf> {
        std::fs::create_dir_all(self.out.join("logs"))?;
        for (name, text) in [
            ("sweep.sbatch", self.array_script()),
            ("merge.sbatch", self.merge_script()),
            ("submit.sh", self.submit_script()),
        ] {
            let p = self.out.join(name);
            super::runner::write_whole(&p, &text)?;
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755))?;
            }
        }
        Ok(self.out.join("submit.sh"))
    }
}
