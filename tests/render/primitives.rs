//! Small synthetic scenes with hand-derived answers: picking, incremental label uploads,
//! the point budget, markers and sRGB output.
//!
//! The camera sits at the origin looking along −z with a 90° field of view on a square
//! 64 × 64 target, so a point (x, y, −1) lands at NDC (x, y), i.e. pixel column
//! 32 (x + 1) and row 32 (1 − y).

use ashlar::model::{LabelSet, Mesh, PointCloud, PointLabels};
use ashlar::render::{
    ColorMode, Marker, MarkerShape, Picked, PointSize, Renderer, SceneRenderData, ViewOptions,
    render_to_image,
};
use glam::{DVec3, Vec3};
use nalgebra::Vector3;

use super::support::{camera, gpu};

const SIZE: [u32; 2] = [64, 64];
const BACKGROUND: [u8; 3] = [0, 0, 0];

fn cloud(points: &[[f32; 3]], class: u16) -> PointCloud {
    let mut labels = PointLabels::unlabeled(points.len());
    labels.class.fill(class);
    PointCloud {
        origin: Vector3::zeros(),
        positions: points.to_vec(),
        labels,
        ..PointCloud::default()
    }
}

fn options(size_px: f32) -> ViewOptions {
    ViewOptions {
        point_size: PointSize::Pixels(size_px),
        round_points: false,
        background: BACKGROUND,
        ..ViewOptions::default()
    }
}

fn renderer_for(
    cloud: Option<&PointCloud>,
    mesh: Option<&Mesh>,
    format: wgpu::TextureFormat,
) -> Renderer {
    let ctx = gpu();
    let palette = LabelSet::heritage_default();
    let data = SceneRenderData {
        cloud,
        mesh,
        cameras: Vec::new(),
        palette: &palette,
        origin: DVec3::ZERO,
    };
    let mut renderer = Renderer::new(&ctx.device, format);
    renderer.set_scene(&ctx.device, &ctx.queue, &data);
    renderer
}

fn rgb(image: &image::RgbaImage, col: u32, row: u32) -> [u8; 3] {
    let p = image.get_pixel(col, row).0;
    [p[0], p[1], p[2]]
}

#[test]
fn pick_returns_the_point_or_triangle_under_the_pixel() {
    let ctx = gpu();
    let points = cloud(&[[0.5, 0.0, -1.0], [-0.5, 0.25, -1.0]], 1);
    // A triangle behind the points at z = −2 covering the lower-left of the view.
    let mesh = Mesh {
        positions: vec![[-2.0, -2.0, -2.0], [1.0, -2.0, -2.0], [-2.0, 1.0, -2.0]],
        triangles: vec![[0, 1, 2]],
        ..Mesh::default()
    };
    let mut renderer = renderer_for(Some(&points), Some(&mesh), wgpu::TextureFormat::Rgba8Unorm);
    let image = render_to_image(ctx, &mut renderer, &camera(), &options(6.0), SIZE).unwrap();
    assert_eq!(
        rgb(&image, 48, 32),
        [235, 235, 235],
        "the white point at (0.5, 0, −1)"
    );
    let pick = |c, r| renderer.pick(&ctx.device, &ctx.queue, [c, r]);
    assert_eq!(pick(48, 32), Some(Picked::Point(0)));
    assert_eq!(pick(16, 24), Some(Picked::Point(1)));
    // The triangle covers NDC x, y ≥ −1 with x + y ≤ −0.5; pixel (12, 52) is NDC
    // (−0.61, −0.64).
    assert_eq!(pick(12, 52), Some(Picked::Triangle(0)));
    // The top-right corner sees nothing.
    assert_eq!(pick(60, 3), None);
    assert_eq!(pick(1000, 3), None, "outside the target");
}

#[test]
fn label_updates_upload_only_their_range() {
    let ctx = gpu();
    let points = cloud(&[[0.5, 0.0, -1.0], [-0.5, 0.0, -1.0]], 1);
    let mut renderer = renderer_for(Some(&points), None, wgpu::TextureFormat::Rgba8Unorm);
    let opts = ViewOptions {
        color_mode: ColorMode::Class,
        ..options(6.0)
    };
    let before = render_to_image(ctx, &mut renderer, &camera(), &opts, SIZE).unwrap();
    let stone = [196, 180, 150];
    let vegetation = [40, 200, 60];
    assert_eq!(rgb(&before, 48, 32), stone);
    assert_eq!(rgb(&before, 16, 32), stone);
    // Both points become vegetation in the labels, but only point 1 is uploaded.
    let mut labels = points.labels.clone();
    labels.class.fill(4);
    renderer.update_point_labels(&ctx.queue, &labels, 1..2);
    let after = render_to_image(ctx, &mut renderer, &camera(), &opts, SIZE).unwrap();
    assert_eq!(rgb(&after, 48, 32), stone, "point 0 was outside the range");
    assert_eq!(rgb(&after, 16, 32), vegetation);
}

/// The tint mode keeps an unlabeled point's own colour and mixes a labelled one's with its
/// class colour, 60 % class: white (235) with vegetation (40, 200, 60) gives
/// 0.4 · 235 + 0.6 · (40, 200, 60) = (118, 214, 130).
#[test]
fn tint_mixes_labelled_points_with_their_class_colour() {
    let ctx = gpu();
    let mut points = cloud(&[[0.5, 0.0, -1.0], [-0.5, 0.0, -1.0]], 0);
    points.labels.class[1] = 4;
    let mut renderer = renderer_for(Some(&points), None, wgpu::TextureFormat::Rgba8Unorm);
    let opts = ViewOptions {
        color_mode: ColorMode::Tint,
        ..options(6.0)
    };
    let image = render_to_image(ctx, &mut renderer, &camera(), &opts, SIZE).unwrap();
    assert_eq!(
        rgb(&image, 48, 32),
        [235, 235, 235],
        "unlabeled: its own colour"
    );
    let tinted = rgb(&image, 16, 32);
    for (got, want) in tinted.iter().zip([118u8, 214, 130]) {
        assert!(got.abs_diff(want) <= 1, "tinted {tinted:?}");
    }
}

#[test]
fn point_budget_draws_exactly_that_many_points() {
    let ctx = gpu();
    // A 20 × 20 lattice on every third pixel centre: 1-pixel squares never overlap.
    let mut lattice = Vec::new();
    for r in 0..20 {
        for c in 0..20 {
            let (col, row) = (2 + 3 * c, 2 + 3 * r);
            let x = (col as f32 + 0.5) / 32.0 - 1.0;
            let y = 1.0 - (row as f32 + 0.5) / 32.0;
            lattice.push([x, y, -1.0]);
        }
    }
    let points = cloud(&lattice, 0);
    let mut renderer = renderer_for(Some(&points), None, wgpu::TextureFormat::Rgba8Unorm);
    let lit = |budget: usize, renderer: &mut Renderer| {
        let opts = ViewOptions {
            point_budget: budget,
            ..options(1.0)
        };
        let image = render_to_image(ctx, renderer, &camera(), &opts, SIZE).unwrap();
        image.pixels().filter(|p| p.0[..3] != BACKGROUND).count()
    };
    assert_eq!(lit(usize::MAX, &mut renderer), 400);
    assert_eq!(lit(100, &mut renderer), 100);
    assert_eq!(lit(0, &mut renderer), 0);
}

#[test]
fn markers_are_drawn_over_geometry_and_ghosts_show_through() {
    let ctx = gpu();
    let mesh = Mesh {
        positions: vec![[-5.0, -5.0, -1.0], [5.0, -5.0, -1.0], [0.0, 5.0, -1.0]],
        triangles: vec![[0, 1, 2]],
        ..Mesh::default()
    };
    let mut renderer = renderer_for(None, Some(&mesh), wgpu::TextureFormat::Rgba8Unorm);
    let opts = ViewOptions {
        markers: vec![
            Marker {
                // Behind the triangle: still drawn (markers ignore depth).
                position: Vec3::new(0.5, 0.0, -3.0),
                color: [255, 0, 255, 255],
                size_px: 12.0,
                shape: MarkerShape::Disc,
            },
            Marker {
                position: Vec3::new(-0.5, 0.0, -1.0),
                color: [0, 255, 0, 255],
                size_px: 20.0,
                shape: MarkerShape::Ghost,
            },
        ],
        ..options(1.0)
    };
    let image = render_to_image(ctx, &mut renderer, &camera(), &opts, SIZE).unwrap();
    // (0.5, 0, −3) is NDC (1/6, 0): pixel (37.3, 32).
    assert_eq!(rgb(&image, 37, 32), [255, 0, 255]);
    // The ghost's dashed ring (radius 10 px around column 16) blends green over grey.
    let ring: Vec<[u8; 3]> = (0..360)
        .step_by(5)
        .map(|deg: i32| {
            let a = (deg as f32).to_radians();
            let (c, r) = (16.0 + 9.0 * a.cos(), 32.0 + 9.0 * a.sin());
            rgb(&image, c as u32, r as u32)
        })
        .collect();
    assert!(ring.iter().any(|p| p[1] > p[0] + 60), "{ring:?}");
    // The centre of the ghost is the mesh's own grey.
    assert_eq!(rgb(&image, 16, 32), [180, 180, 180]);
}

#[test]
fn srgb_output_targets_store_the_same_colours() {
    let ctx = gpu();
    let points = cloud(&[[0.0, 0.0, -1.0]], 2);
    let opts = ViewOptions {
        color_mode: ColorMode::Class,
        background: [90, 40, 20],
        ..options(8.0)
    };
    let mut plain = renderer_for(Some(&points), None, wgpu::TextureFormat::Rgba8Unorm);
    let mut srgb = renderer_for(Some(&points), None, wgpu::TextureFormat::Rgba8UnormSrgb);
    let a = render_to_image(ctx, &mut plain, &camera(), &opts, SIZE).unwrap();
    let b = render_to_image(ctx, &mut srgb, &camera(), &opts, SIZE).unwrap();
    assert_eq!(rgb(&a, 32, 32), [255, 200, 0], "lichen");
    for (p, q) in a.pixels().zip(b.pixels()) {
        assert!(
            p.0.iter().zip(q.0).all(|(x, y)| x.abs_diff(y) <= 1),
            "{p:?} {q:?}"
        );
    }
}

#[test]
fn pick_finds_a_camera_by_its_frustum_base() {
    use ashlar::model::{Camera, CameraModel, OpencvIntrinsics, Pose};
    use ashlar::render::SceneCamera;
    let ctx = gpu();
    // A photo camera 4 m ahead on our axis, looking further along −z: its frustum base
    // (0.4 m deep without geometry: 4 % of the 10 m default diagonal, so ±0.4·20/5 = ±1.6 m
    // wide at 4.4 m: NDC ±0.36) is centred in view; its four edges meet at the centre.
    let photo = Camera {
        width: 40,
        height: 30,
        model: CameraModel::Opencv(OpencvIntrinsics {
            fx: 5.0,
            fy: 5.0,
            cx: 20.0,
            cy: 15.0,
            k: [0.0; 6],
            p: [0.0; 2],
            s: [0.0; 4],
        }),
        camera_from_world: Pose::look_at(
            Vector3::new(0.0, 0.0, -4.0),
            Vector3::new(0.0, 0.0, -10.0),
            Vector3::y(),
        ),
    };
    let palette = LabelSet::heritage_default();
    let data = SceneRenderData {
        cloud: None,
        mesh: None,
        cameras: vec![SceneCamera {
            name: "IMG".into(),
            camera: photo,
            thumbnail: Some(image::RgbaImage::from_pixel(
                8,
                6,
                image::Rgba([250, 10, 10, 255]),
            )),
        }],
        palette: &palette,
        origin: DVec3::ZERO,
    };
    let mut renderer = Renderer::new(&ctx.device, wgpu::TextureFormat::Rgba8Unorm);
    renderer.set_scene(&ctx.device, &ctx.queue, &data);
    let image = render_to_image(ctx, &mut renderer, &camera(), &options(1.0), SIZE).unwrap();
    assert_eq!(
        renderer.pick(&ctx.device, &ctx.queue, [32, 32]),
        Some(Picked::Camera(0))
    );
    // Between the edges, at NDC (0.2, 0), the base shows the (red) thumbnail.
    let [r, g, _] = rgb(&image, 38, 32);
    assert!(r > 200 && g < 60, "{r} {g}");
    assert_eq!(renderer.pick(&ctx.device, &ctx.queue, [2, 2]), None);
}
