//! Runs every chapter 2 experiment at its default size and prints one summary line each
//! with its wall time, for checking results and the time budget:
//! `cargo run --release -p help-lfd --example lfd_experiments [SEED]`.

use std::time::Instant;

use help_lfd::experiments::*;

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: Option<u64> = std::env::args().nth(1).map(|s| s.parse()).transpose()?;
    let total = Instant::now();

    let t = Instant::now();
    let mut p = MouseTaskParams::default();
    if let Some(s) = seed {
        p.seed = s;
    }
    let r = mouse_task(&p)?;
    for a in &r.arms {
        println!(
            "mouse-task          {} demos: success {:.0}%  mean file dist {:.2}  mean bin dist {:.2}",
            a.n_demonstrations,
            100.0 * a.success_rate,
            mean(&a.file_distance),
            mean(&a.bin_distance)
        );
    }
    println!("  time {:.2} s", t.elapsed().as_secs_f64());

    let t = Instant::now();
    let mut p = MousePerturbationParams::default();
    if let Some(s) = seed {
        p.seed = s;
    }
    let r = mouse_perturbation(&p)?;
    for s in &r.scenarios {
        println!(
            "mouse-perturbation  ({} demos) {}: success {:.0}%",
            s.n_demonstrations,
            s.name,
            100.0 * s.success_rate
        );
    }
    println!("  time {:.2} s", t.elapsed().as_secs_f64());

    let t = Instant::now();
    let mut p = ObstacleParams::default();
    if let Some(s) = seed {
        p.seed = s;
    }
    let r = obstacle_avoidance(&p)?;
    for h in &r.heights {
        let min = h.clearance.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "obstacle-avoidance  height {:>5}: success {:.0}%  min clearance {:.2}  mean clearance {:.2}",
            h.height,
            100.0 * h.success_rate,
            min,
            mean(&h.clearance)
        );
    }
    println!("  time {:.2} s", t.elapsed().as_secs_f64());

    let t = Instant::now();
    let mut p = GmmComponentsParams::default();
    if let Some(s) = seed {
        p.seed = s;
    }
    let r = gmm_components(&p)?;
    for a in &r.arms {
        println!(
            "gmm-components      {}: success {:.0}%  mean file dist {:.2}  mean bin dist {:.2}",
            a.label,
            100.0 * a.success_rate,
            a.mean_file_distance,
            a.mean_bin_distance
        );
    }
    println!("  BIC choice per frame {:?}", r.bic_choice);
    println!("  time {:.2} s", t.elapsed().as_secs_f64());

    let t = Instant::now();
    let mut p = NaoReachParams::default();
    if let Some(s) = seed {
        p.seed = s;
    }
    let r = nao_reach(&p)?;
    println!(
        "nao-reach           success {:.0}% (cartesian {:.0}%)  mean object dist {:.2} mm  mean target dist {:.2} mm  IK error mean {:.3} p95 {:.3} max {:.3} mm",
        100.0 * r.success_rate,
        100.0 * r.cartesian_success_rate,
        mean(&r.object_distance),
        mean(&r.target_distance),
        r.ik_error.mean,
        r.ik_error.p95,
        r.ik_error.max
    );
    println!("  time {:.2} s", t.elapsed().as_secs_f64());

    let t = Instant::now();
    let mut p = NaoObstacleParams::default();
    if let Some(s) = seed {
        p.seed = s;
    }
    let r = nao_obstacle(&p)?;
    for h in &r.heights {
        let min = h.clearance.iter().copied().fold(f64::INFINITY, f64::min);
        let cmin = h.cartesian_clearance.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "nao-obstacle        height {:>5} mm: success {:.0}%  min clearance {:.1} mm (cartesian {:.1})  mean {:.1}  mean goal dist {:.2}  IK error mean {:.3} max {:.3} mm",
            h.height,
            100.0 * h.success_rate,
            min,
            cmin,
            mean(&h.clearance),
            mean(&h.goal_distance),
            h.ik_error.mean,
            h.ik_error.max
        );
    }
    println!("  time {:.2} s", t.elapsed().as_secs_f64());

    println!("total {:.2} s", total.elapsed().as_secs_f64());
    Ok(())
}
