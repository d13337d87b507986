//! Missing-object localization (seed 000 §3.4.2 step 4, plus gaps on both sides).
//!
//! - *Mirrored*: a single object (no partner) implies a missing one opposite: the centroid
//!   `P` reflected through its foot point `F` on the symmetry surface, `M = 2F − P`. It is
//!   skipped when an object of the other side already spans `M` along the tangent (a partner
//!   that merely failed the overlap test). A missing object's centroid is where an intact
//!   one's would be, and the two rows may differ in shape and base height, so by default
//!   `M`'s height is taken from the two nearest objects on `M`'s side, linear along the
//!   wall through their *intact* centroid heights (each one's base plus the centroid height
//!   of its class reference), not through their own centroids, which erosion lowers.
//! - *Both sides missing* (beyond the paper, which notes this case as a limitation): on each
//!   side the present and mirrored positions are sorted along the wall; consecutive distances
//!   larger than `gap_factor` × their median hide `round(d / median) − 1` objects, placed
//!   evenly in `s` and in height between the neighbours' intact centroid heights (their own
//!   centroids' without the height correction), with the across offset of that side's
//!   facade plus the interpolated residual of the two neighbours.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::frame::{Quadric, WallFrame};
use super::geometry::median;
use super::symmetry::{LocalObject, Side, projected_interval, tangent_at};

/// Options of the missing-object search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissingParams {
    /// Correct mirrored heights to the target side's objects.
    pub adjust_height: bool,
    /// Look for gaps in the repetition spacing.
    pub fill_gaps: bool,
    /// A gap is a spacing larger than this multiple of the median spacing.
    pub gap_factor: f64,
}

impl Default for MissingParams {
    fn default() -> Self {
        Self {
            adjust_height: true,
            fill_gaps: true,
            gap_factor: 1.5,
        }
    }
}

/// How a missing position was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissingSource {
    /// Mirrored from this single object (index).
    Mirrored(usize),
    /// Found from the spacing along the wall.
    Spacing,
}

/// One estimated missing object.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissingObject {
    /// Estimated centroid, world.
    pub centroid: Vector3<f64>,
    /// The side it belongs to.
    pub side: Side,
    /// How it was found.
    pub source: MissingSource,
    /// The object (index) whose shape class it most likely had: the nearest object on its
    /// side, else the one it was mirrored from.
    pub shape_from: Option<usize>,
}

/// Mirrored and spacing-based missing positions (module docs). Indices refer to `local`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn locate_missing(
    frame: &WallFrame,
    surface: &Quadric,
    facades: &[Quadric; 2],
    local: &[LocalObject],
    sides: &[Side],
    feet: &[Vector3<f64>],
    partners: &[Option<usize>],
    params: &MissingParams,
) -> Vec<MissingObject> {
    // (side, local position, shape_from, source)
    let mut found: Vec<(Side, Vector3<f64>, Option<usize>, MissingSource)> = Vec::new();
    for i in 0..local.len() {
        if partners[i].is_some() {
            continue;
        }
        let target = sides[i].other();
        let mut m = 2.0 * feet[i] - local[i].centroid;
        let tangent = tangent_at(surface, &feet[i]);
        let along = (m - feet[i]).dot(&tangent);
        let spanned = (0..local.len()).any(|j| {
            let r = projected_interval(&local[j], &feet[i], &tangent);
            sides[j] == target && r[0] <= along && along <= r[1]
        });
        if spanned {
            continue;
        }
        let nearest = nearest_on_side(local, sides, target, m.x, 2);
        if params.adjust_height
            && let Some(z) = intact_z_along(local, &nearest, m.x)
        {
            m.z = z;
        }
        found.push((
            target,
            m,
            nearest.first().copied().or(Some(i)),
            MissingSource::Mirrored(i),
        ));
    }
    if params.fill_gaps {
        for side in [Side::Left, Side::Right] {
            let gaps = spacing_gaps(
                local,
                sides,
                side,
                &found,
                &facades[side_index(side)],
                params,
            );
            found.extend(gaps);
        }
    }
    found.sort_by(|a, b| {
        side_index(a.0)
            .cmp(&side_index(b.0))
            .then(a.1.x.total_cmp(&b.1.x))
    });
    found
        .into_iter()
        .map(|(side, p, shape_from, source)| MissingObject {
            centroid: frame.world(&p),
            side,
            source,
            shape_from,
        })
        .collect()
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// The intact centroid height at along-wall coordinate `s`, linear in `s` through the
/// [`LocalObject::intact_z`] of `objects` (one: its height; none: `None`).
fn intact_z_along(local: &[LocalObject], objects: &[usize], s: f64) -> Option<f64> {
    match objects {
        [] => None,
        [j] => Some(local[*j].intact_z()),
        [j, k, ..] => {
            let (a, b) = (&local[*j], &local[*k]);
            let span = b.centroid.x - a.centroid.x;
            if span.abs() < 1e-9 {
                return Some(0.5 * (a.intact_z() + b.intact_z()));
            }
            let f = (s - a.centroid.x) / span;
            Some(a.intact_z() + f * (b.intact_z() - a.intact_z()))
        }
    }
}

/// Up to `count` objects of `side` nearest to along-wall coordinate `s`.
fn nearest_on_side(
    local: &[LocalObject],
    sides: &[Side],
    side: Side,
    s: f64,
    count: usize,
) -> Vec<usize> {
    let mut members: Vec<usize> = (0..local.len()).filter(|&j| sides[j] == side).collect();
    members.sort_by(|&a, &b| {
        (local[a].centroid.x - s)
            .abs()
            .total_cmp(&(local[b].centroid.x - s).abs())
            .then(a.cmp(&b))
    });
    members.truncate(count);
    members
}

/// Positions hidden in unusually large gaps between consecutive positions of one side.
fn spacing_gaps(
    local: &[LocalObject],
    sides: &[Side],
    side: Side,
    mirrored: &[(Side, Vector3<f64>, Option<usize>, MissingSource)],
    facade: &Quadric,
    params: &MissingParams,
) -> Vec<(Side, Vector3<f64>, Option<usize>, MissingSource)> {
    let height = |o: &LocalObject| {
        if params.adjust_height {
            o.intact_z()
        } else {
            o.centroid.z
        }
    };
    // Present objects at their intact centroid height; mirrored positions already are.
    let mut row: Vec<(Vector3<f64>, Option<usize>)> = (0..local.len())
        .filter(|&j| sides[j] == side)
        .map(|j| {
            let c = local[j].centroid;
            (Vector3::new(c.x, c.y, height(&local[j])), Some(j))
        })
        .chain(mirrored.iter().filter(|m| m.0 == side).map(|m| (m.1, m.2)))
        .collect();
    row.sort_by(|a, b| a.0.x.total_cmp(&b.0.x));
    if row.len() < 3 {
        return Vec::new();
    }
    let steps: Vec<f64> = row.windows(2).map(|w| (w[1].0 - w[0].0).norm()).collect();
    let Some(typical) = median(&steps).filter(|m| *m > 1e-9) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (w, &d) in row.windows(2).zip(&steps) {
        if d <= params.gap_factor * typical {
            continue;
        }
        let hidden = ((d / typical).round() as usize).saturating_sub(1).max(1);
        let (a, b) = (w[0].0, w[1].0);
        let residual = |p: &Vector3<f64>| p.y - facade.eval(p.x, p.z);
        let (ra, rb) = (residual(&a), residual(&b));
        for q in 1..=hidden {
            let f = q as f64 / (hidden + 1) as f64;
            let s = a.x + f * (b.x - a.x);
            let z = a.z + f * (b.z - a.z);
            let c = facade.eval(s, z) + ra + f * (rb - ra);
            out.push((
                side,
                Vector3::new(s, c, z),
                w[0].1.or(w[1].1),
                MissingSource::Spacing,
            ));
        }
    }
    out
}
