//! Storage buffers that grow to fit what a frame writes (lights, cluster lists), so no shader
//! constant caps their length: only the adapter's storage-buffer binding size does.

use crate::GpuContext;

/// A storage buffer (also `COPY_SRC` and `COPY_DST`) that is replaced by a larger one when a write
/// does not fit; its contents are not carried over.
#[derive(Debug)]
pub struct GrowBuffer {
    label: &'static str,
    /// The current buffer; bind groups that hold it must be rebuilt whenever it grows.
    pub buffer: wgpu::Buffer,
    capacity: u64,
}

impl GrowBuffer {
    /// A buffer of `capacity` bytes (at least 16), labelled `label`.
    pub fn new(ctx: &GpuContext, label: &'static str, capacity: u64) -> Self {
        let capacity = capacity.max(16);
        Self { label, buffer: Self::create(ctx, label, capacity), capacity }
    }

    fn create(ctx: &GpuContext, label: &'static str, size: u64) -> wgpu::Buffer {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            // COPY_SRC lets tests read cluster lists back; COPY_DST serves writes and clears.
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        })
    }

    /// Makes room for `needed` bytes without writing, growing as [`write`](Self::write) does.
    pub fn ensure(&mut self, ctx: &GpuContext, needed: u64) -> bool {
        let needed = needed.max(16);
        if needed <= self.capacity {
            return false;
        }
        let max = ctx.device.limits().max_storage_buffer_binding_size;
        self.capacity = needed.next_power_of_two().min(max).max(needed);
        self.buffer = Self::create(ctx, self.label, self.capacity);
        true
    }

    /// Copies the first `len` bytes back to the CPU (waits for the GPU); for the tests.
    #[cfg(feature = "testing")]
    pub fn read(&self, ctx: &GpuContext, len: u64) -> Vec<u8> {
        let len = len.min(self.capacity).div_ceil(4) * 4;
        if len == 0 {
            return Vec::new();
        }
        let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("relief storage readback"),
            size: len,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("relief readback") });
        encoder.copy_buffer_to_buffer(&self.buffer, 0, &staging, 0, len);
        ctx.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        ctx.wait_idle();
        match rx.recv() {
            Ok(Ok(())) => staging.get_mapped_range(..).map(|m| m.to_vec()).unwrap_or_default(),
            _ => Vec::new(),
        }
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
