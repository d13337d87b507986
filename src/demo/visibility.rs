//! Ground-truth visibility of cloud points from a camera: the yardstick that projection's
//! depth test is measured against (`BENCHMARKS.md`, "Projection recall").
//!
//! A point is visible when it projects into the image (through the camera's full lens
//! model) and the exact ray from the optic centre through it ([`hit`], the renderer's own
//! ray caster on the generator's mesh) first meets the surface no nearer than the point,
//! less a tolerance for the cloud's noise: `1 cm + 0.4 % of the depth` (as an OpenCV
//! z-buffer oracle would allow) plus three noise sigmas (9 mm along the normal) stretched
//! along the ray by the surface's obliquity (at most 5×). A sighting also says whether
//! the photo resolves the surface there: not when it is seen more obliquely than 84°
//! (`|cos| < 0.1`, where one pixel spans ten or more of its own widths of surface). It
//! shares no code with `algo::projection`.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::raycast::{hit, view_of_mesh};
use super::render::RayMap;
use super::site::Site;
use crate::model::camera::UnprojectError;
use crate::model::{Camera, PointCloud};

/// Fixed part of the tolerance, m.
const BASE_M: f64 = 0.01;
/// Part of the tolerance proportional to the depth.
const PER_DEPTH: f64 = 0.004;
/// Smallest `|cos|` between surface normal and ray a photo resolves (84°).
const MIN_COS: f64 = 0.1;
/// Three sigmas of the cloud's noise along the normal, m (`sampling`).
const NOISE_3_SIGMA_M: f64 = 0.009;

/// How the camera's ray through a point meets the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sighting {
    /// How far behind the first surface on its ray the point lies, m (negative in front;
    /// `-inf` when the ray meets no surface).
    pub behind_m: f64,
    /// The tolerance it is visible within, m.
    pub tolerance_m: f64,
    /// `|cos|` between the point's surface normal and the ray.
    pub cos: f64,
}

impl Sighting {
    /// Whether the point is on the first surface its ray meets, within the tolerance.
    pub fn visible(&self) -> bool {
        self.behind_m <= self.tolerance_m
    }

    /// Whether a photo resolves the surface there: seen within 84° of its normal.
    pub fn resolved(&self) -> bool {
        self.cos >= MIN_COS
    }
}

/// Each point's [`Sighting`], `None` for points outside the image or behind the camera.
pub fn sightings(
    site: &Site,
    camera: &Camera,
    cloud: &PointCloud,
) -> Result<Vec<Option<Sighting>>, UnprojectError> {
    let map = RayMap::new(camera)?;
    let pose = &camera.camera_from_world;
    let (cam, lookup) = view_of_mesh(site, camera, &map);
    let (w, h) = (f64::from(camera.width), f64::from(camera.height));
    Ok((0..cloud.len())
        .into_par_iter()
        .map(|i| {
            let world = cloud.world_position(i);
            let [u, v] = camera.project(&world)?;
            if !(u >= 0.0 && v >= 0.0 && u < w && v < h) {
                return None;
            }
            let p = pose.transform_point(&world);
            if p.z <= 0.0 {
                return None;
            }
            let ray = Vector3::new(p.x / p.z, p.y / p.z, 1.0);
            let Some((t, _, z_hit)) = hit(site, &cam, &lookup, &ray) else {
                // Nothing on the ray: a point off the surface (an outlier) in the open.
                return Some(Sighting {
                    behind_m: f64::NEG_INFINITY,
                    tolerance_m: 0.0,
                    cos: 1.0,
                });
            };
            // The point's own surface: its normal when the cloud has one (the generator's,
            // with its noise), else the surface the ray meets.
            let normal = match cloud.normals.as_ref() {
                Some(normals) => {
                    let n = normals[i];
                    pose.rotation * Vector3::new(f64::from(n[0]), f64::from(n[1]), f64::from(n[2]))
                }
                None => {
                    let [a, b, c] = site.mesh.triangles[t].map(|k| cam[k as usize]);
                    (b - a).cross(&(c - a))
                }
            };
            let cos = (normal.normalize().dot(&ray) / ray.norm()).abs();
            Some(Sighting {
                behind_m: p.z - z_hit,
                tolerance_m: BASE_M + PER_DEPTH * p.z + NOISE_3_SIGMA_M / cos.max(0.2),
                cos,
            })
        })
        .collect())
}
