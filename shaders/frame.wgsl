// The per-frame uniform every 3D primitive reads (group 0, binding 0; mirrors `FrameUniform`
// in src/render/gpu_types.rs), the codes shared with the CPU side and the colour + id
// fragment output. The renderer prepends this file to points, mesh, lines, markers and
// frusta (WGSL has no include).

struct Frame {
    clip_from_world: mat4x4<f32>,
    view_from_world: mat4x4<f32>,
    viewport_px: vec2<f32>,
    point_size: f32,
    point_size_is_world: u32,
    color_mode: u32,
    round_points: u32,
    highlight_point: u32,
    selected_camera: u32,
    proj_scale_y: f32,
    mesh_lit: u32,
    hidden_camera: u32,
    pad0: u32,
}

// Colour modes (`ColorMode` in src/render/view.rs); 0 is the cloud's own RGB.
const MODE_CLASS: u32 = 1u;
const MODE_INSTANCE: u32 = 2u;
const MODE_SOURCE: u32 = 3u;
const MODE_CONFIDENCE: u32 = 4u;
const MODE_NORMAL: u32 = 5u;
const MODE_TINT: u32 = 6u;
// How much of the class colour a tinted labelled point or triangle takes.
const TINT: f32 = 0.6;
// Id buffer: kind in the top two bits, index below.
const ID_POINT: u32 = 0x40000000u;
const ID_TRIANGLE: u32 = 0x80000000u;
const ID_CAMERA: u32 = 0xC0000000u;

@group(0) @binding(0) var<uniform> frame: Frame;

// What the opaque 3D primitives write: colour, and the id buffer read by picking.
struct FragmentOut {
    @location(0) color: vec4<f32>,
    @location(1) id: u32,
}
