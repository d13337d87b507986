//! What the user looks at: the 3-D view camera and the per-frame display options.
//!
//! The view camera is a right-handed look-at camera (glam's `look_at_rh`: view space looks
//! along −z, y up) with wgpu's clip depth in [0, 1]. Positions are `f32` relative to the
//! scene origin ([`super::SceneRenderData::origin`]).

use glam::{Mat4, Vec3, Vec4};

use crate::model::Camera;

/// An off-centre image window at unit depth, in OpenCV normalized coordinates (x right,
/// y down, `(x, y) = (X/Z, Y/Z)` in the camera frame): a photo's undistorted extent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageWindow {
    /// Left edge (`x` at the left image border).
    pub x_min: f32,
    /// Right edge.
    pub x_max: f32,
    /// Top edge (`y` at the top image border; y grows downward).
    pub y_min: f32,
    /// Bottom edge.
    pub y_max: f32,
}

/// The 3-D view's camera: orbit around `target`, pan, zoom and fly.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewCamera {
    /// Eye position (scene-origin relative, metres).
    pub eye: Vec3,
    /// The point orbited around and looked at.
    pub target: Vec3,
    /// World direction shown upward.
    pub up: Vec3,
    /// Vertical field of view, radians (ignored when `window` is set).
    pub fov_y_rad: f32,
    /// Near clip distance, metres.
    pub near: f32,
    /// Far clip distance, metres.
    pub far: f32,
    /// An off-centre window instead of the symmetric `fov_y_rad` (photo cameras).
    pub window: Option<ImageWindow>,
}

impl ViewCamera {
    /// The `view_from_world` transform (right-handed, looking along −z).
    pub fn view_from_world(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye, self.target, self.up)
    }

    /// The `clip_from_view` projection for a viewport of this aspect (width / height).
    ///
    /// Off-centre frustum with depth in [0, 1] (the D3D/wgpu convention; e.g. Lengyel,
    /// "Mathematics for 3D Game Programming", §5.5): for the window `[l, r] × [b, t]` at
    /// unit distance, `x_clip = (2x + (r + l)z)/(r − l)`, `y_clip = (2y + (t + b)z)/(t − b)`,
    /// `z_clip = f/(n − f)·z + n f/(n − f)`, `w = −z`.
    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        let (l, r, b, t) = match self.window {
            Some(w) => (w.x_min, w.x_max, -w.y_max, -w.y_min),
            None => {
                let t = (0.5 * self.fov_y_rad).tan();
                let r = t * aspect.max(1e-6);
                (-r, r, -t, t)
            }
        };
        let (n, f) = (self.near, self.far);
        Mat4::from_cols(
            Vec4::new(2.0 / (r - l), 0.0, 0.0, 0.0),
            Vec4::new(0.0, 2.0 / (t - b), 0.0, 0.0),
            Vec4::new((r + l) / (r - l), (t + b) / (t - b), f / (n - f), -1.0),
            Vec4::new(0.0, 0.0, n * f / (n - f), 0.0),
        )
    }

    /// A camera that shows the whole box `[lo, hi]` from an oblique view, z up.
    pub fn framing(bounds_lo: Vec3, bounds_hi: Vec3) -> Self {
        let target = 0.5 * (bounds_lo + bounds_hi);
        let radius = (0.5 * (bounds_hi - bounds_lo).length()).max(1e-3);
        let fov_y_rad = 50f32.to_radians();
        let distance = radius / (0.5 * fov_y_rad).sin();
        let direction = Vec3::new(-0.55, -0.65, 0.52).normalize();
        Self {
            eye: target + direction * distance,
            target,
            up: Vec3::Z,
            fov_y_rad,
            near: (distance - radius).max(distance * 1e-3),
            // Far enough for the surroundings beyond the box (ground, outliers).
            far: distance + 10.0 * radius,
            window: None,
        }
    }

    /// A navigable view through a photo's camera: its eye, viewing direction, up and
    /// vertical field of view (a panorama looks along its forward axis with 60°), orbiting
    /// about the point of the viewing ray nearest to `focus` (the scene's centre), in front
    /// of the camera.
    pub fn through_photo(camera: &Camera, origin: glam::DVec3, focus: Vec3, radius: f32) -> Self {
        let pose = &camera.camera_from_world;
        let center = pose.center_in_world();
        let forward = pose.direction_to_world(&nalgebra::Vector3::z());
        let down = pose.direction_to_world(&nalgebra::Vector3::y());
        let eye = (glam::DVec3::new(center.x, center.y, center.z) - origin).as_vec3();
        let forward = Vec3::new(forward.x as f32, forward.y as f32, forward.z as f32);
        let fov_y_rad = if camera.model.is_panorama() {
            60f32.to_radians()
        } else {
            let fy = camera.focal_lengths_px()[1].max(1e-6);
            (2.0 * (0.5 * f64::from(camera.height) / fy).atan()) as f32
        };
        let radius = radius.max(1e-3);
        let along = (focus - eye).dot(forward).max(0.05 * radius);
        Self {
            eye,
            target: eye + forward * along,
            up: -Vec3::new(down.x as f32, down.y as f32, down.z as f32),
            fov_y_rad,
            near: (1e-3 * along).max(1e-4 * radius),
            far: along + 10.0 * radius,
            window: None,
        }
    }

    /// The pinhole of a photo's camera (pose and principal point; distortion is left to
    /// [`super::render_photo_view`]), with `window` covering the undistorted image.
    pub fn from_photo(camera: &Camera, origin: glam::DVec3, window: ImageWindow) -> Self {
        let pose = &camera.camera_from_world;
        let center = pose.center_in_world();
        let forward = pose.direction_to_world(&nalgebra::Vector3::z());
        let down = pose.direction_to_world(&nalgebra::Vector3::y());
        let eye = glam::DVec3::new(center.x, center.y, center.z) - origin;
        let eye = eye.as_vec3();
        Self {
            eye,
            target: eye + Vec3::new(forward.x as f32, forward.y as f32, forward.z as f32),
            up: -Vec3::new(down.x as f32, down.y as f32, down.z as f32),
            fov_y_rad: 2.0 * (0.5 * (window.y_max - window.y_min)).atan(),
            near: 0.1,
            far: 2000.0,
            window: Some(window),
        }
    }

    /// Rotates the eye around the target: `d_yaw` about `up`, `d_pitch` about the right axis
    /// (radians), never flipping over the pole.
    pub fn orbit(&mut self, d_yaw: f32, d_pitch: f32) {
        let up = self.up.normalize_or(Vec3::Z);
        let offset = self.eye - self.target;
        let yawed = glam::Quat::from_axis_angle(up, d_yaw) * offset;
        let right = yawed.cross(up).normalize_or(Vec3::X);
        let pitched = glam::Quat::from_axis_angle(right, d_pitch) * yawed;
        // Keep at least ~1° from the pole so look_at stays defined.
        let offset = if pitched.normalize().dot(up).abs() < 0.9998 {
            pitched
        } else {
            yawed
        };
        self.eye = self.target + offset;
        self.window = None;
    }

    /// Moves eye and target in the view plane by a mouse drag of `(dx_px, dy_px)` pixels,
    /// scaled so the point at the target follows the cursor.
    pub fn pan(&mut self, dx_px: f32, dy_px: f32, viewport_h_px: f32) {
        let forward = self.target - self.eye;
        let distance = forward.length();
        let right = forward.cross(self.up).normalize_or(Vec3::X);
        let up = right.cross(forward).normalize_or(Vec3::Z);
        let metres_per_px = 2.0 * distance * (0.5 * self.fov_y_rad).tan() / viewport_h_px.max(1.0);
        let shift = (-dx_px * right + dy_px * up) * metres_per_px;
        self.eye += shift;
        self.target += shift;
    }

    /// Scales the eye–target distance by `factor` (< 1 moves closer), and the clip planes
    /// with it so what was in view stays in view.
    pub fn zoom(&mut self, factor: f32) {
        let factor = factor.clamp(1e-3, 1e3);
        self.eye = self.target + (self.eye - self.target) * factor;
        self.near *= factor;
        self.far *= factor;
    }

    /// Moves eye and target together along the view's forward, right and up axes (metres).
    pub fn fly(&mut self, forward: f32, right: f32, up: f32) {
        let f = (self.target - self.eye).normalize_or(-Vec3::Z);
        let r = f.cross(self.up).normalize_or(Vec3::X);
        let u = r.cross(f);
        let shift = f * forward + r * right + u * up;
        self.eye += shift;
        self.target += shift;
    }
}

/// What colours the points (and, where it applies, the mesh).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColorMode {
    /// The cloud's own colours (white when it has none; use eye-dome lighting then).
    #[default]
    Rgb,
    /// The class palette.
    Class,
    /// One stable colour per instance id (0 = none, dark grey).
    Instance,
    /// Where the label came from: none, projected, grown, manual.
    Source,
    /// Label confidence on a blue → yellow ramp.
    Confidence,
    /// The normal as RGB (`0.5 n + 0.5`).
    Normal,
    /// The cloud's own colours with each labelled point tinted by its class colour, so the
    /// site stays recognizable under its labels.
    Tint,
}

impl ColorMode {
    /// The code the shaders switch on (mirrors the `MODE_*` constants in the WGSL).
    pub fn code(self) -> u32 {
        match self {
            Self::Rgb => 0,
            Self::Class => 1,
            Self::Instance => 2,
            Self::Source => 3,
            Self::Confidence => 4,
            Self::Normal => 5,
            Self::Tint => 6,
        }
    }
}

/// How big a point splat is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PointSize {
    /// A constant diameter on screen, pixels.
    Pixels(f32),
    /// A diameter in the world, metres (shrinks with distance).
    World(f32),
}

/// How the mesh is shaded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MeshShading {
    /// The colour as is (class images compare exactly with masks).
    #[default]
    Flat,
    /// Lambert with a headlight plus ambient.
    Lit,
}

/// A marker's look.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkerShape {
    /// A filled disc (positive prompt, pick).
    Disc,
    /// A ring (selection).
    Ring,
    /// A cross (negative prompt).
    Cross,
    /// A translucent dashed ring drawn through geometry (missing object).
    Ghost,
}

impl MarkerShape {
    /// The code the marker shader switches on (mirrors `SHAPE_*` in `markers.wgsl`).
    pub fn code(self) -> u32 {
        match self {
            Self::Disc => 0,
            Self::Ring => 1,
            Self::Cross => 2,
            Self::Ghost => 3,
        }
    }
}

/// A world-space marker drawn on top of the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Marker {
    /// Position (scene-origin relative, metres).
    pub position: Vec3,
    /// sRGB colour with alpha.
    pub color: [u8; 4],
    /// Diameter on screen, pixels.
    pub size_px: f32,
    /// Look.
    pub shape: MarkerShape,
}

/// Per-frame display options of the 3-D view.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewOptions {
    /// What colours the points.
    pub color_mode: ColorMode,
    /// Splat size.
    pub point_size: PointSize,
    /// Round splats (else squares).
    pub round_points: bool,
    /// Eye-dome lighting (depth perception on uncoloured clouds).
    pub edl: bool,
    /// Eye-dome lighting strength (Potree's default is 1).
    pub edl_strength: f32,
    /// Draw the point cloud.
    pub show_points: bool,
    /// Draw the mesh.
    pub show_mesh: bool,
    /// Mesh shading.
    pub mesh_shading: MeshShading,
    /// Draw camera frusta with thumbnails.
    pub show_frusta: bool,
    /// A point drawn enlarged in yellow (hover).
    pub highlight_point: Option<u32>,
    /// The camera whose frustum is drawn highlighted.
    pub selected_image: Option<usize>,
    /// The camera whose frustum is not drawn (the view looks through it).
    pub hidden_camera: Option<usize>,
    /// World-space markers (prompt points, picks, ghost markers for missing objects).
    pub markers: Vec<Marker>,
    /// LOD: at most this many points drawn per frame (a uniform, deterministic sample).
    pub point_budget: usize,
    /// Background colour (sRGB).
    pub background: [u8; 3],
}

impl Default for ViewOptions {
    fn default() -> Self {
        Self {
            color_mode: ColorMode::Rgb,
            point_size: PointSize::Pixels(2.0),
            round_points: true,
            edl: false,
            edl_strength: 1.0,
            show_points: true,
            show_mesh: true,
            mesh_shading: MeshShading::Flat,
            show_frusta: true,
            highlight_point: None,
            selected_image: None,
            hidden_camera: None,
            markers: Vec::new(),
            // Interactive on lavapipe at a few frames per second (BENCHMARKS.md); a real GPU
            // draws every point of the 8 M benchmark scene well within a frame.
            point_budget: 2_000_000,
            background: [38, 40, 46],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point on the optical axis at distance d maps to clip depth f(d − n)/(d(f − n)).
    #[test]
    fn projection_maps_near_and_far_to_0_and_1_and_centres_the_axis() {
        let cam = ViewCamera {
            eye: Vec3::ZERO,
            target: -Vec3::Z,
            up: Vec3::Y,
            fov_y_rad: 1.0,
            near: 0.5,
            far: 100.0,
            window: None,
        };
        let p = cam.clip_from_view(1.5);
        for (d, want) in [(0.5, 0.0), (100.0, 1.0), (2.0, 100.0 * 1.5 / (2.0 * 99.5))] {
            let c = p * Vec4::new(0.0, 0.0, -d, 1.0);
            assert!((c.z / c.w - want).abs() < 1e-5, "{d}: {}", c.z / c.w);
            assert!(c.x.abs() < 1e-6 && c.y.abs() < 1e-6);
        }
        // The top edge of the field of view lands on y_ndc = 1.
        let top = p * Vec4::new(0.0, 0.5f32.tan() * 3.0, -3.0, 1.0);
        assert!((top.y / top.w - 1.0).abs() < 1e-5);
    }

    /// With a photo window, normalized coordinate (x, y) maps to NDC linearly: the left /
    /// top window edges go to −1 / +1.
    #[test]
    fn window_edges_map_to_ndc_edges() {
        let w = ImageWindow {
            x_min: -0.7,
            x_max: 0.5,
            y_min: -0.4,
            y_max: 0.3,
        };
        let cam = ViewCamera {
            window: Some(w),
            ..ViewCamera::framing(Vec3::ZERO, Vec3::ONE)
        };
        let p = cam.clip_from_view(1.0);
        // OpenCV (x, y, 1) is view-space (x, −y, −1).
        let ndc = |x: f32, y: f32| {
            let c = p * Vec4::new(x * 4.0, -y * 4.0, -4.0, 1.0);
            (c.x / c.w, c.y / c.w)
        };
        let (x0, y0) = ndc(-0.7, -0.4);
        let (x1, y1) = ndc(0.5, 0.3);
        assert!(
            (x0 + 1.0).abs() < 1e-5 && (y0 - 1.0).abs() < 1e-5,
            "{x0} {y0}"
        );
        assert!(
            (x1 - 1.0).abs() < 1e-5 && (y1 + 1.0).abs() < 1e-5,
            "{x1} {y1}"
        );
    }

    #[test]
    fn orbit_keeps_the_distance_and_zoom_scales_it() {
        let mut cam = ViewCamera::framing(Vec3::ZERO, Vec3::new(10.0, 4.0, 3.0));
        let d0 = (cam.eye - cam.target).length();
        cam.orbit(0.7, 0.2);
        assert!(((cam.eye - cam.target).length() - d0).abs() < 1e-3 * d0);
        cam.zoom(0.5);
        assert!(((cam.eye - cam.target).length() - 0.5 * d0).abs() < 1e-3 * d0);
        let before = cam.target;
        cam.fly(1.0, 0.0, 0.0);
        let moved = cam.target - before;
        assert!((moved.length() - 1.0).abs() < 1e-4);
        assert!(moved.dot(cam.target - cam.eye) > 0.0);
    }
}
