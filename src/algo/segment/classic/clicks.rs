//! Prompts derived from a ground-truth mask, for evaluating segmenters the way a user
//! would click: first in the most interior point, then either in the most interior point
//! far from earlier clicks, or (the standard interactive-segmentation protocol of Xu et al.
//! 2016, used by SAM's evaluation) in the most interior point of the current error.

use crate::algo::segment::PromptPoint;
use crate::algo::segment::edit::squared_distance_to_outside;
use crate::model::Mask;

/// Up to `n` positive clicks inside `truth`, each at the pixel centre maximising the
/// smaller of its distance to the outside and its distance to earlier clicks.
pub fn interior_clicks(truth: &Mask, n: usize) -> Vec<PromptPoint> {
    let (w, depth) = (truth.width() as usize, depth_inside(truth));
    let mut clicks: Vec<PromptPoint> = Vec::new();
    for _ in 0..n {
        let best = depth
            .iter()
            .enumerate()
            .filter(|&(_, &d)| d > 0.0)
            .map(|(i, &d)| {
                let (x, y) = pixel_centre(i, w);
                let spread = clicks
                    .iter()
                    .map(|c| (c.x - x).powi(2) + (c.y - y).powi(2))
                    .fold(f32::INFINITY, f32::min);
                (i, d.min(spread))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((i, _)) = best else {
            break;
        };
        let (x, y) = pixel_centre(i, w);
        clicks.push(PromptPoint {
            x,
            y,
            positive: true,
        });
    }
    clicks
}

/// The next click correcting `predicted` towards `truth` (same size): at the pixel deepest
/// inside the error, positive where the object was missed, negative where too much was
/// taken; `None` when the two agree.
pub fn corrective_click(truth: &Mask, predicted: &Mask) -> Option<PromptPoint> {
    let (w, h) = (truth.width(), truth.height());
    let missed = Mask::from_fn(w, h, |x, y| {
        truth.get(x.into(), y.into()) && !predicted.get(x.into(), y.into())
    });
    let extra = Mask::from_fn(w, h, |x, y| {
        predicted.get(x.into(), y.into()) && !truth.get(x.into(), y.into())
    });
    let deepest = |mask: &Mask| {
        depth_inside(mask)
            .into_iter()
            .enumerate()
            .filter(|&(_, d)| d > 0.0)
            .max_by(|a, b| a.1.total_cmp(&b.1))
    };
    let (i, positive) = match (deepest(&missed), deepest(&extra)) {
        (Some(m), Some(e)) if e.1 > m.1 => (e.0, false),
        (Some(m), _) => (m.0, true),
        (None, Some(e)) => (e.0, false),
        (None, None) => return None,
    };
    let (x, y) = pixel_centre(i, w as usize);
    Some(PromptPoint { x, y, positive })
}

/// Squared distance of each inside pixel to the nearest outside one, the image frame
/// counting as outside (a region cut by the frame is clicked inside, not on the border).
fn depth_inside(mask: &Mask) -> Vec<f32> {
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    let padded = Mask::from_fn(mask.width() + 2, mask.height() + 2, |x, y| {
        x > 0 && y > 0 && mask.get(i64::from(x) - 1, i64::from(y) - 1)
    });
    let padded_depth = squared_distance_to_outside(&padded);
    (0..w * h)
        .map(|i| padded_depth[(i / w + 1) * (w + 2) + i % w + 1])
        .collect()
}

/// Pixel `i`'s centre in a row-major image `w` wide.
fn pixel_centre(i: usize, w: usize) -> (f32, f32) {
    ((i % w) as f32 + 0.5, (i / w) as f32 + 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_correction_clicks_the_larger_error_with_the_right_sign() {
        let truth = Mask::from_fn(60, 40, |x, y| {
            (10..30).contains(&x) && (10..30).contains(&y)
        });
        // Missed the right half (10 px wide), took a 4 px strip too many on the left.
        let predicted = Mask::from_fn(60, 40, |x, y| (6..20).contains(&x) && (10..30).contains(&y));
        let click = corrective_click(&truth, &predicted).unwrap();
        assert!(click.positive);
        assert!((20.0..30.0).contains(&click.x) && (10.0..30.0).contains(&click.y));
        // Now only too much: a negative click in the extra strip.
        let wide = Mask::from_fn(60, 40, |x, y| {
            (10..45).contains(&x) && (10..30).contains(&y)
        });
        let click = corrective_click(&truth, &wide).unwrap();
        assert!(!click.positive && click.x > 30.0);
        assert!(corrective_click(&truth, &truth).is_none());
    }
}
