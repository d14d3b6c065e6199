//! Times our EM from given initial parameters, for `bench/gmm/compare_sklearn.sh`.
//! Reads the raw little-endian f64 data and the JSON initial parameters that
//! `bench/gmm/sklearn_em.py` wrote, runs exactly ITERS iterations and prints one JSON line.
//!
//! Usage: `em_timing DATA.f64 N_DIMS INIT.json ITERS`

use std::time::Instant;

use help_lfd::{GaussianMixture, GmmParams, GmmRecord, Samples};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 5 {
        return Err("usage: em_timing DATA.f64 N_DIMS INIT.json ITERS".into());
    }
    let bytes = std::fs::read(&args[1])?;
    let n_dims: usize = args[2].parse()?;
    let values: Vec<f64> = bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))).collect();
    let samples = Samples::new(n_dims, values)?;
    let record: GmmRecord = serde_json::from_str(&std::fs::read_to_string(&args[3])?)?;
    let init = GaussianMixture::from_record(&record)?;
    let iters: usize = args[4].parse()?;
    let params = GmmParams::new(init.n_components()).max_iter(iters).tol(0.0).reg_covar(1e-6).check()?;

    // Warm up once (page faults, caches), then time the full fit and the bare iterations.
    let _ = init.em_step(&samples, 1e-6)?;
    let start = Instant::now();
    let model = params.fit_from(&samples, &init)?;
    let fit_seconds = start.elapsed().as_secs_f64();

    let start = Instant::now();
    let mut current = init.clone();
    for _ in 0..iters {
        current = current.em_step(&samples, 1e-6)?.0;
    }
    let step_seconds = start.elapsed().as_secs_f64();

    let info = model.fit_info().ok_or("no fit info")?;
    println!(
        "{}",
        serde_json::json!({
            "n_samples": samples.n_samples(),
            "n_iter": info.n_iter,
            "fit_seconds": fit_seconds,
            "seconds_per_iter": fit_seconds / iters as f64,
            "em_step_seconds_per_iter": step_seconds / iters as f64,
            "mean_log_likelihood": info.log_likelihood,
        })
    );
    Ok(())
}
