// World-space line segments drawn as screen-space quads of constant pixel width
// (camera frustum edges, selections). Depth-tested like the geometry.
// `frame.wgsl` is prepended: `Frame`, `frame`, `FragmentOut`, the MODE_* and ID_* codes.

struct Segment {
    a: vec3<f32>,
    color: u32,
    b: vec3<f32>,
    id: u32,
}

const WIDTH_PX: f32 = 1.5;

@group(0) @binding(1) var<storage, read> segments: array<Segment>;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) color: vec4<f32>,
    @location(1) @interpolate(flat) id: u32,
}

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32, @builtin(instance_index) index: u32) -> VertexOut {
    // (along, side) of the two triangles of the quad.
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(0.0, 1.0),
        vec2<f32>(0.0, 1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
    );
    let s = segments[index];
    let k = corners[vertex];
    var ca = frame.clip_from_world * vec4<f32>(s.a, 1.0);
    var cb = frame.clip_from_world * vec4<f32>(s.b, 1.0);
    // Clip the segment against the near side (w > epsilon) so both ends project.
    let eps = 1e-4;
    if ca.w < eps && cb.w < eps {
        var out: VertexOut;
        out.position = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        out.color = vec4<f32>(0.0);
        out.id = 0u;
        return out;
    }
    if ca.w < eps {
        ca = mix(ca, cb, (eps - ca.w) / (cb.w - ca.w));
    } else if cb.w < eps {
        cb = mix(cb, ca, (eps - cb.w) / (ca.w - cb.w));
    }
    let pa = ca.xy / ca.w * frame.viewport_px;
    let pb = cb.xy / cb.w * frame.viewport_px;
    var dir = pb - pa;
    if dot(dir, dir) < 1e-12 {
        dir = vec2<f32>(1.0, 0.0);
    }
    let normal = normalize(vec2<f32>(-dir.y, dir.x));
    let c = mix(ca, cb, k.x);
    let offset_ndc = normal * k.y * WIDTH_PX / frame.viewport_px;
    var color = unpack4x8unorm(s.color);
    if s.id == (ID_CAMERA | frame.hidden_camera) {
        // Outside the clip volume: the camera looked through draws nothing.
        var hidden: VertexOut;
        hidden.position = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        hidden.color = vec4<f32>(0.0);
        hidden.id = s.id;
        return hidden;
    }
    if s.id == (ID_CAMERA | frame.selected_camera) {
        color = vec4<f32>(1.0, 0.9, 0.1, 1.0);
    }
    var out: VertexOut;
    out.position = vec4<f32>(c.xy + offset_ndc * c.w, c.z, c.w);
    out.color = color;
    out.id = s.id;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> FragmentOut {
    var out: FragmentOut;
    out.color = in.color;
    out.id = in.id;
    return out;
}
