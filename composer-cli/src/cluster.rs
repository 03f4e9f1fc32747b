//! `composer slurm`: writes (and with --submit submits) the job array of a sharded
//! ensemble or sweep and its merge job; see `composer::slurm`.

use crate::args::SlurmArgs;
use crate::systems::load_with;
use cli_support::{print, Failure};
use composer::slurm::{array_list, sbatch, Job};
use std::path::{Path, PathBuf};

fn absolute(p: &Path, what: &str) -> Result<PathBuf, Failure> {
    std::fs::canonicalize(p).map_err(|e| Failure::Usage(format!("{what} {}: {e}", p.display())))
}

pub fn slurm(a: &SlurmArgs) -> Result<(), Failure> {
    if a.drops == 0 {
        return Err(Failure::invalid("--drops", 0, "a whole number >= 1"));
    }
    if a.shards == 0 || a.shards > a.drops {
        return Err(Failure::invalid(
            "--shards",
            a.shards,
            format!("1..={} (at least one drop a shard)", a.drops),
        ));
    }
    if a.jobs == 0 {
        return Err(Failure::invalid(
            "--jobs",
            0,
            "a whole number >= 1 (threads a task)",
        ));
    }
    let points = composer::sweep::expand(&a.system.set).map_err(Failure::usage)?;
    // Every point loads here, on the login node: a mistake is found before any task
    // waits in the queue. The folders its FMUs came from go to the tasks as --fmu-path.
    let mut fmu_dirs: Vec<PathBuf> = Vec::new();
    let mut name = String::new();
    for p in &points {
        let s = load_with(&a.system, &p.assignments)?;
        name = s.name.clone();
        for c in &s.components {
            let dir = c.fmu.parent().map(Path::to_path_buf).unwrap_or_default();
            let dir = std::fs::canonicalize(&dir).unwrap_or(dir);
            if !fmu_dirs.contains(&dir) {
                fmu_dirs.push(dir);
            }
        }
    }
    std::fs::create_dir_all(&a.out)
        .map_err(|e| Failure::Other(format!("{}: {e}", a.out.display())))?;
    let mut fmu_path: Vec<PathBuf> = a
        .system
        .fmu_path
        .iter()
        .map(|d| absolute(d, "--fmu-path"))
        .collect::<Result<_, _>>()?;
    for d in fmu_dirs {
        if !fmu_path.contains(&d) {
            fmu_path.push(d);
        }
    }
    let job = Job {
        composer: std::env::current_exe()
            .and_then(std::fs::canonicalize)
            .map_err(|e| Failure::Other(format!("cannot locate the composer binary: {e}")))?,
        system: absolute(&a.system.system, "the system file")?,
        system_name: name,
        fmu_path,
        set: a.system.set.clone(),
        points: points.len(),
        drops: a.drops,
        seed: a.seed,
        shards: a.shards,
        jobs: a.jobs,
        out: absolute(&a.out, "--out")?,
        partition: a.partition.clone(),
        time: a.time.clone(),
    };
    let folders: Vec<String> = points
        .iter()
        .map(|p| composer::sweep::folder(&points, p))
        .collect();
    if points.len() > 1 {
        composer::sweep::write_layout(&job.out, &points).map_err(Failure::other)?;
    }
    let tasks: Vec<u64> = if a.resume {
        job.unfinished(&folders)
    } else {
        (0..job.tasks()).collect()
    };
    let (array, merge) = if tasks.is_empty() {
        let (_, m) = job
            .write(&format!("0-{}", job.tasks() - 1))
            .map_err(Failure::other)?;
        (None, m)
    } else {
        let (s, m) = job.write(&array_list(&tasks)).map_err(Failure::other)?;
        (Some(s), m)
    };
    let mut lines = format!(
        "{}: {} drops x {} point(s) in {} shards: {} array task(s) of {} to run{}\n",
        job.system_name,
        a.drops,
        points.len(),
        a.shards,
        tasks.len(),
        job.tasks(),
        if a.resume {
            " (the unfinished ones)"
        } else {
            ""
        }
    );
    if let Some(s) = &array {
        lines += &format!("wrote {} and {}\n", s.display(), merge.display());
    } else {
        lines += &format!("every shard is complete; wrote {}\n", merge.display());
    }
    if !a.submit {
        lines += &match &array {
            Some(s) => format!(
                "submit: id=$(sbatch --parsable {}) && sbatch --dependency=afterok:$id {}\n\
                 (or rerun with --submit)\n",
                s.display(),
                merge.display()
            ),
            None => format!(
                "merge: sbatch {} (or composer merge {})\n",
                merge.display(),
                job.out.display()
            ),
        };
        return print(&lines);
    }
    let submitted = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    let array_id = match &array {
        Some(s) => Some(sbatch(s, &[]).map_err(Failure::other)?),
        None => None,
    };
    let dependency: Vec<String> = array_id
        .iter()
        .map(|id| format!("--dependency=afterok:{id}"))
        .collect();
    let merge_id = sbatch(&merge, &dependency).map_err(Failure::other)?;
    // A record of each submission, for the README's overhead measurement and for people.
    let record = job.out.join("slurm").join("submissions.jsonl");
    let entry = serde_json::json!({
        "submitted_unix_s": submitted,
        "array_job": array_id,
        "merge_job": merge_id,
        "tasks": tasks,
    });
    use std::io::Write;
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&record)
        .and_then(|mut f| writeln!(f, "{entry}"))
        .map_err(|e| Failure::Other(format!("{}: {e}", record.display())))?;
    lines += &format!(
        "submitted: array job {} ({} tasks), merge job {merge_id} after it; logs in {}/slurm/\n",
        array_id.as_deref().unwrap_or("-"),
        tasks.len(),
        job.out.display()
    );
    print(&lines)
}
