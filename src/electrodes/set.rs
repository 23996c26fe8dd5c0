//! The electrodes a stage hands on: what was found, what was rejected, and whether that is
//! all that was expected.

use serde::{Deserialize, Serialize};

pub use crate::electrodes::detect::{Electrode, Rejected};

/// `electrodes.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ElectrodeSet {
    pub electrodes: Vec<Electrode>,
    pub rejected: Vec<Rejected>,
    pub units: String,
    /// False when an expected electrode is missing or an ID was read twice.
    pub complete: bool,
    /// Expected IDs not found.
    #[serde(default)]
    pub missing: Vec<u32>,
}

/// What the user says should be there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Expect {
    Anything,
    Count(usize),
    Ids(Vec<u32>),
}

/// Parses an ID list such as `1-32` or `1-8,10,12-13`.
pub fn parse_ids(s: &str) -> Result<Vec<u32>, String> {
    let mut ids = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let bad = || format!("'{part}' in '{s}' is not an ID or a range like 1-32");
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b): (u32, u32) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
                if a > b {
                    return Err(bad());
                }
                ids.extend(a..=b);
            }
            None => ids.push(part.parse().map_err(|_| bad())?),
        }
    }
    if let Some(id) = ids.iter().find(|&&i| !(1..=64).contains(&i)) {
        return Err(format!("ID {id} is out of range: marker IDs are 1 to 64"));
    }
    ids.sort_unstable();
    ids.dedup();
    Ok(ids)
}

impl ElectrodeSet {
    pub fn new(electrodes: Vec<Electrode>, rejected: Vec<Rejected>, units: &str, expect: &Expect) -> ElectrodeSet {
        let duplicates = rejected.iter().any(|r| r.reason.contains("is read on"));
        let missing: Vec<u32> = match expect {
            Expect::Ids(ids) => ids.iter().copied().filter(|id| !electrodes.iter().any(|e| e.id == *id)).collect(),
            _ => Vec::new(),
        };
        let short = matches!(expect, Expect::Count(n) if electrodes.len() < *n);
        ElectrodeSet { complete: missing.is_empty() && !short && !duplicates, missing, electrodes, rejected, units: units.into() }
    }

    /// Why the set is incomplete, for the error message; None when complete.
    pub fn shortfall(&self, expect: &Expect) -> Option<String> {
        if self.complete {
            return None;
        }
        let mut why = Vec::new();
        if !self.missing.is_empty() {
            why.push(format!("expected IDs not found: {:?}", self.missing));
        }
        if let Expect::Count(n) = expect {
            if self.electrodes.len() < *n {
                why.push(format!("{} electrodes found, {n} expected", self.electrodes.len()));
            }
        }
        for r in &self.rejected {
            why.push(format!("rejected at [{:.1}, {:.1}, {:.1}] ({}): {}", r.centre[0], r.centre[1], r.centre[2], r.colours_read, r.reason));
        }
        Some(why.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn id_lists() {
        assert_eq!(parse_ids("1-4,7,9-10").unwrap(), vec![1, 2, 3, 4, 7, 9, 10]);
        assert!(parse_ids("0-3").unwrap_err().contains("1 to 64"));
        assert!(parse_ids("5-2").is_err());
        assert!(parse_ids("a").is_err());
    }
}
