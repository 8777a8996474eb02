//! The comparison report: PNG images of ours, Cycles and their difference
//! for every layer, a scatter plot of per-edge flux (plotters, SVG), and
//! the metric table with tolerances, in one HTML page.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::{Comparison, Layer, Rgb};
use crate::error::{Error, Result};
use crate::write::write_atomic;

fn write_err(file: &Path, e: impl std::fmt::Display) -> Error {
    Error::Write {
        file: file.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// sRGB encoding of a linear value in [0, 1] (IEC 61966-2-1).
fn srgb(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let e = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (e * 255.0 + 0.5) as u8
}

/// The exposure that maps the reference's 99.5th-percentile pixel to 1.
fn exposure_for(reference: &Rgb) -> f32 {
    let mut lum: Vec<f32> = reference
        .pixels
        .iter()
        .map(|p| p[0].max(p[1]).max(p[2]))
        .filter(|v| *v > 0.0)
        .collect();
    if lum.is_empty() {
        return 1.0;
    }
    lum.sort_by(f32::total_cmp);
    let p = lum[((lum.len() - 1) as f32 * 0.995) as usize];
    if p > 0.0 {
        1.0 / p
    } else {
        1.0
    }
}

fn save_rgb8(file: &Path, w: usize, h: usize, data: Vec<u8>) -> Result<()> {
    let img = image::RgbImage::from_raw(w as u32, h as u32, data).expect("buffer matches size");
    let tmp = file.with_extension("png.tmp");
    img.save_with_format(&tmp, image::ImageFormat::Png)
        .map_err(|e| write_err(file, e))?;
    std::fs::rename(&tmp, file).map_err(|source| Error::Write {
        file: file.to_path_buf(),
        source,
    })
}

/// Save `img` as an sRGB PNG at `exposure`.
pub fn save_preview(file: &Path, img: &Rgb, exposure: f32) -> Result<()> {
    let data = img
        .pixels
        .iter()
        .flat_map(|p| p.map(|v| srgb(v * exposure)))
        .collect();
    save_rgb8(file, img.width, img.height, data)
}

/// A false-colour difference: black where the images agree, red where ours
/// is brighter, blue where it is darker, full strength at ±`scale`;
/// excluded pixels are shown in grey.
pub fn save_difference(
    file: &Path,
    ours: &Rgb,
    reference: &Rgb,
    excluded: &[bool],
    scale: f32,
) -> Result<()> {
    let mut data = Vec::with_capacity(ours.pixels.len() * 3);
    for (i, (a, b)) in ours.pixels.iter().zip(&reference.pixels).enumerate() {
        if excluded[i] {
            data.extend([60, 60, 60]);
            continue;
        }
        let d = ((a[0] + a[1] + a[2]) - (b[0] + b[1] + b[2])) / 3.0 / scale;
        let t = d.clamp(-1.0, 1.0);
        let (r, bl) = if t >= 0.0 { (t, 0.0) } else { (0.0, -t) };
        data.extend([srgb(r), 0, srgb(bl)]);
    }
    save_rgb8(file, ours.width, ours.height, data)
}

/// The difference scale: four times the reference's mean over its covered
/// pixels, so that a 25% error is full strength.
pub fn difference_scale(reference: &Rgb) -> f32 {
    let covered: Vec<f32> = reference
        .pixels
        .iter()
        .map(|p| (p[0] + p[1] + p[2]) / 3.0)
        .filter(|v| *v > 0.0)
        .collect();
    if covered.is_empty() {
        return 1.0;
    }
    (covered.iter().sum::<f32>() / covered.len() as f32 * 0.25).max(1e-12)
}

fn scatter_svg(comparisons: &[Comparison]) -> Result<Option<String>> {
    let points: Vec<(f64, f64)> = comparisons
        .iter()
        .filter_map(|c| c.bands.as_ref())
        .flatten()
        .filter(|b| b.reference > 0.0 && b.ours > 0.0)
        .map(|b| (b.reference, b.ours))
        .collect();
    if points.is_empty() {
        return Ok(None);
    }
    let hi = points.iter().map(|p| p.0.max(p.1)).fold(0.0, f64::max) * 1.05;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (480, 480)).into_drawing_area();
        let e = |e: DrawingAreaErrorKind<_>| Error::Options(format!("plot: {e}"));
        root.fill(&WHITE).map_err(e)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("per-edge band flux", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..hi, 0.0..hi)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("Cycles")
            .y_desc("ours")
            .draw()
            .map_err(e)?;
        chart
            .draw_series(LineSeries::new([(0.0, 0.0), (hi, hi)], &BLACK.mix(0.4)))
            .map_err(e)?;
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 3, BLUE.filled())))
            .map_err(e)?;
        root.present().map_err(e)?;
    }
    Ok(Some(svg))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Write the report into `dir`: `index.html` with, for every comparison,
/// ours | Cycles | difference (PNG beside it), the per-edge scatter plot
/// and the metric table with tolerances. Returns the page's path.
pub fn write_report(dir: &Path, comparisons: &[Comparison]) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Write {
        file: dir.to_path_buf(),
        source,
    })?;
    let mut html = String::new();
    let _ = write!(
        html,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>edgeflux compare</title>\n\
         <style>body{{font-family:sans-serif;margin:24px;background:#fafafa;color:#222}}\
         .row{{display:flex;gap:12px;flex-wrap:nowrap}} figure{{margin:0}} img{{image-rendering:pixelated;border:1px solid #ccc;background:#000}}\
         table{{border-collapse:collapse;margin:8px 0 24px}} td,th{{border:1px solid #ccc;padding:4px 8px;text-align:right}}\
         .pass{{color:#176f2c;font-weight:bold}} .fail{{color:#b00020;font-weight:bold}}</style></head><body>\n\
         <h1>edgeflux against Cycles</h1>\n"
    );
    let _ = writeln!(html, "<table><tr><th style=\"text-align:left\">layer</th><th>flux ratio</th><th>relative RMSE</th><th>RMSE, 3×3 blur</th><th>relative MAE</th><th>checks</th></tr>");
    for c in comparisons {
        let m = &c.metrics;
        let verdict = if c.ok {
            "<span class=\"pass\">pass</span>"
        } else {
            "<span class=\"fail\">FAIL</span>"
        };
        let _ = writeln!(
            html,
            "<tr><td style=\"text-align:left\"><a href=\"#{0}\">{0}</a></td><td>{1:.4}</td><td>{2:.4}</td><td>{3:.4}</td><td>{4:.4}</td><td>{verdict}</td></tr>",
            c.layer.name(),
            c.flux_ratio_unmasked_pixels,
            m.rel_rmse,
            m.rel_rmse_blur3,
            m.rel_mae
        );
    }
    let _ = writeln!(html, "</table>\n<h2>Per-edge flux</h2>");
    match scatter_svg(comparisons)? {
        Some(svg) => {
            write_atomic(&dir.join("scatter.svg"), svg.as_bytes())?;
            let _ = writeln!(html, "<figure><img src=\"scatter.svg\" width=\"400\" height=\"400\" alt=\"per-edge flux scatter\" style=\"background:#fff\"><figcaption>band flux of each edge, ours against Cycles; the line is equality</figcaption></figure>");
        }
        None => {
            // The edge layer's reason, if one was compared.
            let reason = comparisons
                .iter()
                .find(|c| c.layer == Layer::Edge)
                .or(comparisons.first())
                .map_or("nothing was compared", |c| c.why_no_bands());
            let _ = writeln!(html, "<p>No per-edge data: {reason}.</p>");
        }
    }
    for c in comparisons {
        let Some((ours, reference, excluded)) = &c.images else {
            continue;
        };
        let name = c.layer.name();
        let exposure = exposure_for(reference);
        save_preview(&dir.join(format!("{name}_ours.png")), ours, exposure)?;
        save_preview(&dir.join(format!("{name}_cycles.png")), reference, exposure)?;
        save_difference(
            &dir.join(format!("{name}_difference.png")),
            ours,
            reference,
            excluded,
            difference_scale(reference),
        )?;
        let verdict = if c.ok {
            "<span class=\"pass\">pass</span>"
        } else {
            "<span class=\"fail\">FAIL</span>"
        };
        // Three images side by side in about 1300 px, never below 1:1.
        let w = c.width.max(420.min(c.width * 4));
        let h = c.height * w / c.width.max(1);
        let _ = write!(
            html,
            "<h2 id=\"{name}\">{name} layer: {verdict}</h2>\n<p>ours: <code>{}</code><br>Cycles: <code>{}</code><br>{}×{} pixels, shown at the same exposure; \
             difference red where ours is brighter, blue where darker, grey where masked.</p>\n<div class=\"row\">\n",
            escape(&c.ours),
            escape(&c.reference),
            c.width,
            c.height
        );
        for (file, label) in [
            ("ours", "ours"),
            ("cycles", "Cycles"),
            ("difference", "difference"),
        ] {
            let _ = writeln!(
                html,
                "<figure><img src=\"{name}_{file}.png\" width=\"{w}\" height=\"{h}\" alt=\"{label}\"><figcaption>{label}</figcaption></figure>"
            );
        }
        let _ = write!(
            html,
            "</div>\n<table><tr><th>metric</th><th>value</th><th>tolerance</th><th></th></tr>\n"
        );
        let m = &c.metrics;
        let rows = [
            ("total flux ratio", c.flux_ratio_unmasked_pixels),
            ("relative RMSE", m.rel_rmse),
            ("relative RMSE, 3×3 blur", m.rel_rmse_blur3),
            ("relative MAE", m.rel_mae),
        ];
        for (label, value) in rows {
            let _ = writeln!(html, "<tr><td style=\"text-align:left\">{label}</td><td>{value:.5}</td><td></td><td></td></tr>");
        }
        for k in &c.checks {
            let v = if k.ok {
                "<span class=\"pass\">pass</span>"
            } else {
                "<span class=\"fail\">FAIL</span>"
            };
            let _ = writeln!(
                html,
                "<tr><td style=\"text-align:left\">{}</td><td>{:.5}</td><td>≤ {}</td><td>{v}</td></tr>",
                escape(&k.name),
                k.value,
                k.tolerance
            );
        }
        let _ = writeln!(html, "</table>");
        if c.excluded_pixels > 0 {
            let _ = writeln!(
                html,
                "<p>{} pixels are left out of the checks (grey in the difference): around projected corners (only some corners have a patch; compare with --no-reference-masks to include them) and around edges whose Blender fillet is only approximate.</p>",
                c.excluded_pixels
            );
        }
    }
    let _ = writeln!(html, "</body></html>");
    let page = dir.join("index.html");
    write_atomic(&page, html.as_bytes())?;
    Ok(page)
}
