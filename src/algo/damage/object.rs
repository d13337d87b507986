//! The geometry of one object (an integrated instance): an open triangle surface or a point
//! set in world coordinates, plus optional caller knowledge (shape class, base plane).

use nalgebra::Vector3;

use super::fragments::{
    ElementSet, Fragment, IntegrationParams, IntegrationResult, integrate_fragments,
};
use super::geometry::Plane;
use crate::model::{Mesh, PointCloud};

/// The measured surface of an object.
#[derive(Clone, Debug, PartialEq)]
pub enum ObjectSurface {
    /// Triangles (usually open: the part of the mesh labelled as the object).
    Mesh {
        /// World vertex positions.
        positions: Vec<Vector3<f64>>,
        /// Vertex indices, counter-clockwise seen from outside.
        triangles: Vec<[u32; 3]>,
    },
    /// Points of a cloud labelled as the object.
    Points(Vec<Vector3<f64>>),
}

/// One object handed to [`super::assess_damage`].
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectGeometry {
    /// Object id (unique, non-zero), e.g. the instance id.
    pub id: u32,
    /// Shape class if the caller knows it (otherwise it is classified automatically).
    pub shape: Option<String>,
    /// The base the object stands on (e.g. the wall top), if known; otherwise fitted.
    pub base_plane: Option<Plane>,
    /// The measured geometry.
    pub surface: ObjectSurface,
}

impl ObjectGeometry {
    /// The object made of some triangles of a mesh (re-indexed; bad indices are skipped).
    pub fn from_mesh_triangles(mesh: &Mesh, id: u32, triangles: &[u32]) -> Self {
        let mut remap = std::collections::HashMap::new();
        let mut positions = Vec::new();
        let mut tris = Vec::with_capacity(triangles.len());
        for &t in triangles {
            let Some(tri) = mesh.triangles.get(t as usize) else {
                continue;
            };
            if tri.iter().any(|&v| v as usize >= mesh.positions.len()) {
                continue;
            }
            tris.push(tri.map(|v| {
                *remap.entry(v).or_insert_with(|| {
                    positions.push(mesh.world_position(v as usize));
                    (positions.len() - 1) as u32
                })
            }));
        }
        Self {
            id,
            shape: None,
            base_plane: None,
            surface: ObjectSurface::Mesh {
                positions,
                triangles: tris,
            },
        }
    }

    /// The object made of some points of a cloud (bad indices are skipped).
    pub fn from_cloud_points(cloud: &PointCloud, id: u32, points: &[u32]) -> Self {
        let positions = points
            .iter()
            .filter(|&&i| (i as usize) < cloud.len())
            .map(|&i| cloud.world_position(i as usize))
            .collect();
        Self {
            id,
            shape: None,
            base_plane: None,
            surface: ObjectSurface::Points(positions),
        }
    }

    /// All measured positions (mesh vertices or points).
    pub fn positions(&self) -> &[Vector3<f64>] {
        match &self.surface {
            ObjectSurface::Mesh { positions, .. } => positions,
            ObjectSurface::Points(points) => points,
        }
    }
}

/// One object per non-zero `triangle_instance` of the mesh (ids = instance ids, ascending).
pub fn objects_from_triangle_labels(mesh: &Mesh) -> Vec<ObjectGeometry> {
    group_by_label(&mesh.triangle_instance)
        .into_iter()
        .map(|(id, tris)| ObjectGeometry::from_mesh_triangles(mesh, id, &tris))
        .collect()
}

/// One object per non-zero point instance of the cloud (ids = instance ids, ascending).
pub fn objects_from_point_labels(cloud: &PointCloud) -> Vec<ObjectGeometry> {
    group_by_label(&cloud.labels.instance)
        .into_iter()
        .map(|(id, pts)| ObjectGeometry::from_cloud_points(cloud, id, &pts))
        .collect()
}

/// Objects from per-point instance ids, with the ids of one object on several photos
/// merged: in the app every accepted mask gets a fresh id, so a merlon outlined on two
/// photos leaves two ids on its points after fusion (one face each, the top mixed). The
/// ids' point sets are integrated like the photos' fragments ([`super::fragments`]: box
/// overlap, containment); an object keeps the smallest id it merged. Returns the objects
/// (ids ascending) and the instance of every point after the merge.
pub fn objects_from_point_instances(
    cloud: &PointCloud,
    instances: &[u32],
) -> (Vec<ObjectGeometry>, Vec<u32>) {
    let groups = group_by_label(instances);
    let fragments: Vec<Fragment> = groups
        .into_iter()
        .enumerate()
        .map(|(view, (instance, elements))| Fragment {
            view,
            instance,
            elements,
        })
        .collect();
    let integration = integrate_fragments(
        &fragments,
        &ElementSet::Points(cloud),
        &IntegrationParams::default(),
    );
    let mut merged_instances = vec![0; instances.len()];
    let mut objects: Vec<ObjectGeometry> = integration
        .objects
        .iter()
        .map(|o| {
            let id = o
                .fragments
                .iter()
                .map(|&f| fragments[f].instance)
                .min()
                .unwrap_or(0);
            for &e in &o.elements {
                if let Some(slot) = merged_instances.get_mut(e as usize) {
                    *slot = id;
                }
            }
            ObjectGeometry::from_cloud_points(cloud, id, &o.elements)
        })
        .collect();
    objects.sort_by_key(|o| o.id);
    (objects, merged_instances)
}

/// Objects from integrated fragments, numbered 1, 2, … in the integration's order.
pub fn objects_from_integration(
    result: &IntegrationResult,
    elements: &ElementSet<'_>,
) -> Vec<ObjectGeometry> {
    result
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let id = i as u32 + 1;
            match elements {
                ElementSet::Triangles(mesh) => {
                    ObjectGeometry::from_mesh_triangles(mesh, id, &o.elements)
                }
                ElementSet::Points(cloud) => {
                    ObjectGeometry::from_cloud_points(cloud, id, &o.elements)
                }
            }
        })
        .collect()
}

fn group_by_label(labels: &[u32]) -> Vec<(u32, Vec<u32>)> {
    let mut pairs: Vec<(u32, u32)> = labels
        .iter()
        .enumerate()
        .filter(|&(_, &l)| l != 0)
        .map(|(i, &l)| (l, i as u32))
        .collect();
    pairs.sort_unstable();
    pairs
        .chunk_by(|a, b| a.0 == b.0)
        .map(|run| (run[0].0, run.iter().map(|p| p.1).collect()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_labels_become_reindexed_objects() {
        let mesh = Mesh {
            origin: Vector3::new(1000.0, 0.0, 0.0),
            positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2], [1, 3, 2], [0, 1, 9]],
            triangle_instance: vec![4, 0, 4],
            ..Mesh::default()
        };
        let objects = objects_from_triangle_labels(&mesh);
        assert_eq!(objects.len(), 1);
        assert_eq!(objects[0].id, 4);
        let ObjectSurface::Mesh {
            positions,
            triangles,
        } = &objects[0].surface
        else {
            panic!("mesh expected");
        };
        // The triangle with the bad index 9 is skipped.
        assert_eq!(triangles, &vec![[0, 1, 2]]);
        assert_eq!(positions[1], Vector3::new(1001.0, 0.0, 0.0));
    }
}
