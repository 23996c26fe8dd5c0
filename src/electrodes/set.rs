//! The `--expect-ids` list of the command line.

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
