//! The propagation robustness table of `BENCHMARKS.md`: anomaly mIoU and the stone →
//! anomaly leak on demo seeds the defaults were not chosen on, from photo triples drawn at
//! random, with masks exact, shifted, dilated and eroded, on a low-contrast variant, a cloud
//! without colours and the scene at 1/100 scale; with SPEC §4.4's criteria and with seed
//! 002's.
//!
//! `cargo run --release --example propagation_robustness -- DIR [seeds=3,5,11]
//! [points=300000] [triples=3] [only=TEXT,…]`: scenes are generated into DIR once and
//! reused; `only` keeps the rows whose case and criteria contain every text, a text
//! being alternatives split by `/` (`only=Robust,eroded/dilated`), to rerun part of the
//! table.

#[path = "common/args.rs"]
mod args;

use anyhow::Context;
use args::Args;
use ashlar::algo::propagate::{Criteria, PropagateParams};
use ashlar::demo::Contrast;
use ashlar::demo::robustness::{
    Perturbation, TruthScene, load_or_generate, random_photo_sets, run_case, scaled, seen_patches,
    suite_params,
};
use ashlar::model::Scene;

fn main() -> anyhow::Result<()> {
    let args = Args::from_env();
    let root = args.dir("propagation_robustness DIR")?;
    let seeds = args.seeds("3,5,11")?;
    let points: usize = args.get("points", "300000").parse()?;
    let triples: usize = args.get("triples", "3").parse()?;
    let only = args.get("only", "");
    let wanted = |row: &str| {
        only.is_empty()
            || only
                .split(',')
                .all(|text| text.split('/').any(|alt| row.contains(alt)))
    };
    let perturbations = [
        Perturbation::Exact,
        Perturbation::Shifted(2, 2),
        Perturbation::Shifted(-2, -2),
        Perturbation::Dilated(2),
        Perturbation::Eroded(2),
    ];
    println!(
        "case | criteria | worst mIoU, seen patches | mean | worst mIoU, all | mean | worst stone leak"
    );
    for &seed in &seeds {
        for contrast in [Contrast::Normal, Contrast::Low] {
            let dir = root.join(format!("seed{seed}-{contrast:?}-{points}"));
            let TruthScene {
                scene,
                truth,
                masks,
            } = load_or_generate(&suite_params(dir, seed, contrast, points))
                .map_err(anyhow::Error::msg)?;
            let sets = random_photo_sets(masks.len(), 3, triples, seed);
            let site = ashlar::demo::site::Site::build(seed);
            let counted: Vec<Vec<bool>> = sets
                .iter()
                .map(|set| seen_patches(&site, &scene, &masks, &truth, set))
                .collect::<Result<_, _>>()
                .map_err(anyhow::Error::msg)?;
            let mut variants: Vec<(String, Scene)> = Vec::new();
            if contrast == Contrast::Normal {
                let mut bare = scene.clone();
                if let Some(c) = bare.cloud.as_mut() {
                    c.colors = None;
                }
                variants.push((format!("seed {seed}"), scene.clone()));
                variants.push((format!("seed {seed}, no colours"), bare));
                variants.push((format!("seed {seed}, 1/100 scale"), scaled(&scene, 0.01)));
            } else {
                variants.push((format!("seed {seed}, low contrast"), scene.clone()));
            }
            for (name, scene) in &variants {
                let gsd = scene.gsd_median().context("no GSD")? as f32;
                for criteria in [Criteria::Robust, Criteria::Seed002] {
                    let mut params = PropagateParams {
                        criteria,
                        ..PropagateParams::default()
                    };
                    params.growing.gsd_m = gsd;
                    for p in perturbations {
                        if !wanted(&format!("{name}, {} | {criteria:?}", p.name())) {
                            continue;
                        }
                        let (mut worst, mut sum, mut leak) = (f64::INFINITY, 0.0, 0.0f64);
                        let (mut worst_all, mut sum_all) = (f64::INFINITY, 0.0);
                        for (set, counted) in sets.iter().zip(&counted) {
                            let r = run_case(scene, &masks, &truth, counted, set, p, &params)
                                .map_err(anyhow::Error::msg)?;
                            worst_all = worst_all.min(r.anomaly_miou);
                            sum_all += r.anomaly_miou;
                            if std::env::var("DETAIL").is_ok() {
                                eprintln!(
                                    "  {set:?}: {:.3} waves {:?}\n{}",
                                    r.anomaly_miou,
                                    r.report
                                        .growing
                                        .as_ref()
                                        .map(|g| (g.waves, g.grown, g.reopened)),
                                    r.report
                                        .summary
                                        .rows
                                        .iter()
                                        .map(|row| format!(
                                            "    {} {} -> {}",
                                            row.name, row.from_images, row.after_growing
                                        ))
                                        .collect::<Vec<_>>()
                                        .join("\n")
                                );
                            }
                            worst = worst.min(r.seen_miou);
                            sum += r.seen_miou;
                            leak = leak.max(r.stone_leak);
                        }
                        println!(
                            "{name}, {} | {criteria:?} | {worst:.3} | {:.3} | {worst_all:.3} | {:.3} | {:.2} %",
                            p.name(),
                            sum / sets.len() as f64,
                            sum_all / sets.len() as f64,
                            100.0 * leak
                        );
                    }
                }
            }
        }
    }
    Ok(())
}
