//! A minimal program embedding skylut: it opens a wgpu device, draws the sky into an HDR
//! texture it owns with `SkyRenderer`, once per hour of a day at one place (sun from
//! `skylut::sun_position`), and prints the sunlight a directional light should use.
//!
//! ```sh
//! cargo run --release -p skylut --example time_of_day
//! ```
//! (Needs a GPU adapter; on a machine without one, lavapipe: `apt-get install mesa-vulkan-drivers`.)

use skylut::glam::Vec3;
use skylut::render::HeadlessGpu;
use skylut::{sun_direction_enu, sun_position, Projection, Sky, SkyRenderer, SkyView};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The embedded default Earth tables: no files needed at run time.
    let sky = Sky::earth();
    let gpu = HeadlessGpu::new()?;
    println!("adapter: {}", gpu.describe());

    // The application's own HDR target.
    let (width, height) = (256, 128);
    let format = wgpu::TextureFormat::Rgba16Float;
    let target = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("my hdr target"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let target_view = target.create_view(&wgpu::TextureViewDescriptor::default());
    let renderer = SkyRenderer::new(&gpu.device, &gpu.queue, sky.luts(), format)?;

    // Munich, the summer solstice of 2026.
    let (lat, lon) = (48.137, 11.575);
    for hour in (0..24).step_by(3) {
        let time = skylut::sun::parse_rfc3339_utc(&format!("2026-06-21T{hour:02}:00:00Z"))?;
        let sun = sun_position(time, lat, lon, 520.0, None, None)?;
        let sun_dir = sun_direction_enu(&sun).as_vec3();
        let view = SkyView {
            projection: Projection::Panorama,
            width,
            height,
            height_m: 2.0,
            orientation: skylut::glam::Quat::IDENTITY,
            sun_direction: sun_dir,
            exposure: 10.0,
        };
        renderer.render(&gpu.device, &gpu.queue, &target_view, &view)?;
        let light = sky.sun_irradiance(2.0, sun_dir);
        let zenith = sky.sky_radiance(2.0, Vec3::Z, sun_dir);
        println!(
            "{hour:02}:00 UTC  sun zenith {:6.2}°  azimuth {:6.2}°  sunlight {:.3} {:.3} {:.3} W m⁻² nm⁻¹  zenith sky {:.4} {:.4} {:.4}",
            sun.zenith_deg, sun.azimuth_deg, light.x, light.y, light.z, zenith.x, zenith.y, zenith.z
        );
    }
    Ok(())
}
