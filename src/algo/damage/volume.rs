//! Volumes and centroids of objects (seed 000 §3.3).
//!
//! A closed, consistently oriented surface encloses `V = Σ_t (a − r)·((b − r) × (c − r)) / 6`
//! (divergence theorem: a sum of signed tetrahedra from any reference point `r`; here the
//! vertex mean, which keeps UTM-sized coordinates precise). The centroid is the
//! volume-weighted mean of the tetrahedra centroids `(r + a + b + c) / 4`.
//!
//! Mesh objects are sealed first ([`super::seal`]); point objects are measured as a height
//! field over their base plane ([`super::heightfield`]).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::geometry::{Plane, mean};
use super::heightfield::heightfield_volume;
use super::object::{ObjectGeometry, ObjectSurface};
use super::seal::{SealParams, point_base_plane, seal_surface};

/// Volume and centroid of a solid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VolumeResult {
    /// Enclosed volume, m³ (non-negative).
    pub volume_m3: f64,
    /// Centroid of the solid (the vertex mean when the volume is zero).
    pub centroid: Vector3<f64>,
    /// Whether the surface was oriented inwards (negative signed volume).
    pub inverted: bool,
}

/// Signed-tetrahedra volume of a closed triangle surface (indices out of range are skipped).
pub fn closed_mesh_volume(positions: &[Vector3<f64>], triangles: &[[u32; 3]]) -> VolumeResult {
    let r = mean(positions).unwrap_or_else(Vector3::zeros);
    let mut volume = 0.0;
    let mut moment = Vector3::zeros();
    for tri in triangles {
        let (Some(a), Some(b), Some(c)) = (
            positions.get(tri[0] as usize),
            positions.get(tri[1] as usize),
            positions.get(tri[2] as usize),
        ) else {
            continue;
        };
        let (a, b, c) = (a - r, b - r, c - r);
        let v = a.dot(&b.cross(&c)) / 6.0;
        volume += v;
        moment += v * (a + b + c) / 4.0;
    }
    let centroid = if volume.abs() > 1e-15 {
        r + moment / volume
    } else {
        r
    };
    VolumeResult {
        volume_m3: volume.abs(),
        centroid,
        inverted: volume < 0.0,
    }
}

/// How an object's volume was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VolumeMethod {
    /// Sealed triangle surface + divergence theorem.
    SealedMesh,
    /// Height field of points over the base plane.
    HeightField,
}

/// What [`measure_object`] finds out about one object.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectMeasurement {
    /// Volume and centroid.
    pub volume: VolumeResult,
    /// Base plane used (supplied or fitted).
    pub base_plane: Option<Plane>,
    /// Height of the centroid above the base plane, metres.
    pub centroid_height_m: Option<f64>,
    /// How the volume was computed.
    pub method: VolumeMethod,
}

/// Seals and measures one object.
pub fn measure_object(object: &ObjectGeometry, params: &SealParams) -> ObjectMeasurement {
    let (volume, base_plane, method) = match &object.surface {
        ObjectSurface::Mesh {
            positions,
            triangles,
        } => {
            let sealed = seal_surface(positions, triangles, object.base_plane.as_ref(), params);
            let v = closed_mesh_volume(&sealed.mesh.positions, &sealed.mesh.triangles);
            (v, sealed.base_plane, VolumeMethod::SealedMesh)
        }
        ObjectSurface::Points(points) => {
            let up = params.up.try_normalize(1e-12).unwrap_or_else(Vector3::z);
            let base = object.base_plane.or_else(|| point_base_plane(points, &up));
            let v = match &base {
                Some(plane) => heightfield_volume(points, plane, &up, params.cell_m),
                None => VolumeResult {
                    volume_m3: 0.0,
                    centroid: mean(points).unwrap_or_else(Vector3::zeros),
                    inverted: false,
                },
            };
            (v, base, VolumeMethod::HeightField)
        }
    };
    ObjectMeasurement {
        centroid_height_m: base_plane.map(|p| p.signed_distance(&volume.centroid)),
        volume,
        base_plane,
        method,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::damage::synthetic::{MerlonShape, Tessellation, merlon_surface};

    fn boxy(l: f64, d: f64, h: f64) -> MerlonShape {
        MerlonShape {
            length_m: l,
            depth_m: d,
            side_height_m: h,
            cap_height_m: 0.0,
        }
    }

    #[test]
    fn closed_box_volume_and_centroid_are_exact() {
        let tess = Tessellation {
            along: 5,
            across: 3,
            up: 4,
        };
        let (mut pos, tris) = merlon_surface(&boxy(2.0, 0.5, 1.5), &tess, true);
        // Move far away (UTM magnitudes) to exercise the reference point.
        for p in &mut pos {
            *p += Vector3::new(451_000.0, 4_412_000.0, 800.0);
        }
        let v = closed_mesh_volume(&pos, &tris);
        assert!((v.volume_m3 - 1.5).abs() < 1e-6, "{}", v.volume_m3);
        assert!(!v.inverted);
        let want = Vector3::new(451_000.0, 4_412_000.0, 800.75);
        assert!((v.centroid - want).norm() < 1e-6);
        let flipped: Vec<[u32; 3]> = tris.iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert!(closed_mesh_volume(&pos, &flipped).inverted);
    }

    #[test]
    fn tessellated_cylinder_is_within_half_a_percent_of_pi_r2_h() {
        let (r, h, n) = (0.7_f64, 2.0_f64, 64u32);
        let mut pos = vec![Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.0, 0.0, h)];
        for i in 0..n {
            let phi = std::f64::consts::TAU * f64::from(i) / f64::from(n);
            pos.push(Vector3::new(r * phi.cos(), r * phi.sin(), 0.0));
            pos.push(Vector3::new(r * phi.cos(), r * phi.sin(), h));
        }
        let mut tris = Vec::new();
        for i in 0..n {
            let j = (i + 1) % n;
            let (b0, t0, b1, t1) = (2 + 2 * i, 3 + 2 * i, 2 + 2 * j, 3 + 2 * j);
            tris.extend([[b0, b1, t1], [b0, t1, t0], [0, b1, b0], [1, t0, t1]]);
        }
        let v = closed_mesh_volume(&pos, &tris);
        let analytic = std::f64::consts::PI * r * r * h;
        assert!(
            ((v.volume_m3 - analytic) / analytic).abs() < 0.005,
            "{}",
            v.volume_m3
        );
        assert!((v.centroid - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-9);
    }

    #[test]
    fn rounded_merlon_points_measure_within_three_percent() {
        let shape = MerlonShape {
            length_m: 1.2,
            depth_m: 0.5,
            side_height_m: 0.6,
            cap_height_m: 0.4,
        };
        // Dense surface samples (no bottom): the mesh vertices of a fine tessellation.
        let tess = Tessellation {
            along: 120,
            across: 50,
            up: 60,
        };
        let (pos, _) = merlon_surface(&shape, &tess, false);
        // Sheared onto a 0.2 slope (vertical sides, sloped base): volume is unchanged.
        let pos: Vec<_> = pos
            .iter()
            .map(|p| Vector3::new(p.x, p.y, p.z + 0.2 * p.x))
            .collect();
        let object = ObjectGeometry {
            id: 1,
            shape: None,
            base_plane: None,
            surface: ObjectSurface::Points(pos),
        };
        let m = measure_object(&object, &SealParams::default());
        // Analytic V = D·(L·Hs + π·L·Hc/4) = 0.5·(0.72 + 0.376991) = 0.548496 m³.
        let analytic = 0.5 * (1.2 * 0.6 + std::f64::consts::PI * 1.2 * 0.4 / 4.0);
        let err = (m.volume.volume_m3 - analytic) / analytic;
        assert!(err.abs() < 0.03, "{} vs {analytic}", m.volume.volume_m3);
        assert_eq!(m.method, VolumeMethod::HeightField);
        let base = m.base_plane.unwrap();
        // Side points inside the base band bias the fitted tilt slightly (0.193 for 0.2).
        assert!(base.signed_distance(&Vector3::zeros()).abs() < 0.01);
        assert!((base.normal - Vector3::new(-0.2, 0.0, 1.0).normalize()).norm() < 0.01);
        // Centroid: (0, 0, h̄) with h̄ = ∫H²/2 / ∫H (sheared by 0 at a = 0 on average).
        let h2 = 1.2 * 0.36 + std::f64::consts::PI * 1.2 * 0.6 * 0.4 / 2.0 + 2.0 * 1.2 * 0.16 / 3.0;
        let h1 = 1.2 * 0.6 + std::f64::consts::PI * 1.2 * 0.4 / 4.0;
        assert!(
            (m.volume.centroid - Vector3::new(0.0, 0.0, 0.5 * h2 / h1)).norm() < 0.02,
            "{:?}",
            m.volume.centroid
        );
    }
}
