//! The marker code table (data/spec/marker-codes.csv, embedded): 64 IDs, each a canonical
//! 4-sector code read counter-clockwise from outside.

use crate::electrodes::palette::Colour;

const TABLE: &str = include_str!("../../data/spec/marker-codes.csv");

/// A marker's four sector colours, counter-clockwise seen from outside.
pub type Code = [Colour; 4];

/// The cyclic rotation of `code` that is smallest in palette order.
pub fn canonical(code: Code) -> Code {
    (0..4).map(|r| std::array::from_fn(|k| code[(k + r) % 4])).min().expect("four rotations")
}

pub fn code_string(code: Code) -> String {
    code.iter().map(|c| c.letter()).collect()
}

pub fn parse_code(s: &str) -> Option<Code> {
    let letters: Vec<Colour> = s.chars().map(Colour::from_letter).collect::<Option<_>>()?;
    letters.try_into().ok()
}

/// All (id, canonical code) pairs, in ID order.
pub fn codebook() -> Vec<(u32, Code)> {
    TABLE
        .lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (id, code) = l.trim().split_once(',').expect("id,code");
            (id.parse().expect("numeric id"), parse_code(code).expect("palette letters"))
        })
        .collect()
}

/// The ID of a code read at any rotation; `None` if it is not in the table.
pub fn lookup(code: Code) -> Option<u32> {
    let c = canonical(code);
    codebook().into_iter().find(|(_, k)| *k == c).map(|(id, _)| id)
}

/// The canonical code of an ID (1..=64).
pub fn code_of(id: u32) -> Option<Code> {
    codebook().into_iter().find(|(i, _)| *i == id).map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::electrodes::palette::PALETTE as PALETTE_ALL;

    #[test]
    fn table_has_64_canonical_distinct_codes() {
        let book = codebook();
        assert_eq!(book.len(), 64);
        for (i, (id, code)) in book.iter().enumerate() {
            assert_eq!(*id as usize, i + 1);
            assert_eq!(canonical(*code), *code, "id {id} is stored canonical");
            let mut seen = code.to_vec();
            seen.sort();
            seen.dedup();
            assert_eq!(seen.len(), 4, "id {id}: four different colours");
        }
    }

    #[test]
    fn any_two_codes_differ_in_two_sectors_under_every_rotation() {
        let book = codebook();
        for (a, ca) in &book {
            for (b, cb) in &book {
                if a >= b {
                    continue;
                }
                for r in 0..4 {
                    let diff = (0..4).filter(|&k| ca[k] != cb[(k + r) % 4]).count();
                    assert!(diff >= 2, "ids {a} and {b} differ in {diff} sectors at rotation {r}");
                }
            }
        }
    }

    #[test]
    fn lookup_is_rotation_invariant() {
        let c = parse_code("GKWR").unwrap();
        assert_eq!(code_string(canonical(c)), "KWRG");
        assert_eq!(lookup(c), Some(1));
        // Of the 420 canonical codes with four different colours, exactly the 64 listed decode.
        let mut decoded = 0;
        let mut all = std::collections::BTreeSet::new();
        for a in PALETTE_ALL {
            for b in PALETTE_ALL {
                for c in PALETTE_ALL {
                    for d in PALETTE_ALL {
                        let code = [a, b, c, d];
                        let mut s = code.to_vec();
                        s.sort();
                        s.dedup();
                        if s.len() == 4 && all.insert(canonical(code)) && lookup(code).is_some() {
                            decoded += 1;
                        }
                    }
                }
            }
        }
        assert_eq!((all.len(), decoded), (420, 64));
    }
}
