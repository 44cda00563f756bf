//! The recording sky pass (runtime/src/gpu/sky_pass.rs, runtime/shaders/sky_pass.wgsl,
//! frame.wgsl): the sky recorded into the caller's own render pass with a depth buffer, after
//! an opaque object. Checks: the object's pixels keep its colour (the sky neither clears nor
//! draws over nearer depth), every other pixel is the CPU twin `render_frame_cpu` within the
//! tolerance of tests/tests/render.rs (same formulas, same texels, f32 vs f64: |gpu − cpu| ≤
//! 10⁻³·|cpu| + 10⁻⁵·max, pixels within one pixel's angle of the horizon or the sun's edge
//! excluded), for standard and reversed depth.

use skylut::frame::{pixel_ndc, render_frame_cpu};
use skylut::glam::{Mat4, Vec3};
use skylut::render::{HeadlessGpu, Readback};
use skylut::sky_view::{render_frame_cpu_sky_view, SKY_VIEW_SIZE};
use skylut::{Camera, DepthConvention, Frame, GpuLuts, Sky, SkyMode, SkyPass, SkyPassTarget};

const OBJECT_WGSL: &str = "
@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    var p = array<vec2<f32>, 6>(vec2(-0.5, -0.9), vec2(0.5, -0.9), vec2(0.5, -0.1),
                                vec2(-0.5, -0.9), vec2(0.5, -0.1), vec2(-0.5, -0.1));
    return vec4<f32>(p[i], 0.5, 1.0);
}
@fragment fn fs() -> @location(0) vec4<f32> { return vec4<f32>(7.0, 8.0, 9.0, 1.0); }
";
const OBJECT_COLOUR: [f32; 4] = [7.0, 8.0, 9.0, 1.0];
/// The object's NDC rectangle (x0, x1, y0, y1).
const OBJECT_NDC: [f32; 4] = [-0.5, 0.5, -0.9, -0.1];

fn sun_dir(zenith_deg: f32, azimuth_deg: f32) -> Vec3 {
    let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
    Vec3::new(z.sin() * a.sin(), z.sin() * a.cos(), z.cos())
}

/// Draws the object then records the sky into one pass over a `width × height` rgba32float
/// target and depth32float buffer cleared to the convention's far value; reads the colour back.
fn draw(gpu: &HeadlessGpu, luts: &GpuLuts, frame: &Frame, convention: DepthConvention, mode: SkyMode, (width, height): (u32, u32)) -> Vec<[f32; 4]> {
    let device = &gpu.device;
    let depth_format = wgpu::TextureFormat::Depth32Float;
    let target = SkyPassTarget { color_format: wgpu::TextureFormat::Rgba32Float, depth: Some((depth_format, convention)), sample_count: 1 };
    let sky_pass = SkyPass::new(device, luts, target, mode).expect("sky pass");
    let texture = |format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("test attachment"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let colour = texture(wgpu::TextureFormat::Rgba32Float, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC);
    let depth = texture(depth_format, wgpu::TextureUsages::RENDER_ATTACHMENT);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("object"), source: wgpu::ShaderSource::Wgsl(OBJECT_WGSL.into()) });
    let object = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("object"),
        layout: None,
        vertex: wgpu::VertexState { module: &module, entry_point: Some("vs"), compilation_options: Default::default(), buffers: &[] },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: depth_format,
            depth_write_enabled: Some(true),
            depth_compare: Some(match convention {
                DepthConvention::Standard => wgpu::CompareFunction::Less,
                DepthConvention::Reversed => wgpu::CompareFunction::Greater,
            }),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::TextureFormat::Rgba32Float.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    sky_pass.prepare(&gpu.queue, frame).expect("finite frame");
    let (colour_view, depth_view) = (colour.create_view(&Default::default()), depth.create_view(&Default::default()));
    let mut encoder = device.create_command_encoder(&Default::default());
    sky_pass.update(&mut encoder);
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("the app's pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &colour_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color { r: 0.25, g: 0.5, b: 0.75, a: 0.5 }), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(convention.far_depth()), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&object);
        pass.draw(0..6, 0..1);
        sky_pass.record(&mut pass);
    }
    gpu.queue.submit([encoder.finish()]);
    Readback::new(device, width, height, "record test").read(device, &gpu.queue, &colour).expect("read back")
}

#[test]
fn sky_is_recorded_behind_the_apps_depth_and_matches_the_cpu_twin() {
    let Some(_policy) = skylut_baker::gpu::gpu_for_tests() else { return };
    let gpu = HeadlessGpu::new().expect("adapter");
    let sky = Sky::earth();
    let luts = GpuLuts::new(&gpu.device, &gpu.queue, sky.luts()).expect("upload");
    let (width, height) = (96u32, 54u32);
    let vertical_fov = 1.0f32;
    let forward = Vec3::new(30f32.to_radians().sin(), 30f32.to_radians().cos(), -0.05).normalize();
    let view = Mat4::look_to_rh(Vec3::ZERO, forward, Vec3::Z);
    let sun = sun_dir(85.0, 40.0);
    let a = sky.atmosphere();
    let pixel = (vertical_fov / height as f32) as f64;
    // The sky-view mode: GPU table (f32 march) vs the CPU twin's (f64): the same 48-interval
    // Simpson march on the same optical-depth texels, f32 accumulating ~10⁻⁶ per node; both
    // store each texel as an f16 value plus its scaled f16 residual (~2⁻²² relative together,
    // so an f16 rounding tie no longer costs an ulp of 2⁻¹⁰); the hardware bilinear weights
    // (8-bit fractions on many GPUs) add ≤ 2⁻⁹ of a neighbour difference (≲ 1 % with 288 rows).
    // Measured worst 1.3·10⁻⁵ on lavapipe; 10⁻⁴ relative + 10⁻⁵ of the max leaves room for
    // GPUs with 8-bit filter weights.
    let cases = [
        (DepthConvention::Standard, SkyMode::Lut4d, 1e-3, 2000.0),
        (DepthConvention::Reversed, SkyMode::Lut4d, 1e-3, 2000.0),
        (DepthConvention::Standard, SkyMode::SkyView { size: SKY_VIEW_SIZE }, 1e-4, 2000.0),
        // From space (the table's viewer moved to the atmosphere per ray), the limb included
        // (rays between the top's and the ground's horizon, brightening by e per ~0.2° and
        // crossing the Earth's shadow edge: f32 vs f64 marches there differed by up to 5 %
        // with the former 64-segment midpoint march and were not compared): measured worst
        // 1.05·10⁻⁴ over the whole image, 3·10⁻⁴.
        (DepthConvention::Standard, SkyMode::SkyView { size: SKY_VIEW_SIZE }, 3e-4, 400_000.0),
    ];
    for (convention, mode, relative, height_m) in cases {
        let horizon_zenith = skylut::geometry::horizon_mu(a.bottom_radius + height_m as f64, a.bottom_radius).acos();
        let projection = match convention {
            DepthConvention::Standard => Mat4::perspective_rh(vertical_fov, width as f32 / height as f32, 0.1, 1e5),
            DepthConvention::Reversed => Mat4::perspective_infinite_reverse_rh(vertical_fov, width as f32 / height as f32, 0.1),
        };
        let frame = Frame { camera: Camera::from_view_projection(view, projection, Mat4::IDENTITY, height_m), sun_direction: sun, exposure: 10.0 };
        let image = draw(&gpu, &luts, &frame, convention, mode, (width, height));
        let cpu = match mode {
            SkyMode::Lut4d => render_frame_cpu(&sky, &frame, width, height),
            SkyMode::SkyView { size } => render_frame_cpu_sky_view(&sky, &frame, width, height, size),
        };
        // The largest sky radiance outside the sun disk (the disk is 10⁴× brighter).
        let sun_unit = sun.as_dvec3().normalize();
        let off_sun = |x: u32, y: u32| {
            let d = frame.camera.direction(pixel_ndc(x, y, width, height)).as_dvec3();
            d.angle_between(sun_unit) > a.sun_angular_radius + pixel
        };
        let sky_max = (0..height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .filter(|&(x, y)| off_sun(x, y))
            .flat_map(|(x, y)| cpu[(y * width + x) as usize][..3].iter().map(|&v| v as f64).collect::<Vec<_>>())
            .fold(0.0, f64::max);
        let (px, py) = (2.0 / width as f32, 2.0 / height as f32);
        let (mut object_pixels, mut sky_pixels, mut worst) = (0, 0, 0.0f64);
        for y in 0..height {
            for x in 0..width {
                let i = (y * width + x) as usize;
                let [nx, ny] = pixel_ndc(x, y, width, height);
                let [x0, x1, y0, y1] = OBJECT_NDC;
                let inside = nx > x0 + px && nx < x1 - px && ny > y0 + py && ny < y1 - py;
                let outside = nx < x0 - px || nx > x1 + px || ny < y0 - py || ny > y1 + py;
                if inside {
                    assert_eq!(image[i], OBJECT_COLOUR, "{convention:?}: pixel ({x}, {y}) of the object was drawn over");
                    object_pixels += 1;
                    continue;
                }
                if !outside {
                    continue; // the object's edge pixels
                }
                let d = frame.camera.direction([nx, ny]).as_dvec3();
                let near_horizon = (d.z.clamp(-1.0, 1.0).acos() - horizon_zenith).abs() < pixel;
                let sun_angle = d.angle_between(sun.as_dvec3().normalize());
                if near_horizon || (sun_angle - a.sun_angular_radius).abs() < pixel {
                    continue;
                }
                sky_pixels += 1;
                assert_eq!(image[i][3], 1.0, "{convention:?}: alpha of sky pixel ({x}, {y})");
                for c in 0..3 {
                    let (g, e) = (image[i][c] as f64, cpu[i][c] as f64);
                    let tolerance = relative * e.abs() + 1e-5 * sky_max;
                    assert!((g - e).abs() <= tolerance, "{convention:?}: pixel ({x}, {y}) channel {c}: GPU {g:e} vs CPU {e:e}");
                    if e > 1e-4 * sky_max {
                        worst = worst.max((g - e).abs() / e);
                    }
                }
            }
        }
        println!("{convention:?} {mode:?} at {height_m} m: {object_pixels} object pixels kept, {sky_pixels} sky pixels vs CPU, worst relative {worst:.2e}");
        let image_max = image.iter().flat_map(|p| p[..3].iter().copied()).fold(0.0f32, f32::max);
        assert!(image_max > 0.0, "a black image");
        assert!(object_pixels > 500 && sky_pixels > 2500, "{object_pixels} object, {sky_pixels} sky pixels");
    }
}

#[test]
fn a_frame_that_is_not_finite_is_refused() {
    let Some(_policy) = skylut_baker::gpu::gpu_for_tests() else { return };
    let gpu = HeadlessGpu::new().expect("adapter");
    let luts = GpuLuts::new(&gpu.device, &gpu.queue, Sky::earth().luts()).expect("upload");
    let target = SkyPassTarget { color_format: wgpu::TextureFormat::Rgba16Float, depth: None, sample_count: 1 };
    let pass = SkyPass::new(&gpu.device, &luts, target, SkyMode::Lut4d).expect("sky pass");
    // A singular projection (zero field of view) has no inverse.
    let camera = Camera::from_view_projection(Mat4::IDENTITY, Mat4::ZERO, Mat4::IDENTITY, 0.0);
    let err = pass.prepare(&gpu.queue, &Frame { camera, sun_direction: Vec3::Z, exposure: 1.0 }).unwrap_err();
    assert!(err.to_string().contains("clip_to_enu"), "{err}");
    let camera = Camera { clip_to_enu: Mat4::IDENTITY, height_m: f32::NAN };
    let err = pass.prepare(&gpu.queue, &Frame { camera, sun_direction: Vec3::Z, exposure: 1.0 }).unwrap_err();
    assert!(err.to_string().contains("height_m = NaN"), "{err}");
}
