//! Points seen through glass inside an object's mask (seed 001 §3.2.2): a door with a
//! glass panel lets the scanner see the room behind it, so the points its mask collects
//! hold a second, farther depth cluster. The object keeps the nearest cluster that holds
//! a real share of its points; what lies beyond it is removed.
//!
//! Seen obliquely, a door's own depths span far more than the gap behind its glass, and
//! what the panel shows just behind the leaf (the reveals of the opening) falls within
//! them. Where the positions are known ([`keep_own_plane`]), a view sees through the
//! object and its nearest cluster is planar, depth is measured along the plane's normal
//! instead: a point behind the plane by more than its own points' spread is not the
//! object's. A view that sees nothing through a planar object still sees, under the pixels
//! along its mask's outline, the surface the object stands on; what lies nearer to that
//! surface than to the object's face is not the object's. Behind the face, beside a side
//! the view sees, lies the object's own edge as well: there the face's colours, where the
//! cloud has them, tell the edge from the surface.

use nalgebra::{Vector2, Vector3};

use super::dbscan::dbscan_1d;
use crate::algo::color::{Lab, delta_e76, srgb_to_lab};
use crate::algo::damage::footprint::convex_hull;
use crate::algo::damage::geometry::{Plane, fit_plane, median, rms_distance, robust_spread};
use crate::algo::projection::Observation;

/// The robust spread (1.4826 × the median absolute offset) of a planar object's own points
/// from their plane is at most this share of their RMS distance from their mean; a less
/// planar object keeps the depth rule.
const PLANAR_SPREAD: f64 = 0.05;

/// Fits of an object's plane, each to the points near the last.
const PLANE_FITS: usize = 3;

/// Spreads of offset within which a point takes part in the next fit (tighter than the
/// tolerance: what lies a little behind the object's edge, such as its wall, must not tilt
/// its plane).
const REFIT_SPREADS: f64 = 2.0;

/// Spreads of offset a point may lie behind its object's plane.
const BEHIND_SPREADS: f64 = 4.0;

/// Smallest tolerance behind the plane, as a share of the median range (a perfectly flat
/// synthetic surface has no spread; this is a millimetre at a metre).
const MIN_BEHIND_FRACTION: f64 = 1e-3;

/// A face's own colours reach this many times their median ΔE from the face's median
/// colour (a Gaussian's 99th percentile in three channels is 2.2 medians out).
const FACE_COLOUR_MEDIANS: f32 = 3.0;

/// The smallest reach of a face's colours, in ΔE (a uniformly coloured synthetic face has
/// no spread; 5 is a difference seen at a glance).
const MIN_FACE_COLOUR_RADIUS: f32 = 5.0;

/// Share of an object's points its own surface holds at least (smaller near clusters are
/// strays in front of it).
const MIN_SHARE: f64 = 0.2;

/// The largest of the depths of `members`.
fn farthest(depths: &[f64], members: &[usize]) -> f64 {
    members
        .iter()
        .map(|&k| depths[k])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Indices of the points of one object in one view to keep, seen from `centre` (the
/// image's optic centre; `eps_fraction` of the median range separates depth clusters, as
/// for glass frames). The object's own surface is its nearest depth cluster; nothing
/// beyond it is kept. When that cluster is planar, depth is measured along its plane's
/// normal (as seen from `centre`):
/// - when something lies beyond the cluster (the view sees through the object), a point
///   is kept unless it lies behind the plane by more than [`BEHIND_SPREADS`] spreads of
///   the cluster's own offsets;
/// - when nothing does, the points behind the plane by more than that are the surface the
///   object stands on, under the pixels along the mask's outline (a sign 1.2 cm proud of
///   its wall), or the object's own edge, which the view sees only beside a side of the
///   face that faces it ([`FaceSides`]). Where `colours` (by point) are given, a point
///   beside a seen side wearing the face's colours ([`FaceColour`]) is the edge and kept;
///   without them, every point beside a seen side may be. The rest are the surface: a
///   point is kept unless it lies behind the plane by more than half their median offset,
///   so an edge the colours cannot tell keeps its front half; with no surface in view,
///   everything is kept.
pub fn keep_own_plane(
    points: &[Vector3<f64>],
    colours: Option<&[[u8; 3]]>,
    centre: Vector3<f64>,
    eps_fraction: f64,
    min_points: usize,
) -> Vec<usize> {
    let all = || (0..points.len()).collect();
    if points.is_empty() {
        return Vec::new();
    }
    let depths: Vec<f64> = points.iter().map(|p| (p - centre).norm()).collect();
    let Some(own) = own_cluster(&depths, eps_fraction, min_points) else {
        return all();
    };
    let limit = farthest(&depths, &own);
    let sees_through = depths.iter().any(|&d| d > limit);
    let own_points: Vec<Vector3<f64>> = own.iter().map(|&k| points[k]).collect();
    let Some((plane, behind)) = own_plane(&own_points, centre, median(&depths).unwrap_or(0.0))
    else {
        return if sees_through {
            (0..points.len()).filter(|&k| depths[k] <= limit).collect()
        } else {
            all()
        };
    };
    let offsets: Vec<f64> = points.iter().map(|p| plane.signed_distance(p)).collect();
    if sees_through {
        return (0..points.len())
            .filter(|&k| offsets[k] >= -behind)
            .collect();
    }
    let face: Vec<usize> = (0..points.len())
        .filter(|&k| offsets[k] >= -behind)
        .collect();
    let sides = FaceSides::new(&plane, face.iter().map(|&k| points[k]));
    let face_colour = colours.and_then(|c| FaceColour::new(face.iter().map(|&k| c[k])));
    let edge_like = |k: usize| {
        sides.seen_beside(&points[k], &centre)
            && match (&face_colour, colours) {
                (Some(f), Some(c)) => f.holds(c[k]),
                _ => true,
            }
    };
    let backing: Vec<f64> = (0..points.len())
        .filter(|&k| offsets[k] < -behind && !edge_like(k))
        .map(|k| offsets[k])
        .collect();
    if backing.is_empty() {
        return all();
    }
    let cut = (-median(&backing).unwrap_or(0.0) / 2.0).max(behind);
    let coloured_edge = |k: usize| face_colour.is_some() && edge_like(k);
    (0..points.len())
        .filter(|&k| offsets[k] >= -cut || coloured_edge(k))
        .collect()
}

/// The outline of a planar object's face (the convex hull of its points in its plane), to
/// tell which of its sides a view can see. A point behind the face beside a side that faces
/// away from the view cannot be the object's own edge (the face hides that edge), so it is
/// the surface the object stands on; beside a side the view sees, it may be either.
struct FaceSides {
    /// The plane and two unit axes in it.
    plane: Plane,
    axes: [Vector3<f64>; 2],
    /// The face's outline in those axes, counter-clockwise; fewer than three corners when the
    /// face has no area.
    hull: Vec<Vector2<f64>>,
}

impl FaceSides {
    fn new(plane: &Plane, face: impl Iterator<Item = Vector3<f64>>) -> Self {
        let n = plane.normal;
        let helper = if n.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let first = n.cross(&helper).normalize();
        let axes = [first, n.cross(&first)];
        let mut sides = Self {
            plane: *plane,
            axes,
            hull: Vec::new(),
        };
        sides.hull = convex_hull(face.map(|p| sides.in_plane(&p)).collect());
        sides
    }

    fn in_plane(&self, p: &Vector3<f64>) -> Vector2<f64> {
        let d = p - self.plane.point;
        Vector2::new(d.dot(&self.axes[0]), d.dot(&self.axes[1]))
    }

    /// Whether `p` lies beside a side of the face that `centre` sees (its nearest side's
    /// outward normal points towards `centre`); true when the face has no outline.
    fn seen_beside(&self, p: &Vector3<f64>, centre: &Vector3<f64>) -> bool {
        let n = self.hull.len();
        if n < 3 {
            return true;
        }
        let q = self.in_plane(p);
        let nearest = (0..n)
            .map(|i| (self.hull[i], self.hull[(i + 1) % n]))
            .min_by(|a, b| segment_distance(&q, a).total_cmp(&segment_distance(&q, b)))
            .expect("a hull has sides");
        let along = nearest.1 - nearest.0;
        let outward = self.axes[0] * along.y - self.axes[1] * along.x;
        (centre - p).dot(&outward) > 0.0
    }
}

/// The colours of a planar object's face: where the cloud has colours, a point behind the
/// face beside a side the view sees is the object's own edge when it wears the face's
/// colours, and the surface the object stands on when it does not.
struct FaceColour {
    /// The per-channel median of the face's CIELAB colours.
    centre: Lab,
    /// How far from `centre` the face's own colours reach.
    radius: f32,
}

impl FaceColour {
    fn new(face: impl Iterator<Item = [u8; 3]>) -> Option<Self> {
        let labs: Vec<Lab> = face.map(srgb_to_lab).collect();
        let channel = |c: usize| {
            let values: Vec<f64> = labs.iter().map(|l| f64::from(l[c])).collect();
            median(&values).map(|m| m as f32)
        };
        let centre = [channel(0)?, channel(1)?, channel(2)?];
        let distances: Vec<f64> = labs
            .iter()
            .map(|l| f64::from(delta_e76(*l, centre)))
            .collect();
        let typical = median(&distances)? as f32;
        Some(Self {
            centre,
            radius: (FACE_COLOUR_MEDIANS * typical).max(MIN_FACE_COLOUR_RADIUS),
        })
    }

    /// Whether `colour` is one of the face's.
    fn holds(&self, colour: [u8; 3]) -> bool {
        delta_e76(srgb_to_lab(colour), self.centre) <= self.radius
    }
}

/// Distance from `q` to the segment `(a, b)`.
fn segment_distance(q: &Vector2<f64>, (a, b): &(Vector2<f64>, Vector2<f64>)) -> f64 {
    let ab = b - a;
    let t = ((q - a).dot(&ab) / ab.norm_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
    (q - (a + ab * t)).norm()
}

/// A planar cluster's plane, facing `centre`, and how far behind it a point of the
/// cluster may lie; `None` when the cluster is not planar. The plane is fitted
/// [`PLANE_FITS`] times, each time to the points within [`REFIT_SPREADS`] of the last, so
/// that points seen through the glass that the depth clusters kept do not tilt it.
fn own_plane(
    own: &[Vector3<f64>],
    centre: Vector3<f64>,
    median_range: f64,
) -> Option<(Plane, f64)> {
    let mut inliers = own.to_vec();
    let mut fitted = None;
    for _ in 0..PLANE_FITS {
        let mean = inliers.iter().sum::<Vector3<f64>>() / inliers.len().max(1) as f64;
        let plane = fit_plane(&inliers, &(centre - mean))?;
        let offsets: Vec<f64> = own.iter().map(|p| plane.signed_distance(p)).collect();
        let spread = robust_spread(&offsets);
        let extent = rms_distance(&inliers, &mean);
        let floor = MIN_BEHIND_FRACTION * median_range;
        let behind = (BEHIND_SPREADS * spread).max(floor);
        let refit = (REFIT_SPREADS * spread).max(floor);
        inliers = own
            .iter()
            .zip(&offsets)
            .filter(|(_, d)| d.abs() <= refit)
            .map(|(p, _)| *p)
            .collect();
        fitted = Some((plane, behind, spread <= PLANAR_SPREAD * extent));
    }
    let (plane, behind, planar) = fitted?;
    planar.then_some((plane, behind))
}

/// The object's own surface among depth clusters: the nearest that holds at least
/// [`MIN_SHARE`] of the points, `None` when none does.
fn own_cluster(depths: &[f64], eps_fraction: f64, min_points: usize) -> Option<Vec<usize>> {
    let clusters = dbscan_1d(
        depths,
        eps_fraction * median(depths).unwrap_or(0.0),
        min_points,
    );
    let needed = (MIN_SHARE * depths.len() as f64).ceil() as usize;
    clusters.into_iter().find(|c| c.len() >= needed)
}

/// The points an image's instance mask puts in an instance although they lie behind its
/// own surface (seen through its glass, or the wall the pixels along its outline show),
/// from the mask's observations (`class` holds the instance id), each at
/// `position(observation)` and, where the cloud has them, in `colours` (by point), seen
/// from `centre` ([`keep_own_plane`]). Sorted.
pub fn see_through_points(
    observations: &[Observation],
    position: impl Fn(&Observation) -> Vector3<f64>,
    colours: Option<&[[u8; 3]]>,
    centre: Vector3<f64>,
    eps_fraction: f64,
    min_points: usize,
) -> Vec<u32> {
    let mut by_instance: std::collections::BTreeMap<u16, Vec<&Observation>> = Default::default();
    for o in observations {
        by_instance.entry(o.class).or_default().push(o);
    }
    let mut through = Vec::new();
    for seen in by_instance.values() {
        let positions: Vec<Vector3<f64>> = seen.iter().map(|o| position(o)).collect();
        let seen_colours: Option<Vec<[u8; 3]>> =
            colours.map(|c| seen.iter().map(|o| c[o.point as usize]).collect());
        let mut kept = vec![false; seen.len()];
        let own = keep_own_plane(
            &positions,
            seen_colours.as_deref(),
            centre,
            eps_fraction,
            min_points,
        );
        for k in own {
            kept[k] = true;
        }
        through.extend(
            seen.iter()
                .zip(&kept)
                .filter(|(_, k)| !**k)
                .map(|(o, _)| o.point),
        );
    }
    through.sort_unstable();
    through
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_room_behind_a_glass_panel_is_removed_and_a_solid_door_kept_whole() {
        // Seen from the origin: a door leaf on y = 3 and 30 % of its mask's points 2.8 m
        // behind it.
        let leaf: Vec<Vector3<f64>> = (0..70)
            .map(|k| {
                let (u, v) = (f64::from(k % 10) / 9.0, f64::from(k / 10) / 6.0);
                Vector3::new(u - 0.5, 3.0, 2.0 * v - 1.0)
            })
            .collect();
        let mut seen = leaf.clone();
        seen.extend((0..30).map(|k| Vector3::new(0.01 * f64::from(k), 5.8, 0.3)));
        let kept = keep_own_plane(&seen, None, Vector3::zeros(), 0.02, 5);
        assert_eq!(kept, (0..70).collect::<Vec<_>>());
        assert_eq!(
            keep_own_plane(&leaf, None, Vector3::zeros(), 0.02, 5).len(),
            70
        );
    }

    /// A 1 × 2 m door leaf on the plane y = 5 (x and z from 0), 30 × 30 points with 2 mm of
    /// noise from `seed`, and a camera 60° off its normal on the side x < 0.
    fn oblique_leaf(seed: u64) -> (Vec<Vector3<f64>>, Vector3<f64>) {
        let mut rng = crate::util::rng::SplitMix64::new(seed);
        let mut noise = || 0.002 * (rng.unit_f32() as f64 - 0.5);
        let leaf = (0..900)
            .map(|k| {
                let (u, v) = (f64::from(k % 30) / 29.0, f64::from(k / 30) / 29.0);
                Vector3::new(u, 5.0 + noise(), 2.0 * v)
            })
            .collect();
        (leaf, Vector3::new(-2.9, 3.3, 1.0))
    }

    /// A door leaf on the plane y = 5, seen from 60° off its normal: its own ranges span
    /// about 1 m, more than the 0.2 m from the leaf to the opening's reveal that its glass
    /// panel shows, so the depth clusters keep the reveal; the plane does not.
    #[test]
    fn what_the_panel_shows_just_behind_an_oblique_leaf_is_removed_and_a_solid_leaf_kept() {
        let (leaf, camera) = oblique_leaf(3);
        let reveal: Vec<Vector3<f64>> = (0..60)
            .map(|k| Vector3::new(1.0, 5.05 + 0.003 * f64::from(k), 0.8 + 0.01 * f64::from(k)))
            .collect();
        let corridor: Vec<Vector3<f64>> = (0..300)
            .map(|k| Vector3::new(0.3 + 0.001 * f64::from(k), 7.2, 0.9 + 0.003 * f64::from(k)))
            .collect();
        let seen = [leaf.clone(), reveal.clone(), corridor.clone()].concat();
        let depths: Vec<f64> = seen.iter().map(|p| (p - camera).norm()).collect();
        let own = own_cluster(&depths, 0.02, 5).unwrap();
        let limit = farthest(&depths, &own);
        assert!(
            (leaf.len()..leaf.len() + reveal.len()).all(|k| depths[k] <= limit),
            "the depth clusters keep the reveal (what this test is about)"
        );
        let kept = keep_own_plane(&seen, None, camera, 0.02, 5);
        assert_eq!(kept, (0..leaf.len()).collect::<Vec<_>>());

        assert_eq!(
            keep_own_plane(&leaf, None, camera, 0.02, 5).len(),
            leaf.len()
        );
    }

    /// Nothing seen through a solid leaf on y = 5 (x from 0 to 1, z from 0 to 2), seen from the
    /// side x < 0: behind its face lie its own edge on the side x = 0, which the view sees,
    /// and its wall, 1 cm behind, beside both the seen side and the hidden side x = 1.
    #[test]
    fn a_solid_leaf_keeps_its_seen_edge_and_loses_its_wall() {
        let (leaf, camera) = oblique_leaf(5);
        let edge: Vec<Vector3<f64>> = (0..20)
            .map(|k| {
                Vector3::new(
                    0.0,
                    5.0005 + 0.0005 * f64::from(k),
                    0.05 + 0.1 * f64::from(k),
                )
            })
            .collect();
        let column = |x: f64| -> Vec<Vector3<f64>> {
            (0..40)
                .map(|k| Vector3::new(x, 5.01, 0.025 + 0.05 * f64::from(k)))
                .collect()
        };
        let (seen_wall, hidden_wall) = (column(-0.005), column(1.005));
        let range = |from: usize, len: usize| (from..from + len).collect::<Vec<_>>();

        // Beside the hidden side only the wall can be seen: it goes, the leaf stays whole.
        let solid = [leaf.clone(), hidden_wall.clone()].concat();
        assert_eq!(keep_own_plane(&solid, None, camera, 0.02, 5), range(0, 900));

        // With no wall in view, the seen edge is the leaf's own, all of it (halving what
        // lies behind the face cut it in two).
        let solid = [leaf.clone(), edge.clone()].concat();
        assert_eq!(keep_own_plane(&solid, None, camera, 0.02, 5), range(0, 920));

        // Beside the seen side the wall lies where the edge meets it; the face's colours
        // tell them apart: the edge wears the leaf's red, the wall its beige.
        let solid = [leaf.clone(), edge.clone(), seen_wall, hidden_wall].concat();
        let red = |k: usize| [170 + (k % 7) as u8, 40 + (k % 5) as u8, 38];
        let colours: Vec<[u8; 3]> = (0..solid.len())
            .map(|k| if k < 920 { red(k) } else { [205, 192, 160] })
            .collect();
        let kept = keep_own_plane(&solid, Some(&colours), camera, 0.02, 5);
        assert_eq!(kept, range(0, 920));
    }

    #[test]
    fn observations_behind_an_instance_surface_are_named_per_instance() {
        // Seen from the origin along +y. Instance 1: points 0–69 on its leaf at y = 3,
        // 70–99 on a wall at y = 5.8 (behind its glass); instance 2: points 100–149 at
        // y = 5.8 only, its own surface.
        let observe = |point: u32, class: u16| Observation {
            point,
            row: point,
            class,
            view_cos: 1.0,
            pixels_per_m: 1.0,
            boundary_px: 8,
        };
        let position = |o: &Observation| {
            let p = f64::from(o.point);
            let y = if o.point < 70 { 3.0 } else { 5.8 };
            Vector3::new((p * 0.37).sin(), y, (p * 0.61).cos())
        };
        let seen: Vec<Observation> = (0..150)
            .map(|p| observe(p, if p < 100 { 1 } else { 2 }))
            .collect();
        assert_eq!(
            see_through_points(&seen, position, None, Vector3::zeros(), 0.02, 5),
            (70..100).collect::<Vec<u32>>()
        );
    }
}
