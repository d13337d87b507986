//! What the user chooses ([`DemoParams`]) and the fixed dimensions of the site ([`Layout`]).
//!
//! All lengths are metres in the world frame (z up, right-handed). The layout is the same
//! for every seed; the seed changes which merlons are eroded or missing, the erosion
//! cuts, the anomaly patches, the textures, the camera jitter and the sensor noise.

use std::path::PathBuf;

/// Options of `ashlar demo`.
#[derive(Clone, Debug, PartialEq)]
pub struct DemoParams {
    /// Output scene folder (replaced atomically).
    pub out: PathBuf,
    /// Exact number of points in the cloud.
    pub points: usize,
    /// Number of photos.
    pub images: usize,
    /// Photo width in pixels.
    pub width: u32,
    /// Photo height in pixels.
    pub height: u32,
    /// Seed of everything random.
    pub seed: u64,
    /// How far the anomaly colours stand out from the stone.
    pub contrast: Contrast,
}

/// How far the anomaly colours stand out from the masonry under them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Contrast {
    /// Each anomaly's own colour (yellow lichen, white crust, green plants).
    #[default]
    Normal,
    /// Every anomaly colour pulled towards the masonry under it until the two are at most
    /// ΔE 10 apart (CIE76 on the albedo): grey-green lichen on grey stone, the case a
    /// colour threshold alone cannot separate.
    Low,
}

impl Default for DemoParams {
    fn default() -> Self {
        Self {
            out: PathBuf::from("ashlar-demo"),
            points: 600_000,
            images: 12,
            width: 1600,
            height: 1200,
            seed: 1,
            contrast: Contrast::Normal,
        }
    }
}

impl DemoParams {
    /// Checks the ranges the generator supports; the message names the bad option.
    pub fn validate(&self) -> Result<(), String> {
        if !(1..=500).contains(&self.images) {
            return Err(format!("--images must be 1..=500, got {}", self.images));
        }
        if !(64..=8192).contains(&self.width) || !(48..=8192).contains(&self.height) {
            return Err(format!(
                "--size must be between 64x48 and 8192x8192, got {}x{}",
                self.width, self.height
            ));
        }
        if !(1000..=100_000_000).contains(&self.points) {
            return Err(format!(
                "--points must be 1000..=100000000, got {}",
                self.points
            ));
        }
        Ok(())
    }
}

/// Fixed dimensions of the synthetic site.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Radius of the wall's horizontal centreline arc (curving left as `s` grows).
    pub radius: f64,
    /// Rise of the wall per metre of centreline.
    pub grade: f64,
    /// Merlons on each parapet.
    pub merlons_per_side: usize,
    /// Centreline distance between neighbouring merlons.
    pub merlon_spacing: f64,
    /// Total wall width across both parapets.
    pub wall_width: f64,
    /// Walkway height above the wall foot.
    pub body_height: f64,
    /// Depth of the foundation below ground.
    pub foot_depth: f64,
    /// Parapet thickness.
    pub parapet_thickness: f64,
    /// Parapet height above the walkway.
    pub parapet_height: f64,
    /// Convex (rounded-top) merlon: width along the wall.
    pub convex_width: f64,
    /// Convex merlon: height of the straight part above the parapet top.
    pub convex_height: f64,
    /// Long bar merlon: width along the wall.
    pub bar_width: f64,
    /// Long bar merlon: height above the parapet top.
    pub bar_height: f64,
    /// Merlon thickness across the wall (both shapes).
    pub merlon_depth: f64,
    /// How far merlons sit into the parapet (hides the seam).
    pub merlon_sink: f64,
    /// Segments of the convex merlon's half-round top.
    pub arc_segments: usize,
    /// Bridge: distance of its axis from the wall centreline (outer side).
    pub bridge_offset: f64,
    /// Bridge: vault radius.
    pub vault_radius: f64,
    /// Bridge: half length along its span.
    pub bridge_half_span: f64,
    /// Bridge: depth through the vault.
    pub bridge_depth: f64,
    /// Bridge: springing height above the ground at its centre.
    pub springing_height: f64,
    /// Bridge: deck height above the ground at its centre.
    pub deck_height: f64,
    /// Grid step of the wall and bridge faces.
    pub wall_step: f64,
    /// Longest sub-triangle edge wanted on merlons.
    pub merlon_step: f64,
}

impl Layout {
    /// The layout of the demo scene.
    pub fn standard() -> Self {
        Self {
            radius: 45.0,
            grade: 0.08,
            merlons_per_side: 12,
            merlon_spacing: 1.6,
            wall_width: 4.6,
            body_height: 4.0,
            foot_depth: 0.4,
            parapet_thickness: 0.5,
            parapet_height: 0.75,
            convex_width: 0.7,
            convex_height: 0.55,
            bar_width: 1.2,
            bar_height: 0.5,
            merlon_depth: 0.44,
            merlon_sink: 0.01,
            arc_segments: 16,
            bridge_offset: 8.8,
            vault_radius: 1.5,
            bridge_half_span: 2.7,
            bridge_depth: 3.0,
            springing_height: 1.3,
            deck_height: 3.5,
            wall_step: 0.12,
            merlon_step: 0.12,
        }
    }

    /// Length of the wall along its centreline.
    pub fn length(&self) -> f64 {
        self.merlon_spacing * self.merlons_per_side as f64
    }

    /// Centreline position of merlon `index` (same on both sides).
    pub fn merlon_s(&self, index: usize) -> f64 {
        self.merlon_spacing * (index as f64 + 0.5)
    }

    /// Height of the parapet tops above the wall foot.
    pub fn parapet_top(&self) -> f64 {
        self.body_height + self.parapet_height
    }
}
