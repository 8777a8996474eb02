//! Reading the file: the GLB container, the JSON, and every buffer's bytes.
//!
//! Nothing here trusts a declared size: every length read from the file is
//! checked against the bytes actually present before anything is allocated.

use std::path::{Component, Path, PathBuf};

use base64::Engine;

use crate::error::{Error, Result};

/// How the document was stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Container {
    /// A `.gltf` JSON file, with external or `data:` buffers.
    Json,
    /// A binary `.glb`: JSON chunk plus an optional BIN chunk (buffer 0).
    Glb,
}

/// Where a buffer's bytes came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BufferSource {
    /// The GLB's BIN chunk (buffer 0 without a URI).
    GlbBin,
    /// A `data:` URI embedded in the JSON.
    DataUri,
    /// A file next to the document, with its resolved path.
    External(PathBuf),
}

/// Options for reading a file.
#[derive(Clone, Debug)]
pub struct ReadOptions {
    /// Decode per-vertex normals (the renderer shades with them; annotation
    /// keeps smooth-shaded edges out of the features with them). Default
    /// true.
    pub normals: bool,
    /// Allow buffer URIs that point outside the input's directory (absolute
    /// paths or `..` that escapes it). Refused by default, because a file
    /// from elsewhere should not make edgeflux read arbitrary files.
    pub allow_outside_dir: bool,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            normals: true,
            allow_outside_dir: false,
        }
    }
}

/// A file's raw parts: the JSON text and every buffer, resolved.
pub struct RawFile {
    pub container: Container,
    /// The parsed JSON, key order kept.
    pub json: serde_json::Value,
    /// The JSON text as stored.
    pub json_text: Vec<u8>,
    /// Bytes of each buffer, at least `byteLength` long (checked).
    pub buffers: Vec<Vec<u8>>,
    pub buffer_sources: Vec<BufferSource>,
}

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// The parts of a GLB: JSON chunk and optional BIN chunk.
pub struct GlbParts<'a> {
    pub json: &'a [u8],
    pub bin: Option<&'a [u8]>,
}

fn u32_at(data: &[u8], at: usize) -> Option<u32> {
    let bytes = data.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(bytes.try_into().ok()?))
}

/// Split a GLB into its chunks (glTF 2.0 spec, section 4.4 "Binary glTF Layout").
pub fn parse_glb<'a>(file: &Path, data: &'a [u8]) -> Result<GlbParts<'a>> {
    let bad = |message: String| Error::Glb {
        file: file.to_path_buf(),
        message,
    };
    if data.len() < 12 {
        return Err(bad(format!(
            "file is {} bytes, shorter than the 12-byte header",
            data.len()
        )));
    }
    let version = u32_at(data, 4).unwrap_or(0);
    if version != 2 {
        return Err(bad(format!("header version is {version}, expected 2")));
    }
    let declared = u32_at(data, 8).unwrap_or(0) as usize;
    if declared > data.len() {
        return Err(bad(format!(
            "header declares {declared} bytes but the file has {} (truncated?)",
            data.len()
        )));
    }
    let data = &data[..declared.max(12)];
    let mut at = 12usize;
    let mut chunks: Vec<(u32, &[u8], usize)> = Vec::new();
    while at < data.len() {
        let (Some(len), Some(kind)) = (u32_at(data, at), u32_at(data, at + 4)) else {
            return Err(bad(format!("truncated chunk header at byte {at}")));
        };
        let start = at + 8;
        let end = start
            .checked_add(len as usize)
            .filter(|&e| e <= data.len())
            .ok_or_else(|| {
                bad(format!(
                    "chunk at byte {at} declares {len} bytes but only {} remain (truncated?)",
                    data.len().saturating_sub(start)
                ))
            })?;
        chunks.push((kind, &data[start..end], at));
        at = end;
    }
    let Some(&(kind, json, _)) = chunks.first() else {
        return Err(bad("no JSON chunk".into()));
    };
    if kind != CHUNK_JSON {
        return Err(bad(format!(
            "first chunk has type 0x{kind:08X}, expected JSON"
        )));
    }
    let bin = match chunks.get(1) {
        Some(&(CHUNK_BIN, bin, _)) => Some(bin),
        Some(&(kind, _, at)) => {
            return Err(bad(format!(
                "second chunk (byte {at}) has type 0x{kind:08X}, expected BIN"
            )))
        }
        None => None,
    };
    Ok(GlbParts { json, bin })
}

/// Percent-decode a relative URI path (RFC 3986, section 2.1).
pub fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// True when a relative path stays inside its base directory, judged on its
/// components alone (no `..` climbs above the start, no root or prefix).
pub fn stays_inside(relative: &Path) -> bool {
    let mut depth = 0i32;
    for part in relative.components() {
        match part {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => {
                depth -= 1;
                if depth < 0 {
                    return false;
                }
            }
            Component::RootDir | Component::Prefix(_) => return false,
        }
    }
    true
}

/// Decode a `data:` URI's payload (base64 or percent-encoded).
fn decode_data_uri(uri: &str) -> std::result::Result<Vec<u8>, String> {
    let rest = &uri["data:".len()..];
    let (meta, payload) = rest
        .split_once(',')
        .ok_or_else(|| "data: URI without a comma".to_string())?;
    if meta.ends_with(";base64") {
        base64::engine::general_purpose::STANDARD
            .decode(payload.trim())
            .map_err(|e| format!("bad base64 in data: URI: {e}"))
    } else {
        percent_decode(payload)
            .map(String::into_bytes)
            .ok_or_else(|| "bad percent-encoding in data: URI".to_string())
    }
}

/// Resolve a relative URI against the document's directory, refusing one
/// that escapes it unless allowed.
pub fn resolve_uri(
    file: &Path,
    json_path: &str,
    uri: &str,
    options: &ReadOptions,
) -> Result<PathBuf> {
    let err = |message: String| Error::Buffer {
        file: file.to_path_buf(),
        path: json_path.to_string(),
        message,
    };
    if let Some((scheme, _)) = uri.split_once(':') {
        if scheme.len() > 1
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        {
            return Err(err(format!(
                "URI scheme '{scheme}:' is not supported (only relative paths and data: URIs)"
            )));
        }
    }
    let decoded =
        percent_decode(uri).ok_or_else(|| err(format!("bad percent-encoding in URI '{uri}'")))?;
    let relative = Path::new(&decoded);
    let dir = file.parent().unwrap_or(Path::new("."));
    let resolved = dir.join(relative);
    if !options.allow_outside_dir {
        let inside = stays_inside(relative)
            && match (resolved.canonicalize(), dir.canonicalize()) {
                (Ok(target), Ok(base)) => target.starts_with(base),
                _ => true, // a missing file is reported below, by the read
            };
        if !inside {
            return Err(err(format!(
                "URI '{uri}' points outside the input's directory; refused (pass --allow-outside to read it)"
            )));
        }
    }
    Ok(resolved)
}

/// Read a `.gltf` or `.glb` file and every buffer it references.
///
/// The container is recognised by its first bytes, not by the extension.
/// Each buffer is checked to hold at least its declared `byteLength`.
pub fn read_file(file: &Path, options: &ReadOptions) -> Result<RawFile> {
    let data = std::fs::read(file).map_err(|source| Error::Read {
        file: file.to_path_buf(),
        source,
    })?;
    let (container, json_text, bin) = if data.starts_with(GLB_MAGIC) {
        let parts = parse_glb(file, &data)?;
        (
            Container::Glb,
            parts.json.to_vec(),
            parts.bin.map(<[u8]>::to_vec),
        )
    } else {
        (Container::Json, data, None)
    };
    let json: serde_json::Value = serde_json::from_slice(&json_text).map_err(|e| Error::Json {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    let mut buffers = Vec::new();
    let mut buffer_sources = Vec::new();
    let list = match json.get("buffers") {
        None => &[][..],
        Some(serde_json::Value::Array(list)) => &list[..],
        Some(_) => {
            return Err(Error::Json {
                file: file.to_path_buf(),
                message: "'buffers' is not an array".into(),
            })
        }
    };
    let mut bin = bin;
    for (index, buffer) in list.iter().enumerate() {
        let path = format!("buffers[{index}]");
        let err = |message: String| Error::Buffer {
            file: file.to_path_buf(),
            path: path.clone(),
            message,
        };
        let declared = buffer
            .get("byteLength")
            .and_then(serde_json::Value::as_u64)
            .ok_or_else(|| err("missing or invalid byteLength".into()))?;
        let (bytes, source) = match buffer.get("uri").and_then(serde_json::Value::as_str) {
            None if index == 0 && container == Container::Glb => {
                let bytes = bin
                    .take()
                    .ok_or_else(|| err("GLB has no BIN chunk for buffer 0".into()))?;
                (bytes, BufferSource::GlbBin)
            }
            None => return Err(err("buffer has no uri".into())),
            Some(uri) if uri.starts_with("data:") => {
                (decode_data_uri(uri).map_err(err)?, BufferSource::DataUri)
            }
            Some(uri) => {
                let resolved = resolve_uri(file, &path, uri, options)?;
                let bytes = std::fs::read(&resolved)
                    .map_err(|e| err(format!("cannot read '{}': {e}", resolved.display())))?;
                (bytes, BufferSource::External(resolved))
            }
        };
        if (bytes.len() as u64) < declared {
            return Err(err(format!(
                "declares byteLength {declared} but only {} bytes are present",
                bytes.len()
            )));
        }
        buffers.push(bytes);
        buffer_sources.push(source);
    }
    Ok(RawFile {
        container,
        json,
        json_text,
        buffers,
        buffer_sources,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_paths_are_detected() {
        assert!(stays_inside(Path::new("a/b.bin")));
        assert!(stays_inside(Path::new("a/../b.bin")));
        assert!(!stays_inside(Path::new("../b.bin")));
        assert!(!stays_inside(Path::new("a/../../b.bin")));
        assert!(!stays_inside(Path::new("/etc/passwd")));
    }

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("bad%2"), None);
    }

    #[test]
    fn glb_length_larger_than_file_is_refused() {
        let mut data = b"glTF".to_vec();
        data.extend(2u32.to_le_bytes());
        data.extend(u32::MAX.to_le_bytes());
        let err = parse_glb(Path::new("x.glb"), &data).err().unwrap();
        assert!(err.to_string().contains("truncated"), "{err}");
    }
}
