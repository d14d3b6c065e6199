//! Criterion benchmarks of the two hot paths the issue sets targets for: one EM iteration on
//! N = 200,000, D = 4, K = 8 (target: 5x faster than scikit-learn, about 50 ms or less) and
//! one GMR query with covariance for K = 5, D = 3 (target: under 5 microseconds); beside it,
//! one reproduction step of the mouse task's model (the fused target of both frames with the
//! default covariance rule, `sum h_k^2 S_k`, K = 3, D = 2).
#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use help_lfd::{GaussianMixture, GmmParams, Gmr, KMeansParams, LearnParams, Samples, TaskModel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Blobs around 8 random centres in 4 dimensions.
fn dataset(n: usize, d: usize, k: usize, seed: u64) -> Samples {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let centres: Vec<f64> = (0..k * d).map(|_| rng.gen_range(-10.0..10.0)).collect();
    let mut values = Vec::with_capacity(n * d);
    for _ in 0..n {
        let c = rng.gen_range(0..k);
        for j in 0..d {
            let z: f64 = StandardNormal.sample(&mut rng);
            values.push(centres[c * d + j] + z * (1.0 + 0.2 * j as f64));
        }
    }
    Samples::new(d, values).expect("finite data")
}

fn em_iteration(c: &mut Criterion) {
    let samples = dataset(200_000, 4, 8, 1);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let partition = KMeansParams::new(8).check().unwrap().fit(&samples, &mut rng).unwrap();
    let init = GaussianMixture::from_labels(&samples, &partition.labels, 8, 1e-6).unwrap();
    let mut group = c.benchmark_group("gmm");
    group.sample_size(20);
    group.bench_function("em_iteration_n200000_d4_k8", |b| {
        b.iter(|| black_box(init.em_step(black_box(&samples), 1e-6).unwrap()))
    });
    group.finish();
}

fn gmr_query(c: &mut Criterion) {
    let samples = dataset(2_000, 3, 5, 3);
    let model = GmmParams::new(5).check().unwrap().fit(&samples, &mut ChaCha8Rng::seed_from_u64(4)).unwrap();
    let gmr = Gmr::new(&model, &[0]).unwrap();
    let mut out = gmr.new_output();
    let mut t = 0.0;
    c.bench_function("gmr_query_mean_and_covariance_k5_d3", |b| {
        b.iter(|| {
            t = if t > 5.0 { -5.0 } else { t + 0.01 };
            gmr.predict_into(black_box(&[t]), &mut out).unwrap();
            black_box(out.covariance[0])
        })
    });
}

fn reproduction_step(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (demos, _) = help_lfd::tasks::mouse::demonstrations(3, &help_lfd::tasks::HumanMotion::default(), &mut rng);
    let model = TaskModel::learn(&demos, &LearnParams::default().check().unwrap()).unwrap();
    let objects = model.object_positions(&[("file", &[30.0, 70.0]), ("bin", &[70.0, 30.0])]).unwrap();
    let mut buffers = model.new_buffers();
    let (mut target, mut covariance) = (vec![0.0; 2], vec![0.0; 4]);
    let mut s = 0.0;
    c.bench_function("reproduction_step_fused_target_mouse_k3_d2", |b| {
        b.iter(|| {
            s = if s >= 1.0 { 0.0 } else { s + 0.005 };
            model.fused_target(black_box(s), &objects, &mut buffers, &mut target, &mut covariance).unwrap();
            black_box(target[0])
        })
    });
}

criterion_group!(benches, em_iteration, gmr_query, reproduction_step);
criterion_main!(benches);
