//! Masks a few pixels off, as every segmenter's are: the ground-truth masks shifted,
//! or some classes dilated (a mask that bleeds over its border) or eroded (one that stops
//! short of it), for judging propagation on what users really give it.

use crate::model::LabelImage;

/// `mask` moved by `(dx, dy)` pixels; pixels moved in from outside are 0.
pub fn shifted(mask: &LabelImage, dx: i32, dy: i32) -> LabelImage {
    let (w, h) = (mask.width as i32, mask.height as i32);
    let values = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let (sx, sy) = (x - dx, y - dy);
            if (0..w).contains(&sx) && (0..h).contains(&sy) {
                mask.values[(sy * w + sx) as usize]
            } else {
                0
            }
        })
        .collect();
    LabelImage {
        values,
        ..mask.clone()
    }
}

/// `mask` with the regions of `classes` grown by `radius_px` (Chebyshev) over the pixels of
/// other values; where two grow into one pixel, the lower class id takes it.
pub fn dilated(mask: &LabelImage, classes: &[u16], radius_px: u32) -> LabelImage {
    let mut out = mask.clone();
    let r = radius_px as i32;
    let (w, h) = (mask.width as i32, mask.height as i32);
    for y in 0..h {
        for x in 0..w {
            let own = mask.values[(y * w + x) as usize];
            if classes.contains(&own) {
                continue;
            }
            let grown = window(x, y, r, w, h)
                .map(|(nx, ny)| mask.values[(ny * w + nx) as usize])
                .filter(|c| classes.contains(c))
                .min();
            if let Some(class) = grown {
                out.values[(y * w + x) as usize] = class;
            }
        }
    }
    out
}

/// `mask` with the regions of `classes` shrunk by `radius_px` (Chebyshev): a pixel of such a
/// class within that distance of another value takes the value of the nearest pixel of
/// another value (the surface around the patch).
pub fn eroded(mask: &LabelImage, classes: &[u16], radius_px: u32) -> LabelImage {
    let mut out = mask.clone();
    let (w, h) = (mask.width as i32, mask.height as i32);
    for y in 0..h {
        for x in 0..w {
            let own = mask.values[(y * w + x) as usize];
            if !classes.contains(&own) {
                continue;
            }
            let nearest = (1..=radius_px as i32).find_map(|r| {
                window(x, y, r, w, h)
                    .map(|(nx, ny)| mask.values[(ny * w + nx) as usize])
                    .find(|&c| c != own)
            });
            if let Some(value) = nearest {
                out.values[(y * w + x) as usize] = value;
            }
        }
    }
    out
}

/// The pixels within Chebyshev distance `r` of `(x, y)` inside a `w × h` image.
fn window(x: i32, y: i32, r: i32, w: i32, h: i32) -> impl Iterator<Item = (i32, i32)> {
    (y - r..=y + r)
        .filter(move |ny| (0..h).contains(ny))
        .flat_map(move |ny| {
            (x - r..=x + r)
                .filter(move |nx| (0..w).contains(nx))
                .map(move |nx| (nx, ny))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 9 × 7 mask of stone (1) with a 3 × 3 lichen (2) square at (3..6, 2..5).
    fn square() -> LabelImage {
        LabelImage {
            width: 9,
            height: 7,
            values: (0..63)
                .map(|i| {
                    let (x, y) = (i % 9, i / 9);
                    if (3..6).contains(&x) && (2..5).contains(&y) {
                        2
                    } else {
                        1
                    }
                })
                .collect(),
        }
    }

    fn count(mask: &LabelImage, class: u16) -> usize {
        mask.values.iter().filter(|&&v| v == class).count()
    }

    #[test]
    fn shifts_dilations_and_erosions_move_the_outline() {
        let mask = square();
        let moved = shifted(&mask, 2, -1);
        assert_eq!(moved.values[9 + 5], 2, "(5, 1) holds what (3, 2) held");
        assert_eq!(moved.values[9 + 4], 1);
        assert_eq!(moved.values[6 * 9 + 3], 0, "moved in from outside");
        assert_eq!(
            count(&dilated(&mask, &[2], 1), 2),
            25,
            "3 × 3 grows to 5 × 5"
        );
        assert_eq!(
            count(&eroded(&mask, &[2], 1), 2),
            1,
            "3 × 3 shrinks to its centre"
        );
        assert_eq!(count(&eroded(&mask, &[2], 2), 2), 0);
        assert_eq!(
            count(&eroded(&mask, &[2], 1), 1),
            62,
            "the band becomes stone"
        );
        assert_eq!(
            dilated(&mask, &[7], 2),
            mask,
            "absent classes change nothing"
        );
    }
}
