//! The report's close-ups show the damaged object in its grade's colour, whether the
//! objects are mesh surfaces (masks on photos, drawn over the rest of the scene's mesh) or
//! cloud points: a synthetic wall with one severely and one moderately eroded merlon.

use ashlar::algo::damage::grades::Grade;
use ashlar::algo::damage::object::{objects_from_point_labels, objects_from_triangle_labels};
use ashlar::algo::damage::synthetic::{
    MerlonShape, SlotState, Tessellation, WallParams, merlon_wall,
};
use ashlar::algo::damage::{DamageParams, assess_damage};
use ashlar::render::{DamageGeometry, render_damage_closeups};
use nalgebra::Vector3;

use super::support::gpu;

/// Saturated pixels of `color`'s hue at any brightness (the mesh is lit): the direction
/// of their RGB within about 8° of the colour's.
fn pixels_of(image: &image::RgbaImage, color: [u8; 3]) -> usize {
    let c = color.map(f64::from);
    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    image
        .pixels()
        .filter(|p| {
            let v = [0, 1, 2].map(|k| f64::from(p.0[k]));
            let spread = v.iter().copied().fold(f64::MIN, f64::max)
                - v.iter().copied().fold(f64::MAX, f64::min);
            let cos = (v[0] * c[0] + v[1] * c[1] + v[2] * c[2]) / (norm(v) * norm(c)).max(1e-9);
            spread > 40.0 && cos > 0.99
        })
        .count()
}

#[test]
fn closeups_show_each_damaged_object_in_its_grade_colour() {
    let shape = MerlonShape {
        length_m: 1.0,
        depth_m: 0.45,
        side_height_m: 0.6,
        cap_height_m: 0.0,
    };
    let wall = merlon_wall(&WallParams {
        slots: 4,
        spacing_m: 2.0,
        radius_m: f64::INFINITY,
        slope: 0.0,
        row_distance_m: 1.6,
        shapes: [shape, shape],
        tessellation: Tessellation {
            along: 8,
            across: 4,
            up: 6,
        },
        wall_cells_per_m: 4.0,
        states: vec![
            (0, 1, SlotState::Eroded(0.2)),
            (1, 2, SlotState::Eroded(0.55)),
        ],
        offset: Vector3::new(1000.0, 2000.0, 50.0),
    });
    let cloud = wall.sampled_cloud(2000.0, 1);
    let from_mesh = objects_from_triangle_labels(&wall.mesh);
    let from_points = objects_from_point_labels(&cloud);
    for (objects, geometry) in [
        (
            &from_mesh,
            DamageGeometry {
                cloud: None,
                mesh: Some(&wall.mesh),
            },
        ),
        (
            &from_points,
            DamageGeometry {
                cloud: Some(&cloud),
                mesh: None,
            },
        ),
    ] {
        let report = assess_damage(objects, &DamageParams::default());
        let damaged: Vec<_> = report
            .rows
            .iter()
            .filter(|r| matches!(r.grade, Some(Grade::Moderate | Grade::Severe)))
            .collect();
        assert_eq!(damaged.len(), 2, "{:?}", report.rows);
        let images = render_damage_closeups(gpu(), &geometry, &report, objects).unwrap();
        assert_eq!(images.len(), 2, "one close-up per damaged object");
        for ((id, image), row) in images.iter().zip(&damaged) {
            assert_eq!(*id, row.object_id);
            let grade = row.grade.unwrap();
            let shown = pixels_of(image, grade.color());
            assert!(
                shown > image.width() as usize * image.height() as usize / 20,
                "object {id} ({}): {shown} px in its colour",
                grade.as_str()
            );
        }
    }
}
