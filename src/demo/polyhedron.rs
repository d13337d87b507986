//! Convex polyhedra: prisms, clipping by half-spaces and exact volumes.
//!
//! Merlons are convex (a box, or a box under a half-round top approximated by a regular
//! polygon), and erosion removes material with cutting planes, so every merlon solid is a
//! convex polyhedron. Clipping keeps `n·x ≤ offset`: each face is clipped
//! Sutherland–Hodgman style and the cut is closed by one new convex cap face whose
//! vertices are the edge/plane intersections sorted by angle around the plane normal.
//! Intersections are computed once per undirected edge, so neighbouring faces share the
//! exact same vertex and the result stays watertight.
//!
//! The volume is the divergence theorem on the closed surface: with faces fanned into
//! triangles `(a, b, c)` oriented counter-clockwise from outside and any reference point
//! `r`, `V = Σ (a−r)·((b−r)×(c−r)) / 6` (the signed volumes of the tetrahedra
//! `r a b c`); the centroid is the volume-weighted mean of the tetrahedra centroids.

use std::collections::HashMap;

use nalgebra::Vector3;

/// What a face of a merlon solid is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolyFaceKind {
    /// Laid outer surface.
    Side,
    /// The bedding face resting on the parapet (hidden).
    Bottom,
    /// A surface left by an erosion cut.
    Cut,
}

/// One planar convex face, vertices counter-clockwise seen from outside.
#[derive(Clone, Debug, PartialEq)]
pub struct PolyFace {
    /// Indices into [`Polyhedron::vertices`].
    pub vertices: Vec<usize>,
    /// What the face is.
    pub kind: PolyFaceKind,
}

/// A closed convex polyhedron.
#[derive(Clone, Debug, PartialEq)]
pub struct Polyhedron {
    /// Corner positions.
    pub vertices: Vec<Vector3<f64>>,
    /// Faces.
    pub faces: Vec<PolyFace>,
}

impl Polyhedron {
    /// Extrudes the convex polygon `profile` (points `(x, z)`, either winding) along y from
    /// `y0` to `y1`. Edge `i` (from point `i` to `i + 1`) becomes a face of `edge_kinds[i]`.
    pub fn prism(profile: &[[f64; 2]], edge_kinds: &[PolyFaceKind], y0: f64, y1: f64) -> Self {
        let n = profile.len();
        let mut vertices = Vec::with_capacity(2 * n);
        for &y in &[y0, y1] {
            vertices.extend(profile.iter().map(|p| Vector3::new(p[0], y, p[1])));
        }
        let mut faces = vec![
            PolyFace {
                vertices: (0..n).collect(),
                kind: PolyFaceKind::Side,
            },
            PolyFace {
                vertices: (n..2 * n).collect(),
                kind: PolyFaceKind::Side,
            },
        ];
        for (i, &kind) in edge_kinds.iter().enumerate().take(n) {
            let j = (i + 1) % n;
            faces.push(PolyFace {
                vertices: vec![i, j, n + j, n + i],
                kind,
            });
        }
        let mut solid = Self { vertices, faces };
        solid.orient_outwards();
        solid
    }

    /// Reverses faces whose normal points towards the vertex mean (valid for convex solids).
    fn orient_outwards(&mut self) {
        let mean = self.vertex_mean();
        for face in &mut self.faces {
            let normal = newell_normal(&self.vertices, &face.vertices);
            let centre = face_centre(&self.vertices, &face.vertices);
            if normal.dot(&(centre - mean)) < 0.0 {
                face.vertices.reverse();
            }
        }
    }

    /// Mean of the corner positions (inside a convex solid).
    pub fn vertex_mean(&self) -> Vector3<f64> {
        self.vertices.iter().sum::<Vector3<f64>>() / self.vertices.len().max(1) as f64
    }

    /// Fan triangles of all faces, counter-clockwise from outside, with each face's kind.
    pub fn triangles(&self) -> Vec<([usize; 3], PolyFaceKind)> {
        self.faces
            .iter()
            .flat_map(|f| {
                (1..f.vertices.len().saturating_sub(1))
                    .map(move |k| ([f.vertices[0], f.vertices[k], f.vertices[k + 1]], f.kind))
            })
            .collect()
    }

    /// Volume and centroid by the divergence theorem.
    pub fn volume_and_centroid(&self) -> (f64, Vector3<f64>) {
        let r = self.vertex_mean();
        let mut volume = 0.0;
        let mut moment = Vector3::zeros();
        for ([a, b, c], _) in self.triangles() {
            let (a, b, c) = (
                self.vertices[a] - r,
                self.vertices[b] - r,
                self.vertices[c] - r,
            );
            let v = a.dot(&b.cross(&c)) / 6.0;
            volume += v;
            moment += v * (a + b + c) / 4.0;
        }
        let centroid = if volume.abs() > 0.0 {
            r + moment / volume
        } else {
            r
        };
        (volume, centroid)
    }

    /// Volume by the divergence theorem.
    pub fn volume(&self) -> f64 {
        self.volume_and_centroid().0
    }

    /// The part with `normal·x ≤ offset`, closed by a [`PolyFaceKind::Cut`] face.
    pub fn clip(&self, normal: &Vector3<f64>, offset: f64) -> Self {
        let dist: Vec<f64> = self
            .vertices
            .iter()
            .map(|v| normal.dot(v) - offset)
            .collect();
        let mut vertices = Vec::new();
        let mut kept = vec![usize::MAX; self.vertices.len()];
        for (i, v) in self.vertices.iter().enumerate() {
            if dist[i] <= 0.0 {
                kept[i] = vertices.len();
                vertices.push(*v);
            }
        }
        let mut crossings: HashMap<(usize, usize), usize> = HashMap::new();
        let mut cap = Vec::new();
        let mut faces = Vec::new();
        for face in &self.faces {
            let mut poly = Vec::new();
            let n = face.vertices.len();
            for k in 0..n {
                let (i, j) = (face.vertices[k], face.vertices[(k + 1) % n]);
                if dist[i] <= 0.0 {
                    poly.push(kept[i]);
                }
                if (dist[i] <= 0.0) != (dist[j] <= 0.0) {
                    let key = (i.min(j), i.max(j));
                    let index = *crossings.entry(key).or_insert_with(|| {
                        let (a, b) = key;
                        let t = dist[a] / (dist[a] - dist[b]);
                        vertices.push(self.vertices[a] + t * (self.vertices[b] - self.vertices[a]));
                        cap.push(vertices.len() - 1);
                        vertices.len() - 1
                    });
                    poly.push(index);
                }
            }
            if poly.len() >= 3 {
                faces.push(PolyFace {
                    vertices: poly,
                    kind: face.kind,
                });
            }
        }
        if cap.len() >= 3 {
            sort_around(&vertices, &mut cap, normal);
            faces.push(PolyFace {
                vertices: cap,
                kind: PolyFaceKind::Cut,
            });
        }
        Self { vertices, faces }
    }

    /// Clips with planes of direction `normal`, choosing the offset by bisection so the
    /// remaining volume equals `target_volume` (to ~1e-12 relative).
    pub fn clip_to_volume(&self, normal: &Vector3<f64>, target_volume: f64) -> Self {
        let proj: Vec<f64> = self.vertices.iter().map(|v| normal.dot(v)).collect();
        let mut lo = proj.iter().copied().fold(f64::INFINITY, f64::min);
        let mut hi = proj.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if self.clip(normal, mid).volume() < target_volume {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        self.clip(normal, 0.5 * (lo + hi))
    }
}

/// Newell's polygon normal (length = twice the area).
fn newell_normal(vertices: &[Vector3<f64>], face: &[usize]) -> Vector3<f64> {
    let mut n = Vector3::zeros();
    for k in 0..face.len() {
        let a = vertices[face[k]];
        let b = vertices[face[(k + 1) % face.len()]];
        n += a.cross(&b);
    }
    n
}

/// Mean of a face's corners.
fn face_centre(vertices: &[Vector3<f64>], face: &[usize]) -> Vector3<f64> {
    face.iter().map(|&i| vertices[i]).sum::<Vector3<f64>>() / face.len() as f64
}

/// Orders the points of a convex planar polygon counter-clockwise around `normal`.
fn sort_around(vertices: &[Vector3<f64>], ring: &mut [usize], normal: &Vector3<f64>) {
    let centre = face_centre(vertices, ring);
    let (e1, e2) = crate::algo::damage::geometry::perpendicular_basis(normal);
    let angle = |i: usize| {
        let d = vertices[i] - centre;
        d.dot(&e2).atan2(d.dot(&e1))
    };
    ring.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box(w: f64, d: f64, h: f64) -> Polyhedron {
        let profile = [[-w / 2.0, 0.0], [w / 2.0, 0.0], [w / 2.0, h], [-w / 2.0, h]];
        let kinds = [
            PolyFaceKind::Bottom,
            PolyFaceKind::Side,
            PolyFaceKind::Side,
            PolyFaceKind::Side,
        ];
        Polyhedron::prism(&profile, &kinds, -d / 2.0, d / 2.0)
    }

    #[test]
    fn box_volume_and_centroid_are_exact() {
        let solid = unit_box(1.2, 0.44, 0.5);
        let (v, c) = solid.volume_and_centroid();
        assert!((v - 1.2 * 0.44 * 0.5).abs() < 1e-14);
        assert!((c - Vector3::new(0.0, 0.0, 0.25)).norm() < 1e-14);
    }

    #[test]
    fn horizontal_cut_leaves_the_lower_slab() {
        let solid = unit_box(1.0, 0.5, 0.8);
        let cut = solid.clip(&Vector3::z(), 0.3);
        assert!((cut.volume() - 1.0 * 0.5 * 0.3).abs() < 1e-14);
        assert_eq!(cut.faces.len(), 6);
        assert!(cut.faces.iter().any(|f| f.kind == PolyFaceKind::Cut));
    }

    #[test]
    fn plane_through_the_centre_halves_a_box() {
        // Central symmetry of the box maps the kept half onto the removed half.
        let solid = unit_box(0.7, 0.44, 0.6);
        let normal = Vector3::new(0.3, -0.5, 0.81).normalize();
        let cut = solid.clip(&normal, normal.dot(&Vector3::new(0.0, 0.0, 0.3)));
        assert!((cut.volume() - 0.5 * solid.volume()).abs() < 1e-14);
    }

    #[test]
    fn corner_cut_removes_the_right_tetrahedron() {
        // Keeping x + y + z ≤ 2.5 of the unit cube removes the corner simplex at (1, 1, 1)
        // with legs 0.5, whose volume is 0.5³ / 6.
        let profile = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let cube = Polyhedron::prism(&profile, &[PolyFaceKind::Side; 4], 0.0, 1.0);
        let n = Vector3::new(1.0, 1.0, 1.0).normalize();
        let cut = cube.clip(&n, 2.5 / 3f64.sqrt());
        assert!((cut.volume() - (1.0 - 0.125 / 6.0)).abs() < 1e-14);
    }

    #[test]
    fn clip_to_volume_hits_the_target_and_stays_closed() {
        let solid = unit_box(0.7, 0.44, 0.6);
        let target = 0.37 * solid.volume();
        let normal = Vector3::new(0.2, 0.1, 1.0).normalize();
        let cut = solid.clip_to_volume(&normal, target);
        assert!(((cut.volume() - target) / target).abs() < 1e-12);
        // Closed: every directed edge is matched by its reverse exactly once.
        let mut edges = HashMap::new();
        for f in &cut.faces {
            for k in 0..f.vertices.len() {
                let e = (f.vertices[k], f.vertices[(k + 1) % f.vertices.len()]);
                *edges.entry(e).or_insert(0) += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            assert_eq!(count, 1);
            assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}-{b} is open");
        }
    }
}
