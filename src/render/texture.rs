//! Material textures: glTF's `baseColorTexture` and
//! `metallicRoughnessTexture`, sampled as Cycles samples the Image Texture
//! nodes that Blender's glTF importer builds for them
//! (`io_scene_gltf2/blender/imp/texture.py` and `pbrMetallicRoughness.py`).
//!
//! - **Lookup.** The importer's UV map is (u, 1 − v) and Blender's images
//!   start at the bottom row, so a texel row counts from the image's top at
//!   glTF's v = 0. Cycles reads at x = u·W − ½, y = v·H − ½: `Linear`
//!   blends the four texels around (x, y) bilinearly, `Closest` takes the
//!   texel under (u·W, v·H) (`kernel/device/cpu/image.h`).
//! - **Filters.** Closest when the sampler's filters are both NEAREST (or
//!   the only one given is), else Linear; mipmaps are ignored, as the
//!   importer ignores them (`set_filtering`).
//! - **Wrapping.** Equal wrap modes become the node's extension: REPEAT
//!   wraps the texel indices, CLAMP_TO_EDGE (`EXTEND`) clamps them,
//!   MIRRORED_REPEAT mirrors them. Unequal ones become `EXTEND` with the
//!   coordinate itself wrapped first by Math nodes: WRAP(u, 0, 1) for
//!   REPEAT, PINGPONG(u, 1) for MIRRORED_REPEAT, nothing for CLAMP.
//! - **Colour.** An 8-bit base colour image is stored as its sRGB bytes and
//!   decoded after the interpolation (`NODE_IMAGE_COMPRESS_AS_SRGB` in
//!   `svm_image_texture_read`); a 16-bit image is loaded as floats and
//!   decoded to linear first, so it interpolates linear values. The
//!   metallic-roughness image is non-colour data: blue is metallic, green
//!   roughness, each times its factor.

use std::path::Path;

use base64::Engine as _;
use serde_json::Value;

use crate::load::{resolve_uri, Document, ReadOptions};

/// How a texture coordinate outside [0, 1] and the texels at the image's
/// border are read, per axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    Clamp,
    Mirror,
}

impl Wrap {
    fn from_gl(code: Option<u64>) -> Wrap {
        match code {
            Some(33071) => Wrap::Clamp,
            Some(33648) => Wrap::Mirror,
            _ => Wrap::Repeat,
        }
    }
}

/// Which texels a lookup blends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    /// Bilinear over the four nearest texel centres (Cycles' `Linear`).
    Linear,
    /// The texel under the point (Cycles' `Closest`).
    Closest,
}

/// One decoded image with its sampler.
#[derive(Clone, Debug)]
pub struct Texture {
    width: usize,
    height: usize,
    /// RGBA in [0, 1], row 0 at the image's top.
    texels: Vec<[f32; 4]>,
    /// Decode sRGB after interpolating (an 8-bit colour image).
    srgb_after: bool,
    filter: Filter,
    /// The node's extension, per axis (equal unless the sampler's differ,
    /// when both are [`Wrap::Clamp`] after `pre_wrap`).
    extension: [Wrap; 2],
    /// The Math node that wraps the coordinate first, per axis.
    pre_wrap: [Option<Wrap>; 2],
}

/// A material's use of a texture: which one and which TEXCOORD set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    pub texture: usize,
    pub texcoord: usize,
    /// KHR_texture_transform, if given.
    pub transform: Option<UvTransform>,
}

/// KHR_texture_transform's offset, rotation and scale, as Blender's
/// importer turns them into a Mapping node in its UV space
/// (`texture_transform_gltf_to_blender`). Carried back to glTF's UV space
/// (v down), that node maps (u, v) to
///   u' = o_u + s_u cos θ u + s_v sin θ v,
///   v' = o_v − s_u sin θ u + s_v cos θ v.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    pub offset: [f64; 2],
    pub rotation: f64,
    pub scale: [f64; 2],
}

impl UvTransform {
    pub fn apply(&self, uv: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.rotation.sin_cos();
        let (x, y) = (self.scale[0] * uv[0], self.scale[1] * uv[1]);
        [
            self.offset[0] + c * x + s * y,
            self.offset[1] - s * x + c * y,
        ]
    }

    /// Read from the extension's JSON; `None` (with a reason) when a value
    /// is not a finite number or pair.
    fn from_json(v: &Value) -> std::result::Result<UvTransform, String> {
        let pair = |key: &str, default: [f64; 2]| -> std::result::Result<[f64; 2], String> {
            match v.get(key) {
                None => Ok(default),
                Some(p) => match p
                    .as_array()
                    .map(|a| a.iter().map(Value::as_f64).collect::<Vec<_>>())
                {
                    Some(a) if a.len() == 2 && a.iter().all(|x| x.is_some_and(f64::is_finite)) => {
                        Ok([a[0].unwrap_or(0.0), a[1].unwrap_or(0.0)])
                    }
                    _ => Err(format!("{key} is not two finite numbers")),
                },
            }
        };
        let rotation = match v.get("rotation") {
            None => 0.0,
            Some(r) => r
                .as_f64()
                .filter(|r| r.is_finite())
                .ok_or("rotation is not a finite number")?,
        };
        Ok(UvTransform {
            offset: pair("offset", [0.0, 0.0])?,
            rotation,
            scale: pair("scale", [1.0, 1.0])?,
        })
    }
}

/// The textures of one material.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MaterialTextures {
    pub base_color: Option<TextureRef>,
    pub metallic_roughness: Option<TextureRef>,
    /// `emissiveTexture`, an sRGB colour times the emission (the factor
    /// times KHR_materials_emissive_strength), as the importer multiplies
    /// them into the Principled BSDF's Emission Color.
    pub emissive: Option<TextureRef>,
    /// The base colour is also multiplied by the triangles' vertex colours
    /// (COLOR_0), as in the material Blender's importer makes for a
    /// primitive that has them ([`Scene::colours`](super::scene::Scene::colours)).
    pub vertex_colours: bool,
}

impl MaterialTextures {
    /// Whether the material varies over a surface: it has a texture or
    /// reads vertex colours, and is read point by point
    /// ([`Scene::material_at`](super::scene::Scene::material_at)).
    pub fn any(&self) -> bool {
        self.slots().any(|t| t.is_some()) || self.vertex_colours
    }

    /// The texture slots, read or not.
    pub fn slots(&self) -> impl Iterator<Item = Option<TextureRef>> {
        [self.base_color, self.metallic_roughness, self.emissive].into_iter()
    }

    /// TEXCOORD sets read by these textures.
    pub fn sets(&self) -> impl Iterator<Item = usize> {
        self.slots().flatten().map(|t| t.texcoord)
    }
}

/// A linear vertex colour as Blender's glTF importer stores it and Cycles
/// reads it back: the importer makes a `BYTE_COLOR` attribute, whose
/// setter encodes each channel to sRGB with Blender's `linearrgb_to_srgb`
/// and rounds it to a byte (`unit_float_to_uchar_clamp`); Cycles decodes
/// each corner's bytes with `color_srgb_to_linear` before interpolating
/// them (`triangle_attribute_float4`, `ATTR_ELEMENT_CORNER_BYTE`).
/// Measured in bpy 4.5: 0.5 is stored as 188 and read as 0.502886.
pub fn vertex_colour_as_stored(linear: f64) -> f64 {
    let srgb = if linear < 0.003_130_8 {
        linear.max(0.0) * 12.92
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    };
    let byte = if srgb <= 0.0 {
        0.0
    } else if srgb > 1.0 - 0.5 / 255.0 {
        255.0
    } else {
        (255.0 * srgb + 0.5).floor()
    };
    srgb_to_linear(byte / 255.0)
}

/// Cycles' `color_srgb_to_linear` (`util/color.h`).
pub fn srgb_to_linear(c: f64) -> f64 {
    if c < 0.04045 {
        if c < 0.0 {
            0.0
        } else {
            c / 12.92
        }
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Texel index `i` of an axis of `n` texels under a node extension.
fn texel_index(i: i64, n: usize, wrap: Wrap) -> usize {
    let n = n as i64;
    match wrap {
        Wrap::Repeat => i.rem_euclid(n) as usize,
        Wrap::Clamp => i.clamp(0, n - 1) as usize,
        // Cycles' wrap_mirror: |i + (i < 0)| mod 2n, folded.
        Wrap::Mirror => {
            let m = (i + (i < 0) as i64).abs() % (2 * n);
            (if m >= n { 2 * n - m - 1 } else { m }) as usize
        }
    }
}

/// The Math node the importer puts before the lookup when the wrap modes
/// differ: WRAP(x, 0, 1) or PINGPONG(x, 1).
fn pre_wrap(x: f64, wrap: Option<Wrap>) -> f64 {
    match wrap {
        Some(Wrap::Repeat) => x - x.floor(),
        Some(Wrap::Mirror) => {
            // Blender's pingpong(a, 1): |fract((a − 1) / 2) · 2 − 1|.
            let t = (x - 1.0) / 2.0;
            ((t - t.floor()) * 2.0 - 1.0).abs()
        }
        _ => x,
    }
}

impl Texture {
    /// A texture of `width` × `height` texels (row 0 at the top), for tests
    /// and for the decoder below.
    pub fn new(
        width: usize,
        height: usize,
        texels: Vec<[f32; 4]>,
        srgb_after: bool,
        filter: Filter,
        wrap: [Wrap; 2],
    ) -> Texture {
        assert_eq!(texels.len(), width * height);
        let (extension, pre) = if wrap[0] == wrap[1] {
            (wrap, [None, None])
        } else {
            ([Wrap::Clamp; 2], wrap.map(Some))
        };
        Texture {
            width,
            height,
            texels,
            srgb_after,
            filter,
            extension,
            pre_wrap: pre,
        }
    }

    /// Width and height in texels.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    fn texel(&self, ix: i64, iy: i64) -> [f32; 4] {
        let x = texel_index(ix, self.width, self.extension[0]);
        let y = texel_index(iy, self.height, self.extension[1]);
        self.texels[y * self.width + x]
    }

    /// The texture's value at glTF texture coordinate `uv`: RGBA, colour
    /// channels linear.
    pub fn sample(&self, uv: [f64; 2]) -> [f64; 4] {
        let u = pre_wrap(uv[0], self.pre_wrap[0]);
        let v = pre_wrap(uv[1], self.pre_wrap[1]);
        let (w, h) = (self.width as f64, self.height as f64);
        let mut out = [0.0; 4];
        match self.filter {
            Filter::Closest => {
                let t = self.texel((u * w).floor() as i64, (v * h).floor() as i64);
                for c in 0..4 {
                    out[c] = t[c] as f64;
                }
            }
            Filter::Linear => {
                let (x, y) = (u * w - 0.5, v * h - 0.5);
                let (fx, fy) = (x.floor(), y.floor());
                let (tx, ty) = (x - fx, y - fy);
                let (ix, iy) = (fx as i64, fy as i64);
                let t00 = self.texel(ix, iy);
                let t10 = self.texel(ix + 1, iy);
                let t01 = self.texel(ix, iy + 1);
                let t11 = self.texel(ix + 1, iy + 1);
                for c in 0..4 {
                    out[c] = (1.0 - ty) * ((1.0 - tx) * t00[c] as f64 + tx * t10[c] as f64)
                        + ty * ((1.0 - tx) * t01[c] as f64 + tx * t11[c] as f64);
                }
            }
        }
        if self.srgb_after {
            for c in out.iter_mut().take(3) {
                *c = srgb_to_linear(*c);
            }
        }
        out
    }
}

/// The textures a document's materials use, decoded; `None` for a texture
/// that could not be read, with a warning naming it.
pub struct Textures {
    pub textures: Vec<Option<Texture>>,
    pub materials: Vec<MaterialTextures>,
}

/// Read every texture that the materials' base colour and
/// metallic-roughness slots use. A texture that cannot be read is left
/// out with a warning (the material then renders with its factors there),
/// never an error: the geometry still renders.
pub fn load_textures(doc: &Document, warnings: &mut Vec<String>) -> Textures {
    let json = &doc.json;
    let list = |key: &str| {
        json.get(key)
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default()
    };
    let (textures, images, samplers, materials) = (
        list("textures"),
        list("images"),
        list("samplers"),
        list("materials"),
    );
    // Which textures are used, and as colour or as data.
    let mut used: Vec<Option<bool>> = vec![None; textures.len()];
    let mut refs = Vec::with_capacity(materials.len());
    for (i, m) in materials.iter().enumerate() {
        // `key` is the slot's JSON pointer within the material.
        let mut slot = |key: &str, colour: bool| -> Option<TextureRef> {
            let info = m.pointer(&format!("/{key}"))?;
            let here = format!("materials[{i}].{}", key.replace('/', "."));
            let Some(t) = info
                .get("index")
                .and_then(Value::as_u64)
                .map(|t| t as usize)
            else {
                warnings.push(format!("{here}: no texture index; ignored"));
                return None;
            };
            if t >= textures.len() {
                warnings.push(format!(
                    "{here}.index: texture {t} does not exist (the file has {}); ignored",
                    textures.len()
                ));
                return None;
            }
            let mut texcoord = info.get("texCoord").and_then(Value::as_u64).unwrap_or(0) as usize;
            let mut transform = None;
            if let Some(ext) = info.pointer("/extensions/KHR_texture_transform") {
                match UvTransform::from_json(ext) {
                    Ok(t) => transform = Some(t),
                    Err(why) => warnings.push(format!(
                        "{here}.extensions.KHR_texture_transform: {why}; the texture is read untransformed"
                    )),
                }
                // The extension's texCoord overrides the texture's, as the
                // importer reads it.
                if let Some(set) = ext.get("texCoord").and_then(Value::as_u64) {
                    texcoord = set as usize;
                }
            }
            if used[t] == Some(!colour) {
                warnings.push(format!(
                    "textures[{t}] is used both as colour and as data; read as {} (as the first use)",
                    if colour { "data" } else { "colour" }
                ));
            }
            used[t].get_or_insert(colour);
            Some(TextureRef {
                texture: t,
                texcoord,
                transform,
            })
        };
        refs.push(MaterialTextures {
            base_color: slot("pbrMetallicRoughness/baseColorTexture", true),
            metallic_roughness: slot("pbrMetallicRoughness/metallicRoughnessTexture", false),
            emissive: slot("emissiveTexture", true),
            vertex_colours: false,
        });
    }
    let mut decoded = Vec::with_capacity(textures.len());
    for (t, tex) in textures.iter().enumerate() {
        let Some(colour) = used[t] else {
            decoded.push(None);
            continue;
        };
        match decode_texture(doc, tex, &images, &samplers, colour) {
            Ok(texture) => decoded.push(Some(texture)),
            Err(message) => {
                warnings.push(format!(
                    "textures[{t}]: {message}; the materials that use it render with their factors there"
                ));
                decoded.push(None);
            }
        }
    }
    Textures {
        textures: decoded,
        materials: refs,
    }
}

fn decode_texture(
    doc: &Document,
    tex: &Value,
    images: &[Value],
    samplers: &[Value],
    colour: bool,
) -> std::result::Result<Texture, String> {
    let source = tex
        .get("source")
        .and_then(Value::as_u64)
        .ok_or("no source image (only PNG and JPEG images are read)")? as usize;
    let image = images
        .get(source)
        .ok_or_else(|| format!("source image {source} does not exist"))?;
    let bytes = image_bytes(doc, source, image)?;
    let decoded = image::load_from_memory(&bytes)
        .map_err(|e| format!("images[{source}] cannot be decoded: {e}"))?;
    let sixteen_bit = matches!(
        decoded.color(),
        image::ColorType::L16
            | image::ColorType::La16
            | image::ColorType::Rgb16
            | image::ColorType::Rgba16
            | image::ColorType::Rgb32F
            | image::ColorType::Rgba32F
    );
    let rgba = decoded.to_rgba32f();
    let (width, height) = (rgba.width() as usize, rgba.height() as usize);
    if width == 0 || height == 0 {
        return Err(format!("images[{source}] is empty"));
    }
    let mut texels: Vec<[f32; 4]> = rgba.pixels().map(|p| p.0).collect();
    // A 16-bit or float image is loaded as floats: a colour one is made
    // linear before interpolation.
    if colour && sixteen_bit {
        for t in &mut texels {
            for c in t.iter_mut().take(3) {
                *c = srgb_to_linear(*c as f64) as f32;
            }
        }
    }
    let sampler = tex
        .get("sampler")
        .and_then(Value::as_u64)
        .and_then(|s| samplers.get(s as usize));
    let code = |key: &str| sampler.and_then(|s| s.get(key)).and_then(Value::as_u64);
    // Mipmapped filters count as their base filter (the importer ignores
    // mipmaps); Closest only when the filters given are all nearest.
    let nearest = |c: Option<u64>| matches!(c, Some(9728 | 9984 | 9986));
    let (min, mag) = (code("minFilter"), code("magFilter"));
    let closest = match (min, mag) {
        (Some(_), Some(_)) => nearest(min) && nearest(mag),
        (Some(_), None) => nearest(min),
        (None, Some(_)) => nearest(mag),
        (None, None) => false,
    };
    Ok(Texture::new(
        width,
        height,
        texels,
        colour && !sixteen_bit,
        if closest {
            Filter::Closest
        } else {
            Filter::Linear
        },
        [Wrap::from_gl(code("wrapS")), Wrap::from_gl(code("wrapT"))],
    ))
}

/// The encoded bytes of `images[i]`: its buffer view, a data: URI or a
/// file beside the document.
fn image_bytes(doc: &Document, i: usize, image: &Value) -> std::result::Result<Vec<u8>, String> {
    if let Some(view) = image.get("bufferView").and_then(Value::as_u64) {
        let view = doc
            .root
            .buffer_views
            .get(view as usize)
            .ok_or_else(|| format!("images[{i}].bufferView {view} does not exist"))?;
        let buffer = doc
            .buffers
            .get(view.buffer.value())
            .ok_or_else(|| format!("images[{i}]: its buffer does not exist"))?;
        let start = view.byte_offset.map(|o| o.0 as usize).unwrap_or(0);
        let end = start.saturating_add(view.byte_length.0 as usize);
        return buffer
            .get(start..end)
            .map(<[u8]>::to_vec)
            .ok_or_else(|| format!("images[{i}]: its buffer view runs past its buffer"));
    }
    let uri = image
        .get("uri")
        .and_then(Value::as_str)
        .ok_or_else(|| format!("images[{i}] has neither a bufferView nor a uri"))?;
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, data) = rest
            .split_once(";base64,")
            .ok_or_else(|| format!("images[{i}].uri: a data: URI that is not base64"))?;
        return base64::engine::general_purpose::STANDARD
            .decode(data)
            .map_err(|e| format!("images[{i}].uri: bad base64 ({e})"));
    }
    let path = resolve_uri(
        &doc.file,
        &format!("images[{i}].uri"),
        uri,
        &ReadOptions::default(),
    )
    .map_err(|e| e.to_string())?;
    std::fs::read(&path).map_err(|e| format!("images[{i}].uri: cannot read {}: {e}", shown(&path)))
}

fn shown(path: &Path) -> String {
    path.display().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey(values: &[f32]) -> Vec<[f32; 4]> {
        values.iter().map(|&v| [v, v, v, 1.0]).collect()
    }

    #[test]
    fn linear_blends_the_four_texel_centres() {
        // 2 × 1 texels, 0 and 1: the centres at u = 1/4 and 3/4.
        let t = Texture::new(
            2,
            1,
            grey(&[0.0, 1.0]),
            false,
            Filter::Linear,
            [Wrap::Clamp; 2],
        );
        for (u, want) in [
            (0.1, 0.0),
            (0.25, 0.0),
            (0.5, 0.5),
            (0.625, 0.75),
            (0.9, 1.0),
        ] {
            assert!((t.sample([u, 0.5])[0] - want).abs() < 1e-12, "u {u}");
        }
        // Repeating, the texel past the right edge is the first one again.
        let r = Texture::new(
            2,
            1,
            grey(&[0.0, 1.0]),
            false,
            Filter::Linear,
            [Wrap::Repeat; 2],
        );
        assert!((r.sample([1.0, 0.5])[0] - 0.5).abs() < 1e-12);
        assert!((r.sample([0.1 + 3.0, 0.5])[0] - r.sample([0.1, 0.5])[0]).abs() < 1e-12);
    }

    #[test]
    fn closest_takes_the_texel_under_the_point_and_rows_start_at_the_top() {
        // 1 × 2: row 0 (top, v < 1/2) is 0.2, row 1 is 0.8.
        let t = Texture::new(
            1,
            2,
            grey(&[0.2, 0.8]),
            false,
            Filter::Closest,
            [Wrap::Repeat; 2],
        );
        assert!((t.sample([0.5, 0.1])[0] - 0.2).abs() < 1e-7);
        assert!((t.sample([0.5, 0.9])[0] - 0.8).abs() < 1e-7);
        assert!((t.sample([0.5, 1.1])[0] - 0.2).abs() < 1e-7, "repeats");
    }

    #[test]
    fn mirror_folds_texel_indices_as_cycles_does() {
        assert_eq!(
            (-4..8)
                .map(|i| texel_index(i, 3, Wrap::Mirror))
                .collect::<Vec<_>>(),
            vec![2, 2, 1, 0, 0, 1, 2, 2, 1, 0, 0, 1]
        );
        assert_eq!(texel_index(-1, 3, Wrap::Repeat), 2);
        assert_eq!(texel_index(5, 3, Wrap::Clamp), 2);
    }

    #[test]
    fn unequal_wraps_wrap_the_coordinate_then_clamp() {
        // S repeats, T clamps: the importer's WRAP node, then EXTEND.
        let t = Texture::new(
            2,
            1,
            grey(&[0.0, 1.0]),
            false,
            Filter::Linear,
            [Wrap::Repeat, Wrap::Clamp],
        );
        // u = 1.9 wraps to 0.9, which EXTEND reads without wrapping to 0.
        assert!((t.sample([1.9, 0.5])[0] - 1.0).abs() < 1e-12);
        // PINGPONG(x, 1) folds 1.25 to 0.75 and −0.25 to 0.25.
        assert!((pre_wrap(1.25, Some(Wrap::Mirror)) - 0.75).abs() < 1e-12);
        assert!((pre_wrap(-0.25, Some(Wrap::Mirror)) - 0.25).abs() < 1e-12);
    }

    /// KHR_texture_transform as Blender's importer's Mapping node applies
    /// it, carried back to glTF's UV space. Against a Cycles face render of
    /// textured_plastic with offset (0.1, 0.25), rotation 0.5 and scale
    /// (1.3, 0.7) on its base colour (128 samples), the face layer's RMSE
    /// was 0.50%; untransformed it was 55%, with the rotation's sign
    /// flipped 54%.
    #[test]
    fn texture_transform_rotates_scales_then_offsets() {
        let t = UvTransform {
            offset: [0.1, 0.25],
            rotation: std::f64::consts::FRAC_PI_2,
            scale: [2.0, 3.0],
        };
        // (1, 0) scales to (2, 0) and turns to (0, −2).
        let p = t.apply([1.0, 0.0]);
        assert!(
            (p[0] - 0.1).abs() < 1e-12 && (p[1] - (0.25 - 2.0)).abs() < 1e-12,
            "{p:?}"
        );
        // (0, 1) scales to (0, 3) and turns to (3, 0).
        let q = t.apply([0.0, 1.0]);
        assert!(
            (q[0] - 3.1).abs() < 1e-12 && (q[1] - 0.25).abs() < 1e-12,
            "{q:?}"
        );
        let json = serde_json::json!({ "rotation": "half a turn" });
        assert!(UvTransform::from_json(&json).is_err());
        let json = serde_json::json!({ "scale": [2.0] });
        assert!(UvTransform::from_json(&json).is_err());
        let plain = UvTransform::from_json(&serde_json::json!({})).unwrap();
        assert_eq!(plain.apply([0.3, 0.7]), [0.3, 0.7]);
    }

    #[test]
    fn eight_bit_colour_is_decoded_after_interpolating() {
        let t = Texture::new(
            2,
            1,
            grey(&[0.0, 1.0]),
            true,
            Filter::Linear,
            [Wrap::Clamp; 2],
        );
        let mid = t.sample([0.5, 0.5]);
        assert!((mid[0] - srgb_to_linear(0.5)).abs() < 1e-12);
        assert!((mid[3] - 1.0).abs() < 1e-12, "alpha is not decoded");
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-12);
        assert!((srgb_to_linear(0.04) - 0.04 / 12.92).abs() < 1e-15);
    }
}
