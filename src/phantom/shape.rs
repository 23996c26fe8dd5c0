//! The analytic breast surface of the phantom, over a disc-shaped chart.
//!
//! A meridian profile in (r, z) runs from the nipple (τ = 0) down the breast (a quarter
//! ellipse, τ ∈ [0, 1]), round the inframammary fold (a quarter circle, τ ∈ [1, 2]) and out
//! along the chest (τ ≥ 2). The chart point at radius σ (arc length of the mean profile) and
//! angle φ maps to that profile at azimuth φ, scaled by the asymmetric base radius R(φ),
//! with a nipple bump and a pendant droop. Near σ = 0 the map is smooth (r ≈ σ).

use crate::geometry::vec3::{cross, normalise, sub};
use rand::Rng;

use crate::geometry::vec3::P3;

#[derive(Debug, Clone)]
pub struct Shape {
    /// Radius of the breast at the top of the fold (mm) and its height above z = 0.
    pub r0: f64,
    pub p0: f64,
    /// Fold radius: the chest plane is z = -fold.
    pub fold: f64,
    /// Chest rim length beyond the fold, and the chest's radius of curvature.
    pub rim: f64,
    pub chest_radius: f64,
    /// R(φ) = r0 (1 + a1 cos(φ - ψ1) + a2 cos 2(φ - ψ2)).
    pub a1: f64,
    pub psi1: f64,
    pub a2: f64,
    pub psi2: f64,
    /// Lateral droop of the pendant breast at the nipple (mm) and its direction.
    pub droop: f64,
    pub droop_dir: f64,
    pub nipple_height: f64,
    pub nipple_radius: f64,
    pub areola_radius: f64,
    /// σ at τ samples 0, 1/N, ..., τ_max (arc length of the mean profile).
    pub(crate) sigma_table: Vec<f64>,
}

const TABLE_STEPS_PER_UNIT: usize = 2000;
const TAU_MAX: f64 = 3.0;

impl Shape {
    /// Draws a shape: base diameter 100-160 mm, projection 60-110 mm, seed-dependent asymmetry.
    pub fn random(rng: &mut impl Rng) -> Shape {
        let base_diameter = rng.random_range(100.0..160.0);
        let projection = rng.random_range(60.0..110.0);
        let fold = rng.random_range(8.0..14.0);
        let nipple_height = rng.random_range(4.0..7.0);
        let mut s = Shape {
            r0: base_diameter / 2.0 - fold,
            p0: projection - fold - nipple_height,
            fold,
            rim: rng.random_range(15.0..25.0),
            chest_radius: rng.random_range(250.0..400.0),
            a1: rng.random_range(0.0..0.08),
            psi1: rng.random_range(0.0..std::f64::consts::TAU),
            a2: rng.random_range(0.0..0.06),
            psi2: rng.random_range(0.0..std::f64::consts::TAU),
            droop: rng.random_range(0.05..0.25) * (base_diameter / 2.0),
            droop_dir: rng.random_range(0.0..std::f64::consts::TAU),
            nipple_height,
            nipple_radius: rng.random_range(4.0..6.0),
            areola_radius: rng.random_range(15.0..22.0),
            sigma_table: Vec::new(),
        };
        s.sigma_table = s.arc_length_table();
        s
    }

    /// The shape after its fields were changed: the arc-length table made again.
    pub fn refreshed(mut self) -> Shape {
        self.sigma_table = self.arc_length_table();
        self
    }

    pub fn base_diameter(&self) -> f64 {
        2.0 * (self.r0 + self.fold)
    }

    pub fn projection(&self) -> f64 {
        self.p0 + self.fold + self.nipple_height
    }

    /// R(φ), with the asymmetry faded in from the nipple so that the chart map stays smooth there.
    fn radius_at(&self, phi: f64, tau: f64) -> f64 {
        let t = (tau / 0.6).min(1.0);
        let w = t * t * (3.0 - 2.0 * t);
        self.r0 * (1.0 + w * (self.a1 * (phi - self.psi1).cos() + self.a2 * (2.0 * (phi - self.psi2)).cos()))
    }

    /// (r, z) of the profile at parameter τ for base radius `r`.
    fn profile(&self, tau: f64, r: f64) -> (f64, f64) {
        use std::f64::consts::FRAC_PI_2;
        if tau <= 1.0 {
            let a = tau * FRAC_PI_2;
            (r * a.sin(), self.p0 * a.cos())
        } else if tau <= 2.0 {
            let b = (tau - 1.0) * FRAC_PI_2;
            (r + self.fold * (1.0 - b.cos()), -self.fold * b.sin())
        } else {
            let l = (tau - 2.0) * self.rim;
            (r + self.fold + l, -self.fold - l * l / (2.0 * self.chest_radius))
        }
    }

    fn arc_length_table(&self) -> Vec<f64> {
        let n = (TAU_MAX * TABLE_STEPS_PER_UNIT as f64) as usize;
        let mut table = Vec::with_capacity(n + 1);
        let mut s = 0.0;
        let mut prev = self.profile(0.0, self.r0);
        table.push(0.0);
        for i in 1..=n {
            let p = self.profile(i as f64 / TABLE_STEPS_PER_UNIT as f64, self.r0);
            s += ((p.0 - prev.0).powi(2) + (p.1 - prev.1).powi(2)).sqrt();
            table.push(s);
            prev = p;
        }
        table
    }

    /// Chart radius σ at profile parameter τ.
    pub fn sigma_of_tau(&self, tau: f64) -> f64 {
        let x = (tau * TABLE_STEPS_PER_UNIT as f64).clamp(0.0, (self.sigma_table.len() - 1) as f64);
        let i = (x as usize).min(self.sigma_table.len() - 2);
        let f = x - i as f64;
        self.sigma_table[i] * (1.0 - f) + self.sigma_table[i + 1] * f
    }

    fn tau_of_sigma(&self, sigma: f64) -> f64 {
        let t = &self.sigma_table;
        let i = t.partition_point(|&s| s < sigma).clamp(1, t.len() - 1);
        let f = ((sigma - t[i - 1]) / (t[i] - t[i - 1]).max(1e-12)).clamp(0.0, 1.0);
        (i - 1) as f64 / TABLE_STEPS_PER_UNIT as f64 + f / TABLE_STEPS_PER_UNIT as f64
    }

    /// The surface point (in the shape's own frame) at chart point `(cx, cy)`.
    pub fn point(&self, cx: f64, cy: f64) -> P3 {
        let sigma = (cx * cx + cy * cy).sqrt();
        let phi = cy.atan2(cx);
        let tau = self.tau_of_sigma(sigma);
        let (r, mut z) = self.profile(tau, self.radius_at(phi, tau));
        z += self.nipple_height * (-(r / self.nipple_radius).powi(2)).exp();
        let sag = if z > 0.0 { self.droop * (z / (self.p0 + self.nipple_height)).powi(2) } else { 0.0 };
        [r * phi.cos() + sag * self.droop_dir.cos(), r * phi.sin() + sag * self.droop_dir.sin(), z]
    }

    /// Unit outward normal at chart point `(cx, cy)` (central differences in the chart).
    pub fn normal(&self, cx: f64, cy: f64) -> P3 {
        let e = 1e-3;
        let dx = sub(self.point(cx + e, cy), self.point(cx - e, cy));
        let dy = sub(self.point(cx, cy + e), self.point(cx, cy - e));
        normalise(cross(dx, dy))
    }
}
