//! Writing a render: the multi-layer OpenEXR (layers `face`, `edge` with
//! A, `composite` with A, and optionally `depth.Z`, `normal.X/Y/Z`,
//! `faceid`, `edgeid`), and sRGB PNG previews with a contact sheet.
//! Every file is written to a temporary name beside its target and renamed
//! into place, so a failed write leaves nothing behind.

use std::path::{Path, PathBuf};

use exr::prelude::*;

use crate::error::{Error, Result};

/// One image plane to write.
pub struct Plane<'a> {
    pub name: String,
    pub data: PlaneData<'a>,
}

/// Plane samples: scene-linear floats (written as f32 or f16) or ids.
pub enum PlaneData<'a> {
    Float(Vec<f32>),
    Id(&'a [u32]),
}

fn temp_path(file: &Path) -> PathBuf {
    let name = file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    file.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

fn write_error(file: &Path, e: impl std::fmt::Display) -> Error {
    Error::Write {
        file: file.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// Write `planes` as one ZIP-compressed single-part EXR (float planes as
/// f16 when `half`), atomically.
pub fn write_exr(
    file: &Path,
    width: usize,
    height: usize,
    planes: Vec<Plane>,
    half: bool,
) -> Result<()> {
    let mut list = Vec::new();
    for p in planes {
        let samples = match p.data {
            PlaneData::Float(v) if half => {
                FlatSamples::F16(v.iter().map(|&x| f16::from_f32(x)).collect())
            }
            PlaneData::Float(v) => FlatSamples::F32(v),
            PlaneData::Id(v) => FlatSamples::U32(v.to_vec()),
        };
        list.push(AnyChannel::new(p.name.as_str(), samples));
    }
    let layer = Layer::new(
        (width, height),
        LayerAttributes::default(),
        Encoding {
            compression: Compression::ZIP16,
            // Blocks compressed in parallel, but written in row order: the
            // same render makes the same file, byte for byte (unordered,
            // the order blocks finished in varied from run to run).
            line_order: LineOrder::Increasing,
            ..Encoding::default()
        },
        AnyChannels::sort(list.into()),
    );
    let tmp = temp_path(file);
    let result = Image::from_layer(layer).write().to_file(&tmp);
    finish_atomic(file, &tmp, result)
}

/// Rename the finished temporary `tmp` onto `file`, or remove it when
/// writing it failed.
fn finish_atomic<E: std::fmt::Display>(
    file: &Path,
    tmp: &Path,
    written: std::result::Result<(), E>,
) -> Result<()> {
    if let Err(e) = written {
        let _ = std::fs::remove_file(tmp);
        return Err(write_error(file, e));
    }
    std::fs::rename(tmp, file).map_err(|source| {
        let _ = std::fs::remove_file(tmp);
        Error::Write {
            file: file.to_path_buf(),
            source,
        }
    })
}

/// The sRGB transfer function of a linear value in [0, 1].
fn srgb(v: f64) -> f64 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// An 8-bit sRGB preview of linear RGB pixels, scaled by 2^`exposure`.
pub fn preview(width: usize, height: usize, rgb: &[[f32; 3]], exposure: f64) -> image::RgbImage {
    let gain = 2f64.powf(exposure);
    let mut img = image::RgbImage::new(width as u32, height as u32);
    for (i, p) in img.pixels_mut().enumerate() {
        let c = rgb[i];
        *p = image::Rgb(c.map(|v| (srgb((v as f64 * gain).clamp(0.0, 1.0)) * 255.0).round() as u8));
    }
    img
}

/// Save a PNG atomically.
pub fn save_png(file: &Path, img: &image::RgbImage) -> Result<()> {
    let tmp = temp_path(file);
    let result = img.save_with_format(&tmp, image::ImageFormat::Png);
    finish_atomic(file, &tmp, result)
}

/// Images side by side on a dark grey ground, 8 pixels apart.
pub fn contact_sheet(images: &[&image::RgbImage]) -> image::RgbImage {
    let gap = 8u32;
    let w: u32 = images.iter().map(|i| i.width()).sum::<u32>() + gap * (images.len() as u32 + 1);
    let h = images.iter().map(|i| i.height()).max().unwrap_or(0) + 2 * gap;
    let mut sheet = image::RgbImage::from_pixel(w, h, image::Rgb([40, 40, 40]));
    let mut x = gap;
    for img in images {
        image::imageops::replace(&mut sheet, *img, x as i64, gap as i64);
        x += img.width() + gap;
    }
    sheet
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same planes make the same file every time, on several threads:
    /// the blocks are written in row order, as the header says.
    #[test]
    fn the_same_planes_write_the_same_bytes() {
        let (w, h) = (512, 256);
        let ids: Vec<u32> = (0..w * h)
            .map(|i| (i as u32).wrapping_mul(2654435761) >> 20)
            .collect();
        let planes = || {
            let wave = |k: f32| {
                (0..w * h)
                    .map(|i| ((i % w) as f32 * 0.05 * k).sin() * (i / w) as f32)
                    .collect()
            };
            vec![
                Plane {
                    name: "face.R".into(),
                    data: PlaneData::Float(wave(1.0)),
                },
                Plane {
                    name: "edge.G".into(),
                    data: PlaneData::Float(wave(3.0)),
                },
                Plane {
                    name: "faceid".into(),
                    data: PlaneData::Id(&ids),
                },
            ]
        };
        let dir = tempfile::tempdir().unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let files: Vec<Vec<u8>> = (0..3)
            .map(|k| {
                let file = dir.path().join(format!("{k}.exr"));
                pool.install(|| write_exr(&file, w, h, planes(), false))
                    .unwrap();
                std::fs::read(&file).unwrap()
            })
            .collect();
        let meta = exr::meta::MetaData::read_from_file(dir.path().join("0.exr"), false).unwrap();
        assert_eq!(meta.headers[0].line_order, LineOrder::Increasing);
        assert!(files.iter().all(|f| f == &files[0]), "the files differ");
    }
}
