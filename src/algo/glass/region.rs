//! The glass a window's mask points at, as the image's index shows it, and where the
//! glass's edge lies between its pixels.
//!
//! The region is the mask without the pixels that show a point in front of the pane's
//! plane (towards the camera, by more than a tolerance: the glass returns' noise where the
//! plane sits on them), grown into
//! the neighbouring pixels that show the glass or what lies behind it, up to a reach from
//! the mask. Through a window nothing lies in front of its glass, so the frame bounds the
//! glass on every side: a mask that bleeds over the frame loses the bleed, one that stops
//! short of it (eroded, or shifted) is carried up to it.
//!
//! The edge between a pixel of the region and one outside it lies where what decided it
//! says: where the mask bounds the region, on the pixels' shared side (a mask is sampled
//! at pixel centres, so its edge lies midway between them); where the index's points bound
//! it (a pixel of the mask taken out for the point it shows in front, or one taken in for
//! the glass it shows), midway between the two points' lines of sight, as the glass's edge
//! lies between the last sample that shows it and the first that does not. The pixels'
//! whole sides there would add the part of each pixel seen on the frame (up to 3 % of a
//! pane's area on the scan demo).

use nalgebra::Vector3;

use super::WindowView;
use crate::algo::segment::edit::{dilate, keep_largest_component};
use crate::model::{Mask, NO_POINT, PointCloud};

/// What a window view's pixels show of its pane's plane.
pub struct PaneSight<'a> {
    /// The window view.
    pub view: &'a WindowView<'a>,
    /// The cloud the view's index points into.
    pub cloud: &'a PointCloud,
    /// The pane's unit normal, towards the camera.
    pub normal: Vector3<f64>,
    /// A point of the pane's plane.
    pub on_plane: Vector3<f64>,
    /// How far in front of the plane a point may lie and still be on it.
    pub tolerance: f64,
}

/// The glass region of a view, in a crop of its image.
pub struct GlassRegion {
    /// The region's pixels, in the crop.
    pub mask: Mask,
    /// The crop's pixel (0, 0) in the image.
    pub corner: [u32; 2],
}

impl PaneSight<'_> {
    /// The world position of the point the image's pixel `(x, y)` shows, if any.
    fn point(&self, [x, y]: [i64; 2]) -> Option<Vector3<f64>> {
        let index = self.view.index;
        if x < 0 || y < 0 || x >= i64::from(index.width) || y >= i64::from(index.height) {
            return None;
        }
        let pixel = y as usize * index.width as usize + x as usize;
        match index.pixel_point.get(pixel) {
            Some(&point) if point != NO_POINT => Some(self.cloud.world_position(point as usize)),
            _ => None,
        }
    }

    /// Whether the image's pixel `(x, y)` shows the glass or what lies behind it (nothing
    /// in front of the plane).
    fn shows_glass(&self, pixel: [i64; 2]) -> bool {
        self.point(pixel)
            .is_none_or(|p| self.normal.dot(&(p - self.on_plane)) <= self.tolerance)
    }

    /// The glass region, grown up to `reach` pixels from the mask; `None` when it keeps
    /// less than half of the mask.
    pub fn region(&self, reach: f32) -> Option<GlassRegion> {
        let mask = self.view.mask;
        let (w, h) = (mask.width(), mask.height());
        // The work stays within the mask's box widened by the reach (a window is a small
        // part of a 26 MP panorama).
        let [x0, y0, x1, y1] = mask.bounds()?;
        let margin = reach.ceil() as u32 + 1;
        let (cx, cy) = (x0.saturating_sub(margin), y0.saturating_sub(margin));
        let (cw, ch) = ((x1 + margin + 1).min(w) - cx, (y1 + margin + 1).min(h) - cy);
        let image = |x: u32, y: u32| [i64::from(x + cx), i64::from(y + cy)];
        let crop = Mask::from_fn(cw, ch, |x, y| {
            let [ix, iy] = image(x, y);
            mask.get(ix, iy)
        });
        let trimmed = Mask::from_fn(cw, ch, |x, y| {
            crop.get(i64::from(x), i64::from(y)) && self.shows_glass(image(x, y))
        });
        let seed = keep_largest_component(&trimmed);
        if 2 * seed.area() < crop.area() {
            return None;
        }
        let within = dilate(&crop, reach);
        let (cw, ch) = (cw as usize, ch as usize);
        let mut glass: Vec<u8> = seed.as_slice().to_vec();
        let mut frontier: Vec<usize> = (0..cw * ch).filter(|&i| glass[i] != 0).collect();
        while let Some(i) = frontier.pop() {
            let (x, y) = (i % cw, i / cw);
            let neighbours = [
                (x > 0).then(|| i - 1),
                (x + 1 < cw).then(|| i + 1),
                (y > 0).then(|| i - cw),
                (y + 1 < ch).then(|| i + cw),
            ];
            for j in neighbours.into_iter().flatten() {
                let shows = || self.shows_glass(image((j % cw) as u32, (j / cw) as u32));
                if glass[j] == 0 && within.as_slice()[j] != 0 && shows() {
                    glass[j] = 1;
                    frontier.push(j);
                }
            }
        }
        Some(GlassRegion {
            mask: Mask::from_binary(cw as u32, ch as u32, glass)?,
            corner: [cx, cy],
        })
    }

    /// The line of sight (a world direction from the camera's centre) through the edge
    /// between the region's pixel `inside` and its neighbour `outside` (image pixels)
    /// where the index's points decide it; `None` where the mask or the reach does (the
    /// pixels' shared side).
    pub fn edge_direction(&self, inside: [i64; 2], outside: [i64; 2]) -> Option<Vector3<f64>> {
        let mask = self.view.mask;
        let by_mask = mask.get(inside[0], inside[1]) && !mask.get(outside[0], outside[1]);
        if by_mask || self.shows_glass(outside) {
            return None;
        }
        let camera = self.view.camera;
        let centre = camera.center_in_world();
        let toward = |p: Vector3<f64>| (p - centre).try_normalize(1e-12);
        let beyond = toward(self.point(outside)?)?;
        let within = match self.point(inside) {
            Some(p) => toward(p)?,
            None => {
                let pixel_centre = [inside[0] as f64 + 0.5, inside[1] as f64 + 0.5];
                camera.ray_in_world(pixel_centre).ok()?.direction
            }
        };
        (within + beyond).try_normalize(1e-12)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::glass::outline::pane_from_mask;
    use crate::model::{Camera, PixelIndex, Pose};
    use crate::testing::cameras::pinhole;
    use crate::testing::pixel_index::ShownPoints;

    /// A camera 4 m in front of a window's glass (the plane z = 4, 0.02 m per pixel) that
    /// shows, in pixels [60, 140)², a street 2 m behind it, and around it, out to
    /// [40, 160)², its frame 10 cm in front of it.
    fn window() -> (Camera, PixelIndex, PointCloud) {
        let camera = pinhole((200, 200), 200.0, [100.0, 100.0], Pose::identity());
        let mut shown = ShownPoints::new(200, 200);
        for y in 40..160u32 {
            for x in 40..160u32 {
                let glass = (60..140).contains(&x) && (60..140).contains(&y);
                let centre = [f64::from(x) + 0.5, f64::from(y) + 0.5];
                shown.show(&camera, [x, y], centre, if glass { 6.0 } else { 3.9 });
            }
        }
        let (index, cloud) = shown.finish();
        (camera, index, cloud)
    }

    /// The square [lo, hi)² of the window's image.
    fn square(lo: u32, hi: u32) -> Mask {
        Mask::from_fn(200, 200, |x, y| {
            (lo..hi).contains(&x) && (lo..hi).contains(&y)
        })
    }

    /// `mask` of the window, with its glass on the plane z = 4 facing the camera.
    fn sight<'a>(view: &'a WindowView<'a>, cloud: &'a PointCloud) -> PaneSight<'a> {
        PaneSight {
            view,
            cloud,
            normal: Vector3::new(0.0, 0.0, -1.0),
            on_plane: Vector3::new(0.0, 0.0, 4.0),
            tolerance: 0.01,
        }
    }

    /// A view of the window through `mask`.
    fn view<'a>(mask: &'a Mask, camera: &'a Camera, index: &'a PixelIndex) -> WindowView<'a> {
        WindowView {
            instance: 1,
            identified: true,
            mask,
            camera,
            index,
        }
    }

    /// A mask that bleeds 3 px over the frame, or stops 3 px short of it, becomes the glass
    /// up to its frame, and its outline the exact mask's 1.6 × 1.6 m; taken as it is the
    /// bleeding mask outlines 1.72 m. A mask mostly over the frame is not this plane's
    /// window.
    #[test]
    fn a_mask_a_few_pixels_off_becomes_the_glass_up_to_its_frame() {
        let (camera, index, cloud) = window();
        let up = Vector3::new(0.0, -1.0, 0.0);
        let exact = square(60, 140);
        for (mask, tag) in [
            (&exact, "exact"),
            (&square(57, 143), "dilated"),
            (&square(63, 137), "eroded"),
        ] {
            let view = view(mask, &camera, &index);
            let sight = sight(&view, &cloud);
            let region = sight.region(5.0).unwrap();
            let [cx, cy] = region.corner.map(i64::from);
            let agree = (0..200i64)
                .flat_map(|y| (0..200i64).map(move |x| (x, y)))
                .all(|(x, y)| region.mask.get(x - cx, y - cy) == exact.get(x, y));
            assert!(agree, "{tag}: the region is the glass");
            let edge = |inside, outside| sight.edge_direction(inside, outside);
            let plane = (&sight.on_plane, &sight.normal);
            let pane =
                pane_from_mask(&region.mask, region.corner, &camera, plane, &up, edge).unwrap();
            assert!((pane.area - 2.56).abs() < 2e-3, "{tag}: {}", pane.area);
            if tag == "dilated" {
                let raw = pane_from_mask(mask, [0, 0], &camera, plane, &up, |_, _| None).unwrap();
                assert!((raw.area - 1.72 * 1.72).abs() < 1e-9, "{}", raw.area);
            }
        }
        let over_the_frame = square(40, 160);
        let view = view(&over_the_frame, &camera, &index);
        assert!(sight(&view, &cloud).region(5.0).is_none());
    }

    /// Where the mask bounds the region its own side counts; where the points do (the
    /// bleed trimmed, the gap grown), the edge lies midway between the lines of sight of
    /// the last point on the glass and the first on the frame, not on a pixel's side: here
    /// the two beams fell 0.4 px right of their pixels' centres, so the edge lies 0.4 px
    /// right of the pixels' shared side.
    #[test]
    fn an_edge_the_points_decide_lies_midway_between_their_lines_of_sight() {
        let (camera, index, cloud) = window();
        let mut shown = ShownPoints::extend(index, &cloud);
        for (x, depth) in [(139u32, 6.0), (140, 3.9)] {
            shown.show(&camera, [x, 100], [f64::from(x) + 0.9, 100.5], depth);
        }
        let (index, cloud) = shown.finish();
        let edge = |mask: &Mask| {
            let view = view(mask, &camera, &index);
            sight(&view, &cloud).edge_direction([139, 100], [140, 100])
        };
        assert!(edge(&square(60, 140)).is_none(), "the mask's own edge");
        let want = camera.ray_in_world([140.4, 100.5]).unwrap().direction;
        for mask in [&square(57, 143), &square(63, 137)] {
            let direction = edge(mask).expect("an edge the points decide");
            assert!(direction.angle(&want) < 1e-4, "{direction:?}");
        }
    }
}
