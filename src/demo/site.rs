//! The assembled site: layout, terrain, merlons, bridge, patches and the one mesh that
//! every output is derived from.

use nalgebra::Vector3;

use super::arch::Bridge;
use super::materials::MaterialContext;
use super::merlons::{Merlon, build_merlons, plan_merlons};
use super::params::{Contrast, Layout};
use super::patches::{Patch, PatchIndex, SurfaceLabel, label_at, plan_patches};
use super::surface::{SceneMesh, Structure};
use super::wall::{Terrain, WallFrame, build_ground, build_wall};

/// Everything geometric about the demo scene.
pub struct Site {
    /// Dimensions.
    pub layout: Layout,
    /// Wall frame.
    pub frame: WallFrame,
    /// Ground height field.
    pub terrain: Terrain,
    /// All merlon slots, ordered by object id (`merlons[id − 1]`).
    pub merlons: Vec<Merlon>,
    /// The vaulted bridge.
    pub bridge: Bridge,
    /// Anomaly patches in priority order.
    pub patches: Vec<Patch>,
    /// Patches by structure.
    pub patch_index: PatchIndex,
    /// The triangles.
    pub mesh: SceneMesh,
    /// Per triangle, the triangles across its edges `(b, c)`, `(c, a)`, `(a, b)`
    /// (`u32::MAX` where there is none).
    pub adjacency: Vec<[u32; 3]>,
    /// Area-weighted vertex normals of the terrain (zero elsewhere), for smooth shading.
    pub ground_normals: Vec<Vector3<f64>>,
    /// Scene seed.
    pub seed: u64,
    /// How far the anomaly colours stand out (set after [`Site::build`]).
    pub contrast: Contrast,
}

impl Site {
    /// Builds the site for `seed`.
    pub fn build(seed: u64) -> Self {
        let layout = Layout::standard();
        let frame = WallFrame::new(&layout);
        let terrain = Terrain::new(&layout, seed);
        let merlons = plan_merlons(&layout, seed);
        let bridge = Bridge::new(&layout, &terrain);
        let mut mesh = SceneMesh::default();
        let covered = |p: Vector3<f64>| {
            merlons
                .iter()
                .any(|m| m.is_present() && m.covers(&p, &layout))
        };
        build_wall(&mut mesh, &layout, &covered);
        build_merlons(&mut mesh, &merlons);
        bridge.build(&mut mesh, layout.wall_step);
        build_ground(&mut mesh, &layout, &terrain, &|p| bridge.covers(&p));
        // Faces entirely below the ground are never seen.
        for t in 0..mesh.triangles.len() {
            let info = mesh.info[t];
            if matches!(info.structure, Structure::Wall | Structure::Bridge) {
                let highest = mesh
                    .corners(t)
                    .iter()
                    .map(|c| c.z - terrain.height_at(c))
                    .fold(f64::MIN, f64::max);
                if highest < -0.01 {
                    mesh.info[t].sampled = false;
                }
            }
        }
        let patches = plan_patches(&layout, &merlons, &bridge, seed);
        let mut ground_normals = vec![Vector3::zeros(); mesh.positions.len()];
        for (t, tri) in mesh.triangles.iter().enumerate() {
            if mesh.info[t].structure == Structure::Ground {
                let [a, b, c] = mesh.corners(t);
                let weighted = (b - a).cross(&(c - a));
                for &v in tri {
                    ground_normals[v as usize] += weighted;
                }
            }
        }
        for n in &mut ground_normals {
            *n = n.try_normalize(0.0).unwrap_or_default();
        }
        let adjacency = adjacency(&mesh);
        Self {
            adjacency,
            layout,
            frame,
            terrain,
            merlons,
            bridge,
            patch_index: PatchIndex::new(&patches),
            patches,
            mesh,
            ground_normals,
            seed,
            contrast: Contrast::Normal,
        }
    }

    /// The shading normal at barycentric `(u, v)` of triangle `t`: interpolated vertex
    /// normals on the terrain (its coarse far cells would show facets), the face normal
    /// elsewhere.
    pub fn shading_normal(&self, t: usize, bary: [f64; 2]) -> Vector3<f64> {
        if self.mesh.info[t].structure != Structure::Ground {
            return self.mesh.normal(t);
        }
        let [a, b, c] = self.mesh.triangles[t].map(|i| self.ground_normals[i as usize]);
        let n = a * (1.0 - bary[0] - bary[1]) + b * bary[0] + c * bary[1];
        n.try_normalize(0.0).unwrap_or_else(|| self.mesh.normal(t))
    }

    /// The merlon with object id `id`.
    pub fn merlon(&self, id: u32) -> Option<&Merlon> {
        self.merlons.get(id.checked_sub(1)? as usize)
    }

    /// The label of a point `p` on triangle `t`.
    pub fn label(&self, t: usize, p: &Vector3<f64>) -> SurfaceLabel {
        label_at(
            &self.patches,
            &self.patch_index,
            self.mesh.info[t].structure,
            p,
        )
    }

    /// Whether a point on triangle `t` is hidden inside another solid (below the ground,
    /// the sunk foot of a merlon, ground under the wall or a pier) and so gets no cloud
    /// points.
    pub fn hidden(&self, t: usize, p: &Vector3<f64>) -> bool {
        match self.mesh.info[t].structure {
            Structure::Merlon(id) => self
                .merlon(id)
                .is_some_and(|m| m.placement.to_local(p).z < 0.0),
            Structure::Wall | Structure::Bridge => p.z < self.terrain.height_at(p) - 0.005,
            Structure::Ground => {
                let [s, u, _] = self.frame.local(p);
                let under_wall =
                    s > 0.0 && s < self.layout.length() && u.abs() < 0.5 * self.layout.wall_width;
                under_wall || self.bridge.covers(p)
            }
        }
    }

    /// The material evaluator of this site.
    pub fn materials(&self) -> MaterialContext<'_> {
        MaterialContext::new(
            &self.layout,
            &self.merlons,
            &self.bridge,
            &self.patches,
            self.seed,
            self.contrast,
        )
    }
}

/// Edge adjacency of a mesh (see [`Site::adjacency`]). Vertices at the same position
/// count as one, so faces built separately but meeting along a common edge (a wall face
/// and the parapet top) are neighbours too.
fn adjacency(mesh: &SceneMesh) -> Vec<[u32; 3]> {
    use std::collections::HashMap;
    let mut canonical: HashMap<[u64; 3], u32> = HashMap::new();
    let ids: Vec<u32> = mesh
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            *canonical
                .entry([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
                .or_insert(i as u32)
        })
        .collect();
    let mut by_edge: HashMap<(u32, u32), u32> = HashMap::new();
    let tri_ids = |tri: &[u32; 3]| tri.map(|v| ids[v as usize]);
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let c = tri_ids(tri);
        for e in 0..3 {
            by_edge.insert((c[e], c[(e + 1) % 3]), t as u32);
        }
    }
    mesh.triangles
        .iter()
        .map(|tri| {
            let [a, b, c] = tri_ids(tri);
            [(c, b), (a, c), (b, a)].map(|edge| by_edge.get(&edge).copied().unwrap_or(u32::MAX))
        })
        .collect()
}
