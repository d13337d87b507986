//! Procedural materials: masonry blocks and bricks with mortar joints, per-block tint and
//! fbm weathering, fresh fracture faces, terrain, and the looks of the anomaly classes.
//!
//! Masonry is a *solid* texture evaluated in each structure's own frame (the wall's
//! `(s, u, v)`, a merlon's `(a, b, c)`, the bridge's `(x, y, z)`), so blocks wrap around
//! corners like real stones. A bond is described by course height, block length and block
//! depth: course `i` shifts its blocks by a hashed offset, and the distance to the
//! nearest joint plane is measured only along axes that lie (roughly) in the face
//! (`|n·axis| < 0.8`), since a joint parallel to a face is not visible on it. The mortar
//! weight is anti-aliased over the sampling footprint (pixel size on the surface for
//! photos), and fbm octaves finer than the footprint are dropped (see `noise`).
//! The vault's ring is laid in voussoirs (radial joints). Colours are display sRGB in
//! [0, 1]; the renderer multiplies them by the lighting.

use nalgebra::Vector3;

use super::arch::Bridge;
use super::merlons::Merlon;
use super::noise::{fbm_filtered, gradient};
use super::params::Contrast;
use super::params::Layout;
use super::patches::{Patch, SurfaceLabel};
use super::surface::{FaceKind, Structure};
use super::wall::WallFrame;
use crate::model::labels::class_id::{ENCRUSTATION, HEALING, LICHEN, VEGETATION};
use crate::util::rng::{hash, unit_from_bits};

/// A running bond.
#[derive(Clone, Copy, Debug)]
struct Bond {
    course: f64,
    block: f64,
    depth: f64,
    mortar: f64,
    seed: u64,
}

/// Large stone blocks of the wall body.
const STONE_BOND: Bond = Bond {
    course: 0.36,
    block: 0.64,
    depth: 0.55,
    mortar: 0.018,
    seed: 11,
};
/// Grey bricks of parapets, walkway and merlons.
const BRICK_BOND: Bond = Bond {
    course: 0.11,
    block: 0.38,
    depth: 0.19,
    mortar: 0.011,
    seed: 23,
};
/// Bridge ashlar.
const ASHLAR_BOND: Bond = Bond {
    course: 0.30,
    block: 0.56,
    depth: 0.5,
    mortar: 0.014,
    seed: 37,
};

/// Where in a bond a point lies.
struct BondHit {
    block_id: u64,
    mortar: f64,
}

/// Distance from `x` to the nearest multiple of `period`.
fn to_joint(x: f64, period: f64) -> f64 {
    let f = (x / period).rem_euclid(1.0);
    f.min(1.0 - f) * period
}

/// Mortar weight for a joint distance `d` with joint width `w` over a footprint.
fn mortar_weight(d: f64, width: f64, footprint: f64) -> f64 {
    let fp = footprint.max(1e-4);
    ((0.5 * width + 0.5 * fp - d) / fp).clamp(0.0, 1.0)
}

/// Evaluates a bond at `(along, up, across)` on a face with normal `n` in that frame.
fn bond_at(bond: &Bond, l: [f64; 3], n: [f64; 3], footprint: f64) -> BondHit {
    let course = (l[1] / bond.course).floor();
    let shift = unit_from_bits(hash(&[bond.seed, course as i64 as u64])) * bond.block;
    let along = l[0] + shift;
    let block = (along / bond.block).floor();
    let across = l[2]
        + if (course as i64) % 2 == 0 {
            0.0
        } else {
            0.5 * bond.depth
        };
    let column = (across / bond.depth).floor();
    let mut d = f64::INFINITY;
    if n[1].abs() < 0.8 {
        d = d.min(to_joint(l[1], bond.course));
    }
    if n[0].abs() < 0.8 {
        d = d.min(to_joint(along, bond.block));
    }
    if n[2].abs() < 0.8 {
        d = d.min(to_joint(across, bond.depth));
    }
    BondHit {
        block_id: hash(&[
            bond.seed,
            course as i64 as u64,
            block as i64 as u64,
            column as i64 as u64,
        ]),
        mortar: mortar_weight(d, bond.mortar, footprint),
    }
}

/// What the material evaluator needs to know about the site.
pub struct MaterialContext<'a> {
    /// Wall frame.
    pub frame: WallFrame,
    /// Walkway height (stone below, brick above).
    pub walkway: f64,
    /// Merlon slots by object id − 1.
    pub merlons: &'a [Merlon],
    /// The bridge.
    pub bridge: &'a Bridge,
    /// Anomaly patches.
    pub patches: &'a [Patch],
    /// Scene seed.
    pub seed: u64,
    /// How far the anomaly colours stand out.
    pub contrast: Contrast,
}

impl<'a> MaterialContext<'a> {
    /// A context over the planned site.
    pub fn new(
        layout: &Layout,
        merlons: &'a [Merlon],
        bridge: &'a Bridge,
        patches: &'a [Patch],
        seed: u64,
        contrast: Contrast,
    ) -> Self {
        Self {
            frame: WallFrame::new(layout),
            walkway: layout.body_height,
            merlons,
            bridge,
            patches,
            seed,
            contrast,
        }
    }

    /// Albedo at surface point `p` with face normal `n`, given its label and the footprint
    /// (sampling size on the surface, m).
    pub fn albedo(
        &self,
        structure: Structure,
        face: FaceKind,
        p: &Vector3<f64>,
        n: &Vector3<f64>,
        label: &SurfaceLabel,
        footprint: f64,
    ) -> [f64; 3] {
        if structure == Structure::Ground {
            return self.ground(p, footprint);
        }
        let base = self.masonry(structure, face, p, n, footprint);
        match label.patch {
            Some(k) => {
                let colour = self.anomaly(&self.patches[k as usize], k, p, base, footprint);
                match self.contrast {
                    Contrast::Normal => colour,
                    Contrast::Low => within_delta_e(base, colour, LOW_CONTRAST_DELTA_E),
                }
            }
            None => base,
        }
    }

    /// Masonry or fracture colour.
    fn masonry(
        &self,
        structure: Structure,
        face: FaceKind,
        p: &Vector3<f64>,
        n: &Vector3<f64>,
        fp: f64,
    ) -> [f64; 3] {
        let q = [p.x, p.y, p.z];
        let weather = fbm_filtered(self.seed ^ 0x57, q, 1.3, 3, fp);
        let grain = fbm_filtered(self.seed ^ 0x91, q, 23.0, 2, fp);
        if face == FaceKind::Fracture {
            let rough = fbm_filtered(self.seed ^ 0x33, q, 9.0, 3, fp);
            let t = 1.0 + 0.12 * weather + 0.10 * grain + 0.12 * rough;
            return scale([0.55, 0.52, 0.47], t);
        }
        let (bond, l, ln, stone) = match structure {
            Structure::Wall => {
                let [s, u, v] = self.frame.local(p);
                let t = self.frame.tangent(s);
                let o = self.frame.outward(s);
                let ln = [n.dot(&t), n.z, n.dot(&o)];
                let brick = v > self.walkway - 0.02;
                (
                    if brick { BRICK_BOND } else { STONE_BOND },
                    [s, v, u],
                    ln,
                    !brick,
                )
            }
            Structure::Merlon(id) => {
                let Some(m) = self.merlons.get(id.saturating_sub(1) as usize) else {
                    return [0.5; 3];
                };
                let l = m.placement.to_local(p);
                let ln = [
                    n.dot(&m.placement.tangent),
                    n.z,
                    n.dot(&m.placement.outward),
                ];
                (
                    BRICK_BOND,
                    [l.x + 0.13 * f64::from(id), l.z, l.y],
                    ln,
                    false,
                )
            }
            Structure::Bridge | Structure::Ground => {
                return self.bridge_masonry(p, n, fp, weather, grain);
            }
        };
        let hit = bond_at(&bond, l, ln, fp);
        // Rain and soot streaks: noise stretched along the vertical.
        let streak = fbm_filtered(
            self.seed ^ 0x5A,
            [l[0] * 3.0, l[1] * 0.25, l[2] * 3.0],
            1.5,
            3,
            fp,
        );
        let colour = self.finish_masonry(hit, stone, weather, grain, l[1]);
        scale(colour, 1.0 - 0.22 * streak.max(0.0))
    }

    /// Bridge ashlar with a voussoir ring around the vault.
    fn bridge_masonry(
        &self,
        p: &Vector3<f64>,
        n: &Vector3<f64>,
        fp: f64,
        weather: f64,
        grain: f64,
    ) -> [f64; 3] {
        let b = self.bridge;
        let l = b.to_local(p);
        let ln = [n.dot(&b.span_axis), n.z, n.dot(&b.depth_axis)];
        let dz = l.z - b.springing;
        let rr = l.x.hypot(dz);
        const RING: f64 = 0.45;
        let hit = if dz > -1e-6 && rr < b.radius + RING {
            // Voussoirs: equal arcs of the intrados, ring joint at R + RING, depth joints.
            let phi = dz.atan2(l.x);
            let count = (std::f64::consts::PI * b.radius / 0.32).round();
            let unit = std::f64::consts::PI / count;
            let k = (phi / unit).floor();
            let radial = to_joint(phi, unit) * rr;
            let across = l.y + if (k as i64) % 2 == 0 { 0.0 } else { 0.25 };
            let mut d = radial;
            d = d.min((b.radius + RING - rr).abs());
            if ln[2].abs() < 0.8 {
                d = d.min(to_joint(across, 0.5));
            }
            BondHit {
                block_id: hash(&[71, k as i64 as u64, (across / 0.5).floor() as i64 as u64]),
                mortar: mortar_weight(d, ASHLAR_BOND.mortar, fp),
            }
        } else {
            bond_at(&ASHLAR_BOND, [l.x, l.z, l.y], ln, fp)
        };
        self.finish_masonry(hit, true, weather, grain, l.z)
    }

    /// Block tint, weathering and mortar mixed into the final masonry colour.
    fn finish_masonry(
        &self,
        hit: BondHit,
        stone: bool,
        weather: f64,
        grain: f64,
        up: f64,
    ) -> [f64; 3] {
        let r1 = unit_from_bits(hash(&[self.seed, hit.block_id]));
        let r2 = unit_from_bits(hash(&[self.seed, hit.block_id, 1]));
        let base = if stone {
            [0.56 + 0.05 * r2, 0.52 + 0.03 * r2, 0.46]
        } else {
            [0.50, 0.50 + 0.01 * r2, 0.49 + 0.02 * r2]
        };
        let tint = 0.80 + 0.32 * r1;
        let dirt = 1.0 + 0.18 * weather + 0.07 * grain - 0.12 * (-up * 1.2).exp();
        let block = scale(base, tint * dirt);
        let mortar = scale([0.70, 0.68, 0.63], 1.0 + 0.1 * weather + 0.08 * grain);
        mix(block, mortar, hit.mortar)
    }

    /// Terrain: patchy grass over earth.
    fn ground(&self, p: &Vector3<f64>, fp: f64) -> [f64; 3] {
        let q = [p.x, p.y, 0.3 * p.z];
        let big = fbm_filtered(self.seed ^ 0x61, q, 0.15, 4, fp);
        let fine = fbm_filtered(self.seed ^ 0x62, q, 9.0, 3, fp);
        let grass = [0.30 + 0.06 * fine, 0.37 + 0.08 * fine, 0.17];
        let earth = [0.45, 0.39 + 0.03 * fine, 0.30];
        let w = (0.5 + 0.9 * big).clamp(0.0, 1.0);
        scale(mix(earth, grass, w), 1.0 + 0.12 * fine)
    }

    /// Colour inside anomaly patch `k`.
    fn anomaly(
        &self,
        patch: &Patch,
        k: u16,
        p: &Vector3<f64>,
        base: [f64; 3],
        fp: f64,
    ) -> [f64; 3] {
        let q = [p.x, p.y, p.z];
        let s = patch.noise_seed;
        let variant = unit_from_bits(hash(&[s, u64::from(k)]));
        match patch.class {
            LICHEN => {
                let colour = if variant < 0.6 {
                    [0.80, 0.66 + 0.06 * variant, 0.22]
                } else {
                    [0.64, 0.68, 0.47]
                };
                let blotch = fbm_filtered(s ^ 1, q, 14.0, 4, fp);
                let cover = (0.75 + 0.5 * blotch).clamp(0.55, 1.0);
                scale(mix(base, colour, cover), 1.0 + 0.1 * blotch)
            }
            ENCRUSTATION => {
                let crust = fbm_filtered(s ^ 2, q, 18.0, 4, fp);
                let pits = gradient(s ^ 3, [q[0] * 40.0, q[1] * 40.0, q[2] * 40.0]);
                let white = [0.87, 0.85, 0.79];
                let c = scale(white, 1.0 + 0.10 * crust);
                if pits > 0.45 && fp < 0.02 {
                    mix(c, [0.55, 0.50, 0.42], 0.6)
                } else {
                    c
                }
            }
            VEGETATION => {
                let leaves = fbm_filtered(s ^ 4, q, 30.0, 4, fp);
                let clumps = fbm_filtered(s ^ 5, q, 5.0, 3, fp);
                let green = [0.20 + 0.10 * variant, 0.42 + 0.08 * clumps, 0.12];
                let shade = (0.75 + 0.6 * leaves).clamp(0.35, 1.25);
                scale(green, shade)
            }
            HEALING => {
                let smooth = fbm_filtered(s ^ 6, q, 6.0, 3, fp);
                scale([0.72, 0.73, 0.72], 1.0 + 0.05 * smooth)
            }
            _ => base,
        }
    }
}

/// How far anomaly colours stand from the masonry with [`Contrast::Low`], CIE76 ΔE.
const LOW_CONTRAST_DELTA_E: f64 = 10.0;

/// `colour` pulled along the straight line towards `base` until it is at most `delta_e`
/// from it in CIELAB (albedos are the sRGB values a photo shows under full light).
fn within_delta_e(base: [f64; 3], colour: [f64; 3], delta_e: f64) -> [f64; 3] {
    let lab = |c: [f64; 3]| {
        crate::algo::color::srgb_to_lab(c.map(|x| (x * 255.0).round().clamp(0.0, 255.0) as u8))
    };
    let distance = f64::from(crate::algo::color::delta_e76(lab(base), lab(colour)));
    if distance <= delta_e {
        return colour;
    }
    mix(base, colour, delta_e / distance)
}

/// `c · t` per channel.
fn scale(c: [f64; 3], t: f64) -> [f64; 3] {
    c.map(|x| x * t)
}

/// Linear blend from `a` (w = 0) to `b` (w = 1).
fn mix(a: [f64; 3], b: [f64; 3], w: f64) -> [f64; 3] {
    [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joints_are_where_the_bond_puts_them() {
        // On a vertical face (normal along the depth axis) a point on a bed joint is mortar
        // and a point mid-course is block.
        let n = [0.0, 0.0, 1.0];
        let on_joint = bond_at(&STONE_BOND, [0.31, 2.0 * STONE_BOND.course, 0.0], n, 0.001);
        assert_eq!(on_joint.mortar, 1.0);
        let mid = bond_at(&STONE_BOND, [0.0, 2.5 * STONE_BOND.course, 0.0], n, 0.001);
        let head = to_joint(
            unit_from_bits(hash(&[STONE_BOND.seed, 2])) * STONE_BOND.block,
            STONE_BOND.block,
        );
        assert_eq!(mid.mortar, if head < 0.01 { 1.0 } else { 0.0 });
        // A bed joint is invisible on a horizontal face.
        let top = bond_at(
            &STONE_BOND,
            [0.31, 2.0 * STONE_BOND.course, 0.27],
            [0.0, 1.0, 0.0],
            0.001,
        );
        assert!(top.mortar < 1.0 || to_joint(0.27, STONE_BOND.depth) < 0.01);
    }

    #[test]
    fn mortar_weight_is_antialiased() {
        assert_eq!(mortar_weight(0.0, 0.02, 0.001), 1.0);
        assert_eq!(mortar_weight(0.05, 0.02, 0.001), 0.0);
        let w = mortar_weight(0.01, 0.02, 0.02);
        assert!(w > 0.4 && w < 0.6, "{w}");
    }
}
