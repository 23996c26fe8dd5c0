//! Reading a marker's code: the four 90° sectors' colours counter-clockwise seen from
//! outside, at the rotation that makes the sectors purest; then the table lookup.

use crate::electrodes::codebook::{canonical, code_string, lookup, Code};
use crate::electrodes::palette::{Colour, PALETTE};
use crate::electrodes::segmentation::SKIN;

/// What was read from one marker.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// Sector colours, counter-clockwise (palette index, or SKIN where skin won a sector).
    pub sectors: [u8; 4],
    /// Share of the marker's pixels that agree with their sector's colour.
    pub purity: f64,
    /// Share of the marker's pixels of its most common colour (1/4 for a clean marker).
    pub dominant_share: f64,
    /// Angle (radians) where sector 0 starts.
    pub start: f64,
    pub id: Option<u32>,
}

impl Reading {
    /// The letters read, canonical rotation when all four are palette colours.
    pub fn letters(&self) -> String {
        match self.code() {
            Some(c) => code_string(canonical(c)),
            None => self.sectors.iter().map(|&s| if s == SKIN { '?' } else { PALETTE[s as usize].letter() }).collect(),
        }
    }

    pub fn code(&self) -> Option<Code> {
        if self.sectors.iter().any(|&s| s >= SKIN) {
            return None;
        }
        Some(self.sectors.map(|s| PALETTE[s as usize]))
    }
}

/// Reads a marker from its pixels' classes and their angles (radians, counter-clockwise from
/// outside, any origin).
pub fn read(samples: &[(f64, u8)]) -> Reading {
    const BINS: usize = 360;
    let mut hist = vec![[0u32; 9]; BINS];
    for &(a, c) in samples {
        if c as usize <= SKIN as usize {
            let b = ((a.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU) * BINS as f64) as usize % BINS;
            hist[b][c as usize] += 1;
        }
    }
    let total: u32 = hist.iter().flatten().sum();
    let per_class: Vec<u32> = (0..9).map(|c| hist.iter().map(|h| h[c]).sum()).collect();
    let dominant_share = if total > 0 { *per_class.iter().max().unwrap_or(&0) as f64 / total as f64 } else { 1.0 };
    let mut best = (0u32, [SKIN; 4], 0usize);
    for shift in 0..BINS / 4 {
        let mut score = 0;
        let mut sectors = [SKIN; 4];
        for (k, sector) in sectors.iter_mut().enumerate() {
            let mut counts = [0u32; 9];
            for b in 0..BINS / 4 {
                let bin = (shift + k * BINS / 4 + b) % BINS;
                for c in 0..9 {
                    counts[c] += hist[bin][c];
                }
            }
            let (c, n) = counts.iter().enumerate().max_by_key(|&(c, n)| (*n, std::cmp::Reverse(c))).map(|(c, n)| (c as u8, *n)).unwrap_or((SKIN, 0));
            *sector = c;
            score += n;
        }
        if score > best.0 {
            best = (score, sectors, shift);
        }
    }
    let sectors = best.1;
    let purity = if total > 0 { best.0 as f64 / total as f64 } else { 0.0 };
    let mut distinct = sectors.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    let start = best.2 as f64 / BINS as f64 * std::f64::consts::TAU;
    let reading = Reading { sectors, purity, dominant_share, start, id: None };
    let id = match reading.code() {
        Some(code) if distinct.len() == 4 => lookup(code),
        _ => None,
    };
    Reading { id, ..reading }
}

/// Palette colour of a class index, for messages.
pub fn colour(class: u8) -> Option<Colour> {
    PALETTE.get(class as usize).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_rotated_marker() {
        // KWRG (id 1), rotated by 30°: sector k spans [30 + 90k, 120 + 90k) degrees.
        let code = [0u8, 1, 2, 3];
        let samples: Vec<(f64, u8)> = (0..3600)
            .map(|i| {
                let deg = i as f64 / 10.0;
                let k = (((deg - 30.0).rem_euclid(360.0)) / 90.0) as usize;
                (deg.to_radians(), code[k])
            })
            .collect();
        let r = read(&samples);
        assert_eq!(r.id, Some(1));
        assert!(r.purity > 0.99);
        // Read clockwise (mirror image) it is another code: handedness matters.
        let mirrored: Vec<(f64, u8)> = samples.iter().map(|&(a, c)| (-a, c)).collect();
        assert_ne!(read(&mirrored).id, Some(1));
    }

    #[test]
    fn codes_outside_the_table_give_no_id() {
        let sectors = |code: [u8; 4]| -> Vec<(f64, u8)> { (0..360).map(|d| ((d as f64).to_radians(), code[d / 90])).collect() };
        // A repeated colour.
        let r = read(&sectors([0, 1, 0, 2]));
        assert_eq!(r.id, None);
        // Four different colours that the table does not hold.
        let unused = (0u8..8)
            .flat_map(|a| (0u8..8).flat_map(move |b| (0u8..8).flat_map(move |c| (0u8..8).map(move |d| [a, b, c, d]))))
            .find(|c| {
                let mut s = c.to_vec();
                s.sort();
                s.dedup();
                s.len() == 4 && lookup(c.map(|i| PALETTE[i as usize])).is_none()
            })
            .unwrap();
        let r = read(&sectors(unused));
        assert_eq!((r.id, r.code().is_some()), (None, true));
        assert!(r.purity > 0.99);
    }
}
