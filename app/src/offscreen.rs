//! Off-screen rendering: the app's own egui frames and wgpu pipelines drawn into a texture with
//! no window (Mesa's lavapipe on a machine without a GPU), read back as an RGBA image.

use std::iter::once;
use std::time::Duration;

use eframe::egui_wgpu::{self, RenderState, ScreenDescriptor, wgpu};
use image::RgbaImage;

use crate::gpu::SceneRenderer;

/// A headless egui + wgpu renderer.
pub struct Offscreen {
    /// The device, queue and egui renderer (with the 3D pipelines installed).
    pub state: RenderState,
    ctx: egui::Context,
}

/// Options every headless render uses: deterministic output for snapshot tests.
pub fn renderer_options() -> egui_wgpu::RendererOptions {
    egui_wgpu::RendererOptions::PREDICTABLE
}

/// A render state without a window or display, preferring a real GPU, else a software one.
pub fn render_state() -> Result<RenderState, String> {
    // Vulkan (lavapipe where there is no GPU), Metal or DX12 first; GL only as a fallback (its
    // EGL probe prints noise about Wayland on a headless machine).
    render_state_on(wgpu::Backends::PRIMARY - wgpu::Backends::BROWSER_WEBGPU)
        .or_else(|_| render_state_on(wgpu::Backends::GL))
}

fn render_state_on(backends: wgpu::Backends) -> Result<RenderState, String> {
    let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.instance_descriptor.backends = backends;
    let setup = egui_wgpu::WgpuSetup::CreateNew(setup);
    let instance = pollster::block_on(setup.new_instance());
    let state = pollster::block_on(RenderState::create(
        &egui_wgpu::WgpuConfiguration {
            wgpu_setup: setup,
            ..Default::default()
        },
        &instance,
        None,
        renderer_options(),
    ))
    .map_err(|e| {
        format!(
            "no GPU adapter for off-screen rendering ({e}); on Debian, \
             `apt-get install mesa-vulkan-drivers` provides a software one (lavapipe)"
        )
    })?;
    SceneRenderer::install(&state, 1);
    Ok(state)
}

impl Offscreen {
    /// A renderer with the app's fonts and style.
    pub fn new() -> Result<Self, String> {
        let state = render_state()?;
        let ctx = egui::Context::default();
        crate::app::setup_context(&ctx);
        Ok(Self { state, ctx })
    }

    /// The adapter's name and backend, for reports.
    pub fn adapter(&self) -> String {
        let i = self.state.adapter.get_info();
        format!("{} ({:?})", i.name, i.backend)
    }

    /// Runs `ui` for a few frames at `size` pixels (layout settles over two passes) and
    /// renders the last one.
    pub fn render(
        &mut self,
        size: [u32; 2],
        mut draw_ui: impl FnMut(&mut egui::Ui),
    ) -> Result<RgbaImage, String> {
        let ppp = 1.0;
        let screen = egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(size[0] as f32 / ppp, size[1] as f32 / ppp),
        );
        let mut last = None;
        for frame in 0..3 {
            let input = egui::RawInput {
                screen_rect: Some(screen),
                time: Some(frame as f64 / 60.0),
                predicted_dt: 1.0 / 60.0,
                ..Default::default()
            };
            let mut out = self.ctx.run_ui(input, |ui| draw_ui(ui));
            self.apply_textures(&mut out.textures_delta, false);
            if let Some(mut prev) = last.replace(out) {
                let prev: &mut egui::FullOutput = &mut prev;
                self.apply_textures(&mut prev.textures_delta, true);
            }
        }
        let mut output = last.expect("three frames ran");
        let img = self.draw(&output, size, ppp);
        self.apply_textures(&mut output.textures_delta, true);
        img
    }

    /// Uploads new textures (`free` false) or releases the freed ones (`free` true).
    fn apply_textures(&mut self, delta: &mut egui::TexturesDelta, free: bool) {
        let s = &self.state;
        let mut renderer = s.renderer.write();
        if free {
            for id in delta.free.drain() {
                renderer.free_texture(&id);
            }
            delta.clear();
        } else {
            for (id, deltas) in delta.set.drain() {
                for d in deltas {
                    renderer.update_texture(&s.device, &s.queue, id, &d);
                }
            }
        }
    }

    fn draw(
        &mut self,
        output: &egui::FullOutput,
        size: [u32; 2],
        ppp: f32,
    ) -> Result<RgbaImage, String> {
        let s = &self.state;
        let mut renderer = s.renderer.write();
        let screen = ScreenDescriptor {
            size_in_pixels: size,
            pixels_per_point: ppp,
        };
        let jobs = self.ctx.tessellate(output.shapes.clone(), ppp);
        let mut encoder = s
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("whirl off-screen"),
            });
        let user = renderer.update_buffers(&s.device, &s.queue, &mut encoder, &jobs, &screen);
        let texture = s.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("whirl off-screen target"),
            size: wgpu::Extent3d {
                width: size[0],
                height: size[1],
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: s.target_format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("whirl off-screen egui"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                            store: wgpu::StoreOp::Store,
                        },
                        depth_slice: None,
                    })],
                    ..Default::default()
                })
                .forget_lifetime();
            renderer.render(&mut pass, &jobs, &screen);
        }
        s.queue
            .submit(user.into_iter().chain(once(encoder.finish())));
        drop(renderer);
        read_back(s, &texture)
    }
}

/// Copies a texture (4 bytes per pixel) back to the CPU.
pub fn read_back(s: &RenderState, texture: &wgpu::Texture) -> Result<RgbaImage, String> {
    let (w, h) = (texture.width(), texture.height());
    let unpadded = 4 * w as usize;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as usize;
    let padded = unpadded.div_ceil(align) * align;
    let buffer = s.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("whirl read-back"),
        size: (padded * h as usize) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = s
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("whirl read-back"),
        });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded as u32),
                rows_per_image: None,
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    let index = s.queue.submit(once(encoder.finish()));
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| drop(tx.send(r)));
    s.device
        .poll(wgpu::PollType::Wait {
            submission_index: Some(index),
            timeout: Some(Duration::from_secs(30)),
        })
        .map_err(|e| format!("the GPU did not finish: {e}"))?;
    rx.recv()
        .map_err(|e| e.to_string())?
        .map_err(|e| format!("read-back failed: {e}"))?;
    let data = slice
        .get_mapped_range()
        .map_err(|e| format!("read-back failed: {e}"))?;
    let mut px = Vec::with_capacity(unpadded * h as usize);
    for row in data.chunks_exact(padded) {
        px.extend_from_slice(&row[..unpadded]);
    }
    drop(data);
    buffer.unmap();
    if matches!(
        texture.format(),
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    ) {
        for p in px.chunks_exact_mut(4) {
            p.swap(0, 2);
        }
    }
    RgbaImage::from_raw(w, h, px).ok_or_else(|| "read-back size mismatch".to_owned())
}
