// The base of each camera frustum as a quad textured with the photo's thumbnail
// (one layer of a texture array per camera). Clicking it picks the camera.
// `frame.wgsl` is prepended: `Frame`, `frame`, `FragmentOut`, the MODE_* and ID_* codes.

struct Quad {
    corners: array<vec4<f32>, 4>,
    layer: u32,
    id: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(1) var<storage, read> quads: array<Quad>;
@group(0) @binding(2) var thumbnails: texture_2d_array<f32>;
@group(0) @binding(3) var thumbnail_sampler: sampler;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) @interpolate(flat) layer: u32,
    @location(2) @interpolate(flat) id: u32,
}

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32, @builtin(instance_index) index: u32) -> VertexOut {
    // Corner order: top-left, top-right, bottom-right, bottom-left (image orientation).
    var which = array<u32, 6>(0u, 1u, 2u, 0u, 2u, 3u);
    var uvs = array<vec2<f32>, 4>(
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(1.0, 1.0), vec2<f32>(0.0, 1.0),
    );
    let k = which[vertex];
    var out: VertexOut;
    out.position = frame.clip_from_world * vec4<f32>(quads[index].corners[k].xyz, 1.0);
    if quads[index].id == (ID_CAMERA | frame.hidden_camera) {
        // Outside the clip volume: the camera looked through draws nothing.
        out.position = vec4<f32>(2.0, 2.0, 2.0, 1.0);
    }
    out.uv = uvs[k];
    out.layer = quads[index].layer;
    out.id = quads[index].id;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> FragmentOut {
    var out: FragmentOut;
    let layers = textureNumLayers(thumbnails);
    if in.layer < layers {
        out.color = vec4<f32>(textureSampleLevel(thumbnails, thumbnail_sampler, in.uv, in.layer, 0.0).rgb, 1.0);
    } else {
        out.color = vec4<f32>(0.35, 0.38, 0.45, 1.0);
    }
    out.id = in.id;
    return out;
}
