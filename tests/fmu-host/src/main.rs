//! `fmu-host`: runs many instance lifecycles of an FMU, for `cargo xtask leak-check`. A
//! thin binary over `fmi2-import`, which loads the FMU the way fmpy does (extract the
//! archive, `dlopen` `binaries/linux64/<id>.so`, resolve all 34 functions), and over
//! `fmi3-import` for an FMI 3.0 archive (`binaries/x86_64-linux/`, all 75 functions; the
//! same cycle in FMI 3.0's calls, see `cycle3`).
//!
//! ```text
//! fmu-host <FMU.fmu> [--cycles N] [--steps S] [--warmup W] [--reloads R]
//!          [--max-heap-growth BYTES] [--max-rss-growth BYTES] [--no-growth-check]
//! fmu-host --leak-on-purpose      (leaks 1000 bytes: the leak checker's self-test)
//! ```
//!
//! Each cycle: fmi2Instantiate → fmi2SetDebugLogging → set every parameter to its start →
//! fmi2SetupExperiment → fmi2Enter/ExitInitializationMode → S × (fmi2SetReal inputs,
//! fmi2DoStep, fmi2Get* outputs), with fmi2GetFMUstate (twice into one slot) →
//! fmi2SerializeFMUstate → fmi2DeSerializeFMUstate → fmi2SetFMUstate → fmi2FreeFMUstate
//! in the middle (the step after the restore must repeat the original one bit for bit) →
//! fmi2Reset → initialise again → one step → fmi2Terminate → fmi2FreeInstance; then the
//! error paths: a wrong GUID (NULL and a log line), fmi2SetReal after fmi2Terminate
//! (fmi2Error and a log line), fmi2GetReal of an unknown value reference (fmi2Error and a
//! log line naming it), fmi2Reset out of the Error state, an FMU state passed to
//! fmi2FreeFMUstate instead of its address (fmi2Error and a log line), FMU states left for
//! fmi2FreeInstance to release, and an instance freed without fmi2Terminate. Every status
//! is checked; messages that are not printf-safe fail the run.
//!
//! Native evidence: the heap in use (glibc `mallinfo2`, which counts the FMU's
//! allocations too: it shares the host's malloc) and the resident set size
//! (`/proc/self/statm`) after `W` warm-up cycles and after all `N`; growth beyond the
//! limits fails the run (default heap limit 4 KiB with glibc's tcache off, see
//! [`tcache_off`], else 64 KiB; RSS 8 MiB). Under valgrind pass `--no-growth-check` (valgrind replaces
//! malloc) and let valgrind's leak checker judge.
//!
//! The library stays loaded until the process exits, as for an importer that keeps the
//! FMU: cavity-qed's process-wide table cache is then "still reachable", by design.
//! `--reloads R` first runs R × (dlopen, one cycle, dlclose) of the one extracted binary
//! and reports whether the library was really unloaded.

use anyhow::{bail, Context, Result};
use fmi2_import::{Archive, Fmu};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

mod cycle;
mod cycle3;
mod info;

/// The cycles of one FMU, of either standard.
trait Cycles {
    fn cycle(&mut self, steps: u64, tally: &mut cycle::Tally) -> Result<()>;
    fn error_paths(&mut self, tally: &mut cycle::Tally) -> Result<()>;
}

impl Cycles for cycle::Host<'_> {
    fn cycle(&mut self, steps: u64, tally: &mut cycle::Tally) -> Result<()> {
        cycle::Host::cycle(self, steps, tally)
    }
    fn error_paths(&mut self, tally: &mut cycle::Tally) -> Result<()> {
        cycle::Host::error_paths(self, tally)
    }
}

impl Cycles for cycle3::Host3<'_> {
    fn cycle(&mut self, steps: u64, tally: &mut cycle::Tally) -> Result<()> {
        cycle3::Host3::cycle(self, steps, tally)
    }
    fn error_paths(&mut self, tally: &mut cycle::Tally) -> Result<()> {
        cycle3::Host3::error_paths(self, tally)
    }
}

#[derive(Debug)]
struct Args {
    fmu: PathBuf,
    cycles: u64,
    steps: u64,
    warmup: u64,
    reloads: u64,
    max_heap_growth: u64,
    max_rss_growth: u64,
    growth_check: bool,
}

/// `--leak-on-purpose`: leak one 1000-byte block and exit, so `cargo xtask leak-check`
/// can verify that valgrind reports a definite leak and fails with it (a check that
/// cannot fail proves nothing).
#[inline(never)]
fn leak_on_purpose() {
    let p = Box::into_raw(Box::new([0x5au8; 1000]));
    // Keep the allocation from being optimised away; the pointer dies with this frame.
    std::hint::black_box(p);
    println!("fmu-host: leaked 1000 bytes on purpose");
}

const USAGE: &str = "usage: fmu-host <FMU.fmu> [--cycles N] [--steps S] [--warmup W] \
    [--reloads R] [--max-heap-growth BYTES] [--max-rss-growth BYTES] [--no-growth-check]";

fn parse_args() -> Result<Args> {
    let mut args = Args {
        fmu: PathBuf::new(),
        cycles: 1000,
        steps: 8,
        warmup: 0,
        reloads: 0,
        max_heap_growth: if tcache_off() { 4 * 1024 } else { 64 * 1024 },
        max_rss_growth: 8 * 1024 * 1024,
        growth_check: true,
    };
    let mut warmup = None;
    let mut it = std::env::args().skip(1);
    let mut fmu = None;
    while let Some(a) = it.next() {
        let mut num = |name: &str| -> Result<u64> {
            let v = it
                .next()
                .with_context(|| format!("{name} needs a value\n{USAGE}"))?;
            v.parse()
                .with_context(|| format!("{name} {v:?}: not a whole number\n{USAGE}"))
        };
        match a.as_str() {
            "--cycles" => args.cycles = num("--cycles")?,
            "--steps" => args.steps = num("--steps")?,
            "--warmup" => warmup = Some(num("--warmup")?),
            "--reloads" => args.reloads = num("--reloads")?,
            "--max-heap-growth" => args.max_heap_growth = num("--max-heap-growth")?,
            "--max-rss-growth" => args.max_rss_growth = num("--max-rss-growth")?,
            "--no-growth-check" => args.growth_check = false,
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            s if s.starts_with('-') => bail!("unknown option {s}\n{USAGE}"),
            s if fmu.is_none() => fmu = Some(PathBuf::from(s)),
            s => bail!("unexpected argument {s}\n{USAGE}"),
        }
    }
    args.fmu = fmu.with_context(|| format!("no FMU given\n{USAGE}"))?;
    if args.cycles == 0 || args.steps < 2 {
        bail!("--cycles must be ≥ 1 and --steps ≥ 2\n{USAGE}");
    }
    // Warm-up: the first instances fill the table cache, the allocator's free lists and
    // the host's buffers; growth is measured after it.
    args.warmup = warmup.unwrap_or((args.cycles / 10).clamp(1, 100));
    if args.warmup >= args.cycles {
        bail!(
            "--warmup {} must be below --cycles {}",
            args.warmup,
            args.cycles
        );
    }
    Ok(args)
}

/// Whether glibc's per-thread cache is off (`GLIBC_TUNABLES=glibc.malloc.tcache_count=0`,
/// as `cargo xtask leak-check` runs the host). mallinfo2 counts chunks parked in the
/// tcache as in use, which adds up to ~15 KB of noise that settles after a few thousand
/// cycles; without it the heap in use is flat to within tens of bytes.
fn tcache_off() -> bool {
    std::env::var("GLIBC_TUNABLES").is_ok_and(|t| t.contains("glibc.malloc.tcache_count=0"))
}

/// Heap bytes in use (small and mmapped blocks) and the resident set size, both in bytes.
#[derive(Debug, Clone, Copy)]
struct Memory {
    heap: u64,
    rss: u64,
}

fn memory() -> Memory {
    // SAFETY: mallinfo2 only reads the allocator's statistics (glibc ≥ 2.33).
    let mi = unsafe { libc::mallinfo2() };
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    // SAFETY: sysconf has no preconditions.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) }.max(1) as u64;
    Memory {
        heap: (mi.uordblks + mi.hblkhd) as u64,
        rss: pages * page,
    }
}

fn mib(b: u64) -> f64 {
    b as f64 / (1024.0 * 1024.0)
}

fn run() -> Result<()> {
    if std::env::args().nth(1).as_deref() == Some("--leak-on-purpose") {
        leak_on_purpose();
        return Ok(());
    }
    let args = parse_args()?;
    let archive = match Archive::extract(&args.fmu) {
        Err(fmi2_import::Error::FmiVersion { found, .. }) if found.starts_with("3.") => {
            return run3(&args)
        }
        r => Arc::new(r?),
    };
    let info = info::read(archive.model_description())
        .with_context(|| format!("reading {}", args.fmu.display()))?;
    let name = info.model_name.clone();

    for r in 0..args.reloads {
        let fmu = Fmu::from_archive(archive.clone())?;
        let mut tally = cycle::Tally::default();
        {
            let mut host = cycle::Host::new(fmu, &info);
            host.cycle(args.steps, &mut tally)
                .with_context(|| format!("{name}: reload {r}"))?;
            host.error_paths(&mut tally)
                .with_context(|| format!("{name}: reload {r}, error paths"))?;
        }
        // The host and its instances are gone: this was the last handle, dlclose.
        if r == 0 {
            let unloaded = !fmi2_import::is_loaded(archive.binary());
            println!(
                "fmu-host: {name}: after dlclose the library is {}",
                if unloaded {
                    "unloaded"
                } else {
                    "still mapped (glibc defers unloading a library that registered \
                     thread-local destructors, as Rust's std does, until the thread exits; a \
                     reload reuses it, process-wide caches included)"
                }
            );
        }
    }
    if args.reloads > 0 {
        println!(
            "fmu-host: {name}: {} × (dlopen, cycle, dlclose) passed",
            args.reloads
        );
    }

    let fmu = Fmu::from_archive(archive.clone())?;
    // Never dlclose'd (see the module docs).
    fmu.keep_loaded_until_exit();
    let (version, platform) = (fmu.version(), fmu.types_platform());
    if version != "2.0" || platform != "default" {
        bail!("{name}: fmi2GetVersion = {version:?}, fmi2GetTypesPlatform = {platform:?}; expected \"2.0\" and \"default\"");
    }
    let mut host = cycle::Host::new(fmu, &info);
    measured(&args, &name, &info, &mut host)
}

/// An FMI 3.0 archive: `--reloads` opens it afresh each time, then the measured cycles.
fn run3(args: &Args) -> Result<()> {
    let open = || {
        fmi3_import::Fmu::open(&args.fmu).with_context(|| format!("opening {}", args.fmu.display()))
    };
    let fmu = open()?;
    let info = info::read(fmu.model_description())
        .with_context(|| format!("reading {}", args.fmu.display()))?;
    let name = format!("{} (FMI 3.0)", info.model_name);
    for r in 0..args.reloads {
        let mut tally = cycle::Tally::default();
        let mut host = cycle3::Host3::new(open()?, &info);
        host.cycle(args.steps, &mut tally)
            .with_context(|| format!("{name}: reload {r}"))?;
        host.error_paths(&mut tally)
            .with_context(|| format!("{name}: reload {r}, error paths"))?;
    }
    if args.reloads > 0 {
        println!(
            "fmu-host: {name}: {} × (open, cycle, close) passed",
            args.reloads
        );
    }
    let mut host = cycle3::Host3::new(fmu, &info);
    measured(args, &name, &info, &mut host)
}

/// `args.cycles` cycles with the heap and the resident set measured after the warm-up.
fn measured(args: &Args, name: &str, info: &info::FmuInfo, host: &mut dyn Cycles) -> Result<()> {
    let mut tally = cycle::Tally::default();
    let start = Instant::now();
    let mut after_warmup = None;
    let checkpoints = 4;
    let mut trend = Vec::new();
    for i in 0..args.cycles {
        if i == args.warmup {
            after_warmup = Some(memory());
        }
        if i > args.warmup
            && (i - args.warmup) % ((args.cycles - args.warmup) / checkpoints).max(1) == 0
        {
            trend.push(memory().heap);
        }
        host.cycle(args.steps, &mut tally)
            .with_context(|| format!("{name}: cycle {i}"))?;
        host.error_paths(&mut tally)
            .with_context(|| format!("{name}: cycle {i}, error paths"))?;
    }
    let end = memory();
    let elapsed = start.elapsed().as_secs_f64();
    let before = after_warmup.expect("warmup < cycles");
    if tally.steps == 0 || tally.errors_provoked == 0 {
        bail!("{name}: nothing ran: {tally:?}");
    }
    if info.can_get_set_state && info.can_serialize_state && tally.states_restored == 0 {
        bail!("{name}: no FMU state was restored (every run discarded first?): {tally:?}");
    }
    println!(
        "fmu-host: {name}: {} cycles in {elapsed:.1} s ({} instances, {} steps, {} discards, \
         {} state restores, {} error paths provoked)",
        args.cycles,
        tally.instances,
        tally.steps,
        tally.discards,
        tally.states_restored,
        tally.errors_provoked
    );
    let heap_growth = end.heap as i64 - before.heap as i64;
    let rss_growth = end.rss as i64 - before.rss as i64;
    if args.growth_check {
        trend.push(end.heap);
        println!(
            "fmu-host: {name}: heap in use after {} warm-up cycles {} B, after {} cycles {} B \
             ({heap_growth:+} B, {:+.2} B/cycle; at checkpoints {:?} B)",
            args.warmup,
            before.heap,
            args.cycles,
            end.heap,
            heap_growth as f64 / (args.cycles - args.warmup) as f64,
            trend
        );
        println!(
            "fmu-host: {name}: RSS after warm-up {:.2} MiB, after {} cycles {:.2} MiB ({:+.2} MiB)",
            mib(before.rss),
            args.cycles,
            mib(end.rss),
            rss_growth as f64 / (1024.0 * 1024.0)
        );
        if heap_growth > args.max_heap_growth as i64 {
            bail!(
                "{name}: the heap in use grew by {heap_growth} B over {} cycles after warm-up \
                 (limit {} B): something is leaked per cycle",
                args.cycles - args.warmup,
                args.max_heap_growth
            );
        }
        if rss_growth > args.max_rss_growth as i64 {
            bail!(
                "{name}: the resident set grew by {:.2} MiB over {} cycles after warm-up \
                 (limit {:.2} MiB)",
                mib(rss_growth as u64),
                args.cycles - args.warmup,
                mib(args.max_rss_growth)
            );
        }
    }
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("fmu-host: FAILED: {e:#}");
        std::process::exit(1);
    }
}
