//! Point normals by principal component analysis of the k nearest neighbours
//! (Hoppe et al. 1992, "Surface reconstruction from unorganized points"): the normal is
//! the eigenvector of the smallest eigenvalue of the neighbourhood's 3×3 covariance.
//!
//! The eigenproblem is solved in closed form (Smith 1961, "Eigenvalues of a symmetric
//! 3 × 3 matrix", CACM 4(4)): the eigenvalues from the trigonometric solution of the
//! characteristic cubic, the eigenvector as the longest cross product of two rows of
//! `C − λ I`. PCA leaves the sign open; normals are flipped to face a viewpoint (a fixed
//! point, the nearest of a set of camera centres, or one viewpoint per point).

use rayon::prelude::*;

use super::spatial_index::{SlotNeighbor, SpatialIndex, spacing_of};
use crate::util::packed_normal::PackedNormal;

/// Which way normals should face.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Orientation<'a> {
    /// Leave the sign PCA produced.
    #[default]
    Unoriented,
    /// Towards one point (local frame).
    TowardsPoint([f32; 3]),
    /// Towards the nearest of these camera centres (local frame).
    TowardsNearestCamera(&'a [[f32; 3]]),
    /// Towards a viewpoint given per point, in cloud order (e.g. the scan position).
    PerPointViewpoint(&'a [[f32; 3]]),
}

/// How to estimate normals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalParams<'a> {
    /// Neighbours per point, the point itself included (Open3D's KNN convention).
    pub k: usize,
    /// Sign convention.
    pub orientation: Orientation<'a>,
    /// Also measure each point's local spacing over this many nearest other points, from
    /// the same neighbourhoods (0 = do not); see [`SpatialIndex::local_spacing_by_slot`].
    pub spacing_k: usize,
}

impl Default for NormalParams<'_> {
    fn default() -> Self {
        Self {
            k: 16,
            orientation: Orientation::Unoriented,
            spacing_k: 0,
        }
    }
}

/// Estimated normals (`N`: `f32` components, or [`PackedNormal`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NormalResult<N = [f32; 3]> {
    /// Unit normals, in cloud order from [`estimate_normals`] and in slot order from
    /// [`estimate_packed_normals_by_slot`]; zero where the neighbourhood is degenerate.
    pub normals: Vec<N>,
    /// Points whose neighbourhood had fewer than 3 points or was collinear.
    pub degenerate: usize,
    /// Local spacing in slot order when [`NormalParams::spacing_k`] asked for it, else
    /// empty.
    pub spacing: Vec<f32>,
}

/// Estimates a normal for every point of `index`, in cloud order.
pub fn estimate_normals(index: &SpatialIndex, params: &NormalParams) -> NormalResult {
    let by_slot = estimate_by_slot(index, params, |n| n);
    NormalResult {
        normals: index.to_cloud_order(&by_slot.normals),
        ..by_slot
    }
}

/// [`estimate_normals`] in the index's slot order and packed (6 B/point), for
/// propagation, which maps and grows with them before they return to cloud order.
pub fn estimate_packed_normals_by_slot(
    index: &SpatialIndex,
    params: &NormalParams,
) -> NormalResult<PackedNormal> {
    estimate_by_slot(index, params, PackedNormal::pack)
}

/// The normals in slot order, each stored as `store` makes it.
fn estimate_by_slot<N: Facing>(
    index: &SpatialIndex,
    params: &NormalParams,
    store: impl Fn([f32; 3]) -> N + Sync,
) -> NormalResult<N> {
    let k = params.k.max(3);
    let positions = index.sorted_positions();
    let normal_of = |neighbours: &[SlotNeighbor]| {
        let mut points = [[0.0f32; 3]; 64];
        let nearest = &neighbours[..neighbours.len().min(k).min(64)];
        for (dst, n) in points.iter_mut().zip(nearest) {
            *dst = positions[n.1 as usize];
        }
        store(pca_normal(&points[..nearest.len()]).unwrap_or([0.0; 3]))
    };
    let spacing_k = params.spacing_k;
    let (mut by_slot, spacing): (Vec<N>, Vec<f32>) = if spacing_k == 0 {
        (index.par_map_knn(k, |_, n| normal_of(n)), Vec::new())
    } else {
        index.par_map_knn_pair(k.max(spacing_k + 1), |slot, n| {
            (normal_of(n), spacing_of(slot, n, spacing_k))
        })
    };
    orient(index, &mut by_slot, params.orientation);
    let degenerate = by_slot
        .par_iter()
        .filter(|n| n.direction() == [0.0; 3])
        .count();
    NormalResult {
        normals: by_slot,
        degenerate,
        spacing,
    }
}

/// A stored normal that orientation can read and flip.
trait Facing: Copy + Default + Send + Sync {
    fn direction(self) -> [f32; 3];
    fn flipped(self) -> Self;
}

impl Facing for [f32; 3] {
    fn direction(self) -> [f32; 3] {
        self
    }

    fn flipped(self) -> Self {
        self.map(|x| -x)
    }
}

impl Facing for PackedNormal {
    fn direction(self) -> [f32; 3] {
        self.unpack()
    }

    fn flipped(self) -> Self {
        PackedNormal::flipped(self)
    }
}

/// Turns slot-ordered packed normals to face `orientation` (given normals, so that mapping
/// and growth compare normals that agree in sense).
pub fn orient_packed_by_slot(
    index: &SpatialIndex,
    normals: &mut [PackedNormal],
    orientation: Orientation,
) {
    orient(index, normals, orientation);
}

/// Whether a normal can be used: finite and of about unit length.
pub fn is_usable_normal(n: [f32; 3]) -> bool {
    let len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    len2.is_finite() && (0.81..=1.21).contains(&len2)
}

/// The unit normal of a neighbourhood, `None` when it does not span a plane.
pub fn pca_normal(points: &[[f32; 3]]) -> Option<[f32; 3]> {
    if points.len() < 3 {
        return None;
    }
    let anchor = points[0];
    let mut sum = [0.0f64; 3];
    for p in points {
        for a in 0..3 {
            sum[a] += f64::from(p[a] - anchor[a]);
        }
    }
    let n = points.len() as f64;
    let mean = sum.map(|s| s / n);
    let mut c = [[0.0f64; 3]; 3];
    for p in points {
        let d: [f64; 3] = std::array::from_fn(|a| f64::from(p[a] - anchor[a]) - mean[a]);
        for i in 0..3 {
            for j in i..3 {
                c[i][j] += d[i] * d[j];
            }
        }
    }
    c[1][0] = c[0][1];
    c[2][0] = c[0][2];
    c[2][1] = c[1][2];
    let (smallest, middle, largest) = symmetric_eigenvalues(&c);
    if largest.is_nan() || largest <= 0.0 || middle <= 1e-10 * largest {
        return None;
    }
    let v = eigenvector(&c, smallest)?;
    Some(v.map(|x| x as f32))
}

/// Eigenvalues of a symmetric 3×3 matrix, ascending (Smith 1961).
fn symmetric_eigenvalues(c: &[[f64; 3]; 3]) -> (f64, f64, f64) {
    let off = c[0][1] * c[0][1] + c[0][2] * c[0][2] + c[1][2] * c[1][2];
    let q = (c[0][0] + c[1][1] + c[2][2]) / 3.0;
    let p2 = (c[0][0] - q).powi(2) + (c[1][1] - q).powi(2) + (c[2][2] - q).powi(2) + 2.0 * off;
    if p2 <= 0.0 {
        return (q, q, q);
    }
    let p = (p2 / 6.0).sqrt();
    let b = |i: usize, j: usize| (c[i][j] - if i == j { q } else { 0.0 }) / p;
    let det = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1))
        - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
        + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
    let phi = (0.5 * det).clamp(-1.0, 1.0).acos() / 3.0;
    let largest = q + 2.0 * p * phi.cos();
    let smallest = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    (smallest, 3.0 * q - largest - smallest, largest)
}

/// A unit eigenvector of `c` for eigenvalue `lambda`: the longest cross product of two
/// rows of `c − λ I` (orthogonal to all rows, hence in the null space).
fn eigenvector(c: &[[f64; 3]; 3], lambda: f64) -> Option<[f64; 3]> {
    let rows: [[f64; 3]; 3] = std::array::from_fn(|i| {
        std::array::from_fn(|j| c[i][j] - if i == j { lambda } else { 0.0 })
    });
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let norm2 = |v: [f64; 3]| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let best = [
        cross(rows[0], rows[1]),
        cross(rows[0], rows[2]),
        cross(rows[1], rows[2]),
    ]
    .into_iter()
    .max_by(|a, b| norm2(*a).total_cmp(&norm2(*b)))?;
    let len = norm2(best).sqrt();
    (len > 0.0).then(|| best.map(|x| x / len))
}

/// Flips normals (slot order) to face the requested viewpoints.
fn orient<N: Facing>(index: &SpatialIndex, normals: &mut [N], orientation: Orientation) {
    let positions = index.sorted_positions();
    let flip = |n: &mut N, p: [f32; 3], view: [f32; 3]| {
        let d = n.direction();
        let dot = (0..3).map(|a| d[a] * (view[a] - p[a])).sum::<f32>();
        if dot < 0.0 {
            *n = n.flipped();
        }
    };
    match orientation {
        Orientation::Unoriented => {}
        Orientation::TowardsPoint(view) => normals
            .par_iter_mut()
            .zip(positions)
            .for_each(|(n, p)| flip(n, *p, view)),
        Orientation::PerPointViewpoint(views) => normals
            .par_iter_mut()
            .zip(positions)
            .zip(index.original())
            .for_each(|((n, p), &i)| {
                if let Some(view) = views.get(i as usize) {
                    flip(n, *p, *view);
                }
            }),
        Orientation::TowardsNearestCamera(cameras) if !cameras.is_empty() => normals
            .par_chunks_mut(4096)
            .zip(positions.par_chunks(4096))
            .for_each(|(normals, positions)| {
                let mut nearest = NearestCamera::new(cameras);
                for (n, p) in normals.iter_mut().zip(positions) {
                    flip(n, *p, cameras[nearest.find(*p)]);
                }
            }),
        Orientation::TowardsNearestCamera(_) => {}
    }
}

/// Nearest-camera search that reuses the previous answer while the triangle inequality
/// proves it still holds (points arrive in Morton order, so consecutive ones are close).
struct NearestCamera<'a> {
    cameras: &'a [[f32; 3]],
    last: Option<([f32; 3], usize, f32, f32)>,
}

impl<'a> NearestCamera<'a> {
    fn new(cameras: &'a [[f32; 3]]) -> Self {
        Self {
            cameras,
            last: None,
        }
    }

    /// Index of the camera nearest to `p` (lowest index on ties).
    fn find(&mut self, p: [f32; 3]) -> usize {
        let distance = |a: [f32; 3], b: [f32; 3]| {
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        if let Some((q, best, d1, d2)) = self.last {
            let moved = distance(p, q);
            if d1 + 2.0 * moved < d2 * 0.999 {
                return best;
            }
        }
        let (mut best, mut d1, mut d2) = (0, f32::INFINITY, f32::INFINITY);
        for (i, c) in self.cameras.iter().enumerate() {
            let d = distance(p, *c);
            if d < d1 {
                (best, d2, d1) = (i, d1, d);
            } else if d < d2 {
                d2 = d;
            }
        }
        self.last = Some((p, best, d1, d2));
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::spatial_index::IndexParams;
    use crate::testing::clouds::jittered_plane;
    use crate::util::rng::SplitMix64;

    fn angle_deg(a: [f32; 3], b: [f32; 3]) -> f32 {
        let dot: f32 = (0..3).map(|i| a[i] * b[i]).sum();
        dot.clamp(-1.0, 1.0).acos().to_degrees()
    }

    /// Rotates the z = 0 plane onto the plane with unit normal `n` through `offset`.
    fn tilted_plane(n: [f32; 3], offset: [f32; 3], rng: &mut SplitMix64) -> Vec<[f32; 3]> {
        let helper = if n[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let cross = |a: [f32; 3], b: [f32; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let u = cross(n, helper);
        let len = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        let u = u.map(|x| x / len);
        let v = cross(n, u);
        jittered_plane(1.0, 1.0, 0.0, 0.02, rng)
            .into_iter()
            .map(|p| std::array::from_fn(|a| offset[a] + p[0] * u[a] + p[1] * v[a]))
            .collect()
    }

    #[test]
    fn plane_normals_match_the_analytic_normal_and_face_the_viewpoint() {
        let mut rng = SplitMix64::new(1);
        let n = {
            let raw = [0.3f32, -0.5, 0.81];
            let len = raw.iter().map(|x| x * x).sum::<f32>().sqrt();
            raw.map(|x| x / len)
        };
        let points = tilted_plane(n, [2.0, -1.0, 0.5], &mut rng);
        let index = SpatialIndex::build(&points, &IndexParams::default());
        let viewpoint = [2.0 + 5.0 * n[0], -1.0 + 5.0 * n[1], 0.5 + 5.0 * n[2]];
        let result = estimate_normals(
            &index,
            &NormalParams {
                orientation: Orientation::TowardsPoint(viewpoint),
                ..NormalParams::default()
            },
        );
        assert_eq!(result.normals.len(), points.len());
        assert_eq!(result.degenerate, 0);
        for normal in &result.normals {
            assert!(angle_deg(*normal, n) < 0.05, "{normal:?} vs {n:?}");
        }
        let away = estimate_normals(
            &index,
            &NormalParams {
                orientation: Orientation::TowardsPoint(viewpoint.map(|x| -10.0 * x)),
                ..NormalParams::default()
            },
        );
        assert!(away.normals.iter().all(|m| angle_deg(*m, n) > 179.9));
        assert!(away.spacing.is_empty(), "spacing only when asked");

        // Spacing from the same neighbourhoods equals the index's own k-NN spacing, and the
        // normals do not change.
        let with_spacing = estimate_normals(
            &index,
            &NormalParams {
                orientation: Orientation::TowardsPoint(viewpoint),
                spacing_k: 4,
                ..NormalParams::default()
            },
        );
        assert_eq!(with_spacing.spacing, index.local_spacing_by_slot(4));
        assert_eq!(with_spacing.normals, result.normals);
        // Also when the spacing needs more neighbours than the normals: the normals still
        // use only their k nearest.
        let (k, spacing_k) = (6, 10);
        let params = |spacing_k| NormalParams {
            k,
            orientation: Orientation::TowardsPoint(viewpoint),
            spacing_k,
        };
        let wide = estimate_normals(&index, &params(spacing_k));
        assert_eq!(wide.spacing, index.local_spacing_by_slot(spacing_k));
        assert_eq!(wide.normals, estimate_normals(&index, &params(0)).normals);
    }

    #[test]
    fn sphere_normals_are_radial_and_face_the_nearest_camera() {
        // Fibonacci sphere, radius 1 m, 20 000 points (spacing ≈ 2.5 cm).
        let count = 20_000;
        let golden = std::f32::consts::PI * (3.0 - 5.0f32.sqrt());
        let points: Vec<[f32; 3]> = (0..count)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f32 + 0.5) / count as f32;
                let r = (1.0 - z * z).sqrt();
                let phi = golden * i as f32;
                [r * phi.cos(), r * phi.sin(), z]
            })
            .collect();
        let index = SpatialIndex::build(&points, &IndexParams::default());
        // Cameras outside on +x and −x: every point's nearest camera is on its own side.
        let cameras = [[5.0, 0.0, 0.0], [-5.0, 0.0, 0.0]];
        let result = estimate_normals(
            &index,
            &NormalParams {
                orientation: Orientation::TowardsNearestCamera(&cameras),
                ..NormalParams::default()
            },
        );
        let mut worst = 0.0f32;
        for (p, normal) in points.iter().zip(&result.normals) {
            let camera = if p[0] > 0.0 { cameras[0] } else { cameras[1] };
            let to_camera: [f32; 3] = std::array::from_fn(|a| camera[a] - p[a]);
            if p[0].abs() > 0.25 {
                // The camera sees this point (x > 1/5 is the visible cap from x = 5):
                // the normal is the outward radius.
                worst = worst.max(angle_deg(*normal, *p));
            } else if p[0].abs() > 0.01 {
                // Beyond the visible cap the rule still holds: face the nearest camera.
                assert!((0..3).map(|a| normal[a] * to_camera[a]).sum::<f32>() > 0.0);
            }
        }
        // Curvature bias of a 16-point patch on a unit sphere is far below a degree.
        assert!(worst < 1.0, "worst angle to the radial direction {worst}°");
    }

    #[test]
    fn closed_form_eigenvector_handles_axis_aligned_and_degenerate_input() {
        let square = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let n = pca_normal(&square).unwrap();
        assert!((n[2].abs() - 1.0).abs() < 1e-6);
        let line = [
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 1.0],
            [2.0, 2.0, 2.0],
            [3.0, 3.0, 3.0],
        ];
        assert_eq!(pca_normal(&line), None);
        assert_eq!(pca_normal(&square[..2]), None);
        assert_eq!(pca_normal(&[[1.0; 3]; 5]), None);
        let empty = SpatialIndex::build(&[], &IndexParams::default());
        assert!(
            estimate_normals(&empty, &NormalParams::default())
                .normals
                .is_empty()
        );
        let two = SpatialIndex::build(&[[0.0; 3], [1.0, 0.0, 0.0]], &IndexParams::default());
        let result = estimate_normals(&two, &NormalParams::default());
        assert_eq!(result.normals, vec![[0.0; 3]; 2]);
        assert_eq!(result.degenerate, 2);
    }
}
