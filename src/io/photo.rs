//! Photos on disk: decoding to RGB in the pixel grid a calibration refers to (as stored, or
//! turned by the EXIF orientation: [`PixelGrid`]) and a bounded cache of decoded photos,
//! so a project of hundreds of 20–45 MP photos never holds them all.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use image::{DynamicImage, ImageDecoder, ImageReader, RgbImage};

use crate::model::PixelGrid;

/// Decodes an image file to RGB8 in `grid`; the error says why (without the path, which
/// the caller adds).
pub fn decode_photo(path: &Path, grid: PixelGrid) -> Result<RgbImage, String> {
    let mut decoder = open_decoder(path)?;
    let orientation = decoder.orientation().map_err(|e| e.to_string())?;
    let mut image = DynamicImage::from_decoder(decoder).map_err(|e| e.to_string())?;
    if grid == PixelGrid::Upright {
        image.apply_orientation(orientation);
    }
    Ok(image.into_rgb8())
}

/// A photo file's size as stored and once turned upright by its EXIF orientation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PhotoSize {
    /// (width, height) of the pixels as stored.
    pub stored: (u32, u32),
    /// (width, height) once turned upright.
    pub upright: (u32, u32),
    /// Whether the orientation turns or flips the pixels at all.
    pub oriented: bool,
}

/// The size of an image file, from its header only; errors as [`decode_photo`].
pub fn photo_dimensions(path: &Path) -> Result<PhotoSize, String> {
    use image::metadata::Orientation::*;
    let mut decoder = open_decoder(path)?;
    let (w, h) = decoder.dimensions();
    let orientation = decoder.orientation().unwrap_or(NoTransforms);
    let swaps = matches!(
        orientation,
        Rotate90 | Rotate270 | Rotate90FlipH | Rotate270FlipH
    );
    Ok(PhotoSize {
        stored: (w, h),
        upright: if swaps { (h, w) } else { (w, h) },
        oriented: orientation != NoTransforms,
    })
}

fn open_decoder(path: &Path) -> Result<impl ImageDecoder, String> {
    ImageReader::open(path)
        .map_err(|e| e.to_string())?
        .with_guessed_format()
        .map_err(|e| e.to_string())?
        .into_decoder()
        .map_err(|e| e.to_string())
}

/// Decoded photos kept in memory up to a byte budget, least recently used first out.
/// Shared between threads (the UI and its workers decode through one cache).
#[derive(Debug)]
pub struct PhotoCache {
    budget_bytes: usize,
    entries: Mutex<VecDeque<(PathBuf, PixelGrid, Arc<RgbImage>)>>,
}

impl PhotoCache {
    /// A cache holding at most `budget_bytes` of pixels (the photo in use is always kept,
    /// even when it alone is larger).
    pub fn new(budget_bytes: usize) -> Self {
        Self {
            budget_bytes,
            entries: Mutex::new(VecDeque::new()),
        }
    }

    /// The photo at `path` in `grid`, decoded now unless it is cached; the error is the
    /// reason, without the path.
    pub fn get(&self, path: &Path, grid: PixelGrid) -> Result<Arc<RgbImage>, String> {
        if let Some(hit) = self.lookup(path, grid) {
            return Ok(hit);
        }
        // Decoded outside the lock: other photos stay available meanwhile.
        let pixels = Arc::new(decode_photo(path, grid)?);
        let mut entries = self.lock();
        entries.retain(|(p, g, _)| (p.as_path(), *g) != (path, grid));
        entries.push_front((path.to_owned(), grid, Arc::clone(&pixels)));
        let mut total: usize = entries.iter().map(|(_, _, p)| bytes_of(p)).sum();
        while total > self.budget_bytes && entries.len() > 1 {
            if let Some((_, _, evicted)) = entries.pop_back() {
                total -= bytes_of(&evicted);
            }
        }
        Ok(pixels)
    }

    /// The cached photo at `path` in `grid`, moved to the front, if any.
    pub fn lookup(&self, path: &Path, grid: PixelGrid) -> Option<Arc<RgbImage>> {
        let mut entries = self.lock();
        let at = entries
            .iter()
            .position(|(p, g, _)| (p.as_path(), *g) == (path, grid))?;
        let entry = entries.remove(at)?;
        let pixels = Arc::clone(&entry.2);
        entries.push_front(entry);
        Some(pixels)
    }

    /// Whether the photo at `path` in `grid` is held (without marking it used).
    pub fn contains(&self, path: &Path, grid: PixelGrid) -> bool {
        self.lock()
            .iter()
            .any(|(p, g, _)| (p.as_path(), *g) == (path, grid))
    }

    /// Photos held now.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    /// Whether no photo is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, VecDeque<(PathBuf, PixelGrid, Arc<RgbImage>)>> {
        self.entries.lock().unwrap_or_else(|e| e.into_inner())
    }
}

fn bytes_of(image: &RgbImage) -> usize {
    image.as_raw().len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    const STORED: PixelGrid = PixelGrid::Stored;

    #[test]
    fn the_cache_keeps_recent_photos_within_its_budget() {
        let dir = crate::testing::scratch::dir("photo-cache");
        let paths: Vec<PathBuf> = (0..3u8)
            .map(|i| {
                let path = dir.join(format!("p{i}.png"));
                RgbImage::from_pixel(10, 10, Rgb([i, 0, 0]))
                    .save(&path)
                    .unwrap();
                path
            })
            .collect();
        // 300 bytes per photo: two fit in 650.
        let cache = PhotoCache::new(650);
        assert_eq!(
            cache.get(&paths[0], STORED).unwrap().get_pixel(0, 0).0,
            [0, 0, 0]
        );
        cache.get(&paths[1], STORED).unwrap();
        assert!(
            cache.lookup(&paths[0], STORED).is_some(),
            "0 is now the most recent"
        );
        cache.get(&paths[2], STORED).unwrap();
        assert_eq!(cache.len(), 2);
        assert!(
            cache.lookup(&paths[1], STORED).is_none(),
            "the least recent went out"
        );
        assert!(
            cache.lookup(&paths[0], STORED).is_some() && cache.lookup(&paths[2], STORED).is_some()
        );
        let tiny = PhotoCache::new(1);
        tiny.get(&paths[0], STORED).unwrap();
        assert_eq!(tiny.len(), 1, "the photo in use stays even over budget");
        assert!(cache.get(&dir.join("missing.png"), STORED).is_err());
    }
}
