// The vertex stage of the full-screen passes (the composite and the photo layer): one
// triangle covering the viewport, (-1,-1), (3,-1), (-1,3), with uv running 0..1 across it.
// The renderer prepends this file to composite.wgsl and image_layer.wgsl.

struct FullscreenOut {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs_fullscreen(@builtin(vertex_index) vertex: u32) -> FullscreenOut {
    let x = f32((vertex << 1u) & 2u);
    let y = f32(vertex & 2u);
    var out: FullscreenOut;
    out.position = vec4<f32>(2.0 * x - 1.0, 1.0 - 2.0 * y, 0.0, 1.0);
    out.uv = vec2<f32>(x, y);
    return out;
}
