//! The cameras of a station's synthesized images: the full panorama in the scanner frame,
//! and virtual pinhole views at the optic centre turned by equal yaw steps (seed 001:
//! 45° gives eight overlapping views per scan).

use nalgebra::Matrix3;

use crate::model::{Camera, CameraModel, OpencvIntrinsics, Pose, ScanStation};

/// Options of [`virtual_views`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewParams {
    /// Yaw between neighbouring views, degrees (views at 0, step, 2·step… below 360).
    pub step_deg: f64,
    /// Horizontal field of view, degrees.
    pub fov_deg: f64,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

/// The panorama size of a station: its grid's columns by half as many rows (the grid's
/// angular step over the full sphere) when it has one, else about one pixel per point.
pub fn default_panorama_size(station: &ScanStation) -> (u32, u32) {
    let width = match station.grid {
        Some(grid) => grid.columns,
        None => ((2.0 * station.points.len() as f64).sqrt().round() as u32).max(2),
    };
    let width = width.next_multiple_of(2).max(2);
    (width, width / 2)
}

/// Views at 45° steps (seed 001), 90° wide, portrait 3 : 4, with the panorama's angular
/// resolution at their centre (focal = panorama width / 2π).
pub fn default_view_params(panorama_width: u32) -> ViewParams {
    let focal = f64::from(panorama_width) / std::f64::consts::TAU;
    let width = ((2.0 * focal).round() as u32).next_multiple_of(2).max(2);
    ViewParams {
        step_deg: 45.0,
        fov_deg: 90.0,
        width,
        height: width * 4 / 3,
    }
}

/// The image key of a station's virtual view at `yaw` degrees (`station_01_yaw045`); the
/// panorama's key is the station's name.
pub fn view_key(station: &str, yaw: u32) -> String {
    format!("{station}_yaw{yaw:03}")
}

/// The station's equirectangular panorama camera (`camera/equirect.rs`: z up, azimuth 0
/// along the scanner's x axis at the left edge).
pub fn panorama_camera(station: &ScanStation, width: u32, height: u32) -> Camera {
    Camera {
        width,
        height,
        model: CameraModel::Equirectangular,
        camera_from_world: station.scanner_from_world.clone(),
    }
}

/// Level virtual views looking out from the station at azimuths `k · step` (measured in
/// the scanner frame from its x axis towards its y axis, as the panorama's azimuth), each
/// with its yaw in whole degrees.
pub fn virtual_views(station: &ScanStation, params: &ViewParams) -> Vec<(u32, Camera)> {
    if params.step_deg.is_nan() || params.step_deg <= 0.0 {
        return Vec::new();
    }
    let count = (360.0 / params.step_deg - 1e-9).ceil().max(1.0) as u32;
    let focal = f64::from(params.width) / 2.0 / (params.fov_deg.to_radians() / 2.0).tan().max(1e-6);
    let scanner = &station.scanner_from_world;
    (0..count)
        .map(|k| {
            let yaw = (f64::from(k) * params.step_deg).to_radians();
            let (s, c) = yaw.sin_cos();
            // OpenCV axes in the scanner frame: z forward (level, at the yaw), y down,
            // x = y × z to the right.
            let view_from_scanner = Matrix3::new(s, -c, 0.0, 0.0, 0.0, -1.0, c, s, 0.0);
            let camera = Camera {
                width: params.width,
                height: params.height,
                model: CameraModel::Opencv(OpencvIntrinsics {
                    fx: focal,
                    fy: focal,
                    cx: f64::from(params.width) / 2.0,
                    cy: f64::from(params.height) / 2.0,
                    ..OpencvIntrinsics::default()
                }),
                camera_from_world: Pose {
                    rotation: view_from_scanner * scanner.rotation,
                    translation: view_from_scanner * scanner.translation,
                },
            };
            ((f64::from(k) * params.step_deg).round() as u32, camera)
        })
        .collect()
}
