//! Exact ray casting for the renderer: a distortion-free pinhole raster of nearest-triangle
//! ids as a lookup, and the exact ray/triangle hits found through it (see `render`).
//!
//! Like [`super::raster`], this is the ground truth's own code on purpose: the damage
//! pipeline's triangle-id buffers (`algo::damage::triangle_ids`, with their own rasterizer
//! and near clipping) are checked against masks rendered here, so the two must not share
//! a bug.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::raster::{IdBuffer, NO_TRIANGLE, ScreenTriangle, rasterize};
use super::render::RayMap;
use super::site::Site;
use crate::model::Camera;

/// Near clipping distance (m).
const NEAR_M: f64 = 0.1;

/// The pinhole lookup raster of one view (camera-frame `(x/z, y/z)` → buffer pixel).
pub struct Lookup {
    buffer: IdBuffer,
    origin: [f64; 2],
    scale: f64,
}

/// The site's mesh vertices in `camera`'s frame, and their lookup raster: what every
/// exact ray cast through that camera needs.
pub fn view_of_mesh(site: &Site, camera: &Camera, map: &RayMap) -> (Vec<Vector3<f64>>, Lookup) {
    let pose = &camera.camera_from_world;
    let cam: Vec<Vector3<f64>> = site
        .mesh
        .positions
        .par_iter()
        .map(|p| pose.transform_point(p))
        .collect();
    let lookup = build_lookup(site, &cam, map, camera.focal_px());
    (cam, lookup)
}

/// Projects and rasterizes the mesh for one view.
fn build_lookup(site: &Site, cam: &[Vector3<f64>], map: &RayMap, focal: f64) -> Lookup {
    let margin = 3.0 / focal;
    let origin = [map.bounds[0] - margin, map.bounds[1] - margin];
    let width = ((map.bounds[2] + margin - origin[0]) * focal).ceil() as usize + 1;
    let height = ((map.bounds[3] + margin - origin[1]) * focal).ceil() as usize + 1;
    let to_screen = |p: &Vector3<f64>| {
        [
            (p.x / p.z - origin[0]) * focal,
            (p.y / p.z - origin[1]) * focal,
        ]
    };
    let triangles: Vec<ScreenTriangle> = site
        .mesh
        .triangles
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, tri)| {
            let corners = tri.map(|i| cam[i as usize]);
            clip_near(&corners)
                .into_iter()
                .map(move |poly| ScreenTriangle {
                    xy: poly.map(|p| to_screen(&p)),
                    near: poly.map(|p| 1.0 / p.z),
                    id: t as u32,
                })
        })
        .collect();
    Lookup {
        buffer: rasterize(&triangles, width, height),
        origin,
        scale: focal,
    }
}

/// Clips a camera-frame triangle against `z ≥ NEAR_M`, returning 0–2 triangles.
fn clip_near(corners: &[Vector3<f64>; 3]) -> Vec<[Vector3<f64>; 3]> {
    let inside = corners.map(|p| p.z >= NEAR_M);
    if inside.iter().all(|&i| i) {
        return vec![*corners];
    }
    if !inside.iter().any(|&i| i) {
        return Vec::new();
    }
    let mut poly = Vec::with_capacity(4);
    for k in 0..3 {
        let (a, b) = (corners[k], corners[(k + 1) % 3]);
        if inside[k] {
            poly.push(a);
        }
        if inside[k] != inside[(k + 1) % 3] {
            let t = (NEAR_M - a.z) / (b.z - a.z);
            poly.push(a + (b - a) * t);
        }
    }
    (1..poly.len() - 1)
        .map(|k| [poly[0], poly[k], poly[k + 1]])
        .collect()
}

/// The nearest exact ray hit among the triangles around the ray's lookup cell:
/// `(triangle, [u, v] barycentric of corners 1 and 2, depth z)`.
///
/// The 3 × 3 neighbourhood is tried first, then 5 × 5. Triangles thinner than a buffer
/// pixel (faces seen almost edge-on) may cover no cell centre at all; when the ray misses
/// every candidate, it walks from the candidate it missed by the least across the edge it
/// lies beyond, through the mesh adjacency, for a few steps.
pub fn hit(
    site: &Site,
    cam: &[Vector3<f64>],
    lookup: &Lookup,
    ray: &Vector3<f64>,
) -> Option<(usize, [f64; 2], f64)> {
    let bx = (ray.x - lookup.origin[0]) * lookup.scale;
    let by = (ray.y - lookup.origin[1]) * lookup.scale;
    let (ci, cj) = (bx.floor() as i64, by.floor() as i64);
    let mut seen = [NO_TRIANGLE; 25];
    let mut count = 0;
    let mut best: Option<(usize, [f64; 2], f64)> = None;
    let mut closest_miss: Option<(u32, f64)> = None;
    for reach in [1i64, 2] {
        for dj in -reach..=reach {
            for di in -reach..=reach {
                let id = lookup.buffer.id_at(ci + di, cj + dj);
                if id == NO_TRIANGLE || seen[..count].contains(&id) {
                    continue;
                }
                seen[count] = id;
                count += 1;
                match intersect_triangle(site, cam, id, ray) {
                    Ok((t, u, v)) => {
                        if best.is_none_or(|(_, _, z)| t < z) {
                            best = Some((id as usize, [u, v], t));
                        }
                    }
                    Err(miss) => {
                        if closest_miss.is_none_or(|(_, m)| miss < m) {
                            closest_miss = Some((id, miss));
                        }
                    }
                }
            }
        }
        if best.is_some() || count == 0 {
            return best;
        }
    }
    let (mut id, _) = closest_miss?;
    for _ in 0..16 {
        let [w, u, v] = barycentric(site, cam, id, ray)?;
        let edge = if w <= u && w <= v {
            0
        } else if u <= v {
            1
        } else {
            2
        };
        id = site.adjacency[id as usize][edge];
        if id == NO_TRIANGLE {
            return None;
        }
        if let Ok((t, u, v)) = intersect_triangle(site, cam, id, ray) {
            return Some((id as usize, [u, v], t));
        }
    }
    None
}

/// Barycentric coordinates `[w_a, w_b, w_c]` of the ray's crossing of triangle `id`'s plane.
fn barycentric(site: &Site, cam: &[Vector3<f64>], id: u32, ray: &Vector3<f64>) -> Option<[f64; 3]> {
    let [a, b, c] = site.mesh.triangles[id as usize].map(|i| cam[i as usize]);
    let e1 = b - a;
    let e2 = c - a;
    let pvec = ray.cross(&e2);
    let det = e1.dot(&pvec);
    if det.abs() < 1e-18 {
        return None;
    }
    let u = (-a).dot(&pvec) / det;
    let v = ray.dot(&(-a).cross(&e1)) / det;
    Some([1.0 - u - v, u, v])
}

/// The ray's hit on triangle `id`, or by how much (in barycentric units) it misses.
fn intersect_triangle(
    site: &Site,
    cam: &[Vector3<f64>],
    id: u32,
    ray: &Vector3<f64>,
) -> Result<(f64, f64, f64), f64> {
    let [a, b, c] = site.mesh.triangles[id as usize].map(|i| cam[i as usize]);
    intersect(ray, &a, &b, &c).ok_or_else(|| {
        barycentric(site, cam, id, ray).map_or(f64::INFINITY, |w| {
            -w.iter().copied().fold(f64::INFINITY, f64::min)
        })
    })
}

/// Möller–Trumbore ray/triangle intersection from the camera centre along `dir`
/// (`dir.z = 1`, so the returned `t` is the depth `z`).
fn intersect(
    dir: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> Option<(f64, f64, f64)> {
    // Barycentric slack: closes hairline cracks where two surfaces meet along a curve
    // (0.1 mm on a 10 cm triangle), far below a pixel.
    const EPS: f64 = 1e-3;
    let e1 = b - a;
    let e2 = c - a;
    let pvec = dir.cross(&e2);
    let det = e1.dot(&pvec);
    if det.abs() < 1e-18 {
        return None;
    }
    let inv = 1.0 / det;
    let tvec = -a;
    let u = tvec.dot(&pvec) * inv;
    if !(-EPS..=1.0 + EPS).contains(&u) {
        return None;
    }
    let qvec = tvec.cross(&e1);
    let v = dir.dot(&qvec) * inv;
    if v < -EPS || u + v > 1.0 + EPS {
        return None;
    }
    let t = e2.dot(&qvec) * inv;
    (t > NEAR_M).then_some((t, u, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_a_triangle_at_the_right_depth_and_barycentrics() {
        let a = Vector3::new(-1.0, -1.0, 5.0);
        let b = Vector3::new(3.0, -1.0, 5.0);
        let c = Vector3::new(-1.0, 3.0, 5.0);
        let (t, u, v) = intersect(&Vector3::new(0.0, 0.0, 1.0), &a, &b, &c).unwrap();
        assert!((t - 5.0).abs() < 1e-12);
        // (0, 0, 5) = a + u (b − a) + v (c − a) with b − a = (4, 0, 0), c − a = (0, 4, 0).
        assert!((u - 0.25).abs() < 1e-12 && (v - 0.25).abs() < 1e-12);
        assert!(intersect(&Vector3::new(0.5, 0.5, 1.0), &a, &b, &c).is_none());
    }

    #[test]
    fn near_clipping_keeps_the_part_in_front() {
        let tri = [
            Vector3::new(0.0, 0.0, -1.0),
            Vector3::new(1.0, 0.0, 1.0),
            Vector3::new(0.0, 1.0, 1.0),
        ];
        let parts = clip_near(&tri);
        assert_eq!(parts.len(), 2);
        assert!(parts.iter().flatten().all(|p| p.z >= NEAR_M - 1e-12));
    }
}
