//! How far each pixel of a mask lies from the nearest change of mask value: the
//! boundary factor of a vote ([`super::VoteWeights`]).
//!
//! A pixel is an *edge* pixel when one of its four neighbours holds another value (the
//! image border is no edge). A pixel's distance is the Chebyshev distance in pixels to the
//! nearest edge pixel, capped (at [`super::BOUNDARY_PX`] for votes): edge pixels have 0,
//! their ring 1, and so on. Only the squares around edge pixels are written, each output row by one
//! task from the edge pixels of the rows within reach, so the cost follows the length of
//! the masks' outlines, not the photo's size.

use rayon::prelude::*;

/// Capped distances from the nearest change of mask value, one per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundaryDistance {
    width: usize,
    height: usize,
    cap: u8,
    distance: Vec<u8>,
}

impl BoundaryDistance {
    /// The distances of a `width × height` row-major mask, capped at `cap`.
    pub fn of(width: u32, height: u32, pixels: &[u16], cap: u8) -> Self {
        let (w, h) = (width as usize, height as usize);
        assert_eq!(pixels.len(), w * h, "one value per pixel");
        let reach = usize::from(cap);
        let row = |y: usize| &pixels[y * w..(y + 1) * w];
        // The edge pixels of each row; a row of one value between rows of that value (most
        // of a photo: masks cover little of it) has none, found by a vectorized compare.
        let edges: Vec<Vec<u32>> = (0..h)
            .into_par_iter()
            .map(|y| {
                let here = row(y);
                let up = (y > 0).then(|| row(y - 1));
                let down = (y + 1 < h).then(|| row(y + 1));
                let Some(&first) = here.first() else {
                    return Vec::new();
                };
                let uniform = |r: &[u16]| r.iter().all(|&v| v == first);
                if uniform(here) && up.is_none_or(uniform) && down.is_none_or(uniform) {
                    return Vec::new();
                }
                (0..w)
                    .filter(|&x| {
                        let v = here[x];
                        (x > 0 && here[x - 1] != v)
                            || (x + 1 < w && here[x + 1] != v)
                            || up.is_some_and(|u| u[x] != v)
                            || down.is_some_and(|d| d[x] != v)
                    })
                    .map(|x| x as u32)
                    .collect()
            })
            .collect();
        let mut distance = vec![cap; w * h];
        if w > 0 {
            distance.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
                let lo = y.saturating_sub(reach);
                let hi = (y + reach).min(h - 1);
                for (ey, xs) in edges.iter().enumerate().take(hi + 1).skip(lo) {
                    let dy = y.abs_diff(ey) as u8;
                    for &ex in xs {
                        let ex = ex as usize;
                        let x0 = ex.saturating_sub(reach);
                        let x1 = (ex + reach).min(w - 1);
                        for (x, d) in row[x0..=x1].iter_mut().enumerate() {
                            let dx = (x0 + x).abs_diff(ex) as u8;
                            *d = (*d).min(dx.max(dy));
                        }
                    }
                }
            });
        }
        Self {
            width: w,
            height: h,
            cap,
            distance,
        }
    }

    /// The distance of pixel `(x, y)` (the cap outside the mask).
    pub fn at(&self, x: usize, y: usize) -> u8 {
        if x < self.width && y < self.height {
            self.distance[y * self.width + x]
        } else {
            self.cap
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::evidence::BOUNDARY_PX;

    /// Against the definition, pixel by pixel: the Chebyshev distance to the nearest
    /// pixel with a differing four-neighbour, capped.
    #[test]
    fn distances_follow_the_definition() {
        let (w, h) = (37usize, 23usize);
        let mut rng = crate::util::rng::SplitMix64::new(5);
        let mut pixels = vec![0u16; w * h];
        // Two discs and a bar of other classes, and some speckle.
        for y in 0..h {
            for x in 0..w {
                let (fx, fy) = (x as f32, y as f32);
                if (fx - 9.0).powi(2) + (fy - 11.0).powi(2) < 36.0 {
                    pixels[y * w + x] = 2;
                } else if (fx - 26.0).powi(2) + (fy - 8.0).powi(2) < 20.0 {
                    pixels[y * w + x] = 3;
                } else if (16..19).contains(&y) && x > 20 {
                    pixels[y * w + x] = 5;
                }
                if rng.unit_f32() < 0.01 {
                    pixels[y * w + x] = 7;
                }
            }
        }
        let got = BoundaryDistance::of(w as u32, h as u32, &pixels, BOUNDARY_PX);
        let v = |x: usize, y: usize| pixels[y * w + x];
        let edge = |x: usize, y: usize| {
            (x > 0 && v(x - 1, y) != v(x, y))
                || (x + 1 < w && v(x + 1, y) != v(x, y))
                || (y > 0 && v(x, y - 1) != v(x, y))
                || (y + 1 < h && v(x, y + 1) != v(x, y))
        };
        for y in 0..h {
            for x in 0..w {
                let want = (0..h)
                    .flat_map(|ey| (0..w).map(move |ex| (ex, ey)))
                    .filter(|&(ex, ey)| edge(ex, ey))
                    .map(|(ex, ey)| x.abs_diff(ex).max(y.abs_diff(ey)))
                    .min()
                    .unwrap_or(usize::MAX)
                    .min(usize::from(BOUNDARY_PX)) as u8;
                assert_eq!(got.at(x, y), want, "pixel ({x}, {y})");
            }
        }
        let flat = BoundaryDistance::of(4, 3, &[1; 12], BOUNDARY_PX);
        assert_eq!(
            flat.at(0, 0),
            BOUNDARY_PX,
            "a single-valued mask has no boundary"
        );
        assert_eq!(flat.at(9, 9), BOUNDARY_PX);
    }
}
