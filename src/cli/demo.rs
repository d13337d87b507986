//! `ashlar demo`: generate the built-in synthetic scene with ground truth (SPEC §8, §10).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use crate::demo::{Contrast, DemoParams, Progress, generate};

/// Options of `ashlar demo`.
#[derive(Args, Clone, Debug, PartialEq)]
pub struct DemoArgs {
    /// Scene folder to write (replaced if it already holds an Ashlar scene).
    #[arg(long, default_value = "ashlar-demo")]
    pub out: PathBuf,
    /// Exact number of cloud points (8000000 makes the benchmark scene).
    #[arg(long, default_value_t = DemoParams::default().points)]
    pub points: usize,
    /// Number of photos.
    #[arg(long, default_value_t = DemoParams::default().images)]
    pub images: usize,
    /// Photo size as WIDTHxHEIGHT.
    #[arg(long, default_value = "1600x1200", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Seed of everything random.
    #[arg(long, default_value_t = DemoParams::default().seed)]
    pub seed: u64,
    /// `low` brings the anomaly colours within ΔE 10 of the stone under them.
    #[arg(long, value_enum, default_value_t = ContrastArg::Normal)]
    pub contrast: ContrastArg,
    /// Only write the scene (do not open the app).
    #[arg(long)]
    pub headless: bool,
    /// Write the scanner scene instead (SPEC §6): a room with windows, doors and boards
    /// scanned from two stations as E57, with glass and object truth; `--points` is then
    /// the total over the stations.
    #[arg(long)]
    pub scan: bool,
}

/// `--contrast` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContrastArg {
    /// Each anomaly's own colour.
    Normal,
    /// Anomalies within ΔE 10 of the stone.
    Low,
}

/// Parses `WIDTHxHEIGHT`.
pub fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got '{text}'"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<u32>()
            .map_err(|e| format!("bad size '{text}': {e}"))
    };
    Ok((parse(w)?, parse(h)?))
}

/// Runs `ashlar demo`.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    if args.scan {
        return run_scan(args);
    }
    let params = DemoParams {
        out: args.out.clone(),
        points: args.points,
        images: args.images,
        width: args.size.0,
        height: args.size.1,
        seed: args.seed,
        contrast: match args.contrast {
            ContrastArg::Normal => Contrast::Normal,
            ContrastArg::Low => Contrast::Low,
        },
    };
    let bar = ProgressBar::new(1);
    bar.set_style(
        ProgressStyle::with_template("{msg:>13} [{bar:40}] {pos}/{len} {elapsed}")
            .context("progress bar template")?
            .progress_chars("=> "),
    );
    let start = Instant::now();
    let summary = generate(&params, &mut |p: Progress| {
        bar.set_message(p.stage.label());
        bar.set_length(p.total.max(1));
        bar.set_position(p.done);
    })
    .with_context(|| format!("generating the demo scene in {}", args.out.display()))?;
    bar.finish_and_clear();
    println!(
        "wrote the demo scene to {} in {:.1} s: {} photos {}x{}, {} points, {} triangles, {}/{} merlons present",
        summary.out.display(),
        start.elapsed().as_secs_f64(),
        summary.images,
        params.width,
        params.height,
        summary.points,
        summary.triangles,
        summary.merlons_present,
        summary.merlon_slots,
    );
    let stages: Vec<String> = summary
        .seconds
        .iter()
        .map(|(stage, secs)| format!("{} {secs:.1} s", stage.label()))
        .collect();
    println!("time by stage: {}", stages.join(", "));
    let hint = format!(
        "go on without a window: `ashlar propagate {dir} --masks {dir}/gt/masks --out \
         labels.las`, `ashlar render {dir} --out view.png`",
        dir = summary.out.display()
    );
    open_unless_headless(args, &summary.out, &hint)
}

/// Opens the written scene in the app, unless `--headless` or there is no display (then
/// `hint` says what to run instead).
fn open_unless_headless(args: &DemoArgs, out: &std::path::Path, hint: &str) -> anyhow::Result<()> {
    if args.headless {
        return Ok(());
    }
    #[cfg(feature = "app")]
    let window = crate::ui::display_available();
    #[cfg(not(feature = "app"))]
    let window = false;
    if !window {
        let why = if cfg!(feature = "app") {
            "no display here (DISPLAY / WAYLAND_DISPLAY unset)"
        } else {
            "this build has no desktop app (feature `app`)"
        };
        println!(
            "{why}, so the scene is only written; open it with `ashlar open {}` where there \
             is one, or {hint}",
            out.display()
        );
        return Ok(());
    }
    println!("opening it in the app (pass --headless to only write it)");
    super::open::launch(Some(out))
}

/// `ashlar demo --scan`.
fn run_scan(args: &DemoArgs) -> anyhow::Result<()> {
    let start = Instant::now();
    let summary = crate::demo::scan::generate_scan(&crate::demo::scan::ScanDemoParams {
        out: args.out.clone(),
        points: args.points,
        seed: args.seed,
    })
    .with_context(|| format!("generating the scan demo in {}", args.out.display()))?;
    println!(
        "wrote the scan demo to {} in {:.1} s: {} stations (E57), {} points, {} windows, {} \
         doors, boards and signs",
        summary.out.display(),
        start.elapsed().as_secs_f64(),
        summary.stations,
        summary.points,
        summary.windows,
        summary.objects,
    );
    let hint = format!(
        "go on without a window: `ashlar panoramas {dir} --out {dir}-panoramas`, then \
         `ashlar glass {dir}-panoramas --masks {dir}/gt/masks --out glass.csv`",
        dir = summary.out.display()
    );
    open_unless_headless(args, &summary.out, &hint)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_bad_ones_are_reported() {
        assert_eq!(parse_size("1600x1200"), Ok((1600, 1200)));
        assert_eq!(parse_size("320X240"), Ok((320, 240)));
        assert!(parse_size("1600").is_err());
        assert!(parse_size("axb").unwrap_err().contains("axb"));
    }
}
