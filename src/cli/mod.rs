//! The command line (SPEC §8): argument types and one module per subcommand.
//! `main.rs` only parses and dispatches.

pub mod bench;
pub mod damage;
pub mod demo;
pub mod evaluate;
pub mod export;
pub mod glass;
pub mod info;
pub mod open;
pub mod panoramas;
pub mod propagate;
pub mod render;
pub mod scene_args;
pub mod segment;

use clap::{Parser, Subcommand};

pub use scene_args::SceneArgs;

/// Ashlar: annotate photos, project labels into point clouds and meshes, grade damage.
#[derive(Debug, Parser)]
#[command(name = "ashlar", version, about, long_about = None)]
pub struct Cli {
    /// What to do; without a subcommand Ashlar opens the app.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands of SPEC §8.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Summarize a scene: images, cameras, camera models, points, triangles, bounds, GSD.
    Info(info::InfoArgs),
    /// Open a scene or project in the app.
    Open(open::OpenArgs),
    /// Generate the built-in synthetic heritage scene with ground truth.
    Demo(demo::DemoArgs),
    /// Project image masks into the point cloud and grow the labels.
    Propagate(propagate::PropagateArgs),
    /// Segment images with SAM or the weight-free segmenter.
    Segment(segment::SegmentArgs),
    /// Objects, volumes and damage grades from instance labels.
    Damage(damage::DamageArgs),
    /// Render a scene view to a PNG (headless).
    Render(render::RenderArgs),
    /// Export a project's labels.
    Export(export::ExportArgs),
    /// Compare a prediction with ground truth.
    Evaluate(evaluate::EvaluateArgs),
    /// Glass panes from window masks, and objects without what their glass lets through.
    Glass(glass::GlassArgs),
    /// Synthesize panoramas and virtual views from scanner scans, with their pixel ↔ point
    /// index.
    Panoramas(panoramas::PanoramasArgs),
    /// Measure the hot paths on the benchmark scene.
    Bench(bench::BenchArgs),
}

impl Command {
    /// The subcommand's name as typed on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Info(_) => "info",
            Self::Open(_) => "open",
            Self::Demo(_) => "demo",
            Self::Propagate(_) => "propagate",
            Self::Segment(_) => "segment",
            Self::Damage(_) => "damage",
            Self::Render(_) => "render",
            Self::Export(_) => "export",
            Self::Evaluate(_) => "evaluate",
            Self::Panoramas(_) => "panoramas",
            Self::Glass(_) => "glass",
            Self::Bench(_) => "bench",
        }
    }
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Some(Command::Info(args)) => info::run(&args),
        Some(Command::Bench(args)) => bench::run(&args),
        Some(Command::Demo(args)) => demo::run(&args),
        Some(Command::Damage(args)) => damage::run(&args),
        Some(Command::Propagate(args)) => propagate::run(&args),
        Some(Command::Segment(args)) => segment::run(&args),
        Some(Command::Open(args)) => open::run(&args),
        Some(Command::Render(args)) => render::run(&args),
        Some(Command::Export(args)) => export::run(&args),
        Some(Command::Evaluate(args)) => evaluate::run(&args),
        Some(Command::Panoramas(args)) => panoramas::run(&args),
        Some(Command::Glass(args)) => glass::run(&args),
        None => open::launch(None),
    }
}
