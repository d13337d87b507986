use nalgebra::{Matrix3, Vector3};

use super::*;
use crate::algo::spatial_index::{IndexParams, SpatialIndex};
use crate::model::{CameraModel, OpencvIntrinsics, Pose};
use crate::testing::clouds::jittered_plane;
use crate::util::rng::SplitMix64;

/// A pinhole camera at world `eye` looking along world +z (x right, y down).
fn pinhole_at(eye: Vector3<f64>, size: u32, focal: f64) -> Camera {
    let centre = f64::from(size) / 2.0;
    let pose = Pose {
        rotation: Matrix3::identity(),
        translation: -eye,
    };
    crate::testing::cameras::pinhole((size, size), focal, [centre, centre], pose)
}

fn cloud_at(origin: Vector3<f64>, positions: Vec<[f32; 3]>) -> PointCloud {
    let len = positions.len();
    PointCloud {
        origin,
        positions,
        labels: crate::model::PointLabels::unlabeled(len),
        ..PointCloud::default()
    }
}

/// A mask over the 1000 × 1000 test cameras' image.
fn square_mask(pixels: &[u16]) -> ClassMask<'_> {
    assert_eq!(pixels.len(), 1000 * 1000);
    ClassMask {
        width: 1000,
        height: 1000,
        pixels,
    }
}

/// The indexed points in the index's Morton order, without normals.
fn in_morton_order(index: &SpatialIndex, origin: Vector3<f64>) -> MappingPoints<'_> {
    MappingPoints {
        positions: index.sorted_positions(),
        normals: None,
        ids: Some(index.original()),
        origin,
        bounds: None,
    }
}

fn centered_plane(half: f32, z: f32, step: f32, rng: &mut SplitMix64) -> Vec<[f32; 3]> {
    jittered_plane(2.0 * half, 2.0 * half, z, step, rng)
        .into_iter()
        .map(|p| [p[0] - half, p[1] - half, p[2]])
        .collect()
}

/// A front wall 5 m away, sampled every 2 cm (4 px apart in the image: 3-pixel gaps
/// between projected points), hides a dense back wall 1 m behind it.
#[test]
fn sparse_front_wall_hides_the_back_wall_through_its_gaps() {
    let mut rng = SplitMix64::new(9);
    let front = centered_plane(1.0, 5.0, 0.02, &mut rng);
    let back = centered_plane(2.5, 6.0, 0.01, &mut rng);
    let front_len = front.len();
    let origin = Vector3::new(512_345.0, 4_401_234.0, 321.0);
    let cloud = cloud_at(origin, [front, back].concat());
    let camera = pinhole_at(origin, 1000, 1000.0);
    let pixels = vec![2u16; 1000 * 1000];
    let mask = square_mask(&pixels);
    let index = SpatialIndex::build(&cloud.positions, &IndexParams::default());
    let spacing_by_slot = index.local_spacing_by_slot(4);
    let spacing = index.to_cloud_order(&spacing_by_slot);
    let params = MappingParams {
        spacing: Spacing::PerPoint(&spacing),
        ..MappingParams::default()
    };
    let result = map_image(&cloud, &camera, &mask, &params).unwrap();

    // Walking the points in the index's Morton order sees and labels the same points.
    let by_slot = in_morton_order(&index, origin);
    let slot_params = MappingParams {
        spacing: Spacing::PerPoint(&spacing_by_slot),
        ..params.clone()
    };
    let in_slot_order = map_points(&by_slot, &camera, &mask, &slot_params, None).unwrap();
    assert_eq!(in_slot_order.visible, result.visible);
    assert_eq!(in_slot_order.visible_count, result.visible_count);
    // The same observations, each naming its own row in each order.
    let mut observations = in_slot_order.observations.clone();
    observations.sort_by_key(|o| o.point);
    for (a, b) in observations.iter().zip(&result.observations) {
        assert_eq!(index.original()[a.row as usize], a.point);
        assert_eq!(Observation { row: b.row, ..*a }, *b);
    }
    assert_eq!(observations.len(), result.observations.len());

    // The front wall spans pixels 300..700 (x/z·f + 500 with |x| ≤ 1, z = 5).
    let (mut front_seen, mut hidden_leaks, mut hidden, mut open_seen, mut open) = (0, 0, 0, 0, 0);
    for (i, p) in cloud.positions.iter().enumerate() {
        let seen = result.is_visible(i);
        if i < front_len {
            front_seen += usize::from(seen);
            continue;
        }
        let (u, v) = (p[0] / p[2] * 1000.0 + 500.0, p[1] / p[2] * 1000.0 + 500.0);
        let inside =
            |m: f32| (300.0 + m..700.0 - m).contains(&u) && (300.0 + m..700.0 - m).contains(&v);
        if inside(6.0) {
            hidden += 1;
            hidden_leaks += usize::from(seen);
        } else if !inside(-10.0) && u < 1000.0 && v < 1000.0 {
            open += 1;
            open_seen += usize::from(seen);
        }
    }
    assert!(hidden > 50_000 && open > 50_000);
    assert_eq!(
        hidden_leaks, 0,
        "back points labelled through the front wall's gaps"
    );
    assert!(
        front_seen * 1000 >= front_len * 998,
        "{front_seen} of {front_len} front points"
    );
    assert!(
        open_seen * 1000 >= open * 995,
        "{open_seen} of {open} open back points"
    );
    assert_eq!(result.visible_count, result.observations.len());
    assert!(result.observations.iter().all(|o| o.class == 2));

    // Control: a one-pixel z-buffer with point-sized splats lets the back wall leak.
    let naive = MappingParams {
        splat_scale: 0.1,
        grid_cell_px: Some(1),
        ..params
    };
    let leaky = map_image(&cloud, &camera, &mask, &naive).unwrap();
    let leaks = (front_len..cloud.len())
        .filter(|&i| {
            let p = cloud.positions[i];
            let (u, v) = (p[0] / p[2] * 1000.0 + 500.0, p[1] / p[2] * 1000.0 + 500.0);
            (310.0..690.0).contains(&u) && (310.0..690.0).contains(&v) && leaky.is_visible(i)
        })
        .count();
    assert!(
        leaks > hidden / 4,
        "control did not leak: {leaks} of {hidden}"
    );
}

/// A wall seen at 80° from its normal changes range by 5.7 times the lateral step: it must
/// not hide itself, while a frontal panel in front of it still hides what lies behind.
#[test]
fn oblique_surfaces_do_not_hide_themselves_and_stay_hidden_behind_occluders() {
    let mut rng = SplitMix64::new(12);
    let (sin, cos) = 80f32.to_radians().sin_cos();
    let wall: Vec<[f32; 3]> = centered_plane(0.6, 0.0, 0.01, &mut rng)
        .into_iter()
        .map(|p| [p[0] * cos, p[1], 5.0 + p[0] * sin])
        .collect();
    let panel = centered_plane(0.1, 3.0, 0.01, &mut rng);
    let wall_len = wall.len();
    let origin = Vector3::new(512_345.0, 4_401_234.0, 321.0);
    let mut cloud = cloud_at(origin, [wall, panel].concat());
    let normals: Vec<[f32; 3]> = (0..cloud.len())
        .map(|i| {
            if i < wall_len {
                [sin, 0.0, -cos]
            } else {
                [0.0, 0.0, -1.0]
            }
        })
        .collect();
    cloud.normals = Some(normals);
    let camera = pinhole_at(origin, 1000, 1000.0);
    let pixels = vec![2u16; 1000 * 1000];
    let mask = square_mask(&pixels);
    let index = SpatialIndex::build(&cloud.positions, &IndexParams::default());
    let spacing = index.to_cloud_order(&index.local_spacing_by_slot(4));
    let params = MappingParams {
        spacing: Spacing::PerPoint(&spacing),
        ..MappingParams::default()
    };
    let result = map_image(&cloud, &camera, &mask, &params).unwrap();
    // The panel spans pixels 467..533 (|x|, |y| ≤ 0.1 at z = 3).
    let pixel = |p: [f32; 3]| (p[0] / p[2] * 1000.0 + 500.0, p[1] / p[2] * 1000.0 + 500.0);
    let behind = |p: [f32; 3], m: f32| {
        let (u, v) = pixel(p);
        (467.0 + m..533.0 - m).contains(&u) && (467.0 + m..533.0 - m).contains(&v)
    };
    let (mut open, mut open_seen, mut hidden, mut leaks) = (0, 0, 0, 0);
    for i in 0..wall_len {
        let p = cloud.positions[i];
        if behind(p, 4.0) {
            hidden += 1;
            leaks += usize::from(result.is_visible(i));
        } else if !behind(p, -8.0) {
            open += 1;
            open_seen += usize::from(result.is_visible(i));
        }
    }
    println!("{open_seen} of {open} open wall points seen, {leaks} of {hidden} hidden");
    assert!(hidden > 200 && open > 5_000, "{hidden} hidden, {open} open");
    assert_eq!(leaks, 0, "wall points seen through the panel");
    assert!(
        open_seen * 100 >= open * 99,
        "{open_seen} of {open} open wall points seen"
    );
    // Control: without the slope term, the oblique wall hides much of itself.
    let flat = MappingParams {
        slope_tolerance: 0.0,
        ..params
    };
    let without = map_image(&cloud, &camera, &mask, &flat).unwrap();
    let seen_without = (0..wall_len)
        .filter(|&i| !behind(cloud.positions[i], -8.0) && without.is_visible(i))
        .count();
    println!("without the slope term: {seen_without} seen");
    assert!(
        seen_without * 100 <= open * 90,
        "control saw {seen_without} of {open}"
    );
}

/// A distorted camera looks obliquely at a wall far from the world origin; every label
/// must equal the mask under the pixel the `Camera` API gives for the world point.
#[test]
fn labels_follow_the_distorted_projection_of_camera() {
    let origin = Vector3::new(451_000.0, 4_412_000.0, 812.0);
    let mut rng = SplitMix64::new(4);
    // Wall: the plane y_local = 0, x in [-3, 3], z in [-2, 2], facing −y.
    let positions: Vec<[f32; 3]> = centered_plane(3.0, 0.0, 0.01, &mut rng)
        .into_iter()
        .filter(|p| p[1].abs() <= 2.0)
        .map(|p| [p[0], 0.0, p[1]])
        .collect();
    let mut cloud = cloud_at(origin, positions);
    cloud.normals = Some(vec![[0.0, -1.0, 0.0]; cloud.len()]);
    let (width, height) = (1368, 912);
    let eye = origin + Vector3::new(-3.0, -7.0, 1.0);
    let camera = Camera {
        width,
        height,
        // A drone-like lens scaled to 1368 px: strong barrel plus tangential terms.
        model: CameraModel::Opencv(OpencvIntrinsics {
            fx: 912.5,
            fy: 913.1,
            cx: 685.3,
            cy: 454.7,
            k: [-0.25, 0.11, -0.03, 0.0, 0.0, 0.0],
            p: [4e-4, -2.5e-4],
            s: [0.0; 4],
        }),
        camera_from_world: Pose::look_at(eye, origin, Vector3::z()),
    };
    let (rect_x, rect_y) = (300.0..900.0, 200.0..700.0);
    let pixels: Vec<u16> = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .map(|(x, y)| {
            let inside = rect_x.contains(&(x as f32)) && rect_y.contains(&(y as f32));
            if inside { 3 } else { 1 }
        })
        .collect();
    let mask = ClassMask {
        width,
        height,
        pixels: &pixels,
    };
    let distance_to_edge = |u: f64, v: f64| {
        let dx = (u - 300.0).abs().min((u - 900.0).abs());
        let dy = (v - 200.0).abs().min((v - 700.0).abs());
        let inside_x = (300.0..900.0).contains(&u);
        let inside_y = (200.0..700.0).contains(&v);
        match (inside_x, inside_y) {
            (true, true) => dx.min(dy),
            (true, false) => dy,
            (false, true) => dx,
            (false, false) => dx.hypot(dy),
        }
    };
    for erosion in [0, 5] {
        let params = MappingParams {
            border_erosion_px: erosion,
            ..MappingParams::default()
        };
        let result = map_image(&cloud, &camera, &mask, &params).unwrap();
        let by_point: std::collections::HashMap<u32, Observation> =
            result.observations.iter().map(|o| (o.point, *o)).collect();
        let (mut checked, mut in_image) = (0, 0);
        for i in 0..cloud.len() {
            let Some([u, v]) = camera.project(&cloud.world_position(i)) else {
                assert!(!result.is_visible(i));
                continue;
            };
            in_image += 1;
            let edge = distance_to_edge(u, v);
            if edge < f64::from(erosion) + 1.0 && erosion > 0 {
                if edge < f64::from(erosion) - 1.0 {
                    assert!(
                        !by_point.contains_key(&(i as u32)),
                        "eroded point {i} labelled"
                    );
                }
                continue;
            }
            if edge < 1.0 || u > f64::from(width) - 1.0 || v > f64::from(height) - 1.0 {
                continue;
            }
            let expected = pixels[v as usize * width as usize + u as usize];
            let got = by_point.get(&(i as u32));
            assert_eq!(
                got.map(|o| o.class),
                Some(expected),
                "point {i} at ({u:.1}, {v:.1}), visible {}",
                result.is_visible(i)
            );
            checked += 1;
        }
        assert!(checked > in_image * 9 / 10, "{checked} of {in_image}");
        // Resolution and view angle of one observation, against the geometry.
        let o = result.observations[result.observations.len() / 2];
        let world = cloud.world_position(o.point as usize);
        let ray = world - camera.center_in_world();
        assert!((o.view_cos - (ray.y / ray.norm()).abs() as f32).abs() < 1e-4);
        assert!((o.pixels_per_m - (camera.focal_px() / ray.norm()) as f32).abs() < 1e-2);
    }
}

#[test]
fn masks_of_another_size_are_scaled_and_bad_masks_rejected() {
    let origin = Vector3::new(10.0, 20.0, 30.0);
    let cloud = cloud_at(
        origin,
        vec![[-0.5, 0.0, 5.0], [0.5, 0.0, 5.0], [0.0, 0.0, -5.0]],
    );
    let camera = pinhole_at(origin, 1000, 1000.0);
    // A 2×1 mask: left half class 4, right half class 5.
    let pixels = [4u16, 5];
    let mask = ClassMask {
        width: 2,
        height: 1,
        pixels: &pixels,
    };
    let params = MappingParams {
        spacing: Spacing::Uniform(0.05),
        ..MappingParams::default()
    };
    let result = map_image(&cloud, &camera, &mask, &params).unwrap();
    let classes: Vec<(u32, u16)> = result
        .observations
        .iter()
        .map(|o| (o.point, o.class))
        .collect();
    assert_eq!(classes, vec![(0, 4), (1, 5)]);
    assert!(
        !result.is_visible(2),
        "a point behind the camera is not visible"
    );
    let bad = ClassMask {
        width: 3,
        height: 1,
        pixels: &pixels,
    };
    assert!(matches!(
        map_image(&cloud, &camera, &bad, &params),
        Err(MappingError::MaskSize { .. })
    ));
    let empty = cloud_at(origin, Vec::new());
    let none = map_image(&empty, &camera, &mask, &params).unwrap();
    assert_eq!(none.visible_count, 0);
}

#[test]
fn block_bounds_ignore_non_finite_points() {
    let positions = [
        [1.0, -2.0, 3.0],
        [f32::INFINITY, 0.0, 0.0],
        [f32::NAN, 9.0, 9.0],
        [-1.0, 4.0, 0.5],
    ];
    assert_eq!(finite_box(&positions), ([-1.0, -2.0, 0.5], [1.0, 4.0, 3.0]));
    let (lo, hi) = finite_box(&[[f32::NEG_INFINITY, 0.0, 0.0]]);
    assert!(
        lo.iter().zip(&hi).all(|(l, h)| l > h),
        "no finite point: inverted box"
    );
}

/// Each worker splats the blocks of its strip of the image into a depth grid of its own,
/// skipping those its grid already hides, and the grids are merged: what an image sees
/// and labels must not depend on how many workers (strips) there are. In cloud order a
/// block is a row of a wall, so the strips split the front wall and the back wall
/// differently.
#[test]
fn mapping_does_not_depend_on_the_thread_count() {
    let mut rng = SplitMix64::new(5);
    let front = centered_plane(1.0, 5.0, 0.02, &mut rng);
    let back = centered_plane(1.5, 6.0, 0.01, &mut rng);
    let origin = Vector3::new(512_345.0, 4_401_234.0, 321.0);
    let cloud = cloud_at(origin, [front, back].concat());
    let camera = pinhole_at(origin, 1000, 1000.0);
    let pixels: Vec<u16> = (0..1000 * 1000)
        .map(|i| if i % 1000 < 500 { 2 } else { 3 })
        .collect();
    let mask = square_mask(&pixels);
    let params = MappingParams {
        spacing: Spacing::Uniform(0.01),
        ..MappingParams::default()
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| map_image(&cloud, &camera, &mask, &params).unwrap())
    };
    let single = run(1);
    let hidden = cloud.len() - single.visible_count;
    assert!(single.visible_count > 10_000 && hidden > 10_000, "{hidden}");
    for threads in [2, 3] {
        // The depth grids held at once (one per worker) are memory, not a result.
        let got = MappingResult {
            depth_grid_bytes: single.depth_grid_bytes,
            ..run(threads)
        };
        assert!(
            got == single,
            "{threads} threads: {} visible, {} with one",
            got.visible_count,
            single.visible_count
        );
    }
}

/// The splat plan deals every block in the view cone out exactly once, each strip nearest
/// first, and leaves out the blocks behind the camera. The back wall reaches beyond the
/// image (|x| ≤ 4 at z = 6 spans pixels −167..1167), so some blocks in the cone have their
/// centre outside it.
#[test]
fn splat_plan_deals_each_block_in_view_once_nearest_first() {
    let mut rng = SplitMix64::new(4);
    let front = centered_plane(1.0, 5.0, 0.02, &mut rng);
    let back = centered_plane(4.0, 6.0, 0.04, &mut rng);
    let behind = centered_plane(1.0, -3.0, 0.05, &mut rng);
    let origin = Vector3::new(512_345.0, 4_401_234.0, 321.0);
    let positions = [front, back, behind].concat();
    let index = SpatialIndex::build(&positions, &IndexParams::default());
    let bounds = CullBounds::of(index.sorted_positions());
    let camera = pinhole_at(origin, 1000, 1000.0);
    let view = LocalView::new(&origin, &camera);
    let cone = cone::ViewCone::new(&camera, &origin);
    let plan = splat_plan::SplatPlan::new(&view, &cone, &bounds.0, 3);
    assert_eq!(plan.strips.len(), 3);
    let mut dealt: Vec<usize> = plan.strips.concat();
    dealt.sort_unstable();
    let in_view: Vec<usize> = (0..bounds.0.len())
        .filter(|&b| cone.may_see(bounds.0[b].0, bounds.0[b].1))
        .collect();
    assert_eq!(dealt, in_view);
    let seen_behind = in_view.iter().any(|&b| bounds.0[b].1[2] < 0.0);
    assert!(
        !seen_behind && in_view.len() < bounds.0.len(),
        "the wall behind is culled"
    );
    for strip in &plan.strips {
        assert!(strip.len() > 10, "{} blocks", strip.len());
        let distance = |b: usize| {
            let (lo, hi) = bounds.0[b];
            (0..3)
                .map(|a| {
                    (lo[a] - view.center[a])
                        .max(view.center[a] - hi[a])
                        .max(0.0)
                        .powi(2)
                })
                .sum::<f32>()
        };
        assert!(strip.windows(2).all(|w| distance(w[0]) <= distance(w[1])));
    }
}

/// Leaving out blocks (no splat where it would change nothing, no second look where the
/// front hides them) gives the plain rule's result: every point splatted, then every
/// point tested against its cell's front. The walls are walked in Morton order, so
/// blocks are patches and most of the back wall's lie wholly behind the front wall.
#[test]
fn skipping_blocks_gives_the_plain_rule_s_result() {
    let mut rng = SplitMix64::new(12);
    let front = centered_plane(1.8, 5.0, 0.02, &mut rng);
    let back = centered_plane(2.5, 5.3, 0.01, &mut rng);
    let origin = Vector3::new(512_345.0, 4_401_234.0, 321.0);
    let positions = [front, back].concat();
    let index = SpatialIndex::build(&positions, &IndexParams::default());
    let spacing = index.local_spacing_by_slot(4);
    let camera = pinhole_at(origin, 1000, 1000.0);
    let pixels = vec![2u16; 1000 * 1000];
    let mask = square_mask(&pixels);
    let points = in_morton_order(&index, origin);
    let params = MappingParams {
        spacing: Spacing::PerPoint(&spacing),
        ..MappingParams::default()
    };
    let result = map_points(&points, &camera, &mask, &params, None).unwrap();

    // The rule, point by point (module doc): splat each point's footprint, close the grid,
    // then a point is visible when its range is within the tolerance of its cell's front.
    let view = LocalView::new(&origin, &camera);
    let cell_px = result.grid_cell_px;
    let mut grid = depth::DepthGrid::new(1000, 1000, cell_px);
    let footprint_m = |row: usize| params.splat_scale * spacing[row];
    let projected: Vec<Option<[f32; 3]>> =
        points.positions.iter().map(|&p| view.project(p)).collect();
    // Without normals every point is taken as seen head-on: tilt code 0, and the
    // tolerance is the footprint's share alone.
    for (row, pixel) in projected.iter().enumerate() {
        if let Some([u, v, range]) = *pixel {
            grid.splat(
                &[[u, v, range]],
                &[view.focal_px * footprint_m(row) / range],
                &[0],
            );
        }
    }
    grid.close();
    let visible: Vec<bool> = projected
        .iter()
        .enumerate()
        .map(|(row, pixel)| {
            pixel.is_some_and(|[u, v, range]| {
                let tolerance = params.depth_tolerance * footprint_m(row);
                range <= grid.front(u, v) + tolerance
            })
        })
        .collect();
    for (row, &seen) in visible.iter().enumerate() {
        let point = index.original()[row] as usize;
        assert_eq!(result.is_visible(point), seen, "row {row}");
    }
    assert_eq!(result.visible_count, visible.iter().filter(|&&v| v).count());

    let blocks: Vec<&[bool]> = visible.chunks(CULL_BLOCK).collect();
    let hidden = blocks.iter().filter(|b| !b.contains(&true)).count();
    assert!(
        hidden * 3 > blocks.len(),
        "{hidden} of {} blocks hidden",
        blocks.len()
    );
}
