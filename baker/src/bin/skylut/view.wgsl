// `skylut view`'s composite pass: the HDR sky image (rgba32float, radiance × exposure) tone
// mapped as `skylut render` does (1 − e^(−x), then sRGB: by the surface when its format is
// *Srgb, here otherwise), with the readout text (r8unorm coverage, drawn at `scale` × its
// texels from `origin`) over a dark box.

struct Composite {
    origin: vec2<u32>,
    // Text box in texels of `text` (the columns and lines in use).
    extent: vec2<u32>,
    scale: u32,
    encode_srgb: u32,
    _pad: vec2<u32>,
};

@group(0) @binding(0) var hdr: texture_2d<f32>;
@group(0) @binding(1) var text: texture_2d<f32>;
@group(0) @binding(2) var<uniform> composite: Composite;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

fn srgb_encode(x: vec3<f32>) -> vec3<f32> {
    let low = 12.92 * x;
    let high = 1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(high, low, x <= vec3<f32>(0.0031308));
}

@fragment
fn fs_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<u32>(position.xy);
    let radiance = max(textureLoad(hdr, p, 0).rgb, vec3<f32>(0.0));
    var colour = 1.0 - exp(-radiance);
    let size = composite.extent * composite.scale;
    if (all(p >= composite.origin) && all(p < composite.origin + size)) {
        let coverage = textureLoad(text, (p - composite.origin) / composite.scale, 0).r;
        colour = mix(colour * 0.35, vec3<f32>(1.0), coverage);
    }
    if (composite.encode_srgb != 0u) {
        colour = srgb_encode(clamp(colour, vec3<f32>(0.0), vec3<f32>(1.0)));
    }
    return vec4<f32>(colour, 1.0);
}
