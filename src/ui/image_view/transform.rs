//! Where the photo sits on screen: a zoom (screen points per image pixel) and the image
//! point shown at the centre of the view. Zooming keeps the image point under the cursor
//! fixed: with `s` = cursor, `c` = view centre, the new centre is
//! `p − (s − c) / zoom'` where `p` is the image point under the cursor.

use egui::{Pos2, Rect, Vec2};

/// The photo's placement in the view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewTransform {
    /// Screen points per image pixel.
    pub zoom: f32,
    /// Image coordinates (pixels) shown at the view's centre.
    pub center: Pos2,
}

impl ViewTransform {
    /// The whole image fitted into `view` with a small margin.
    pub fn fit(view: Rect, image_size: Vec2) -> Self {
        let zoom = (view.width() / image_size.x.max(1.0))
            .min(view.height() / image_size.y.max(1.0))
            .max(1e-3);
        Self {
            zoom,
            center: (image_size * 0.5).to_pos2(),
        }
    }

    /// Screen position of an image point.
    pub fn to_screen(&self, view: Rect, image: Pos2) -> Pos2 {
        view.center() + (image - self.center) * self.zoom
    }

    /// Image point under a screen position.
    pub fn to_image(&self, view: Rect, screen: Pos2) -> Pos2 {
        self.center + (screen - view.center()) / self.zoom
    }

    /// The screen rectangle the image of `image_size` covers.
    pub fn image_rect(&self, view: Rect, image_size: Vec2) -> Rect {
        Rect::from_min_max(
            self.to_screen(view, Pos2::ZERO),
            self.to_screen(view, image_size.to_pos2()),
        )
    }

    /// Zooms by `factor` keeping the image point under `cursor` in place.
    pub fn zoom_at(&mut self, view: Rect, cursor: Pos2, factor: f32) {
        let anchor = self.to_image(view, cursor);
        self.zoom = (self.zoom * factor).clamp(1e-3, 64.0);
        self.center = anchor - (cursor - view.center()) / self.zoom;
    }

    /// Moves the image by a screen-space drag.
    pub fn pan(&mut self, drag: Vec2) {
        self.center -= drag / self.zoom;
    }

    /// Keeps the centre within one turn of a full panorama `width` pixels wide (the view
    /// shows the same picture, the image repeated to either side).
    pub fn wrap_center(&mut self, width: f32) {
        if width > 0.0 {
            self.center.x = self.center.x.rem_euclid(width);
        }
    }

    /// The horizontal copies `k` (the image shifted by `k · width`) of a panorama that
    /// `view` shows part of.
    pub fn panorama_copies(&self, view: Rect, image_size: Vec2) -> std::ops::RangeInclusive<i32> {
        let width = image_size.x.max(1.0);
        let left = self.to_image(view, view.left_top()).x;
        let right = self.to_image(view, view.right_bottom()).x;
        (left / width).floor() as i32..=(right / width).floor() as i32
    }
}

/// A panorama's column `x` brought into `[0, width)`.
pub fn wrap_x(x: f32, width: f32) -> f32 {
    if width > 0.0 { x.rem_euclid(width) } else { x }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panorama_repeats_to_either_side_and_its_columns_wrap() {
        // A 1000 × 500 panorama at zoom 1 in a 600-wide view centred on column 100: the
        // view spans columns −200 … 400, so the copy to the left shows too.
        let view = Rect::from_min_size(Pos2::ZERO, Vec2::new(600.0, 300.0));
        let mut t = ViewTransform {
            zoom: 1.0,
            center: Pos2::new(100.0, 250.0),
        };
        let size = Vec2::new(1000.0, 500.0);
        assert_eq!(t.panorama_copies(view, size), -1..=0);
        assert_eq!(wrap_x(-200.0, 1000.0), 800.0);
        assert_eq!(wrap_x(1000.0, 1000.0), 0.0);
        // Panning past the seam keeps the centre within one turn.
        t.pan(Vec2::new(300.0, 0.0));
        t.wrap_center(1000.0);
        assert_eq!(t.center.x, 800.0);
        assert_eq!(t.panorama_copies(view, size), 0..=1);
    }

    #[test]
    fn fit_round_trip_and_zoom_keeps_the_cursor_point() {
        let view = Rect::from_min_size(Pos2::new(100.0, 50.0), Vec2::new(400.0, 300.0));
        let mut t = ViewTransform::fit(view, Vec2::new(800.0, 400.0));
        // 400/800 = 0.5 and 300/400 = 0.75: the width limits, zoom 0.5.
        assert_eq!(t.zoom, 0.5);
        assert_eq!(
            t.to_screen(view, Pos2::new(0.0, 0.0)),
            Pos2::new(100.0, 100.0)
        );
        let cursor = Pos2::new(180.0, 120.0);
        let under = t.to_image(view, cursor);
        assert_eq!(under, Pos2::new(160.0, 40.0));
        t.zoom_at(view, cursor, 4.0);
        assert_eq!(t.zoom, 2.0);
        let again = t.to_image(view, cursor);
        assert!((again - under).length() < 1e-3, "{again:?}");
        t.pan(Vec2::new(20.0, 0.0));
        assert!((t.to_image(view, cursor).x - (under.x - 10.0)).abs() < 1e-3);
    }
}
