//! The command line of DESIGN section 6, as clap definitions (first stage: what the user typed).
//!
//! `main` turns these into runtime objects and dispatches to `commands`.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// helplab: run HELP's experiments, reproduce the thesis, solve and export its domains.
#[derive(Debug, Parser)]
#[command(name = "helplab", version, about, long_about = None)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the built-in experiments, one line each.
    List,
    /// Print a built-in experiment's TOML, to copy and edit.
    Show {
        /// The experiment's name.
        name: String,
    },
    /// Run one experiment (a built-in name or a TOML file).
    Run(RunArgs),
    /// Run every built-in experiment and write report.md, figures/ and results/.
    Reproduce(ReproduceArgs),
    /// Combine the shard files of `run --shard` or `reproduce --shard` into one run's outputs.
    Merge(MergeArgs),
    /// Solve a domain's true MDP exactly.
    #[command(after_help = crate::domains::listing())]
    Solve {
        /// The domain (see `helplab solve --help` for the names).
        domain: String,
        /// Discount factor (default: the domain's own).
        #[arg(long)]
        gamma: Option<f64>,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Gaussian mixture models on your own data.
    #[command(subcommand)]
    Gmm(GmmCommand),
    /// Learning by demonstration: learn a task model, reproduce it for new object positions.
    #[command(subcommand)]
    Lfd(LfdCommand),
    /// Gaussian mixture regression: the conditional mean and covariance of a model's other
    /// dimensions given values of some (a `gmm fit` model, or every frame of an `lfd learn` one).
    ///
    /// A task model's frame answers in its own coordinates, not the world's: `x - o`, the offset
    /// from the object along the world axes, for translation-only frames; `R^T (x - o)`, the
    /// offset along the object's turned axes, for oriented frames (map back with `o + R m` and
    /// `R S R^T`). Each answer's `coordinates` (JSON) or header line says which.
    Gmr(GmrArgs),
    /// Write a domain's tabular MDP as JSON.
    #[command(after_help = crate::domains::listing())]
    ExportMdp {
        /// The domain.
        domain: String,
        /// Output file (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The teaching studio: real people teach in a browser; every session is stored.
    Serve(ServeArgs),
    /// The studio's stored sessions: list, export, replay.
    #[command(subcommand)]
    Sessions(SessionsCommand),
    /// Open, pause or close a study's link (`/join/KEY`), also for a running server.
    #[command(subcommand)]
    Study(StudyCommand),
}

/// `helplab study open|pause|close`.
#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// The study link takes new participants.
    Open(StudyStateArgs),
    /// The study link says the study is paused (people who started carry on).
    Pause(StudyStateArgs),
    /// The study link says the study is over (people who started carry on).
    Close(StudyStateArgs),
}

/// Options of `helplab study open|pause|close`.
#[derive(Debug, Args)]
pub struct StudyStateArgs {
    /// The SQLite database.
    #[arg(long, default_value = "helplab.db")]
    pub db: PathBuf,
    /// The study's name (needed when the database holds more than one).
    #[arg(long)]
    pub name: Option<String>,
}

/// Options of `helplab serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Where to listen (loopback by default: the studio is for this machine).
    #[arg(long, default_value = "127.0.0.1:7878")]
    pub addr: std::net::SocketAddr,
    /// The SQLite database (created if missing).
    #[arg(long, default_value = "helplab.db")]
    pub db: PathBuf,
    /// A study file (TOML: name, optional consent, `[[conditions]]`); default: one condition per study.
    #[arg(long)]
    pub study: Option<PathBuf>,
    /// Serve every page, API and websocket under this path prefix (e.g. `/help`, behind a proxy
    /// that forwards `/help/...` unchanged); overrides the study file's `[server] base_path`.
    #[arg(long)]
    pub base_path: Option<String>,
    /// Write a new researcher token to this file (owner-only) instead of printing it, so that it
    /// never reaches a service's log (the systemd unit and the container use it).
    #[arg(long)]
    pub token_file: Option<PathBuf>,
}

/// `helplab sessions ...`.
#[derive(Debug, Subcommand)]
pub enum SessionsCommand {
    /// List the stored sessions, one line each.
    List {
        /// The SQLite database.
        #[arg(long, default_value = "helplab.db")]
        db: PathBuf,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Export a session's events as JSON lines or CSV.
    Export {
        /// The session's id (see `sessions list`).
        id: i64,
        /// The SQLite database.
        #[arg(long, default_value = "helplab.db")]
        db: PathBuf,
        /// What to print on stdout: jsonl or csv.
        #[arg(long, default_value = "jsonl")]
        format: String,
        /// Write DIR/session-ID.jsonl and DIR/session-ID.csv instead.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Performance against human interactions, by kind and condition, across participants
    /// (every session replayed from its log): CSV on stdout, or CSV, JSON and SVG figures in --out.
    Aggregate {
        /// The SQLite database.
        #[arg(long, default_value = "helplab.db")]
        db: PathBuf,
        /// Write DIR/aggregate.csv, DIR/aggregate.json, DIR/questionnaires.csv, DIR/by_position.csv
        /// and one DIR/aggregate-STUDY-KIND.svg per chart.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Make a new researcher token (the old one stops working, also for a running server) and print it.
    RotateToken {
        /// The SQLite database.
        #[arg(long, default_value = "helplab.db")]
        db: PathBuf,
    },
    /// Delete the participant of session ID: every session, event and answer of theirs (the file
    /// is vacuumed and its WAL truncated); a record that a deletion happened is kept.
    Delete {
        /// A session of the participant (see `sessions list`).
        id: i64,
        /// The SQLite database.
        #[arg(long, default_value = "helplab.db")]
        db: PathBuf,
    },
    /// Copy the database with SQLite's online backup (safe while `helplab serve` runs).
    Backup {
        /// The SQLite database.
        #[arg(long, default_value = "helplab.db")]
        db: PathBuf,
        /// The copy.
        #[arg(long)]
        out: PathBuf,
    },
    /// Write the study's tidy tables for analysis: DIR/participants.csv (one row per participant
    /// and condition), DIR/answers.csv (every answer) and DIR/codebook.csv.
    ExportStudy {
        /// The SQLite database.
        #[arg(long, default_value = "helplab.db")]
        db: PathBuf,
        /// The directory to write to.
        #[arg(long)]
        out: PathBuf,
    },
    /// Rebuild a session from its event log and print its metrics as JSON.
    Replay {
        /// The session's id.
        id: i64,
        /// The SQLite database.
        #[arg(long, default_value = "helplab.db")]
        db: PathBuf,
    },
}

/// Options of `helplab run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// A built-in experiment's name, or a path to a TOML file.
    pub experiment: String,
    /// Seeds per arm: a number (overrides the file), or `auto`: the file's count, and more for the
    /// arms of claims still undecided (doubling, up to the file's `max_seeds`). Default: the file's.
    #[arg(long, value_name = "N|auto")]
    pub seeds: Option<crate::sequential::Seeds>,
    /// First seed (overrides the file).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output folder for results/ and figures/.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Print the run summary as one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// No progress bar, no summary table.
    #[arg(long)]
    pub quiet: bool,
    /// Use the experiment's small `[quick]` settings.
    #[arg(long)]
    pub quick: bool,
    /// Override a value of the file, e.g. --set protocol.max_agent_steps=5000 or --set arms.rmax.agent.m=2.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Sharded runs.
    #[command(flatten)]
    pub sharding: ShardArgs,
}

/// Options of `helplab reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output folder: report.md, figures/*.svg, results/*.json.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Seeds per arm: `auto` (the default) starts at each file's count and gives the arms of
    /// claims still undecided more seeds (doubling, up to each file's `max_seeds`, every verdict
    /// at 5% split over the looks); a number fixes every experiment's seeds. `--quick` never adds.
    #[arg(long, value_name = "N|auto", default_value = "auto")]
    pub seeds: crate::sequential::Seeds,
    /// Small settings for every experiment (a smoke run in about a minute).
    #[arg(long)]
    pub quick: bool,
    /// Worker threads (default: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Sharded runs.
    #[command(flatten)]
    pub sharding: ShardArgs,
}

/// `--shard I/N` and `--continue DIR`, shared by `run` and `reproduce`.
#[derive(Debug, Args)]
pub struct ShardArgs {
    /// Run only shard I of N of the (experiment, arm, seed) jobs and write OUT/shards/NAME-I-of-N.json;
    /// `helplab merge` combines the shards (e.g. a Slurm job array: --shard $SLURM_ARRAY_TASK_ID/N).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<crate::shard::Shard>,
    /// With --shard: run the extra seeds of the next look of `--seeds auto`, as the `helplab merge`
    /// whose --out folder this is asked (its next-look.json).
    #[arg(long = "continue", value_name = "MERGE_DIR", requires = "shard")]
    pub continue_from: Option<PathBuf>,
}

/// Options of `helplab merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shards' output folders (each holding shards/), or shard files.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output folder: report.md, figures/*.svg, results/*.json.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

/// `helplab gmm ...`.
#[derive(Debug, Subcommand)]
pub enum GmmCommand {
    /// Fit a GMM (k-means++ then EM; full covariances unless --covariance-type says otherwise) to
    /// a CSV of numeric columns with a header.
    Fit {
        /// The data: one sample a row, numeric columns only, a header row.
        data: PathBuf,
        /// Number of components, or `auto` to choose 1..10 by BIC (never a K with more
        /// parameters than the samples' numbers).
        #[arg(long)]
        k: crate::commands::lfd::ComponentChoice,
        /// EM iterations at most.
        #[arg(long, default_value_t = 200)]
        max_iter: usize,
        /// Stop when the mean log-likelihood changes by less than this.
        #[arg(long, default_value_t = 1e-4)]
        tol: f64,
        /// EM restarts; the best log-likelihood is kept.
        #[arg(long, default_value_t = 3)]
        restarts: usize,
        /// Added to every covariance's diagonal (keeps components from collapsing).
        #[arg(long, default_value_t = 1e-6)]
        reg_covar: f64,
        /// The covariances' structure, as scikit-learn names it: full (each component its own),
        /// tied (one shared by all), diag (each its own diagonal) or spherical (each a single
        /// variance). BIC counts the parameters of the type.
        #[arg(long, value_name = "full|tied|diag|spherical", default_value = "full")]
        covariance_type: help_lfd::CovarianceType,
        /// Seed of the initialisation.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Write the model JSON here.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the model as one JSON document on stdout.
        #[arg(long)]
        json: bool,
    },
}

/// `helplab gmr MODEL.json --in DIMS --at VALUES`.
#[derive(Debug, clap::Args)]
pub struct GmrArgs {
    /// A model written by `gmm fit --out` or by `lfd learn` (each of its frames is queried).
    pub model: std::path::PathBuf,
    /// The input dimensions, comma separated (0-based; a task model's frames have time as 0).
    #[arg(long = "in", value_name = "DIMS", allow_hyphen_values = true)]
    pub input_dims: String,
    /// The query rows: values of the input dimensions, comma separated, rows separated by `;`
    /// (e.g. `0,0.5;1,-2`).
    #[arg(long, value_name = "VALUES", allow_hyphen_values = true)]
    pub at: String,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `helplab lfd ...`.
#[derive(Debug, Subcommand)]
pub enum LfdCommand {
    /// Learn a task model from demonstrations (CSV, or JSON by extension).
    Learn {
        /// The demonstrations.
        demos: PathBuf,
        /// Where to write the model.
        #[arg(long, default_value = "task-model.json")]
        out: PathBuf,
        /// Gaussian components per object frame (default 3), or `auto` to choose 1..10 by BIC
        /// under a cap from the effective sample count (stderr says, per frame, the K chosen,
        /// N_eff and the cap, and warns when the cap decided).
        #[arg(long)]
        components: Option<crate::commands::lfd::ComponentChoice>,
        /// Temporal alignment: `resample`, `dtw` or `landmarks` (default landmarks).
        #[arg(long)]
        alignment: Option<crate::commands::lfd::AlignmentChoice>,
        /// Also learn key points (the start, the end and each landmark) per frame: not the
        /// thesis's model, and about 400 numbers per key point (see help-lfd `LearnParams::key_points`).
        #[arg(long)]
        key_points: bool,
        /// Pull each frame's covariance towards round, by the weight of one demonstration, before
        /// the frames are multiplied (not the thesis's model; see help-lfd
        /// `LearnParams::isotropic_prior`): with few straight, hand-drawn demonstrations a frame
        /// can look a few units wide across a line through its object, and two such frames
        /// multiply to where their lines cross, far from anything demonstrated.
        #[arg(long)]
        isotropic_prior: bool,
        /// The task model: `per-frame` (default, the thesis's: one GMM per object frame, the
        /// frames' GMR outputs multiplied) or `tp-gmm` (pbdlib's task-parameterised GMM: one
        /// mixture fitted jointly over every frame, multiplied per component for the objects'
        /// poses before GMR; `--components K` (default 3) or `auto`, BIC on the joint
        /// likelihood under the same cap; no `--key-points` or `--isotropic-prior`).
        #[arg(long, value_name = "per-frame|tp-gmm")]
        model: Option<crate::commands::lfd::ModelChoice>,
    },
    /// Reproduce a learned task for objects at new positions; writes the trajectory as CSV
    /// (its `settled` column is 1 when the path settled on its final target; a warning on
    /// stderr says when it did not). Coordinates must lie within ±1e9.
    Reproduce {
        /// The model written by `lfd learn`.
        model: PathBuf,
        /// An object's position, `NAME=x,y[,z]`, turned by `@ANGLE` radians for a model with oriented
        /// frames (`NAME=x,y@1.57`; refused for translation-only ones); give every object the
        /// model knows, once.
        #[arg(long = "object", value_name = "NAME=x,y[,z][@ANGLE]", allow_hyphen_values = true)]
        objects: Vec<String>,
        /// Start position `x,y[,z]` (default: where the demonstrations started relative to the
        /// objects); negative values as typed, e.g. `--start -150,-150`.
        #[arg(long, allow_hyphen_values = true)]
        start: Option<String>,
        /// Write the trajectory here (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}
