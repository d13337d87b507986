//! A picture as a grid of textures, each within the GPU's texture-size limit, so that a
//! photo wider or taller than the limit (a 45 MP photo is 8256 px wide; many GPUs stop at
//! 8192) is shown at full resolution instead of refused.

use egui::{Color32, ColorImage, Pos2, Rect, TextureHandle, TextureOptions};

/// The tiles of a `width × height` picture for textures of at most `max_side` pixels a
/// side: `(origin, size)` in pixels, row by row, covering it exactly once.
pub fn tile_grid(width: usize, height: usize, max_side: usize) -> Vec<([usize; 2], [usize; 2])> {
    let side = max_side.max(1);
    let mut tiles = Vec::new();
    for y in (0..height).step_by(side) {
        for x in (0..width).step_by(side) {
            tiles.push(([x, y], [side.min(width - x), side.min(height - y)]));
        }
    }
    tiles
}

/// One texture of the grid.
struct Tile {
    handle: TextureHandle,
    origin: [usize; 2],
    size: [usize; 2],
}

/// A picture uploaded as tiles ([`tile_grid`]).
pub struct TiledTexture {
    tiles: Vec<Tile>,
    size: [usize; 2],
    options: TextureOptions,
}

/// The pixels of `tile` of a `width`-wide picture with `channels` bytes per pixel.
fn crop(
    pixels: &[u8],
    width: usize,
    channels: usize,
    origin: [usize; 2],
    size: [usize; 2],
) -> Vec<u8> {
    let mut out = Vec::with_capacity(size[0] * size[1] * channels);
    for row in origin[1]..origin[1] + size[1] {
        let start = (row * width + origin[0]) * channels;
        out.extend_from_slice(&pixels[start..start + size[0] * channels]);
    }
    out
}

fn color_image(pixels: &[u8], size: [usize; 2], channels: usize) -> ColorImage {
    if channels == 3 {
        ColorImage::from_rgb(size, pixels)
    } else {
        ColorImage::from_rgba_unmultiplied(size, pixels)
    }
}

impl TiledTexture {
    /// Uploads a `size` picture of RGB (`channels` 3) or RGBA (4) bytes, row-major, in
    /// tiles within the context's texture limit.
    pub fn new(
        ctx: &egui::Context,
        name: &str,
        size: [usize; 2],
        pixels: &[u8],
        channels: usize,
        options: TextureOptions,
    ) -> Self {
        let max_side = ctx.input(|i| i.max_texture_side);
        let tiles = tile_grid(size[0], size[1], max_side)
            .into_iter()
            .enumerate()
            .map(|(k, (origin, tile))| {
                let image = color_image(
                    &crop(pixels, size[0], channels, origin, tile),
                    tile,
                    channels,
                );
                Tile {
                    handle: ctx.load_texture(format!("{name} #{k}"), image, options),
                    origin,
                    size: tile,
                }
            })
            .collect();
        Self {
            tiles,
            size,
            options,
        }
    }

    /// Replaces the pixels (same size and channels as at creation), tile by tile.
    pub fn set(&mut self, pixels: &[u8], channels: usize) {
        for tile in &mut self.tiles {
            let image = color_image(
                &crop(pixels, self.size[0], channels, tile.origin, tile.size),
                tile.size,
                channels,
            );
            tile.handle.set(image, self.options);
        }
    }

    /// How many textures the picture takes.
    pub fn tile_count(&self) -> usize {
        self.tiles.len()
    }

    /// Paints the picture into `rect` (the whole picture's place on screen).
    pub fn paint(&self, painter: &egui::Painter, rect: Rect) {
        let scale = egui::vec2(
            rect.width() / self.size[0].max(1) as f32,
            rect.height() / self.size[1].max(1) as f32,
        );
        let uv = Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
        for tile in &self.tiles {
            let min = rect.min
                + egui::vec2(
                    tile.origin[0] as f32 * scale.x,
                    tile.origin[1] as f32 * scale.y,
                );
            let tile_rect = Rect::from_min_size(
                min,
                egui::vec2(tile.size[0] as f32 * scale.x, tile.size[1] as f32 * scale.y),
            );
            painter.image(tile.handle.id(), tile_rect, uv, Color32::WHITE);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_the_picture_once_within_the_limit() {
        // A 45 MP photo on a GPU limited to 8192 px: two columns, one row.
        let tiles = tile_grid(8256, 5504, 8192);
        assert_eq!(tiles, vec![([0, 0], [8192, 5504]), ([8192, 0], [64, 5504])]);
        for (w, h, side) in [(10, 7, 3), (9, 9, 3), (1, 1, 8), (17, 2, 5)] {
            let tiles = tile_grid(w, h, side);
            let mut covered = vec![0u8; w * h];
            for ([x, y], [tw, th]) in tiles {
                assert!(tw <= side && th <= side && tw > 0 && th > 0);
                for r in y..y + th {
                    for c in x..x + tw {
                        covered[r * w + c] += 1;
                    }
                }
            }
            assert!(covered.iter().all(|&n| n == 1), "{w}×{h} by {side}");
        }
    }

    #[test]
    fn a_crop_is_the_tile_s_pixels_row_by_row() {
        // A 3 × 2 RGB picture whose red byte is the pixel index.
        let pixels: Vec<u8> = (0..6).flat_map(|i| [i, 0, 0]).collect();
        assert_eq!(
            crop(&pixels, 3, 3, [1, 0], [2, 2]),
            [1, 0, 0, 2, 0, 0, 4, 0, 0, 5, 0, 0]
        );
    }
}
