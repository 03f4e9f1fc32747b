//! Coefficient tables kept on disk between processes, in the folder that the environment
//! variable [`ENV`] names (unset or empty: none).
//!
//! A table at the drives of the probe reading takes seconds to build (its Fock space is
//! large), and every process builds its own: each run of the composer, each FMU
//! instance that a host loads from a fresh copy of its binary, each task of a Slurm
//! array. With a store, the first process that needs a table builds it and every later
//! one reads it in about a millisecond. The store is a memo, never a source: a file is
//! used only if its fingerprint (this crate's sources, the lockfile and the compiler,
//! `build.rs`), its full key (the cavity parameters, drive and intervals of the memory
//! cache) and its checksum all match, and a table read from it is the table that would be
//! built, bit for bit. Anything else (a missing, stale, truncated or foreign file, a
//! folder that cannot be written) falls back to building, silently: a run never fails or
//! changes because of the store. Files are written whole and renamed into place, so
//! processes sharing a folder never read half a table. Delete the folder to reclaim it
//! (about 100 kB a table, one set per build fingerprint).
//!
//! Besides that folder, tables can ship with a binary: an FMU carries the node tables of
//! its default parameters in `resources/tables/` ([`write_shipped`] writes them, the FMU
//! names the folder with [`add_shipped`] when it is instantiated), so that its first
//! step does not wait for them. Shipped folders are read, never written, after the
//! [`ENV`] folder, under the same rules: a file of another build or key is ignored.

use crate::cache::{key, Key};
use crate::fock::FockChoice;
use crate::params::Parameters;
use crate::table::{CoefficientTable, Interval, LANES};
use std::path::{Path, PathBuf};

/// The environment variable naming the store's folder (created when missing).
pub const ENV: &str = "CAVITY_QED_TABLE_CACHE";

/// The build's fingerprint (see `build.rs`).
const FINGERPRINT: &str = env!("CAVITY_QED_FINGERPRINT");

const MAGIC: &[u8; 8] = b"CQEDTAB1";

/// The folder [`ENV`] names. Read at each use (only when a table is not in the memory
/// cache), not kept in a static: an FMU binary may be unloaded, and a static's heap
/// value would be left behind by every load.
pub fn folder() -> Option<PathBuf> {
    std::env::var_os(ENV)
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
}

/// The table of (`p`, `drive`, `intervals`) from the store's folder or a shipped one, if
/// either holds a valid one written by this build.
pub fn load(p: &Parameters, drive: f64, intervals: usize) -> Option<CoefficientTable> {
    if let Some(t) = folder().and_then(|dir| load_from(&dir, p, drive, intervals)) {
        return Some(t);
    }
    let shipped = shipped().lock().unwrap_or_else(|e| e.into_inner());
    shipped
        .iter()
        .find_map(|dir| load_from(dir, p, drive, intervals))
}

/// The folder inside an FMU's `resources/` that holds the tables it ships.
pub const SHIPPED_FOLDER: &str = "tables";

/// Reads the tables an FMU ships: `resources/`[`SHIPPED_FOLDER`] of the instance's
/// `resources` folder, if it has one (see [`add_shipped`]).
pub fn add_shipped_resources(resources: Option<&Path>) {
    if let Some(r) = resources {
        add_shipped(&r.join(SHIPPED_FOLDER));
    }
}

/// The most shipped folders kept (a host that loads one FMU from many copies adds one
/// each; the oldest are forgotten).
const SHIPPED_FOLDERS: usize = 8;

/// The shipped folders, in the order added. Const-initialised: no heap until the first
/// [`add_shipped`], and [`forget_shipped`] frees it.
fn shipped() -> &'static std::sync::Mutex<Vec<PathBuf>> {
    static SHIPPED: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());
    &SHIPPED
}

/// Reads tables from `dir` too (read only, after the [`ENV`] folder), if it is a folder.
/// Every instance of an FMU names its folder: one already known costs a comparison, no
/// file-system call.
pub fn add_shipped(dir: &Path) {
    let mut shipped = shipped().lock().unwrap_or_else(|e| e.into_inner());
    if shipped.iter().any(|d| d == dir) || !dir.is_dir() {
        return;
    }
    if shipped.len() >= SHIPPED_FOLDERS {
        shipped.remove(0);
    }
    shipped.push(dir.to_path_buf());
}

/// Forgets every shipped folder and frees the list (for a library about to be unloaded,
/// with [`crate::cache::release`]).
pub fn forget_shipped() {
    *shipped().lock().unwrap_or_else(|e| e.into_inner()) = Vec::new();
}

/// Writes into `dir` the table of every node of `p`'s coefficient surface at
/// `intervals` (the paper's levels under both readings are nodes): what an FMU ships.
/// Tables come from [`crate::shared_table`] (so from the [`ENV`] folder when it has
/// them). Returns the number written.
pub fn write_shipped(dir: &Path, p: &Parameters, intervals: usize) -> Result<usize, ShipError> {
    let drives = crate::surface::drive_nodes(p);
    for &drive in &drives {
        let table = crate::shared_table(p, drive, intervals)
            .map_err(|source| ShipError::Build { drive, source })?;
        save_to(dir, p, &table).map_err(|source| ShipError::Write {
            dir: dir.to_path_buf(),
            source,
        })?;
    }
    Ok(drives.len())
}

/// Why [`write_shipped`] failed.
#[derive(Debug, thiserror::Error)]
pub enum ShipError {
    /// A table could not be built.
    #[error("the table at drive {drive} could not be built: {source}")]
    Build {
        drive: f64,
        source: crate::ParameterError,
    },
    /// The folder could not be written.
    #[error("{}: {source}", dir.display())]
    Write {
        dir: PathBuf,
        source: std::io::Error,
    },
}

/// Writes `table` (built for `p`) to the store's folder; errors are ignored (the store is
/// a memo).
pub fn save(p: &Parameters, table: &CoefficientTable) {
    if let Some(dir) = folder() {
        let _ = save_to(&dir, p, table);
    }
}

fn file_name(k: &Key) -> String {
    let mut h = crc32fast::Hasher::new();
    for w in k {
        h.update(&w.to_le_bytes());
    }
    format!("{FINGERPRINT}-{:08x}.table", h.finalize())
}

/// [`load`] from `dir`.
pub fn load_from(
    dir: &Path,
    p: &Parameters,
    drive: f64,
    intervals: usize,
) -> Option<CoefficientTable> {
    let k = key(p, drive, intervals);
    let bytes = std::fs::read(dir.join(file_name(&k))).ok()?;
    let table = decode(&bytes, &k)?;
    // The derived scale must be the one a build computes.
    (table.per_g().to_bits() == (intervals as f64 / p.g0).to_bits()).then_some(table)
}

/// [`save`] to `dir`, reporting errors.
pub fn save_to(dir: &Path, p: &Parameters, table: &CoefficientTable) -> std::io::Result<()> {
    let k = key(p, table.drive(), table.intervals());
    std::fs::create_dir_all(dir)?;
    let name = file_name(&k);
    // Unique per process and call, so concurrent writers never share a temporary file.
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!("{name}.{}.{n}.tmp", std::process::id()));
    std::fs::write(&tmp, encode(table, &k))?;
    std::fs::rename(&tmp, dir.join(name)).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// The file: magic, fingerprint, key, the table's scalars, its intervals' coefficients,
/// then the CRC-32 of everything before it; little-endian throughout.
fn encode(t: &CoefficientTable, k: &Key) -> Vec<u8> {
    let fock = t.fock();
    let mut out = Vec::with_capacity(200 + t.coefficients().len() * 8 * 4 * LANES);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(FINGERPRINT.as_bytes());
    let words = k.iter().copied().chain([
        t.drive().to_bits(),
        t.intervals() as u64,
        t.per_g().to_bits(),
        fock.fock_states as u64,
        fock.change_to_next.to_bits(),
        u64::from(fock.automatic),
        t.coefficients().len() as u64,
    ]);
    for w in words {
        out.extend_from_slice(&w.to_le_bytes());
    }
    for c in t.coefficients().iter().flatten() {
        out.extend_from_slice(&c.to_bits().to_le_bytes());
    }
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// The table in `bytes` if they are a whole, uncorrupted file of this build for key `k`.
fn decode(bytes: &[u8], k: &Key) -> Option<CoefficientTable> {
    let (body, crc) = bytes.split_last_chunk::<4>()?;
    if crc32fast::hash(body) != u32::from_le_bytes(*crc) {
        return None;
    }
    let rest = body.strip_prefix(MAGIC)?;
    let mut rest = rest.strip_prefix(FINGERPRINT.as_bytes())?;
    let mut word = || -> Option<u64> {
        let (w, tail) = rest.split_first_chunk::<8>()?;
        rest = tail;
        Some(u64::from_le_bytes(*w))
    };
    for &expected in k {
        if word()? != expected {
            return None;
        }
    }
    let drive = f64::from_bits(word()?);
    let intervals = usize::try_from(word()?).ok()?;
    let per_g = f64::from_bits(word()?);
    let fock = FockChoice {
        fock_states: usize::try_from(word()?).ok()?,
        change_to_next: f64::from_bits(word()?),
        automatic: match word()? {
            0 => false,
            1 => true,
            _ => return None,
        },
    };
    let len = usize::try_from(word()?).ok()?;
    if rest.len() != len.checked_mul(8 * 4 * LANES)? {
        return None;
    }
    let coef: Vec<Interval> = rest
        .chunks_exact(8 * 4 * LANES)
        .map(|chunk| {
            let mut c = [0.0; 4 * LANES];
            for (v, b) in c.iter_mut().zip(chunk.chunks_exact(8)) {
                *v = f64::from_bits(u64::from_le_bytes(b.try_into().unwrap()));
            }
            c
        })
        .collect();
    CoefficientTable::from_parts(drive, intervals, per_g, fock, coef)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(a: &CoefficientTable, b: &CoefficientTable) -> bool {
        let bits = |t: &CoefficientTable| -> Vec<u64> {
            t.coefficients()
                .iter()
                .flatten()
                .map(|v| v.to_bits())
                .collect()
        };
        a.drive().to_bits() == b.drive().to_bits()
            && a.intervals() == b.intervals()
            && a.per_g().to_bits() == b.per_g().to_bits()
            && a.fock() == b.fock()
            && bits(a) == bits(b)
    }

    #[test]
    fn a_shipped_folder_is_read_until_forgotten() {
        // A key no other test stores (drive and intervals of its own), so that the
        // [`ENV`] folder the test tier names cannot answer it.
        let _one = crate::cache::tests::ONE_AT_A_TIME
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        let (p, drive, intervals) = (Parameters::default(), 0.313_7, 17);
        let dir = tempfile::tempdir().unwrap();
        let built = CoefficientTable::with_intervals(&p, drive, intervals).unwrap();
        save_to(dir.path(), &p, &built).unwrap();
        add_shipped(dir.path());
        let read = load(&p, drive, intervals).expect("the shipped table");
        assert!(same(&built, &read));
        add_shipped(dir.path()); // again: kept once
        assert_eq!(
            shipped()
                .lock()
                .unwrap()
                .iter()
                .filter(|d| *d == dir.path())
                .count(),
            1
        );
        forget_shipped();
        assert!(load(&p, drive, intervals).is_none());
        // A missing folder is not added.
        add_shipped(&dir.path().join("missing"));
        assert!(shipped().lock().unwrap().is_empty());
    }

    #[test]
    fn a_stored_table_reads_back_bit_for_bit_and_only_for_its_own_key() {
        let dir = tempfile::tempdir().unwrap();
        let p = Parameters::default();
        let built = CoefficientTable::with_intervals(&p, 0.3, 32).unwrap();
        assert!(load_from(dir.path(), &p, 0.3, 32).is_none(), "empty folder");
        save_to(dir.path(), &p, &built).unwrap();
        let read = load_from(dir.path(), &p, 0.3, 32).expect("the stored table");
        assert!(same(&built, &read));
        for g in [0.0, 0.37 * p.g0, -0.9 * p.g0, p.g0] {
            assert_eq!(built.at(g), read.at(g));
        }
        // Another drive, resolution or cavity is another key.
        assert!(load_from(dir.path(), &p, 0.3 + 1e-12, 32).is_none());
        assert!(load_from(dir.path(), &p, 0.3, 33).is_none());
        let other = Parameters {
            kappa: p.kappa * 1.01,
            ..p
        };
        assert!(load_from(dir.path(), &other, 0.3, 32).is_none());
        // The mass does not enter a table (as in the memory cache).
        let heavier = Parameters {
            mass: p.mass * 2.0,
            ..p
        };
        assert!(load_from(dir.path(), &heavier, 0.3, 32).is_some());
        // Nothing but the table is left in the folder.
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn a_damaged_or_foreign_file_is_not_used_and_is_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let p = Parameters::default();
        let built = CoefficientTable::with_intervals(&p, 0.05, 16).unwrap();
        save_to(dir.path(), &p, &built).unwrap();
        let path = dir.path().join(file_name(&key(&p, 0.05, 16)));
        let good = std::fs::read(&path).unwrap();
        let mut damaged: Vec<Vec<u8>> = vec![
            good[..good.len() - 1].to_vec(),
            good[..good.len() / 2].to_vec(),
            Vec::new(),
            b"not a table".to_vec(),
        ];
        for at in [0, 9, 100, good.len() / 2, good.len() - 1] {
            let mut b = good.clone();
            b[at] ^= 0x10;
            damaged.push(b);
        }
        // A file of another build: the right layout and checksum, another fingerprint.
        let mut foreign = good[..good.len() - 4].to_vec();
        foreign[8] ^= 0x01;
        let crc = crc32fast::hash(&foreign);
        foreign.extend_from_slice(&crc.to_le_bytes());
        damaged.push(foreign);
        for (i, bytes) in damaged.iter().enumerate() {
            std::fs::write(&path, bytes).unwrap();
            assert!(load_from(dir.path(), &p, 0.05, 16).is_none(), "damage {i}");
        }
        save_to(dir.path(), &p, &built).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), good);
        assert!(same(&built, &load_from(dir.path(), &p, 0.05, 16).unwrap()));
    }

    #[test]
    fn a_folder_that_cannot_be_made_is_an_error_for_save_to_only() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a file");
        std::fs::write(&file, "").unwrap();
        let p = Parameters::default();
        let built = CoefficientTable::with_intervals(&p, 0.05, 16).unwrap();
        assert!(save_to(&file.join("sub"), &p, &built).is_err());
        assert!(load_from(&file.join("sub"), &p, 0.05, 16).is_none());
    }
}
