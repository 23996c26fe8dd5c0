//! The varied phantom family (`eitmesh phantom --vary`, `bench corpus`): every property a
//! real scan varies in, drawn independently from the seed, so that a change is judged over
//! shapes, scanners, cuts, holes, markers and skins it was not tuned to.
//!
//! The default phantom (`Params::variation = None`) is untouched by this: its draws stay the
//! same, byte for byte.

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::io::texture::ImageFormat;
use crate::phantom::shape::Shape;
use crate::phantom::texture::Look;
use crate::phantom::Params;

/// What a member of the family varies, as drawn (recorded in its truth.json).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Variation {
    /// The scan as written (`ply` with per-vertex colour, `obj+png`, `obj+jpeg q85`), its
    /// triangle size (mm) and texture size (pixels); the markers' diameter (mm).
    pub scan: String,
    pub resolution: f64,
    pub texture_size: u32,
    pub diameter: f64,
    /// Breast base diameter and projection (mm); their half-ellipsoid volume is 150-1500 ml.
    pub base_diameter: f64,
    pub projection: f64,
    /// Pendant droop at the nipple, as a share of the base radius (0 flat to 0.6 ptotic).
    pub ptosis: f64,
    /// Amplitudes of the base outline's first and second harmonics.
    pub asymmetry: [f64; 2],
    /// Radius of the inframammary fold (mm).
    pub fold: f64,
    /// Nipple prominence (mm, 0-12), nipple and areola radii.
    pub nipple: f64,
    pub nipple_radius: f64,
    pub areola_radius: f64,
    /// Chest wall radius of curvature and the margin of chest in view beyond the fold (mm).
    pub chest_radius: f64,
    pub rim: f64,
    /// Triangle irregularity: jitter of the point lattice, as a share of the spacing.
    pub jitter: f64,
    /// Scanner noise along the normal, standard deviation (mm).
    pub noise: f64,
    /// Where the open edge runs, as a share of the chest margin, and its raggedness
    /// (1 = the default phantom's teeth and tongues).
    pub edge_at: f64,
    pub jag: f64,
    /// Phases of the edge's 24 harmonics.
    pub edge_phases: Vec<f64>,
    /// Small bites out of the scan along the open edge (extra boundary loops).
    pub edge_bites: usize,
    /// Holes in the skin and the largest one's diameter (mm, holes 1 mm up to it).
    pub holes: usize,
    pub hole_max: f64,
    /// Holes placed to cut into a marker (that marker is then not whole in the truth).
    pub holes_on_markers: usize,
    /// The least distance from a marker's rim to the open edge (mm).
    pub edge_clearance: f64,
    /// Markers allowed onto the areola (never the nipple).
    pub on_areola: bool,
    /// Fitzpatrick skin type (1-6).
    pub skin_type: u8,
    /// Specular highlight strength (0-0.25 of white: a scanner blends its texture from many
    /// views, which dulls the highlight one view sees), white balance per channel (±15 %),
    /// Gaussian blur of the texture (pixels).
    pub specular: f64,
    pub white_balance: [f64; 3],
    pub blur: f64,
    /// Scanner faults: triangles reversed, triangles repeated, floating specks.
    pub flipped: usize,
    pub duplicates: usize,
    pub specks: usize,
}

/// One member: the phantom's parameters and how its scan is written.
#[derive(Debug, Clone, PartialEq)]
pub struct Member {
    pub params: Params,
    /// `true`: scan.ply with per-vertex colour; `false`: textured OBJ.
    pub ply: bool,
    pub texture_format: ImageFormat,
    /// JPEG quality (70-95) when the texture is a JPEG.
    pub jpeg_quality: u8,
}

/// Skin albedo per Fitzpatrick type I-VI (sRGB, 0-255), light to dark.
pub const SKIN_TONES: [[f64; 3]; 6] =
    [[245.0, 212.0, 192.0], [230.0, 188.0, 164.0], [206.0, 160.0, 128.0], [170.0, 122.0, 90.0], [125.0, 84.0, 58.0], [82.0, 56.0, 42.0]];

/// Half-ellipsoid volume (ml) of a breast of this base diameter and projection (mm).
pub fn volume_ml(base_diameter: f64, projection: f64) -> f64 {
    2.0 / 3.0 * PI * (base_diameter / 2.0).powi(2) * projection / 1000.0
}

/// The family member of `seed`: every factor drawn independently from the seed.
pub fn member(seed: u64) -> Member {
    // A stream of its own, so that the phantom's own draws from `seed` stay as they are.
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_FA11_u64.rotate_left(32));
    let (base_diameter, projection) = loop {
        let b = rng.random_range(80.0..190.0);
        let p = rng.random_range(25.0..130.0);
        if (150.0..=1500.0).contains(&volume_ml(b, p)) {
            break (b, p);
        }
    };
    let diameter: f64 = rng.random_range(5.0..25.0);
    let electrodes = rng.random_range(16..=64);
    let ply = rng.random_bool(0.3);
    // Log-uniform 0.3-2 mm; per-vertex colour needs six vertices across a marker to show it.
    let mut resolution = (rng.random_range(0.3f64.ln()..2.0f64.ln())).exp();
    if ply {
        resolution = resolution.min(diameter / 6.0);
    }
    // 1k-8k (8k rarely: it takes the most time); at least 20 texels across a marker over
    // the chart, which is about 2.2 base diameters wide.
    let drawn = if rng.random_bool(0.1) { 8192u32 } else { [1024, 2048, 4096][rng.random_range(0..3usize)] };
    let needed = (20.0 * 2.2 * base_diameter / diameter).ceil() as u32;
    let texture_size = drawn.max(needed.next_power_of_two()).min(8192);
    let texture_format = if rng.random_bool(0.5) { ImageFormat::Jpeg } else { ImageFormat::Png };
    let jpeg_quality = rng.random_range(70..=95);
    let nipple = rng.random_range(0.0..12.0);
    let scan = match (ply, texture_format) {
        (true, _) => "ply".to_string(),
        (false, ImageFormat::Jpeg) => format!("obj+jpeg q{jpeg_quality}"),
        (false, _) => "obj+png".to_string(),
    };
    let variation = Variation {
        scan,
        resolution,
        texture_size,
        diameter,
        base_diameter,
        projection: projection.max(nipple + 30.0),
        ptosis: rng.random_range(0.0..0.6),
        asymmetry: [rng.random_range(0.0..0.15), rng.random_range(0.0..0.1)],
        fold: rng.random_range(5.0..20.0),
        nipple,
        nipple_radius: rng.random_range(3.0..7.0),
        areola_radius: rng.random_range(10.0..25.0),
        chest_radius: rng.random_range(150.0..600.0),
        rim: rng.random_range(12.0..45.0),
        jitter: rng.random_range(0.05..0.4),
        noise: if rng.random_bool(0.2) { 0.0 } else { rng.random_range(0.0..0.2) },
        edge_at: rng.random_range(0.3..0.9),
        jag: rng.random_range(0.2..2.0),
        edge_phases: (0..24).map(|_| rng.random_range(0.0..std::f64::consts::TAU)).collect(),
        edge_bites: rng.random_range(0..=30),
        holes: rng.random_range(0..=8),
        hole_max: rng.random_range(1.0..15.0),
        holes_on_markers: if rng.random_bool(0.3) { rng.random_range(1..=2) } else { 0 },
        edge_clearance: rng.random_range(3.0..15.0),
        on_areola: rng.random_bool(0.5),
        skin_type: rng.random_range(1..=6),
        specular: if rng.random_bool(0.5) { rng.random_range(0.0..0.25) } else { 0.0 },
        white_balance: [0, 1, 2].map(|_| rng.random_range(0.85..1.15)),
        blur: if rng.random_bool(0.5) { rng.random_range(0.0..1.5) } else { 0.0 },
        flipped: if rng.random_bool(0.3) { rng.random_range(1..=5) } else { 0 },
        duplicates: if rng.random_bool(0.3) { rng.random_range(1..=5) } else { 0 },
        specks: if rng.random_bool(0.4) { rng.random_range(1..=6) } else { 0 },
    };
    let params = Params { seed, electrodes, diameter, resolution, texture_size, closed: false, ids: None, variation: Some(variation) };
    Member { params, ply, texture_format: if ply { ImageFormat::Png } else { texture_format }, jpeg_quality }
}

impl Variation {
    /// `drawn` (the phantom's own draw, for its droop direction and asymmetry phases) with
    /// this variation's shape.
    pub fn shape(&self, drawn: Shape) -> Shape {
        let nipple_height = self.nipple;
        Shape {
            r0: self.base_diameter / 2.0 - self.fold,
            p0: self.projection - self.fold - nipple_height,
            fold: self.fold,
            rim: self.rim,
            chest_radius: self.chest_radius,
            a1: self.asymmetry[0],
            a2: self.asymmetry[1],
            droop: self.ptosis * self.base_diameter / 2.0,
            nipple_height,
            nipple_radius: self.nipple_radius,
            areola_radius: self.areola_radius,
            ..drawn
        }
        .refreshed()
    }

    /// The open edge's chart radius at azimuth φ: `edge_at` of the way out along the chest,
    /// with teeth and tongues of `jag` times the default phantom's.
    pub fn edge(&self, shape: &Shape) -> impl Fn(f64) -> f64 {
        let rim_start = shape.sigma_of_tau(2.0);
        let (rim, at, jag) = (shape.rim, self.edge_at, self.jag);
        let phases = self.edge_phases.clone();
        move |phi: f64| {
            let wiggle: f64 = phases.iter().enumerate().map(|(k, ph)| jag * 0.25 * rim / (k + 1) as f64 * ((k + 1) as f64 * phi + ph).sin()).sum();
            (rim_start + at * rim + wiggle).clamp(rim_start + 2.0, rim_start + rim)
        }
    }

    /// The skin look: this variation's tone, white balance and highlight over `drawn`'s
    /// light and mottling.
    pub fn look(&self, drawn: Look) -> Look {
        let skin = SKIN_TONES[(self.skin_type.clamp(1, 6) - 1) as usize];
        Look { skin, areola: [skin[0] * 0.78, skin[1] * 0.64, skin[2] * 0.62], white_balance: self.white_balance, specular: self.specular, ..drawn }
    }
}
