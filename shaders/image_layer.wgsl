// The 2-D image view: a photo filling the viewport, its class mask blended over it in the
// palette colours, and projected cloud points as small round splats at their (distorted)
// pixel positions, which the CPU computes with the exact lens model.
// `fullscreen.wgsl` is prepended: `FullscreenOut`, `vs_fullscreen`.

struct Layer {
    image_size: vec2<f32>,
    mask_alpha: f32,
    point_size_px: f32,
    has_mask: u32,
    output_srgb: u32,
    pad0: u32,
    pad1: u32,
}

struct ProjectedPoint {
    pixel: vec2<f32>,
    color: u32,
    pad: u32,
}

@group(0) @binding(0) var<uniform> layer: Layer;
@group(0) @binding(1) var photo: texture_2d<f32>;
@group(0) @binding(2) var mask: texture_2d<u32>;
@group(0) @binding(3) var<storage, read> palette: array<u32>;
@group(0) @binding(4) var<storage, read> points: array<ProjectedPoint>;

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let low = c / 12.92;
    let high = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(high, low, c <= vec3<f32>(0.04045));
}

fn output(c: vec3<f32>) -> vec4<f32> {
    if layer.output_srgb == 1u {
        return vec4<f32>(srgb_to_linear(c), 1.0);
    }
    return vec4<f32>(c, 1.0);
}

@fragment
fn fs_image(in: FullscreenOut) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(photo));
    let texel = min(vec2<i32>(in.uv * vec2<f32>(size)), size - 1);
    var color = textureLoad(photo, texel, 0).rgb;
    if layer.has_mask == 1u {
        let mask_size = vec2<i32>(textureDimensions(mask));
        let m = min(vec2<i32>(in.uv * vec2<f32>(mask_size)), mask_size - 1);
        let class_id = textureLoad(mask, m, 0).r;
        if class_id > 0u && class_id < arrayLength(&palette) {
            let tint = unpack4x8unorm(palette[class_id]).rgb;
            color = mix(color, tint, layer.mask_alpha);
        }
    }
    return output(color);
}

struct PointOut {
    @builtin(position) position: vec4<f32>,
    @location(0) corner: vec2<f32>,
    @location(1) color: vec3<f32>,
}

@vertex
fn vs_points(@builtin(vertex_index) vertex: u32, @builtin(instance_index) index: u32) -> PointOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(-1.0, 1.0),
        vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
    );
    let p = points[index];
    let k = corners[vertex];
    let at = p.pixel + 0.5 * layer.point_size_px * k;
    var out: PointOut;
    out.position = vec4<f32>(2.0 * at.x / layer.image_size.x - 1.0, 1.0 - 2.0 * at.y / layer.image_size.y, 0.0, 1.0);
    out.corner = k;
    out.color = unpack4x8unorm(p.color).rgb;
    return out;
}

@fragment
fn fs_points(in: PointOut) -> @location(0) vec4<f32> {
    if dot(in.corner, in.corner) > 1.0 {
        discard;
    }
    return output(in.color);
}
