//! Propagation on data its defaults were not chosen on (SPEC §4.1–4.4): demo seeds other
//! than the CLI tests' (7), photo triples drawn at random (never the best), masks shifted,
//! dilated and eroded by two pixels as a segmenter's are, a low-contrast variant, a cloud
//! without colours and the scene at 1/100 scale. The figures are `BENCHMARKS.md`'s
//! "Propagation robustness" table (three triples per seed; here the first two of the same
//! draw), and every bound sits below the worst figure measured there. mIoU is over the
//! anomaly patches the photos see ([`seen_patches`]): a patch no photo shows can only be
//! found by chance.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use ashlar::algo::propagate::{Criteria, PropagateParams};
use ashlar::demo::click_loop::{PatchOutcome, click_every_patch};
use ashlar::demo::robustness::{
    CaseResult, Perturbation, TruthScene, load_or_generate, random_photo_sets, run_case, scaled,
    seen_patches, suite_params,
};
use ashlar::demo::site::Site;
use ashlar::demo::{Contrast, DemoParams};
use ashlar::io::masks::ImageMasks;
use ashlar::model::Scene;

/// Random photo triples per scene.
const TRIPLES: usize = 2;

/// One demo scene with its ground truth and photo triples.
struct Fixture {
    scene: Scene,
    masks: Vec<ImageMasks>,
    truth: Vec<u16>,
    sets: Vec<Vec<usize>>,
    counted: Vec<Vec<bool>>,
}

impl Fixture {
    /// The worst seen-patch mIoU and stone leak over the triples, on `scene` (this
    /// fixture's, or a variant of it).
    fn worst(&self, scene: &Scene, perturbation: Perturbation, criteria: Criteria) -> Worst {
        let mut params = PropagateParams {
            criteria,
            ..PropagateParams::default()
        };
        params.growing.gsd_m = scene.gsd_median().expect("the demo has a GSD") as f32;
        let mut worst = Worst {
            miou: f64::INFINITY,
            leak: 0.0,
        };
        for (set, counted) in self.sets.iter().zip(&self.counted) {
            let r: CaseResult = run_case(
                scene,
                &self.masks,
                &self.truth,
                counted,
                set,
                perturbation,
                &params,
            )
            .unwrap();
            worst.miou = worst.miou.min(r.seen_miou);
            worst.leak = worst.leak.max(r.stone_leak);
        }
        worst
    }
}

/// The worst case over the triples.
#[derive(Clone, Copy, Debug)]
struct Worst {
    miou: f64,
    leak: f64,
}

/// Where the scene of `params` is generated (its `out` is ignored).
fn scene_dir(params: &DemoParams) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "ashlar-robustness-{}-{:?}-{}",
        params.seed, params.contrast, params.points
    ))
}

/// Generates the demo scene of `params` afresh and loads it with its ground truth.
fn generated(mut params: DemoParams) -> TruthScene {
    let dir = scene_dir(&params);
    let _ = std::fs::remove_dir_all(&dir);
    params.out = dir;
    load_or_generate(&params).unwrap()
}

/// The scenes generated so far, by seed and contrast.
type Fixtures = Vec<(u64, Contrast, &'static Fixture)>;

/// The scene of `seed` in `contrast`, generated once per test run.
fn fixture(seed: u64, contrast: Contrast) -> &'static Fixture {
    static CACHE: OnceLock<Mutex<Fixtures>> = OnceLock::new();
    let mut cache = CACHE.get_or_init(Default::default).lock().unwrap();
    if let Some((.., f)) = cache.iter().find(|(s, c, _)| *s == seed && *c == contrast) {
        return f;
    }
    let TruthScene {
        scene,
        truth,
        masks,
    } = generated(suite_params(PathBuf::new(), seed, contrast, 300_000));
    let sets = random_photo_sets(masks.len(), 3, TRIPLES, seed);
    let site = Site::build(seed);
    let counted = sets
        .iter()
        .map(|set| seen_patches(&site, &scene, &masks, &truth, set).unwrap())
        .collect();
    let fixture: &'static Fixture = Box::leak(Box::new(Fixture {
        scene,
        masks,
        truth,
        sets,
        counted,
    }));
    cache.push((seed, contrast, fixture));
    fixture
}

/// Masks a few pixels off keep most of what the photos see, without leaking into stone,
/// and far better than seed 002's criteria keep it (measured over these two triples,
/// worst of seeds 3 and 11: eroded 0.883, the others as in `BENCHMARKS.md`'s three-triple
/// table: exact 0.949, shifted 0.914, dilated 0.938, leak ≤ 0.35 %; seed 002's on dilated
/// masks 0.33–0.38).
#[test]
fn imperfect_masks_on_unseen_seeds() {
    for seed in [3, 11] {
        let f = fixture(seed, Contrast::Normal);
        let cases = [
            (Perturbation::Exact, 0.90),
            (Perturbation::Shifted(2, 2), 0.87),
            (Perturbation::Shifted(-2, -2), 0.87),
            (Perturbation::Dilated(2), 0.90),
            (Perturbation::Eroded(2), 0.83),
        ];
        for (perturbation, bound) in cases {
            let w = f.worst(&f.scene, perturbation, Criteria::Robust);
            println!("seed {seed}, {}: {w:?}", perturbation.name());
            assert!(
                w.miou >= bound,
                "seed {seed}, {}: mIoU {:.3}",
                perturbation.name(),
                w.miou
            );
            assert!(w.leak <= 0.005, "seed {seed}: stone leak {:.4}", w.leak);
        }
        let robust = f.worst(&f.scene, Perturbation::Dilated(2), Criteria::Robust);
        let seed002 = f.worst(&f.scene, Perturbation::Dilated(2), Criteria::Seed002);
        assert!(
            robust.miou >= seed002.miou + 0.4,
            "seed {seed}, dilated masks: {robust:?} vs seed 002's {seed002:?}"
        );
    }
}

/// Without colours growth only closes gaps, and stays out of stone (measured worst:
/// exact 0.819, shifted 0.678, leak 0.72 %).
#[test]
fn clouds_without_colours() {
    for seed in [3, 11] {
        let f = fixture(seed, Contrast::Normal);
        let mut bare = f.scene.clone();
        bare.cloud.as_mut().unwrap().colors = None;
        for (perturbation, bound) in [
            (Perturbation::Exact, 0.78),
            (Perturbation::Shifted(2, 2), 0.64),
        ] {
            let w = f.worst(&bare, perturbation, Criteria::Robust);
            println!("seed {seed}, no colours, {}: {w:?}", perturbation.name());
            assert!(
                w.miou >= bound,
                "seed {seed}, {}: {w:?}",
                perturbation.name()
            );
            assert!(w.leak <= 0.01, "seed {seed}: {w:?}");
        }
    }
}

/// The same scene in centimetres-as-metres (every length / 100) labels the same points:
/// no length in the defaults is absolute.
#[test]
fn other_units_give_the_same_result() {
    let f = fixture(3, Contrast::Normal);
    let base = f.worst(&f.scene, Perturbation::Shifted(2, 2), Criteria::Robust);
    let small = f.worst(
        &scaled(&f.scene, 0.01),
        Perturbation::Shifted(2, 2),
        Criteria::Robust,
    );
    assert!(
        (base.miou - small.miou).abs() <= 0.005,
        "{base:?} at scale 1, {small:?} at 1/100"
    );
}

/// Anomalies within ΔE 10 of their stone (grey-green lichen on grey stone) grow without
/// flooding it, also from masks that bleed over their borders, whose seeds hold the stone
/// around them: growth must not follow that stone's tone across the wall (measured: seed
/// 5 exact 0.859, shifted 0.845, dilated 0.879, leak ≤ 0.26 %; seed 11 dilated 0.842,
/// leak 0.42 %, where judging candidates against the patch's surround alone gave 0.654
/// and a 5.6 % leak). Masks short of their patches leave a rim labelled as the stone
/// around, near the masks' borders; the class seeded next to it takes it back (measured:
/// seed 5 0.790, seed 11 0.717; without that test 0.705 and 0.636).
#[test]
fn low_contrast_classes() {
    let cases = [
        (5, Perturbation::Exact, 0.83, 0.003),
        (5, Perturbation::Shifted(2, 2), 0.79, 0.003),
        (5, Perturbation::Dilated(2), 0.83, 0.006),
        (11, Perturbation::Dilated(2), 0.78, 0.006),
        (5, Perturbation::Eroded(2), 0.75, 0.003),
        (11, Perturbation::Eroded(2), 0.68, 0.003),
    ];
    for (seed, perturbation, bound, leak) in cases {
        let f = fixture(seed, Contrast::Low);
        let w = f.worst(&f.scene, perturbation, Criteria::Robust);
        let name = perturbation.name();
        println!("seed {seed}, low contrast, {name}: {w:?}");
        assert!(w.miou >= bound, "seed {seed}, {name}: {w:?}");
        assert!(w.leak <= leak, "seed {seed}, {name}: {w:?}");
    }
}

/// `ashlar demo --seed 23`, photo IMG_0004, the lichen patch at the wall's end corner
/// (spanning the end cap and the outer face): that photo's exact mask once labelled none
/// of the patch's points it sees, and a click mask there then grew lichen over 79 k stone
/// points. The photo must label the points it truly sees on lichen pixels (measured 0.99),
/// and growth from it must stay off the stone.
#[test]
fn seed_23_end_corner_is_labelled_from_its_photo() {
    use ashlar::model::labels::class_id::{LICHEN, STONE};
    let params = DemoParams {
        seed: 23,
        ..DemoParams::default()
    };
    let TruthScene {
        scene,
        truth,
        masks,
    } = generated(params.clone());
    let dir = scene_dir(&params);
    let objects: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("gt/objects.json")).unwrap())
            .unwrap();
    let patch = objects["patches"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["class"] == LICHEN && p["note"].as_str().unwrap().starts_with("end corner"))
        .expect("seed 23 has a lichen patch at the end corner");
    let centre: Vec<f64> = (0..3)
        .map(|i| patch["centre"][i].as_f64().unwrap())
        .collect();
    let radius = patch["radius_m"].as_f64().unwrap();

    let photo = masks
        .iter()
        .find(|m| scene.images[m.image].key() == "IMG_0004")
        .unwrap();
    let mask = photo.classes.as_ref().unwrap();
    let camera = &scene.images[photo.image].camera;
    let cloud = scene.cloud.as_ref().unwrap();
    let seen = ashlar::demo::visibility::sightings(&Site::build(23), camera, cloud).unwrap();
    let on_lichen_pixel = |i: usize| {
        camera
            .project(&cloud.world_position(i))
            .is_some_and(|[u, v]| {
                let (x, y) = (u as u32, v as u32);
                x < mask.width
                    && y < mask.height
                    && mask.values[(y * mask.width + x) as usize] == LICHEN
            })
    };
    let eligible: Vec<usize> = (0..cloud.len())
        .filter(|&i| {
            let p = cloud.world_position(i);
            let d =
                ((p.x - centre[0]).powi(2) + (p.y - centre[1]).powi(2) + (p.z - centre[2]).powi(2))
                    .sqrt();
            truth[i] == LICHEN
                && d <= radius + 0.1
                && seen[i].is_some_and(|s| s.visible() && s.resolved())
                && on_lichen_pixel(i)
        })
        .collect();
    assert!(eligible.len() > 500, "{} eligible points", eligible.len());

    let gsd = scene.gsd_median().unwrap() as f32;
    let run = |skip_growing: bool| {
        let mut params = PropagateParams {
            skip_growing,
            ..PropagateParams::default()
        };
        params.growing.gsd_m = gsd;
        let mut cloud = cloud.clone();
        let images =
            ashlar::algo::propagate::MaskedImage::of_scene(&scene, [(photo.image, mask, None)]);
        ashlar::algo::propagate::propagate(&mut cloud, &images, &scene.labels, &params, |_| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        cloud.labels.class
    };
    let projected = run(true);
    let labelled = eligible.iter().filter(|&&i| projected[i] == LICHEN).count();
    println!(
        "{labelled} of {} eligible corner points labelled",
        eligible.len()
    );
    assert!(
        labelled * 100 >= eligible.len() * 90,
        "{labelled} of {} corner points labelled lichen",
        eligible.len()
    );
    let grown = run(false);
    let stone = truth.iter().filter(|&&t| t == STONE).count();
    let lichen_on_stone = (grown.iter().zip(&truth))
        .filter(|(p, t)| **p == LICHEN && **t == STONE)
        .count();
    println!("{lichen_on_stone} stone points grown as lichen of {stone}");
    assert!(
        lichen_on_stone * 100 <= stone,
        "lichen grew over {lichen_on_stone} of {stone} stone points"
    );
}

/// The whole loop on one photo per patch: clicks → the weight-free segmenter's mask →
/// that mask alone propagated (the photo annotated in part) → the patch's 3D IoU. Measured
/// on seed 11 (`BENCHMARKS.md`, "The whole loop"): 18 of its 19 patches reach 0.8, 16 with
/// one click; the last, a 35-point lichen patch, stays at 0.743, as growth takes back the
/// projected labels of its rim. The healing patch a cast shadow crosses needs its second
/// click on the shadowed part (0.51 when one colour model covered both clicks).
#[test]
fn clicks_on_one_photo_reach_each_patch_in_3d() {
    let f = fixture(11, Contrast::Normal);
    let site = Site::build(11);
    let mut params = PropagateParams::default();
    params.growing.gsd_m = f.scene.gsd_median().unwrap() as f32;
    let outcomes = click_every_patch(&site, &f.scene, &f.masks, &f.truth, &params, 3, 0.8).unwrap();
    for o in &outcomes {
        println!(
            "class {} ({} points), image {}: {:?}",
            o.class, o.points, o.image, o.iou
        );
    }
    assert!(
        outcomes.len() >= 15,
        "only {} patches clicked",
        outcomes.len()
    );
    let last = |o: &PatchOutcome| *o.iou.last().unwrap();
    let reached = outcomes.iter().filter(|o| last(o) >= 0.8).count();
    assert!(
        reached + 2 >= outcomes.len(),
        "{reached} of {} reach 0.8",
        outcomes.len()
    );
    let one_click = outcomes
        .iter()
        .filter(|o| o.clicks == 1 && last(o) >= 0.8)
        .count();
    assert!(
        one_click + 4 >= outcomes.len(),
        "{one_click} need one click"
    );
    for o in &outcomes {
        assert!(last(o) >= 0.7, "{o:?}");
    }
}
