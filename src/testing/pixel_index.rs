//! Pixel ↔ point indices built by hand: points placed on chosen lines of sight of a camera
//! at the origin looking along +z (the identity pose), each shown by the pixel it is put in.

use crate::model::{Camera, NO_POINT, PixelIndex, PointCloud};

/// A hand-built index and the points it shows.
pub struct ShownPoints {
    world: Vec<[f64; 3]>,
    index: PixelIndex,
}

impl ShownPoints {
    /// An index of a `width × height` image that shows nothing yet.
    pub fn new(width: u32, height: u32) -> Self {
        let index = PixelIndex {
            width,
            height,
            cloud_len: 0,
            pixel_point: vec![NO_POINT; width as usize * height as usize],
            point_pixel: Vec::new(),
        };
        Self {
            world: Vec::new(),
            index,
        }
    }

    /// `index` over `cloud`, to show more points.
    pub fn extend(index: PixelIndex, cloud: &PointCloud) -> Self {
        let world = (0..cloud.len())
            .map(|i| cloud.world_position(i).into())
            .collect();
        Self { world, index }
    }

    /// Puts a point at depth `z` on `camera`'s line of sight through the image position
    /// `at`, shown by `pixel` (in place of what it showed).
    pub fn show(&mut self, camera: &Camera, pixel: [u32; 2], at: [f64; 2], z: f64) {
        let direction = camera.unproject(at).unwrap();
        let p = direction * (z / direction.z);
        let id = self.world.len() as u32;
        let pixel = pixel[1] * self.index.width + pixel[0];
        self.index.pixel_point[pixel as usize] = id;
        self.index.point_pixel.push((id, pixel));
        self.world.push([p.x, p.y, p.z]);
    }

    /// The index and the cloud of its points.
    pub fn finish(mut self) -> (PixelIndex, PointCloud) {
        self.index.cloud_len = self.world.len() as u64;
        (self.index, PointCloud::from_world_positions(&self.world))
    }
}
