//! The whole loop of `BENCHMARKS.md`: every anomaly patch of demo seeds clicked on the
//! photo that sees most of it, the weight-free segmenter's mask propagated alone, and the
//! patch's 3D IoU after each click (up to three, stopping at 0.8).
//!
//! `cargo run --release --example click_to_cloud -- DIR [seeds=3,5,11] [points=300000]`:
//! scenes are generated into DIR once and reused.

#[path = "common/args.rs"]
mod args;

use anyhow::Context;
use args::Args;
use ashlar::algo::propagate::PropagateParams;
use ashlar::demo::Contrast;
use ashlar::demo::click_loop::click_every_patch;
use ashlar::demo::robustness::{TruthScene, load_or_generate, suite_params};

/// The bar.
const TARGET_IOU: f64 = 0.8;
const MAX_CLICKS: usize = 3;

fn main() -> anyhow::Result<()> {
    let args = Args::from_env();
    let root = args.dir("click_to_cloud DIR")?;
    let seeds = args.seeds("3,5,11")?;
    let points: usize = args.get("points", "300000").parse()?;
    println!("seed | patches | reached 0.8 | clicks 1/2/3 | worst IoU | median IoU");
    for &seed in &seeds {
        let dir = root.join(format!("seed{seed}-Normal-{points}"));
        let TruthScene {
            scene,
            truth,
            masks,
        } = load_or_generate(&suite_params(dir, seed, Contrast::Normal, points))
            .map_err(anyhow::Error::msg)?;
        let site = ashlar::demo::site::Site::build(seed);
        let mut params = PropagateParams::default();
        params.growing.gsd_m = scene.gsd_median().context("no GSD")? as f32;
        let outcomes = click_every_patch(
            &site, &scene, &masks, &truth, &params, MAX_CLICKS, TARGET_IOU,
        )
        .map_err(anyhow::Error::msg)?;
        let mut finals: Vec<f64> = Vec::new();
        let mut by_clicks = [0usize; MAX_CLICKS];
        for o in &outcomes {
            let last = *o.iou.last().unwrap_or(&0.0);
            if std::env::var("DETAIL").is_ok() {
                eprintln!(
                    "  class {} ({} points) on image {}: {:?}",
                    o.class, o.points, o.image, o.iou
                );
            }
            if last >= TARGET_IOU {
                by_clicks[o.clicks - 1] += 1;
            }
            finals.push(last);
        }
        finals.sort_by(f64::total_cmp);
        let reached: usize = by_clicks.iter().sum();
        println!(
            "{seed} | {} | {reached} | {}/{}/{} | {:.3} | {:.3}",
            outcomes.len(),
            by_clicks[0],
            by_clicks[1],
            by_clicks[2],
            finals.first().copied().unwrap_or(0.0),
            finals.get(finals.len() / 2).copied().unwrap_or(0.0),
        );
    }
    Ok(())
}
