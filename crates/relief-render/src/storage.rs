//! Storage buffers that grow to fit what a frame writes (lights, cluster lists), so no shader
//! constant caps their length: only the adapter's storage-buffer binding size does.

use crate::GpuContext;

#[derive(Debug)]
pub struct GrowBuffer {
    label: &'static str,
    pub buffer: wgpu::Buffer,
    capacity: u64,
}

impl GrowBuffer {
    pub fn new(ctx: &GpuContext, label: &'static str, capacity: u64) -> Self {
        let capacity = capacity.max(16);
        Self { label, buffer: Self::create(ctx, label, capacity), capacity }
    }

    fn create(ctx: &GpuContext, label: &'static str, size: u64) -> wgpu::Buffer {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Writes `bytes` at the start, first replacing the buffer with one twice as large as needed
    /// when it is too small. Returns true when the buffer was replaced (bind groups must be rebuilt).
    pub fn write(&mut self, ctx: &GpuContext, bytes: &[u8]) -> bool {
        let needed = (bytes.len() as u64).max(16);
        let grown = needed > self.capacity;
        if grown {
            let max = ctx.device.limits().max_storage_buffer_binding_size;
            self.capacity = (needed.next_power_of_two()).min(max).max(needed);
            self.buffer = Self::create(ctx, self.label, self.capacity);
        }
        if !bytes.is_empty() {
            ctx.queue.write_buffer(&self.buffer, 0, bytes);
        }
        grown
    }
}
