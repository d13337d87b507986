//! Nearest-neighbour fill of the pixels no point fell in.

use rayon::prelude::*;

use crate::model::NO_POINT;

/// Gives each empty pixel the value of the nearest non-empty pixel within `radius` pixels
/// (Euclidean distance between pixel centres; ties to the first in row-major order of
/// the neighbourhood), wrapping around the left and right edges when `wrap` (a full
/// panorama). Pixels with no such neighbour stay [`NO_POINT`].
pub fn fill_nearest(pixels: &mut [u32], width: u32, height: u32, radius: u32, wrap: bool) {
    if radius == 0 {
        return;
    }
    let (w, h, r) = (width as i64, height as i64, i64::from(radius));
    // Neighbour offsets by distance, so the first hit is the nearest.
    let mut offsets: Vec<(i64, i64)> = (-r..=r)
        .flat_map(|dy| (-r..=r).map(move |dx| (dx, dy)))
        .filter(|&(dx, dy)| (dx, dy) != (0, 0) && dx * dx + dy * dy <= r * r)
        .collect();
    offsets.sort_by_key(|&(dx, dy)| (dx * dx + dy * dy, dy, dx));
    // Read from a copy: a pixel filled in this pass must not feed its neighbours.
    let source = pixels.to_vec();
    pixels
        .par_chunks_mut(width as usize)
        .enumerate()
        .for_each(|(row, out)| {
            let y = row as i64;
            for (x, value) in out.iter_mut().enumerate() {
                if *value != NO_POINT {
                    continue;
                }
                let x = x as i64;
                *value = offsets
                    .iter()
                    .find_map(|&(dx, dy)| {
                        let (mut nx, ny) = (x + dx, y + dy);
                        if !(0..h).contains(&ny) {
                            return None;
                        }
                        if wrap {
                            nx = nx.rem_euclid(w);
                        } else if !(0..w).contains(&nx) {
                            return None;
                        }
                        let v = source[(ny * w + nx) as usize];
                        (v != NO_POINT).then_some(v)
                    })
                    .unwrap_or(NO_POINT);
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    const E: u32 = NO_POINT;

    #[test]
    fn empty_pixels_take_the_nearest_value_within_the_radius() {
        // 7 × 1: values at 0 and 6, radius 2: pixels 1–2 take 10, 4–5 take 60, 3 stays empty.
        let mut row = vec![10, E, E, E, E, E, 60];
        fill_nearest(&mut row, 7, 1, 2, false);
        assert_eq!(row, vec![10, 10, 10, E, 60, 60, 60]);
    }

    #[test]
    fn a_panorama_wraps_around_its_seam() {
        let mut row = vec![E, E, E, E, 5];
        fill_nearest(&mut row, 5, 1, 1, true);
        assert_eq!(
            row,
            vec![5, E, E, 5, 5],
            "pixel 0 is beside pixel 4 across the seam"
        );
        let mut flat = vec![E, E, E, E, 5];
        fill_nearest(&mut flat, 5, 1, 1, false);
        assert_eq!(flat, vec![E, E, E, 5, 5]);
    }

    #[test]
    fn the_nearer_neighbour_wins_over_a_diagonal_one() {
        // 3 × 3 with the centre empty: the direct neighbour above (1 px) beats the corner.
        let mut grid = vec![7, 8, E, E, E, E, E, E, E];
        fill_nearest(&mut grid, 3, 3, 1, false);
        assert_eq!(grid[4], 8);
    }
}
