//! End-to-end tests on synthetic walls: two rows of merlons (rounded merlons on the left,
//! long bars on the right) along a curved, sloped wall, with eroded and missing slots whose
//! volumes and positions are known analytically ([`super::synthetic`]).

use nalgebra::Vector3;

use super::adjacency::MeshAdjacency;
use super::assess::{DamageParams, DamageReport, ObjectStatus, UpSource, assess_damage};
use super::fragments::{ElementSet, IntegrationParams, integrate_fragments};
use super::grades::{Grade, ReferenceSource};
use super::mesh_instances::{InstanceMaskView, MeshInstanceParams, mesh_fragments_from_masks};
use super::object::{
    objects_from_integration, objects_from_point_instances, objects_from_point_labels,
    objects_from_triangle_labels,
};
use super::pipeline::{MaskPipelineParams, MaskedView, mesh_objects_from_masks};
use super::synthetic::{
    MerlonShape, SlotState, SlotTruth, SyntheticWall, Tessellation, WallParams, merlon_wall,
};
use super::triangle_ids::{NO_TRIANGLE, TriangleIdParams, render_triangle_ids};
use crate::io::damage_table::{DAMAGE_CSV_HEADER, damage_csv, write_damage_csv, write_damage_json};
use crate::model::{Camera, CameraModel, OpencvIntrinsics, Pose};

const MERLON: MerlonShape = MerlonShape {
    length_m: 1.0,
    depth_m: 0.45,
    side_height_m: 0.5,
    cap_height_m: 0.3,
};
const BAR: MerlonShape = MerlonShape {
    length_m: 2.0,
    depth_m: 0.4,
    side_height_m: 0.6,
    cap_height_m: 0.0,
};

/// The merlon tessellation of the twelve-slot walls.
const TESS: Tessellation = Tessellation {
    along: 24,
    across: 6,
    up: 8,
};

fn params(slots: usize, states: Vec<(usize, usize, SlotState)>, tess: Tessellation) -> WallParams {
    WallParams {
        slots,
        spacing_m: 2.6,
        radius_m: 80.0,
        slope: 0.12,
        row_distance_m: 1.6,
        shapes: [MERLON, BAR],
        tessellation: tess,
        wall_cells_per_m: 4.0,
        states,
        offset: Vector3::new(451_000.0, 4_412_000.0, 800.0),
    }
}

/// The truth slot nearest to a row's centroid.
fn nearest(wall: &SyntheticWall, c: [f64; 3]) -> (&SlotTruth, f64) {
    let c = Vector3::from(c);
    wall.truth
        .iter()
        .map(|t| (t, (t.centroid - c).norm()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap()
}

/// Every present slot found once, reductions within 3 points, grades and missing positions.
fn check_report(wall: &SyntheticWall, report: &DamageReport) {
    check_report_at(wall, report, 1.0, 3.0);
}

/// [`check_report`] for a wall in other units (`scale` scene units per metre), with
/// reductions within `max_error` points.
fn check_report_at(wall: &SyntheticWall, report: &DamageReport, scale: f64, max_error: f64) {
    let present: Vec<_> = report
        .rows
        .iter()
        .filter(|r| r.status == ObjectStatus::Present)
        .collect();
    let missing: Vec<_> = report
        .rows
        .iter()
        .filter(|r| r.status == ObjectStatus::Missing)
        .collect();
    let truth_present = wall
        .truth
        .iter()
        .filter(|t| t.state != SlotState::Missing)
        .count();
    let truth_missing = wall.truth.len() - truth_present;
    assert_eq!(present.len(), truth_present, "{report:#?}");
    assert_eq!(missing.len(), truth_missing, "{:#?}", missing);
    let mut matched = std::collections::HashSet::new();
    for row in &present {
        let (t, d) = nearest(wall, row.centroid);
        assert!(
            t.state != SlotState::Missing && d < 0.05 * scale,
            "row {} is {d} m from slot {:?}",
            row.object_id,
            (t.row, t.slot)
        );
        assert!(matched.insert((t.row, t.slot)), "slot found twice");
        let want = 100.0 * (1.0 - t.volume_m3 / t.intact_volume_m3);
        let got = row.volume_reduction_pct.unwrap();
        assert!(
            (got - want).abs() < max_error,
            "slot {:?}: reduction {got} vs {want}",
            (t.row, t.slot)
        );
        let grade = if want < 30.0 {
            Grade::NoneSlight
        } else if want <= 60.0 {
            Grade::Moderate
        } else {
            Grade::Severe
        };
        assert_eq!(row.grade, Some(grade), "slot {:?}", (t.row, t.slot));
        assert_eq!(row.shape, if t.row == 0 { "merlon" } else { "long_bar" });
    }
    for row in &missing {
        let (t, d) = nearest(wall, row.centroid);
        assert_eq!(
            t.state,
            SlotState::Missing,
            "missing row at a present slot {:?}",
            (t.row, t.slot)
        );
        assert!(
            d < 0.1 * MERLON.length_m * scale,
            "missing slot {:?} located {d} m off",
            (t.row, t.slot)
        );
        assert!(matched.insert((t.row, t.slot)), "missing slot found twice");
        assert_eq!(row.grade, Some(Grade::Destroyed));
        assert!(row.volume_m3.is_none());
        assert_eq!(row.shape, if t.row == 0 { "merlon" } else { "long_bar" });
    }
    let destroyed = report
        .statistics
        .rows
        .iter()
        .find(|r| r.grade == Grade::Destroyed)
        .unwrap();
    assert_eq!(destroyed.count, truth_missing);
    assert_eq!(report.statistics.total, wall.truth.len());
}

#[test]
fn labelled_wall_gives_volumes_grades_pairs_and_missing_positions() {
    let states = vec![
        (0, 2, SlotState::Eroded(0.8)),
        (0, 5, SlotState::Eroded(0.55)),
        (1, 3, SlotState::Eroded(0.3)),
        (1, 8, SlotState::Eroded(0.65)),
        (0, 7, SlotState::Missing),
        (0, 10, SlotState::Missing),
        (1, 10, SlotState::Missing),
    ];
    let wall = merlon_wall(&params(12, states, TESS));
    let objects = objects_from_triangle_labels(&wall.mesh);
    let report = assess_damage(&objects, &DamageParams::default());
    check_report(&wall, &report);
    // Slot (1, 7) stands alone (its partner is missing): it has no pair, its neighbours do.
    let single = wall
        .truth
        .iter()
        .find(|t| t.row == 1 && t.slot == 7)
        .unwrap();
    let row = report
        .rows
        .iter()
        .find(|r| r.object_id == single.instance)
        .unwrap();
    assert_eq!(row.paired_with, None);
    let paired = wall
        .truth
        .iter()
        .find(|t| t.row == 1 && t.slot == 6)
        .unwrap();
    let partner = wall
        .truth
        .iter()
        .find(|t| t.row == 0 && t.slot == 6)
        .unwrap();
    let row = report
        .rows
        .iter()
        .find(|r| r.object_id == paired.instance)
        .unwrap();
    assert_eq!(row.paired_with, Some(partner.instance));
    // Row distance 1.6 m between the rows' centre lines.
    assert!(
        (report.wall_width_m.unwrap() - 1.6).abs() < 0.02,
        "{:?}",
        report.wall_width_m
    );

    let csv = damage_csv(&report);
    assert!(csv.starts_with(DAMAGE_CSV_HEADER));
    assert_eq!(csv.lines().count(), report.rows.len() + 1);
    let missing_line = csv.lines().find(|l| l.contains(",missing,")).unwrap();
    let fields: Vec<&str> = missing_line.split(',').collect();
    assert_eq!(fields.len(), 11);
    assert_eq!(
        (fields[6], fields[7], fields[8], fields[9]),
        ("", "", "", "destroyed")
    );
    let dir = std::env::temp_dir().join(format!("ashlar-damage-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    write_damage_csv(&dir.join("damage.csv"), &report).unwrap();
    write_damage_json(&dir.join("damage.json"), &report).unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.join("damage.csv")).unwrap(),
        csv
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("damage.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), report.rows.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Missing merlons between eroded neighbours, one-sided (mirrored from its partner) and
/// in a two-sided gap (from the spacing), stand where an intact merlon's centroid would:
/// their height comes from the neighbours' bases and their class's intact height, not
/// from the neighbours' own centroids, which erosion lowers (by 0.1–0.2 m here; the demo's
/// missing merlons were 0.13–0.29 m low that way).
#[test]
fn missing_merlons_between_eroded_neighbours_stand_at_the_intact_height() {
    let states = vec![
        (0, 3, SlotState::Eroded(0.45)),
        (0, 4, SlotState::Missing),
        (0, 5, SlotState::Eroded(0.5)),
        (0, 8, SlotState::Eroded(0.6)),
        (0, 9, SlotState::Missing),
        (0, 10, SlotState::Eroded(0.35)),
        (1, 8, SlotState::Eroded(0.5)),
        (1, 9, SlotState::Missing),
        (1, 10, SlotState::Eroded(0.6)),
    ];
    let wall = merlon_wall(&params(12, states, TESS));
    let report = assess_damage(
        &objects_from_triangle_labels(&wall.mesh),
        &DamageParams::default(),
    );
    check_report(&wall, &report);
    for row in report
        .rows
        .iter()
        .filter(|r| r.status == ObjectStatus::Missing)
    {
        let (t, _) = nearest(&wall, row.centroid);
        let dz = row.centroid[2] - t.centroid.z;
        assert!(
            dz.abs() < 0.03,
            "missing slot {:?} stands {dz:+.3} m off the intact height",
            (t.row, t.slot)
        );
    }
}

/// The issue-24 wall: eroded merlons of every grade (the worst lost 67 %), one-sided and
/// two-sided gaps, on a curved, sloped wall.
fn eroded_wall() -> SyntheticWall {
    let states = vec![
        (0, 1, SlotState::Eroded(0.33)),
        (0, 5, SlotState::Eroded(0.55)),
        (1, 3, SlotState::Eroded(0.3)),
        (1, 8, SlotState::Eroded(0.8)),
        (0, 7, SlotState::Missing),
        (0, 10, SlotState::Missing),
        (1, 10, SlotState::Missing),
    ];
    merlon_wall(&params(12, states, TESS))
}

/// What issue 24 found: a labelled cloud (no colours, no normals) with the most eroded
/// merlon in a shape class of its own, graded intact; and the same cloud in centimetres
/// with +y up finding no missing merlon. Now both grade like the truth, with up detected.
#[test]
fn a_labelled_cloud_grades_the_same_in_any_axis_and_unit() {
    let wall = eroded_wall();
    let y_up =
        nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2);
    let tilted = nalgebra::Rotation3::from_axis_angle(
        &nalgebra::Unit::new_normalize(Vector3::new(0.2, 0.9, -0.4)),
        0.7,
    );
    for (rotation, scale) in [
        (nalgebra::Rotation3::identity(), 1.0),
        (y_up, 100.0),
        (tilted, 1000.0),
    ] {
        let moved = wall.transformed(&rotation, scale);
        let cloud = moved.sampled_cloud(900.0 / (scale * scale), 24);
        let objects = objects_from_point_labels(&cloud);
        let params = DamageParams {
            scene_unit_m: 1.0 / scale,
            ..DamageParams::default()
        };
        let report = assess_damage(&objects, &params);
        let truth_up = rotation * Vector3::z();
        assert!(
            Vector3::from(report.up).dot(&truth_up) > 0.999,
            "up {:?} vs {truth_up:?} ({:?})",
            report.up,
            report.up_source
        );
        assert!(matches!(report.up_source, UpSource::Detected { .. }));
        // Volumes in m³ whatever the unit (within 2.5 % of the analytic volume on this
        // sampling); the worst merlon's reference is an intact one.
        let worst = wall
            .truth
            .iter()
            .find(|t| t.state == SlotState::Eroded(0.33))
            .unwrap();
        let row = report
            .rows
            .iter()
            .find(|r| r.object_id == worst.instance)
            .unwrap();
        let reference = report
            .references
            .iter()
            .find(|r| r.shape == row.shape)
            .unwrap();
        assert_ne!(
            reference.source,
            ReferenceSource::Auto {
                object_id: worst.instance
            }
        );
        assert!(
            (reference.volume_m3 - MERLON.volume_m3()).abs() < 0.05 * MERLON.volume_m3(),
            "scale {scale}: reference {reference:?}, true {}",
            MERLON.volume_m3()
        );
        check_report_at(&moved, &report, scale, 5.0);
    }
}

/// The app gives every accepted mask a fresh instance id, so a merlon outlined on a photo
/// from each side leaves two ids on its points after fusion: one face each, the top
/// mixed. The ids merge back into one object per merlon, and the table is the truth's.
#[test]
fn one_merlon_outlined_on_two_photos_is_one_object() {
    let wall = eroded_wall();
    let mut cloud = wall.sampled_cloud(900.0, 7);
    let truth_ids = cloud.labels.instance.clone();
    let objects = objects_from_point_labels(&cloud);
    let centres: std::collections::HashMap<u32, Vector3<f64>> = objects
        .iter()
        .map(|o| {
            let n = o.positions().len() as f64;
            (o.id, o.positions().iter().sum::<Vector3<f64>>() / n)
        })
        .collect();
    let mut rng = crate::util::rng::SplitMix64::new(3);
    for (i, &id) in truth_ids.iter().enumerate() {
        if id == 0 {
            continue;
        }
        // The wall runs along x (gently curved): a merlon's faces lie at ±y of its centre;
        // both photos see the top (and the ends), whose points go either way.
        let side = cloud.world_position(i).y - centres[&id].y;
        if side > 0.19 || (side > -0.19 && rng.next_f64() < 0.5) {
            cloud.labels.instance[i] = id + 1000;
        }
    }
    assert_eq!(
        objects_from_point_labels(&cloud).len(),
        2 * objects.len(),
        "each merlon carries two ids"
    );
    let (merged, instances) = objects_from_point_instances(&cloud, &cloud.labels.instance);
    assert_eq!(merged.len(), objects.len(), "one object per merlon again");
    assert_eq!(
        instances, truth_ids,
        "every point back on its merlon's smallest id"
    );
    check_report(&wall, &assess_damage(&merged, &DamageParams::default()));
}

/// Merlons labelled without their back faces (never seen from the walkway side) are open
/// towards the back as well as below; up is still found, since the cut-off back is only
/// one face while the open base spans the whole outline.
#[test]
fn up_is_found_on_merlons_labelled_without_their_back_faces() {
    let wall = eroded_wall();
    let cloud = wall.sampled_cloud(900.0, 7);
    let without_backs: Vec<_> = objects_from_point_labels(&cloud)
        .iter()
        .map(|o| {
            let n = o.positions().len() as f64;
            let centre = o.positions().iter().sum::<Vector3<f64>>() / n;
            let kept = o
                .positions()
                .iter()
                .filter(|p| p.y - centre.y < 0.19)
                .copied()
                .collect();
            super::object::ObjectGeometry {
                surface: super::object::ObjectSurface::Points(kept),
                ..o.clone()
            }
        })
        .collect();
    let report = assess_damage(&without_backs, &DamageParams::default());
    assert!(
        Vector3::from(report.up).dot(&Vector3::z()) > 0.999,
        "{:?} ({:?})",
        report.up,
        report.up_source
    );
    assert!(matches!(report.up_source, UpSource::Detected { .. }));
}

/// An eroded member of a class of three is never its class's reference, whether the
/// objects are mesh surfaces or points.
#[test]
fn an_eroded_member_of_a_class_of_three_never_becomes_the_reference() {
    let states = vec![
        (0, 1, SlotState::Eroded(0.45)),
        (1, 0, SlotState::Eroded(0.5)),
    ];
    let tess = Tessellation {
        along: 16,
        across: 4,
        up: 6,
    };
    let wall = merlon_wall(&params(3, states, tess));
    let from_points = objects_from_point_labels(&wall.sampled_cloud(900.0, 5));
    for objects in [objects_from_triangle_labels(&wall.mesh), from_points] {
        let report = assess_damage(&objects, &DamageParams::default());
        assert_eq!(report.references.len(), 2, "{:?}", report.references);
        for reference in &report.references {
            let ReferenceSource::Auto { object_id } = reference.source else {
                panic!("{reference:?}");
            };
            let t = wall.truth.iter().find(|t| t.instance == object_id).unwrap();
            assert_eq!(t.state, SlotState::Intact, "{reference:?}");
        }
        for t in wall.truth.iter().filter(|t| t.state != SlotState::Intact) {
            let row = report
                .rows
                .iter()
                .find(|r| r.object_id == t.instance)
                .unwrap();
            assert_eq!(
                row.grade,
                Some(Grade::Moderate),
                "slot {:?}",
                (t.row, t.slot)
            );
        }
    }
}

/// A distortion-free pinhole looking from `eye` at `target`.
fn view(eye: Vector3<f64>, target: Vector3<f64>) -> Camera {
    Camera {
        width: 400,
        height: 300,
        model: CameraModel::Opencv(OpencvIntrinsics {
            fx: 320.0,
            fy: 320.0,
            cx: 200.0,
            cy: 150.0,
            ..OpencvIntrinsics::default()
        }),
        camera_from_world: Pose::look_at(eye, target, Vector3::z()),
    }
}

#[test]
fn masks_through_triangle_ids_rebuild_the_objects() {
    let states = vec![
        (0, 1, SlotState::Eroded(0.5)),
        (0, 4, SlotState::Missing),
        (1, 2, SlotState::Eroded(0.75)),
    ];
    let tess = Tessellation {
        along: 12,
        across: 4,
        up: 6,
    };
    let wall = merlon_wall(&params(6, states, tess));
    let mesh = &wall.mesh;
    // Views from both sides and from above the walkway at every slot.
    let mut cameras = Vec::new();
    for s in 0..6 {
        let left = wall.truth[s].centroid;
        let right = wall.truth[6 + s].centroid;
        let mid = 0.5 * (left + right);
        let out = {
            let d = left - right;
            Vector3::new(d.x, d.y, 0.0).normalize()
        };
        for eye in [
            mid + out * 5.0 + Vector3::z() * 4.0,
            mid - out * 5.0 + Vector3::z() * 4.0,
            mid + Vector3::z() * 6.0,
        ] {
            cameras.push(view(eye, mid));
        }
    }
    let buffers: Vec<_> = cameras
        .iter()
        .map(|c| render_triangle_ids(mesh, c, &TriangleIdParams::default()))
        .collect();
    // Perfect instance masks, renumbered per image as a segmenter would.
    let masks: Vec<Vec<u32>> = buffers
        .iter()
        .enumerate()
        .map(|(v, b)| {
            b.ids
                .iter()
                .map(|&t| {
                    let inst = if t == NO_TRIANGLE {
                        0
                    } else {
                        mesh.triangle_instance[t as usize]
                    };
                    if inst == 0 {
                        0
                    } else {
                        (inst * 7 + v as u32) % 97 + 1
                    }
                })
                .collect()
        })
        .collect();
    let views: Vec<_> = buffers
        .iter()
        .zip(&masks)
        .map(|(ids, instances)| InstanceMaskView { ids, instances })
        .collect();
    let adjacency = MeshAdjacency::new(mesh);
    let fragments = mesh_fragments_from_masks(&adjacency, &views, &MeshInstanceParams::default());
    assert!(fragments.skipped_views.is_empty());
    let elements = ElementSet::Triangles(mesh);
    let integrated = integrate_fragments(
        &fragments.fragments,
        &elements,
        &IntegrationParams::default(),
    );
    // Every object's triangles belong to one true instance.
    for o in &integrated.objects {
        let first = mesh.triangle_instance[o.elements[0] as usize];
        assert!(
            first != 0
                && o.elements
                    .iter()
                    .all(|&t| mesh.triangle_instance[t as usize] == first)
        );
    }
    let objects = objects_from_integration(&integrated, &elements);
    // The one-call pipeline gives the same objects.
    let masked: Vec<_> = cameras
        .iter()
        .zip(&masks)
        .map(|(camera, instances)| MaskedView { camera, instances })
        .collect();
    let piped = mesh_objects_from_masks(mesh, &masked, &MaskPipelineParams::default());
    assert_eq!(piped.objects, objects);
    assert_eq!(piped.fragment_count, fragments.fragments.len());
    let report = assess_damage(&objects, &DamageParams::default());
    check_report(&wall, &report);
}

/// Mesh vertices come face by face in a regular order: a finely tessellated wall (the
/// damage benchmark's) once made a strided sample of each merlon hold one face only, and
/// up was "detected" across the wall. A random subset keeps every face.
#[test]
fn a_finely_tessellated_wall_finds_up_and_grades_like_the_truth() {
    let fine = Tessellation {
        along: 80,
        across: 20,
        up: 50,
    };
    let states = vec![
        (0, 1, SlotState::Eroded(0.33)),
        (1, 3, SlotState::Eroded(0.55)),
        (0, 7, SlotState::Missing),
        (1, 10, SlotState::Missing),
    ];
    let wall = merlon_wall(&params(12, states, fine));
    let report = assess_damage(
        &objects_from_triangle_labels(&wall.mesh),
        &DamageParams::default(),
    );
    assert!(
        Vector3::from(report.up).dot(&Vector3::z()) > 0.999,
        "{:?}",
        report.up
    );
    check_report(&wall, &report);
}
