//! Reading and writing the OpenEXR images that `compare` works on.
//!
//! Layers follow OpenEXR's naming convention: the channels of layer `face`
//! are `face.R`, `face.G`, `face.B` (one part), or `R`, `G`, `B` in a part
//! named `face`. The default layer's channels have no prefix.

use std::collections::BTreeMap;
use std::path::Path;

use exr::prelude::*;

use crate::error::{Error, Result};

/// An RGB image, row-major from the top, scene-linear floats.
#[derive(Clone, Debug, PartialEq)]
pub struct Rgb {
    pub width: usize,
    pub height: usize,
    /// `width × height` pixels of [R, G, B].
    pub pixels: Vec<[f32; 3]>,
}

impl Rgb {
    pub fn new(width: usize, height: usize) -> Self {
        Rgb {
            width,
            height,
            pixels: vec![[0.0; 3]; width * height],
        }
    }
}

/// Every channel of a file, by full name (`layer.channel`), as f32.
pub struct Channels {
    pub width: usize,
    pub height: usize,
    pub by_name: BTreeMap<String, Vec<f32>>,
    /// The sample type of each channel as stored ("f16", "f32", "u32").
    pub types: BTreeMap<String, &'static str>,
}

impl Channels {
    /// The names of the layers that have R, G and B ("" for the default).
    pub fn rgb_layers(&self) -> Vec<String> {
        let mut layers: Vec<String> = self
            .by_name
            .keys()
            .filter_map(|n| n.strip_suffix('R'))
            .map(|prefix| prefix.trim_end_matches('.').to_string())
            .filter(|layer| {
                let p = if layer.is_empty() {
                    String::new()
                } else {
                    format!("{layer}.")
                };
                ["G", "B"]
                    .iter()
                    .all(|c| self.by_name.contains_key(&format!("{p}{c}")))
            })
            .collect();
        layers.sort();
        layers
    }

    /// The R, G and B of `layer` ("" for the default layer).
    pub fn rgb(&self, file: &Path, layer: &str) -> Result<Rgb> {
        let prefix = if layer.is_empty() {
            String::new()
        } else {
            format!("{layer}.")
        };
        let get = |c: &str| {
            self.by_name
                .get(&format!("{prefix}{c}"))
                .ok_or_else(|| Error::Invalid {
                    file: file.to_path_buf(),
                    path: format!("channel {prefix}{c}"),
                    message: format!(
                        "not found; the file has layers with R, G, B: [{}]",
                        self.rgb_layers()
                            .iter()
                            .map(|l| if l.is_empty() {
                                "(default)".to_string()
                            } else {
                                l.clone()
                            })
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                })
        };
        let (r, g, b) = (get("R")?, get("G")?, get("B")?);
        let pixels = (0..self.width * self.height)
            .map(|i| [r[i], g[i], b[i]])
            .collect();
        Ok(Rgb {
            width: self.width,
            height: self.height,
            pixels,
        })
    }

    /// One channel by full name, if present.
    pub fn channel(&self, name: &str) -> Option<&Vec<f32>> {
        self.by_name.get(name)
    }
}

/// Read every channel of every part of an EXR file.
pub fn read_channels(file: &Path) -> Result<Channels> {
    let bad = |message: String| Error::Invalid {
        file: file.to_path_buf(),
        path: "EXR".into(),
        message,
    };
    if !file.exists() {
        return Err(Error::Read {
            file: file.to_path_buf(),
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        });
    }
    let image = read_all_flat_layers_from_file(file).map_err(|e| bad(e.to_string()))?;
    let mut by_name = BTreeMap::new();
    let mut types = BTreeMap::new();
    let mut size: Option<(usize, usize)> = None;
    for layer in &image.layer_data {
        let (w, h) = (layer.size.width(), layer.size.height());
        match size {
            None => size = Some((w, h)),
            Some(s) if s != (w, h) => {
                return Err(bad(format!("parts differ in size: {s:?} and {:?}", (w, h))))
            }
            _ => {}
        }
        let part = layer.attributes.layer_name.as_ref().map(|n| n.to_string());
        for channel in &layer.channel_data.list {
            let mut name = channel.name.to_string();
            if let Some(part) = &part {
                if !name.contains('.') {
                    name = format!("{part}.{name}");
                }
            }
            let (values, kind): (Vec<f32>, &'static str) = match &channel.sample_data {
                FlatSamples::F16(v) => (v.iter().map(|x| x.to_f32()).collect(), "f16"),
                FlatSamples::F32(v) => (v.clone(), "f32"),
                FlatSamples::U32(v) => (v.iter().map(|&x| x as f32).collect(), "u32"),
            };
            types.insert(name.clone(), kind);
            by_name.insert(name, values);
        }
    }
    let (width, height) = size.ok_or_else(|| bad("no image data".into()))?;
    Ok(Channels {
        width,
        height,
        by_name,
        types,
    })
}

/// Write named RGB layers (and optional extra single channels) as one
/// ZIP-compressed, f32, single-part EXR with `layer.R/G/B` channels.
pub fn write_layers(file: &Path, layers: &[(&str, &Rgb)], extra: &[(&str, &[f32])]) -> Result<()> {
    let Some((_, first)) = layers.first() else {
        return Err(Error::Options("no layers to write".into()));
    };
    let (w, h) = (first.width, first.height);
    let mut list = Vec::new();
    for (name, img) in layers {
        for (c, suffix) in ["R", "G", "B"].iter().enumerate() {
            let data: Vec<f32> = img.pixels.iter().map(|p| p[c]).collect();
            let full = if name.is_empty() {
                suffix.to_string()
            } else {
                format!("{name}.{suffix}")
            };
            list.push(AnyChannel::new(full.as_str(), FlatSamples::F32(data)));
        }
    }
    for (name, data) in extra {
        list.push(AnyChannel::new(*name, FlatSamples::F32(data.to_vec())));
    }
    let layer = Layer::new(
        (w, h),
        LayerAttributes::default(),
        Encoding {
            compression: Compression::ZIP16,
            ..Encoding::default()
        },
        AnyChannels::sort(list.into()),
    );
    let tmp = file.with_extension("exr.tmp");
    Image::from_layer(layer)
        .write()
        .to_file(&tmp)
        .map_err(|e| Error::Write {
            file: file.to_path_buf(),
            source: std::io::Error::other(e.to_string()),
        })?;
    std::fs::rename(&tmp, file).map_err(|source| Error::Write {
        file: file.to_path_buf(),
        source,
    })
}
