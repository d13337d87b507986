//! Seed 001's bi-directional pixel ↔ point mapping for the photo on screen.
//!
//! Every cloud point is projected into the photo; a depth buffer of `cell_px`-sized cells
//! keeps the nearest point per cell (the visible one: points behind a nearer surface lose).
//! Pixel → point is the winner of the pixel's cell (or the nearest winner in the 3 × 3
//! cells around it); point → pixel is simply the camera projection. The winners also
//! draw the "projected points" overlay.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, channel};

use crate::model::{Camera, PointCloud, Scene};

/// The visible point of each cell of one photo.
#[derive(Clone, Debug)]
pub struct PixelMap {
    /// Cell side in pixels.
    pub cell_px: u32,
    cols: u32,
    rows: u32,
    /// Per cell: the nearest point's index, or `u32::MAX`.
    winner: Vec<u32>,
    /// Per cell: that point's range (distance to the camera centre).
    depth: Vec<f32>,
    /// Per cell: the winner's exact pixel.
    pixel: Vec<[f32; 2]>,
}

impl PixelMap {
    /// Builds the map of photo `image` of `scene` (cells of `cell_px`) on a worker thread,
    /// since it projects the whole cloud; `wake` is called when it is ready. `None` when
    /// the scene has no cloud or the photo does not exist.
    pub fn build_in_background(
        scene: Arc<Scene>,
        image: usize,
        cell_px: u32,
        wake: impl Fn() + Send + 'static,
    ) -> Option<Receiver<PixelMap>> {
        scene.cloud.as_ref()?;
        scene.images.get(image)?;
        let (tx, rx) = channel();
        let work = move || {
            if let (Some(cloud), Some(photo)) = (&scene.cloud, scene.images.get(image)) {
                let _ = tx.send(Self::build(cloud, &photo.camera, cell_px));
            }
            wake();
        };
        std::thread::Builder::new()
            .name("ashlar-pixel-map".into())
            .spawn(work)
            .ok()?;
        Some(rx)
    }

    /// Projects `cloud` into `camera` with cells of `cell_px` pixels.
    pub fn build(cloud: &PointCloud, camera: &Camera, cell_px: u32) -> Self {
        let cell_px = cell_px.max(1);
        let cols = camera.width.div_ceil(cell_px).max(1);
        let rows = camera.height.div_ceil(cell_px).max(1);
        let n = cols as usize * rows as usize;
        let mut map = Self {
            cell_px,
            cols,
            rows,
            winner: vec![u32::MAX; n],
            depth: vec![f32::INFINITY; n],
            pixel: vec![[0.0; 2]; n],
        };
        let projector = camera.projector().with_origin(&cloud.origin);
        for (i, p) in cloud.positions.iter().enumerate() {
            let Some([u, v, range]) = projector.project_local_f32(*p) else {
                continue;
            };
            let (c, r) = ((u as u32) / cell_px, (v as u32) / cell_px);
            if c >= cols || r >= rows {
                continue;
            }
            let k = r as usize * cols as usize + c as usize;
            if range < map.depth[k] {
                map.depth[k] = range;
                map.winner[k] = i as u32;
                map.pixel[k] = [u, v];
            }
        }
        map
    }

    /// The visible point nearest to pixel `(x, y)` within one cell, if any.
    pub fn point_at(&self, x: f32, y: f32) -> Option<u32> {
        if x < 0.0 || y < 0.0 {
            return None;
        }
        let (c, r) = (x as u32 / self.cell_px, y as u32 / self.cell_px);
        let mut best: Option<(f32, u32)> = None;
        for dr in -1i64..=1 {
            for dc in -1i64..=1 {
                let (cc, rr) = (i64::from(c) + dc, i64::from(r) + dr);
                if cc < 0 || rr < 0 || cc >= i64::from(self.cols) || rr >= i64::from(self.rows) {
                    continue;
                }
                let k = rr as usize * self.cols as usize + cc as usize;
                if self.winner[k] == u32::MAX {
                    continue;
                }
                let [u, v] = self.pixel[k];
                let d = (u - x).powi(2) + (v - y).powi(2);
                if d <= (self.cell_px as f32).powi(2) && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, self.winner[k]));
                }
            }
        }
        best.map(|(_, i)| i)
    }

    /// The visible points and their pixels (for the overlay).
    pub fn visible(&self) -> impl Iterator<Item = (u32, [f32; 2])> + '_ {
        self.winner
            .iter()
            .zip(&self.pixel)
            .filter(|(w, _)| **w != u32::MAX)
            .map(|(w, p)| (*w, *p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Pose;
    use crate::model::camera::test_support::pinhole;

    #[test]
    fn the_nearer_point_wins_and_lookup_finds_it() {
        // A pinhole camera at the origin looking along +z, f = 100 px, principal point at
        // the centre of a 200 × 100 image: (x, y, z) projects to (100 + 100 x/z, 50 + 100 y/z).
        let camera = pinhole((200, 100), 100.0, [100.0, 50.0], Pose::identity());
        let cloud = PointCloud::from_world_positions(&[
            [0.2, 0.1, 2.0],  // → (110, 55), far
            [0.1, 0.05, 1.0], // → (110, 55), near: hides the first
            [-0.5, 0.0, 1.0], // → (50, 50)
            [0.0, 0.0, -1.0], // behind the camera
        ]);
        let map = PixelMap::build(&cloud, &camera, 4);
        assert_eq!(map.point_at(110.0, 55.0), Some(1));
        assert_eq!(map.point_at(51.0, 50.0), Some(2));
        assert_eq!(map.point_at(150.0, 20.0), None);
        assert_eq!(map.visible().count(), 2);
        let back = camera.project(&cloud.world_position(2)).unwrap();
        assert!((back[0] - 50.0).abs() < 1e-6 && (back[1] - 50.0).abs() < 1e-6);
    }
}
