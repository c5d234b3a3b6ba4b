//! `cargo bench`: the step of the model on a block of the baseline's ice (both elements,
//! with and without fracture), and the mesher. A step's throughput is in hex-steps per
//! second: its inverse is the grind time (ns per hex-step) that docs/performance.md
//! quotes. `icemill bench solve` gives the same per stage on the real baseline block, with
//! this machine's calibration.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};

use icemill::mesh::ice::{Block, IceMesh, mesh_block};
use icemill::scene::{Effects, Materials};
use icemill::solve::model::{Element, Model, SolverOptions};

/// A 12 x 12 x 12 block of 5 mm hexes (1,728 hexes): small enough for a quick bench,
/// large enough that a step runs in parallel like a real one.
const N: usize = 12;
const H: f64 = 0.005;

fn block(fracture: bool) -> IceMesh {
    let side = N as f64 * H;
    mesh_block(
        Block {
            min: [0.0; 3],
            max: [side; 3],
        },
        H,
        fracture,
    )
}

fn model(mesh: &IceMesh, element: Element, fracture: bool) -> Model {
    let effects = Effects {
        crushing: true,
        erosion: true,
        fracture,
        ..Effects::default()
    };
    let opts = SolverOptions {
        element,
        ..SolverOptions::default()
    };
    let mut m = Model::new(mesh, &Materials::spec_defaults(), effects, opts);
    // A compression that loads every hex: the base fixed, the top pressed down at 1 m/s.
    let base: Vec<u32> = (0..m.node_count() as u32)
        .filter(|&n| m.x0()[n as usize][2] < 1e-9)
        .collect();
    let top: Vec<u32> = (0..m.node_count() as u32)
        .filter(|&n| m.x0()[n as usize][2] > N as f64 * H - 1e-9)
        .collect();
    m.fix_nodes(&base);
    m.set_velocity(&top, [0.0, 0.0, -1.0]);
    for _ in 0..20 {
        m.step().expect("warm-up steps");
    }
    m
}

/// Steps per timed call.
const STEPS: usize = 10;

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    // Throughput in hex-steps: its inverse is the grind time.
    g.throughput(Throughput::Elements((STEPS * N * N * N) as u64));
    for (element, name) in [(Element::Full, "full"), (Element::Reduced, "reduced")] {
        for fracture in [false, true] {
            let mesh = block(fracture);
            let id = format!("{name}/{}", if fracture { "fracture" } else { "plain" });
            g.bench_function(id, |b| {
                b.iter_batched_ref(
                    || model(&mesh, element, fracture),
                    |m| {
                        for _ in 0..STEPS {
                            m.step().expect("a step");
                        }
                    },
                    BatchSize::LargeInput,
                )
            });
        }
    }
    g.finish();
}

fn mesher(c: &mut Criterion) {
    let mut g = c.benchmark_group("mesh");
    g.throughput(Throughput::Elements((N * N * N) as u64));
    for fracture in [false, true] {
        let id = if fracture { "with_cohesive" } else { "plain" };
        g.bench_function(id, |b| b.iter(|| black_box(block(black_box(fracture)))));
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = step, mesher
}
criterion_main!(benches);
