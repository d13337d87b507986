// Full-screen triangle that copies the renderer's offscreen colour into the caller's pass,
// optionally with eye-dome lighting (Boucheny 2009, as in Potree and CloudCompare): each
// pixel is darkened by how much nearer its 8 neighbours at radius 1.4 px are, measured in
// log2 of linear depth, `shade = exp(−300 · strength · Σ max(0, log2 d − log2 d_n) / 8)`;
// neighbours on the background add a small constant, outlining silhouettes.
// `fullscreen.wgsl` is prepended: `FullscreenOut`, `vs_fullscreen`.

struct Composite {
    near: f32,
    far: f32,
    edl_strength: f32,
    edl_enabled: u32,
    output_srgb: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Composite;
@group(0) @binding(1) var color_texture: texture_2d<f32>;
@group(0) @binding(2) var depth_texture: texture_depth_2d;


fn linear_depth(texel: vec2<i32>, size: vec2<i32>) -> f32 {
    let p = clamp(texel, vec2<i32>(0), size - 1);
    let z = textureLoad(depth_texture, p, 0);
    if z >= 1.0 {
        return -1.0;
    }
    // Inverse of z_ndc = f (d − n) / (d (f − n)).
    return params.near * params.far / (params.far - z * (params.far - params.near));
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let low = c / 12.92;
    let high = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(high, low, c <= vec3<f32>(0.04045));
}

@fragment
fn fs_main(in: FullscreenOut) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(color_texture));
    let texel = min(vec2<i32>(in.uv * vec2<f32>(size)), size - 1);
    var color = textureLoad(color_texture, texel, 0).rgb;
    if params.edl_enabled == 1u {
        let d = linear_depth(texel, size);
        if d > 0.0 {
            let here = log2(d);
            var sum = 0.0;
            for (var k = 0; k < 8; k++) {
                let angle = f32(k) * 0.78539816;
                let offset = vec2<i32>(round(1.4 * vec2<f32>(cos(angle), sin(angle))));
                let dn = linear_depth(texel + offset, size);
                if dn < 0.0 {
                    // A background neighbour: a faint outline, not black (sparse clouds
                    // have gaps between splats everywhere).
                    sum += 0.002;
                } else {
                    sum += max(0.0, here - log2(dn));
                }
            }
            color *= exp(-300.0 * params.edl_strength * sum / 8.0);
        }
    }
    if params.output_srgb == 1u {
        color = srgb_to_linear(color);
    }
    return vec4<f32>(color, 1.0);
}
