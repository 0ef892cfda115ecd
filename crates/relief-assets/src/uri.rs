//! URIs inside model files: `data:` URIs (base64 payloads, as glTF-Embedded uses) and relative
//! file references with percent-escapes. Small enough to own rather than pull two crates in.

use std::path::{Path, PathBuf};

/// Where a URI's bytes come from.
#[derive(Debug, PartialEq)]
pub enum UriSource {
    /// The decoded payload of a `data:` URI, and its media type.
    Data { bytes: Vec<u8>, media_type: String },
    /// A file, resolved against the referring file's folder.
    File(PathBuf),
}

/// Resolves `uri` against `base_dir`. A malformed data URI is an error message; remote schemes
/// (`http:` and the like) are refused because an importer must not reach the network.
pub fn resolve(uri: &str, base_dir: &Path) -> Result<UriSource, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (header, payload) = rest.split_once(',').ok_or("data URI without a `,`")?;
        let (media_type, is_base64) = match header.strip_suffix(";base64") {
            Some(media_type) => (media_type, true),
            None => (header, false),
        };
        let bytes = if is_base64 { decode_base64(payload)? } else { percent_decode(payload).into_bytes() };
        return Ok(UriSource::Data { bytes, media_type: media_type.to_string() });
    }
    if let Some((scheme, _)) = uri.split_once("://") {
        return Err(format!("`{scheme}://` URIs are not loaded (only relative files and data URIs)"));
    }
    Ok(UriSource::File(base_dir.join(percent_decode(uri))))
}

/// RFC 3986 percent-decoding; malformed escapes are kept literally, as browsers do.
pub fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%'
            && let (Some(h), Some(l)) = (bytes.get(i + 1).and_then(|&b| hex(b)), bytes.get(i + 2).and_then(|&b| hex(b)))
        {
            out.push((h * 16 + l) as u8);
            i += 3;
            continue;
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Standard and URL-safe base64, padding optional, whitespace ignored.
pub fn decode_base64(s: &str) -> Result<Vec<u8>, String> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        } as u32)
    };
    // The output is never larger than 3/4 of the input, so this allocation is bounded by the file.
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for (at, c) in s.bytes().enumerate() {
        if c.is_ascii_whitespace() {
            continue;
        }
        if c == b'=' {
            break;
        }
        let v = value(c).ok_or_else(|| format!("invalid base64 character {:?} at {at}", c as char))?;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Ok(out)
}

/// The most a model file, buffer or image may take: far beyond any real asset, and a bound on what
/// a hostile file can make the importer allocate.
pub const MAX_FILE_BYTES: u64 = 1 << 31;

/// Checks that `path` is a regular file of at most `MAX_FILE_BYTES`, so a URI naming a device
/// (`/dev/zero`) or a pipe can never make a read run forever or exhaust memory.
pub fn check_readable(path: &std::path::Path) -> std::io::Result<u64> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file"));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{} bytes is more than the {MAX_FILE_BYTES}-byte limit", meta.len()),
        ));
    }
    Ok(meta.len())
}

/// Reads a whole file after [`check_readable`], never more than its checked size (plus one byte, to
/// notice a file that grows while it is read).
pub fn read_bounded(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let len = check_readable(path)?;
    let mut out = Vec::with_capacity(len as usize);
    std::fs::File::open(path)?.take(len + 1).read_to_end(&mut out)?;
    if out.len() as u64 > len {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidData, "the file grew while it was read"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_known_strings() {
        assert_eq!(decode_base64("TWFu").as_deref(), Ok(&b"Man"[..]));
        assert_eq!(decode_base64("TWE=").as_deref(), Ok(&b"Ma"[..]));
        assert_eq!(decode_base64("TQ==").as_deref(), Ok(&b"M"[..]));
        assert_eq!(decode_base64("TQ").as_deref(), Ok(&b"M"[..]));
        assert_eq!(decode_base64("/+8=").as_deref(), Ok(&[0xff, 0xef][..]));
        assert!(decode_base64("T*==").is_err());
    }

    #[test]
    fn uris_resolve_to_data_or_files() {
        let base = Path::new("/models");
        assert_eq!(
            resolve("data:application/octet-stream;base64,AAEC", base),
            Ok(UriSource::Data { bytes: vec![0, 1, 2], media_type: "application/octet-stream".into() })
        );
        assert_eq!(resolve("my%20file.bin", base), Ok(UriSource::File(PathBuf::from("/models/my file.bin"))));
        assert_eq!(percent_decode("100%"), "100%");
        assert!(resolve("https://example.com/a.bin", base).is_err());
    }
}
