//! What a point cloud reader tells its caller while it reads: the share read, for a
//! progress bar, and a sample of the points decoded so far, so the app can draw the cloud
//! while a 50 M-point LAZ is still being decompressed.
//!
//! Every reader takes the same sample: the points whose index in the cloud being read (the
//! file's order; an E57 folder's files one after the other, without the points that have
//! no position) is a multiple of [`preview_stride`], handed over in that order as they are
//! decoded.

use std::ops::Range;

/// Hears a point cloud read as it goes. A plain `FnMut(f32)` is a listener that wants the
/// progress only.
pub trait ReadListener {
    /// `fraction` (0..=1) of the read is done.
    fn progress(&mut self, fraction: f32);

    /// How many points the listener wants for a preview of the whole cloud (0, the
    /// default: none).
    fn preview_budget(&self) -> usize {
        0
    }

    /// Points just decoded, every `stride`-th of the file ([`preview_stride`]), in world
    /// coordinates, with their colours when the file has them.
    fn preview(&mut self, _world: &[[f64; 3]], _colors: Option<&[[u8; 3]]>) {}
}

impl<F: FnMut(f32)> ReadListener for F {
    fn progress(&mut self, fraction: f32) {
        self(fraction);
    }
}

/// The stride that samples at most `budget` of `total` points; `None` for no preview.
pub fn preview_stride(total: usize, budget: usize) -> Option<usize> {
    (budget > 0).then(|| total.div_ceil(budget).max(1))
}

/// The file indices of `range` in the sample of `stride`.
pub fn sampled(range: Range<usize>, stride: usize) -> impl Iterator<Item = usize> {
    (range.start.next_multiple_of(stride)..range.end).step_by(stride)
}

/// Hands `listener` the sample among points `range` of a file, when it wants one:
/// `point(i)` gives file point `i`'s world position and colour.
pub fn preview_range(
    listener: &mut dyn ReadListener,
    total: usize,
    range: Range<usize>,
    point: impl Fn(usize) -> ([f64; 3], Option<[u8; 3]>),
) {
    if let Some(stride) = preview_stride(total, listener.preview_budget()) {
        hand_sample(listener, stride, range, point);
    }
}

/// Hands `listener` the points of `range` in the sample of `stride` (`point(i)`: point
/// `i`'s world position and colour), when there are any.
pub fn hand_sample(
    listener: &mut dyn ReadListener,
    stride: usize,
    range: Range<usize>,
    point: impl Fn(usize) -> ([f64; 3], Option<[u8; 3]>),
) {
    let (world, colors): (Vec<[f64; 3]>, Vec<Option<[u8; 3]>>) =
        sampled(range, stride).map(point).unzip();
    if world.is_empty() {
        return;
    }
    let colors: Option<Vec<[u8; 3]>> = colors.into_iter().collect();
    listener.preview(&world, colors.as_deref());
}

/// A listener for the readers' tests.
#[cfg(test)]
pub mod tests {
    use super::*;

    /// A listener that keeps everything it hears.
    #[derive(Default)]
    pub struct Heard {
        /// Points wanted.
        pub budget: usize,
        /// Every fraction.
        pub fractions: Vec<f32>,
        /// Every preview point, in the order heard.
        pub world: Vec<[f64; 3]>,
        /// Their colours, when every batch had them.
        pub colors: Option<Vec<[u8; 3]>>,
        /// Batches heard.
        pub batches: usize,
    }

    impl ReadListener for Heard {
        fn progress(&mut self, fraction: f32) {
            self.fractions.push(fraction);
        }

        fn preview_budget(&self) -> usize {
            self.budget
        }

        fn preview(&mut self, world: &[[f64; 3]], colors: Option<&[[u8; 3]]>) {
            self.world.extend_from_slice(world);
            match (colors, self.batches) {
                (Some(c), 0) => self.colors = Some(c.to_vec()),
                (Some(c), _) => {
                    if let Some(all) = &mut self.colors {
                        all.extend_from_slice(c);
                    }
                }
                (None, _) => self.colors = None,
            }
            self.batches += 1;
        }
    }

    #[test]
    fn the_sample_is_every_stride_th_point_whatever_the_batches() {
        let stride = preview_stride(1000, 64).unwrap();
        assert_eq!(stride, 16);
        assert!(1000usize.div_ceil(stride) <= 64);
        let whole: Vec<usize> = sampled(0..1000, stride).collect();
        let mut in_batches = Vec::new();
        for start in (0..1000).step_by(37) {
            in_batches.extend(sampled(start..(start + 37).min(1000), stride));
        }
        assert_eq!(in_batches, whole);
        assert!(whole.iter().all(|i| i % stride == 0));
        assert_eq!(whole.len(), 1000usize.div_ceil(stride));
        assert_eq!(
            preview_stride(10, 64),
            Some(1),
            "a small cloud is previewed whole"
        );
        assert_eq!(preview_stride(10, 0), None);
    }

    #[test]
    fn a_progress_closure_wants_no_preview() {
        let mut heard = Vec::new();
        let mut closure = |f: f32| heard.push(f);
        let listener: &mut dyn ReadListener = &mut closure;
        preview_range(listener, 10, 0..10, |_| panic!("no point is wanted"));
        listener.progress(0.5);
        assert_eq!(heard, vec![0.5]);
    }
}
