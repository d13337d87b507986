//! Symmetry surface of a wall with two rows of objects (seed 000 §3.4.1–3.4.2).
//!
//! 1. *Grouping*: in the [`WallFrame`], a polynomial `c(s)` through all centroids separates
//!    the rows by the sign of the residual; then the sides are refined against the mid-surface
//!    of the two facades until stable.
//! 2. *Facades*: per side a least-squares quadric `c = f(s, z)`. Every object contributes a
//!    3 × 3 patch at its centroid's across offset spanning its length and height — the
//!    paper's premise that objects stand perpendicular to the ground. (Centroids alone lie on
//!    a curve on a sloped wall, which leaves the `z` terms undetermined.) Fewer than three
//!    objects on a side lower the degree.
//! 3. *Width*: the mean distance from each centroid to the opposite facade,
//!    `|c − f(s, z)| / √(1 + f_s² + f_z²)`.
//! 4. *Symmetry surface*: the patches moved by half the width along their facade normal
//!    towards the other side, fitted by one more quadric.
//! 5. *Local axes*: the foot point of each centroid on the symmetry surface, the surface
//!    normal `v` there and the tangent `n = v × z`.
//! 6. *Pairs*: every object of the other side is projected on the tangent axis; the
//!    projection overlap ratio `L_proj / min(L1, L2)` above `pair_overlap` (0.7) makes the
//!    best-overlapping one the partner.
//!
//! Missing-object positions follow in [`super::missing`].

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::frame::{Quadric, WallFrame};
use super::geometry::least_squares;
use super::missing::{MissingObject, MissingParams, locate_missing};

/// What the symmetry analysis needs to know about an object.
#[derive(Clone, Debug, PartialEq)]
pub struct SymmetryObject {
    /// Solid centroid, world.
    pub centroid: Vector3<f64>,
    /// Surface samples, world (for the along-wall extent and height).
    pub points: Vec<Vector3<f64>>,
    /// Height of the centroid above the object's base, metres, if known.
    pub centroid_height_m: Option<f64>,
    /// The same height for an intact object of its shape class (the class reference's), if
    /// known: where a missing neighbour's centroid stands, whatever erosion did to this one.
    pub intact_height_m: Option<f64>,
}

/// Options of [`analyze_symmetry`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SymmetryParams {
    /// World up.
    pub up: Vector3<f64>,
    /// Projection overlap ratio above which two objects are a pair.
    pub pair_overlap: f64,
    /// Side refinement rounds.
    pub iterations: usize,
    /// Missing-object options.
    pub missing: MissingParams,
}

impl Default for SymmetryParams {
    fn default() -> Self {
        Self {
            up: Vector3::z(),
            pair_overlap: 0.7,
            iterations: 5,
            missing: MissingParams::default(),
        }
    }
}

/// The two sides of the wall (left = `+across`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// `+across` of the wall frame.
    Left,
    /// `−across`.
    Right,
}

impl Side {
    /// The opposite side.
    pub fn other(self) -> Self {
        match self {
            Self::Left => Self::Right,
            Self::Right => Self::Left,
        }
    }

    fn index(self) -> usize {
        match self {
            Self::Left => 0,
            Self::Right => 1,
        }
    }
}

/// The symmetry structure and its use for missing objects.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SymmetryResult {
    /// The wall frame (`None` for fewer than two objects).
    pub frame: Option<WallFrame>,
    /// Side of each object (empty without a frame).
    pub sides: Vec<Side>,
    /// Facade quadric per side (`[left, right]`).
    pub facades: [Option<Quadric>; 2],
    /// Wall width between the facades, metres.
    pub width_m: Option<f64>,
    /// The symmetry (mid-)surface.
    pub surface: Option<Quadric>,
    /// Foot point of each object on the symmetry surface, world.
    pub foot_points: Vec<Vector3<f64>>,
    /// Partner (index) of each object on the other side.
    pub partners: Vec<Option<usize>>,
    /// Best projection overlap ratio of each object.
    pub overlaps: Vec<f64>,
    /// Estimated positions of missing objects.
    pub missing: Vec<MissingObject>,
}

/// Per-object quantities in the wall frame.
pub(crate) struct LocalObject {
    pub centroid: Vector3<f64>,
    pub points: Vec<Vector3<f64>>,
    pub s_range: [f64; 2],
    pub z_range: [f64; 2],
    pub centroid_height_m: Option<f64>,
    pub intact_height_m: Option<f64>,
}

impl LocalObject {
    /// The height (local z) of this object's centroid had it been intact: its base plus the
    /// intact height of its class, else its own centroid.
    pub fn intact_z(&self) -> f64 {
        match (self.centroid_height_m, self.intact_height_m) {
            (Some(own), Some(intact)) => self.centroid.z - own + intact,
            _ => self.centroid.z,
        }
    }
}

/// Runs the analysis of the module docs.
pub fn analyze_symmetry(objects: &[SymmetryObject], params: &SymmetryParams) -> SymmetryResult {
    let centroids: Vec<Vector3<f64>> = objects.iter().map(|o| o.centroid).collect();
    let Some(frame) = WallFrame::from_centroids(&centroids, &params.up) else {
        return SymmetryResult::default();
    };
    let local: Vec<LocalObject> = objects.iter().map(|o| to_local(&frame, o)).collect();
    let mut result = SymmetryResult {
        frame: Some(frame),
        sides: initial_sides(&local),
        partners: vec![None; objects.len()],
        overlaps: vec![0.0; objects.len()],
        ..SymmetryResult::default()
    };
    for _ in 0..params.iterations.max(1) {
        let facades = [Side::Left, Side::Right].map(|s| fit_facade(&local, &result.sides, s));
        let (Some(fl), Some(fr)) = (facades[0], facades[1]) else {
            result.facades = facades;
            return result;
        };
        let sides: Vec<Side> = local
            .iter()
            .map(|o| {
                let mid = 0.5
                    * (fl.eval(o.centroid.x, o.centroid.z) + fr.eval(o.centroid.x, o.centroid.z));
                if o.centroid.y >= mid {
                    Side::Left
                } else {
                    Side::Right
                }
            })
            .collect();
        result.facades = facades;
        if sides == result.sides {
            break;
        }
        result.sides = sides;
    }
    let [Some(fl), Some(fr)] = result.facades else {
        return result;
    };
    let facades = [fl, fr];
    let distances: Vec<f64> = local
        .iter()
        .zip(&result.sides)
        .map(|(o, side)| {
            let f = &facades[side.other().index()];
            let [fs, fz] = f.gradient(o.centroid.x, o.centroid.z);
            (o.centroid.y - f.eval(o.centroid.x, o.centroid.z)).abs()
                / (1.0 + fs * fs + fz * fz).sqrt()
        })
        .collect();
    let width = distances.iter().sum::<f64>() / distances.len() as f64;
    result.width_m = Some(width);
    let mut shifted = Vec::new();
    for (o, side) in local.iter().zip(&result.sides) {
        let f = &facades[side.index()];
        let towards = if *side == Side::Left { -1.0 } else { 1.0 };
        for [s, z, c] in patch(o) {
            let p = Vector3::new(s, c, z) + f.normal(s, z) * (towards * 0.5 * width);
            shifted.push([p.x, p.z, p.y]);
        }
    }
    let counts =
        [Side::Left, Side::Right].map(|s| result.sides.iter().filter(|&&x| x == s).count());
    let Some(surface) = Quadric::fit(&shifted, degree_for(counts[0].min(counts[1]))) else {
        return result;
    };
    result.surface = Some(surface);
    let feet: Vec<Vector3<f64>> = local
        .iter()
        .map(|o| surface.foot_point(&o.centroid))
        .collect();
    for i in 0..local.len() {
        let tangent = tangent_at(&surface, &feet[i]);
        let interval = |o: &LocalObject| projected_interval(o, &feet[i], &tangent);
        let own = interval(&local[i]);
        let mut best: Option<(f64, usize)> = None;
        for (j, other) in local.iter().enumerate() {
            if result.sides[j] == result.sides[i] {
                continue;
            }
            let ratio = overlap_ratio(own, interval(other));
            if best.is_none_or(|(r, _)| ratio > r) {
                best = Some((ratio, j));
            }
        }
        if let Some((ratio, j)) = best {
            result.overlaps[i] = ratio;
            if ratio > params.pair_overlap {
                result.partners[i] = Some(j);
            }
        }
    }
    result.foot_points = feet.iter().map(|f| frame.world(f)).collect();
    result.missing = locate_missing(
        &frame,
        &surface,
        &facades,
        &local,
        &result.sides,
        &feet,
        &result.partners,
        &params.missing,
    );
    result
}

fn to_local(frame: &WallFrame, o: &SymmetryObject) -> LocalObject {
    let centroid = frame.local(&o.centroid);
    let points: Vec<Vector3<f64>> = o.points.iter().map(|p| frame.local(p)).collect();
    let range = |a: usize| {
        points.iter().fold([centroid[a], centroid[a]], |r, p| {
            [r[0].min(p[a]), r[1].max(p[a])]
        })
    };
    LocalObject {
        s_range: range(0),
        z_range: range(2),
        centroid,
        points,
        centroid_height_m: o.centroid_height_m,
        intact_height_m: o.intact_height_m,
    }
}

/// Polynomial degree allowed by the number of objects on a side.
fn degree_for(count: usize) -> u8 {
    match count {
        0 | 1 => 0,
        2 => 1,
        _ => 2,
    }
}

/// Sides from the sign of the residual of a polynomial `c(s)` through all centroids.
fn initial_sides(local: &[LocalObject]) -> Vec<Side> {
    let n = local.len();
    let terms = match n {
        0..=2 => 1,
        3 => 2,
        _ => 3,
    };
    let a = nalgebra::DMatrix::from_fn(n, terms, |r, c| local[r].centroid.x.powi(c as i32));
    let b = nalgebra::DVector::from_fn(n, |r, _| local[r].centroid.y);
    let coef = least_squares(&a, &b);
    local
        .iter()
        .map(|o| {
            let fit = coef.as_ref().map_or(0.0, |k| {
                (0..terms).map(|c| k[c] * o.centroid.x.powi(c as i32)).sum()
            });
            if o.centroid.y >= fit {
                Side::Left
            } else {
                Side::Right
            }
        })
        .collect()
}

/// The 3 × 3 facade patch `(s, z, c)` of an object (module docs, step 2).
pub(crate) fn patch(o: &LocalObject) -> Vec<[f64; 3]> {
    let ss = [o.s_range[0], o.centroid.x, o.s_range[1]];
    let zs = [o.z_range[0], o.centroid.z, o.z_range[1]];
    ss.iter()
        .flat_map(|&s| zs.iter().map(move |&z| [s, z, o.centroid.y]))
        .collect()
}

fn fit_facade(local: &[LocalObject], sides: &[Side], side: Side) -> Option<Quadric> {
    let members: Vec<&LocalObject> = local
        .iter()
        .zip(sides)
        .filter(|(_, s)| **s == side)
        .map(|(o, _)| o)
        .collect();
    let samples: Vec<[f64; 3]> = members.iter().flat_map(|o| patch(o)).collect();
    Quadric::fit(&samples, degree_for(members.len()))
}

/// Unit along-wall tangent `v × z` at a foot point (local coordinates).
pub(crate) fn tangent_at(surface: &Quadric, foot: &Vector3<f64>) -> Vector3<f64> {
    let v = surface.normal(foot.x, foot.z);
    Vector3::new(v.y, -v.x, 0.0)
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::x)
}

/// Extent of an object's samples along `tangent` from `origin`.
pub(crate) fn projected_interval(
    o: &LocalObject,
    origin: &Vector3<f64>,
    tangent: &Vector3<f64>,
) -> [f64; 2] {
    let start = (o.centroid - origin).dot(tangent);
    o.points.iter().fold([start, start], |r, p| {
        let t = (p - origin).dot(tangent);
        [r[0].min(t), r[1].max(t)]
    })
}

/// `L_proj / min(L1, L2)` (0 for degenerate intervals).
pub fn overlap_ratio(a: [f64; 2], b: [f64; 2]) -> f64 {
    let overlap = (a[1].min(b[1]) - a[0].max(b[0])).max(0.0);
    let shorter = (a[1] - a[0]).min(b[1] - b[0]);
    if shorter > 1e-12 {
        overlap / shorter
    } else {
        0.0
    }
}
