//! `helplab gmm fit`, `helplab lfd learn` and `helplab lfd reproduce`: help-lfd's GMM and task
//! model on the user's own files (DESIGN section 6). Demonstrations with `<object>_angle` columns
//! learn oriented frames; `lfd reproduce --object NAME=x,y@ANGLE` turns an object (radians).
//!
//! Reading and writing files happens here; the numerics are help-lfd's. Bad files are refused
//! with the line and column help-lfd reports, as bad input (exit status 2).

use crate::bad_input::bad_input;
use crate::files::write_atomic;
use help_lfd::{
    select_k, Alignment, Components, Demonstrations, EffectiveSamples, FrameKind, GaussianMixture, GmmParams,
    GmmRecord, Gmr, GmrCovariance, LearnParams, ModelKind, ReproduceParams, Samples, TaskModel, TaskModelRecord,
};
use rand::SeedableRng;
use std::path::Path;

/// How many components `gmm fit` uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ComponentChoice {
    /// A fixed K.
    Fixed(usize),
    /// K from 1 to `max` by BIC.
    Auto {
        /// The largest K tried.
        max: usize,
    },
}

impl std::str::FromStr for ComponentChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "auto" {
            return Ok(Self::Auto { max: 10 });
        }
        match s.parse::<usize>() {
            Ok(0) => Err("K = 0: use at least 1 component, or auto".into()),
            Ok(k) => Ok(Self::Fixed(k)),
            Err(_) => Err(format!("{s:?} is neither a number of components nor auto")),
        }
    }
}

/// Which task model `lfd learn` fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ModelChoice(pub ModelKind);

impl std::str::FromStr for ModelChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "per-frame" => Ok(Self(ModelKind::PerFrame)),
            "tp-gmm" => Ok(Self(ModelKind::TpGmm)),
            _ => Err(format!("{s:?} is not a task model: use per-frame (the thesis's) or tp-gmm")),
        }
    }
}

/// How `lfd learn` aligns demonstrations in time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlignmentChoice {
    /// Resampled to a common length on normalised time.
    Resample,
    /// Dynamic time warping onto the first demonstration.
    Dtw,
    /// The moments each demonstration is closest to an object lined up.
    Landmarks,
}

impl std::str::FromStr for AlignmentChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "resample" => Ok(Self::Resample),
            "dtw" => Ok(Self::Dtw),
            "landmarks" => Ok(Self::Landmarks),
            _ => Err(format!("{s:?} is not an alignment: use resample, dtw or landmarks")),
        }
    }
}

/// Settings of `gmm fit`.
#[derive(Debug, Clone)]
pub struct GmmFitOptions {
    /// Number of components.
    pub k: ComponentChoice,
    /// EM iterations at most.
    pub max_iter: usize,
    /// Stop when the mean log-likelihood changes by less than this.
    pub tol: f64,
    /// EM restarts from different k-means++ seeds; the best is kept.
    pub restarts: usize,
    /// Added to every covariance's diagonal.
    pub reg_covar: f64,
    /// The covariances' structure.
    pub covariance_type: help_lfd::CovarianceType,
    /// Seed of the k-means++ initialisation.
    pub seed: u64,
}

/// Reads a CSV of numeric columns with a header row, reporting the line and column of a bad value.
fn read_numeric_csv(path: &Path) -> anyhow::Result<Samples> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad_input(format!("cannot read {}: {e}; check the path", path.display())))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) =
        lines.next().ok_or_else(|| bad_input(format!("{} is empty: give a header row and samples", path.display())))?;
    let n_columns = header.split(',').count();
    // One flat buffer, parsed in place: no allocation per row or per cell.
    let mut values: Vec<f64> = Vec::with_capacity(text.len() / 8);
    for (index, line) in lines {
        let mut n_cells = 0;
        for (column, cell) in line.split(',').enumerate() {
            n_cells += 1;
            if column >= n_columns {
                continue;
            }
            let value: f64 = cell.trim().parse().map_err(|_| {
                bad_input(format!("{}:{}:{}: {:?} is not a number", path.display(), index + 1, column + 1, cell.trim()))
            })?;
            if !value.is_finite() {
                return Err(bad_input(format!(
                    "{}:{}:{}: {value} is not a finite number: remove or repair it",
                    path.display(),
                    index + 1,
                    column + 1
                )));
            }
            values.push(value);
        }
        if n_cells != n_columns {
            return Err(bad_input(format!(
                "{}:{}: {n_cells} columns where the header has {n_columns}",
                path.display(),
                index + 1,
            )));
        }
    }
    if values.is_empty() {
        return Err(bad_input(format!("{} has a header but no samples", path.display())));
    }
    Samples::new(n_columns, values).map_err(|e| bad_input(format!("{}: {e}", path.display())))
}

/// `helplab gmm fit`.
pub fn gmm_fit(data: &Path, options: &GmmFitOptions, out: Option<&Path>, as_json: bool) -> anyhow::Result<()> {
    let samples = read_numeric_csv(data)?;
    let template = GmmParams::new(match options.k {
        ComponentChoice::Fixed(k) => k,
        ComponentChoice::Auto { .. } => 1,
    })
    .max_iter(options.max_iter)
    .tol(options.tol)
    .reg_covar(options.reg_covar)
    .n_init(options.restarts)
    .covariance_type(options.covariance_type);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(options.seed);
    let (model, scores) = match options.k {
        ComponentChoice::Fixed(_) => {
            let valid = template.check().map_err(|e| bad_input(e.to_string()))?;
            (valid.fit(&samples, &mut rng).map_err(|e| bad_input(e.to_string()))?, Vec::new())
        }
        ComponentChoice::Auto { max } => {
            template.check().map_err(|e| bad_input(e.to_string()))?;
            let max = max.min(samples.n_samples());
            let selection = select_k(&samples, 1..=max, &template, EffectiveSamples::All, &mut rng)
                .map_err(|e| bad_input(e.to_string()))?;
            (selection.model, selection.scores)
        }
    };
    let record = model.to_record();
    let text = serde_json::to_string_pretty(&record)?;
    if let Some(path) = out {
        write_atomic(path, text.as_bytes())?;
    }
    if as_json {
        println!("{}", serde_json::to_string(&record)?);
    } else {
        println!(
            "{} components ({} covariances) on {} samples x {} dimensions: mean log-likelihood {:.6}, BIC {:.3}, {} iterations{}",
            record.weights.len(),
            record.covariance_type,
            samples.n_samples(),
            samples.n_dims(),
            record.log_likelihood.unwrap_or(f64::NAN),
            record.bic.unwrap_or(f64::NAN),
            record.n_iter,
            if record.converged { "" } else { " (not converged: raise --max-iter or --tol)" }
        );
        for (k, bic) in scores {
            println!("  K = {k}: BIC {bic:.3}");
        }
        if let Some(path) = out {
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(())
}

/// Reads demonstrations from CSV or (by extension) JSON.
fn read_demonstrations(path: &Path) -> anyhow::Result<Demonstrations> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad_input(format!("cannot read {}: {e}; check the path", path.display())))?;
    let parsed = if path.extension().is_some_and(|e| e == "json") {
        Demonstrations::from_json_str(&text)
    } else {
        Demonstrations::from_csv_str(&text)
    };
    parsed.map_err(|e| bad_input(format!("{}: {e}", path.display())))
}

/// `helplab lfd learn`.
pub fn lfd_learn(
    demos_path: &Path,
    out: &Path,
    components: Option<ComponentChoice>,
    alignment: Option<AlignmentChoice>,
    key_points: bool,
    isotropic_prior: bool,
    model: ModelChoice,
) -> anyhow::Result<()> {
    let demos = read_demonstrations(demos_path)?;
    // Demonstrations that give objects' orientations (`<object>_angle` columns) learn frames
    // that turn with the objects; without, the thesis's translation-only frames.
    let frame_kind = if demos.has_angles() { FrameKind::Oriented } else { FrameKind::Translation };
    let mut params = LearnParams { key_points, isotropic_prior, frame_kind, model: model.0, ..LearnParams::default() };
    let n_points = params.alignment.n_points();
    match components {
        Some(ComponentChoice::Fixed(k)) => params.components = Components::Fixed(k),
        // BIC, the thesis's rule, under the effective-sample cap (`Components::Bic`); the
        // leave-one-demonstration-out rule picked K = 1 on every seed of the mouse task, which
        // reproduces nothing (experiments/gmm-components.toml).
        Some(ComponentChoice::Auto { max }) => params.components = Components::Bic { min: 1, max },
        None => {}
    }
    match alignment {
        Some(AlignmentChoice::Resample) => params.alignment = Alignment::Resample { n_points },
        Some(AlignmentChoice::Dtw) => params.alignment = Alignment::Dtw { n_points },
        Some(AlignmentChoice::Landmarks) => params.alignment = Alignment::Landmarks { n_points },
        None => {}
    }
    let params = params.check().map_err(|e| bad_input(e.to_string()))?;
    let model = TaskModel::learn(&demos, &params).map_err(|e| bad_input(e.to_string()))?;
    write_atomic(out, model.to_json().as_bytes())?;
    // The joint TP-GMM has one K for all frames: its choice is said once.
    let joint = model.model_kind() == ModelKind::TpGmm;
    for frame in model.frames().iter().take(if joint { 1 } else { usize::MAX }) {
        if let Some(choice) = &frame.choice {
            let what = if joint { "the joint TP-GMM".to_string() } else { format!("frame {}", frame.object) };
            eprintln!("{}", describe_k_choice(&what, frame.gmm.n_components(), choice));
            if choice.cap_decided() {
                eprintln!(
                    "warning: {what}: the cap, not the data, decided K = {}: BIC's best K over the range is {} \
                     (samples along a demonstration are correlated; more demonstrations raise the cap)",
                    frame.gmm.n_components(),
                    choice.bic_k_uncapped().unwrap_or(0)
                );
            }
        }
    }
    let size = model.numbers_stored();
    let kind = match model.model_kind() {
        ModelKind::PerFrame => "per-frame".to_string(),
        ModelKind::TpGmm => format!("joint TP-GMM of K = {}", model.frames()[0].gmm.n_components()),
    };
    eprintln!(
        "learned a {kind} task model of {} demonstrations, {} dimensions, {} frames {}, {} numbers stored ({} in key points), {} free parameters: wrote {}",
        demos.len(),
        demos.dims(),
        match frame_kind {
            FrameKind::Oriented => "oriented",
            FrameKind::Translation => "translation-only",
        },
        model.object_names().join(", "),
        size.total(),
        size.key_points,
        size.parameters,
        out.display()
    );
    Ok(())
}

/// One line on what `--components auto` chose for a frame (`what`: "frame NAME", or the joint
/// TP-GMM): K, the samples BIC counted, the effective samples and the cap they allow, and the
/// range BIC scored.
fn describe_k_choice(what: &str, k: usize, choice: &help_lfd::KChoice) -> String {
    let range = match (choice.bic.first(), choice.bic.last()) {
        (Some(lo), Some(hi)) => format!("{}..{}", lo.0, hi.0),
        _ => "nothing".into(),
    };
    format!(
        "{what}: K = {k} by BIC over K = {range} on {} aligned samples; N_eff = {:.1} effective samples \
         cap K at {} (no more parameters than N_eff x {} numbers)",
        choice.n_samples, choice.n_effective, choice.max_k, choice.n_columns,
    )
}

/// Parses `x,y[,z]`.
pub fn parse_point(text: &str) -> Result<Vec<f64>, String> {
    let values: Result<Vec<f64>, _> = text.split(',').map(|v| v.trim().parse::<f64>()).collect();
    match values {
        Ok(v) if (2..=3).contains(&v.len()) && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(format!("{text:?} is not a point: write x,y or x,y,z with finite numbers")),
    }
}

/// `helplab lfd reproduce`.
pub fn lfd_reproduce(
    model_path: &Path,
    objects: &[String],
    start: Option<&str>,
    out: Option<&Path>,
) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(model_path)
        .map_err(|e| bad_input(format!("cannot read {}: {e}; check the path", model_path.display())))?;
    let model = TaskModel::from_json(&text).map_err(|e| bad_input(format!("{}: {e}", model_path.display())))?;
    let mut named: Vec<(String, Vec<f64>, f64)> = Vec::new();
    for spec in objects {
        let (name, place) =
            spec.split_once('=').ok_or_else(|| bad_input(format!("--object {spec:?}: write NAME=x,y[,z][@ANGLE]")))?;
        // An orientation in radians after `@` (0 without).
        let (point, angle) = match place.split_once('@') {
            Some((point, angle)) => {
                let angle: f64 = angle.trim().parse().ok().filter(|a: &f64| a.is_finite()).ok_or_else(|| {
                    bad_input(format!("--object {name}: {angle:?} is not an angle: give radians, e.g. @1.5708"))
                })?;
                (point, angle)
            }
            None => (place, 0.0),
        };
        let point = parse_point(point).map_err(|e| bad_input(format!("--object {name}: {e}")))?;
        named.push((name.to_string(), point, angle));
    }
    for (i, (name, ..)) in named.iter().enumerate() {
        if named[..i].iter().any(|m| &m.0 == name) {
            return Err(bad_input(format!("--object {name} is given twice: give each object once")));
        }
    }
    if model.frame_kind() == FrameKind::Translation {
        if let Some(spec) = objects.iter().find(|s| s.contains('@')) {
            return Err(bad_input(format!(
                "--object {spec}: the model's frames are translation-only and would ignore the angle: drop @ANGLE, \
                 or learn from demonstrations with <object>_angle columns (oriented frames)"
            )));
        }
    }
    let refs: Vec<(&str, &[f64])> = named.iter().map(|(n, p, _)| (n.as_str(), p.as_slice())).collect();
    let mut angles = vec![0.0; model.object_names().len()];
    for (name, _, angle) in &named {
        if let Some(i) = model.object_names().iter().position(|n| n == name) {
            angles[i] = *angle;
        }
    }
    let positions =
        model.object_positions(&refs).and_then(|p| p.with_angles(&angles)).map_err(|e| bad_input(e.to_string()))?;
    let start = match start {
        Some(text) => {
            let point = parse_point(text).map_err(|e| bad_input(format!("--start: {e}")))?;
            if point.len() != model.dims() {
                return Err(bad_input(format!(
                    "--start has {} values but the model is {}-dimensional",
                    point.len(),
                    model.dims()
                )));
            }
            point
        }
        None => {
            // Where the demonstrations started, relative to these objects: the fused target at t = 0.
            let mut buffers = model.new_buffers();
            let mut target = vec![0.0; model.dims()];
            let mut covariance = vec![0.0; model.dims() * model.dims()];
            model.fused_target(0.0, &positions, &mut buffers, &mut target, &mut covariance)?;
            target
        }
    };
    let reproduction = model
        .reproduce(&ReproduceParams::for_model(&model), &start, &positions)
        .map_err(|e| bad_input(e.to_string()))?;
    if !reproduction.settled {
        let (x, target) = (reproduction.positions.last(), reproduction.targets.last());
        let gap =
            x.zip(target).map_or(f64::NAN, |(x, t)| x.iter().zip(t).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt());
        eprintln!(
            "warning: the reproduction did not settle: after {} steps it is {gap:.6} from its final target \
             (settled = 0 in the CSV); are the objects and the start far outside the demonstrations' workspace?",
            reproduction.positions.len()
        );
    }
    let csv = reproduction.to_csv_string();
    match out {
        Some(path) => {
            write_atomic(path, csv.as_bytes())?;
            eprintln!("wrote {} steps to {}", reproduction.positions.len(), path.display());
        }
        None => print!("{csv}"),
    }
    Ok(())
}

/// Parses comma-separated numbers (`what` names them in the error).
fn parse_numbers(text: &str, what: &str) -> anyhow::Result<Vec<f64>> {
    text.split(',')
        .map(|v| {
            let x: f64 = v.trim().parse().map_err(|_| bad_input(format!("{what}: {:?} is not a number", v.trim())))?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(bad_input(format!("{what}: {x} is not finite")))
            }
        })
        .collect()
}

/// One query of `helplab gmr`: the conditional mean and both covariances (row-major).
#[derive(Debug, serde::Serialize)]
struct GmrQuery {
    at: Vec<f64>,
    mean: Vec<f64>,
    /// `sum h_k (S_k + (m_k - m)(m_k - m)^T)`.
    covariance_moment_matched: Vec<f64>,
    /// `sum h_k^2 S_k` (Calinon, Guenter and Billard 2007).
    covariance_sum_h2: Vec<f64>,
}

/// One model's answers (a `gmm fit` model, or one frame of a task model).
#[derive(Debug, serde::Serialize)]
struct GmrAnswers {
    frame: Option<String>,
    /// Which coordinates the answers are in: `data` (a `gmm fit` model's own columns),
    /// `object offset` (`x - o` along the world axes: a translation-only frame) or
    /// `object turned` (`R^T (x - o)` along the object's turned axes: an oriented frame).
    coordinates: &'static str,
    input_dims: Vec<usize>,
    output_dims: Vec<usize>,
    queries: Vec<GmrQuery>,
}

/// `helplab gmr`.
pub fn gmr(args: &crate::cli::GmrArgs) -> anyhow::Result<()> {
    let path = &args.model;
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad_input(format!("cannot read {}: {e}; check the path", path.display())))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad_input(format!("{}: not JSON: {e}", path.display())))?;
    // A task model has frames; a `gmm fit` model is one mixture.
    let (models, coordinates): (Vec<(Option<String>, GmmRecord)>, _) = if value.get("frames").is_some() {
        let record: TaskModelRecord = serde_json::from_value(value)
            .map_err(|e| bad_input(format!("{}: not an `lfd learn` model: {e}", path.display())))?;
        let coordinates = match record.frame_kind {
            FrameKind::Translation => "object offset",
            FrameKind::Oriented => "object turned",
        };
        (record.objects.into_iter().map(Some).zip(record.frames).collect(), coordinates)
    } else {
        let record: GmmRecord = serde_json::from_value(value)
            .map_err(|e| bad_input(format!("{}: not a `gmm fit` model: {e}", path.display())))?;
        (vec![(None, record)], "data")
    };
    let input_dims: Vec<usize> = args
        .input_dims
        .split(',')
        .map(|v| {
            v.trim().parse().map_err(|_| bad_input(format!("--in: {:?} is not a dimension (0, 1, ...)", v.trim())))
        })
        .collect::<anyhow::Result<_>>()?;
    let rows: Vec<Vec<f64>> =
        args.at.split(';').map(|row| parse_numbers(row, "--at")).collect::<anyhow::Result<_>>()?;
    if let Some(row) = rows.iter().find(|r| r.len() != input_dims.len()) {
        return Err(bad_input(format!(
            "--at: a row has {} values but --in names {} dimensions",
            row.len(),
            input_dims.len()
        )));
    }
    let mut answers = Vec::new();
    for (frame, record) in models {
        let name = frame.as_deref().map(|f| format!(" (frame {f:?})")).unwrap_or_default();
        let gmm =
            GaussianMixture::from_record(&record).map_err(|e| bad_input(format!("{}{name}: {e}", path.display())))?;
        let regression =
            Gmr::new(&gmm, &input_dims).map_err(|e| bad_input(format!("{}{name}: {e}", path.display())))?;
        let mut out = regression.new_output();
        let mut queries = Vec::new();
        for row in &rows {
            let mut ask = |rule| -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
                regression
                    .predict_into_with(row, rule, &mut out)
                    .map_err(|e| bad_input(format!("{}{name}: {e}", path.display())))?;
                Ok((out.mean.clone(), out.covariance.clone()))
            };
            let (mean, covariance_moment_matched) = ask(GmrCovariance::MomentMatched)?;
            let (_, covariance_sum_h2) = ask(GmrCovariance::IndependentComponents)?;
            queries.push(GmrQuery { at: row.clone(), mean, covariance_moment_matched, covariance_sum_h2 });
        }
        answers.push(GmrAnswers {
            frame,
            coordinates,
            input_dims: regression.input_dims().to_vec(),
            output_dims: regression.output_dims().to_vec(),
            queries,
        });
    }
    if args.json {
        println!("{}", serde_json::to_string(&serde_json::json!({ "models": answers }))?);
        return Ok(());
    }
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:.6}")).collect::<Vec<_>>().join(", ");
    for a in &answers {
        let frame = a.frame.as_deref().map(|f| format!("frame {f}: ")).unwrap_or_default();
        let coordinates = match a.coordinates {
            "object offset" => " (in x - o, the offset from the object along the world axes)",
            "object turned" => " (in R^T (x - o), the offset along the object's turned axes)",
            _ => "",
        };
        println!("{frame}dimensions {:?} given {:?}{coordinates}", a.output_dims, a.input_dims);
        for q in &a.queries {
            println!("  at [{}]: mean [{}]", list(&q.at), list(&q.mean));
            println!("    covariance, moment-matched [{}]", list(&q.covariance_moment_matched));
            println!("    covariance, sum h^2 S      [{}]", list(&q.covariance_sum_h2));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demonstrations_with_angle_columns_learn_oriented_frames_and_reproduce_turned_objects() {
        // Dock demonstrations written with a `dock_angle` column learn an oriented model; turned
        // by 1.25 radians with `@1.25`, the reproduction ends in the dock and its CSV
        // carries the angle; a bad angle is bad input.
        let dir = tempfile::tempdir().unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (demos, _) =
            help_lfd::tasks::dock::demonstrations(8, 0.1, &help_lfd::tasks::HumanMotion::default(), &mut rng);
        let (csv, model, path) = (dir.path().join("d.csv"), dir.path().join("m.json"), dir.path().join("p.csv"));
        std::fs::write(&csv, demos.to_csv_string()).unwrap();
        assert!(demos.to_csv_string().starts_with("demo,t,x,y,start_x,start_y,start_angle,dock_x,dock_y,dock_angle\n"));
        lfd_learn(&csv, &model, Some(ComponentChoice::Fixed(5)), None, false, false, ModelChoice::default()).unwrap();
        let text = std::fs::read_to_string(&model).unwrap();
        assert_eq!(TaskModel::from_json(&text).unwrap().frame_kind(), FrameKind::Oriented);
        let objects = ["start=20,20".to_string(), "dock=50,50@1.25".to_string()];
        lfd_reproduce(&model, &objects, Some("20,20"), Some(&path)).unwrap();
        let out = std::fs::read_to_string(&path).unwrap();
        assert!(out.lines().next().unwrap().ends_with("dock_x,dock_y,dock_angle,settled"));
        let last: Vec<f64> = out.lines().last().unwrap().split(',').map(|v| v.parse().unwrap()).collect();
        assert!(((last[3] - 50.0).hypot(last[4] - 50.0)) < 2.0, "ends at {:?}", &last[3..5]);
        assert_eq!(last[last.len() - 2..], [1.25, 1.0]);
        let bad = ["start=20,20".to_string(), "dock=50,50@north".to_string()];
        assert!(lfd_reproduce(&model, &bad, None, Some(&path)).is_err());
    }
}
