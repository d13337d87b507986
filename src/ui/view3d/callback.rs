//! The one bridge between egui and [`crate::render`]: an `egui_wgpu` paint callback.
//!
//! The [`Renderer`] is built once per app and lives in egui_wgpu's `callback_resources`
//! (egui's `custom3d_wgpu` demo and rerun's `re_renderer_callback.rs` do the same); the
//! per-frame callback carries only the view state. egui_wgpu calls `prepare` with its own
//! command encoder before its render pass — the renderer draws the scene into its
//! offscreen targets there — and `paint` inside the pass, with the viewport already set to
//! the callback's rectangle, where the renderer composites its result.

use crate::render::{Renderer, ViewCamera, ViewOptions};

/// One frame of the 3D view, as handed to egui_wgpu.
pub struct SceneCallback {
    /// The camera of this frame.
    pub camera: ViewCamera,
    /// Display options of this frame.
    pub options: ViewOptions,
    /// The view's size in physical pixels (the offscreen targets' size).
    pub size_px: [u32; 2],
}

impl egui_wgpu::CallbackTrait for SceneCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(renderer) = resources.get_mut::<Renderer>() else {
            return Vec::new();
        };
        renderer.prepare(
            device,
            queue,
            encoder,
            &self.camera,
            &self.options,
            self.size_px,
        );
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(renderer) = resources.get::<Renderer>() {
            renderer.paint(pass);
        }
    }
}

/// Runs `f` on the app's renderer (in `state`'s callback resources), building the
/// renderer on first use.
pub fn with_renderer<T>(
    state: &egui_wgpu::RenderState,
    f: impl FnOnce(&mut Renderer, &wgpu::Device, &wgpu::Queue) -> T,
) -> T {
    let mut egui_renderer = state.renderer.write();
    let renderer = egui_renderer
        .callback_resources
        .entry::<Renderer>()
        .or_insert_with(|| Renderer::new(&state.device, state.target_format));
    f(renderer, &state.device, &state.queue)
}
