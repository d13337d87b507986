//! Terrestrial laser-scanner set-ups (seed 001): where each scan was taken and which points
//! of the scene's cloud it measured, so panoramas can be synthesized from the scanner's
//! own optic centre.

use std::ops::Range;

use super::Pose;

/// One scanner set-up of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanStation {
    /// The scan's name (E57 `name`, else the file stem and its index), unique in the scene.
    pub name: String,
    /// `x_scanner = R · x_world + t`: the scanner frame has its origin at the optic centre
    /// and z up, the frame of the equirectangular camera model (`camera/equirect.rs`).
    pub scanner_from_world: Pose,
    /// The scan's points: a contiguous range of the scene's cloud.
    pub points: Range<usize>,
    /// Rows and columns of the scan's angular grid, when the file stores one.
    pub grid: Option<ScanGrid>,
}

/// The size of a structured scan's row/column grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScanGrid {
    /// Rows (elevation steps).
    pub rows: u32,
    /// Columns (azimuth steps).
    pub columns: u32,
}
