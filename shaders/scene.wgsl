// Whirl's 3D view: lit triangles (shaft, disks) and flat lines (orbits, glyphs, ghost).
// Colours are sRGB-encoded values written as they are into a non-sRGB target, as egui does.

struct Uniforms {
    view_proj: mat4x4<f32>,
    // xyz: direction towards the light (view space rotated into world); w unused.
    light: vec4<f32>,
    // xyz: camera position in world space.
    eye: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;

struct VsIn {
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) color: vec4<f32>,
    @location(2) world: vec3<f32>,
};

@vertex
fn vs_main(v: VsIn) -> VsOut {
    var o: VsOut;
    o.clip = u.view_proj * vec4<f32>(v.pos, 1.0);
    o.normal = v.normal;
    o.color = v.color;
    o.world = v.pos;
    return o;
}

@fragment
fn fs_lit(i: VsOut) -> @location(0) vec4<f32> {
    var n = normalize(i.normal);
    let view = normalize(u.eye.xyz - i.world);
    // Two-sided: light the face turned towards the camera.
    if (dot(n, view) < 0.0) {
        n = -n;
    }
    let l = normalize(u.light.xyz);
    let diffuse = max(dot(n, l), 0.0);
    let h = normalize(l + view);
    let spec = pow(max(dot(n, h), 0.0), 40.0) * 0.35;
    let rgb = i.color.rgb * (0.4 + 0.6 * diffuse) + vec3<f32>(spec);
    return vec4<f32>(min(rgb, vec3<f32>(1.0)), i.color.a);
}

@fragment
fn fs_flat(i: VsOut) -> @location(0) vec4<f32> {
    return i.color;
}
