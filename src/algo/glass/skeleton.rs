//! Mean-shift skeleton of glass-frame points (seed 001 eq. 3–5, after Huang et al. 2013's
//! L1-medial skeleton): a few hundred seeds move to the local centre of the frame points
//! around them, while a repulsion between seeds — weighted by how line-like their
//! neighbourhood is — keeps them from piling onto one spot.
//!
//! One iteration moves seed `i` to
//! `Σ_j q_j α_ij / Σ_j α_ij + μ σ_i Σ_i' (x_i − x_i') β_ii' / Σ_i' β_ii'`, with
//! `α_ij = θ(|x_i − q_j|) / |x_i − q_j|`, `β_ii' = θ(|x_i − x_i'|) / |x_i − x_i'|²`,
//! `θ(r) = exp(−r² / R²)`, and `σ_i` the largest share of the eigenvalues of the seeds'
//! θ-weighted covariance around `x_i` (1 on a line, 1/3 in a blob).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::util::rng::SplitMix64;

/// Options of [`mean_shift_skeleton`] (the seed's values by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkeletonParams {
    /// Seeds drawn from the points.
    pub seeds: usize,
    /// Iterations (the seed: fewer than 5).
    pub iterations: usize,
    /// Balance of the repulsion term, μ.
    pub mu: f64,
}

impl Default for SkeletonParams {
    fn default() -> Self {
        Self {
            seeds: 200,
            iterations: 4,
            mu: 0.35,
        }
    }
}

/// The neighbourhood radius of Huang et al. 2013: `2 · d_bb / ∛N` for `N` points whose
/// bounding box has diagonal `d_bb`.
pub fn default_radius(points: &[Vector3<f64>]) -> f64 {
    let Some(first) = points.first() else {
        return 0.0;
    };
    let (lo, hi) = points
        .iter()
        .fold((*first, *first), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    2.0 * (hi - lo).norm() / (points.len() as f64).cbrt()
}

/// The skeleton seeds after the iterations (deterministic for a given `rng_seed`).
pub fn mean_shift_skeleton(
    points: &[Vector3<f64>],
    radius: f64,
    params: &SkeletonParams,
    rng_seed: u64,
) -> Vec<Vector3<f64>> {
    if points.is_empty() || radius.is_nan() || radius <= 0.0 {
        return points.to_vec();
    }
    let mut rng = SplitMix64::new(rng_seed);
    let mut order: Vec<usize> = (0..points.len()).collect();
    rng.shuffle(&mut order);
    let mut seeds: Vec<Vector3<f64>> = order
        .iter()
        .take(params.seeds.min(points.len()))
        .map(|&i| points[i])
        .collect();
    let r2 = radius * radius;
    let theta = |d2: f64| (-d2 / r2).exp();
    let tiny = 1e-12 * r2;
    for _ in 0..params.iterations {
        let previous = seeds.clone();
        for (i, seed) in seeds.iter_mut().enumerate() {
            let x = previous[i];
            let (mut attract, mut attract_w) = (Vector3::zeros(), 0.0);
            for q in points {
                let d2 = (x - q).norm_squared();
                if d2 > 9.0 * r2 {
                    continue;
                }
                let w = theta(d2) / d2.max(tiny).sqrt();
                attract += q * w;
                attract_w += w;
            }
            if attract_w <= 0.0 {
                continue;
            }
            let (mut repel, mut repel_w) = (Vector3::zeros(), 0.0);
            let mut covariance = Matrix3::zeros();
            for (k, other) in previous.iter().enumerate() {
                let d = x - other;
                let d2 = d.norm_squared();
                if k == i || d2 > 9.0 * r2 {
                    continue;
                }
                let t = theta(d2);
                let w = t / d2.max(tiny);
                repel += d * w;
                repel_w += w;
                covariance += d * d.transpose() * t;
            }
            let sigma = directionality(&covariance);
            let mut next = attract / attract_w;
            if repel_w > 0.0 {
                next += repel * (params.mu * sigma / repel_w);
            }
            *seed = next;
        }
    }
    seeds
}

/// The largest eigenvalue's share of the sum (1/3 for an isotropic or empty neighbourhood).
fn directionality(covariance: &Matrix3<f64>) -> f64 {
    let values = SymmetricEigen::new(*covariance).eigenvalues;
    let sum = values.iter().map(|v| v.max(0.0)).sum::<f64>();
    if sum <= 0.0 {
        return 1.0 / 3.0;
    }
    values.iter().copied().fold(0.0, f64::max) / sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_contract_onto_the_centre_line_of_a_thick_bar() {
        // A 2 m bar, 6 cm wide and 6 cm deep, sampled on a grid: the seeds end nearer its
        // centre line (y = z = 0) than the points are on average, and stay spread along it.
        let mut points = Vec::new();
        for i in 0..200 {
            for (j, k) in (0..4).flat_map(|j| (0..4).map(move |k| (j, k))) {
                let x = f64::from(i) * 0.01;
                points.push(Vector3::new(
                    x,
                    -0.03 + 0.02 * f64::from(j),
                    -0.03 + 0.02 * f64::from(k),
                ));
            }
        }
        let off_axis = |p: &Vector3<f64>| (p.y * p.y + p.z * p.z).sqrt();
        let before = points.iter().map(off_axis).sum::<f64>() / points.len() as f64;
        let radius = default_radius(&points);
        let skeleton = mean_shift_skeleton(&points, radius, &SkeletonParams::default(), 1);
        assert_eq!(skeleton.len(), 200);
        let after = skeleton.iter().map(off_axis).sum::<f64>() / skeleton.len() as f64;
        assert!(
            after < 0.5 * before,
            "mean off-axis distance {after:.4} vs {before:.4}"
        );
        let span = skeleton
            .iter()
            .map(|p| p.x)
            .fold(f64::NEG_INFINITY, f64::max)
            - skeleton.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
        assert!(span > 1.7, "the seeds still cover the bar: {span:.2} m");
    }
}
