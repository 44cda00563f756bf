//! The sky inside an application's own render pass: a lit sphere (the sun's colour from
//! `Sky::sun_irradiance`, ambient from the zenith sky radiance) drawn with a depth buffer, then
//! the sky recorded into the same pass with `SkyPass::record` (sky-view mode: `SkyPass::update`
//! fills the frame's sky-view table first) — behind the sphere, no clear, no
//! submit of its own. Headless: writes `sky_in_pass.ppm` (tone-mapped) into the current folder.
//!
//! ```sh
//! cargo run --release -p skylut --features gpu --example sky_in_pass
//! ```
//! (Needs a GPU adapter; on a machine without one, lavapipe: `apt-get install mesa-vulkan-drivers`.)

use skylut::glam::{Mat4, Vec3};
use skylut::render::{HeadlessGpu, Readback};
use skylut::{Camera, DepthConvention, Frame, GpuLuts, Sky, SkyMode, SkyPass, SkyPassTarget};
use wgpu::util::DeviceExt;

const SPHERE_WGSL: &str = "
struct Scene { view_projection: mat4x4<f32>, sun_direction: vec4<f32>, sun_colour: vec4<f32>, ambient: vec4<f32> }
@group(0) @binding(0) var<uniform> scene: Scene;
struct Out { @builtin(position) position: vec4<f32>, @location(0) normal: vec3<f32> }
@vertex fn vs(@location(0) p: vec3<f32>) -> Out {
    var out: Out;
    // A unit sphere 6 m ahead (north) of the camera, 1 m below it.
    out.position = scene.view_projection * vec4<f32>(p + vec3<f32>(0.0, 6.0, -1.0), 1.0);
    out.normal = p;
    return out;
}
@fragment fn fs(in: Out) -> @location(0) vec4<f32> {
    let albedo = vec3<f32>(0.6, 0.55, 0.5);
    let n = normalize(in.normal);
    // Lambert: albedo/π · (E_sun cos θ + π L_ambient), times the exposure in sun_colour.w.
    let lit = albedo / 3.14159265 * (scene.sun_colour.rgb * max(dot(n, scene.sun_direction.xyz), 0.0) + 3.14159265 * scene.ambient.rgb);
    return vec4<f32>(lit * scene.sun_colour.w, 1.0);
}
";

fn sphere_mesh(rings: u32, segments: u32) -> (Vec<[f32; 3]>, Vec<u32>) {
    let mut vertices = Vec::new();
    for i in 0..=rings {
        let zenith = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..=segments {
            let azimuth = 2.0 * std::f32::consts::PI * j as f32 / segments as f32;
            vertices.push([zenith.sin() * azimuth.sin(), zenith.sin() * azimuth.cos(), zenith.cos()]);
        }
    }
    let row = segments + 1;
    let mut indices = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (i * row + j, i * row + j + 1, (i + 1) * row + j, (i + 1) * row + j + 1);
            indices.extend_from_slice(&[a, b, c, b, d, c]);
        }
    }
    (vertices, indices)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sky = Sky::earth();
    let gpu = HeadlessGpu::new()?;
    println!("adapter: {}", gpu.describe());
    let device = &gpu.device;
    let (width, height) = (640u32, 360u32);
    let (colour_format, depth_format) = (wgpu::TextureFormat::Rgba32Float, wgpu::TextureFormat::Depth32Float);

    // The tables go to the GPU once; the sky pass records into our pass.
    let luts = GpuLuts::new(device, &gpu.queue, sky.luts())?;
    let sky_pass = SkyPass::new(
        device,
        &luts,
        SkyPassTarget { color_format: colour_format, depth: Some((depth_format, DepthConvention::Standard)), sample_count: 1 },
        // The per-frame sky-view table: one compute pass, then one bilinear lookup per pixel.
        SkyMode::SkyView { size: skylut::sky_view::SKY_VIEW_SIZE },
    )?;

    // The camera: 2 m above the ground, looking north, slightly down; world = ENU (z up).
    let eye_height = 2.0;
    let view = Mat4::look_to_rh(Vec3::ZERO, Vec3::new(0.0, 1.0, -0.08), Vec3::Z);
    let projection = Mat4::perspective_rh(1.0, width as f32 / height as f32, 0.1, 1000.0);
    let sun = Vec3::new(0.4, 0.6, 0.25).normalize(); // late afternoon, north-east
    let exposure = 10.0;
    let frame = Frame { camera: Camera::from_view_projection(view, projection, Mat4::IDENTITY, eye_height), sun_direction: sun, exposure };

    // The sphere's light from the same tables on the CPU.
    let sun_colour = sky.sun_irradiance(eye_height, sun);
    let ambient = sky.sky_radiance(eye_height, Vec3::Z, sun);
    let scene: [[f32; 4]; 7] = {
        let m = (projection * view).to_cols_array_2d();
        [m[0], m[1], m[2], m[3], sun.extend(0.0).to_array(), sun_colour.extend(exposure).to_array(), ambient.extend(0.0).to_array()]
    };
    let scene_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("scene"),
        contents: bytemuck::cast_slice(&scene),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let (vertices, indices) = sphere_mesh(32, 64);
    let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("sphere vertices"),
        contents: bytemuck::cast_slice(&vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let index_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("sphere indices"),
        contents: bytemuck::cast_slice(&indices),
        usage: wgpu::BufferUsages::INDEX,
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("sphere"), source: wgpu::ShaderSource::Wgsl(SPHERE_WGSL.into()) });
    let attributes = [wgpu::VertexAttribute { format: wgpu::VertexFormat::Float32x3, offset: 0, shader_location: 0 }];
    let sphere = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("sphere"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout { array_stride: 12, step_mode: wgpu::VertexStepMode::Vertex, attributes: &attributes })],
        },
        primitive: wgpu::PrimitiveState { cull_mode: Some(wgpu::Face::Back), ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: depth_format,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(colour_format.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let scene_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("scene"),
        layout: &sphere.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: scene_buffer.as_entire_binding() }],
    });

    let attachment = |format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("attachment"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let colour = attachment(colour_format, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
    let depth = attachment(depth_format, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let (colour_view, depth_view) = (colour.create_view(&Default::default()), depth.create_view(&Default::default()));

    // One frame: our pass, our draws, the sky recorded last, one submit.
    sky_pass.prepare(&gpu.queue, &frame)?;
    let mut encoder = device.create_command_encoder(&Default::default());
    sky_pass.update(&mut encoder); // fills the sky-view table for this frame's sun and viewer
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("frame"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &colour_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&sphere);
        pass.set_bind_group(0, &scene_group, &[]);
        pass.set_vertex_buffer(0, vertex_buffer.slice(..));
        pass.set_index_buffer(index_buffer.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..indices.len() as u32, 0, 0..1);
        sky_pass.record(&mut pass);
    }
    gpu.queue.submit([encoder.finish()]);

    let pixels = Readback::new(device, width, height, "example").read(device, &gpu.queue, &colour)?;
    let centre = pixels[(height / 2 * width + width / 2) as usize];
    let top = pixels[(width / 2) as usize];
    println!("sphere centre {:?}, sky at the top {:?} (radiance × exposure)", &centre[..3], &top[..3]);
    // Reinhard tone map, sRGB-ish gamma, binary PPM.
    let mut ppm = format!("P6 {width} {height} 255\n").into_bytes();
    for p in &pixels {
        for &v in &p[..3] {
            ppm.push((255.0 * (v / (1.0 + v)).powf(1.0 / 2.2)).clamp(0.0, 255.0) as u8);
        }
    }
    std::fs::write("sky_in_pass.ppm", ppm)?;
    println!("wrote sky_in_pass.ppm ({width}×{height})");
    Ok(())
}
