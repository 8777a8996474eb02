//! The `edgeflux` command line: parses arguments into the library's option
//! structs and prints results. All the work happens in the library.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};

use edgeflux::annotate::{AnnotateOptions, RadiusSpec, DEFAULT_RELATIVE_RADIUS};
use edgeflux::write::WriteOptions;
use edgeflux::{Error, ReadOptions};

/// Analytic fillet highlights for sharp-edged CAD meshes.
///
/// Real parts have no mathematically sharp edges: every edge is a small
/// fillet that catches a thin, bright highlight. edgeflux finds the sharp
/// feature edges of a glTF mesh, gives each a fillet radius, and stores
/// them in the file so that a renderer can draw the highlights exactly.
///
/// Exit codes: 0 success, 1 output could not be written, 2 bad input or
/// bad options.
#[derive(Parser, Debug)]
#[command(
    name = "edgeflux",
    version,
    propagate_version = true,
    max_term_width = 100
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Detect sharp feature edges and store their fillets in the glTF.
    ///
    /// Vertices are welded by position across the mesh's primitives; an
    /// edge between two faces whose normals differ by more than --angle is a
    /// feature edge (convex or concave). Each gets a fillet radius: from the
    /// input's extras ("edgeflux_radius" on a material, mesh or node, in
    /// mesh units) or else from --radius / --radius-rel, clamped where the
    /// fillet would not fit on its faces. The result is stored under
    /// meshes[i].extras.edgeflux_v1, with the per-edge arrays in a binary
    /// buffer. Everything else in the file is kept.
    ///
    /// Example: edgeflux annotate part.glb -o part.annotated.glb --radius 0.5
    Annotate(AnnotateArgs),
    /// Print meshes, triangles, edges by kind and radius statistics.
    ///
    /// For an annotated file the stored annotation is reported; otherwise
    /// the edges are computed with the default settings, and the report
    /// says so.
    Inspect {
        /// The .gltf or .glb file.
        file: PathBuf,
        /// Print JSON instead of text. Its top-level "edges" object holds
        /// the whole file's totals: convex, concave, boundary, non_manifold.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        read: ReadArgs,
    },
    /// Render faces and fillet highlights into a multi-layer EXR.
    ///
    /// Faces are rasterised with 4×4 jittered samples per pixel (16×16 where
    /// a geometry edge or shadow boundary crosses the pixel; where the
    /// shading is smooth, 2×2 of them are shaded), box-filtered
    /// like Cycles' BOX filter of width 1, and shaded with the Principled
    /// BSDF Blender builds for a glTF material, its base colour and
    /// metallic-roughness textures sampled as Cycles samples them (a
    /// primitive without a material gets Cycles' default surface, diffuse
    /// grey 0.8, as in Blender),
    /// under the file's KHR_lights_punctual lights (in Blender's units)
    /// with ray-traced shadows. Each annotated edge is then drawn as its fillet's exact
    /// reflected flux per pixel (the luminous wireframe), and where three
    /// convex fillets of one radius meet, the sphere patch a rolling ball
    /// rounds the corner with. An input that is
    /// not annotated is annotated in memory with the defaults of
    /// `annotate`. Without lights, four point lights around the camera
    /// (the paper's rig) are used; without a camera, the scene is framed
    /// from the front-right-top with a 40° vertical field of view.
    ///
    /// OUT.exr has layers face (R, G, B), edge (R, G, B, A = the fillets'
    /// coverage) and composite (R, G, B, A = object coverage), scene-linear,
    /// ZIP-compressed, and depth.Z, normal.X/Y/Z, faceid, edgeid. The
    /// composite is edge + face − cut × (the strips' radiance), cut being
    /// the pixel area of the face strips the fillets replace and their
    /// radiance that of the face samples landing in them (so a glint along
    /// an edge goes with the strip it lies in); where no sample landed in
    /// one, edge + face × (1 − cut / face coverage): edge + face ×
    /// (1 − edge.A) inside a face, and no face light left where a fillet
    /// rounds off a silhouette.
    ///
    /// Example: edgeflux render part.glb -o part.exr --width 1280 --height 960 --png previews/
    Render(RenderArgs),
    /// Measure one of our layers against a Cycles reference.
    ///
    /// OURS is a multi-layer EXR with layers face, edge and composite.
    /// REFERENCE is an EXR whose default layer holds the truth, or a
    /// directory written by plugins/blender/reference.py (face.exr, edge.exr,
    /// full.exr and masks); with a directory, the pixels its masks mark
    /// (around corners and approximate edges) are left out. Resolution and
    /// channels are checked first. Prints the total flux ratio, relative
    /// RMSE (also after a 3×3 blur), relative MAE, per-edge band flux (when
    /// OURS has an edgeid channel) and the tolerance checks.
    ///
    /// Exit codes: 0 done (and, with --check, every tolerance holds), 3 with
    /// --check when a tolerance fails, 2 bad input, 1 output not written.
    ///
    /// Example: edgeflux compare out.exr refs/cube --layer edge --report report/
    Compare(CompareArgs),
    /// Run the main job on the bundled default scene (a spur gear): write
    /// the scene, annotate it, render it, and write PNG previews, into
    /// ./edgeflux-demo/.
    Demo {
        /// Where to write the demo's files.
        #[arg(long, default_value = "edgeflux-demo")]
        out: PathBuf,
        /// Print nothing but errors and the written paths.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Regenerate the procedural fixture parts (for developers).
    Fixtures {
        /// Directory to write the parts into.
        dir: PathBuf,
        /// Instead, write the annotated Cycles comparison scenes.
        #[arg(long, conflicts_with = "assembly")]
        comparison: bool,
        /// Instead, write one benchmark assembly (gears and nuts in one
        /// mesh) of about this many triangles, as DIR/assembly_N.glb.
        #[arg(long, value_name = "TRIANGLES")]
        assembly: Option<usize>,
    },
}

#[derive(Args, Debug)]
struct CompareArgs {
    /// Our multi-layer EXR.
    ours: PathBuf,
    /// A reference EXR, or a reference directory.
    reference: PathBuf,
    /// Which layer to compare.
    #[arg(long, value_enum)]
    layer: LayerArg,
    /// Leave out the pixels a PNG mask marks (nonzero); may be repeated.
    #[arg(long, value_name = "PNG")]
    mask: Vec<PathBuf>,
    /// Do not use the masks of a reference directory.
    #[arg(long)]
    no_reference_masks: bool,
    /// Hold the 3×3-blurred RMSE to the tolerance (for sub-pixel fillets).
    #[arg(long)]
    subpixel: bool,
    /// Tolerance on |total flux ratio − 1| [default: face 0.01, edge 0.03].
    #[arg(long, value_name = "F")]
    flux_tol: Option<f64>,
    /// Tolerance on the relative RMSE [default: face 0.03, edge 0.10].
    #[arg(long, value_name = "F")]
    rmse_tol: Option<f64>,
    /// Tolerance on the relative MAE [default: composite 0.02].
    #[arg(long, value_name = "F")]
    mae_tol: Option<f64>,
    /// Write the metrics as JSON.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write a false-colour difference PNG.
    #[arg(long, value_name = "PNG")]
    diff: Option<PathBuf>,
    /// Write an HTML report (every layer both sides have) into DIR.
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
    /// Exit with code 3 when a tolerance fails.
    #[arg(long)]
    check: bool,
}

#[derive(Args, Debug)]
struct RenderArgs {
    /// Input .gltf or .glb (annotated or not).
    input: PathBuf,
    /// Output OpenEXR file.
    #[arg(short, long, value_name = "OUT.exr")]
    output: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 960, value_name = "W")]
    width: usize,
    /// Image height in pixels.
    #[arg(long, default_value_t = 720, value_name = "H")]
    height: usize,
    /// Camera node by name, or by index among the scene's camera nodes
    /// [default: the first camera, else a default view].
    #[arg(long, value_name = "NAME|INDEX")]
    camera: Option<String>,
    /// Exposure of the PNG previews in stops (the EXR stays linear).
    #[arg(
        long,
        default_value_t = 0.0,
        value_name = "EV",
        allow_hyphen_values = true
    )]
    exposure: f64,
    /// Write PNG previews (sRGB) of each layer and a contact sheet into DIR.
    #[arg(long, value_name = "DIR")]
    png: Option<PathBuf>,
    /// Worker threads [default: all cores]. The image does not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// The BRDF: Cycles' Principled BSDF, or the paper's cos^k lobe.
    #[arg(long, value_enum, default_value_t = BrdfArg::Principled)]
    brdf: BrdfArg,
    /// The cos^k exponent of --brdf blinn.
    #[arg(long, default_value_t = 50.0, value_name = "K")]
    exponent: f64,
    /// Samples per pixel side (jittered, stratified).
    #[arg(long, default_value_t = 4, value_name = "N")]
    samples: usize,
    /// Samples per pixel side where a geometry edge or a shadow boundary
    /// crosses the pixel (at least --samples).
    #[arg(long, default_value_t = 16, value_name = "N")]
    refine: usize,
    /// Shade every base sample, also of pixels whose shading is smooth
    /// over them and their neighbours (by default 2×2 of the samples stand
    /// for the rest there). Slower; the image changes by well under 1%.
    #[arg(long)]
    no_smooth: bool,
    /// Write float16 instead of float32.
    #[arg(long)]
    half: bool,
    /// Leave out the depth, normal, faceid and edgeid layers.
    #[arg(long)]
    no_extra_layers: bool,
    /// No progress bar and no summary; errors and warnings only.
    #[arg(short, long)]
    quiet: bool,
    #[command(flatten)]
    read: ReadArgs,
}

#[derive(Clone, Copy, Debug, PartialEq, clap::ValueEnum)]
enum BrdfArg {
    Principled,
    Blinn,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum LayerArg {
    Face,
    Edge,
    Composite,
}

impl From<LayerArg> for edgeflux::compare::Layer {
    fn from(l: LayerArg) -> Self {
        match l {
            LayerArg::Face => edgeflux::compare::Layer::Face,
            LayerArg::Edge => edgeflux::compare::Layer::Edge,
            LayerArg::Composite => edgeflux::compare::Layer::Composite,
        }
    }
}

#[derive(Args, Debug)]
struct ReadArgs {
    /// Allow buffer URIs that point outside the input's directory (refused
    /// by default).
    #[arg(long)]
    allow_outside: bool,
}

#[derive(Args, Debug)]
struct AnnotateArgs {
    /// Input .gltf or .glb.
    input: PathBuf,
    /// Output file; .gltf or .glb, which decides the format.
    #[arg(short, long, required_unless_present = "in_place")]
    output: Option<PathBuf>,
    /// Feature-edge threshold: the angle between face normals above which
    /// an edge is sharp, in degrees (Blender's Bevel and Select Sharp Edges
    /// use 30).
    #[arg(long, default_value_t = 30.0, value_name = "DEG")]
    angle: f64,
    /// Find sharp edges by angle alone. By default an edge across which the
    /// file's normals are shared (smooth-shaded: a coarse tessellation of a
    /// curved surface) is no feature, whatever its angle; a crease is where
    /// the normals split.
    #[arg(long)]
    ignore_normals: bool,
    /// Fillet radius in mesh units (glTF's unit is the metre: a machined
    /// edge break is about 0.0002 to 0.0005), the same on every part.
    #[arg(long, value_name = "LEN", conflicts_with = "radius_rel")]
    radius: Option<f64>,
    /// Fillet radius as a fraction of each mesh's bounding-box diagonal
    /// [default: 0.005]. For an assembly merged into one mesh that is the
    /// whole assembly's diagonal: where most fillets then have to be made
    /// narrower to fit their faces, annotate warns.
    #[arg(long, value_name = "F")]
    radius_rel: Option<f64>,
    /// Weld tolerance in mesh units [default: 1e-5 × the mesh's
    /// bounding-box diagonal].
    #[arg(long, value_name = "TOL")]
    weld: Option<f64>,
    /// Write the result over the input (needed when -o names the input, or
    /// instead of -o).
    #[arg(long)]
    in_place: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
    #[command(flatten)]
    read: ReadArgs,
}

fn annotate_options(a: &AnnotateArgs) -> AnnotateOptions {
    AnnotateOptions {
        angle_deg: a.angle,
        radius: match (a.radius, a.radius_rel) {
            (Some(r), _) => RadiusSpec::Absolute(r),
            (None, Some(f)) => RadiusSpec::Relative(f),
            (None, None) => RadiusSpec::Relative(DEFAULT_RELATIVE_RADIUS),
        },
        weld: a.weld,
        use_normals: !a.ignore_normals,
    }
}

fn print_warnings(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

fn run_annotate(a: &AnnotateArgs) -> Result<(), Error> {
    let output = a.output.clone().unwrap_or_else(|| a.input.clone());
    let started = Instant::now();
    let summary = edgeflux::annotate_file(
        &a.input,
        &output,
        &ReadOptions {
            allow_outside_dir: a.read.allow_outside,
            normals: !a.ignore_normals,
        },
        &annotate_options(a),
        &WriteOptions {
            in_place: a.in_place,
        },
    )?;
    print_warnings(&summary.warnings);
    if !a.quiet {
        let c = summary.annotation.counts();
        let tris: usize = summary.annotation.meshes.iter().map(|m| m.triangles).sum();
        println!(
            "{}: {} mesh(es), {tris} triangles: {} convex, {} concave feature edges ({} boundary, {} non-manifold skipped; {} smooth-shaded kept smooth), {} radii clamped; {:.2} s",
            output.display(),
            summary.annotation.meshes.len(),
            c.convex,
            c.concave,
            c.boundary,
            c.non_manifold,
            c.smooth_shaded,
            summary.annotation.clamped(),
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

fn run_inspect(file: &Path, json: bool, read: &ReadArgs) -> Result<(), Error> {
    let loaded = edgeflux::load(
        file,
        &ReadOptions {
            allow_outside_dir: read.allow_outside,
            // An unannotated file's edges are found as `annotate` would.
            normals: true,
        },
    )?;
    let report = edgeflux::inspect::inspect(&loaded)?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).expect("report serialises")
        );
    } else {
        print_warnings(&report.warnings);
        print!("{}", edgeflux::inspect::format_report(&report));
    }
    Ok(())
}

/// Compare options for one layer from the CLI's flags.
fn compare_options(
    a: &CompareArgs,
    layer: edgeflux::compare::Layer,
) -> edgeflux::compare::CompareOptions {
    let mut o = edgeflux::compare::CompareOptions::new(layer);
    o.masks = a.mask.clone();
    o.reference_masks = !a.no_reference_masks;
    o.tolerances.subpixel = a.subpixel;
    if a.flux_tol.is_some() {
        o.tolerances.flux = a.flux_tol;
    }
    if a.rmse_tol.is_some() {
        o.tolerances.rel_rmse = a.rmse_tol;
    }
    if a.mae_tol.is_some() {
        o.tolerances.rel_mae = a.mae_tol;
    }
    o
}

/// Ok(true) when every tolerance holds.
fn run_compare(a: &CompareArgs) -> Result<bool, Error> {
    use edgeflux::compare::{self, Layer};
    let layer: Layer = a.layer.into();
    let c = compare::compare(&a.ours, &a.reference, &compare_options(a, layer))?;
    print!("{}", compare::format_comparison(&c));
    if let Some(json) = &a.json {
        let text = serde_json::to_string_pretty(&c).expect("comparison serialises");
        edgeflux::write::write_atomic(json, text.as_bytes())?;
    }
    if let Some(diff) = &a.diff {
        let (ours, reference, excluded) = c.images.as_ref().expect("images kept");
        compare::report::save_difference(
            diff,
            ours,
            reference,
            excluded,
            compare::report::difference_scale(reference),
        )?;
    }
    if let Some(dir) = &a.report {
        let mut all = vec![c.clone()];
        if a.reference.is_dir() {
            for other in Layer::ALL.into_iter().filter(|l| *l != layer) {
                if a.reference.join(other.reference_file()).exists() {
                    if let Ok(more) =
                        compare::compare(&a.ours, &a.reference, &compare_options(a, other))
                    {
                        all.push(more);
                    }
                }
            }
        }
        all.sort_by_key(|c| Layer::ALL.iter().position(|l| *l == c.layer));
        let page = compare::write_report(dir, &all)?;
        println!("report: {}", page.display());
    }
    Ok(c.ok)
}

fn render_options(a: &RenderArgs) -> edgeflux::render::RenderOptions {
    use edgeflux::render::{CameraChoice, RenderOptions, Sampling};
    use edgeflux::shade::principled::Model;
    RenderOptions {
        width: a.width,
        height: a.height,
        camera: match &a.camera {
            None => CameraChoice::First,
            Some(c) => match c.parse::<usize>() {
                Ok(i) => CameraChoice::Index(i),
                Err(_) => CameraChoice::Name(c.clone()),
            },
        },
        exposure: a.exposure,
        model: match a.brdf {
            BrdfArg::Principled => Model::Principled,
            BrdfArg::Blinn => Model::Blinn {
                exponent: a.exponent,
            },
        },
        sampling: Sampling {
            base: a.samples,
            refine: a.refine.max(a.samples),
            smooth: !a.no_smooth,
        },
        half: a.half,
        extra_layers: !a.no_extra_layers,
        png: a.png.clone(),
        quiet: a.quiet,
    }
}

/// Run `f` on a pool of `threads` workers (all cores by default).
fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> Result<T, Error> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(Error::Options("--threads 0: give at least 1".into())),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| Error::Options(format!("--threads {n}: {e}"))),
    }
}

fn report_render(
    summary: &edgeflux::render::Summary,
    input: &Path,
    written: &[PathBuf],
    quiet: bool,
) {
    print_warnings(&summary.warnings);
    if quiet {
        return;
    }
    if summary.annotated_in_memory {
        println!(
            "{}: not annotated; annotated in memory with the default settings (run `edgeflux annotate` to choose radii)",
            input.display()
        );
    }
    for p in written {
        println!("wrote {}", p.display());
    }
    println!("{summary}");
}

fn run_render(a: &RenderArgs) -> Result<(), Error> {
    let options = render_options(a);
    let read = ReadOptions {
        allow_outside_dir: a.read.allow_outside,
        normals: true,
    };
    let (summary, written) = with_threads(a.threads, || {
        edgeflux::render::render_file(&a.input, &a.output, &read, &options)
    })??;
    report_render(&summary, &a.input, &written, a.quiet);
    Ok(())
}

fn run_demo(out: &Path, quiet: bool) -> Result<(), Error> {
    let write_err = |source| Error::Write {
        file: out.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(out).map_err(write_err)?;
    let scene = out.join("scene.glb");
    edgeflux::parts::write_scene(&edgeflux::parts::demo_scene(), &scene)?;
    let annotated = out.join("scene.annotated.glb");
    let summary = edgeflux::annotate_file(
        &scene,
        &annotated,
        &ReadOptions::default(),
        &AnnotateOptions::default(),
        &WriteOptions::default(),
    )?;
    print_warnings(&summary.warnings);
    let loaded = edgeflux::load(&annotated, &ReadOptions::default())?;
    print!(
        "{}",
        edgeflux::inspect::format_report(&edgeflux::inspect::inspect(&loaded)?)
    );
    println!("wrote {}", scene.display());
    println!("wrote {}", annotated.display());
    // The gear is dark polished metal: previews 1.5 stops up.
    let options = edgeflux::render::RenderOptions {
        png: Some(out.join("previews")),
        exposure: 1.5,
        quiet,
        ..Default::default()
    };
    let (summary, written) = edgeflux::render::render_file(
        &annotated,
        &out.join("render.exr"),
        &ReadOptions::default(),
        &options,
    )?;
    report_render(&summary, &annotated, &written, false);
    Ok(())
}

fn run_fixtures(dir: &Path, assembly: Option<usize>, comparison: bool) -> Result<(), Error> {
    if comparison {
        for path in edgeflux::parts::write_comparison_scenes(dir)? {
            println!("wrote {}", path.display());
        }
        return Ok(());
    }
    if let Some(n) = assembly {
        std::fs::create_dir_all(dir).map_err(|source| Error::Write {
            file: dir.to_path_buf(),
            source,
        })?;
        let path = dir.join(format!("assembly_{n}.glb"));
        let spec = edgeflux::parts::SceneSpec::new("assembly", edgeflux::parts::assembly(n));
        edgeflux::parts::write_scene(&spec, &path)?;
        println!("wrote {}", path.display());
        return Ok(());
    }
    for path in edgeflux::parts::write_fixtures(dir)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Command::Compare(a) = &cli.command {
        return match run_compare(a) {
            Ok(ok) if ok || !a.check => ExitCode::SUCCESS,
            Ok(_) => ExitCode::from(3),
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(e.exit_code() as u8)
            }
        };
    }
    let result = match &cli.command {
        Command::Annotate(a) => run_annotate(a),
        Command::Inspect { file, json, read } => run_inspect(file, *json, read),
        Command::Demo { out, quiet } => run_demo(out, *quiet),
        Command::Render(a) => run_render(a),
        Command::Compare(_) => unreachable!("handled above"),
        Command::Fixtures {
            dir,
            assembly,
            comparison,
        } => run_fixtures(dir, *assembly, *comparison),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
