//! A terrestrial laser scanner over the [`Building`]: one beam per cell of an angular
//! grid (columns in azimuth over the full turn, rows in polar angle from the zenith down
//! to 60° below the horizon, where the tripod hides the rest), first return with range
//! noise. A beam meeting glass comes back from it with a small probability and otherwise
//! goes through, so the cloud holds the few pane returns and the see-through points
//! behind every window and glass door panel (seed 001 §3.2.1).

use nalgebra::{Rotation3, Vector3};
use rayon::prelude::*;

use super::building::{Building, Quad, Surface, other_axes};
use crate::util::rng::{hash, stream, unit_from_bits};

/// Share of beams that glass returns.
const GLASS_RETURN: f64 = 0.12;
/// Range noise (1 σ), metres: a phase-based scanner at room distances.
const RANGE_NOISE_M: f64 = 0.0015;
/// Lowest polar angle the scanner reaches, from the zenith.
const POLAR_SPAN_DEG: f64 = 150.0;

/// What a beam (or a pixel's ray) meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray.
    pub range: f64,
    /// The surface hit.
    pub surface: Surface,
    /// The instance of the first glass the ray passed through (0 = none).
    pub through: u32,
}

/// The nearest surface along the ray `origin + t · direction`; glass is passed through
/// unless `glass_returns(instance)` says this beam comes back from it.
pub fn cast(
    building: &Building,
    origin: &Vector3<f64>,
    direction: &Vector3<f64>,
    mut glass_returns: impl FnMut() -> bool,
) -> Option<Hit> {
    let mut through = 0;
    let mut start = 1e-9;
    loop {
        let (range, quad) = nearest(&building.quads, origin, direction, start)?;
        if quad.surface.glass && !glass_returns() {
            if through == 0 {
                through = quad.surface.instance;
            }
            start = range + 1e-9;
            continue;
        }
        return Some(Hit {
            range,
            surface: quad.surface,
            through,
        });
    }
}

fn nearest<'a>(
    quads: &'a [Quad],
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    start: f64,
) -> Option<(f64, &'a Quad)> {
    let mut best: Option<(f64, &Quad)> = None;
    for q in quads {
        let da = d[q.axis];
        if da.abs() < 1e-12 {
            continue;
        }
        let t = (q.coord - o[q.axis]) / da;
        if t <= start || best.is_some_and(|(b, _)| t >= b) {
            continue;
        }
        let [a, b] = other_axes(q.axis);
        let (pa, pb) = (o[a] + t * d[a], o[b] + t * d[b]);
        if (q.lo[0]..=q.hi[0]).contains(&pa) && (q.lo[1]..=q.hi[1]).contains(&pb) {
            best = Some((t, q));
        }
    }
    best
}

/// One return of a scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Return {
    /// Scanner-frame position.
    pub in_scanner: Vector3<f64>,
    /// World position.
    pub in_world: Vector3<f64>,
    /// What it hit.
    pub hit: Hit,
    /// Grid row.
    pub row: u32,
    /// Grid column.
    pub column: u32,
}

/// A station's grid: `columns` over 360°, rows at the same step over the polar span.
pub fn grid_rows(columns: u32) -> u32 {
    ((f64::from(columns) * POLAR_SPAN_DEG / 360.0).round() as u32).max(1)
}

/// Scans from `centre` with the scanner's x axis at `yaw` (radians, about z): every beam
/// that returns, in row-major grid order.
pub fn scan(
    building: &Building,
    centre: Vector3<f64>,
    yaw: f64,
    columns: u32,
    seed: u64,
    station: u64,
) -> Vec<Return> {
    let rows = grid_rows(columns);
    let world_from_scanner = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
    let step = std::f64::consts::TAU / f64::from(columns);
    (0..rows)
        .into_par_iter()
        .flat_map_iter(|row| {
            (0..columns).filter_map(move |column| {
                let theta = (f64::from(row) + 0.5) * step;
                let phi = (f64::from(column) + 0.5) * step;
                let local = Vector3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                let direction = world_from_scanner * local;
                let beam = u64::from(row) * u64::from(columns) + u64::from(column);
                let mut draws = 0u64;
                let hit = cast(building, &centre, &direction, || {
                    draws += 1;
                    unit_from_bits(hash(&[seed, station, beam, draws])) < GLASS_RETURN
                })?;
                let noise = stream(seed ^ 0x0A5E, station, beam).gaussian() * RANGE_NOISE_M;
                let range = hit.range + noise;
                Some(Return {
                    in_scanner: local * range,
                    in_world: centre + direction * range,
                    hit,
                    row,
                    column,
                })
            })
        })
        .collect()
}
