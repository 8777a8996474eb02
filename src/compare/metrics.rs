//! Image metrics, as `plugins/blender/edgeflux_blender/metrics.py` defines
//! them (a test checks that both give the same numbers):
//! - flux: the sum over pixels and channels of box-filtered radiance;
//! - relative RMSE: √(mean((a − b)²)) / mean(|b|) over the masked pixels;
//! - the same after a 3×3 box blur of both images (edge-replicated), for
//!   sub-pixel lines whose noise moves energy between neighbouring pixels;
//! - relative mean absolute error: mean(|a − b|) / mean(|b|).

use serde::Serialize;

use super::exrio::Rgb;

/// Metrics of `ours` against `reference` over a pixel mask.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Metrics {
    pub flux_ours: f64,
    pub flux_reference: f64,
    /// flux_ours / flux_reference.
    pub flux_ratio: f64,
    pub rel_rmse: f64,
    pub rel_rmse_blur3: f64,
    pub rel_mae: f64,
    /// Pixels the metrics were taken over.
    pub pixels: usize,
}

/// 3×3 box blur with edge replication.
pub fn blur3(img: &Rgb) -> Rgb {
    let (w, h) = (img.width, img.height);
    let mut out = Rgb::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let mut s = [0f32; 3];
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let yy = (y as i64 + dy).clamp(0, h as i64 - 1) as usize;
                    let xx = (x as i64 + dx).clamp(0, w as i64 - 1) as usize;
                    let p = img.pixels[yy * w + xx];
                    for c in 0..3 {
                        s[c] += p[c];
                    }
                }
            }
            out.pixels[y * w + x] = s.map(|v| v / 9.0);
        }
    }
    out
}

/// Pixels where the reference carries more than `fraction` of its peak
/// (R + G + B): the "covered" or "edge" pixels.
pub fn covered(reference: &Rgb, fraction: f64) -> Vec<bool> {
    let lum: Vec<f64> = reference
        .pixels
        .iter()
        .map(|p| (p[0] + p[1] + p[2]) as f64)
        .collect();
    let peak = lum.iter().cloned().fold(0.0, f64::max);
    lum.iter()
        .map(|&l| peak > 0.0 && l > fraction * peak)
        .collect()
}

/// Compare two images of equal size over `mask` (all pixels when `None`).
pub fn compare(ours: &Rgb, reference: &Rgb, mask: Option<&[bool]>) -> Metrics {
    let n = ours.pixels.len();
    let inside = |i: usize| mask.is_none_or(|m| m[i]);
    let (mut fo, mut fr, mut abs_ref, mut se, mut ae, mut count) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0usize);
    for i in (0..n).filter(|&i| inside(i)) {
        count += 1;
        for c in 0..3 {
            let (a, b) = (ours.pixels[i][c] as f64, reference.pixels[i][c] as f64);
            fo += a;
            fr += b;
            abs_ref += b.abs();
            se += (a - b) * (a - b);
            ae += (a - b).abs();
        }
    }
    let samples = (3 * count) as f64;
    let scale = if count > 0 { abs_ref / samples } else { 0.0 };
    let rel = |x: f64| if scale > 0.0 { x / scale } else { 0.0 };
    let (bo, br) = (blur3(ours), blur3(reference));
    let mut se_blur = 0.0;
    for i in (0..n).filter(|&i| inside(i)) {
        for c in 0..3 {
            let d = (bo.pixels[i][c] - br.pixels[i][c]) as f64;
            se_blur += d * d;
        }
    }
    Metrics {
        flux_ours: fo,
        flux_reference: fr,
        // Two black images agree: ratio 1 (an edge layer of diffuse-only
        // fillets against its reference); light against none is infinite.
        flux_ratio: if fr != 0.0 {
            fo / fr
        } else if fo == 0.0 {
            1.0
        } else {
            f64::INFINITY
        },
        rel_rmse: if count > 0 {
            rel((se / samples).sqrt())
        } else {
            0.0
        },
        rel_rmse_blur3: if count > 0 {
            rel((se_blur / samples).sqrt())
        } else {
            0.0
        },
        rel_mae: if count > 0 { rel(ae / samples) } else { 0.0 },
        pixels: count,
    }
}

/// Flux of one edge in both images, over its band of pixels.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EdgeFlux {
    /// The edge's id as the edge-id AOV gives it (annotation index + 1).
    pub id: u32,
    pub ours: f64,
    pub reference: f64,
}

/// Per-edge band flux from an edge-id image (0 = no edge, else id): each
/// edge's band is its pixels grown by one pixel (3×3, into pixels of no
/// edge), so a line that lands a pixel off in the reference is still
/// counted. Pixels outside `mask` are left out. Sorted by id.
pub fn band_flux(ours: &Rgb, reference: &Rgb, ids: &[f32], mask: Option<&[bool]>) -> Vec<EdgeFlux> {
    let (w, h) = (ours.width, ours.height);
    let id_at = |i: usize| ids[i].round().max(0.0) as u32;
    let mut band = vec![0u32; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let own = id_at(i);
            band[i] = if own != 0 {
                own
            } else {
                // The smallest neighbouring id, for determinism.
                let mut best = 0u32;
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let (yy, xx) = (y as i64 + dy, x as i64 + dx);
                        if yy >= 0 && xx >= 0 && (yy as usize) < h && (xx as usize) < w {
                            let v = id_at(yy as usize * w + xx as usize);
                            if v != 0 && (best == 0 || v < best) {
                                best = v;
                            }
                        }
                    }
                }
                best
            };
        }
    }
    let mut sums: std::collections::BTreeMap<u32, (f64, f64)> = Default::default();
    for (i, &b) in band.iter().enumerate() {
        if b == 0 || mask.is_some_and(|m| !m[i]) {
            continue;
        }
        let e = sums.entry(b).or_default();
        for c in 0..3 {
            e.0 += ours.pixels[i][c] as f64;
            e.1 += reference.pixels[i][c] as f64;
        }
    }
    sums.into_iter()
        .map(|(id, (o, r))| EdgeFlux {
            id,
            ours: o,
            reference: r,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(values: &[f32], w: usize) -> Rgb {
        Rgb {
            width: w,
            height: values.len() / w,
            pixels: values.iter().map(|&v| [v, v, v]).collect(),
        }
    }

    #[test]
    fn black_against_black_is_a_ratio_of_one() {
        let black = image(&[0.0; 4], 2);
        assert_eq!(compare(&black, &black, None).flux_ratio, 1.0);
        let lit = image(&[0.0, 0.5, 0.0, 0.0], 2);
        assert_eq!(compare(&lit, &black, None).flux_ratio, f64::INFINITY);
    }

    #[test]
    fn scaled_image_has_known_metrics() {
        let reference = image(&[1.0, 2.0, 3.0, 4.0], 2);
        let ours = image(&[1.1, 2.2, 3.3, 4.4], 2);
        let m = compare(&ours, &reference, None);
        assert!((m.flux_ratio - 1.1).abs() < 1e-6);
        // RMSE = 0.1·√(mean(b²)) = 0.1·√7.5; mean |b| = 2.5.
        assert!(
            (m.rel_rmse - 0.1 * 7.5f64.sqrt() / 2.5).abs() < 1e-6,
            "{}",
            m.rel_rmse
        );
        assert!((m.rel_mae - 0.1).abs() < 1e-6);
    }

    #[test]
    fn band_flux_grows_each_edge_by_a_pixel() {
        let ours = image(&[0.0, 5.0, 0.0, 0.0, 0.0, 0.0], 3);
        let reference = image(&[0.0, 0.0, 5.0, 0.0, 0.0, 0.0], 3);
        let ids = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let b = band_flux(&ours, &reference, &ids, None);
        assert_eq!(
            b,
            vec![EdgeFlux {
                id: 1,
                ours: 15.0,
                reference: 15.0
            }]
        );
    }
}
