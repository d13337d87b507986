// Screen-space markers at world positions, drawn over the scene (no depth test): prompt
// points (disc, cross), selections (ring) and ghost markers for missing objects
// (translucent dashed ring).
// `frame.wgsl` is prepended: `Frame`, `frame`, the MODE_* and ID_* codes.

struct Marker {
    position: vec3<f32>,
    size_px: f32,
    color: u32,
    shape: u32,
    pad0: u32,
    pad1: u32,
}

const SHAPE_DISC: u32 = 0u;
const SHAPE_RING: u32 = 1u;
const SHAPE_CROSS: u32 = 2u;
const SHAPE_GHOST: u32 = 3u;

@group(0) @binding(1) var<storage, read> markers: array<Marker>;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) corner: vec2<f32>,
    @location(1) color: vec4<f32>,
    @location(2) @interpolate(flat) shape: u32,
    @location(3) @interpolate(flat) size_px: f32,
}

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32, @builtin(instance_index) index: u32) -> VertexOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(-1.0, 1.0),
        vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
    );
    let m = markers[index];
    let clip = frame.clip_from_world * vec4<f32>(m.position, 1.0);
    var out: VertexOut;
    out.corner = corners[vertex];
    out.color = unpack4x8unorm(m.color);
    out.shape = m.shape;
    out.size_px = m.size_px;
    if clip.w <= 0.0 {
        out.position = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        return out;
    }
    let offset_ndc = out.corner * m.size_px / frame.viewport_px;
    // Depth 0 (nearest) after the divide: markers sit on top of everything.
    out.position = vec4<f32>(clip.xy + offset_ndc * clip.w, 0.0, clip.w);
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let r = length(in.corner);
    // Width of a 2-pixel stroke in corner units.
    let stroke = 4.0 / max(in.size_px, 1.0);
    var alpha = 0.0;
    switch in.shape {
        case SHAPE_DISC: {
            alpha = select(0.0, 1.0, r <= 1.0);
            // A dark rim keeps light discs visible on light surfaces.
            if r > 1.0 - stroke && r <= 1.0 {
                return vec4<f32>(0.0, 0.0, 0.0, 1.0);
            }
        }
        case SHAPE_RING: {
            alpha = select(0.0, 1.0, r <= 1.0 && r >= 1.0 - stroke);
        }
        case SHAPE_CROSS: {
            let d = min(abs(in.corner.x - in.corner.y), abs(in.corner.x + in.corner.y));
            alpha = select(0.0, 1.0, d <= stroke && r <= 1.0);
        }
        default: {
            // Ghost: a dashed ring at half opacity (12 dashes).
            let angle = atan2(in.corner.y, in.corner.x);
            let dash = fract(angle * 12.0 / 6.2831853) < 0.5;
            alpha = select(0.0, 0.6, r <= 1.0 && r >= 1.0 - stroke && dash);
        }
    }
    if alpha <= 0.0 {
        discard;
    }
    return vec4<f32>(in.color.rgb, in.color.a * alpha);
}
