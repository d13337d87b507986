//! 63-bit Morton (Z-order) keys of 21-bit cell coordinates.
//!
//! Interleaving the bits of x, y, z puts every cube of `2^j × 2^j × 2^j` cells that is
//! aligned to a multiple of `2^j` on one contiguous key range `[c << 3j, (c + 1) << 3j)`,
//! so one sorted array answers queries at every coarser level by binary search.

/// Bits per axis.
pub const BITS: u32 = 21;

/// Largest coordinate per axis.
pub const MAX_COORD: u32 = (1 << BITS) - 1;

/// Spreads the low 21 bits of `v` to every third bit.
fn spread(v: u32) -> u64 {
    let mut x = u64::from(v & MAX_COORD);
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

/// Gathers every third bit of `x` back into a 21-bit value.
fn compact(x: u64) -> u32 {
    let mut x = x & 0x1249_2492_4924_9249;
    x = (x ^ (x >> 2)) & 0x10c3_0c30_c30c_30c3;
    x = (x ^ (x >> 4)) & 0x100f_00f0_0f00_f00f;
    x = (x ^ (x >> 8)) & 0x001f_0000_ff00_00ff;
    x = (x ^ (x >> 16)) & 0x001f_0000_0000_ffff;
    x = (x ^ (x >> 32)) & 0x0000_0000_001f_ffff;
    x as u32
}

/// The Morton key of cell `[x, y, z]` (each at most [`MAX_COORD`]).
pub fn encode(cell: [u32; 3]) -> u64 {
    spread(cell[0]) | spread(cell[1]) << 1 | spread(cell[2]) << 2
}

/// The coordinates, within its level-`level` cell, of the fine cell with Morton key
/// `key`: the key's low `3 × level` bits, de-interleaved one level at a time (cheaper
/// than [`decode`] for the few levels region growing uses).
pub fn decode_low(key: u64, level: u32) -> [u32; 3] {
    let mut c = [0; 3];
    for bit in 0..level.min(BITS) {
        let triple = key >> (3 * bit);
        for (a, c) in c.iter_mut().enumerate() {
            *c |= ((triple >> a) as u32 & 1) << bit;
        }
    }
    c
}

/// The cell coordinates of a Morton key.
pub fn decode(key: u64) -> [u32; 3] {
    [compact(key), compact(key >> 1), compact(key >> 2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_bits_give_the_coordinates_within_the_coarse_cell() {
        for cell in [[0, 0, 0], [5, 6, 7], [MAX_COORD, 3, 1_000_001], [77, 12, 9]] {
            let key = encode(cell);
            for level in 0..5 {
                let within = cell.map(|c| c & ((1 << level) - 1));
                assert_eq!(decode_low(key, level), within, "{cell:?} level {level}");
            }
        }
    }

    #[test]
    fn round_trips_and_orders_coarse_cells_contiguously() {
        for cell in [
            [0, 0, 0],
            [1, 2, 3],
            [MAX_COORD, 0, 77],
            [123_456, 654_321, 2],
        ] {
            assert_eq!(decode(encode(cell)), cell);
        }
        // Bit 0 of x, bit 0 of y, bit 0 of z are the three lowest key bits.
        assert_eq!(encode([1, 0, 0]), 1);
        assert_eq!(encode([0, 1, 0]), 2);
        assert_eq!(encode([0, 0, 1]), 4);
        // All 8 children of coarse cell (3, 1, 2) at level 1 share key >> 3.
        let parent = encode([3, 1, 2]);
        for dx in 0..2 {
            for dy in 0..2 {
                for dz in 0..2 {
                    assert_eq!(encode([6 + dx, 2 + dy, 4 + dz]) >> 3, parent);
                }
            }
        }
    }
}
