//! Decoding accessors into plain arrays (glTF 2.0 spec, section 3.6
//! "Binary Data Storage"), including sparse accessors (3.6.2.3) and the
//! integer and normalized component types of KHR_mesh_quantization.
//!
//! Every offset and length is checked before it is used, so a malformed file
//! gives an error that names the accessor, never a panic or a huge allocation.

use gltf::json::accessor::{ComponentType, Type};
use gltf::json::validation::Checked;

use super::Document;
use crate::error::Result;

/// Largest element count accepted for an accessor with no buffer view (its
/// values are all zero apart from sparse substitutions, so nothing in the
/// file bounds it). 2^26 elements is far beyond any real mesh primitive.
const MAX_VIEWLESS_COUNT: u64 = 1 << 26;

fn component_size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

fn components(t: Type) -> usize {
    match t {
        Type::Scalar => 1,
        Type::Vec2 => 2,
        Type::Vec3 => 3,
        Type::Vec4 | Type::Mat2 => 4,
        Type::Mat3 => 9,
        Type::Mat4 => 16,
    }
}

/// Read one component at `at` as f32, applying the normalization rules of
/// the spec (3.11 "Animations" table / KHR_mesh_quantization): signed values
/// map to max(c / 127, -1), unsigned to c / 255, and so on.
fn read_component(bytes: &[u8], at: usize, c: ComponentType, normalized: bool) -> f32 {
    let b = |n: usize| -> [u8; 4] {
        let mut out = [0u8; 4];
        out[..n].copy_from_slice(&bytes[at..at + n]);
        out
    };
    match c {
        ComponentType::F32 => f32::from_le_bytes(b(4)),
        ComponentType::U32 => u32::from_le_bytes(b(4)) as f32,
        ComponentType::I8 => {
            let v = bytes[at] as i8 as f32;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U8 => {
            let v = bytes[at] as f32;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        ComponentType::I16 => {
            let v = i16::from_le_bytes([bytes[at], bytes[at + 1]]) as f32;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U16 => {
            let v = u16::from_le_bytes([bytes[at], bytes[at + 1]]) as f32;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
    }
}

/// Read one unsigned integer component (indices). Callers have checked that
/// the type is one of the unsigned ones and that the bytes are present.
fn read_uint(bytes: &[u8], at: usize, c: ComponentType) -> u32 {
    match c {
        ComponentType::U8 => bytes[at] as u32,
        ComponentType::U16 => u16::from_le_bytes([bytes[at], bytes[at + 1]]) as u32,
        _ => u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]),
    }
}

/// Decoded accessor data: `count × width` values, row-major.
pub struct Decoded<T> {
    pub values: Vec<T>,
    pub width: usize,
    pub count: usize,
}

/// The byte window of a buffer view, checked against its buffer.
fn view_bytes<'d>(
    doc: &'d Document,
    view_index: usize,
    json_path: &str,
) -> Result<(&'d [u8], Option<usize>)> {
    let err = |message: String| doc.invalid(json_path, message);
    let view = doc
        .root
        .buffer_views
        .get(view_index)
        .ok_or_else(|| err(format!("bufferView {view_index} does not exist")))?;
    let buffer_index = view.buffer.value();
    let buffer = doc.buffers.get(buffer_index).ok_or_else(|| {
        err(format!(
            "bufferViews[{view_index}] names buffer {buffer_index}, which does not exist"
        ))
    })?;
    let declared = doc.root.buffers[buffer_index].byte_length.0 as usize;
    let offset = view.byte_offset.map_or(0, |o| o.0 as usize);
    let length = view.byte_length.0 as usize;
    let end = offset
        .checked_add(length)
        .filter(|&e| e <= declared.min(buffer.len()))
        .ok_or_else(|| {
            err(format!(
                "bufferViews[{view_index}] spans bytes {offset}..{} but buffer {buffer_index} has {declared}",
                offset as u128 + length as u128
            ))
        })?;
    let stride = view.byte_stride.map(|s| s.0);
    Ok((&buffer[offset..end], stride))
}

/// Decode accessor `index` with `read` turning one component into `T`.
fn decode<T: Copy + Default>(
    doc: &Document,
    index: usize,
    json_path: &str,
    read: impl Fn(&[u8], usize, ComponentType, bool) -> T,
) -> Result<Decoded<T>> {
    let here = format!("{json_path} (accessors[{index}])");
    let err = |message: String| doc.invalid(&here, message);
    let accessor = doc
        .root
        .accessors
        .get(index)
        .ok_or_else(|| doc.invalid(json_path, format!("accessor {index} does not exist")))?;
    let Checked::Valid(component) = accessor.component_type else {
        return Err(err("invalid componentType".into()));
    };
    let component = component.0;
    let Checked::Valid(kind) = accessor.type_ else {
        return Err(err("invalid type".into()));
    };
    let width = components(kind);
    let csize = component_size(component);
    let elem = width * csize;
    let count = accessor.count.0;
    let normalized = accessor.normalized;

    let mut values: Vec<T>;
    match accessor.buffer_view {
        Some(view) => {
            let (bytes, stride) = view_bytes(doc, view.value(), &here)?;
            let stride = stride.unwrap_or(elem);
            if stride < elem {
                return Err(err(format!(
                    "byteStride {stride} is smaller than the element size {elem}"
                )));
            }
            let offset = accessor.byte_offset.map_or(0, |o| o.0 as usize);
            if offset % csize != 0 {
                return Err(err(format!(
                    "byteOffset {offset} is not a multiple of the component size {csize}"
                )));
            }
            // Last byte needed: offset + stride·(count − 1) + elem. Checked in
            // u128 so a huge count cannot overflow; nothing is allocated yet.
            let needed = if count == 0 {
                0
            } else {
                offset as u128 + stride as u128 * (count as u128 - 1) + elem as u128
            };
            if needed > bytes.len() as u128 {
                return Err(err(format!(
                    "{count} elements need {needed} bytes but its buffer view has {}",
                    bytes.len()
                )));
            }
            let count = count as usize;
            values = Vec::with_capacity(count * width);
            if stride == elem {
                // Tightly packed: one pass over the components.
                let packed = &bytes[offset..offset + count * elem];
                values.extend(
                    packed
                        .chunks_exact(csize)
                        .map(|c| read(c, 0, component, normalized)),
                );
            } else {
                for i in 0..count {
                    let base = offset + i * stride;
                    for c in 0..width {
                        values.push(read(bytes, base + c * csize, component, normalized));
                    }
                }
            }
        }
        None => {
            if count > MAX_VIEWLESS_COUNT {
                return Err(err(format!("{count} elements without a buffer view is more than the limit {MAX_VIEWLESS_COUNT}")));
            }
            values = vec![T::default(); count as usize * width];
        }
    }

    if let Some(sparse) = &accessor.sparse {
        let n = sparse.count.0;
        if n > count {
            return Err(err(format!(
                "sparse count {n} exceeds the accessor's count {count}"
            )));
        }
        let n = n as usize;
        let Checked::Valid(index_type) = sparse.indices.component_type else {
            return Err(err("sparse indices have an invalid componentType".into()));
        };
        let isize_ = component_size(index_type.0);
        // The bytes of the sparse indices and values, checked to be there.
        let window = |view: usize, offset: usize, needed: usize, what: &str| -> Result<&[u8]> {
            let (bytes, _) = view_bytes(doc, view, &format!("{here}.sparse.{what}"))?;
            if offset as u128 + needed as u128 > bytes.len() as u128 {
                return Err(err(format!(
                    "sparse {what} need {needed} bytes past offset {offset} but the view has {}",
                    bytes.len()
                )));
            }
            Ok(bytes)
        };
        let ioffset = sparse.indices.byte_offset.0 as usize;
        let ibytes = window(
            sparse.indices.buffer_view.value(),
            ioffset,
            n * isize_,
            "indices",
        )?;
        let voffset = sparse.values.byte_offset.0 as usize;
        let vbytes = window(
            sparse.values.buffer_view.value(),
            voffset,
            n * elem,
            "values",
        )?;
        let mut previous: Option<u64> = None;
        for s in 0..n {
            let target = read_uint(ibytes, ioffset + s * isize_, index_type.0) as u64;
            if target >= count || previous.is_some_and(|p| target <= p) {
                return Err(err(format!(
                    "sparse index {target} at position {s} is out of range or not strictly increasing"
                )));
            }
            previous = Some(target);
            for c in 0..width {
                values[target as usize * width + c] = read(
                    vbytes,
                    voffset + s * elem + c * csize,
                    component,
                    normalized,
                );
            }
        }
    }
    Ok(Decoded {
        values,
        width,
        count: count as usize,
    })
}

/// Decode a float attribute (positions, normals) of `width` components.
/// Integer types are converted as KHR_mesh_quantization allows, normalized or
/// not. Refuses NaN or infinite values, naming the element.
pub fn read_floats(
    doc: &Document,
    index: usize,
    json_path: &str,
    width: usize,
) -> Result<Decoded<f32>> {
    let decoded = decode(doc, index, json_path, read_component)?;
    let here = format!("{json_path} (accessors[{index}])");
    if decoded.width != width {
        return Err(doc.invalid(
            &here,
            format!(
                "expected {width} components per element, found {}",
                decoded.width
            ),
        ));
    }
    if let Some(bad) = decoded.values.iter().position(|v| !v.is_finite()) {
        return Err(doc.invalid(
            &here,
            format!("element {} has a NaN or infinite component", bad / width),
        ));
    }
    Ok(decoded)
}

/// Decode a colour attribute (COLOR_n): RGB or RGBA, of floats or of
/// normalized unsigned bytes or shorts. Returns the RGB of each element
/// (alpha is dropped: edgeflux renders materials opaque). Refuses another
/// width or a NaN or infinite value, naming the element.
pub fn read_colours(doc: &Document, index: usize, json_path: &str) -> Result<Vec<[f32; 3]>> {
    let decoded = decode(doc, index, json_path, read_component)?;
    let here = format!("{json_path} (accessors[{index}])");
    let width = decoded.width;
    if width != 3 && width != 4 {
        return Err(doc.invalid(
            &here,
            format!("expected 3 or 4 components per colour (VEC3 or VEC4), found {width}"),
        ));
    }
    if let Some(bad) = decoded.values.iter().position(|v| !v.is_finite()) {
        return Err(doc.invalid(
            &here,
            format!("element {} has a NaN or infinite component", bad / width),
        ));
    }
    Ok(decoded
        .values
        .chunks_exact(width)
        .map(|c| [c[0], c[1], c[2]])
        .collect())
}

/// Decode an unsigned-integer accessor of `width` components (any unsigned
/// component type).
pub fn read_uints(
    doc: &Document,
    index: usize,
    json_path: &str,
    width: usize,
) -> Result<Decoded<u32>> {
    let here = format!("{json_path} (accessors[{index}])");
    if !is_unsigned(doc, index) {
        return Err(doc.invalid(&here, "expected unsigned integer components".into()));
    }
    let decoded = decode(doc, index, json_path, |bytes, at, c, _| {
        read_uint(bytes, at, c)
    })?;
    if decoded.width != width {
        return Err(doc.invalid(
            &here,
            format!(
                "expected {width} components per element, found {}",
                decoded.width
            ),
        ));
    }
    Ok(decoded)
}

/// Decode an index accessor (unsigned byte, short or int scalars).
pub fn read_indices(doc: &Document, index: usize, json_path: &str) -> Result<Vec<u32>> {
    let here = format!("{json_path} (accessors[{index}])");
    let scalar = doc
        .root
        .accessors
        .get(index)
        .is_none_or(|a| a.type_ == Checked::Valid(Type::Scalar));
    if !is_unsigned(doc, index) || !scalar {
        return Err(doc.invalid(
            &here,
            "indices must be unsigned byte, short or int scalars".into(),
        ));
    }
    let decoded = decode(doc, index, json_path, |bytes, at, c, _| {
        read_uint(bytes, at, c)
    })?;
    Ok(decoded.values)
}

/// True when accessor `index` has unsigned integer components (or does
/// not exist: [`decode`] reports that, naming the place).
fn is_unsigned(doc: &Document, index: usize) -> bool {
    doc.root.accessors.get(index).is_none_or(|a| {
        matches!(
            a.component_type,
            Checked::Valid(gltf::json::accessor::GenericComponentType(
                ComponentType::U8 | ComponentType::U16 | ComponentType::U32
            ))
        )
    })
}
