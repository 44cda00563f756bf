//! A sky frame drawn by the recording `SkyPass` in its two modes — the 4D tables per pixel
//! (`SkyMode::Lut4d`) and the per-frame sky-view table (`SkyMode::SkyView`: one compute pass
//! filling 64×288 texels, then four hardware bilinear fetches per pixel: each part's f16 value and residual) — at 1920×1080 and 3840×2160,
//! plus the sky-view fill alone. Timed per frame: uniform write, the fill (sky-view), one render
//! pass into an rgba16float target with a depth buffer (cleared, nothing else drawn), submit
//! and wait for the device (no readback). Then aerial perspective over a 1080p colour +
//! distance image (`AerialRenderer::apply` + wait) per pixel in `lut` mode vs from the froxel
//! volume (32³ to 32 km: its compute fill, then three trilinear fetches per pixel).
//! Skipped with a message without an adapter.

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use skylut::glam::{Mat4, Vec3};
use skylut::render::HeadlessGpu;
use skylut::sky_view::SKY_VIEW_SIZE;
use skylut::{Camera, DepthConvention, Frame, GpuLuts, Sky, SkyMode, SkyPass, SkyPassTarget};

const CONSTANT_WGSL: &str = "
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return vec4<f32>(f32((i << 1u) & 2u) * 2.0 - 1.0, f32(i & 2u) * 2.0 - 1.0, 1.0, 1.0);
}
@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(0.1, 0.2, 0.3, 1.0); }
";

const COLOUR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

fn frame(width: u32, height: u32) -> Frame {
    let view = Mat4::look_to_rh(Vec3::ZERO, Vec3::new(0.5f32.sin(), 0.5f32.cos(), 0.18), Vec3::Z);
    let projection = Mat4::perspective_rh(60f32.to_radians(), width as f32 / height as f32, 0.1, 1e4);
    Frame {
        camera: Camera::from_view_projection(view, projection, Mat4::IDENTITY, 500.0),
        sun_direction: Vec3::new(0.4f32.sin() * 0.94, 0.4f32.cos() * 0.94, 0.342),
        exposure: 1.0,
    }
}

fn attachment(gpu: &HeadlessGpu, format: wgpu::TextureFormat, (width, height): (u32, u32)) -> wgpu::TextureView {
    gpu.device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("bench attachment"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&wgpu::TextureViewDescriptor::default())
}

/// One frame: prepare, update (the sky-view fill), the app's pass with the sky recorded, submit, wait.
fn draw(gpu: &HeadlessGpu, pass: &SkyPass, frame: &Frame, colour: &wgpu::TextureView, depth: &wgpu::TextureView, render: bool) {
    pass.prepare(&gpu.queue, frame).expect("frame");
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    pass.update(&mut encoder);
    if render {
        let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("bench frame"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: colour,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.record(&mut rp);
    }
    gpu.queue.submit([encoder.finish()]);
    gpu.device.poll(wgpu::PollType::wait_indefinitely()).expect("device poll");
}

fn bench_sky_frame(c: &mut Criterion) {
    let gpu = match HeadlessGpu::new() {
        Ok(gpu) => gpu,
        Err(e) => {
            println!("sky_frame: skipped: {e}");
            return;
        }
    };
    println!("sky_frame: {}", gpu.describe());
    let sky = Sky::earth();
    let luts = GpuLuts::new(&gpu.device, &gpu.queue, sky.luts()).expect("upload");
    let target = SkyPassTarget { color_format: COLOUR, depth: Some((DEPTH, DepthConvention::Standard)), sample_count: 1 };
    let modes = [("lut4d", SkyMode::Lut4d), ("sky_view", SkyMode::SkyView { size: SKY_VIEW_SIZE })];
    let passes: Vec<_> = modes.iter().map(|&(name, mode)| (name, SkyPass::new(&gpu.device, &luts, target, mode).expect("sky pass"))).collect();
    let mut group = c.benchmark_group("sky_frame");
    for size in [(1920u32, 1080u32), (3840, 2160)] {
        if size.0 > 1920 && std::env::var("SKYLUT_BENCH_NO_4K").is_ok() {
            continue;
        }
        let (colour, depth) = (attachment(&gpu, COLOUR, size), attachment(&gpu, DEPTH, size));
        let f = frame(size.0, size.1);
        for (name, pass) in &passes {
            group.bench_function(BenchmarkId::new(*name, format!("{}x{}", size.0, size.1)), |b| {
                b.iter(|| draw(&gpu, pass, &f, &colour, &depth, true))
            });
        }
    }
    // The floor: the same pass with a fullscreen triangle writing a constant (what any
    // fullscreen sky costs on this adapter before shading anything).
    let module = gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("constant"),
        source: wgpu::ShaderSource::Wgsl(CONSTANT_WGSL.into()),
    });
    let constant = gpu.device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("constant"),
        layout: None,
        vertex: wgpu::VertexState { module: &module, entry_point: Some("vs"), compilation_options: Default::default(), buffers: &[] },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH,
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState { module: &module, entry_point: Some("fs"), compilation_options: Default::default(), targets: &[Some(COLOUR.into())] }),
        multiview_mask: None,
        cache: None,
    });
    let size = (1920, 1080);
    let (colour, depth) = (attachment(&gpu, COLOUR, size), attachment(&gpu, DEPTH, size));
    group.bench_function("constant_floor/1920x1080", |b| {
        b.iter(|| {
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            {
                let mut rp = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("floor"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &colour,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
                    })],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &depth,
                        depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                rp.set_pipeline(&constant);
                rp.draw(0..3, 0..1);
            }
            gpu.queue.submit([encoder.finish()]);
            gpu.device.poll(wgpu::PollType::wait_indefinitely()).expect("device poll");
        })
    });
    let (colour, depth) = (attachment(&gpu, COLOUR, (8, 8)), attachment(&gpu, DEPTH, (8, 8)));
    let f = frame(1920, 1080);
    group.bench_function("sky_view_fill_only", |b| b.iter(|| draw(&gpu, &passes[1].1, &f, &colour, &depth, false)));
    bench_aerial(&mut group, &gpu, &sky);
    group.finish();
}

/// Aerial perspective at 1920×1080: a scene 300 m up looking slightly down, distances 10 m to
/// 30 km over the lower three quarters (the top quarter sky).
fn bench_aerial(group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>, gpu: &HeadlessGpu, sky: &Sky) {
    use skylut::aerial_froxel::FroxelConfig;
    use skylut::aerial_gpu::{AerialMethod, AerialRenderer};
    use skylut::render::{Projection, SkyView};
    let (w, h) = (1920u32, 1080u32);
    let view = SkyView {
        projection: Projection::Perspective { vertical_fov_rad: 60f32.to_radians() },
        width: w,
        height: h,
        height_m: 300.0,
        orientation: SkyView::look_towards(0.3, -0.05),
        sun_direction: Vec3::new(0.4f32.sin() * 0.94, 0.4f32.cos() * 0.94, 0.342),
        exposure: 1.0,
    };
    let distance: Vec<f32> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            if y < h as f32 / 4.0 { f32::INFINITY } else { 10.0 * 3e3f32.powf(((x + y) / (w + h) as f32).fract()) }
        })
        .collect();
    let make = |format, usage| {
        gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("bench aerial input"),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let input = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST;
    let colour = make(wgpu::TextureFormat::Rgba16Float, input);
    let depth = make(wgpu::TextureFormat::R32Float, input);
    let target = make(COLOUR, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let texel = |t: &wgpu::Texture, bytes: &[u8], size: u32| {
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture: t, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            bytes,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(w * size), rows_per_image: Some(h) },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
    };
    let colour_bits: Vec<u8> =
        (0..w * h * 4).flat_map(|i| half::f16::from_f32(if i % 4 == 3 { 1.0 } else { 0.05 }).to_bits().to_le_bytes()).collect();
    texel(&colour, &colour_bits, 8);
    let distance_bits: Vec<u8> = distance.iter().flat_map(|d| d.to_le_bytes()).collect();
    texel(&depth, &distance_bits, 4);
    let v = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
    let (cv, dv, tv) = (v(&colour), v(&depth), v(&target));
    for (name, method) in [("lut", AerialMethod::PerPixel(skylut::AerialMode::Lut)), ("froxels_32", AerialMethod::Froxels(FroxelConfig::default()))] {
        let renderer = AerialRenderer::new(&gpu.device, &gpu.queue, sky.luts(), method, COLOUR).expect("aerial renderer");
        group.bench_function(BenchmarkId::new("aerial", format!("{name}/1920x1080")), |b| {
            b.iter(|| {
                renderer.apply(&gpu.device, &gpu.queue, &cv, &dv, &tv, &view).expect("apply");
                gpu.device.poll(wgpu::PollType::wait_indefinitely()).expect("device poll");
            })
        });
    }
}

criterion_group! { name = benches; config = common::quick(); targets = bench_sky_frame }
criterion_main!(benches);
