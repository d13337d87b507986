//! Parametric walls with two rows of merlons and exact ground truth, for the damage tests
//! and the `damage` benchmark (the full demo scene lives in `crate::demo`).
//!
//! A merlon is a sheared prism: along-wall coordinate `a ∈ [−L/2, L/2]`, across
//! `b ∈ [−D/2, D/2]`, height `h ∈ [0, H(a)]` with `H(a) = H_s + H_c·√(1 − (2a/L)²)` (a flat
//! top when `H_c = 0`, a rounded top otherwise). It is placed tangent to the wall's centre
//! line, which is a horizontal circular arc of radius `R` rising with `slope` (metres per
//! metre of arc), at `C + a·T + b·N + (h + slope·a)·Z`. Shearing preserves volume, so
//! `V = D·(L·H_s + π·L·H_c / 4)` and, by symmetry in `a` and `b`, the centroid is `C + h̄·Z`
//! with `h̄ = ∫H²/2 da / ∫H da`.

use std::collections::HashMap;

use nalgebra::Vector3;

use crate::model::Mesh;

/// Dimensions of one merlon shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MerlonShape {
    /// Length along the wall, metres.
    pub length_m: f64,
    /// Thickness across the wall, metres.
    pub depth_m: f64,
    /// Height of the vertical sides, metres.
    pub side_height_m: f64,
    /// Height of the rounded top above the sides (0 = flat top), metres.
    pub cap_height_m: f64,
}

impl MerlonShape {
    /// Top height at along-wall offset `a`.
    pub fn top(&self, a: f64) -> f64 {
        let r = (2.0 * a / self.length_m).clamp(-1.0, 1.0);
        self.side_height_m + self.cap_height_m * (1.0 - r * r).max(0.0).sqrt()
    }

    /// Analytic volume `D·(L·H_s + π·L·H_c/4)`.
    pub fn volume_m3(&self) -> f64 {
        let (l, d) = (self.length_m, self.depth_m);
        d * (l * self.side_height_m + std::f64::consts::PI * l * self.cap_height_m / 4.0)
    }

    /// Analytic centroid height `∫H²/2 da / ∫H da`, with
    /// `∫H² da = L·H_s² + π·L·H_s·H_c/2 + 2·L·H_c²/3`.
    pub fn centroid_height_m(&self) -> f64 {
        let (l, hs, hc) = (self.length_m, self.side_height_m, self.cap_height_m);
        let pi = std::f64::consts::PI;
        let h2 = l * hs * hs + pi * l * hs * hc / 2.0 + 2.0 * l * hc * hc / 3.0;
        let h1 = l * hs + pi * l * hc / 4.0;
        0.5 * h2 / h1
    }

    /// The same shape with every height scaled by `k` (volume × k).
    pub fn scaled_height(&self, k: f64) -> Self {
        Self {
            side_height_m: self.side_height_m * k,
            cap_height_m: self.cap_height_m * k,
            ..*self
        }
    }
}

/// Triangle counts per merlon face direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tessellation {
    /// Segments along the length.
    pub along: u32,
    /// Segments across the depth.
    pub across: u32,
    /// Segments up the height.
    pub up: u32,
}

/// A merlon surface in its local frame `(a, b, h)`: welded vertices, outward
/// counter-clockwise triangles, with or without the bottom face.
pub fn merlon_surface(
    shape: &MerlonShape,
    tess: &Tessellation,
    with_bottom: bool,
) -> (Vec<Vector3<f64>>, Vec<[u32; 3]>) {
    let (n, k, m) = (tess.along.max(1), tess.across.max(1), tess.up.max(1));
    let mut index: HashMap<(u32, u32, u32), u32> = HashMap::new();
    let mut positions = Vec::new();
    let mut vertex = |i: u32, j: u32, l: u32| -> u32 {
        *index.entry((i, j, l)).or_insert_with(|| {
            let a = -0.5 * shape.length_m + shape.length_m * f64::from(i) / f64::from(n);
            let b = -0.5 * shape.depth_m + shape.depth_m * f64::from(j) / f64::from(k);
            let h = shape.top(a) * f64::from(l) / f64::from(m);
            positions.push(Vector3::new(a, b, h));
            (positions.len() - 1) as u32
        })
    };
    let mut triangles = Vec::new();
    let mut quad = |q: [u32; 4]| {
        triangles.push([q[0], q[1], q[2]]);
        triangles.push([q[0], q[2], q[3]]);
    };
    for i in 0..n {
        for l in 0..m {
            // Front (b = −D/2, outward −b): counter-clockwise in (a, h).
            quad([
                vertex(i, 0, l),
                vertex(i + 1, 0, l),
                vertex(i + 1, 0, l + 1),
                vertex(i, 0, l + 1),
            ]);
            // Back (b = +D/2, outward +b): reversed.
            quad([
                vertex(i, k, l),
                vertex(i, k, l + 1),
                vertex(i + 1, k, l + 1),
                vertex(i + 1, k, l),
            ]);
        }
    }
    for j in 0..k {
        for l in 0..m {
            // End a = −L/2 (outward −a): counter-clockwise in (−b, h).
            quad([
                vertex(0, j + 1, l),
                vertex(0, j, l),
                vertex(0, j, l + 1),
                vertex(0, j + 1, l + 1),
            ]);
            // End a = +L/2 (outward +a).
            quad([
                vertex(n, j, l),
                vertex(n, j + 1, l),
                vertex(n, j + 1, l + 1),
                vertex(n, j, l + 1),
            ]);
        }
    }
    for i in 0..n {
        for j in 0..k {
            quad([
                vertex(i, j, m),
                vertex(i + 1, j, m),
                vertex(i + 1, j + 1, m),
                vertex(i, j + 1, m),
            ]);
            if with_bottom {
                quad([
                    vertex(i, j, 0),
                    vertex(i, j + 1, 0),
                    vertex(i + 1, j + 1, 0),
                    vertex(i + 1, j, 0),
                ]);
            }
        }
    }
    (positions, triangles)
}

/// Damage applied to one merlon slot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SlotState {
    /// Undamaged.
    Intact,
    /// Heights scaled by the factor (eroded top): volume fraction = factor.
    Eroded(f64),
    /// Not built at all.
    Missing,
}

/// Layout of a synthetic wall.
#[derive(Clone, Debug, PartialEq)]
pub struct WallParams {
    /// Number of slots per row.
    pub slots: usize,
    /// Arc length between slot centres, metres.
    pub spacing_m: f64,
    /// Horizontal radius of the centre line (`f64::INFINITY` = straight), metres.
    pub radius_m: f64,
    /// Rise per metre of arc.
    pub slope: f64,
    /// Distance between the two rows' centre lines, metres.
    pub row_distance_m: f64,
    /// Shape of row 0 (left, +N side) and row 1 (right).
    pub shapes: [MerlonShape; 2],
    /// Merlon tessellation.
    pub tessellation: Tessellation,
    /// Cells of the wall-top grid per metre.
    pub wall_cells_per_m: f64,
    /// `(row, slot, state)` for every slot that is not intact.
    pub states: Vec<(usize, usize, SlotState)>,
    /// World offset added to everything (e.g. UTM-sized coordinates).
    pub offset: Vector3<f64>,
}

/// Ground truth of one slot.
#[derive(Clone, Debug, PartialEq)]
pub struct SlotTruth {
    /// Row (0 left, 1 right).
    pub row: usize,
    /// Slot index along the wall.
    pub slot: usize,
    /// Mesh instance id (0 when missing).
    pub instance: u32,
    /// Built state.
    pub state: SlotState,
    /// Intact volume of the slot's shape, m³.
    pub intact_volume_m3: f64,
    /// Built volume, m³ (0 when missing).
    pub volume_m3: f64,
    /// Centroid of the built merlon, or of the intact one for a missing slot.
    pub centroid: Vector3<f64>,
}

/// A wall mesh (wall top labelled 0, merlons labelled by instance) with ground truth.
#[derive(Clone, Debug, PartialEq)]
pub struct SyntheticWall {
    /// The mesh; `triangle_instance` is set, `triangle_class` is empty.
    pub mesh: Mesh,
    /// One entry per slot, row-major.
    pub truth: Vec<SlotTruth>,
}

/// Centre-line point, tangent and left normal at arc length `t`.
fn centre_line(p: &WallParams, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let z = p.slope * t;
    if !p.radius_m.is_finite() || p.radius_m > 1e9 {
        return (Vector3::new(t, 0.0, z), Vector3::x(), Vector3::y());
    }
    let r = p.radius_m;
    let phi = t / r;
    (
        Vector3::new(r * phi.sin(), r * (1.0 - phi.cos()), z),
        Vector3::new(phi.cos(), phi.sin(), 0.0),
        Vector3::new(-phi.sin(), phi.cos(), 0.0),
    )
}

/// Builds the wall (see the module docs).
pub fn merlon_wall(p: &WallParams) -> SyntheticWall {
    let mut world: Vec<Vector3<f64>> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut labels: Vec<u32> = Vec::new();
    let half_span = 0.5 * p.spacing_m * p.slots as f64;
    let outer = 0.5 * p.row_distance_m + 0.5 * p.shapes[0].depth_m.max(p.shapes[1].depth_m) + 0.2;
    let nt = ((2.0 * half_span * p.wall_cells_per_m).ceil() as u32).max(1);
    let nc = ((2.0 * outer * p.wall_cells_per_m).ceil() as u32).max(1);
    for i in 0..=nt {
        let t = -half_span + 2.0 * half_span * f64::from(i) / f64::from(nt);
        let (c, _, normal) = centre_line(p, t);
        for j in 0..=nc {
            let b = -outer + 2.0 * outer * f64::from(j) / f64::from(nc);
            world.push(c + normal * b - Vector3::z() * 0.002);
        }
    }
    let row = nc + 1;
    for i in 0..nt {
        for j in 0..nc {
            let v = i * row + j;
            triangles.push([v, v + row, v + row + 1]);
            triangles.push([v, v + row + 1, v + 1]);
            labels.extend([0, 0]);
        }
    }
    let mut truth = Vec::new();
    let mut next_instance = 1;
    for r in 0..2 {
        for s in 0..p.slots {
            let state = p
                .states
                .iter()
                .find(|(rr, ss, _)| *rr == r && *ss == s)
                .map_or(SlotState::Intact, |x| x.2);
            let t = (s as f64 - 0.5 * (p.slots as f64 - 1.0)) * p.spacing_m;
            let (c, tangent, normal) = centre_line(p, t);
            let side = if r == 0 { 1.0 } else { -1.0 };
            let centre = c + normal * (side * 0.5 * p.row_distance_m);
            let intact = p.shapes[r];
            let built = match state {
                SlotState::Eroded(k) => intact.scaled_height(k),
                _ => intact,
            };
            let instance = if state == SlotState::Missing {
                0
            } else {
                next_instance
            };
            if state != SlotState::Missing {
                next_instance += 1;
                let (local, tris) = merlon_surface(&built, &p.tessellation, false);
                let base = world.len() as u32;
                world.extend(local.iter().map(|l| {
                    centre + tangent * l.x + normal * l.y + Vector3::z() * (l.z + p.slope * l.x)
                }));
                triangles.extend(tris.iter().map(|t| t.map(|v| v + base)));
                labels.extend(std::iter::repeat_n(instance, tris.len()));
            }
            let shown = if state == SlotState::Missing {
                intact
            } else {
                built
            };
            truth.push(SlotTruth {
                row: r,
                slot: s,
                instance,
                state,
                intact_volume_m3: intact.volume_m3(),
                volume_m3: if state == SlotState::Missing {
                    0.0
                } else {
                    built.volume_m3()
                },
                centroid: centre + Vector3::z() * shown.centroid_height_m() + p.offset,
            });
        }
    }
    let origin = p.offset;
    let mesh = Mesh {
        origin,
        positions: world
            .iter()
            .map(|w| [w.x as f32, w.y as f32, w.z as f32])
            .collect(),
        triangles,
        triangle_instance: labels,
        ..Mesh::default()
    };
    SyntheticWall { mesh, truth }
}

impl SyntheticWall {
    /// The same wall (mesh and truth) turned by `rotation` about the world origin and scaled
    /// by `scale`: e.g. a +y-up export in centimetres. Volumes scale by `scale³`.
    pub fn transformed(&self, rotation: &nalgebra::Rotation3<f64>, scale: f64) -> Self {
        let world: Vec<Vector3<f64>> = (0..self.mesh.positions.len())
            .map(|i| rotation * self.mesh.world_position(i) * scale)
            .collect();
        let origin = rotation * self.mesh.origin * scale;
        let mesh = Mesh {
            origin,
            positions: world
                .iter()
                .map(|w| {
                    let l = w - origin;
                    [l.x as f32, l.y as f32, l.z as f32]
                })
                .collect(),
            ..self.mesh.clone()
        };
        let volume = scale.powi(3);
        let truth = self
            .truth
            .iter()
            .map(|t| SlotTruth {
                centroid: rotation * t.centroid * scale,
                intact_volume_m3: t.intact_volume_m3 * volume,
                volume_m3: t.volume_m3 * volume,
                ..t.clone()
            })
            .collect();
        Self { mesh, truth }
    }

    /// A point cloud sampled uniformly over the mesh's surface, `per_unit2` points per square
    /// scene unit (seeded), with each point's instance from its triangle and no colours or
    /// normals: what a labelled scan or SfM cloud of the wall looks like to the damage code.
    pub fn sampled_cloud(&self, per_unit2: f64, seed: u64) -> crate::model::PointCloud {
        let mut rng = crate::util::rng::SplitMix64::new(seed);
        let mut world: Vec<[f64; 3]> = Vec::new();
        let mut instance = Vec::new();
        for (t, &label) in self.mesh.triangle_instance.iter().enumerate() {
            let [a, b, c] = self.mesh.triangle_world(t);
            let area = 0.5 * (b - a).cross(&(c - a)).norm();
            let expected = area * per_unit2;
            let mut count = expected.floor() as usize;
            if rng.next_f64() < expected - expected.floor() {
                count += 1;
            }
            for _ in 0..count {
                let (mut u, mut v) = (rng.next_f64(), rng.next_f64());
                if u + v > 1.0 {
                    (u, v) = (1.0 - u, 1.0 - v);
                }
                let p = a + (b - a) * u + (c - a) * v;
                world.push([p.x, p.y, p.z]);
                instance.push(label);
            }
        }
        let mut cloud = crate::model::PointCloud::from_world_positions(&world);
        cloud.labels.instance = instance;
        cloud
    }
}
