//! The scan demo's building: a classroom-like room (façade with windows, a back wall with
//! two doors — one with a glass panel — onto a corridor, boards and signs on the side
//! walls) and the street outside, all as axis-aligned rectangles in metres, z up.
//!
//! Window and door-panel glass are marked so the scanner can pass through them; every
//! window's pane is known exactly (its centre, normal and size are the glass truth).

use nalgebra::Vector3;

use crate::model::labels::building_class_id::*;
use crate::util::rng::{SplitMix64, stream};

/// What a rectangle is made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Class id (building palette).
    pub class: u16,
    /// Object instance (0 = none); a glass panel carries its window's or door's id.
    pub instance: u32,
    /// Base colour.
    pub colour: [u8; 3],
    /// Laser return intensity in [0, 1].
    pub intensity: f32,
    /// Glass: most beams pass through it.
    pub glass: bool,
}

/// An axis-aligned rectangle: `axis` is its normal axis, at `coord`; `lo..hi` span the
/// other two axes in increasing axis order (x, y, z without `axis`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad {
    /// 0, 1 or 2.
    pub axis: usize,
    /// Its position along the normal axis.
    pub coord: f64,
    /// Lower corner in the two other axes.
    pub lo: [f64; 2],
    /// Upper corner in the two other axes.
    pub hi: [f64; 2],
    /// What it is.
    pub surface: Surface,
}

/// The two axes spanning a quad with normal `axis`.
pub fn other_axes(axis: usize) -> [usize; 2] {
    match axis {
        0 => [1, 2],
        1 => [0, 2],
        _ => [0, 1],
    }
}

/// A window's pane: the glass truth.
#[derive(Clone, Debug, PartialEq)]
pub struct Pane {
    /// The window's instance id.
    pub instance: u32,
    /// Pane centre.
    pub centre: Vector3<f64>,
    /// Unit normal.
    pub normal: Vector3<f64>,
    /// Horizontal size, metres.
    pub width: f64,
    /// Vertical size, metres.
    pub height: f64,
}

/// An object that is not glass (door, board, sign).
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Instance id.
    pub instance: u32,
    /// Class id.
    pub class: u16,
    /// Whether it has a glass panel (a door whose panel the scanner sees through).
    pub has_glass: bool,
}

/// The whole scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Building {
    /// Every rectangle.
    pub quads: Vec<Quad>,
    /// Window panes, by instance.
    pub panes: Vec<Pane>,
    /// Doors, boards and signs.
    pub objects: Vec<Object>,
    /// Scanner positions (optic centres) and their yaw about z, radians.
    pub stations: Vec<(Vector3<f64>, f64)>,
}

/// Room size: x along the façade, y into the room, z up.
const ROOM: [f64; 3] = [10.0, 7.0, 3.2];
/// Façade and back wall thickness.
const WALL_THICKNESS: f64 = 0.3;
/// Window frame profile width and depth.
const FRAME: f64 = 0.06;
const FRAME_DEPTH: f64 = 0.08;

/// The building of `seed`: window sizes and positions, door and board placement and the
/// stations move with it.
pub fn building(seed: u64) -> Building {
    let mut rng = stream(seed, 0x5CA7, 0);
    let mut b = Builder::default();
    let [lx, ly, lz] = ROOM;
    let colour = |rng: &mut SplitMix64, base: [u8; 3]| {
        base.map(|c| (f64::from(c) + rng.range(-12.0, 12.0)).clamp(0.0, 255.0) as u8)
    };
    let wall = Surface {
        class: WALL,
        instance: 0,
        colour: colour(&mut rng, [222, 218, 205]),
        intensity: 0.75,
        glass: false,
    };
    let plain = |class, colour, intensity| Surface {
        class,
        instance: 0,
        colour,
        intensity,
        glass: false,
    };
    let floor = plain(FLOOR, colour(&mut rng, [150, 118, 88]), 0.45);
    b.quad(2, 0.0, [0.0, 0.0], [lx, ly], floor);
    b.quad(
        2,
        lz,
        [0.0, 0.0],
        [lx, ly],
        plain(CEILING, [238, 238, 242], 0.8),
    );

    // Façade (y = 0 inside, y = −t outside) with three windows.
    let mut openings = Vec::new();
    let mut x = rng.range(0.8, 1.4);
    for _ in 0..3 {
        let width = rng.range(1.0, 1.6);
        let height = rng.range(1.2, 1.6);
        let sill = rng.range(0.8, 1.0);
        openings.push([x, sill, x + width, sill + height]);
        x += width + rng.range(1.0, 1.6);
    }
    b.wall_with_holes(1, 0.0, [0.0, 0.0], [lx, lz], &openings, wall);
    b.wall_with_holes(1, -WALL_THICKNESS, [0.0, 0.0], [lx, lz], &openings, wall);
    let frame_colour = colour(&mut rng, [62, 62, 70]);
    for &[x0, z0, x1, z1] in &openings {
        b.reveals(1, [-WALL_THICKNESS, 0.0], [x0, z0, x1, z1], wall);
        let instance = b.next_instance();
        let frame = Surface {
            class: WINDOW_FRAME,
            instance,
            colour: frame_colour,
            intensity: 0.3,
            glass: false,
        };
        let mid = -WALL_THICKNESS / 2.0;
        let (y0, y1) = (mid - FRAME_DEPTH / 2.0, mid + FRAME_DEPTH / 2.0);
        // The four bars of the frame, as boxes filling the opening's rim.
        for [bx0, bz0, bx1, bz1] in [
            [x0, z0, x1, z0 + FRAME],
            [x0, z1 - FRAME, x1, z1],
            [x0, z0 + FRAME, x0 + FRAME, z1 - FRAME],
            [x1 - FRAME, z0 + FRAME, x1, z1 - FRAME],
        ] {
            b.cuboid([bx0, y0, bz0], [bx1, y1, bz1], frame);
        }
        let glass = Surface {
            class: GLASS,
            instance,
            colour: [150, 185, 195],
            intensity: 0.1,
            glass: true,
        };
        let (gx0, gz0, gx1, gz1) = (x0 + FRAME, z0 + FRAME, x1 - FRAME, z1 - FRAME);
        b.quad(1, mid, [gx0, gz0], [gx1, gz1], glass);
        b.panes.push(Pane {
            instance,
            centre: Vector3::new((gx0 + gx1) / 2.0, mid, (gz0 + gz1) / 2.0),
            normal: Vector3::y(),
            width: gx1 - gx0,
            height: gz1 - gz0,
        });
    }

    // Back wall (y = ly inside, y = ly + t behind) with two doors onto a corridor.
    let door_width = 0.95;
    let door_height = 2.1;
    let d0 = rng.range(1.5, 3.0);
    let d1 = rng.range(6.0, 7.8);
    let doors = [
        [d0, 0.0, d0 + door_width, door_height],
        [d1, 0.0, d1 + door_width, door_height],
    ];
    b.wall_with_holes(1, ly, [0.0, 0.0], [lx, lz], &doors, wall);
    b.wall_with_holes(1, ly + WALL_THICKNESS, [0.0, 0.0], [lx, lz], &doors, wall);
    for (k, &[x0, z0, x1, z1]) in doors.iter().enumerate() {
        b.reveals(1, [ly, ly + WALL_THICKNESS], [x0, z0, x1, z1], wall);
        let instance = b.next_instance();
        let has_glass = k == 1;
        let leaf = Surface {
            class: DOOR,
            instance,
            colour: colour(&mut rng, [150, 96, 52]),
            intensity: 0.5,
            glass: false,
        };
        let y = ly - 0.01;
        if has_glass {
            let panel = [x0 + 0.22, 1.05, x1 - 0.22, 1.9];
            b.wall_with_holes(1, y, [x0, z0], [x1, z1], &[panel], leaf);
            b.reveals(1, [y - 0.04, y], panel, leaf);
            let glass = Surface {
                glass: true,
                colour: [150, 185, 195],
                intensity: 0.1,
                ..leaf
            };
            b.quad(
                1,
                y - 0.02,
                [panel[0], panel[1]],
                [panel[2], panel[3]],
                glass,
            );
        } else {
            b.quad(1, y, [x0, z0], [x1, z1], leaf);
        }
        b.objects.push(Object {
            instance,
            class: DOOR,
            has_glass,
        });
    }
    // The corridor behind the doors, closed at both ends beyond the room.
    let (near, far) = (ly + WALL_THICKNESS, ly + WALL_THICKNESS + 2.2);
    let (x0, x1) = (-6.0, lx + 6.0);
    b.quad(1, far, [x0, 0.0], [x1, lz], wall);
    b.quad(0, x0, [near, 0.0], [far, lz], wall);
    b.quad(0, x1, [near, 0.0], [far, lz], wall);
    b.quad(2, 0.0, [x0, near], [x1, far], floor);
    b.quad(
        2,
        lz,
        [x0, near],
        [x1, far],
        plain(CEILING, [238, 238, 242], 0.8),
    );

    // Side walls with boards and signs, a little proud of them.
    let mut side_items = Vec::new();
    for (wall_x, proud) in [(0.0, 1.0), (lx, -1.0)] {
        let board_y = rng.range(1.0, 2.5);
        let (bw, bh) = (rng.range(1.2, 2.0), rng.range(0.8, 1.1));
        side_items.push((
            wall_x,
            proud,
            BOARD,
            [board_y, 1.0, board_y + bw, 1.0 + bh],
            0.02,
        ));
        let sign_y = rng.range(4.3, 5.8);
        side_items.push((wall_x, proud, SIGN, [sign_y, 1.9, sign_y + 0.4, 2.2], 0.012));
    }
    b.quad(0, 0.0, [0.0, 0.0], [ly, lz], wall);
    b.quad(0, lx, [0.0, 0.0], [ly, lz], wall);
    for (wall_x, proud, class, [y0, z0, y1, z1], depth) in side_items {
        let instance = b.next_instance();
        let (colour_base, intensity) = if class == BOARD {
            ([38, 92, 56], 0.35)
        } else {
            ([205, 35, 35], 0.6)
        };
        let surface = Surface {
            class,
            instance,
            colour: colour(&mut rng, colour_base),
            intensity,
            glass: false,
        };
        let face = wall_x + proud * depth;
        let (xa, xb) = if proud > 0.0 {
            (wall_x, face)
        } else {
            (face, wall_x)
        };
        b.cuboid([xa, y0, z0], [xb, y1, z1], surface);
        b.objects.push(Object {
            instance,
            class,
            has_glass: false,
        });
    }

    // Outside: the street and the building across it.
    let street = plain(EXTERIOR, [105, 105, 108], 0.3);
    b.quad(2, 0.0, [-30.0, -40.0], [40.0, -WALL_THICKNESS], street);
    let across = plain(EXTERIOR, colour(&mut rng, [176, 146, 118]), 0.55);
    b.quad(
        1,
        -rng.range(14.0, 20.0),
        [-30.0, 0.0],
        [40.0, 14.0],
        across,
    );

    b.stations = vec![
        (
            Vector3::new(
                rng.range(2.6, 3.4),
                rng.range(3.2, 3.9),
                rng.range(1.4, 1.6),
            ),
            rng.range(0.0, 0.5),
        ),
        (
            Vector3::new(
                rng.range(6.6, 7.6),
                rng.range(2.5, 3.2),
                rng.range(1.4, 1.6),
            ),
            rng.range(-0.9, -0.4),
        ),
    ];
    b.finish()
}

#[derive(Default)]
struct Builder {
    quads: Vec<Quad>,
    panes: Vec<Pane>,
    objects: Vec<Object>,
    instances: u32,
    stations: Vec<(Vector3<f64>, f64)>,
}

impl Builder {
    fn next_instance(&mut self) -> u32 {
        self.instances += 1;
        self.instances
    }

    fn quad(&mut self, axis: usize, coord: f64, lo: [f64; 2], hi: [f64; 2], surface: Surface) {
        if hi[0] > lo[0] && hi[1] > lo[1] {
            self.quads.push(Quad {
                axis,
                coord,
                lo,
                hi,
                surface,
            });
        }
    }

    /// A rectangle with rectangular holes (`[a0, b0, a1, b1]` in its two axes), cut into
    /// strips between the holes' edges along the first axis.
    fn wall_with_holes(
        &mut self,
        axis: usize,
        coord: f64,
        lo: [f64; 2],
        hi: [f64; 2],
        holes: &[[f64; 4]],
        surface: Surface,
    ) {
        let mut cuts: Vec<f64> = vec![lo[0], hi[0]];
        cuts.extend(holes.iter().flat_map(|h| [h[0], h[2]]));
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        for pair in cuts.windows(2) {
            let (a0, a1) = (pair[0], pair[1]);
            let mid = (a0 + a1) / 2.0;
            let mut spans: Vec<[f64; 2]> = holes
                .iter()
                .filter(|h| h[0] <= mid && mid <= h[2])
                .map(|h| [h[1], h[3]])
                .collect();
            spans.sort_by(|p, q| p[0].total_cmp(&q[0]));
            let mut b = lo[1];
            for [s0, s1] in spans {
                self.quad(axis, coord, [a0, b], [a1, s0], surface);
                b = b.max(s1);
            }
            self.quad(axis, coord, [a0, b], [a1, hi[1]], surface);
        }
    }

    /// The four side faces of a rectangular opening `[a0, b0, a1, b1]` through a wall of
    /// normal `axis` between `depth[0]` and `depth[1]`.
    fn reveals(&mut self, axis: usize, depth: [f64; 2], [a0, b0, a1, b1]: [f64; 4], s: Surface) {
        debug_assert_eq!(axis, 1, "walls of the demo face y");
        self.quad(0, a0, [depth[0], b0], [depth[1], b1], s);
        self.quad(0, a1, [depth[0], b0], [depth[1], b1], s);
        self.quad(2, b0, [a0, depth[0]], [a1, depth[1]], s);
        self.quad(2, b1, [a0, depth[0]], [a1, depth[1]], s);
    }

    /// The six faces of an axis-aligned box.
    fn cuboid(&mut self, lo: [f64; 3], hi: [f64; 3], s: Surface) {
        for axis in 0..3 {
            let [p, q] = other_axes(axis);
            for coord in [lo[axis], hi[axis]] {
                self.quad(axis, coord, [lo[p], lo[q]], [hi[p], hi[q]], s);
            }
        }
    }

    fn finish(self) -> Building {
        Building {
            quads: self.quads,
            panes: self.panes,
            objects: self.objects,
            stations: self.stations,
        }
    }
}
