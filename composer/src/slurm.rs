//! `composer slurm`: an ensemble (or a sweep of them) as one Slurm job array whose tasks
//! run the shards, and a merge job that waits for them (`--dependency=afterok`).
//!
//! Task t of the array runs point t / M of the sweep, shard t % M of M (`composer
//! ensemble ... --point P --shard K/M --resume`), so a sweep of P points is one array of
//! P·M tasks. Every path in the scripts is absolute: the composer binary, the system file,
//! the FMU folders and the output folder must be on a file system every node sees. The
//! composer writes nothing of Slurm's own; it only calls `sbatch`.

use crate::ensemble::{read_rows, Shard, ROWS};
use crate::merge::consecutive_runs;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What to run, and how to ask Slurm for it.
#[derive(Clone, Debug)]
pub struct Job {
    /// The composer binary the tasks run.
    pub composer: PathBuf,
    pub system: PathBuf,
    pub system_name: String,
    pub fmu_path: Vec<PathBuf>,
    /// The `--set` assignments, lists and ranges included.
    pub set: Vec<String>,
    /// The points of the sweep (1 when nothing is swept).
    pub points: usize,
    pub drops: u64,
    pub seed: u64,
    pub shards: u64,
    /// Threads per task (`--cpus-per-task`).
    pub jobs: usize,
    pub out: PathBuf,
    pub partition: Option<String>,
    pub time: Option<String>,
}

/// `'text'` for the shell, single quotes inside escaped.
pub fn quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

fn path(p: &Path) -> String {
    quote(&p.display().to_string())
}

impl Job {
    fn slurm_dir(&self) -> PathBuf {
        self.out.join("slurm")
    }

    /// The folder of task `t`'s shard.
    pub fn shard_dir(&self, t: u64, folders: &[String]) -> PathBuf {
        let (point, shard) = (t / self.shards, t % self.shards);
        let base = if self.points > 1 {
            self.out.join(&folders[point as usize])
        } else {
            self.out.clone()
        };
        base.join(
            Shard {
                index: shard,
                count: self.shards,
            }
            .folder(),
        )
    }

    /// The tasks of the array.
    pub fn tasks(&self) -> u64 {
        self.points as u64 * self.shards
    }

    /// A job script's first lines: the shell, its name, its CPUs, its log (in
    /// `out/slurm/`), and the partition and time limit if given.
    fn header(&self, name: &str, cpus: usize, log: &str) -> String {
        let mut s = String::from("#!/bin/bash\n");
        writeln!(s, "#SBATCH --job-name={name}").unwrap();
        writeln!(s, "#SBATCH --cpus-per-task={cpus}").unwrap();
        writeln!(s, "#SBATCH --output={}/{log}", self.slurm_dir().display()).unwrap();
        if let Some(p) = &self.partition {
            writeln!(s, "#SBATCH --partition={p}").unwrap();
        }
        if let Some(t) = &self.time {
            writeln!(s, "#SBATCH --time={t}").unwrap();
        }
        s
    }

    /// The array's script; `array` is Slurm's `--array` list (`0-7`, or `1,5` to rerun).
    pub fn array_script(&self, array: &str) -> String {
        let mut s = self.header(
            &format!("composer-{}", self.system_name),
            self.jobs,
            "task-%a.out",
        );
        writeln!(s, "#SBATCH --array={array}").unwrap();
        writeln!(
            s,
            "# Task t: sweep point t / {m}, shard t % {m} of {m}. Written by `composer slurm`.\n\
             set -euo pipefail\n\
             task=${{SLURM_ARRAY_TASK_ID:?run me with sbatch}}\n\
             point=$((task / {m}))\n\
             shard=$((task % {m}))\n\
             echo \"composer task $task (point $point, shard $shard/{m}) starts at $(date +%s.%N) on $(hostname)\"",
            m = self.shards
        )
        .unwrap();
        let mut cmd = format!(
            "exec {} ensemble {} --drops {} --seed {} --jobs \"${{SLURM_CPUS_PER_TASK:-{}}}\" \
             --out {} --shard \"$shard/{}\" --resume",
            path(&self.composer),
            path(&self.system),
            self.drops,
            self.seed,
            self.jobs,
            path(&self.out),
            self.shards
        );
        if self.points > 1 {
            cmd.push_str(" --point \"$point\"");
        }
        for a in &self.set {
            write!(cmd, " --set {}", quote(a)).unwrap();
        }
        for d in &self.fmu_path {
            write!(cmd, " --fmu-path {}", path(d)).unwrap();
        }
        s.push_str(&cmd);
        s.push('\n');
        s
    }

    /// The merge job's script.
    pub fn merge_script(&self) -> String {
        let mut s = self.header(
            &format!("composer-merge-{}", self.system_name),
            1,
            "merge.out",
        );
        writeln!(
            s,
            "set -euo pipefail\nexec {} merge {}",
            path(&self.composer),
            path(&self.out)
        )
        .unwrap();
        s
    }

    /// The tasks whose shard is not complete (no folder, or fewer rows than its drops).
    pub fn unfinished(&self, folders: &[String]) -> Vec<u64> {
        (0..self.tasks())
            .filter(|&t| {
                let dir = self.shard_dir(t, folders);
                let range = Shard {
                    index: t % self.shards,
                    count: self.shards,
                }
                .range(self.drops);
                let want = range.end - range.start;
                !dir.join("ensemble.json").exists()
                    || read_rows(&dir.join(ROWS)).map_or(true, |(_, rows)| {
                        let mut d: Vec<u64> = rows.iter().map(|r| r.drop).collect();
                        d.sort_unstable();
                        d.dedup();
                        d.len() as u64 != want
                    })
            })
            .collect()
    }

    /// Writes both scripts into `out/slurm/`; returns their paths.
    pub fn write(&self, array: &str) -> Result<(PathBuf, PathBuf), SlurmError> {
        let dir = self.slurm_dir();
        std::fs::create_dir_all(&dir).map_err(|e| SlurmError(format!("{}: {e}", dir.display())))?;
        let write = |name: &str, text: String| -> Result<PathBuf, SlurmError> {
            let p = dir.join(name);
            std::fs::write(&p, text).map_err(|e| SlurmError(format!("{}: {e}", p.display())))?;
            Ok(p)
        };
        Ok((
            write("array.sh", self.array_script(array))?,
            write("merge.sh", self.merge_script())?,
        ))
    }
}

/// Slurm's `--array` list of `tasks`: ranges `0-7`, or single tasks and ranges `1,4-6`.
pub fn array_list(tasks: &[u64]) -> String {
    consecutive_runs(tasks)
        .iter()
        .map(|r| {
            if r.start() == r.end() {
                r.start().to_string()
            } else {
                format!("{}-{}", r.start(), r.end())
            }
        })
        .collect::<Vec<_>>()
        .join(",")
}

/// Why the scripts could not be written or submitted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct SlurmError(pub String);

/// Runs `sbatch --parsable ARGS SCRIPT`; returns the job id.
pub fn sbatch(script: &Path, args: &[String]) -> Result<String, SlurmError> {
    submit(script, args).map_err(SlurmError)
}

fn submit(script: &Path, args: &[String]) -> Result<String, String> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .arg(script)
        .output()
        .map_err(|e| {
            format!("cannot run sbatch ({e}): is this a Slurm login node with sbatch on PATH?")
        })?;
    if !out.status.success() {
        return Err(format!(
            "sbatch {} failed ({}): {}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    // `--parsable` prints `jobid` or `jobid;cluster`.
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() {
        return Err(format!("sbatch {} printed no job id", script.display()));
    }
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(points: usize) -> Job {
        Job {
            composer: "/opt/bin/composer".into(),
            system: "/data/it's/WaitCycle3D.mo".into(),
            system_name: "WaitCycle3D".into(),
            fmu_path: vec!["/data/fmu".into()],
            set: vec!["controller.lim=0.02,0.04".into()],
            points,
            drops: 400,
            seed: 1,
            shards: 4,
            jobs: 2,
            out: "/scratch/c1".into(),
            partition: Some("short".into()),
            time: None,
        }
    }

    #[test]
    fn the_array_script_runs_point_and_shard_of_the_task() {
        let s = job(2).array_script("0-7");
        assert!(s.contains("#SBATCH --array=0-7\n"), "{s}");
        assert!(s.contains("#SBATCH --partition=short\n"));
        assert!(!s.contains("--time"));
        assert!(s.contains("point=$((task / 4))") && s.contains("shard=$((task % 4))"));
        assert!(s.contains("'/data/it'\\''s/WaitCycle3D.mo'"), "quoted: {s}");
        assert!(
            s.contains("--shard \"$shard/4\" --resume --point \"$point\""),
            "{s}"
        );
        assert!(s.contains("--set 'controller.lim=0.02,0.04' --fmu-path '/data/fmu'"));
        assert!(!job(1).array_script("0-3").contains("--point"));
        let m = job(1).merge_script();
        assert!(
            m.contains("exec '/opt/bin/composer' merge '/scratch/c1'"),
            "{m}"
        );
    }

    #[test]
    fn tasks_map_to_their_folders_and_array_lists() {
        let j = job(2);
        let folders = vec!["0_a".to_string(), "1_b".to_string()];
        assert_eq!(j.tasks(), 8);
        assert_eq!(
            j.shard_dir(5, &folders),
            PathBuf::from("/scratch/c1/1_b/shard-1")
        );
        assert_eq!(
            job(1).shard_dir(3, &[]),
            PathBuf::from("/scratch/c1/shard-3")
        );
        assert_eq!(array_list(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_list(&[1, 4, 5, 6, 9]), "1,4-6,9");
        assert_eq!(quote("a b"), "'a b'");
    }
}
