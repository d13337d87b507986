//! The wgpu instance, adapter, device and queue for headless rendering.

use super::RenderError;
use super::block_on::block_on;

/// A device and queue that own no window: `ashlar render` and the snapshot tests.
pub struct GpuContext {
    /// The logical device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Which adapter was chosen (name, backend, device type), for the user and the logs.
    pub adapter_info: wgpu::AdapterInfo,
}

impl GpuContext {
    /// Opens the default adapter without a display (`WGPU_BACKEND` and friends are read
    /// from the environment). On machines without a GPU this is Mesa's lavapipe
    /// (`llvmpipe`). Prints nothing itself; callers report `adapter_info`.
    pub fn headless() -> Result<Self, RenderError> {
        Self::headless_with_limits(|_| {})
    }

    /// [`GpuContext::headless`] with the adapter's limits passed through `adjust` first, to
    /// behave as a device with smaller limits would (the tests give the storage bindings a
    /// few kilobytes, so that a small cloud spans several buffers).
    pub fn headless_with_limits(
        adjust: impl FnOnce(&mut wgpu::Limits),
    ) -> Result<Self, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            ..Default::default()
        };
        let adapter = block_on(instance.request_adapter(&options))
            .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        // The adapter's own limits: large clouds need big storage buffers.
        let mut limits = adapter.limits();
        adjust(&mut limits);
        let descriptor = wgpu::DeviceDescriptor {
            label: Some("ashlar headless"),
            required_limits: limits,
            ..Default::default()
        };
        let (device, queue) = block_on(adapter.request_device(&descriptor))
            .map_err(|e| RenderError::Device(e.to_string()))?;
        Ok(Self {
            device,
            queue,
            adapter_info: adapter.get_info(),
        })
    }

    /// One line naming the adapter, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu)`.
    pub fn adapter_summary(&self) -> String {
        let info = &self.adapter_info;
        format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
    }
}
