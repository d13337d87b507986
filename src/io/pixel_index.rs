//! `.pxi` files: a synthesized image's pixel ↔ point index ([`PixelIndex`]), saved beside
//! the image by `ashlar panoramas` and read by every command that maps masks to points.
//!
//! Little-endian: the magic `ASHLARPX`, `u32` version (1), `u32` width, `u32` height,
//! `u64` cloud length, `u64` pair count; then `width · height` `u32` point ids (row-major,
//! `u32::MAX` for none); then the pairs, `u32` point and `u32` pixel each, by point.

use std::io::{Read, Write};
use std::path::Path;

use super::{FormatError, write_atomically};
use crate::model::{NO_POINT, PixelIndex, Scene, SceneImage};

const MAGIC: &[u8; 8] = b"ASHLARPX";
const VERSION: u32 = 1;
const HEADER_BYTES: u64 = 8 + 4 + 4 + 4 + 8 + 8;

/// Writes `index` to `path` atomically.
pub fn write_pixel_index(path: &Path, index: &PixelIndex) -> Result<(), FormatError> {
    write_atomically(path, |out| {
        out.write_all(MAGIC)?;
        for v in [VERSION, index.width, index.height] {
            out.write_all(&v.to_le_bytes())?;
        }
        out.write_all(&index.cloud_len.to_le_bytes())?;
        out.write_all(&(index.point_pixel.len() as u64).to_le_bytes())?;
        for p in &index.pixel_point {
            out.write_all(&p.to_le_bytes())?;
        }
        for (point, pixel) in &index.point_pixel {
            out.write_all(&point.to_le_bytes())?;
            out.write_all(&pixel.to_le_bytes())?;
        }
        Ok(())
    })
}

/// Reads an index file, checking its size and every id against its own header.
pub fn read_pixel_index(path: &Path) -> Result<PixelIndex, FormatError> {
    let bytes = std::fs::read(path).map_err(|e| FormatError::io(path, &e))?;
    let mut reader: &[u8] = &bytes;
    let mut take = |n: usize, what: &str| -> Result<&[u8], FormatError> {
        let offset = (bytes.len() - reader.len()) as u64;
        if reader.len() < n {
            return Err(FormatError::byte(
                path,
                offset,
                format!("file ends inside {what}"),
            ));
        }
        let (head, rest) = reader.split_at(n);
        reader = rest;
        Ok(head)
    };
    if take(8, "the magic")? != MAGIC {
        return Err(FormatError::byte(
            path,
            0,
            "not an Ashlar pixel index (bad magic)",
        ));
    }
    let u32_at = |b: &[u8]| u32::from_le_bytes(b.try_into().expect("4 bytes"));
    let u64_at = |b: &[u8]| u64::from_le_bytes(b.try_into().expect("8 bytes"));
    let version = u32_at(take(4, "the header")?);
    if version != VERSION {
        return Err(FormatError::byte(
            path,
            8,
            format!("version {version}, expected {VERSION}"),
        ));
    }
    let width = u32_at(take(4, "the header")?);
    let height = u32_at(take(4, "the header")?);
    let cloud_len = u64_at(take(8, "the header")?);
    let pairs = u64_at(take(8, "the header")?);
    let pixels = u64::from(width) * u64::from(height);
    let expected = HEADER_BYTES + 4 * pixels + 8 * pairs;
    if bytes.len() as u64 != expected {
        return Err(FormatError::file(
            path,
            format!(
                "{} bytes, but a {width}×{height} index with {pairs} points has {expected}",
                bytes.len()
            ),
        ));
    }
    let mut words = || {
        let mut b = [0u8; 4];
        reader.read_exact(&mut b).expect("size checked");
        u32::from_le_bytes(b)
    };
    let pixel_point: Vec<u32> = (0..pixels).map(|_| words()).collect();
    let point_pixel: Vec<(u32, u32)> = (0..pairs).map(|_| (words(), words())).collect();
    let bad_point = |p: u32| p != NO_POINT && u64::from(p) >= cloud_len;
    if let Some(k) = pixel_point.iter().position(|&p| bad_point(p)) {
        return Err(FormatError::byte(
            path,
            HEADER_BYTES + 4 * k as u64,
            format!("point {} of a {cloud_len}-point cloud", pixel_point[k]),
        ));
    }
    let sorted = point_pixel.windows(2).all(|w| w[0].0 < w[1].0);
    if let Some(k) = point_pixel
        .iter()
        .position(|&(p, px)| u64::from(p) >= cloud_len || u64::from(px) >= pixels)
        .or((!sorted).then_some(0))
    {
        return Err(FormatError::byte(
            path,
            HEADER_BYTES + 4 * pixels + 8 * k as u64,
            "a point/pixel pair out of range or out of order",
        ));
    }
    Ok(PixelIndex {
        width,
        height,
        cloud_len,
        pixel_point,
        point_pixel,
    })
}

/// The index of one image of `scene`, when the scene has one for it, checked against the
/// image's size and the length of the cloud its point ids refer to (a cloud replaced
/// since `ashlar panoramas` wrote it is refused).
pub fn read_scene_image_index(
    scene: &Scene,
    image: &SceneImage,
    cloud_len: usize,
) -> Result<Option<PixelIndex>, FormatError> {
    let Some(path) = scene.pixel_index_path(image) else {
        return Ok(None);
    };
    let index = read_pixel_index(&path)?;
    let camera = &image.camera;
    if (index.width, index.height) != (camera.width, camera.height) {
        return Err(FormatError::file(
            &path,
            format!(
                "the index is {}×{} but its image is {}×{}",
                index.width, index.height, camera.width, camera.height
            ),
        ));
    }
    if index.cloud_len != cloud_len as u64 {
        return Err(FormatError::file(
            &path,
            format!(
                "the index refers to a {}-point cloud, the scene's has {cloud_len} (was the \
                 cloud replaced?)",
                index.cloud_len
            ),
        ));
    }
    Ok(Some(index))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::scratch;

    fn sample() -> PixelIndex {
        PixelIndex {
            width: 3,
            height: 2,
            cloud_len: 10,
            pixel_point: vec![4, NO_POINT, 9, 4, 0, NO_POINT],
            point_pixel: vec![(0, 4), (4, 0), (9, 2)],
        }
    }

    #[test]
    fn an_index_round_trips_and_damage_is_named() {
        let dir = scratch::dir("pixel_index");
        let path = dir.join("a.pxi");
        write_pixel_index(&path, &sample()).unwrap();
        assert_eq!(read_pixel_index(&path).unwrap(), sample());
        assert_eq!(read_pixel_index(&path).unwrap().pixel_of(9), Some((2, 0)));

        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        let e = read_pixel_index(&path).unwrap_err().to_string();
        assert!(e.contains("bytes") && e.contains("a.pxi"), "{e}");

        let mut wrong = sample();
        wrong.pixel_point[2] = 10;
        write_pixel_index(&path, &wrong).unwrap();
        let e = read_pixel_index(&path).unwrap_err().to_string();
        assert!(e.contains("point 10 of a 10-point cloud"), "{e}");
    }
}
