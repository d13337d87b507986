//! Small geometric building blocks shared by the damage pipeline: axis-aligned boxes,
//! planes fitted by principal component analysis, and an SVD least-squares solver.

use nalgebra::{DMatrix, DVector, Matrix3, SymmetricEigen, Vector3};
use serde::{Deserialize, Serialize};

/// An axis-aligned bounding box in world coordinates; empty when `min > max`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vector3<f64>,
    /// Upper corner.
    pub max: Vector3<f64>,
}

impl Aabb {
    /// The box that contains nothing (the identity of [`Aabb::include`]).
    pub fn empty() -> Self {
        Self {
            min: Vector3::repeat(f64::INFINITY),
            max: Vector3::repeat(f64::NEG_INFINITY),
        }
    }

    /// Whether the box contains no point.
    pub fn is_empty(&self) -> bool {
        (0..3).any(|a| self.min[a] > self.max[a])
    }

    /// Grows the box to contain `p`.
    pub fn include(&mut self, p: &Vector3<f64>) {
        self.min = self.min.inf(p);
        self.max = self.max.sup(p);
    }

    /// The smallest box containing both.
    pub fn union(&self, other: &Self) -> Self {
        Self {
            min: self.min.inf(&other.min),
            max: self.max.sup(&other.max),
        }
    }

    /// Volume in cubic metres (0 for an empty or flat box).
    pub fn volume(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        let d = self.max - self.min;
        d.x * d.y * d.z
    }

    /// Volume of the intersection of two boxes.
    pub fn intersection_volume(&self, other: &Self) -> f64 {
        let lo = self.min.sup(&other.min);
        let hi = self.max.inf(&other.max);
        let d = hi - lo;
        if d.x <= 0.0 || d.y <= 0.0 || d.z <= 0.0 {
            0.0
        } else {
            d.x * d.y * d.z
        }
    }

    /// Intersection over union of the two volumes (0 when both are flat).
    pub fn iou(&self, other: &Self) -> f64 {
        let inter = self.intersection_volume(other);
        let union = self.volume() + other.volume() - inter;
        if union > 0.0 { inter / union } else { 0.0 }
    }
}

/// An oriented plane through `point` with unit `normal`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// A point on the plane.
    pub point: Vector3<f64>,
    /// Unit normal; "above" the plane is the side it points to.
    pub normal: Vector3<f64>,
}

impl Plane {
    /// A plane from a point and any non-zero normal, `None` if the normal is degenerate.
    pub fn new(point: Vector3<f64>, normal: Vector3<f64>) -> Option<Self> {
        let n = normal.try_normalize(1e-12)?;
        Some(Self { point, normal: n })
    }

    /// Signed distance of `p` above the plane.
    pub fn signed_distance(&self, p: &Vector3<f64>) -> f64 {
        (p - self.point).dot(&self.normal)
    }

    /// Orthogonal projection of `p` onto the plane.
    pub fn project(&self, p: &Vector3<f64>) -> Vector3<f64> {
        p - self.normal * self.signed_distance(p)
    }
}

/// Mean of a set of points (`None` when empty).
pub fn mean(points: &[Vector3<f64>]) -> Option<Vector3<f64>> {
    if points.is_empty() {
        return None;
    }
    let sum = points.iter().fold(Vector3::zeros(), |acc, p| acc + p);
    Some(sum / points.len() as f64)
}

/// Root-mean-square distance of the points from `centre` (0 when empty): a set's size
/// that a few far points do not set alone.
pub fn rms_distance(points: &[Vector3<f64>], centre: &Vector3<f64>) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    (points
        .iter()
        .map(|p| (p - centre).norm_squared())
        .sum::<f64>()
        / points.len() as f64)
        .sqrt()
}

/// Least-squares plane through the points (normal = eigenvector of the smallest eigenvalue of
/// the covariance), oriented so that `normal · up ≥ 0`. `None` for fewer than three points or
/// points that do not span a plane.
pub fn fit_plane(points: &[Vector3<f64>], up: &Vector3<f64>) -> Option<Plane> {
    if points.len() < 3 {
        return None;
    }
    let centre = mean(points)?;
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p - centre;
        cov += d * d.transpose();
    }
    let eigen = SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    let (smallest, middle) = (eigen.eigenvalues[order[0]], eigen.eigenvalues[order[1]]);
    if middle.is_nan()
        || middle <= 1e-12 * eigen.eigenvalues[order[2]].max(1e-300)
        || !smallest.is_finite()
    {
        return None;
    }
    let mut normal: Vector3<f64> = eigen.eigenvectors.column(order[0]).into_owned();
    if normal.dot(up) < 0.0 {
        normal = -normal;
    }
    Plane::new(centre, normal)
}

/// Principal axes of the points (unit eigenvectors, largest variance first) and the variances.
pub fn principal_axes(points: &[Vector3<f64>]) -> Option<([Vector3<f64>; 3], [f64; 3])> {
    let centre = mean(points)?;
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p - centre;
        cov += d * d.transpose();
    }
    cov /= points.len() as f64;
    let eigen = SymmetricEigen::new(cov);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
    let axis = |i: usize| eigen.eigenvectors.column(order[i]).into_owned();
    Some((
        [axis(0), axis(1), axis(2)],
        [
            eigen.eigenvalues[order[0]],
            eigen.eigenvalues[order[1]],
            eigen.eigenvalues[order[2]],
        ],
    ))
}

/// Solves `min |A x − b|²` by SVD, treating singular values below `1e-10 · σ_max` as zero
/// (the minimum-norm solution for rank-deficient systems). `None` for empty or non-finite input.
pub fn least_squares(a: &DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    if a.nrows() == 0 || a.ncols() == 0 || a.nrows() != b.len() {
        return None;
    }
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return None;
    }
    let svd = a.clone().svd(true, true);
    let sigma_max = svd.singular_values.max();
    let x = svd.solve(b, 1e-10 * sigma_max.max(1e-300)).ok()?;
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Two unit vectors that make a right-handed frame with unit `axis` (`e1 × e2 = axis`):
/// the plane perpendicular to an up axis, a view direction or a face normal.
pub fn perpendicular_basis(axis: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if axis.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = axis.cross(&helper).normalize();
    (e1, axis.cross(&e1))
}

/// At most `count` of `points`, drawn without replacement by a fixed-seed generator.
/// Not a stride: mesh vertices come face by face in a regular order, and every k-th one
/// can fall on a single face.
pub fn random_subset(points: &[Vector3<f64>], count: usize) -> Vec<Vector3<f64>> {
    if points.len() <= count {
        return points.to_vec();
    }
    let mut rng = crate::util::rng::SplitMix64::new(0x5355_4253);
    let mut order: Vec<usize> = (0..points.len()).collect();
    for i in 0..count {
        let j = i + rng.below((points.len() - i) as u64) as usize;
        order.swap(i, j);
    }
    order[..count].iter().map(|&i| points[i]).collect()
}

/// The robust spread of offsets about zero: 1.4826 × their median absolute value (the
/// standard deviation for normal noise, unmoved by a minority of outliers); 0 when empty.
pub fn robust_spread(offsets: &[f64]) -> f64 {
    let magnitudes: Vec<f64> = offsets.iter().map(|d| d.abs()).collect();
    1.4826 * median(&magnitudes).unwrap_or(0.0)
}

/// The median of a slice (`None` when empty); sorts a copy.
pub fn median(values: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_iou_of_half_shifted_unit_cubes_is_one_third() {
        let a = Aabb {
            min: Vector3::zeros(),
            max: Vector3::repeat(1.0),
        };
        let b = Aabb {
            min: Vector3::new(0.5, 0.0, 0.0),
            max: Vector3::new(1.5, 1.0, 1.0),
        };
        // Intersection 0.5, union 1.5 (hand computation).
        assert!((a.iou(&b) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(a.iou(&Aabb::empty()), 0.0);
    }

    #[test]
    fn plane_fit_recovers_a_tilted_plane() {
        let n = Vector3::new(0.1, -0.2, 1.0).normalize();
        let points: Vec<_> = (0..50)
            .map(|i| {
                let (u, v) = (f64::from(i % 7), f64::from(i / 7));
                let p = Vector3::new(u, v, 0.0);
                // Put p on the plane through (1,2,3) with normal n.
                p - n * (p - Vector3::new(1.0, 2.0, 3.0)).dot(&n)
            })
            .collect();
        let plane = fit_plane(&points, &Vector3::z()).unwrap();
        assert!((plane.normal - n).norm() < 1e-9);
        assert!(plane.signed_distance(&Vector3::new(1.0, 2.0, 3.0)).abs() < 1e-9);
        assert!(fit_plane(&points[..2], &Vector3::z()).is_none());
    }

    #[test]
    fn least_squares_fits_a_line_and_survives_rank_deficiency() {
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 1.0, 1.0, 1.0, 2.0]);
        let b = DVector::from_vec(vec![1.0, 3.0, 5.0]);
        let x = least_squares(&a, &b).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-12 && (x[1] - 2.0).abs() < 1e-12);
        let singular = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let x = least_squares(&singular, &DVector::from_vec(vec![2.0, 2.0])).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-9 && (x[1] - 1.0).abs() < 1e-9);
    }
}
