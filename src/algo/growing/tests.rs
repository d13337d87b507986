use super::*;
use crate::algo::spatial_index::IndexParams;
use crate::testing::clouds::jittered_plane;
use crate::util::rng::SplitMix64;

/// A synthetic cloud with analytic normals and per-point colours.
struct Scene {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    colors: Vec<[u8; 3]>,
}

impl Scene {
    fn index(&self) -> SpatialIndex {
        SpatialIndex::build(&self.positions, &IndexParams::default())
    }

    fn input(&self) -> GrowingInput<'_> {
        GrowingInput {
            normals: Normals::CloudOrder(&self.normals),
            colors: Some(Colors::CloudOrder(&self.colors)),
            eligible: None,
            blocked: None,
            weak: None,
        }
    }

    /// Labels with class `class` the points within `radius` of `center`.
    fn seed(&self, labels: &mut PointLabels, center: [f32; 3], radius: f32, class: u16) {
        for (i, p) in self.positions.iter().enumerate() {
            let d2: f32 = (0..3).map(|a| (p[a] - center[a]).powi(2)).sum();
            if d2 <= radius * radius {
                labels.class[i] = class;
                labels.source[i] = LabelSource::Projected;
            }
        }
    }
}

/// A floor z = 0 (x in [0, 1)) meeting a wall x = 1 (z in (0, 0.6)) at a 90° crease;
/// 1 cm spacing, one grey.
fn crease(rng: &mut SplitMix64) -> (Scene, usize) {
    let floor = jittered_plane(1.0, 0.6, 0.0, 0.01, rng);
    let floor_len = floor.len();
    let wall: Vec<[f32; 3]> = jittered_plane(0.6, 0.6, 0.0, 0.01, rng)
        .into_iter()
        .map(|p| [1.0, p[1], p[0]])
        .collect();
    let mut normals = vec![[0.0, 0.0, 1.0]; floor_len];
    normals.extend(vec![[-1.0, 0.0, 0.0]; wall.len()]);
    let positions = [floor, wall].concat();
    let colors = vec![[128, 128, 128]; positions.len()];
    (
        Scene {
            positions,
            normals,
            colors,
        },
        floor_len,
    )
}

/// Seed 002's criteria, which most tests here pin down (the contrast rule has its own).
fn params() -> GrowingParams {
    GrowingParams {
        gsd_m: 0.005,
        colour: ColourRule::Threshold,
        ..GrowingParams::default()
    }
}

fn grow(scene: &Scene, labels: &mut PointLabels, params: &GrowingParams) -> GrowingResult {
    grow_regions(&scene.index(), &scene.input(), labels, params, |_| {
        ControlFlow::Continue(())
    })
    .unwrap()
}

#[test]
fn growth_covers_the_plane_and_stops_at_a_crease() {
    let (scene, floor_len) = crease(&mut SplitMix64::new(1));
    let mut labels = PointLabels::unlabeled(scene.positions.len());
    scene.seed(&mut labels, [0.3, 0.3, 0.0], 0.03, 2);
    let seeds = labels.class.iter().filter(|c| **c == 2).count();
    let result = grow(&scene, &mut labels, &params());
    let floor_grown = labels.class[..floor_len]
        .iter()
        .filter(|c| **c == 2)
        .count();
    assert_eq!(floor_grown, floor_len, "the whole floor is reachable");
    assert!(
        labels.class[floor_len..].iter().all(|c| *c == 0),
        "growth climbed the wall"
    );
    assert_eq!(result.grown, floor_len - seeds);
    assert!(!result.cancelled);
    assert_eq!(
        result.class_counts,
        vec![ClassCount {
            class: 2,
            points: floor_len
        }]
    );
    assert!(
        labels
            .source
            .iter()
            .filter(|s| **s == LabelSource::Grown)
            .count()
            == result.grown
    );

    // Each criterion alone stops at the crease. Normal only (plane criterion open):
    let mut only_normal = PointLabels::unlabeled(scene.positions.len());
    scene.seed(&mut only_normal, [0.3, 0.3, 0.0], 0.03, 2);
    let p = GrowingParams {
        max_plane_angle_deg: 90.0,
        ..params()
    };
    grow(&scene, &mut only_normal, &p);
    assert!(only_normal.class[floor_len..].iter().all(|c| *c == 0));
}

#[test]
fn the_expansion_vector_stops_growth_at_a_step() {
    // Two parallel floors 1.5 cm apart (x < 0.5 at z = 0, x ≥ 0.5 at z = 0.015): the
    // normals agree everywhere, so only criterion 2 can keep growth on its level. Any
    // vector between the levels within r = 2.5 cm is at least asin(1.5 / 2.5) = 37°
    // off the plane.
    let mut rng = SplitMix64::new(8);
    let positions: Vec<[f32; 3]> = jittered_plane(1.0, 0.4, 0.0, 0.01, &mut rng)
        .into_iter()
        .map(|p| if p[0] < 0.5 { p } else { [p[0], p[1], 0.015] })
        .collect();
    let scene = Scene {
        normals: vec![[0.0, 0.0, 1.0]; positions.len()],
        colors: vec![[90, 90, 90]; positions.len()],
        positions,
    };
    let run = |params: &GrowingParams| {
        let mut labels = PointLabels::unlabeled(scene.positions.len());
        scene.seed(&mut labels, [0.2, 0.2, 0.0], 0.03, 2);
        grow(&scene, &mut labels, params);
        let upper: Vec<bool> = scene.positions.iter().map(|p| p[0] >= 0.5).collect();
        let lower_all = labels
            .class
            .iter()
            .zip(&upper)
            .filter(|(_, u)| !**u)
            .all(|(c, _)| *c == 2);
        let upper_any = labels.class.iter().zip(&upper).any(|(c, u)| *u && *c == 2);
        (lower_all, upper_any)
    };
    assert_eq!(run(&params()), (true, false));
    let open = GrowingParams {
        max_plane_angle_deg: 90.0,
        ..params()
    };
    assert_eq!(
        run(&open),
        (true, true),
        "control: without criterion 2 the step is crossed"
    );
}

#[test]
fn growth_stops_at_a_colour_boundary() {
    let mut rng = SplitMix64::new(2);
    let positions = jittered_plane(1.0, 0.5, 0.0, 0.01, &mut rng);
    // Left half stone grey with ±6 texture noise, right half lichen yellow.
    let colors: Vec<[u8; 3]> = positions
        .iter()
        .map(|p| {
            if p[0] < 0.5 {
                let t = (rng.range_f32(-6.0, 6.0)) as i16;
                [(150 + t) as u8, (140 + t) as u8, (125 + t) as u8]
            } else {
                [200, 180, 60]
            }
        })
        .collect();
    let scene = Scene {
        normals: vec![[0.0, 0.0, 1.0]; positions.len()],
        positions,
        colors,
    };
    let mut labels = PointLabels::unlabeled(scene.positions.len());
    scene.seed(&mut labels, [0.1, 0.25, 0.0], 0.03, 1);
    grow(&scene, &mut labels, &params());
    for (p, c) in scene.positions.iter().zip(&labels.class) {
        assert_eq!(*c == 1, p[0] < 0.5, "point {p:?} class {c}");
    }
    // The yellow half is ΔE ≈ 50 from the grey class: a loose threshold crosses it.
    let mut loose = PointLabels::unlabeled(scene.positions.len());
    scene.seed(&mut loose, [0.1, 0.25, 0.0], 0.03, 1);
    let p = GrowingParams {
        max_delta_e: 80.0,
        ..params()
    };
    grow(&scene, &mut loose, &p);
    assert!(loose.class.iter().all(|c| *c == 1));
}

#[test]
fn textured_classes_grow_within_their_own_colour_spread() {
    let mut rng = SplitMix64::new(5);
    let positions = jittered_plane(1.0, 0.5, 0.0, 0.01, &mut rng);
    // Left half: a lichen-like texture, the two tones alternating point by point; right
    // half grey. CIELAB (D65, from the CIE formulas in numpy): the tones are
    // (73.1, −6.2, 60.8) and (47.5, −8.4, 42.9), ΔE 31.3 apart, so every textured point
    // is ΔE 15.7 from their mean (σ = 15.7); the grey (46.4, 0, 0) is ΔE 54 from it.
    let colors: Vec<[u8; 3]> = positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if p[0] >= 0.5 {
                [110, 110, 110]
            } else if i % 2 == 0 {
                [200, 180, 60]
            } else {
                [120, 115, 35]
            }
        })
        .collect();
    let scene = Scene {
        normals: vec![[0.0, 0.0, 1.0]; positions.len()],
        positions,
        colors,
    };
    let run = |params: &GrowingParams| {
        let mut labels = PointLabels::unlabeled(scene.positions.len());
        scene.seed(&mut labels, [0.2, 0.25, 0.0], 0.05, 1);
        let result = grow(&scene, &mut labels, params);
        (labels, result)
    };
    // One threshold of ΔE 12 admits no textured point.
    let uniform = GrowingParams {
        delta_e_per_spread: 0.0,
        ..params()
    };
    assert_eq!(run(&uniform).1.grown, 0);
    // 1.5 σ ≈ 23.5 admits the whole texture and still stops at the grey.
    let (labels, result) = run(&params());
    assert!(result.grown > 2000);
    for (p, c) in scene.positions.iter().zip(&labels.class) {
        assert_eq!(*c == 1, p[0] < 0.5, "point {p:?} class {c}");
    }
    // The cap bounds the threshold: at most ΔE 15 admits nothing either.
    let capped = GrowingParams {
        max_textured_delta_e: 15.0,
        ..params()
    };
    assert_eq!(run(&capped).1.grown, 0);
}

#[test]
fn waves_are_reported_cancellable_and_deterministic() {
    let (scene, _) = crease(&mut SplitMix64::new(3));
    let start = |labels: &mut PointLabels| {
        scene.seed(labels, [0.2, 0.2, 0.0], 0.02, 2);
        scene.seed(labels, [0.8, 0.4, 0.0], 0.02, 3);
    };
    let index = scene.index();
    let mut full = PointLabels::unlabeled(scene.positions.len());
    start(&mut full);
    let mut waves = Vec::new();
    let result = grow_regions(&index, &scene.input(), &mut full, &params(), |w| {
        waves.push((w.wave, w.added.to_vec(), w.class_counts.to_vec()));
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(waves.len(), result.waves);
    assert!(
        waves
            .iter()
            .enumerate()
            .all(|(i, w)| w.0 == i + 1 && !w.1.is_empty())
    );
    assert_eq!(waves.iter().map(|w| w.1.len()).sum::<usize>(), result.grown);
    let last = &waves[waves.len() - 1].2;
    assert_eq!(last.len(), 2);
    assert_eq!(
        last.iter().map(|c| c.points).sum::<usize>(),
        full.class.iter().filter(|c| **c != 0).count()
    );
    // Both classes took part of the floor; the two meet somewhere in between.
    assert!(last.iter().all(|c| c.points > 1000));

    let mut again = PointLabels::unlabeled(scene.positions.len());
    start(&mut again);
    grow_regions(&index, &scene.input(), &mut again, &params(), |_| {
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(again, full, "same input, same labels");
    // Labels are written per thread's range of the cloud: any thread count gives the same.
    for threads in [1, 3] {
        let mut other = PointLabels::unlabeled(scene.positions.len());
        start(&mut other);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let index = scene.index();
            grow_regions(&index, &scene.input(), &mut other, &params(), |_| {
                ControlFlow::Continue(())
            })
            .unwrap()
        });
        assert_eq!(other, full, "{threads} threads, same labels");
    }

    let mut cut = PointLabels::unlabeled(scene.positions.len());
    start(&mut cut);
    let result = grow_regions(&index, &scene.input(), &mut cut, &params(), |w| {
        if w.wave == 2 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap();
    assert!(result.cancelled);
    assert_eq!(result.waves, 2);
    let expected: usize = waves[..2].iter().map(|w| w.1.len()).sum();
    assert_eq!(result.grown, expected);
    for w in &waves[..2] {
        assert!(
            w.1.iter()
                .all(|&i| cut.class[i as usize] == full.class[i as usize])
        );
    }
    assert_eq!(
        cut.source
            .iter()
            .filter(|s| **s == LabelSource::Grown)
            .count(),
        expected
    );
}

#[test]
fn conflicts_go_to_the_closer_colour_then_the_lower_class() {
    // Two seeds of classes 5 and 3 at equal distance from one candidate in the middle.
    let positions = vec![[0.0, 0.0, 0.0], [0.02, 0.0, 0.0], [0.01, 0.0, 0.0]];
    let normals = vec![[0.0, 0.0, 1.0]; 3];
    let run = |colors: Vec<[u8; 3]>| {
        let scene = Scene {
            positions: positions.clone(),
            normals: normals.clone(),
            colors,
        };
        let mut labels = PointLabels::unlabeled(3);
        labels.class[0] = 5;
        labels.class[1] = 3;
        grow(&scene, &mut labels, &params());
        labels.class[2]
    };
    assert_eq!(
        run(vec![[100, 100, 100]; 3]),
        3,
        "equal ΔE: the lower class id"
    );
    assert_eq!(
        run(vec![[100, 100, 100], [110, 100, 100], [101, 100, 100]]),
        5,
        "smaller ΔE wins"
    );
}

#[test]
fn ineligible_points_restricted_classes_and_bad_input() {
    let (scene, floor_len) = crease(&mut SplitMix64::new(4));
    let index = scene.index();
    let eligible: Vec<bool> = scene.positions.iter().map(|p| p[0] < 0.5).collect();
    let input = GrowingInput {
        eligible: Some(&eligible),
        ..scene.input()
    };
    let mut labels = PointLabels::unlabeled(scene.positions.len());
    scene.seed(&mut labels, [0.2, 0.3, 0.0], 0.02, 2);
    scene.seed(&mut labels, [0.9, 0.3, 0.0], 0.02, 4);
    let p = GrowingParams {
        classes: Some(vec![2]),
        ..params()
    };
    let result = grow_regions(&index, &input, &mut labels, &p, |_| {
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(result.class_counts.len(), 1);
    for (i, pos) in scene.positions[..floor_len].iter().enumerate() {
        if labels.source[i] == LabelSource::Grown {
            assert!(pos[0] < 0.5 && labels.class[i] == 2);
        }
    }
    assert!(
        labels.class.iter().filter(|c| **c == 4).count() < 20,
        "class 4 must not grow"
    );

    let short = GrowingInput {
        normals: Normals::CloudOrder(&scene.normals[..3]),
        ..scene.input()
    };
    let err = grow_regions(&index, &short, &mut labels, &p, |_| {
        ControlFlow::Continue(())
    });
    assert!(matches!(
        err,
        Err(GrowingError::LengthMismatch {
            column: "normals",
            ..
        })
    ));

    let empty = SpatialIndex::build(&[], &IndexParams::default());
    let none = GrowingInput {
        normals: Normals::SlotOrder(&[]),
        colors: None,
        eligible: None,
        blocked: None,
        weak: None,
    };
    let mut no_labels = PointLabels::unlabeled(0);
    let result = grow_regions(&empty, &none, &mut no_labels, &p, |_| {
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(result.grown, 0);
}

/// The wave rule of the module docs written out naively — every open point against every
/// frontier member — for comparison with the cell-based implementation: the labels added
/// by each wave.
fn reference_waves(scene: &Scene, seeds: &[u16], params: &GrowingParams) -> Vec<Vec<(u32, u16)>> {
    use crate::algo::color::{delta_e76_squared, srgb_to_lab};
    let n = scene.positions.len();
    let lab: Vec<[f32; 3]> = scene.colors.iter().map(|&c| srgb_to_lab(c)).collect();
    let mut class = seeds.to_vec();
    let ids: Vec<u16> = (1..u16::MAX).filter(|c| class.contains(c)).collect();
    // Per class: (count, Σ lab, Σ normal) in f64, as the running means are kept.
    let mut sums: Vec<(f64, [f64; 3], [f64; 3])> = vec![(0.0, [0.0; 3], [0.0; 3]); ids.len()];
    let slot = |c: u16| ids.iter().position(|&x| x == c).unwrap();
    let add = |sums: &mut Vec<(f64, [f64; 3], [f64; 3])>, i: usize, c: u16| {
        let s = &mut sums[slot(c)];
        s.0 += 1.0;
        for (a, (l, n)) in lab[i].iter().zip(scene.normals[i]).enumerate() {
            s.1[a] += f64::from(*l);
            s.2[a] += f64::from(n);
        }
    };
    let mut frontier: Vec<usize> = (0..n).filter(|&i| class[i] != 0).collect();
    for &i in &frontier {
        add(&mut sums, i, class[i]);
    }
    let means = |sums: &[(f64, [f64; 3], [f64; 3])]| -> Vec<([f32; 3], [f32; 3])> {
        sums.iter()
            .map(|(count, l, nrm)| {
                let len = nrm.iter().map(|x| x * x).sum::<f64>().sqrt();
                (
                    l.map(|x| (x / count) as f32),
                    nrm.map(|x| if len > 0.0 { (x / len) as f32 } else { 0.0 }),
                )
            })
            .collect()
    };
    let first = means(&sums);
    let mut spread2 = vec![0.0f64; ids.len()];
    for &i in &frontier {
        spread2[slot(class[i])] += f64::from(delta_e76_squared(lab[i], first[slot(class[i])].0));
    }
    let thresholds: Vec<f32> = spread2
        .iter()
        .zip(&sums)
        .map(|(s2, s)| params.delta_e_threshold((s2 / s.0).sqrt() as f32))
        .collect();
    let r2 = params.radius_m().powi(2);
    let cos_normal = params
        .max_normal_angle_deg
        .clamp(0.0, 180.0)
        .to_radians()
        .cos();
    let sin_plane = params
        .max_plane_angle_deg
        .clamp(0.0, 90.0)
        .to_radians()
        .sin();
    let mut waves = Vec::new();
    loop {
        let current = means(&sums);
        let mut added = Vec::new();
        for c in (0..n).filter(|&c| class[c] == 0) {
            let mut best: Option<u64> = None;
            for &m in &frontier {
                let k = slot(class[m]);
                let nm = match params.normal_reference {
                    NormalReference::Local => scene.normals[m],
                    NormalReference::Global => current[k].1,
                };
                let (q, p, nq) = (scene.positions[c], scene.positions[m], scene.normals[c]);
                let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let cos = nq[0] * nm[0] + nq[1] * nm[1] + nq[2] * nm[2];
                let along = d[0] * nm[0] + d[1] * nm[1] + d[2] * nm[2];
                let de2 = delta_e76_squared(lab[c], current[k].0);
                let accepts = nm != [0.0; 3]
                    && d2 <= r2
                    && cos >= cos_normal
                    && along * along <= sin_plane * sin_plane * d2
                    && de2 <= thresholds[k] * thresholds[k];
                if accepts {
                    let key = u64::from(de2.to_bits()) << 16 | u64::from(ids[k]);
                    best = Some(best.map_or(key, |b| b.min(key)));
                }
            }
            if let Some(key) = best {
                added.push((c as u32, (key & 0xffff) as u16));
            }
        }
        if added.is_empty() {
            return waves;
        }
        for &(c, k) in &added {
            class[c as usize] = k;
            add(&mut sums, c as usize, k);
        }
        frontier = added.iter().map(|&(c, _)| c as usize).collect();
        waves.push(added);
    }
}

/// Three classes on a folded, two-coloured surface: the cell-based waves add exactly the
/// points the naive rule adds, wave by wave, with local and with global normals.
#[test]
fn waves_match_the_naive_rule() {
    let mut rng = SplitMix64::new(11);
    let floor = jittered_plane(0.8, 0.8, 0.0, 0.02, &mut rng);
    let ramp: Vec<[f32; 3]> = jittered_plane(0.5, 0.8, 0.0, 0.02, &mut rng)
        .into_iter()
        .map(|p| [0.8 + p[0] * 0.9, p[1], p[0] * 0.44])
        .collect();
    let floor_len = floor.len();
    let positions = [floor, ramp].concat();
    let tilt = 1.0 / (0.9f32 * 0.9 + 0.44 * 0.44).sqrt();
    // Growth judges packed normals: the scene's are ones packing keeps exactly, so the
    // naive rule sees the very same normals.
    let ramp_normal = PackedNormal::pack([-0.44 * tilt, 0.0, 0.9 * tilt]).unpack();
    let normals: Vec<[f32; 3]> = (0..positions.len())
        .map(|i| {
            if i < floor_len {
                [0.0, 0.0, 1.0]
            } else {
                ramp_normal
            }
        })
        .collect();
    let colors: Vec<[u8; 3]> = positions
        .iter()
        .map(|p| {
            let jitter = (rng.unit_f32() * 20.0) as u8;
            if p[1] < 0.45 {
                [120 + jitter, 110, 100]
            } else {
                [60, 90 + jitter, 60]
            }
        })
        .collect();
    let scene = Scene {
        positions,
        normals,
        colors,
    };
    let mut labels = PointLabels::unlabeled(scene.positions.len());
    scene.seed(&mut labels, [0.2, 0.2, 0.0], 0.05, 2);
    scene.seed(&mut labels, [0.3, 0.7, 0.0], 0.05, 3);
    scene.seed(&mut labels, [0.6, 0.4, 0.0], 0.04, 4);
    let seeds = labels.class.clone();
    for reference in [NormalReference::Local, NormalReference::Global] {
        let p = GrowingParams {
            gsd_m: 0.008,
            max_normal_angle_deg: 15.0,
            normal_reference: reference,
            colour: ColourRule::Threshold,
            ..GrowingParams::default()
        };
        let expected = reference_waves(&scene, &seeds, &p);
        assert!(
            expected.len() > 5,
            "{reference:?}: the scene grows over several waves"
        );
        let index = scene.index();
        let slot_normals = index.to_slot_order_with(&scene.normals, |n| PackedNormal::pack(*n));
        let slot_colors = index.to_slot_order(&scene.colors);
        let in_slot_order = GrowingInput {
            normals: Normals::SlotOrder(&slot_normals),
            colors: Some(Colors::SlotOrder(&slot_colors)),
            ..scene.input()
        };
        for input in [scene.input(), in_slot_order] {
            let mut grown = labels.clone();
            let mut waves = Vec::new();
            grow_regions(&index, &input, &mut grown, &p, |w| {
                let mut added: Vec<(u32, u16)> = w
                    .added
                    .iter()
                    .map(|&i| (i, w.labels.class[i as usize]))
                    .collect();
                added.sort_unstable();
                waves.push(added);
                ControlFlow::Continue(())
            })
            .unwrap();
            assert_eq!(waves.len(), expected.len(), "{reference:?}: wave count");
            for (w, (got, want)) in waves.iter().zip(&expected).enumerate() {
                assert_eq!(got, want, "{reference:?}: wave {}", w + 1);
            }
        }
    }
}

#[test]
fn waves_carry_a_rising_estimate_of_the_growth_done() {
    // Two seeds on the crease's floor: the waves widen as rings, then shrink once the
    // classes meet each other, the floor's edges and the crease.
    let (scene, _) = crease(&mut SplitMix64::new(5));
    let mut labels = PointLabels::unlabeled(scene.positions.len());
    scene.seed(&mut labels, [0.2, 0.2, 0.0], 0.02, 2);
    scene.seed(&mut labels, [0.8, 0.4, 0.0], 0.02, 3);
    let mut waves = Vec::new();
    let result = grow_regions(
        &scene.index(),
        &scene.input(),
        &mut labels,
        &params(),
        |w| {
            waves.push((w.added.len(), w.estimate));
            ControlFlow::Continue(())
        },
    )
    .unwrap();
    let given: Vec<(f32, f32)> = waves
        .iter()
        .scan(0, |done, &(added, estimate)| {
            *done += added;
            Some((*done as f32 / result.grown as f32, estimate))
        })
        .filter_map(|(truth, estimate)| estimate.map(|e| (truth, e)))
        .collect();
    assert!(!given.is_empty(), "no estimate in {} waves", waves.len());
    assert!(given.windows(2).all(|w| w[1].1 >= w[0].1), "{given:?}");
    assert!(given.iter().all(|&(_, e)| e > 0.0 && e < 1.0), "{given:?}");
    // By the last wave the forecast knows growth is nearly over.
    let (_, last) = given[given.len() - 1];
    assert!(last > 0.8, "last estimate {last}");
}
