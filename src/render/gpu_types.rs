//! Structs shared with the shaders. Each says which WGSL struct it mirrors; a size
//! assertion here and the naga test below (which lays out the WGSL struct itself) keep the
//! two sides honest.

use bytemuck::{Pod, Zeroable};

/// Mirrors `Frame` in `points.wgsl`, `mesh.wgsl`, `lines.wgsl`, `frusta.wgsl` and
/// `markers.wgsl` (the per-frame uniform of every 3-D primitive).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct FrameUniform {
    /// `clip_from_view · view_from_world`, column-major.
    pub clip_from_world: [[f32; 4]; 4],
    /// The view transform (lighting in view space).
    pub view_from_world: [[f32; 4]; 4],
    /// Target size in pixels.
    pub viewport_px: [f32; 2],
    /// Splat diameter: pixels, or metres when `point_size_is_world` is 1.
    pub point_size: f32,
    /// 1 when `point_size` is in metres.
    pub point_size_is_world: u32,
    /// [`super::ColorMode::code`].
    pub color_mode: u32,
    /// 1 for round splats.
    pub round_points: u32,
    /// Highlighted point index, `u32::MAX` for none.
    pub highlight_point: u32,
    /// Highlighted camera index, `u32::MAX` for none.
    pub selected_camera: u32,
    /// `clip_from_view[1][1]`: pixels per metre at unit depth is `½ · this · viewport_h`.
    pub proj_scale_y: f32,
    /// 1 for lit mesh shading.
    pub mesh_lit: u32,
    /// Camera whose frustum is not drawn (the one looked through), `u32::MAX` for none.
    pub hidden_camera: u32,
    /// Padding to 16 bytes.
    pub pad: u32,
}
const _: () = assert!(size_of::<FrameUniform>() == 176);

/// Mirrors `Segment` in `lines.wgsl`: one world-space line segment.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct SegmentGpu {
    /// First end.
    pub a: [f32; 3],
    /// Packed RGBA8 colour.
    pub color: u32,
    /// Second end.
    pub b: [f32; 3],
    /// Pick id written to the id buffer (0 = not pickable).
    pub id: u32,
}
const _: () = assert!(size_of::<SegmentGpu>() == 32);

/// Mirrors `Marker` in `markers.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MarkerGpu {
    /// World position.
    pub position: [f32; 3],
    /// Diameter in pixels.
    pub size_px: f32,
    /// Packed RGBA8 colour.
    pub color: u32,
    /// [`super::MarkerShape::code`].
    pub shape: u32,
    /// Padding to 16 bytes.
    pub pad: [u32; 2],
}
const _: () = assert!(size_of::<MarkerGpu>() == 32);

/// Mirrors `Quad` in `frusta.wgsl`: a frustum base carrying an image thumbnail.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct QuadGpu {
    /// Corners (xyz, w unused) in image order: top-left, top-right, bottom-right, bottom-left.
    pub corners: [[f32; 4]; 4],
    /// Thumbnail layer, `u32::MAX` for none.
    pub layer: u32,
    /// Pick id.
    pub id: u32,
    /// Padding to 16 bytes.
    pub pad: [u32; 2],
}
const _: () = assert!(size_of::<QuadGpu>() == 80);

/// Mirrors `Composite` in `composite.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct CompositeUniform {
    /// Near clip distance (depth linearization).
    pub near: f32,
    /// Far clip distance.
    pub far: f32,
    /// Eye-dome lighting strength.
    pub edl_strength: f32,
    /// 1 when eye-dome lighting is on.
    pub edl_enabled: u32,
    /// 1 when the output format is sRGB (the shader then writes linear values).
    pub output_srgb: u32,
    /// Padding to 16 bytes.
    pub pad: [u32; 3],
}
const _: () = assert!(size_of::<CompositeUniform>() == 32);

/// Mirrors `Layer` in `image_layer.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct LayerUniform {
    /// Photo size in pixels.
    pub image_size: [f32; 2],
    /// Mask overlay opacity in [0, 1].
    pub mask_alpha: f32,
    /// Projected point diameter, photo pixels.
    pub point_size_px: f32,
    /// 1 when a mask is bound.
    pub has_mask: u32,
    /// 1 when the output format is sRGB.
    pub output_srgb: u32,
    /// Padding to 16 bytes.
    pub pad: [u32; 2],
}
const _: () = assert!(size_of::<LayerUniform>() == 32);

/// Mirrors `ProjectedPoint` in `image_layer.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct ProjectedPointGpu {
    /// Pixel position in the photo (top-left corner at (0, 0)).
    pub pixel: [f32; 2],
    /// Packed RGBA8 colour.
    pub color: u32,
    /// Padding to 16 bytes.
    pub pad: u32,
}
const _: () = assert!(size_of::<ProjectedPointGpu>() == 16);

/// Packs sRGB bytes as the shaders' `unpack4x8unorm` reads them (r in the low byte).
pub fn pack_rgba(c: [u8; 4]) -> u32 {
    u32::from_le_bytes(c)
}

/// A WGSL struct name and the size of its Rust mirror.
#[cfg(test)]
type StructSize = (&'static str, usize);

/// A shader file: name, source, the shared file prepended to it (if any), and the GPU
/// structs it declares.
#[cfg(test)]
type ShaderEntry = (
    &'static str,
    &'static str,
    Option<&'static str>,
    &'static [StructSize],
);

#[cfg(test)]
use super::pipeline_util::{FRAME_WGSL, FULLSCREEN_WGSL};

/// Every shader with the GPU structs it declares and their Rust sizes (for the naga test).
#[cfg(test)]
pub const SHADERS: &[ShaderEntry] = &[
    (
        "fullscreen.wgsl",
        include_str!("../../shaders/fullscreen.wgsl"),
        None,
        &[],
    ),
    (
        "frame.wgsl",
        include_str!("../../shaders/frame.wgsl"),
        None,
        &[("Frame", size_of::<FrameUniform>())],
    ),
    (
        "points.wgsl",
        include_str!("../../shaders/points.wgsl"),
        Some(FRAME_WGSL),
        &[("Frame", size_of::<FrameUniform>())],
    ),
    (
        "mesh.wgsl",
        include_str!("../../shaders/mesh.wgsl"),
        Some(FRAME_WGSL),
        &[("Frame", size_of::<FrameUniform>())],
    ),
    (
        "lines.wgsl",
        include_str!("../../shaders/lines.wgsl"),
        Some(FRAME_WGSL),
        &[
            ("Frame", size_of::<FrameUniform>()),
            ("Segment", size_of::<SegmentGpu>()),
        ],
    ),
    (
        "markers.wgsl",
        include_str!("../../shaders/markers.wgsl"),
        Some(FRAME_WGSL),
        &[
            ("Frame", size_of::<FrameUniform>()),
            ("Marker", size_of::<MarkerGpu>()),
        ],
    ),
    (
        "frusta.wgsl",
        include_str!("../../shaders/frusta.wgsl"),
        Some(FRAME_WGSL),
        &[
            ("Frame", size_of::<FrameUniform>()),
            ("Quad", size_of::<QuadGpu>()),
        ],
    ),
    (
        "composite.wgsl",
        include_str!("../../shaders/composite.wgsl"),
        Some(FULLSCREEN_WGSL),
        &[("Composite", size_of::<CompositeUniform>())],
    ),
    (
        "image_layer.wgsl",
        include_str!("../../shaders/image_layer.wgsl"),
        Some(FULLSCREEN_WGSL),
        &[
            ("Layer", size_of::<LayerUniform>()),
            ("ProjectedPoint", size_of::<ProjectedPointGpu>()),
        ],
    ),
];

#[cfg(test)]
mod tests {
    use super::super::pipeline_util::with_prelude;
    use super::SHADERS;

    /// Every `shaders/*.wgsl` parses and validates with naga (so a broken shader fails CI,
    /// not a user), is registered here, and lays out its structs exactly as the Rust mirrors.
    #[test]
    fn every_shader_validates_and_its_structs_match_the_rust_sizes() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
        let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".wgsl"))
            .collect();
        on_disk.sort();
        let mut registered: Vec<String> = SHADERS.iter().map(|s| s.0.to_owned()).collect();
        registered.sort();
        assert_eq!(
            on_disk, registered,
            "every shader must be listed in SHADERS"
        );
        for (name, file, prelude, structs) in SHADERS {
            let disk = std::fs::read_to_string(dir.join(name)).unwrap();
            assert_eq!(&disk, file);
            let composed = prelude.map_or_else(|| (*file).to_owned(), |p| with_prelude(p, file));
            let source = composed.as_str();
            let module = naga::front::wgsl::parse_str(source)
                .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
            naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::default(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
            let mut layouter = naga::proc::Layouter::default();
            layouter.update(module.to_ctx()).unwrap();
            for (struct_name, rust_size) in *structs {
                let (handle, _) = module
                    .types
                    .iter()
                    .find(|(_, t)| t.name.as_deref() == Some(*struct_name))
                    .unwrap_or_else(|| panic!("{name}: no struct {struct_name}"));
                assert_eq!(
                    layouter[handle].size as usize, *rust_size,
                    "{name}: struct {struct_name}"
                );
            }
        }
    }
}
