//! An `f32` projection for frame cameras, used inside the disk where the lens is certainly
//! one-to-one.
//!
//! The exact path ([`super::lens::Lens::project`]) evaluates the distortion and its
//! Jacobian in `f64` for every point, because the Jacobian determinant and the fold radius
//! decide whether the point is valid. Both depend on the normalised radius only through
//! continuous functions, so once, per camera, the largest disk `s < safe_s` on which the
//! determinant stays positive (sampled on 128 rays, with a 5 % margin on `s`) and the radial
//! map increases is found; inside it the validity tests are always true and the
//! distortion polynomial alone is evaluated, in `f32`, without branches. Points outside
//! the disk (far off-axis, rare for a camera looking at its subject) return `None` so
//! the caller takes the exact path. The `f32` result differs from the `f64` one by well
//! under 0.01 px (tested over the whole image).

use super::lens::{Lens, PixelMap, det};

/// Rays sampled around the optical axis when bounding the determinant.
const RAYS: usize = 128;
/// Radial steps per ray, up to the fold radius.
const STEPS: usize = 256;

/// A lens and pixel map in `f32`, with the disk where no validity test is needed.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct FastLens {
    num: [f32; 4],
    den: [f32; 3],
    tangential: [f32; 2],
    tangential_scale: [f32; 2],
    prism: [f32; 4],
    fx: f32,
    skew: f32,
    fy: f32,
    cx: f32,
    cy: f32,
    safe_s: f32,
}

impl FastLens {
    /// Prepares `lens` (whose squared fold radius is `fold_radius_sq`) and `map`.
    pub fn new(lens: &Lens, map: &PixelMap, fold_radius_sq: f64) -> Self {
        let f = |v: f64| v as f32;
        Self {
            num: lens.num.map(f),
            den: lens.den.map(f),
            tangential: lens.tangential.map(f),
            tangential_scale: lens.tangential_scale.map(f),
            prism: lens.prism.map(f),
            fx: f(map.fx),
            skew: f(map.skew),
            fy: f(map.fy),
            cx: f(map.cx),
            cy: f(map.cy),
            safe_s: f(0.95 * safe_radius_sq(lens, fold_radius_sq)),
        }
    }

    /// The pixel of camera-frame point `(x, y, z)`, or `None` when it is behind the camera
    /// or outside the safe disk (then only the exact path can decide).
    #[inline]
    pub fn project(&self, x: f32, y: f32, z: f32) -> Option<[f32; 2]> {
        let (u, v, fast) = self.pixel(x, y, z);
        fast.then_some([u, v])
    }

    /// [`Self::project`] for [`LANES`] points at once: the pixels, and whether each lane
    /// took the fast path (where it did not, its pixel means nothing). Without branches,
    /// so the compiler evaluates the lanes side by side in vector registers; each lane's
    /// pixel equals [`Self::project`]'s bit for bit.
    #[inline]
    pub fn project_lanes(&self, cam: &[[f32; LANES]; 3]) -> Lanes {
        let mut out = Lanes::default();
        let lanes = out.u.iter_mut().zip(&mut out.v).zip(&mut out.fast);
        let points = cam[0].iter().zip(&cam[1]).zip(&cam[2]);
        for (((u, v), fast), ((&x, &y), &z)) in lanes.zip(points) {
            (*u, *v, *fast) = self.pixel(x, y, z);
        }
        out
    }

    /// The distorted pixel of `(x, y, z)` and whether it lies in front of the camera and
    /// inside the safe disk; computed whatever the answer.
    #[inline(always)]
    fn pixel(&self, x: f32, y: f32, z: f32) -> (f32, f32, bool) {
        let inv_z = 1.0 / z;
        let (x, y) = (x * inv_z, y * inv_z);
        let s = x * x + y * y;
        // Also false for z ≤ 0 and NaN.
        let fast = z > 0.0 && s < self.safe_s;
        let [n1, n2, n3, n4] = self.num;
        let [d1, d2, d3] = self.den;
        let n = 1.0 + s * (n1 + s * (n2 + s * (n3 + s * n4)));
        let d = 1.0 + s * (d1 + s * (d2 + s * d3));
        let radial = n / d;
        let [a, b] = self.tangential;
        let [t1, t2] = self.tangential_scale;
        let t = 1.0 + s * (t1 + s * t2);
        let xy = x * y;
        let gx = 2.0 * a * xy + b * (s + 2.0 * x * x);
        let gy = a * (s + 2.0 * y * y) + 2.0 * b * xy;
        let [q1, q2, q3, q4] = self.prism;
        let xd = x * radial + t * gx + s * (q1 + q2 * s);
        let yd = y * radial + t * gy + s * (q3 + q4 * s);
        (
            self.fx * xd + self.skew * yd + self.cx,
            self.fy * yd + self.cy,
            fast,
        )
    }
}

/// Points [`FastLens::project_lanes`] projects together: a width that fills the vector
/// registers of common CPUs.
pub(super) const LANES: usize = 8;

/// The pixels of [`LANES`] points and which of them the fast path holds for.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Lanes {
    pub u: [f32; LANES],
    pub v: [f32; LANES],
    pub fast: [bool; LANES],
}

/// The largest `s` below the fold radius up to which the Jacobian determinant is positive
/// on every sampled ray.
fn safe_radius_sq(lens: &Lens, fold_radius_sq: f64) -> f64 {
    let max_r = fold_radius_sq.sqrt();
    let step = max_r / STEPS as f64;
    let mut safe = max_r;
    for ray in 0..RAYS {
        let angle = ray as f64 * std::f64::consts::TAU / RAYS as f64;
        let (sin, cos) = angle.sin_cos();
        let first_bad = (1..=STEPS).map(|i| i as f64 * step).find(|&r| {
            let (_, j) = lens.distort(r * cos, r * sin);
            det(&j).is_nan() || det(&j) <= 0.0
        });
        if let Some(r) = first_bad {
            safe = safe.min(r - step);
        }
    }
    safe.max(0.0).powi(2)
}
