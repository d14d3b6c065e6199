//! Demonstrations: the data a person gives, their CSV and JSON file formats, and their
//! temporal alignment (resampling on normalised time, or DTW). `task` learns from the
//! aligned form; `tasks` generates demonstrations from simulated demonstrators.
//!
//! ## CSV format
//!
//! A header row, then one sample a row:
//!
//! ```text
//! demo,t,x,y[,z][,<object>_x,<object>_y[,<object>_z][,<object>_angle]]...
//! ```
//!
//! * `demo`: the demonstration's id (any text without a comma); rows of one demonstration
//!   need not be adjacent, they are kept in file order.
//! * `t`: time in any unit, strictly increasing within a demonstration.
//! * `x,y[,z]`: the demonstrator's position (2 or 3 dimensions).
//! * per object, one column per dimension named `<object>_x`, `<object>_y`(, `<object>_z`):
//!   its position at that sample, so objects may move during a demonstration.
//! * optionally, right after an object's position columns, `<object>_angle`: its orientation
//!   at that sample in radians, counter-clockwise from the x axis (in 3D, a turn of the x-y
//!   plane about z). An object without the column has angle 0 at every sample, so files
//!   written before orientations existed read as they always did. Oriented object frames
//!   ([`crate::task::FrameKind::Oriented`]) learn in the object's turned coordinates.
//!
//! Every value must be a finite number within `±1e9` ([`COORDINATE_LIMIT`]: squared
//! distances and covariances of such values stay far from overflow, and their sums keep
//! sub-unit precision) and every demonstration needs at least 2 samples.
//! The first bad value is reported with its 1-based line and column.
//!
//! ## JSON format
//!
//! The same content:
//!
//! ```json
//! {"dims": 2, "objects": ["file", "bin"],
//!  "demonstrations": [{"id": "1", "samples": [
//!     {"t": 0.0, "position": [10, 20], "objects": {"file": [50, 50], "bin": [90, 10]},
//!      "orientations": {"bin": 1.5708}}]}]}
//! ```
//!
//! `orientations` is optional and may name any of the objects, with its angle in radians as
//! in the CSV format; an object it does not name has angle 0 (a sample without it, all 0).
//!
//! Syntax and type errors carry serde_json's line and column; content errors (a wrong
//! number of coordinates, a missing object, too few samples) name the place by its path,
//! e.g. `demonstrations[1].samples[4].position`.

use std::collections::BTreeMap;

use thiserror::Error;

/// The largest magnitude of any value (time, coordinate, angle) a demonstration, an object
/// position or a start may have: `1e9`. Rescale the units of larger data.
pub const COORDINATE_LIMIT: f64 = 1e9;

/// Why demonstrations were refused or could not be aligned.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DemoError {
    /// A bad value in a CSV or JSON file, with its 1-based line and column.
    #[error("line {line}, column {column}: {problem}")]
    At {
        /// 1-based line.
        line: usize,
        /// 1-based column (CSV: field number; JSON: character).
        column: usize,
        /// What is wrong and what to do.
        problem: String,
    },
    /// A bad value in a JSON document, by its path.
    #[error("{path}: {problem}")]
    InJson {
        /// Where, e.g. `demonstrations[0].samples[3].position`.
        path: String,
        /// What is wrong and what to do.
        problem: String,
    },
    /// A bad demonstration built in code.
    #[error("demonstration {demo}: {problem}")]
    Invalid {
        /// Index of the demonstration.
        demo: usize,
        /// What is wrong and what to do.
        problem: String,
    },
    /// Nothing to learn from, or a bad setting.
    #[error("{0}")]
    Setting(String),
}

/// One demonstration: times, positions and object positions, stored flat.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// The id from the file (or given by a simulator).
    pub id: String,
    /// Sample times, strictly increasing.
    pub times: Vec<f64>,
    /// Positions, `n_samples x dims`, row-major.
    pub positions: Vec<f64>,
    /// Object positions, `n_samples x n_objects x dims`, row-major.
    pub objects: Vec<f64>,
}

/// A checked, non-empty set of demonstrations in 2 or 3 dimensions with named objects, and
/// the objects' orientations.
///
/// The orientations are kept here, beside the [`Demonstration`]s rather than in them, so code
/// that builds demonstrations without orientations needs no change: every angle is 0 until
/// [`Demonstrations::with_angles`] (or a file's `<object>_angle` columns) gives them.
///
/// **Invariant:** at least one demonstration; each has at least 2 samples with strictly
/// increasing finite times; all values finite; every buffer has the right length.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstrations {
    dims: usize,
    object_names: Vec<String>,
    demos: Vec<Demonstration>,
    /// Per demonstration, each object's angle at each sample, `n_samples x n_objects`.
    angles: Vec<Vec<f64>>,
    /// Per object, whether its orientation was given (written back out as `<object>_angle`).
    has_angle: Vec<bool>,
}

impl Demonstrations {
    /// Checks and wraps demonstrations made in code.
    pub fn new(dims: usize, object_names: Vec<String>, demos: Vec<Demonstration>) -> Result<Self, DemoError> {
        if !(2..=3).contains(&dims) {
            return Err(DemoError::Setting(format!("positions have {dims} dimensions: use 2 (x, y) or 3 (x, y, z)")));
        }
        if demos.is_empty() {
            return Err(DemoError::Setting("no demonstrations: give at least one".into()));
        }
        for (name_idx, name) in object_names.iter().enumerate() {
            if name.is_empty() || object_names[..name_idx].contains(name) {
                return Err(DemoError::Setting(format!(
                    "object name {name:?} is empty or repeated: give each object a distinct name"
                )));
            }
        }
        let n_obj = object_names.len();
        for (i, d) in demos.iter().enumerate() {
            let n = d.times.len();
            let bad = |problem: String| DemoError::Invalid { demo: i, problem };
            if n < 2 {
                return Err(bad(format!("has {n} samples: a demonstration needs at least 2")));
            }
            if d.positions.len() != n * dims || d.objects.len() != n * n_obj * dims {
                return Err(bad("positions or object positions do not match the number of samples".into()));
            }
            if d.times.iter().chain(&d.positions).chain(&d.objects).any(|v| !v.is_finite()) {
                return Err(bad("contains a value that is not finite".into()));
            }
            if let Some(v) = d.times.iter().chain(&d.positions).chain(&d.objects).find(|v| v.abs() > COORDINATE_LIMIT) {
                return Err(bad(format!(
                    "the value {v:e} is out of range: values must lie within ±{COORDINATE_LIMIT:e}; rescale the units"
                )));
            }
            if let Some(j) = d.times.windows(2).position(|w| w[1] <= w[0]) {
                return Err(bad(format!(
                    "time does not increase at sample {}: times must be strictly increasing",
                    j + 1
                )));
            }
        }
        let angles = demos.iter().map(|d| vec![0.0; d.times.len() * n_obj]).collect();
        Ok(Self { dims, has_angle: vec![false; n_obj], object_names, demos, angles })
    }

    /// The same demonstrations with every object's orientation given: per demonstration,
    /// `n_samples x n_objects` angles in radians (counter-clockwise from the x axis; in 3D
    /// about z), row-major as the object positions are.
    pub fn with_angles(self, angles: Vec<Vec<f64>>) -> Result<Self, DemoError> {
        let has_angle = vec![true; self.object_names.len()];
        self.with_angles_of(angles, has_angle)
    }

    /// [`Demonstrations::with_angles`] where only the objects flagged in `has_angle` were given
    /// one (the others' angles must be 0).
    fn with_angles_of(mut self, angles: Vec<Vec<f64>>, has_angle: Vec<bool>) -> Result<Self, DemoError> {
        let n_obj = self.object_names.len();
        if angles.len() != self.demos.len() {
            return Err(DemoError::Setting(format!(
                "angles for {} demonstrations where there are {}: give one list per demonstration",
                angles.len(),
                self.demos.len()
            )));
        }
        for (i, (d, a)) in self.demos.iter().zip(&angles).enumerate() {
            let bad = |problem: String| DemoError::Invalid { demo: i, problem };
            if a.len() != d.times.len() * n_obj {
                return Err(bad(format!(
                    "has {} angles: give one per object per sample ({} x {n_obj})",
                    a.len(),
                    d.times.len()
                )));
            }
            if a.iter().any(|v| !v.is_finite()) {
                return Err(bad("an object angle is not finite".into()));
            }
            if a.iter().any(|v| v.abs() > COORDINATE_LIMIT) {
                return Err(bad(format!(
                    "an object angle is out of range: angles must lie within ±{COORDINATE_LIMIT:e}"
                )));
            }
        }
        self.angles = angles;
        self.has_angle = has_angle;
        Ok(self)
    }

    /// Angles of demonstration `demo`'s objects, `n_samples x n_objects`, in radians.
    pub fn angles(&self, demo: usize) -> &[f64] {
        &self.angles[demo]
    }

    /// Whether any object's orientation was given (by [`Demonstrations::with_angles`] or an
    /// `<object>_angle` column); without, every angle is 0.
    pub fn has_angles(&self) -> bool {
        self.has_angle.iter().any(|h| *h)
    }

    /// Position dimensions (2 or 3).
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Object names, in column order.
    pub fn object_names(&self) -> &[String] {
        &self.object_names
    }

    /// The demonstrations.
    pub fn demos(&self) -> &[Demonstration] {
        &self.demos
    }

    /// Number of demonstrations.
    pub fn len(&self) -> usize {
        self.demos.len()
    }

    /// Always false (the set is non-empty by construction); for clippy's `len` rule.
    pub fn is_empty(&self) -> bool {
        self.demos.is_empty()
    }

    /// Parses the CSV format of the module documentation.
    pub fn from_csv_str(text: &str) -> Result<Self, DemoError> {
        Self::from_csv_reader(text.as_bytes())
    }

    /// Parses the CSV format from any reader.
    pub fn from_csv_reader<R: std::io::Read>(reader: R) -> Result<Self, DemoError> {
        let mut rdr =
            csv::ReaderBuilder::new().has_headers(false).flexible(true).trim(csv::Trim::All).from_reader(reader);
        let mut records = rdr.records();
        let header = match records.next() {
            None => return Err(at(1, 1, "the file is empty: it needs a header row `demo,t,x,y[,z][,<object>_x,...]`")),
            Some(r) => r.map_err(csv_error)?,
        };
        let (dims, object_names, has_angle) = parse_header(&header)?;
        let n_obj = object_names.len();
        let width = 2 + dims * (1 + n_obj) + has_angle.iter().filter(|h| **h).count();
        let mut order: Vec<String> = Vec::new();
        let mut by_id: BTreeMap<String, (usize, Demonstration)> = BTreeMap::new();
        let mut angles_by_id: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for record in records {
            let record = record.map_err(csv_error)?;
            let line = record.position().map_or(0, |p| p.line() as usize);
            if record.len() == 1 && record.get(0).is_some_and(|f| f.is_empty()) {
                continue;
            }
            if record.len() < width {
                return Err(at(
                    line,
                    record.len() + 1,
                    &format!("missing column: the header has {width} columns, this row {}", record.len()),
                ));
            }
            if record.len() > width {
                return Err(at(
                    line,
                    width + 1,
                    &format!("extra column: the header has {width} columns, this row {}", record.len()),
                ));
            }
            let id = record.get(0).unwrap_or_default().to_string();
            if id.is_empty() {
                return Err(at(line, 1, "empty demonstration id: give every row a demo id"));
            }
            let mut values = Vec::with_capacity(width - 1);
            for col in 1..width {
                let text = record.get(col).unwrap_or_default();
                let v: f64 = text.parse().map_err(|_| at(line, col + 1, &format!("{text:?} is not a number")))?;
                if !v.is_finite() {
                    return Err(at(
                        line,
                        col + 1,
                        &format!("{text} is not finite: every value must be a finite number"),
                    ));
                }
                if v.abs() > COORDINATE_LIMIT {
                    return Err(at(
                        line,
                        col + 1,
                        &format!(
                            "{text} is out of range: values must lie within ±{COORDINATE_LIMIT:e}; rescale the units"
                        ),
                    ));
                }
                values.push(v);
            }
            let entry = by_id.entry(id.clone()).or_insert_with(|| {
                order.push(id.clone());
                (line, Demonstration { id: id.clone(), times: vec![], positions: vec![], objects: vec![] })
            });
            let demo = &mut entry.1;
            if let Some(&last) = demo.times.last() {
                if values[0] <= last {
                    return Err(at(line, 2, &format!("time {} does not increase (previous sample of demo {id:?} is at {last}): sort the samples by time", values[0])));
                }
            }
            demo.times.push(values[0]);
            demo.positions.extend_from_slice(&values[1..1 + dims]);
            let angles = angles_by_id.entry(id.clone()).or_default();
            let mut col = 1 + dims;
            for has in &has_angle {
                demo.objects.extend_from_slice(&values[col..col + dims]);
                col += dims;
                if *has {
                    angles.push(values[col]);
                    col += 1;
                } else {
                    angles.push(0.0);
                }
            }
        }
        if order.is_empty() {
            return Err(at(2, 1, "no samples after the header: add one row per sample"));
        }
        let mut demos = Vec::with_capacity(order.len());
        for id in order {
            let (first_line, demo) = by_id.remove(&id).expect("id was inserted");
            if demo.times.len() < 2 {
                return Err(at(
                    first_line,
                    1,
                    &format!(
                        "demonstration {id:?} has only {} sample: each demonstration needs at least 2",
                        demo.times.len()
                    ),
                ));
            }
            demos.push(demo);
        }
        let angles = demos.iter().map(|d| angles_by_id.remove(&d.id).unwrap_or_default()).collect();
        Self::new(dims, object_names, demos)?.with_angles_of(angles, has_angle)
    }

    /// Parses the JSON format of the module documentation.
    pub fn from_json_str(text: &str) -> Result<Self, DemoError> {
        let doc: JsonDemos = serde_json::from_str(text).map_err(|e| DemoError::At {
            line: e.line(),
            column: e.column(),
            problem: e.to_string(),
        })?;
        let dims = doc.dims;
        if !(2..=3).contains(&dims) {
            return Err(DemoError::InJson { path: "dims".into(), problem: format!("{dims} dimensions: use 2 or 3") });
        }
        let mut demos = Vec::with_capacity(doc.demonstrations.len());
        let mut angles = Vec::with_capacity(doc.demonstrations.len());
        let mut has_angle = vec![false; doc.objects.len()];
        for (i, d) in doc.demonstrations.iter().enumerate() {
            if d.samples.len() < 2 {
                return Err(DemoError::InJson {
                    path: format!("demonstrations[{i}].samples"),
                    problem: format!("{} samples: each demonstration needs at least 2", d.samples.len()),
                });
            }
            let mut demo = Demonstration { id: d.id.clone(), times: vec![], positions: vec![], objects: vec![] };
            let mut demo_angles = Vec::with_capacity(d.samples.len() * doc.objects.len());
            for (j, s) in d.samples.iter().enumerate() {
                let path = format!("demonstrations[{i}].samples[{j}]");
                if s.position.len() != dims {
                    return Err(DemoError::InJson {
                        path: format!("{path}.position"),
                        problem: format!("{} coordinates where dims is {dims}", s.position.len()),
                    });
                }
                if let Some(&last) = demo.times.last() {
                    if s.t <= last {
                        return Err(DemoError::InJson {
                            path: format!("{path}.t"),
                            problem: "time does not increase: sort the samples by time".into(),
                        });
                    }
                }
                demo.times.push(s.t);
                demo.positions.extend_from_slice(&s.position);
                for name in &doc.objects {
                    let p = s.objects.get(name).ok_or_else(|| DemoError::InJson {
                        path: format!("{path}.objects"),
                        problem: format!("object {name:?} is missing: give every object's position at every sample"),
                    })?;
                    if p.len() != dims {
                        return Err(DemoError::InJson {
                            path: format!("{path}.objects.{name}"),
                            problem: format!("{} coordinates where dims is {dims}", p.len()),
                        });
                    }
                    demo.objects.extend_from_slice(p);
                }
                if let Some(extra) = s.objects.keys().find(|k| !doc.objects.contains(k)) {
                    return Err(DemoError::InJson {
                        path: format!("{path}.objects.{extra}"),
                        problem: "object not listed in \"objects\": add it there or remove it".into(),
                    });
                }
                if let Some(extra) = s.orientations.keys().find(|k| !doc.objects.contains(k)) {
                    return Err(DemoError::InJson {
                        path: format!("{path}.orientations.{extra}"),
                        problem: "object not listed in \"objects\": add it there or remove it".into(),
                    });
                }
                for (o, name) in doc.objects.iter().enumerate() {
                    let angle = s.orientations.get(name).copied();
                    if angle.is_some_and(|a| !a.is_finite()) {
                        return Err(DemoError::InJson {
                            path: format!("{path}.orientations.{name}"),
                            problem: "the angle is not finite: give radians as a finite number".into(),
                        });
                    }
                    has_angle[o] |= angle.is_some();
                    demo_angles.push(angle.unwrap_or(0.0));
                }
            }
            demos.push(demo);
            angles.push(demo_angles);
        }
        Self::new(dims, doc.objects, demos)?.with_angles_of(angles, has_angle)
    }

    /// Writes the CSV format.
    pub fn to_csv_string(&self) -> String {
        let axes = ["x", "y", "z"];
        let mut out = String::from("demo,t");
        for a in &axes[..self.dims] {
            out.push(',');
            out.push_str(a);
        }
        for (name, has) in self.object_names.iter().zip(&self.has_angle) {
            for a in &axes[..self.dims] {
                out.push_str(&format!(",{name}_{a}"));
            }
            if *has {
                out.push_str(&format!(",{name}_angle"));
            }
        }
        out.push('\n');
        let n_obj = self.object_names.len();
        for (d, angles) in self.demos.iter().zip(&self.angles) {
            for (j, t) in d.times.iter().enumerate() {
                out.push_str(&format!("{},{t}", d.id));
                for v in &d.positions[j * self.dims..(j + 1) * self.dims] {
                    out.push_str(&format!(",{v}"));
                }
                for o in 0..n_obj {
                    let base = (j * n_obj + o) * self.dims;
                    for v in &d.objects[base..base + self.dims] {
                        out.push_str(&format!(",{v}"));
                    }
                    if self.has_angle[o] {
                        out.push_str(&format!(",{}", angles[j * n_obj + o]));
                    }
                }
                out.push('\n');
            }
        }
        out
    }

    /// Writes the JSON format.
    pub fn to_json_string(&self) -> String {
        let dims = self.dims;
        let doc = JsonDemos {
            dims,
            objects: self.object_names.clone(),
            demonstrations: self
                .demos
                .iter()
                .zip(&self.angles)
                .map(|(d, angles)| JsonDemo {
                    id: d.id.clone(),
                    samples: (0..d.times.len())
                        .map(|j| JsonSample {
                            t: d.times[j],
                            position: d.positions[j * dims..(j + 1) * dims].to_vec(),
                            objects: self
                                .object_names
                                .iter()
                                .enumerate()
                                .map(|(o, name)| {
                                    let base = (j * self.object_names.len() + o) * dims;
                                    (name.clone(), d.objects[base..base + dims].to_vec())
                                })
                                .collect(),
                            orientations: self
                                .object_names
                                .iter()
                                .enumerate()
                                .filter(|(o, _)| self.has_angle[*o])
                                .map(|(o, name)| (name.clone(), angles[j * self.object_names.len() + o]))
                                .collect(),
                        })
                        .collect(),
                })
                .collect(),
        };
        serde_json::to_string(&doc).expect("demonstrations serialise")
    }
}

fn at(line: usize, column: usize, problem: &str) -> DemoError {
    DemoError::At { line, column, problem: problem.to_string() }
}

fn csv_error(e: csv::Error) -> DemoError {
    let line = e.position().map_or(0, |p| p.line() as usize);
    at(line, 1, &format!("unreadable CSV ({e}): save the file as plain UTF-8 text"))
}

fn parse_header(header: &csv::StringRecord) -> Result<(usize, Vec<String>, Vec<bool>), DemoError> {
    let fields: Vec<&str> = header.iter().collect();
    let expect = |col: usize, name: &str| -> Result<(), DemoError> {
        match fields.get(col) {
            Some(f) if f.eq_ignore_ascii_case(name) => Ok(()),
            Some(f) => Err(at(
                1,
                col + 1,
                &format!(
                    "header column {} is {f:?}, expected {name:?}: the header is demo,t,x,y[,z][,<object>_x,...]",
                    col + 1
                ),
            )),
            None => Err(at(
                1,
                col + 1,
                &format!("missing header column {name:?}: the header is demo,t,x,y[,z][,<object>_x,...]"),
            )),
        }
    };
    expect(0, "demo")?;
    expect(1, "t")?;
    expect(2, "x")?;
    expect(3, "y")?;
    let dims = if fields.get(4).is_some_and(|f| f.eq_ignore_ascii_case("z")) { 3 } else { 2 };
    let axes = ["x", "y", "z"];
    let order = if dims == 3 { ",z" } else { "" };
    let mut names = Vec::new();
    let mut has_angle = Vec::new();
    // Each object: its position columns, then optionally its angle.
    let mut col = 2 + dims;
    while col < fields.len() {
        let name = fields[col]
            .strip_suffix("_x")
            .filter(|n| !n.is_empty())
            .ok_or_else(|| at(1, col + 1, &format!("object column {:?} should be named <object>_x", fields[col])))?;
        for a in 1..dims {
            let want = format!("{name}_{}", axes[a]);
            match fields.get(col + a) {
                Some(f) if *f == want => {}
                Some(f) => {
                    return Err(at(
                        1,
                        col + a + 1,
                        &format!(
                            "column {f:?} should be {want:?}: give each object's columns together, in x,y{order} order"
                        ),
                    ))
                }
                None => {
                    return Err(at(
                        1,
                        col + a + 1,
                        &format!(
                            "object columns come in groups of {dims} (<object>_x,<object>_y{}): {want:?} is missing",
                            if dims == 3 { ",<object>_z" } else { "" }
                        ),
                    ))
                }
            }
        }
        if names.iter().any(|n: &String| n == name) {
            return Err(at(1, col + 1, &format!("object {name:?} appears twice: give each object once")));
        }
        col += dims;
        let angle = fields.get(col).is_some_and(|f| *f == format!("{name}_angle"));
        if angle {
            col += 1;
        }
        names.push(name.to_string());
        has_angle.push(angle);
    }
    Ok((dims, names, has_angle))
}

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonDemos {
    dims: usize,
    #[serde(default)]
    objects: Vec<String>,
    demonstrations: Vec<JsonDemo>,
}

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonDemo {
    id: String,
    samples: Vec<JsonSample>,
}

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonSample {
    t: f64,
    position: Vec<f64>,
    #[serde(default)]
    objects: BTreeMap<String, Vec<f64>>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    orientations: BTreeMap<String, f64>,
}

/// How demonstrations are brought to a common length and timing.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Alignment {
    /// Linear resampling of each demonstration to `n_points` samples on normalised time
    /// `s = (t - t_first) / (t_last - t_first)` in `[0, 1]`.
    Resample {
        /// Samples per aligned demonstration (>= 2).
        n_points: usize,
    },
    /// Resampling as above, then dynamic time warping of every demonstration onto the
    /// first one. DTW compares progress profiles (the fraction of the demonstration's path
    /// length covered so far), which do not depend on where the objects were, so pauses
    /// and bursts line up; each reference sample gets the mean of the samples matched to it.
    Dtw {
        /// Samples per aligned demonstration (>= 2).
        n_points: usize,
    },
    /// Landmark registration (piecewise-linear time warping, as in functional data
    /// analysis, Ramsay & Silverman 2005, ch. 7), then resampling. A demonstration's
    /// landmark for an object is the moment it is closest to it: the middle of the samples
    /// within 1% of the demonstration's path length of the closest distance, so a pause at
    /// a grasp counts by its middle. Landmarks of an object are used when they lie strictly
    /// inside every demonstration (not at its first or last 2%) and in the same order as
    /// the other objects' in every demonstration; each demonstration's time is then warped
    /// piecewise linearly so its landmarks fall on their mean normalised times. The moments
    /// a task's constraints are tight (grasping the File, passing over the obstacle) then
    /// line up across demonstrations, so each frame's mixture is tight there. Without a
    /// usable landmark this is plain resampling.
    Landmarks {
        /// Samples per aligned demonstration (>= 2).
        n_points: usize,
    },
}

impl Alignment {
    /// Samples per aligned demonstration.
    pub fn n_points(&self) -> usize {
        match *self {
            Alignment::Resample { n_points } | Alignment::Dtw { n_points } | Alignment::Landmarks { n_points } => {
                n_points
            }
        }
    }
}

/// Demonstrations of a common length on normalised time.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AlignedDemonstrations {
    /// Position dimensions.
    pub dims: usize,
    /// Object names.
    pub object_names: Vec<String>,
    /// Normalised times `j / (n_points - 1)`.
    pub times: Vec<f64>,
    /// Per demonstration, positions `n_points x dims`, row-major.
    pub positions: Vec<Vec<f64>>,
    /// Per demonstration, object positions `n_points x n_objects x dims`, row-major.
    pub objects: Vec<Vec<f64>>,
    /// Per demonstration, object angles `n_points x n_objects` in radians, unwrapped along
    /// each demonstration (so they may leave `(-pi, pi]`) and resampled like the positions.
    pub angles: Vec<Vec<f64>>,
}

impl AlignedDemonstrations {
    /// Number of samples per demonstration.
    pub fn n_points(&self) -> usize {
        self.times.len()
    }
}

/// Linear interpolation of row-major `values` (rows of `width`) at normalised times.
fn resample_rows(times: &[f64], values: &[f64], width: usize, n_points: usize) -> Vec<f64> {
    let (t0, t1) = (times[0], times[times.len() - 1]);
    let mut out = Vec::with_capacity(n_points * width);
    let mut seg = 0;
    for j in 0..n_points {
        let t = t0 + (t1 - t0) * j as f64 / (n_points - 1) as f64;
        while seg + 2 < times.len() && times[seg + 1] < t {
            seg += 1;
        }
        let (ta, tb) = (times[seg], times[seg + 1]);
        let a = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
        for c in 0..width {
            let va = values[seg * width + c];
            let vb = values[(seg + 1) * width + c];
            out.push(va + a * (vb - va));
        }
    }
    out
}

/// Progress profile of `n` positions of `dims` values: covered path length over total.
fn progress_profile(positions: &[f64], dims: usize) -> Vec<f64> {
    let n = positions.len() / dims;
    let mut progress = Vec::with_capacity(n);
    let mut total = 0.0;
    progress.push(0.0);
    for j in 1..n {
        total +=
            (0..dims).map(|c| (positions[j * dims + c] - positions[(j - 1) * dims + c]).powi(2)).sum::<f64>().sqrt();
        progress.push(total);
    }
    if total > 0.0 {
        progress.iter_mut().for_each(|p| *p /= total);
    }
    progress
}

/// DTW path between two sequences of scalars: pairs `(i_reference, j_other)`.
fn dtw_path(reference: &[f64], other: &[f64]) -> Vec<(usize, usize)> {
    let (n, m) = (reference.len(), other.len());
    let mut cost = vec![f64::INFINITY; (n + 1) * (m + 1)];
    cost[0] = 0.0;
    for i in 1..=n {
        for j in 1..=m {
            let d = (reference[i - 1] - other[j - 1]).abs();
            let best = cost[(i - 1) * (m + 1) + j].min(cost[i * (m + 1) + j - 1]).min(cost[(i - 1) * (m + 1) + j - 1]);
            cost[i * (m + 1) + j] = d + best;
        }
    }
    let (mut i, mut j) = (n, m);
    let mut path = vec![(n - 1, m - 1)];
    while i > 1 || j > 1 {
        let diag = if i > 1 && j > 1 { cost[(i - 1) * (m + 1) + j - 1] } else { f64::INFINITY };
        let up = if i > 1 { cost[(i - 1) * (m + 1) + j] } else { f64::INFINITY };
        let left = if j > 1 { cost[i * (m + 1) + j - 1] } else { f64::INFINITY };
        if diag <= up && diag <= left {
            i -= 1;
            j -= 1;
        } else if up <= left {
            i -= 1;
        } else {
            j -= 1;
        }
        path.push((i - 1, j - 1));
    }
    path.reverse();
    path
}

/// Normalised time of a demonstration's closest approach to object `object` (see
/// [`Alignment::Landmarks`]).
pub(crate) fn landmark(demo: &Demonstration, dims: usize, n_objects: usize, object: usize) -> f64 {
    let n = demo.times.len();
    let (t0, t1) = (demo.times[0], demo.times[n - 1]);
    let distances: Vec<f64> = (0..n)
        .map(|i| {
            let p = &demo.positions[i * dims..(i + 1) * dims];
            let o = &demo.objects[(i * n_objects + object) * dims..(i * n_objects + object + 1) * dims];
            p.iter().zip(o).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt()
        })
        .collect();
    let length = progress_length(&demo.positions, dims);
    let (arg_min, min) =
        distances.iter().copied().enumerate().fold((0, f64::INFINITY), |b, (i, d)| if d < b.1 { (i, d) } else { b });
    let tolerance = min + 0.01 * length;
    let (mut lo, mut hi) = (arg_min, arg_min);
    while lo > 0 && distances[lo - 1] <= tolerance {
        lo -= 1;
    }
    while hi + 1 < n && distances[hi + 1] <= tolerance {
        hi += 1;
    }
    ((demo.times[lo] + demo.times[hi]) / 2.0 - t0) / (t1 - t0)
}

fn progress_length(positions: &[f64], dims: usize) -> f64 {
    positions
        .chunks_exact(dims)
        .zip(positions.chunks_exact(dims).skip(1))
        .map(|(a, b)| a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>().sqrt())
        .sum()
}

/// Per demonstration, its normalised sample times warped so its usable landmarks fall on
/// their mean times ([`Alignment::Landmarks`]).
fn landmark_times(demos: &Demonstrations) -> Vec<Vec<f64>> {
    let dims = demos.dims();
    let n_obj = demos.object_names().len();
    let normalised: Vec<Vec<f64>> = demos
        .demos()
        .iter()
        .map(|d| {
            let (t0, t1) = (d.times[0], d.times[d.times.len() - 1]);
            d.times.iter().map(|t| (t - t0) / (t1 - t0)).collect()
        })
        .collect();
    // Landmarks strictly inside every demonstration, by mean time.
    let mut usable: Vec<(f64, Vec<f64>)> = (0..n_obj)
        .map(|o| demos.demos().iter().map(|d| landmark(d, dims, n_obj, o)).collect::<Vec<f64>>())
        .filter(|l| l.iter().all(|t| (0.02..=0.98).contains(t)))
        .map(|l| (l.iter().sum::<f64>() / l.len() as f64, l))
        .collect();
    usable.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Keep a landmark only if it comes at least 2% after the previous kept one in every demonstration.
    let mut kept: Vec<(f64, Vec<f64>)> = Vec::new();
    for (mean, l) in usable {
        let ok = match kept.last() {
            None => true,
            Some((m, prev)) => mean > m + 0.02 && l.iter().zip(prev).all(|(a, b)| *a > b + 0.02),
        };
        if ok && l.iter().all(|t| *t < 0.98) && mean < 0.98 {
            kept.push((mean, l));
        }
    }
    normalised
        .iter()
        .enumerate()
        .map(|(d, times)| {
            let mut from = vec![0.0];
            let mut to = vec![0.0];
            for (mean, l) in &kept {
                from.push(l[d]);
                to.push(*mean);
            }
            from.push(1.0);
            to.push(1.0);
            times
                .iter()
                .map(|&t| {
                    let k = (1..from.len()).find(|&k| t <= from[k]).unwrap_or(from.len() - 1);
                    let a = ((t - from[k - 1]) / (from[k] - from[k - 1])).clamp(0.0, 1.0);
                    to[k - 1] + a * (to[k] - to[k - 1])
                })
                .collect()
        })
        .collect()
}

/// Aligns demonstrations to a common length on normalised time.
pub fn align(demos: &Demonstrations, alignment: Alignment) -> Result<AlignedDemonstrations, DemoError> {
    let n_points = alignment.n_points();
    if n_points < 2 {
        return Err(DemoError::Setting(format!(
            "n_points is {n_points}: aligned demonstrations need at least 2 points (100 is typical)"
        )));
    }
    let dims = demos.dims();
    let obj_width = demos.object_names().len() * dims;
    let times: Vec<Vec<f64>> = match alignment {
        Alignment::Landmarks { .. } if obj_width > 0 => landmark_times(demos),
        _ => demos.demos().iter().map(|d| d.times.clone()).collect(),
    };
    let mut positions: Vec<Vec<f64>> =
        demos.demos().iter().zip(&times).map(|(d, t)| resample_rows(t, &d.positions, dims, n_points)).collect();
    let mut objects: Vec<Vec<f64>> = demos
        .demos()
        .iter()
        .zip(&times)
        .map(|(d, t)| if obj_width == 0 { Vec::new() } else { resample_rows(t, &d.objects, obj_width, n_points) })
        .collect();
    let n_obj = demos.object_names().len();
    let mut angles: Vec<Vec<f64>> = demos
        .demos()
        .iter()
        .enumerate()
        .zip(&times)
        .map(|((i, d), t)| {
            if n_obj == 0 {
                return Vec::new();
            }
            // Unwrap each object's angle along the demonstration before interpolating.
            let mut a = demos.angles(i).to_vec();
            for o in 0..n_obj {
                let mut column: Vec<f64> = (0..d.times.len()).map(|j| a[j * n_obj + o]).collect();
                crate::frame::unwrap_angles(&mut column);
                for (j, v) in column.into_iter().enumerate() {
                    a[j * n_obj + o] = v;
                }
            }
            resample_rows(t, &a, n_obj, n_points)
        })
        .collect();
    if let Alignment::Dtw { .. } = alignment {
        let reference = progress_profile(&positions[0], dims);
        for demo_idx in 1..positions.len() {
            let path = dtw_path(&reference, &progress_profile(&positions[demo_idx], dims));
            let mut new_pos = vec![0.0; n_points * dims];
            let mut new_obj = vec![0.0; n_points * obj_width];
            let mut new_angles = vec![0.0; n_points * n_obj];
            let mut counts = vec![0.0; n_points];
            for &(i, j) in &path {
                counts[i] += 1.0;
                for c in 0..dims {
                    new_pos[i * dims + c] += positions[demo_idx][j * dims + c];
                }
                for c in 0..obj_width {
                    new_obj[i * obj_width + c] += objects[demo_idx][j * obj_width + c];
                }
                for c in 0..n_obj {
                    new_angles[i * n_obj + c] += angles[demo_idx][j * n_obj + c];
                }
            }
            for i in 0..n_points {
                new_pos[i * dims..(i + 1) * dims].iter_mut().for_each(|v| *v /= counts[i]);
                new_obj[i * obj_width..(i + 1) * obj_width].iter_mut().for_each(|v| *v /= counts[i]);
                new_angles[i * n_obj..(i + 1) * n_obj].iter_mut().for_each(|v| *v /= counts[i]);
            }
            positions[demo_idx] = new_pos;
            objects[demo_idx] = new_obj;
            angles[demo_idx] = new_angles;
        }
    }
    Ok(AlignedDemonstrations {
        dims,
        object_names: demos.object_names().to_vec(),
        times: (0..n_points).map(|j| j as f64 / (n_points - 1) as f64).collect(),
        positions,
        objects,
        angles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "demo,t,x,y,file_x,file_y\n1,0,0,0,5,5\n1,1,2,2,5,5\n1,2,5,5,5,5\n2,0,1,0,6,5\n2,0.5,6,5,6,5\n";

    fn err_at(text: &str) -> (usize, usize) {
        match Demonstrations::from_csv_str(text) {
            Err(DemoError::At { line, column, .. }) => (line, column),
            other => panic!("expected a positioned error, got {other:?}"),
        }
    }

    #[test]
    fn parses_the_documented_csv() {
        // Two demos, one object: ids, times, positions and objects land where they belong.
        let d = Demonstrations::from_csv_str(GOOD).unwrap();
        assert_eq!(d.len(), 2);
        assert_eq!(d.dims(), 2);
        assert_eq!(d.object_names(), &["file".to_string()]);
        assert_eq!(d.demos()[1].positions, vec![1.0, 0.0, 6.0, 5.0]);
        assert_eq!(d.demos()[0].objects[4..6], [5.0, 5.0]);
    }

    #[test]
    fn csv_and_json_round_trip() {
        // Writing either format and reading it back gives the same demonstrations.
        let d = Demonstrations::from_csv_str(GOOD).unwrap();
        assert_eq!(Demonstrations::from_csv_str(&d.to_csv_string()).unwrap(), d);
        assert_eq!(Demonstrations::from_json_str(&d.to_json_string()).unwrap(), d);
    }

    #[test]
    fn nan_is_reported_at_its_line_and_column() {
        // A NaN in row 3 (line 3), column y (4) is refused there.
        assert_eq!(err_at("demo,t,x,y\n1,0,0,0\n1,1,0,NaN\n"), (3, 4));
        assert_eq!(err_at("demo,t,x,y\n1,0,0,0\n1,1,inf,0\n"), (3, 3));
    }

    #[test]
    fn non_number_and_missing_column_are_reported() {
        // "abc" at line 2 column 3; a row with 3 of 4 fields points at column 4.
        assert_eq!(err_at("demo,t,x,y\n1,0,abc,0\n1,1,0,0\n"), (2, 3));
        assert_eq!(err_at("demo,t,x,y\n1,0,0,0\n1,1,0\n"), (3, 4));
    }

    #[test]
    fn single_sample_demo_is_refused() {
        // Demo "2" has one sample (line 4): refused at that line.
        assert_eq!(err_at("demo,t,x,y\n1,0,0,0\n1,1,1,1\n2,0,0,0\n"), (4, 1));
    }

    #[test]
    fn mismatched_object_columns_are_refused() {
        // In 3-D an object needs _x,_y,_z; a lone file_x,file_y is a header error.
        assert_eq!(err_at("demo,t,x,y,z,file_x,file_y\n"), (1, 8));
        assert_eq!(err_at("demo,t,x,y,file_x,bin_y\n1,0,0,0,0,0\n"), (1, 6));
    }

    #[test]
    fn landmarks_line_up_the_closest_approach() {
        // Two demos pass the object at 30% and 60% of their time; after landmark
        // alignment both are closest to it at the mean time, 45%.
        let demo = |id: &str, at: f64| {
            let n = 201;
            let times: Vec<f64> = (0..n).map(|j| j as f64 / (n - 1) as f64).collect();
            // x goes 0 -> 10 at constant speed until `at`, then on to 20; y dips to 0 at `at`.
            let positions = times
                .iter()
                .flat_map(|&t| {
                    let x = if t <= at { 10.0 * t / at } else { 10.0 + 10.0 * (t - at) / (1.0 - at) };
                    [x, (x - 10.0).abs()]
                })
                .collect();
            let objects = times.iter().flat_map(|_| [10.0, 0.0]).collect();
            Demonstration { id: id.into(), times, positions, objects }
        };
        let d = Demonstrations::new(2, vec!["o".into()], vec![demo("a", 0.3), demo("b", 0.6)]).unwrap();
        let a = align(&d, Alignment::Landmarks { n_points: 101 }).unwrap();
        for p in &a.positions {
            let closest = (0..101)
                .min_by(|&i, &j| {
                    let di = (p[2 * i] - 10.0).hypot(p[2 * i + 1]);
                    let dj = (p[2 * j] - 10.0).hypot(p[2 * j + 1]);
                    di.total_cmp(&dj)
                })
                .unwrap();
            assert!((closest as i64 - 45).abs() <= 1, "{closest}");
        }
    }

    #[test]
    fn decreasing_time_is_refused() {
        // Time going backwards inside a demo points at the t column.
        assert_eq!(err_at("demo,t,x,y\n1,0,0,0\n1,0,1,1\n"), (3, 2));
    }

    #[test]
    fn json_errors_name_the_place() {
        // A syntax error has a line; a 3-value position in 2-D names its path.
        assert!(matches!(
            Demonstrations::from_json_str("{\"dims\": 2,\n \"demonstrations\": [}"),
            Err(DemoError::At { line: 2, .. })
        ));
        let bad = r#"{"dims":2,"demonstrations":[{"id":"a","samples":[{"t":0,"position":[0,0]},{"t":1,"position":[0,0,1]}]}]}"#;
        match Demonstrations::from_json_str(bad) {
            Err(DemoError::InJson { path, .. }) => assert_eq!(path, "demonstrations[0].samples[1].position"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn values_beyond_the_coordinate_limit_are_out_of_range() {
        // A CSV value of 1e200 is refused at its line and column as out of range; so is one in
        // JSON, by its demonstration; the limit itself is accepted.
        let csv = "demo,t,x,y\na,0,0,0\na,1,1e200,0\n";
        match Demonstrations::from_csv_str(csv) {
            Err(DemoError::At { line: 3, column: 3, problem }) => {
                assert!(problem.contains("out of range"), "{problem}")
            }
            other => panic!("{other:?}"),
        }
        assert!(Demonstrations::from_csv_str("demo,t,x,y\na,0,0,0\na,1,1e9,-1e9\n").is_ok());
        let json = r#"{"dims":2,"demonstrations":[{"id":"a","samples":[{"t":0,"position":[0,0]},{"t":1,"position":[0,-2e9]}]}]}"#;
        let err = Demonstrations::from_json_str(json).unwrap_err().to_string();
        assert!(err.contains("out of range"), "{err}");
    }

    #[test]
    fn resampling_is_linear_on_normalised_time() {
        // Demo 2 runs from t = 0 to 0.5: resampled to 3 points it is at its start, middle, end.
        let d = Demonstrations::from_csv_str(GOOD).unwrap();
        let a = align(&d, Alignment::Resample { n_points: 3 }).unwrap();
        assert_eq!(a.times, vec![0.0, 0.5, 1.0]);
        assert_eq!(a.positions[1], vec![1.0, 0.0, 3.5, 2.5, 6.0, 5.0]);
        assert_eq!(a.positions[0], vec![0.0, 0.0, 2.0, 2.0, 5.0, 5.0]);
    }

    #[test]
    fn dtw_lines_up_a_delayed_pause() {
        // Two 1-D-like paths with a pause at different times: after DTW onto the first,
        // the second is closer to the first than after plain resampling.
        let mk = |pause: f64| -> Demonstration {
            let times: Vec<f64> = (0..101).map(|j| j as f64 / 100.0).collect();
            let positions = times
                .iter()
                .flat_map(|&t| {
                    let x = if t < pause {
                        t
                    } else if t < pause + 0.3 {
                        pause
                    } else {
                        t - 0.3
                    };
                    [x * 10.0, 0.0]
                })
                .collect();
            Demonstration { id: format!("{pause}"), times, positions, objects: vec![] }
        };
        let d = Demonstrations::new(2, vec![], vec![mk(0.2), mk(0.4)]).unwrap();
        let dist = |a: &AlignedDemonstrations| -> f64 {
            a.positions[0].iter().zip(&a.positions[1]).map(|(p, q)| (p - q).abs()).sum()
        };
        let plain = align(&d, Alignment::Resample { n_points: 101 }).unwrap();
        let warped = align(&d, Alignment::Dtw { n_points: 101 }).unwrap();
        assert!(dist(&warped) < 0.5 * dist(&plain), "{} vs {}", dist(&warped), dist(&plain));
    }

    #[test]
    fn too_few_alignment_points_is_an_error() {
        // n_points = 1 cannot represent a trajectory.
        let d = Demonstrations::from_csv_str(GOOD).unwrap();
        assert!(matches!(align(&d, Alignment::Resample { n_points: 1 }), Err(DemoError::Setting(_))));
    }

    #[test]
    fn angle_columns_are_read_written_and_default_to_zero() {
        // `bin_angle` follows the Bin's position columns; the File has none, so its angle is 0.
        // Both formats write the angle back and read it again; a file without any angle column
        // reads as every angle 0 and is written back without one.
        let text = "demo,t,x,y,file_x,file_y,bin_x,bin_y,bin_angle\n1,0,0,0,5,5,9,9,0.5\n1,1,2,2,5,5,9,9,0.75\n";
        let d = Demonstrations::from_csv_str(text).unwrap();
        assert_eq!(d.object_names(), &["file".to_string(), "bin".to_string()]);
        assert_eq!(d.demos()[0].objects, vec![5.0, 5.0, 9.0, 9.0, 5.0, 5.0, 9.0, 9.0]);
        assert_eq!(d.angles(0), &[0.0, 0.5, 0.0, 0.75]);
        assert!(d.has_angles());
        assert_eq!(Demonstrations::from_csv_str(&d.to_csv_string()).unwrap(), d);
        assert!(d.to_csv_string().starts_with("demo,t,x,y,file_x,file_y,bin_x,bin_y,bin_angle\n"));
        let json = d.to_json_string();
        assert!(json.contains("\"orientations\":{\"bin\":0.5}"), "{json}");
        assert_eq!(Demonstrations::from_json_str(&json).unwrap(), d);
        let old = Demonstrations::from_csv_str(GOOD).unwrap();
        assert!(!old.has_angles() && old.angles(0).iter().all(|a| *a == 0.0));
        assert!(!old.to_csv_string().contains("angle") && !old.to_json_string().contains("orientations"));
        // An angle for an object the file does not list is refused with its path.
        let bad = r#"{"dims":2,"objects":["a"],"demonstrations":[{"id":"1","samples":[{"t":0,"position":[0,0],"objects":{"a":[1,1]},"orientations":{"b":1}},{"t":1,"position":[1,1],"objects":{"a":[1,1]}}]}]}"#;
        match Demonstrations::from_json_str(bad) {
            Err(DemoError::InJson { path, .. }) => assert_eq!(path, "demonstrations[0].samples[0].orientations.b"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn aligned_angles_turn_the_short_way() {
        // An object turning from 170 to -170 degrees turns 20 degrees, so halfway through it
        // faces 180 degrees, not 0.
        let d = Demonstrations::new(
            2,
            vec!["o".into()],
            vec![Demonstration {
                id: "a".into(),
                times: vec![0.0, 1.0],
                positions: vec![0.0, 0.0, 1.0, 0.0],
                objects: vec![5.0; 4],
            }],
        )
        .unwrap()
        .with_angles(vec![vec![170f64.to_radians(), (-170f64).to_radians()]])
        .unwrap();
        let a = align(&d, Alignment::Resample { n_points: 3 }).unwrap();
        assert!((a.angles[0][1].to_degrees() - 180.0).abs() < 1e-9, "{:?}", a.angles[0]);
    }
}
