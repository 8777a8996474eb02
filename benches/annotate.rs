//! `annotate` end to end (load, weld, detect, fit, write a GLB) on generated
//! assemblies of 10k, 100k and 1M triangles. Run: cargo bench --bench annotate
//! The side-by-side comparison with trimesh is `bash benches/compare.sh`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use edgeflux::annotate::{AnnotateOptions, RadiusSpec};
use edgeflux::parts::{assembly, write_scene, SceneSpec};
use edgeflux::write::WriteOptions;
use edgeflux::ReadOptions;

fn bench_annotate(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut group = c.benchmark_group("annotate_glb");
    group.sample_size(10);
    // As `edgeflux annotate` reads: with the normals, which keep
    // smooth-shaded edges out of the features.
    let read = ReadOptions::default();
    // An absolute radius: the relative default scales with the whole
    // assembly, which would clamp every fillet of its small parts.
    let options = AnnotateOptions {
        radius: RadiusSpec::Absolute(0.005),
        ..Default::default()
    };
    for n in [10_000usize, 100_000, 1_000_000] {
        let input = dir.path().join(format!("assembly_{n}.glb"));
        let mesh = assembly(n);
        let triangles = mesh.triangle_count() as u64;
        write_scene(&SceneSpec::new("assembly", mesh), &input).expect("write assembly");
        let output = dir.path().join(format!("out_{n}.glb"));
        group.throughput(Throughput::Elements(triangles));
        group.bench_with_input(BenchmarkId::from_parameter(n), &input, |b, input| {
            b.iter(|| {
                edgeflux::annotate_file(input, &output, &read, &options, &WriteOptions::default())
                    .expect("annotate")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_annotate);
criterion_main!(benches);
