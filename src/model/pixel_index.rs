//! The exact pixel ↔ point correspondence of an image synthesized from a scan (seed 001
//! §3.1): which cloud point each pixel shows, and which pixel each point fell in.

/// Where the index of the image with key `key` lives in an index folder (`KEY.pxi`), for
/// the writer and the scene that looks it up alike.
pub fn pixel_index_file(dir: &std::path::Path, key: &str) -> std::path::PathBuf {
    dir.join(format!("{key}.pxi"))
}

/// The pixel value of [`PixelIndex::pixel_point`] for a pixel that shows no point.
pub const NO_POINT: u32 = u32::MAX;

/// Both directions of an image's pixel ↔ point correspondence.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PixelIndex {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Number of points of the cloud the ids refer to (checked when a scene loads it).
    pub cloud_len: u64,
    /// Per pixel (row-major): the cloud index of the point it shows — the nearest point
    /// that fell in it, else, within the fill radius, the point of the nearest pixel that
    /// had one — or [`NO_POINT`].
    pub pixel_point: Vec<u32>,
    /// Every point that fell in the image, as `(cloud index, pixel)` sorted by point, the
    /// pixel row-major (`row · width + col`).
    pub point_pixel: Vec<(u32, u32)>,
}

impl PixelIndex {
    /// The point pixel `(col, row)` shows.
    pub fn point_at(&self, col: u32, row: u32) -> Option<u32> {
        let i = row as usize * self.width as usize + col as usize;
        self.pixel_point.get(i).copied().filter(|&p| p != NO_POINT)
    }

    /// The pixel `(col, row)` that `point` fell in, if it fell in the image.
    pub fn pixel_of(&self, point: u32) -> Option<(u32, u32)> {
        let at = self
            .point_pixel
            .binary_search_by_key(&point, |&(p, _)| p)
            .ok()?;
        let pixel = self.point_pixel[at].1;
        Some((pixel % self.width, pixel / self.width))
    }
}
