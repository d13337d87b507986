// Point splats: one screen-aligned quad per point (vertices 6k..6k+5 of one flat draw per
// uploaded chunk of the cloud, which software rasterizers batch far better than 6-vertex
// instances), sized in pixels or metres, round or square, depth-tested at the point's own depth. Positions,
// appearance and labels are read from storage buffers ("vertex pulling"), so the buffers
// are uploaded once and label ranges can be rewritten in place.
// `frame.wgsl` is prepended: `Frame`, `frame`, `FragmentOut`, the MODE_* and ID_* codes.

// xyz per point, relative to the scene origin.
@group(0) @binding(1) var<storage, read> positions: array<f32>;
// (rgba8 colour, snorm8 normal) per point.
@group(0) @binding(2) var<storage, read> appearance: array<vec2<u32>>;
// (class | source << 16 | confidence_u8 << 24, instance) per point.
@group(0) @binding(3) var<storage, read> labels: array<vec2<u32>>;
// LOD permutation: draw slot -> point index.
@group(0) @binding(4) var<storage, read> order: array<u32>;
// Class colours (rgba8), indexed by class id.
@group(0) @binding(5) var<storage, read> palette: array<u32>;

// The uploaded chunk these buffers hold: the cloud index of its first point.
struct Chunk {
    first: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}
@group(0) @binding(6) var<uniform> chunk: Chunk;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) corner: vec2<f32>,
    @location(1) color: vec4<f32>,
    @location(2) @interpolate(flat) id: u32,
}

fn hash_color(id: u32) -> vec3<f32> {
    // Integer hash (Wang / Jenkins style mixing), then a bright colour.
    var h = id * 747796405u + 2891336453u;
    h = ((h >> ((h >> 28u) + 4u)) ^ h) * 277803737u;
    h = (h >> 22u) ^ h;
    let c = vec3<f32>(f32(h & 255u), f32((h >> 8u) & 255u), f32((h >> 16u) & 255u)) / 255.0;
    return 0.25 + 0.75 * c;
}

fn confidence_ramp(t: f32) -> vec3<f32> {
    let a = vec3<f32>(0.17, 0.11, 0.45);
    let b = vec3<f32>(0.13, 0.57, 0.55);
    let c = vec3<f32>(0.99, 0.91, 0.14);
    let s = clamp(t, 0.0, 1.0);
    if s < 0.5 {
        return mix(a, b, 2.0 * s);
    }
    return mix(b, c, 2.0 * s - 1.0);
}

fn class_color(class_id: u32) -> vec3<f32> {
    if class_id < arrayLength(&palette) {
        return unpack4x8unorm(palette[class_id]).rgb;
    }
    return vec3<f32>(0.5, 0.5, 0.5);
}

fn source_color(source: u32) -> vec3<f32> {
    var color = vec3<f32>(0.45, 0.45, 0.45);
    switch source {
        case 1u: { color = vec3<f32>(0.2, 0.45, 1.0); }
        case 2u: { color = vec3<f32>(0.2, 0.8, 0.3); }
        case 3u: { color = vec3<f32>(1.0, 0.55, 0.1); }
        default: {}
    }
    return color;
}

fn point_color(index: u32) -> vec3<f32> {
    let look = appearance[index];
    let label = labels[index];
    var color = unpack4x8unorm(look.x).rgb;
    switch frame.color_mode {
        case MODE_CLASS: {
            color = class_color(label.x & 0xffffu);
        }
        case MODE_INSTANCE: {
            color = select(hash_color(label.y), vec3<f32>(0.3, 0.3, 0.3), label.y == 0u);
        }
        case MODE_SOURCE: {
            color = source_color((label.x >> 16u) & 255u);
        }
        case MODE_CONFIDENCE: {
            color = confidence_ramp(f32(label.x >> 24u) / 255.0);
        }
        case MODE_NORMAL: {
            color = 0.5 * unpack4x8snorm(look.y).xyz + 0.5;
        }
        case MODE_TINT: {
            let class_id = label.x & 0xffffu;
            if class_id != 0u {
                color = mix(color, class_color(class_id), TINT);
            }
        }
        default: {}
    }
    return color;
}

@vertex
fn vs_main(@builtin(vertex_index) vertex_index: u32) -> VertexOut {
    let slot = vertex_index / 6u;
    let vertex = vertex_index % 6u;
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(-1.0, 1.0),
        vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
    );
    let index = order[slot];
    let p = vec3<f32>(positions[3u * index], positions[3u * index + 1u], positions[3u * index + 2u]);
    let clip = frame.clip_from_world * vec4<f32>(p, 1.0);
    var out: VertexOut;
    out.corner = corners[vertex];
    out.id = ID_POINT | (chunk.first + index);
    if clip.w <= 0.0 {
        out.position = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        out.color = vec4<f32>(0.0);
        return out;
    }
    var diameter_px = frame.point_size;
    if frame.point_size_is_world == 1u {
        diameter_px = frame.point_size * 0.5 * frame.proj_scale_y * frame.viewport_px.y / clip.w;
    }
    var color = point_color(index);
    if chunk.first + index == frame.highlight_point {
        diameter_px = max(2.5 * diameter_px, 8.0);
        color = vec3<f32>(1.0, 0.95, 0.1);
    }
    diameter_px = max(diameter_px, 1.0);
    let offset_ndc = out.corner * diameter_px / frame.viewport_px;
    out.position = vec4<f32>(clip.xy + offset_ndc * clip.w, clip.z, clip.w);
    out.color = vec4<f32>(color, 1.0);
    return out;
}

// One vertex per point for 1-pixel points (point-list topology): a sixth of the vertex work,
// which is what software rasterizers spend their time on.
@vertex
fn vs_pixel(@builtin(vertex_index) slot: u32) -> VertexOut {
    let index = order[slot];
    let p = vec3<f32>(positions[3u * index], positions[3u * index + 1u], positions[3u * index + 2u]);
    var out: VertexOut;
    out.position = frame.clip_from_world * vec4<f32>(p, 1.0);
    out.corner = vec2<f32>(0.0, 0.0);
    out.id = ID_POINT | (chunk.first + index);
    out.color = vec4<f32>(point_color(index), 1.0);
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> FragmentOut {
    if frame.round_points == 1u && dot(in.corner, in.corner) > 1.0 {
        discard;
    }
    var out: FragmentOut;
    out.color = in.color;
    out.id = in.id;
    return out;
}
