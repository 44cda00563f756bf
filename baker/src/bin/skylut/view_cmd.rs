//! `skylut view`: a window (winit + wgpu) showing the sky through the runtime's `SkyRenderer`,
//! with the camera, sun, height and exposure under the mouse and keys, an on-screen readout,
//! screenshots (PNG + EXR) and, with `--config`, a hot reload (bake on the GPU, then swap) when
//! the file changes. `--frames N --exit` (with `--screenshot`) scripts a run for tests.

use crate::progress::Progress;
use skylut::glam::{Quat, Vec3};
use skylut::render::{Projection, Readback, SkyDome, SkyRenderer, SkyView};
use skylut::{Atmosphere, Luts};
use skylut_baker::image_out::{tone_map_srgb, write_exr, write_png};
use skylut_baker::BakeOptions;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

#[derive(clap::Args)]
pub struct ViewArgs {
    /// A baked directory (default: the embedded Earth tables).
    #[arg(long, conflicts_with_all = ["preset", "config"])]
    luts: Option<PathBuf>,
    /// A built-in atmosphere (earth, paper), baked on the GPU at the default sizes.
    #[arg(long, conflicts_with = "config")]
    preset: Option<String>,
    /// An atmosphere TOML file, baked on the GPU at the default sizes and baked again (then
    /// swapped in) whenever the file changes.
    #[arg(long)]
    config: Option<PathBuf>,
    /// With --preset or --config: table sizes as for `skylut bake --sizes` (default sizes
    /// otherwise; smaller tables bake faster on a slow GPU).
    #[arg(long)]
    sizes: Option<String>,
    /// Window size WIDTHxHEIGHT in pixels.
    #[arg(long, default_value = "960x540")]
    size: String,
    /// Viewer height above the ground (m).
    #[arg(long = "height", default_value_t = 2.0, allow_negative_numbers = true)]
    height_m: f32,
    /// Sun zenith angle (degrees).
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    sun_zenith: f32,
    /// Sun azimuth (degrees from north towards east).
    #[arg(long, default_value_t = 180.0, allow_negative_numbers = true)]
    sun_azimuth: f32,
    /// Look azimuth (degrees from north towards east).
    #[arg(long, default_value_t = 180.0, allow_negative_numbers = true)]
    look_azimuth: f32,
    /// Look elevation above the horizontal (degrees).
    #[arg(long, default_value_t = 15.0, allow_negative_numbers = true)]
    look_elevation: f32,
    /// Vertical field of view (degrees).
    #[arg(long, default_value_t = 75.0)]
    fov: f32,
    /// Radiance (W m⁻² sr⁻¹ nm⁻¹) multiplier before tone mapping.
    #[arg(long, default_value_t = 10.0)]
    exposure: f32,
    /// Screenshot path (PNG; the HDR EXR beside it). The S key writes one there (default
    /// skylut-view.png), and with --frames one is written after that many frames.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Scripted run: after this many frames of the current sky (counted again after a hot
    /// reload; a reload in progress is waited for), write the --screenshot and, with --exit, quit.
    #[arg(long)]
    frames: Option<u32>,
    /// With --frames: quit after them.
    #[arg(long, requires = "frames")]
    exit: bool,
}

/// What the window shows and how the input moves it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Camera {
    height_m: f32,
    sun_zenith_deg: f32,
    sun_azimuth_deg: f32,
    look_azimuth_deg: f32,
    look_elevation_deg: f32,
    fov_deg: f32,
    exposure: f32,
}

impl Camera {
    /// Unit vector towards the sun, east-north-up.
    fn sun_direction(&self) -> Vec3 {
        let (z, a) = (self.sun_zenith_deg.to_radians(), self.sun_azimuth_deg.to_radians());
        Vec3::new(z.sin() * a.sin(), z.sin() * a.cos(), z.cos())
    }

    fn orientation(&self) -> Quat {
        SkyView::look_towards(self.look_azimuth_deg.to_radians(), self.look_elevation_deg.to_radians())
    }

    fn view(&self, width: u32, height: u32) -> SkyView {
        SkyView {
            projection: Projection::Perspective { vertical_fov_rad: self.fov_deg.to_radians() },
            width,
            height,
            height_m: self.height_m,
            orientation: self.orientation(),
            sun_direction: self.sun_direction(),
            exposure: self.exposure,
        }
    }

    /// A mouse drag of (dx, dy) pixels: the scene follows the pointer (about a quarter degree a pixel).
    fn drag(&mut self, dx: f32, dy: f32) {
        self.look_azimuth_deg = (self.look_azimuth_deg - 0.25 * dx).rem_euclid(360.0);
        self.look_elevation_deg = (self.look_elevation_deg + 0.25 * dy).clamp(-89.0, 89.0);
    }

    /// Moves the sun up (positive) or down by `deg` degrees of elevation.
    fn raise_sun(&mut self, deg: f32) {
        self.sun_zenith_deg = (self.sun_zenith_deg - deg).clamp(0.0, 180.0);
    }

    fn turn_sun(&mut self, deg: f32) {
        self.sun_azimuth_deg = (self.sun_azimuth_deg + deg).rem_euclid(360.0);
    }

    /// Doubles (`up`) or halves the height, from the ground (0 m) to 10 000 km.
    fn climb(&mut self, up: bool) {
        self.height_m = if up { (self.height_m * 2.0).max(1.0).min(1e7) } else if self.height_m < 1.0 { 0.0 } else { self.height_m / 2.0 };
    }

    fn expose(&mut self, brighter: bool) {
        self.exposure = (self.exposure * if brighter { 1.25 } else { 0.8 }).clamp(1e-4, 1e6);
    }
}

/// Sky tables on their way in: the first ones, or a hot reload's.
struct Loaded {
    /// The config text it comes from.
    text: String,
    result: Result<(Box<Luts>, f64), String>,
}

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let parsed = text.split_once('x').and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)));
    match parsed {
        Some((w, h)) if (16..=8192).contains(&w) && (16..=8192).contains(&h) => Ok((w, h)),
        _ => Err(format!("--size {text:?}: expected WIDTHxHEIGHT with sides in 16..=8192, e.g. 960x540")),
    }
}

/// Bakes `atmosphere` with `sizes` on the GPU (a device of the baker's own).
fn bake_on_gpu(gpu: &skylut_baker::gpu::Gpu, atmosphere: &Atmosphere, sizes: skylut::LutSizes) -> Result<(Luts, f64), String> {
    let options = BakeOptions { sizes, ..BakeOptions::default() };
    options.validate(atmosphere)?;
    let start = Instant::now();
    let (luts, _) = skylut_baker::bake_gpu(gpu, atmosphere, &options).map_err(|e| e.to_string())?;
    Ok((luts, start.elapsed().as_secs_f64()))
}

fn read_config(path: &Path) -> Result<(String, Atmosphere), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let atmosphere = Atmosphere::from_toml_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((text, atmosphere))
}

/// The thread that bakes `--config` whenever its text changes (checked every 100 ms), sending
/// each result; `initial` is the text already shown.
fn watch_config(path: PathBuf, initial: String, sizes: skylut::LutSizes, gpu: skylut_baker::gpu::Gpu, send: mpsc::Sender<Loaded>, wake: winit::event_loop::EventLoopProxy<()>) {
    std::thread::spawn(move || {
        let mut shown = initial;
        loop {
            std::thread::sleep(Duration::from_millis(100));
            let Ok(text) = std::fs::read_to_string(&path) else { continue };
            if text == shown {
                continue;
            }
            shown = text.clone();
            let result = Atmosphere::from_toml_str(&text)
                .map_err(|e| format!("{}: {e}", path.display()))
                .and_then(|a| bake_on_gpu(&gpu, &a, sizes));
            let message = Loaded { text, result: result.map(|(luts, seconds)| (Box::new(luts), seconds)) };
            if send.send(message).is_err() || wake.send_event(()).is_err() {
                return;
            }
        }
    });
}

pub fn run(args: ViewArgs) -> Result<(), String> {
    let (width, height) = parse_size(&args.size)?;
    let camera = Camera {
        height_m: args.height_m,
        sun_zenith_deg: args.sun_zenith,
        sun_azimuth_deg: args.sun_azimuth,
        look_azimuth_deg: args.look_azimuth,
        look_elevation_deg: args.look_elevation,
        fov_deg: args.fov,
        exposure: args.exposure,
    };
    if !(camera.height_m.is_finite() && camera.height_m >= 0.0) {
        return Err(format!("--height {}: must be finite and >= 0", args.height_m));
    }
    if !(0.0..=180.0).contains(&camera.sun_zenith_deg) {
        return Err(format!("--sun-zenith {}: must be in [0, 180]", args.sun_zenith));
    }
    if !(1.0..=170.0).contains(&camera.fov_deg) {
        return Err(format!("--fov {}: must be in [1, 170]", args.fov));
    }
    if !(camera.exposure.is_finite() && camera.exposure > 0.0) {
        return Err(format!("--exposure {}: must be positive", args.exposure));
    }
    if args.frames == Some(0) {
        return Err("--frames 0: need at least one frame".into());
    }
    if args.sizes.is_some() && args.preset.is_none() && args.config.is_none() {
        return Err("--sizes: only with --preset or --config (a baked directory has its sizes)".into());
    }
    let sizes = crate::parse_sizes(args.sizes.as_deref())?;
    // The tables: a directory, the embedded Earth set, or a GPU bake of a preset or config.
    let mut watch = None;
    let mut config_text = String::new();
    let (luts, source) = match (&args.luts, &args.preset, &args.config) {
        (Some(dir), _, _) => (skylut::load_luts(dir).map_err(|e| e.to_string())?, dir.display().to_string()),
        (None, None, None) => (skylut::Sky::earth().luts().clone(), "embedded earth".to_string()),
        (None, preset, config) => {
            let (text, atmosphere) = match (preset, config) {
                (Some(name), _) => (String::new(), Atmosphere::preset(name).map_err(|e| e.to_string())?),
                (None, Some(path)) => read_config(path)?,
                _ => unreachable!("matched above"),
            };
            let gpu = skylut_baker::gpu::Gpu::new().map_err(|e| e.to_string())?;
            let progress = Progress::after_a_second("baking on the GPU");
            let (luts, seconds) = bake_on_gpu(&gpu, &atmosphere, sizes)?;
            progress.finish();
            let what = preset.clone().unwrap_or_else(|| config.as_ref().unwrap().display().to_string());
            outln!("baked {what} on the GPU in {seconds:.2} s");
            if let Some(path) = config {
                config_text = text.clone();
                watch = Some((path.clone(), text, gpu));
            }
            (luts, what)
        }
    };
    let event_loop = EventLoop::new().map_err(|e| format!("cannot open a window ({e}); is DISPLAY (X11) set?"))?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let (send, receive) = mpsc::channel();
    if let Some((path, text, gpu)) = watch {
        watch_config(path, text, sizes, gpu, send, event_loop.create_proxy());
    }
    let display = event_loop.owned_display_handle();
    let mut app = App {
        args,
        size: (width, height),
        camera,
        display: Some(Box::new(display)),
        luts: Some(luts),
        source,
        receive,
        gfx: None,
        error: None,
        drag: None,
        frames_of_this_sky: 0,
        frames: 0,
        frame_ms: 0.0,
        last_frame: None,
        status: String::new(),
        text_updated: None,
        use_dome: false,
        config_text,
        screenshots: 0,
        done: false,
    };
    event_loop.run_app(&mut app).map_err(|e| e.to_string())?;
    if let Some(e) = app.error {
        return Err(e);
    }
    outln!("{} frames, last frame {:.1} ms", app.frames, app.frame_ms);
    Ok(())
}

/// Everything the GPU side holds.
struct Gfx {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    device: wgpu::Device,
    queue: wgpu::Queue,
    adapter: String,
    renderer: SkyRenderer,
    dome: SkyDome,
    hdr: wgpu::Texture,
    text: wgpu::Texture,
    text_size: (u32, u32),
    /// The part of the text texture in use (texels).
    text_extent: (u32, u32),
    composite_layout: wgpu::BindGroupLayout,
    composite_pipeline: wgpu::RenderPipeline,
    composite_uniform: wgpu::Buffer,
    has_mie: bool,
}

struct App {
    args: ViewArgs,
    size: (u32, u32),
    camera: Camera,
    display: Option<Box<winit::event_loop::OwnedDisplayHandle>>,
    luts: Option<Luts>,
    source: String,
    receive: mpsc::Receiver<Loaded>,
    gfx: Option<Gfx>,
    error: Option<String>,
    drag: Option<(f64, f64)>,
    frames_of_this_sky: u32,
    frames: u64,
    frame_ms: f64,
    last_frame: Option<Instant>,
    status: String,
    text_updated: Option<Instant>,
    use_dome: bool,
    /// The `--config` text of the sky shown (or of the last reload that failed).
    config_text: String,
    screenshots: u32,
    done: bool,
}

/// Texels of the readout text: 8×8 glyphs (font8x8), this many columns and lines.
const TEXT_COLUMNS: u32 = 100;
const TEXT_LINES: u32 = 4;
/// Readout glyphs are drawn at twice their size in windows at least this wide.
const DOUBLE_TEXT_FROM_WIDTH: u32 = 1400;

fn hdr_texture(device: &wgpu::Device, width: u32, height: u32) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("skylut view hdr"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// Coverage (0 or 255) of `lines` drawn with font8x8 into a `columns × lines` grid of 8×8 cells.
fn rasterize(lines: &[String], columns: u32, rows: u32) -> Vec<u8> {
    use font8x8::UnicodeFonts;
    let (w, h) = (columns * 8, rows * 8);
    let mut pixels = vec![0u8; (w * h) as usize];
    for (row, line) in lines.iter().take(rows as usize).enumerate() {
        for (col, c) in line.chars().take(columns as usize).enumerate() {
            let glyph = font8x8::BASIC_FONTS.get(c).or_else(|| font8x8::LATIN_FONTS.get(c)).unwrap_or([0; 8]);
            for (y, bits) in glyph.iter().enumerate() {
                for x in 0..8 {
                    if bits & (1 << x) != 0 {
                        let px = col as u32 * 8 + x;
                        let py = row as u32 * 8 + y as u32;
                        pixels[(py * w + px) as usize] = 255;
                    }
                }
            }
        }
    }
    pixels
}

impl Gfx {
    fn new(window: Arc<Window>, display: Box<winit::event_loop::OwnedDisplayHandle>, luts: &Luts) -> Result<Gfx, String> {
        let mut desc = wgpu::InstanceDescriptor::new_with_display_handle(display);
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
        let instance = wgpu::Instance::new(desc);
        let surface = instance.create_surface(window.clone()).map_err(|e| format!("cannot create a surface for the window: {e}"))?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: Some(&surface),
            apply_limit_buckets: false,
        }))
        .map_err(|e| format!("no GPU adapter can draw into the window: {e}"))?;
        let info = adapter.get_info();
        let adapter_name = format!("{} [{:?}]", info.name, info.backend);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("skylut view"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| format!("{}: cannot open the device: {e}", info.name))?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| format!("{}: the window's surface is not supported", info.name))?;
        let caps = surface.get_capabilities(&adapter);
        // Prefer an sRGB format (the hardware encodes), else encode in the shader.
        if let Some(f) = caps.formats.iter().find(|f| f.is_srgb()) {
            config.format = *f;
        }
        config.present_mode = wgpu::PresentMode::AutoVsync;
        surface.configure(&device, &config);

        let renderer = SkyRenderer::new(&device, &queue, luts, wgpu::TextureFormat::Rgba32Float).map_err(|e| e.to_string())?;
        let dome = SkyDome::new(&device, 32, 64);
        let hdr = hdr_texture(&device, config.width, config.height);
        let text_size = (TEXT_COLUMNS * 8, TEXT_LINES * 8);
        let text = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("skylut view text"),
            size: wgpu::Extent3d { width: text_size.0, height: text_size.1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::R8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let texture_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("skylut view composite layout"),
            entries: &[
                texture_entry(0),
                texture_entry(1),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None },
                    count: None,
                },
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("skylut view.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("view.wgsl").into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skylut view composite pipeline layout"),
            bind_group_layouts: &[Some(&composite_layout)],
            immediate_size: 0,
        });
        let composite_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("skylut view composite"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState { format: config.format, blend: None, write_mask: wgpu::ColorWrites::ALL })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let composite_uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("skylut view composite uniform"),
            size: 32,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Gfx {
            window,
            surface,
            config,
            device,
            queue,
            adapter: adapter_name,
            renderer,
            dome,
            hdr,
            text,
            text_size,
            text_extent: (0, 0),
            composite_layout,
            composite_pipeline,
            composite_uniform,
            has_mie: luts.has_mie(),
        })
    }

    fn resize(&mut self, size: PhysicalSize<u32>) {
        if size.width == 0 || size.height == 0 {
            return;
        }
        self.config.width = size.width;
        self.config.height = size.height;
        self.surface.configure(&self.device, &self.config);
        self.hdr = hdr_texture(&self.device, size.width, size.height);
    }

    fn write_text(&mut self, lines: &[String]) {
        let columns = lines.iter().map(|l| l.chars().count()).max().unwrap_or(0).min(TEXT_COLUMNS as usize) as u32;
        let rows = lines.iter().filter(|l| !l.is_empty()).count().min(TEXT_LINES as usize) as u32;
        self.text_extent = (columns * 8 + 4, rows * 8 + 2);
        let pixels = rasterize(lines, TEXT_COLUMNS, TEXT_LINES);
        self.queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture: &self.text, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            &pixels,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(self.text_size.0), rows_per_image: Some(self.text_size.1) },
            wgpu::Extent3d { width: self.text_size.0, height: self.text_size.1, depth_or_array_layers: 1 },
        );
    }

    /// Draws one frame: the sky into the HDR texture, then the composite into the window.
    fn frame(&mut self, view: &SkyView, dome: bool) -> Result<(), String> {
        let hdr_view = self.hdr.create_view(&Default::default());
        if dome {
            self.renderer.render_dome(&self.device, &self.queue, &hdr_view, view, &self.dome).map_err(|e| e.to_string())?;
        } else {
            self.renderer.render(&self.device, &self.queue, &hdr_view, view).map_err(|e| e.to_string())?;
        }
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                return Ok(());
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => return Ok(()),
            wgpu::CurrentSurfaceTexture::Validation => return Err("the window's surface texture failed validation".into()),
        };
        let encode_srgb = u32::from(!self.config.format.is_srgb());
        let scale = if self.config.width >= DOUBLE_TEXT_FROM_WIDTH { 2 } else { 1 };
        let (w, h) = self.text_extent;
        let uniform = [8u32, 8, w.min(self.text_size.0), h.min(self.text_size.1), scale, encode_srgb, 0, 0];
        self.queue.write_buffer(&self.composite_uniform, 0, bytemuck::cast_slice(&uniform));
        let text_view = self.text.create_view(&Default::default());
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("skylut view composite"),
            layout: &self.composite_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&hdr_view) },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&text_view) },
                wgpu::BindGroupEntry { binding: 2, resource: self.composite_uniform.as_entire_binding() },
            ],
        });
        let target = frame.texture.create_view(&Default::default());
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("skylut view composite") });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("skylut view composite"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.composite_pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.draw(0..3, 0..1);
        }
        self.queue.submit([encoder.finish()]);
        self.window.pre_present_notify();
        self.queue.present(frame);
        Ok(())
    }

    /// Reads the HDR image back and writes `path` (tone-mapped PNG) and the EXR beside it.
    fn screenshot(&self, path: &Path, view: &SkyView) -> Result<PathBuf, String> {
        let (w, h) = (self.config.width, self.config.height);
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        let pixels = Readback::new(&self.device, w, h, "skylut view screenshot").read(&self.device, &self.queue, &self.hdr).map_err(|e| e.to_string())?;
        write_png(path, w, h, &tone_map_srgb(&pixels))?;
        let exr = path.with_extension("exr");
        let s = view.sun_direction;
        let description = format!(
            "skylut view: height {} m, sun ({:.6}, {:.6}, {:.6}) (ENU), exposure {}",
            view.height_m, s.x, s.y, s.z, view.exposure
        );
        write_exr(&exr, w, h, &pixels, &description)?;
        Ok(exr)
    }
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, message: String) {
        self.error.get_or_insert(message);
        event_loop.exit();
    }

    fn readout(&self, gfx: &Gfx) -> Vec<String> {
        let c = &self.camera;
        let path = if self.use_dome { "dome mesh" } else { "fullscreen pass" };
        vec![
            format!(
                "sun zenith {:.1}° azimuth {:.1}°   height {}   exposure {:.3}",
                c.sun_zenith_deg,
                c.sun_azimuth_deg,
                if c.height_m >= 10_000.0 { format!("{:.1} km", c.height_m / 1000.0) } else { format!("{:.1} m", c.height_m) },
                c.exposure
            ),
            format!("{:.1} ms/frame   {path} on {}", self.frame_ms, gfx.adapter),
            if self.status.is_empty() {
                format!("tables: {}{}", self.source, if gfx.has_mie { "" } else { " (no Mie)" })
            } else {
                self.status.clone()
            },
            "drag: look  arrows, wheel: sun  PgUp/PgDn: height  +/-: exposure  D: dome  S: shot  Q: quit".into(),
        ]
    }

    fn screenshot(&mut self) -> Result<(), String> {
        let Some(gfx) = &self.gfx else { return Ok(()) };
        let path = match &self.args.screenshot {
            Some(p) if self.screenshots == 0 || self.args.frames.is_some() => p.clone(),
            Some(p) => p.with_file_name(format!(
                "{}-{}.png",
                p.file_stem().unwrap_or_default().to_string_lossy(),
                self.screenshots
            )),
            None if self.screenshots == 0 => PathBuf::from("skylut-view.png"),
            None => PathBuf::from(format!("skylut-view-{}.png", self.screenshots)),
        };
        let view = self.camera.view(gfx.config.width, gfx.config.height);
        let exr = gfx.screenshot(&path, &view)?;
        self.screenshots += 1;
        self.status = format!("wrote {} and {}", path.display(), exr.display());
        outln!("{}", self.status);
        self.text_updated = None;
        Ok(())
    }

    fn take_reloads(&mut self) {
        while let Ok(loaded) = self.receive.try_recv() {
            self.config_text = loaded.text;
            let path = self.args.config.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
            match loaded.result {
                Ok((luts, seconds)) => {
                    if let Some(gfx) = &mut self.gfx {
                        match SkyRenderer::new(&gfx.device, &gfx.queue, &luts, wgpu::TextureFormat::Rgba32Float) {
                            Ok(renderer) => {
                                gfx.renderer = renderer;
                                gfx.has_mie = luts.has_mie();
                                self.frames_of_this_sky = 0;
                                self.status = format!("reloaded {path}: baked on the GPU in {seconds:.2} s");
                            }
                            Err(e) => self.status = format!("reload of {path} failed: {e}"),
                        }
                    }
                }
                Err(e) => self.status = format!("reload failed: {e}"),
            }
            outln!("{}", self.status);
            self.text_updated = None;
        }
    }

    /// Whether `--config` holds other text than the sky shown: a reload is under way (a
    /// scripted run waits for it).
    fn config_changed(&self) -> bool {
        self.args.config.as_ref().is_some_and(|p| std::fs::read_to_string(p).is_ok_and(|t| t != self.config_text))
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        let attributes = Window::default_attributes()
            .with_title("skylut view")
            .with_inner_size(PhysicalSize::new(self.size.0, self.size.1));
        let window = match event_loop.create_window(attributes) {
            Ok(w) => Arc::new(w),
            Err(e) => return self.fail(event_loop, format!("cannot open a window: {e}")),
        };
        let (Some(display), Some(luts)) = (self.display.take(), self.luts.take()) else { return };
        match Gfx::new(window, display, &luts) {
            Ok(gfx) => {
                outln!("viewing {} on {} ({}x{})", self.source, gfx.adapter, gfx.config.width, gfx.config.height);
                gfx.window.request_redraw();
                self.gfx = Some(gfx);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn user_event(&mut self, _: &ActiveEventLoop, (): ()) {
        self.take_reloads();
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(gfx) = &mut self.gfx {
                    gfx.resize(size);
                }
            }
            WindowEvent::MouseInput { state, button: MouseButton::Left, .. } => {
                if state == ElementState::Released {
                    self.drag = None;
                } else {
                    self.drag = Some((f64::NAN, f64::NAN));
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let Some((x, y)) = self.drag {
                    if x.is_finite() {
                        self.camera.drag((position.x - x) as f32, (position.y - y) as f32);
                    }
                    self.drag = Some((position.x, position.y));
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.camera.raise_sun(lines);
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => match event.logical_key.as_ref() {
                Key::Named(NamedKey::Escape) | Key::Character("q") => event_loop.exit(),
                Key::Named(NamedKey::ArrowUp) => self.camera.raise_sun(1.0),
                Key::Named(NamedKey::ArrowDown) => self.camera.raise_sun(-1.0),
                Key::Named(NamedKey::ArrowLeft) => self.camera.turn_sun(-5.0),
                Key::Named(NamedKey::ArrowRight) => self.camera.turn_sun(5.0),
                Key::Named(NamedKey::PageUp) => self.camera.climb(true),
                Key::Named(NamedKey::PageDown) => self.camera.climb(false),
                Key::Character("+") | Key::Character("=") => self.camera.expose(true),
                Key::Character("-") => self.camera.expose(false),
                Key::Character("d") => self.use_dome = !self.use_dome,
                Key::Character("s") | Key::Named(NamedKey::F12) => {
                    if let Err(e) = self.screenshot() {
                        self.status = format!("screenshot failed: {e}");
                    }
                }
                _ => {}
            },
            WindowEvent::RedrawRequested => {
                self.take_reloads();
                let now = Instant::now();
                if let Some(last) = self.last_frame {
                    self.frame_ms = (now - last).as_secs_f64() * 1e3;
                }
                self.last_frame = Some(now);
                if self.text_updated.is_none_or(|t| now - t > Duration::from_millis(250)) {
                    if let Some(gfx) = &self.gfx {
                        let lines = self.readout(gfx);
                        self.gfx.as_mut().unwrap().write_text(&lines);
                    }
                    self.text_updated = Some(now);
                }
                let Some(gfx) = &mut self.gfx else { return };
                let view = self.camera.view(gfx.config.width, gfx.config.height);
                if let Err(e) = gfx.frame(&view, self.use_dome) {
                    return self.fail(event_loop, e);
                }
                self.frames += 1;
                self.frames_of_this_sky += 1;
                if self.frames == 1 {
                    outln!("ready");
                }
                if let Some(n) = self.args.frames {
                    let waiting = self.config_changed();
                    if self.frames_of_this_sky >= n && !waiting && !self.done {
                        if self.args.screenshot.is_some() {
                            if let Err(e) = self.screenshot() {
                                return self.fail(event_loop, e);
                            }
                        }
                        self.done = true;
                        if self.args.exit {
                            return event_loop.exit();
                        }
                    }
                }
                if let Some(gfx) = &self.gfx {
                    gfx.window.request_redraw();
                }
            }
            _ => {}
        }
    }
}
