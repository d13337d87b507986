//! `ashlar render`: the GPU renderer without a window (SPEC §8), through any wgpu adapter —
//! Mesa's lavapipe on machines without a GPU. Needs the `gpu` feature.
//!
//! ```text
//! ashlar render SCENE --view 3d [--camera EX,EY,EZ,TX,TY,TZ,UX,UY,UZ | --from-image NAME]
//!               [--color class|rgb|tint|instance|source|confidence|normal] [--size WxH] [--edl]
//!               [--labels CLOUD.ply] [--point-size PX] [--no-mesh] [--no-points]
//!               [--no-frusta] [--frames N] --out PNG
//! ashlar render SCENE --view image:NAME [--masks DIR] [--labels CLOUD.ply]
//!               [--color MODE] [--size WxH] --out PNG
//! ```
//! `--camera` is in world coordinates (the scene's own frame, not the render origin);
//! without it the view frames the whole scene. `--from-image` renders through that
//! photo's camera, lens distortion included, at the photo's size. `--view image:NAME`
//! shows the photo with its mask (`--masks DIR/NAME.png`) and the visible cloud points
//! projected through the exact lens model. `--frames N` renders N extra frames and prints
//! the mean frame time (the benchmark of `BENCHMARKS.md`). The adapter used is printed to
//! stderr; the PNG is written atomically.

#[cfg(feature = "gpu")]
mod image_view;
#[cfg(feature = "gpu")]
mod view3d;

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::SceneArgs;

/// Arguments of `ashlar render`.
#[derive(Args, Debug, Clone)]
#[cfg_attr(not(feature = "gpu"), allow(dead_code))]
pub struct RenderArgs {
    /// The scene and its part overrides.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// `3d`, or `image:NAME` for one photo with its mask and projected points.
    #[arg(long, default_value = "3d")]
    pub view: String,
    /// Eye, target and up of the 3-D camera in world coordinates: nine numbers.
    #[arg(long, value_parser = parse_camera, conflicts_with = "from_image")]
    pub camera: Option<[f64; 9]>,
    /// Render the 3-D view through this photo's camera (name or stem), distortion included.
    #[arg(long, value_name = "NAME")]
    pub from_image: Option<String>,
    /// Point colours.
    #[arg(long, default_value = "rgb", value_parser = parse_color)]
    pub color: ColorArg,
    /// Output size as WIDTHxHEIGHT (default 1280x960; the photo's size for photo views).
    #[arg(long, value_parser = super::demo::parse_size)]
    pub size: Option<(u32, u32)>,
    /// Eye-dome lighting.
    #[arg(long)]
    pub edl: bool,
    /// Take the point labels (class, instance, source, confidence) from this annotated cloud.
    #[arg(long, value_name = "CLOUD")]
    pub labels: Option<PathBuf>,
    /// Class masks for `--view image:NAME` (DIR/STEM.png, pixel = class id).
    #[arg(long, value_name = "DIR")]
    pub masks: Option<PathBuf>,
    /// Point diameter in pixels.
    #[arg(long, default_value_t = 2.0)]
    pub point_size: f32,
    /// Do not draw the mesh.
    #[arg(long)]
    pub no_mesh: bool,
    /// Do not draw the point cloud.
    #[arg(long)]
    pub no_points: bool,
    /// Do not draw the camera frusta.
    #[arg(long)]
    pub no_frusta: bool,
    /// At most this many points per frame (LOD).
    #[arg(long, default_value_t = 20_000_000)]
    pub point_budget: usize,
    /// Render this many extra frames and print the mean frame time.
    #[arg(long, default_value_t = 0)]
    pub frames: u32,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
}

/// The `--color` choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorArg {
    /// The cloud's colours.
    Rgb,
    /// Class palette.
    Class,
    /// Instance colours.
    Instance,
    /// Label source.
    Source,
    /// Confidence ramp.
    Confidence,
    /// Normals.
    Normal,
    /// The cloud's colours, labelled points tinted by class.
    Tint,
}

/// Parses a `--color` value.
fn parse_color(text: &str) -> Result<ColorArg, String> {
    Ok(match text {
        "rgb" => ColorArg::Rgb,
        "class" => ColorArg::Class,
        "instance" => ColorArg::Instance,
        "source" => ColorArg::Source,
        "confidence" => ColorArg::Confidence,
        "normal" => ColorArg::Normal,
        "tint" => ColorArg::Tint,
        other => {
            return Err(format!(
                "`{other}` is not one of class, rgb, tint, instance, source, confidence, normal"
            ));
        }
    })
}

/// Parses nine comma-separated numbers `EX,EY,EZ,TX,TY,TZ,UX,UY,UZ`.
fn parse_camera(text: &str) -> Result<[f64; 9], String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| format!("`{text}` is not a list of numbers"))?;
    <[f64; 9]>::try_from(values).map_err(|v| {
        format!(
            "--camera takes nine numbers (eye, target, up), got {}",
            v.len()
        )
    })
}

/// What `--view` names.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ViewArg {
    /// The 3-D view.
    ThreeD,
    /// One photo.
    Image(String),
}

/// Parses `--view`.
pub fn parse_view(text: &str) -> Result<ViewArg> {
    match text {
        "3d" => Ok(ViewArg::ThreeD),
        _ => match text.strip_prefix("image:") {
            Some(name) if !name.is_empty() => Ok(ViewArg::Image(name.to_owned())),
            _ => anyhow::bail!("--view takes `3d` or `image:NAME`, not `{text}`"),
        },
    }
}

/// Runs `ashlar render`.
#[cfg(feature = "gpu")]
pub fn run(args: &RenderArgs) -> Result<()> {
    use image::ImageEncoder;
    let view = parse_view(&args.view)?;
    let scene = args.scene.load()?;
    let scene = view3d::with_labels(scene, args.labels.as_deref())?;
    let ctx = crate::render::GpuContext::headless()?;
    eprintln!("ashlar render: adapter {}", ctx.adapter_summary());
    let image = match view {
        ViewArg::ThreeD => view3d::render(&ctx, &scene, args)?,
        ViewArg::Image(name) => image_view::render(&ctx, &scene, &name, args)?,
    };
    crate::io::write_atomically(&args.out, |w| {
        image::codecs::png::PngEncoder::new(w)
            .write_image(
                image.as_raw(),
                image.width(),
                image.height(),
                image::ExtendedColorType::Rgba8,
            )
            .map_err(std::io::Error::other)
    })?;
    eprintln!(
        "ashlar render: wrote {} ({}x{})",
        args.out.display(),
        image.width(),
        image.height()
    );
    Ok(())
}

/// Runs `ashlar render` in a build without the renderer: says how to get it.
#[cfg(not(feature = "gpu"))]
pub fn run(_args: &RenderArgs) -> Result<()> {
    anyhow::bail!(
        "this build of Ashlar has no GPU renderer (rebuild with `cargo build --features gpu`)"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_and_view_arguments_parse_or_say_why_not() {
        assert_eq!(
            parse_camera("1,2,3,4,5,6,0,0,1"),
            Ok([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.0, 0.0, 1.0])
        );
        assert!(parse_camera("1,2,3").unwrap_err().contains("got 3"));
        assert!(parse_camera("1,2,x").is_err());
        assert_eq!(parse_view("3d").unwrap(), ViewArg::ThreeD);
        assert_eq!(
            parse_view("image:IMG_0001").unwrap(),
            ViewArg::Image("IMG_0001".into())
        );
        assert!(parse_view("image:").is_err());
        assert!(parse_color("depth").unwrap_err().contains("class, rgb"));
    }
}
