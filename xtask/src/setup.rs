//! The system packages the test tiers use, installed before they run: valgrind (the leak
//! check's second half), Slurm with munge (the cross-tool tests of `composer slurm`) and
//! oneTBB's runtime (Ecos's library, `ecospy`, links libtbb.so.12).
//! As root on Debian (the CI) missing ones are installed with apt-get; elsewhere the
//! missing ones are named, and the tier that needs one says what it skipped.

use anyhow::{Context, Result};
use std::process::Command;

/// A package and what shows it is installed.
struct Package {
    name: &'static str,
    shows: Shows,
}

enum Shows {
    /// A program on PATH (or in /usr/sbin, /sbin).
    Program(&'static str),
    /// A shared library the dynamic loader knows (`ldconfig -p`).
    Library(&'static str),
}

impl Shows {
    fn present(&self) -> bool {
        match self {
            Shows::Program(p) => on_path(p),
            Shows::Library(l) => Command::new("ldconfig")
                .arg("-p")
                .output()
                .or_else(|_| Command::new("/sbin/ldconfig").arg("-p").output())
                .is_ok_and(|o| {
                    String::from_utf8_lossy(&o.stdout)
                        .lines()
                        .any(|line| line.trim_start().starts_with(l))
                }),
        }
    }
}

const VALGRIND: &[Package] = &[Package {
    name: "valgrind",
    shows: Shows::Program("valgrind"),
}];

const PYTHON_TIER: &[Package] = &[
    Package {
        name: "slurm-wlm",
        shows: Shows::Program("slurmctld"),
    },
    Package {
        name: "munge",
        shows: Shows::Program("munged"),
    },
    Package {
        name: "libtbb12",
        // The space ends the name in `ldconfig -p`'s lines ("libtbb.so.12 (libc6,...)").
        shows: Shows::Library("libtbb.so.12 "),
    },
];

fn on_path(program: &str) -> bool {
    let dirs = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&dirs)
        .chain(["/usr/sbin".into(), "/sbin".into()])
        .any(|d| d.join(program).is_file())
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Installs what the chosen tiers need and is missing: valgrind for the leak check,
/// Slurm, munge and libtbb12 for the Python tier.
pub fn system_packages(leak_check: bool, python: bool) -> Result<()> {
    let wanted = [(leak_check, VALGRIND), (python, PYTHON_TIER)];
    let missing: Vec<&Package> = wanted
        .iter()
        .filter(|(on, _)| *on)
        .flat_map(|(_, p)| p.iter())
        .filter(|p| !p.shows.present())
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let names: Vec<&str> = missing.iter().map(|p| p.name).collect();
    if !is_root() || !on_path("apt-get") {
        eprintln!(
            "xtask: setup: {} not installed, and this is not a root Debian shell: the tiers \
             that use them skip that part (install with `apt-get install {}`)",
            names.join(", "),
            names.join(" ")
        );
        return Ok(());
    }
    eprintln!("xtask: setup: apt-get install {}", names.join(" "));
    let quiet = |c: &mut Command| -> Result<()> {
        let out = c
            .env("DEBIAN_FRONTEND", "noninteractive")
            .output()
            .with_context(|| format!("running {c:?}"))?;
        anyhow::ensure!(
            out.status.success(),
            "{c:?} failed ({}):\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        Ok(())
    };
    quiet(Command::new("apt-get").args(["update", "-qq"]))?;
    quiet(
        Command::new("apt-get")
            .args(["install", "-y", "-qq", "--no-install-recommends"])
            .args(&names),
    )
}
