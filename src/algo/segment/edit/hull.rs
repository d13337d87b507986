//! Convex hull of a mask and the buffer band along it (seed 001, glass frames).
//!
//! Seed 001 closes under-segmented glass masks with "a convex hull (α = 0) that encloses
//! all mask pixels" and then takes "a buffer along the boundary of the mask's convex hull"
//! to catch the frame pixels. The hull here is that of the pixel squares (their corners),
//! computed by Andrew's monotone chain over the leftmost and rightmost corners of each row,
//! so every mask pixel centre lies strictly inside it. The band is every pixel within `N`
//! px of the hull boundary, on either side.

use super::brush::fill_polygon;
use super::morph::{dilate, erode_with_border};
use crate::model::Mask;

/// Counter-clockwise (in y-down image axes: clockwise on screen) hull vertices of the mask's
/// pixel squares, in pixel-corner coordinates; empty for an empty mask.
pub fn convex_hull(mask: &Mask) -> Vec<[i64; 2]> {
    let w = mask.width() as usize;
    let mut corners = Vec::new();
    for (y, row) in mask.as_slice().chunks_exact(w.max(1)).enumerate() {
        let (Some(first), Some(last)) = (
            row.iter().position(|&v| v != 0),
            row.iter().rposition(|&v| v != 0),
        ) else {
            continue;
        };
        let (y, first, last) = (y as i64, first as i64, last as i64 + 1);
        corners.extend([[first, y], [first, y + 1], [last, y], [last, y + 1]]);
    }
    monotone_chain(corners)
}

/// Andrew's monotone chain: the hull of `points` without collinear vertices.
fn monotone_chain(mut points: Vec<[i64; 2]>) -> Vec<[i64; 2]> {
    points.sort_unstable();
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross = |o: [i64; 2], a: [i64; 2], b: [i64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[i64; 2]> = Vec::with_capacity(2 * points.len());
    for pass in [false, true] {
        let start = hull.len();
        let ordered: Box<dyn Iterator<Item = &[i64; 2]>> = if pass {
            Box::new(points.iter().rev())
        } else {
            Box::new(points.iter())
        };
        for &p in ordered {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// The filled convex hull of the mask (a superset of it).
pub fn convex_hull_mask(mask: &Mask) -> Mask {
    let hull = convex_hull(mask);
    let mut out = Mask::new(mask.width(), mask.height());
    let vertices: Vec<[f64; 2]> = hull.iter().map(|p| [p[0] as f64, p[1] as f64]).collect();
    fill_polygon(&mut out, &vertices, true);
    out
}

/// The pixels within `inward_px` of a filled convex `hull`'s boundary inside it or within
/// `outward_px` outside it (seed 001's buffer band), and the hull's pixels farther inside
/// than the band.
pub fn band_and_inside(hull: &Mask, inward_px: f32, outward_px: f32) -> (Mask, Mask) {
    let outer = dilate(hull, outward_px);
    let inner = erode_with_border(hull, inward_px, true);
    let bytes = outer
        .as_slice()
        .iter()
        .zip(inner.as_slice())
        .map(|(&o, &i)| o & (1 - i))
        .collect();
    let band = Mask::from_binary(hull.width(), hull.height(), bytes).unwrap_or(outer);
    (band, inner)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_an_l_shape_is_the_cut_corner_hexagon() {
        // L: column x ∈ [0,2) for y ∈ [0,6), foot y ∈ [4,6) for x ∈ [0,6).
        let l = Mask::from_fn(8, 8, |x, y| x < 2 && y < 6 || (4..6).contains(&y) && x < 6);
        let hull = convex_hull(&l);
        // By hand: corners (0,0) (2,0) (6,4) (6,6) (0,6), the diagonal from (2,0) to (6,4).
        let mut sorted = hull.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, vec![[0, 0], [0, 6], [2, 0], [6, 4], [6, 6]]);
        let filled = convex_hull_mask(&l);
        // Row r (centre r + 0.5) of the hull spans x ∈ [0, min(6, 2.5 + r)): 2,3,4,5 then 6,6.
        assert_eq!(filled.area(), 2 + 3 + 4 + 5 + 6 + 6);
        assert!(
            l.as_slice()
                .iter()
                .zip(filled.as_slice())
                .all(|(&a, &b)| a <= b)
        );
    }

    #[test]
    fn buffer_band_is_a_ring_around_a_square() {
        let square = Mask::from_fn(30, 30, |x, y| {
            (10..20).contains(&x) && (10..20).contains(&y)
        });
        let (band, inside) = band_and_inside(&convex_hull_mask(&square), 2.0, 2.0);
        // Inside: the outer 2-pixel ring of the 10×10 square (100 − 36 = 64 pixels).
        // Outside: pixel centres within 2 of the square: 4 sides × 10 × 2 plus the lattice
        // points of a quarter disk of radius 2 at each corner (dx, dy ≥ 1, dx² + dy² ≤ 4: (1,1)).
        assert_eq!(band.area(), 64 + 80 + 4);
        assert!(!band.get(15, 15) && band.get(10, 10) && band.get(8, 15) && !band.get(7, 15));
        // Farther inside: the 6 × 6 core.
        assert_eq!(inside.area(), 36);
        assert!(inside.get(15, 15) && !inside.get(11, 15));
    }
}
