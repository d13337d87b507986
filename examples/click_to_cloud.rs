//! The whole loop of `BENCHMARKS.md`: every anomaly patch of demo seeds clicked on the
//! photo that sees most of it, the weight-free segmenter's mask propagated alone, and the
//! patch's 3D IoU after each click (up to three, stopping at 0.8).
//!
//! `cargo run --release --example click_to_cloud -- DIR [seeds=3,5,11] [points=300000]`:
//! scenes are generated into DIR once and reused.

use std::path::Path;

use anyhow::Context;
use ashlar::algo::propagate::PropagateParams;
use ashlar::demo::click_loop::click_every_patch;
use ashlar::demo::{Contrast, DemoParams, generate};
use ashlar::io::masks::read_mask_dir;
use ashlar::io::scene::{SceneOverrides, load_scene};

/// The bar.
const TARGET_IOU: f64 = 0.8;
const MAX_CLICKS: usize = 3;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = Path::new(args.first().context("usage: click_to_cloud DIR")?);
    let get = |key: &str, default: &str| {
        args.iter()
            .find_map(|a| a.strip_prefix(&format!("{key}=")).map(str::to_owned))
            .unwrap_or_else(|| default.to_owned())
    };
    let seeds: Vec<u64> = get("seeds", "3,5,11")
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    let points: usize = get("points", "300000").parse()?;
    println!("seed | patches | reached 0.8 | clicks 1/2/3 | worst IoU | median IoU");
    for &seed in &seeds {
        let dir = root.join(format!("seed{seed}-Normal-{points}"));
        if !dir.join("scene.json").is_file() {
            let params = DemoParams {
                out: dir.clone(),
                points,
                images: 12,
                width: 1000,
                height: 750,
                seed,
                contrast: Contrast::Normal,
            };
            generate(&params, &mut |_| {})?;
        }
        let scene = load_scene(&dir, &SceneOverrides::default())?;
        let truth = ashlar::io::ply::read_point_cloud(&dir.join("gt/cloud_labels.ply"))?
            .labels
            .class;
        let masks = read_mask_dir(&dir.join("gt/masks"), &scene, &scene.labels)?.masks;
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
