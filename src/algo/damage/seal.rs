//! Sealing open object surfaces so their volume is defined (seed 000 §3.3; the paper uses
//! Poisson reconstruction, this is a direct, exact construction for objects standing on a
//! base such as merlons on a wall top).
//!
//! How it works:
//! 1. The *boundary* of the open surface is the set of directed edges whose uses do not
//!    cancel (each undirected edge contributes its net count, so even inconsistently
//!    oriented or non-manifold input yields a boundary that is a union of closed loops).
//! 2. The *base plane* is the supplied one (e.g. the wall top) or is fitted to the object's
//!    lowest boundary vertices: a least-squares plane through the boundary vertices within
//!    `base_band · height` of the lowest one, refitted three times to the vertices within
//!    that band of the plane (so a sloped wall top is followed), then lowered to the 5th
//!    percentile of those vertices (a band of side points would otherwise lift it).
//! 3. Each boundary loop that comes within the band of the base plane is closed *down to
//!    the base*: for every boundary edge `a → b` a curtain `(b, a, a′)`, `(b, a′, b′)` to the
//!    projections `a′, b′` on the plane, and a cap triangle `(b′, a′, p)` to the projected loop
//!    centre `p`. Projections run along `up`, not along the plane normal, so curtains are
//!    vertical like the walls of objects standing on a sloped wall top (a normal projection
//!    would lean them downhill). Loops that float above the base (holes in a face) are closed in place by a
//!    fan `(b, a, c)` to their centre `c`.
//!
//! Both constructions add a 2-chain whose boundary is exactly the reversed loop, so the
//! result is a closed, consistently oriented surface for any loop shape (convex or not) and
//! the divergence-theorem volume in [`super::volume`] applies. For a merlon without its
//! bottom face on a planar top this is exact; where the labelled boundary stops above the
//! wall top the curtain restores the missing vertical sides.

use std::collections::HashMap;

use nalgebra::Vector3;

use super::geometry::{Plane, fit_plane, mean, perpendicular_basis};

/// Options of [`seal_surface`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SealParams {
    /// World "up" (the direction objects stand along).
    pub up: Vector3<f64>,
    /// Height band (fraction of the object's height) that counts as "at the base".
    pub base_band: f64,
    /// Strip width for sealing point objects (`None`: chosen from the point density).
    pub cell_m: Option<f64>,
}

impl Default for SealParams {
    fn default() -> Self {
        Self {
            up: Vector3::z(),
            base_band: 0.1,
            cell_m: None,
        }
    }
}

/// A closed triangle surface.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SealedMesh {
    /// World vertex positions (the input's, then the added ones).
    pub positions: Vec<Vector3<f64>>,
    /// Triangles (the input's, then the added ones).
    pub triangles: Vec<[u32; 3]>,
}

/// The sealed surface and how it was closed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SealResult {
    /// The closed surface.
    pub mesh: SealedMesh,
    /// The base plane used (supplied or fitted), if one could be found.
    pub base_plane: Option<Plane>,
    /// Loops closed down to the base plane.
    pub base_loops: usize,
    /// Loops closed in place (holes above the base).
    pub filled_loops: usize,
}

/// The boundary of a triangle surface as closed loops of vertex indices, each loop ordered
/// along the triangles' orientation (the surface lies to the left). Deterministic.
pub fn boundary_loops(triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut net: HashMap<(u32, u32), i64> = HashMap::new();
    for tri in triangles {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            if a == b {
                continue;
            }
            *net.entry((a.min(b), a.max(b))).or_insert(0) += if a < b { 1 } else { -1 };
        }
    }
    let mut edges: Vec<(u32, u32)> = Vec::new();
    for ((lo, hi), n) in net {
        let edge = if n > 0 { (lo, hi) } else { (hi, lo) };
        edges.extend(std::iter::repeat_n(edge, n.unsigned_abs() as usize));
    }
    edges.sort_unstable();
    let mut used = vec![false; edges.len()];
    let mut cursor: HashMap<u32, usize> = HashMap::new();
    for (i, e) in edges.iter().enumerate().rev() {
        cursor.insert(e.0, i);
    }
    let mut next_unused = |v: u32, used: &mut Vec<bool>| -> Option<u32> {
        let i = cursor.get_mut(&v)?;
        while *i < edges.len() && edges[*i].0 == v {
            let here = *i;
            *i += 1;
            if !used[here] {
                used[here] = true;
                return Some(edges[here].1);
            }
        }
        None
    };
    let mut loops = Vec::new();
    for start in 0..edges.len() {
        if used[start] {
            continue;
        }
        let origin = edges[start].0;
        let mut lp = Vec::new();
        let mut v = origin;
        while let Some(w) = next_unused(v, &mut used) {
            lp.push(v);
            v = w;
            if v == origin {
                break;
            }
        }
        if lp.len() >= 2 {
            loops.push(lp);
        }
    }
    loops
}

/// Fits the base plane to the lowest of `candidates` (see the module docs). `None` when
/// there are no candidates.
pub fn fit_base_plane(
    candidates: &[Vector3<f64>],
    up: &Vector3<f64>,
    band_m: f64,
) -> Option<Plane> {
    let up = up.try_normalize(1e-12)?;
    let lowest = candidates
        .iter()
        .map(|p| p.dot(&up))
        .fold(f64::INFINITY, f64::min);
    if !lowest.is_finite() {
        return None;
    }
    let band = band_m.max(1e-9);
    let mut selected: Vec<Vector3<f64>> = candidates
        .iter()
        .filter(|p| p.dot(&up) <= lowest + band)
        .copied()
        .collect();
    let mut plane = plane_or_level(&selected, &up)?;
    for _ in 0..3 {
        selected = candidates
            .iter()
            .filter(|p| plane.signed_distance(p).abs() <= band)
            .copied()
            .collect();
        match plane_or_level(&selected, &up) {
            Some(p) => plane = p,
            None => break,
        }
    }
    // Boundary vertices on the base stay put.
    Some(lowered_to_base(plane, &selected))
}

/// A least-squares plane runs through the middle of the points it was fitted to; the base
/// is their bottom: the plane moved to their 5th percentile (robust to a few low outliers).
fn lowered_to_base(mut plane: Plane, fitted: &[Vector3<f64>]) -> Plane {
    let mut below: Vec<f64> = fitted.iter().map(|p| plane.signed_distance(p)).collect();
    below.sort_by(f64::total_cmp);
    if let Some(&q) = below.get(below.len() / 20) {
        plane.point += plane.normal * q;
    }
    plane
}

/// Cells across the longer side of a point object's footprint when looking for its rim.
const RIM_GRID: f64 = 24.0;

/// The base plane of a point object (no boundary loops to go by): the object's faces end
/// at its base, so the lowest point of every cell on the *rim* of its footprint (occupied
/// cells next to the empty outside or the grid's edge) lies on the base, however much the top
/// was eroded and however steeply the wall rises under it. A plane is fitted to those rim
/// minima, refitted three times without the ones more than twice their median distance
/// above it (a side seen only from its top), then lowered to their 5th percentile. `None`
/// for fewer than three points.
pub fn point_base_plane(points: &[Vector3<f64>], up: &Vector3<f64>) -> Option<Plane> {
    let up = up.try_normalize(1e-12)?;
    if points.len() < 3 {
        return None;
    }
    let (e1, e2) = perpendicular_basis(&up);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in points {
        for (k, e) in [e1, e2].iter().enumerate() {
            let t = p.dot(e);
            lo[k] = lo[k].min(t);
            hi[k] = hi[k].max(t);
        }
    }
    let cell = ((hi[0] - lo[0]).max(hi[1] - lo[1]) / RIM_GRID).max(1e-12);
    let dims = [0, 1].map(|k| (((hi[k] - lo[k]) / cell).floor() as usize + 1).min(4096));
    let mut lowest: Vec<Option<(f64, usize)>> = vec![None; dims[0] * dims[1]];
    for (i, p) in points.iter().enumerate() {
        let at =
            |k: usize, e: &Vector3<f64>| (((p.dot(e) - lo[k]) / cell) as usize).min(dims[k] - 1);
        let c = at(0, &e1) * dims[1] + at(1, &e2);
        let h = p.dot(&up);
        if lowest[c].is_none_or(|(best, _)| h < best) {
            lowest[c] = Some((h, i));
        }
    }
    // Empty cells reached from outside the grid (4-connected): holes in a sparsely sampled
    // top are not reached, since the faces project onto a dense line of cells around them.
    let (w, h) = (dims[0] as isize, dims[1] as isize);
    let empty = |x: isize, y: isize| lowest[x as usize * dims[1] + y as usize].is_none();
    let mut outside = vec![false; dims[0] * dims[1]];
    let mut stack: Vec<(isize, isize)> = Vec::new();
    for x in 0..w {
        stack.extend([(x, 0), (x, h - 1)]);
    }
    for y in 0..h {
        stack.extend([(0, y), (w - 1, y)]);
    }
    while let Some((x, y)) = stack.pop() {
        let k = x as usize * dims[1] + y as usize;
        if outside[k] || !empty(x, y) {
            continue;
        }
        outside[k] = true;
        for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
            let (nx, ny) = (x + dx, y + dy);
            if (0..w).contains(&nx) && (0..h).contains(&ny) {
                stack.push((nx, ny));
            }
        }
    }
    let on_rim = |x: isize, y: isize| {
        [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|(dx, dy)| {
            let (nx, ny) = (x + dx, y + dy);
            !(0..w).contains(&nx)
                || !(0..h).contains(&ny)
                || outside[nx as usize * dims[1] + ny as usize]
        })
    };
    let mut rim: Vec<Vector3<f64>> = Vec::new();
    for x in 0..w {
        for y in 0..h {
            if let Some((_, i)) = lowest[x as usize * dims[1] + y as usize]
                && on_rim(x, y)
            {
                rim.push(points[i]);
            }
        }
    }
    let mut plane = plane_or_level(&rim, &up)?;
    let mut kept = rim.clone();
    for _ in 0..3 {
        let mut distances: Vec<f64> = rim.iter().map(|p| plane.signed_distance(p).abs()).collect();
        distances.sort_by(f64::total_cmp);
        let limit = 2.0 * distances[distances.len() / 2];
        kept = rim
            .iter()
            .filter(|p| plane.signed_distance(p) <= limit)
            .copied()
            .collect();
        match plane_or_level(&kept, &up) {
            Some(p) => plane = p,
            None => break,
        }
    }
    Some(lowered_to_base(plane, &kept))
}

/// A plane fitted to the points, or a level plane through their mean when the fit is
/// degenerate or steeper than 45°.
fn plane_or_level(points: &[Vector3<f64>], up: &Vector3<f64>) -> Option<Plane> {
    match fit_plane(points, up) {
        Some(p) if p.normal.dot(up) > std::f64::consts::FRAC_1_SQRT_2 => Some(p),
        _ => Plane::new(mean(points)?, *up),
    }
}

/// Closes an open surface (see the module docs). `base` overrides the fitted base plane.
pub fn seal_surface(
    positions: &[Vector3<f64>],
    triangles: &[[u32; 3]],
    base: Option<&Plane>,
    params: &SealParams,
) -> SealResult {
    let n = positions.len() as u32;
    let triangles: Vec<[u32; 3]> = triangles
        .iter()
        .filter(|t| t.iter().all(|&v| v < n))
        .copied()
        .collect();
    let up = params.up.try_normalize(1e-12).unwrap_or_else(Vector3::z);
    let heights = positions.iter().map(|p| p.dot(&up));
    let (lo, hi) = heights.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), z| {
        (l.min(z), h.max(z))
    });
    let band = params.base_band.max(0.0) * (hi - lo).max(0.0);
    let loops = boundary_loops(&triangles);
    let base_plane = base.copied().or_else(|| {
        let boundary: Vec<Vector3<f64>> = if loops.is_empty() {
            positions.to_vec()
        } else {
            loops
                .iter()
                .flatten()
                .map(|&v| positions[v as usize])
                .collect()
        };
        fit_base_plane(&boundary, &up, band)
    });
    let mut mesh = SealedMesh {
        positions: positions.to_vec(),
        triangles,
    };
    let mut result = SealResult::default();
    for lp in &loops {
        let pts: Vec<Vector3<f64>> = lp.iter().map(|&v| positions[v as usize]).collect();
        let Some(centre) = mean(&pts) else {
            continue;
        };
        let touches = base_plane
            .as_ref()
            .filter(|plane| pts.iter().any(|p| plane.signed_distance(p) <= band));
        if let Some(plane) = touches {
            close_to_base(&mut mesh, lp, plane, &centre, &up);
            result.base_loops += 1;
        } else {
            let c = push(&mut mesh, centre);
            for k in 0..lp.len() {
                let (a, b) = (lp[k], lp[(k + 1) % lp.len()]);
                mesh.triangles.push([b, a, c]);
            }
            result.filled_loops += 1;
        }
    }
    result.mesh = mesh;
    result.base_plane = base_plane;
    result
}

fn push(mesh: &mut SealedMesh, p: Vector3<f64>) -> u32 {
    mesh.positions.push(p);
    (mesh.positions.len() - 1) as u32
}

/// Where the vertical line through `p` meets the plane (the orthogonal projection when
/// the plane is vertical, which the base fit never returns).
fn drop_onto(plane: &Plane, p: &Vector3<f64>, up: &Vector3<f64>) -> Vector3<f64> {
    let cos = plane.normal.dot(up);
    if cos.abs() < 1e-6 {
        return plane.project(p);
    }
    p - up * (plane.signed_distance(p) / cos)
}

/// Vertical curtain from every loop edge down to the plane plus a fan cap on the plane.
fn close_to_base(
    mesh: &mut SealedMesh,
    lp: &[u32],
    plane: &Plane,
    centre: &Vector3<f64>,
    up: &Vector3<f64>,
) {
    let projected: Vec<u32> = lp
        .iter()
        .map(|&v| {
            let p = drop_onto(plane, &mesh.positions[v as usize], up);
            push(mesh, p)
        })
        .collect();
    let cap = push(mesh, drop_onto(plane, centre, up));
    for k in 0..lp.len() {
        let j = (k + 1) % lp.len();
        let (a, b, a2, b2) = (lp[k], lp[j], projected[k], projected[j]);
        mesh.triangles.push([b, a, a2]);
        mesh.triangles.push([b, a2, b2]);
        mesh.triangles.push([b2, a2, cap]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::damage::synthetic::{MerlonShape, Tessellation, merlon_surface};
    use crate::algo::damage::volume::closed_mesh_volume;

    const TESS: Tessellation = Tessellation {
        along: 32,
        across: 6,
        up: 8,
    };

    fn rounded() -> MerlonShape {
        MerlonShape {
            length_m: 1.2,
            depth_m: 0.5,
            side_height_m: 0.6,
            cap_height_m: 0.4,
        }
    }

    /// Analytic volume of [`rounded`]: 0.5·(1.2·0.6 + π·1.2·0.4/4).
    fn rounded_volume() -> f64 {
        0.5 * (1.2 * 0.6 + std::f64::consts::PI * 1.2 * 0.4 / 4.0)
    }

    /// Sheared onto a slope and rotated about z, as merlons on a sloped curved wall.
    fn place(p: &Vector3<f64>, slope: f64) -> Vector3<f64> {
        let (c, s) = (0.6_f64.cos(), 0.6_f64.sin());
        let q = Vector3::new(p.x, p.y, p.z + slope * p.x);
        Vector3::new(c * q.x - s * q.y, s * q.x + c * q.y, q.z) + Vector3::new(10.0, -4.0, 120.0)
    }

    fn sealed_volume(
        pos: &[Vector3<f64>],
        tris: &[[u32; 3]],
        base: Option<&Plane>,
    ) -> (f64, SealResult) {
        let sealed = seal_surface(pos, tris, base, &SealParams::default());
        let v = closed_mesh_volume(&sealed.mesh.positions, &sealed.mesh.triangles);
        (v.volume_m3, sealed)
    }

    #[test]
    fn box_without_bottom_on_a_slope_seals_exactly() {
        let shape = MerlonShape {
            cap_height_m: 0.0,
            ..rounded()
        };
        let (pos, tris) = merlon_surface(&shape, &TESS, false);
        let pos: Vec<_> = pos.iter().map(|p| place(p, 0.25)).collect();
        let loops = boundary_loops(&tris);
        assert_eq!(loops.len(), 1);
        // The bottom rectangle: 2·(32 + 6) boundary edges.
        assert_eq!(loops[0].len(), 76);
        let (v, sealed) = sealed_volume(&pos, &tris, None);
        // Shearing keeps L·D·H = 1.2·0.5·0.6 = 0.36 m³.
        assert!((v - 0.36).abs() / 0.36 < 1e-9, "{v}");
        assert_eq!((sealed.base_loops, sealed.filled_loops), (1, 0));
        let n = sealed.base_plane.unwrap().normal;
        // The fitted base follows the 0.25 slope: normal ∝ (−0.25, 0, 1) before the rotation.
        assert!((n.z - 1.0 / (1.0 + 0.0625_f64).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn rounded_merlon_without_bottom_is_within_three_percent() {
        let (pos, tris) = merlon_surface(&rounded(), &TESS, false);
        let pos: Vec<_> = pos.iter().map(|p| place(p, 0.15)).collect();
        let (v, _) = sealed_volume(&pos, &tris, None);
        let err = (v - rounded_volume()) / rounded_volume();
        assert!(err.abs() < 0.03, "{v} vs {}", rounded_volume());
    }

    #[test]
    fn labels_stopping_above_the_wall_top_are_restored_by_the_supplied_plane() {
        let (pos, tris) = merlon_surface(&rounded(), &TESS, false);
        // Drop the lowest ring of side triangles (level heights H(a)/8 ≤ 0.125 m), so the
        // labelled boundary is ragged and 7.5–12.5 cm above the wall top.
        let kept: Vec<[u32; 3]> = tris
            .iter()
            .filter(|t| t.iter().any(|&v| pos[v as usize].z > 0.13))
            .copied()
            .collect();
        let wall_top = Plane::new(Vector3::zeros(), Vector3::z()).unwrap();
        let (v, _) = sealed_volume(&pos, &kept, Some(&wall_top));
        let err = (v - rounded_volume()) / rounded_volume();
        assert!(err.abs() < 0.03, "{v}");
        // Without the plane the lowest remaining boundary becomes the base: too small.
        let (v_fit, _) = sealed_volume(&pos, &kept, None);
        assert!(v_fit < 0.97 * rounded_volume());
    }

    #[test]
    fn a_hole_in_the_top_is_filled_in_place() {
        let shape = MerlonShape {
            cap_height_m: 0.0,
            ..rounded()
        };
        let (pos, tris) = merlon_surface(&shape, &TESS, false);
        // Remove top triangles in the middle (a hole well above the base).
        let kept: Vec<[u32; 3]> = tris
            .iter()
            .filter(|t| {
                let c = (pos[t[0] as usize] + pos[t[1] as usize] + pos[t[2] as usize]) / 3.0;
                !(c.z > 0.59 && c.x.abs() < 0.2)
            })
            .copied()
            .collect();
        let (v, sealed) = sealed_volume(&pos, &kept, None);
        assert_eq!((sealed.base_loops, sealed.filled_loops), (1, 1));
        assert!((v - 0.36).abs() / 0.36 < 1e-9, "{v}");
    }

    #[test]
    fn the_wall_around_the_merlon_does_not_change_its_volume() {
        // Merlon plus a ring of wall-top triangles labelled with it (mask spill).
        let shape = MerlonShape {
            cap_height_m: 0.0,
            ..rounded()
        };
        let (mut pos, mut tris) = merlon_surface(&shape, &TESS, false);
        let loops = boundary_loops(&tris);
        let lp = &loops[0];
        let centre = Vector3::new(0.0, 0.0, 0.0);
        for k in 0..lp.len() {
            let (a, b) = (lp[k], lp[(k + 1) % lp.len()]);
            let (pa, pb) = (pos[a as usize], pos[b as usize]);
            let out = |p: Vector3<f64>| centre + (p - centre) * 1.3;
            let (ia, ib) = (pos.len() as u32, pos.len() as u32 + 1);
            pos.push(out(pa));
            pos.push(out(pb));
            // Outward-facing ring on the plane z = 0 (normal +z), left of a → b reversed.
            tris.push([b, a, ia]);
            tris.push([b, ia, ib]);
        }
        let (v, _) = sealed_volume(&pos, &tris, None);
        assert!((v - 0.36).abs() / 0.36 < 1e-6, "{v}");
    }
}
