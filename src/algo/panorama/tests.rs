use nalgebra::Vector3;

use super::*;
use crate::model::{Pose, ScanStation};
use crate::util::rng::SplitMix64;

/// A station at `centre` (scanner axes turned by 30° about z) and a room of points
/// around it: the four walls, floor and ceiling of a 6 × 4 × 3 m box, sampled at random.
fn room(centre: Vector3<f64>, n: usize) -> (PointCloud, ScanStation) {
    let mut rng = SplitMix64::new(7);
    let world: Vec<[f64; 3]> = (0..n)
        .map(|_| {
            let (x, y, z) = (
                rng.range(0.0, 6.0),
                rng.range(0.0, 4.0),
                rng.range(0.0, 3.0),
            );
            match rng.below(6) {
                0 => [0.0, y, z],
                1 => [6.0, y, z],
                2 => [x, 0.0, z],
                3 => [x, 4.0, z],
                4 => [x, y, 0.0],
                _ => [x, y, 3.0],
            }
        })
        .collect();
    let cloud = PointCloud::from_world_positions(&world);
    let yaw = 30f64.to_radians();
    let rotation = *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), -yaw).matrix();
    let station = ScanStation {
        name: "s".into(),
        scanner_from_world: Pose {
            translation: -(rotation * centre),
            rotation,
        },
        points: 0..n,
        grid: None,
    };
    (cloud, station)
}

#[test]
fn every_point_maps_to_its_pixel_and_that_pixel_to_it_or_a_nearer_point() {
    // Protects the exactness of back-projection: a mask pixel labels the points that fell
    // in it, and the pixel shows the nearest of them.
    let centre = Vector3::new(2.0, 1.5, 1.4);
    let (cloud, station) = room(centre, 40_000);
    let camera = panorama_camera(&station, 360, 180);
    let index = index_image(
        &cloud,
        station.points.clone(),
        &camera,
        &SynthesisParams::default(),
    );
    assert_eq!(
        index.point_pixel.len(),
        40_000,
        "a panorama sees every direction"
    );
    let range = |p: u32| (cloud.world_position(p as usize) - centre).norm();
    for &(point, pixel) in &index.point_pixel {
        let [u, v] = camera
            .project(&cloud.world_position(point as usize))
            .unwrap();
        assert_eq!(pixel, v as u32 * 360 + u as u32);
        let shown = index.pixel_point[pixel as usize];
        assert!(shown == point || range(shown) <= range(point));
    }
}

#[test]
fn the_fill_closes_small_gaps_but_not_the_sky() {
    // A sparse wall in front of the station only: the pixels beside wall points are
    // filled, those looking away (nothing there) stay empty.
    let centre = Vector3::new(2.0, 1.5, 1.4);
    let (cloud, station) = room(centre, 3_000);
    let camera = panorama_camera(&station, 360, 180);
    let unfilled = index_image(
        &cloud,
        station.points.clone(),
        &camera,
        &SynthesisParams { fill_radius_px: 0 },
    );
    let filled = index_image(
        &cloud,
        station.points.clone(),
        &camera,
        &SynthesisParams::default(),
    );
    let shown = |i: &PixelIndex| i.pixel_point.iter().filter(|&&p| p != NO_POINT).count();
    assert!(shown(&filled) > 2 * shown(&unfilled));
    // Every filled pixel shows a point that fell within the radius of it.
    for (pixel, &p) in filled.pixel_point.iter().enumerate() {
        if p == NO_POINT || unfilled.pixel_point[pixel] != NO_POINT {
            continue;
        }
        let (col, row) = unfilled.pixel_of(p).unwrap();
        let (x, y) = ((pixel % 360) as i64, (pixel / 360) as i64);
        let dx = (x - i64::from(col))
            .rem_euclid(360)
            .min((i64::from(col) - x).rem_euclid(360));
        let dy = y - i64::from(row);
        assert!(
            dx * dx + dy * dy <= 4,
            "pixel {pixel} took a point {dx},{dy} away"
        );
    }
}

#[test]
fn virtual_views_look_level_at_their_yaw() {
    // By hand: the view at yaw 90° looks along the scanner's +y; a point 1 m ahead and
    // 0.1 m up lands on the centre column, 0.1·f above the centre row.
    let centre = Vector3::new(2.0, 1.5, 1.4);
    let (_, station) = room(centre, 10);
    let params = ViewParams {
        step_deg: 45.0,
        fov_deg: 90.0,
        width: 400,
        height: 600,
    };
    let views = virtual_views(&station, &params);
    let yaws: Vec<u32> = views.iter().map(|(y, _)| *y).collect();
    assert_eq!(yaws, vec![0, 45, 90, 135, 180, 225, 270, 315]);
    let (_, view) = &views[2];
    let scanner_y = station.scanner_from_world.rotation.transpose() * Vector3::y();
    let ahead = centre + scanner_y + Vector3::new(0.0, 0.0, 0.1);
    let [u, v] = view.project(&ahead).unwrap();
    let focal = 200.0; // 400 px over a 90° field: f = 200 / tan 45°.
    assert!(
        (u - 200.0).abs() < 1e-9 && (v - (300.0 - 0.1 * focal)).abs() < 1e-9,
        "{u} {v}"
    );
    assert!(
        view.project(&(centre - scanner_y)).is_none(),
        "behind the view"
    );
}
