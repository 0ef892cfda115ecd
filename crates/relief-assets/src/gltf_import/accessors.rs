//! Reading accessor bytes: a buffer view's range checked against its buffer, where an accessor's
//! elements lie, one component decoded with glTF's normalisation rules, and strips and fans turned
//! into triangle lists.

use gltf::accessor::DataType;

/// Bytes `[offset, offset + len)` of a buffer view, checked against the buffer's real length.
pub(super) fn view_bytes<'b>(buffers: &'b [Vec<u8>], view: &gltf::buffer::View) -> Result<&'b [u8], String> {
    let buffer = buffers
        .get(view.buffer().index())
        .ok_or_else(|| format!("buffer view {} names a missing buffer", view.index()))?;
    let end = view.offset().checked_add(view.length()).ok_or("buffer view range overflows")?;
    buffer.get(view.offset()..end).ok_or_else(|| {
        format!(
            "buffer view {} covers bytes {}..{end} of buffer {}, which has {} bytes",
            view.index(),
            view.offset(),
            view.buffer().index(),
            buffer.len()
        )
    })
}

/// Where an accessor's elements lie: `count` elements of `size` bytes, `stride` apart, from the
/// start of `data`. Only built after every byte it covers is known to exist.
pub(super) struct Layout<'b> {
    pub(super) data: &'b [u8],
    pub(super) stride: usize,
    pub(super) count: usize,
}

impl<'b> Layout<'b> {
    pub(super) fn element(&self, i: usize) -> &'b [u8] {
        &self.data[i * self.stride..]
    }
}

/// Decodes one component as f32, applying glTF's normalisation rules for integer types.
pub(super) fn component(data_type: DataType, normalized: bool, bytes: &[u8]) -> f32 {
    let b = |n: usize| bytes[n];
    match (data_type, normalized) {
        (DataType::F32, _) => f32::from_le_bytes([b(0), b(1), b(2), b(3)]),
        (DataType::I8, false) => b(0) as i8 as f32,
        (DataType::I8, true) => (b(0) as i8 as f32 / 127.0).max(-1.0),
        (DataType::U8, false) => b(0) as f32,
        (DataType::U8, true) => b(0) as f32 / 255.0,
        (DataType::I16, false) => i16::from_le_bytes([b(0), b(1)]) as f32,
        (DataType::I16, true) => (i16::from_le_bytes([b(0), b(1)]) as f32 / 32767.0).max(-1.0),
        (DataType::U16, false) => u16::from_le_bytes([b(0), b(1)]) as f32,
        (DataType::U16, true) => u16::from_le_bytes([b(0), b(1)]) as f32 / 65535.0,
        (DataType::U32, false) => u32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f32,
        (DataType::U32, true) => u32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f32 / u32::MAX as f32,
    }
}

pub(super) fn unsigned(data_type: DataType, bytes: &[u8]) -> Option<u32> {
    Some(match data_type {
        DataType::U8 => bytes[0] as u32,
        DataType::U16 => u16::from_le_bytes([bytes[0], bytes[1]]) as u32,
        DataType::U32 => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        _ => return None,
    })
}

/// Triangle strip to list, alternating winding so every triangle keeps the strip's facing.
pub(super) fn strip_to_list(strip: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(strip.len().saturating_sub(2) * 3);
    for i in 0..strip.len().saturating_sub(2) {
        if i % 2 == 0 {
            out.extend([strip[i], strip[i + 1], strip[i + 2]]);
        } else {
            out.extend([strip[i + 1], strip[i], strip[i + 2]]);
        }
    }
    out
}

pub(super) fn fan_to_list(fan: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(fan.len().saturating_sub(2) * 3);
    for i in 1..fan.len().saturating_sub(1) {
        out.extend([fan[0], fan[i], fan[i + 1]]);
    }
    out
}
