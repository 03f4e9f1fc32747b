//! `composer merge DIR`: the shards of an ensemble (`DIR/shard-K/`, written by
//! `composer ensemble ... --shard K/N`) joined into the files one unsharded run writes,
//! byte for byte: `DIR/ensemble.json`, `DIR/drops.csv` (and then the report).
//!
//! Refused, with what to do: no shards; a missing shard; shards of different ensembles
//! (system file, overrides, seed, drops, version or number of shards, as recorded in each
//! shard's `ensemble.json`); a shard that is incomplete, holds a drop twice or a drop
//! outside its range. A sweep's folder (`DIR/sweep.json`) merges every point.

use crate::ensemble::{read_rows, Manifest, Row, ROWS};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why shards cannot be merged, and what to do.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct MergeError(pub String);

/// A merged ensemble: its manifest, the header of its rows and the rows in drop order.
#[derive(Clone, Debug)]
pub struct Merged {
    pub manifest: Manifest,
    pub header: String,
    pub rows: Vec<Row>,
}

/// The shard folders `shard-K` of `dir`, by K.
fn shard_folders(dir: &Path) -> Result<BTreeMap<u64, PathBuf>, String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut shards = BTreeMap::new();
    for entry in entries {
        let entry = entry.map_err(|e| format!("{}: {e}", dir.display()))?;
        let name = entry.file_name();
        let Some(k) = name
            .to_str()
            .and_then(|n| n.strip_prefix("shard-"))
            .and_then(|k| k.parse::<u64>().ok())
        else {
            continue;
        };
        if entry.path().is_dir() {
            shards.insert(k, entry.path());
        }
    }
    Ok(shards)
}

fn read_manifest(dir: &Path) -> Result<Manifest, String> {
    let path = dir.join("ensemble.json");
    let bytes = std::fs::read(&path).map_err(|e| {
        format!(
            "{}: {e}: the shard never started; run it (composer ensemble ... --shard K/N --out \
             ...)",
            path.display()
        )
    })?;
    serde_json::from_slice(&bytes)
        .map_err(|e| format!("{}: not an ensemble.json: {e}", path.display()))
}

/// The runs of consecutive numbers in sorted `numbers`: `[3, 7, 8, 9]` is 3..=3, 7..=9.
pub fn consecutive_runs(numbers: &[u64]) -> Vec<std::ops::RangeInclusive<u64>> {
    let mut runs: Vec<std::ops::RangeInclusive<u64>> = Vec::new();
    for &n in numbers {
        match runs.last_mut() {
            Some(r) if *r.end() + 1 == n => *r = *r.start()..=n,
            _ => runs.push(n..=n),
        }
    }
    runs
}

/// Names drops compactly for a person: `3, 7..=9`, at most 8 runs and then `…`.
fn ranges(drops: &[u64]) -> String {
    let runs = consecutive_runs(drops);
    let mut parts: Vec<String> = runs
        .iter()
        .take(8)
        .map(|r| {
            if r.start() == r.end() {
                r.start().to_string()
            } else {
                format!("{}..={}", r.start(), r.end())
            }
        })
        .collect();
    if runs.len() > 8 {
        parts.push("…".into());
    }
    parts.join(", ")
}

/// Merges the shards of the ensemble in `dir`: writes `ensemble.json` and `drops.csv`
/// there and returns the manifest and the rows (for the report).
pub fn merge(dir: &Path) -> Result<Merged, MergeError> {
    merge_shards(dir).map_err(MergeError)
}

fn merge_shards(dir: &Path) -> Result<Merged, String> {
    let shards = shard_folders(dir)?;
    if shards.is_empty() {
        return Err(format!(
            "{} holds no shard-K folders: run the shards first (composer ensemble SYSTEM.mo \
             ... --shard K/N --out {})",
            dir.display(),
            dir.display()
        ));
    }
    let mut manifests = Vec::new();
    for (&k, path) in &shards {
        let m = read_manifest(path)?;
        match m.shard {
            Some(s) if s.index == k => {}
            Some(s) => {
                return Err(format!(
                    "{}: its ensemble.json is shard {}/{}, not {k}: a folder was renamed or \
                     copied; rerun that shard",
                    path.display(),
                    s.index,
                    s.count
                ))
            }
            None => {
                return Err(format!(
                    "{}: not a shard (its ensemble.json has no shard): remove it or rerun it \
                     with --shard",
                    path.display()
                ))
            }
        }
        manifests.push((k, path, m));
    }
    let (_, first_path, first) = &manifests[0];
    let count = first.shard.expect("checked above").count;
    let whole = Manifest {
        shard: None,
        ..first.clone()
    };
    for (_, path, m) in &manifests[1..] {
        let this = Manifest {
            shard: None,
            ..m.clone()
        };
        if this != whole || m.shard.map(|s| s.count) != Some(count) {
            return Err(format!(
                "{} and {} are shards of different ensembles: {} of `{}` (hash {}, overrides \
                 {:?}, seed {}, {} drops, version {}, {} shards) against {} of `{}` (hash {}, \
                 overrides {:?}, seed {}, {} drops, version {}, {} shards); merge only the \
                 shards of one ensemble",
                first_path.display(),
                path.display(),
                "shard",
                whole.system,
                whole.system_hash,
                whole.overrides,
                whole.seed,
                whole.drops,
                whole.version,
                count,
                "shard",
                m.system,
                m.system_hash,
                m.overrides,
                m.seed,
                m.drops,
                m.version,
                m.shard.map_or(0, |s| s.count)
            ));
        }
    }
    let missing: Vec<u64> = (0..count).filter(|k| !shards.contains_key(k)).collect();
    if !missing.is_empty() {
        return Err(format!(
            "{}: shards {} of {count} are missing; run them (composer ensemble ... --shard \
             K/{count} --out {}), then merge again",
            dir.display(),
            ranges(&missing),
            dir.display()
        ));
    }
    let extra: Vec<u64> = shards.keys().copied().filter(|&k| k >= count).collect();
    if !extra.is_empty() {
        return Err(format!(
            "{}: shards {} are beyond the {count} shards of the ensemble: remove them",
            dir.display(),
            ranges(&extra)
        ));
    }
    let mut rows: BTreeMap<u64, Row> = BTreeMap::new();
    let mut header: Option<(PathBuf, String)> = None;
    for (k, path, m) in &manifests {
        let csv = path.join(ROWS);
        let range = m.range();
        let mut seen = std::collections::BTreeSet::new();
        let (this_header, these_rows) = read_rows(&csv).map_err(|e| e.to_string())?;
        match &header {
            None => header = Some((csv.clone(), this_header)),
            Some((first, h)) if *h != this_header => {
                return Err(format!(
                    "{} and {} have different columns: shards of one ensemble are observed \
                     alike; rerun the odd shard",
                    first.display(),
                    csv.display()
                ))
            }
            Some(_) => {}
        }
        for row in these_rows {
            if !range.contains(&row.drop) {
                return Err(format!(
                    "{}: drop {} is outside shard {k}'s drops {}..{}",
                    csv.display(),
                    row.drop,
                    range.start,
                    range.end
                ));
            }
            if !seen.insert(row.drop) {
                return Err(format!(
                    "{}: drop {} appears twice; rerun shard {k} (remove its folder)",
                    csv.display(),
                    row.drop
                ));
            }
            if row.seed != whole.seed + row.drop {
                return Err(format!(
                    "{}: drop {} has seed {}, not {} + {}",
                    csv.display(),
                    row.drop,
                    row.seed,
                    whole.seed,
                    row.drop
                ));
            }
            rows.insert(row.drop, row);
        }
        let absent: Vec<u64> = range.clone().filter(|d| !seen.contains(d)).collect();
        if !absent.is_empty() {
            return Err(format!(
                "shard {k} ({}) is incomplete: {} of its {} drops are missing ({}); rerun it \
                 with --resume, then merge again",
                path.display(),
                absent.len(),
                range.end - range.start,
                ranges(&absent)
            ));
        }
    }
    // The files of an unsharded run: the manifest as `run_ensemble` writes it, the rows
    // in drop order.
    let text = serde_json::to_string_pretty(&whole).expect("a manifest encodes") + "\n";
    let path = dir.join("ensemble.json");
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    let header = header.map(|h| h.1).unwrap_or_default();
    let mut csv = header.clone();
    csv.push('\n');
    for row in rows.values() {
        csv.push_str(&row.text);
        csv.push('\n');
    }
    let tmp = dir.join("drops.csv.tmp");
    let path = dir.join("drops.csv");
    std::fs::write(&tmp, csv)
        .and_then(|()| std::fs::rename(&tmp, &path))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    // The shards' trajectories, if any, where an unsharded run puts them.
    for (_, shard, _) in &manifests {
        let from = shard.join("trajectories");
        if let Ok(entries) = std::fs::read_dir(&from) {
            let to = dir.join("trajectories");
            std::fs::create_dir_all(&to).map_err(|e| format!("{}: {e}", to.display()))?;
            for e in entries.flatten() {
                std::fs::copy(e.path(), to.join(e.file_name()))
                    .map_err(|err| format!("{}: {err}", e.path().display()))?;
            }
        }
    }
    Ok(Merged {
        manifest: whole,
        header,
        rows: rows.into_values().collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ensemble::Shard;

    #[test]
    fn shards_split_the_drops_contiguously_and_completely() {
        for drops in [1u64, 7, 100, 401, 1_000_003] {
            for count in [1u64, 2, 3, 4, 7, 16] {
                let mut next = 0;
                for index in 0..count {
                    let r = Shard { index, count }.range(drops);
                    assert_eq!(r.start, next, "{drops} drops, shard {index}/{count}");
                    assert!(r.end - r.start <= drops / count + 1);
                    next = r.end;
                }
                assert_eq!(next, drops);
            }
        }
        assert_eq!(Shard { index: 1, count: 4 }.range(400), 100..200);
        assert_eq!(Shard::parse("3/4"), Ok(Shard { index: 3, count: 4 }));
        for bad in ["4/4", "1", "a/2", "0/0", "-1/3"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(ranges(&[1, 2, 3, 7, 9, 10]), "1..=3, 7, 9..=10");
    }
}
