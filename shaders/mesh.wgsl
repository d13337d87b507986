// Triangle mesh by vertex pulling: vertex v of the draw is corner v % 3 of triangle v / 3,
// so the shader sees all three corners (face normal without derivatives) and the
// triangle's own labels. Colours: per-vertex RGB, or per-triangle class / instance.
// `frame.wgsl` is prepended: `Frame`, `frame`, `FragmentOut`, the MODE_* and ID_* codes.

@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> indices: array<u32>;
// rgba8 per vertex (grey when the mesh has no colours).
@group(0) @binding(3) var<storage, read> vertex_colors: array<u32>;
// (class, instance) per triangle (a single zero entry when unlabelled).
@group(0) @binding(4) var<storage, read> triangle_labels: array<vec2<u32>>;
@group(0) @binding(5) var<storage, read> palette: array<u32>;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) color: vec3<f32>,
    @location(1) @interpolate(flat) id: u32,
    @location(2) @interpolate(flat) shade: f32,
}

fn corner(index: u32) -> vec3<f32> {
    return vec3<f32>(positions[3u * index], positions[3u * index + 1u], positions[3u * index + 2u]);
}

fn hash_color(id: u32) -> vec3<f32> {
    var h = id * 747796405u + 2891336453u;
    h = ((h >> ((h >> 28u) + 4u)) ^ h) * 277803737u;
    h = (h >> 22u) ^ h;
    let c = vec3<f32>(f32(h & 255u), f32((h >> 8u) & 255u), f32((h >> 16u) & 255u)) / 255.0;
    return 0.25 + 0.75 * c;
}

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32) -> VertexOut {
    let triangle = vertex / 3u;
    let a = corner(indices[3u * triangle]);
    let b = corner(indices[3u * triangle + 1u]);
    let c = corner(indices[3u * triangle + 2u]);
    let me = indices[vertex];
    let p = corner(me);
    let normal_world = normalize(cross(b - a, c - a));
    var label = vec2<u32>(0u, 0u);
    if triangle < arrayLength(&triangle_labels) {
        label = triangle_labels[triangle];
    }
    var color = vec3<f32>(0.7, 0.7, 0.7);
    switch frame.color_mode {
        case MODE_CLASS: {
            if label.x < arrayLength(&palette) {
                color = unpack4x8unorm(palette[label.x]).rgb;
            } else {
                color = vec3<f32>(0.5, 0.5, 0.5);
            }
        }
        case MODE_INSTANCE: {
            if label.y == 0u {
                color = vec3<f32>(0.3, 0.3, 0.3);
            } else {
                color = hash_color(label.y);
            }
        }
        case MODE_NORMAL: {
            color = 0.5 * normal_world + 0.5;
        }
        case MODE_TINT: {
            if me < arrayLength(&vertex_colors) {
                color = unpack4x8unorm(vertex_colors[me]).rgb;
            }
            if label.x != 0u && label.x < arrayLength(&palette) {
                color = mix(color, unpack4x8unorm(palette[label.x]).rgb, TINT);
            }
        }
        default: {
            if me < arrayLength(&vertex_colors) {
                color = unpack4x8unorm(vertex_colors[me]).rgb;
            }
        }
    }
    var out: VertexOut;
    out.position = frame.clip_from_world * vec4<f32>(p, 1.0);
    out.color = color;
    out.id = ID_TRIANGLE | triangle;
    out.shade = 1.0;
    if frame.mesh_lit == 1u {
        // Headlight: Lambert with the light at the eye, both faces lit, plus ambient.
        let n_view = normalize((frame.view_from_world * vec4<f32>(normal_world, 0.0)).xyz);
        let p_view = (frame.view_from_world * vec4<f32>(a, 1.0)).xyz;
        let lambert = abs(dot(n_view, normalize(-p_view)));
        out.shade = 0.35 + 0.65 * lambert;
    }
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> FragmentOut {
    var out: FragmentOut;
    out.color = vec4<f32>(in.color * in.shade, 1.0);
    out.id = in.id;
    return out;
}
