//! `lanes sweep`: the cartesian product of varied config keys, several seeds per point, each run
//! a `lanes run` in its own folder (`runs/<key=value,...,seed=S>/`), run on all cores (one run
//! per core, runs rather than threads inside a small run), and two tables: `sweep.csv` (a row
//! per run) and `summary.csv` (mean, standard deviation and standard error per point).
//!
//! A sweep folder is resumable: `sweep.json` records the arguments (the base config's text, the
//! overrides, the varied keys and values, the seeds); run again with the same arguments, only
//! the runs without their `summary.json` run (a killed one continued from its checkpoint), and
//! when none is missing the tables are left as they were. `--plan` writes the pending runs as
//! independent `lanes run` commands for a cluster's scheduler; `--collect` builds the tables
//! from the finished folders, the same tables as a local sweep's.
//!
//! A point's seeds are the base config's `seed`, `seed + 1`, ...: the runs of a point differ in
//! the random start only.

use crate::config::Config;
use crate::error::{Error, Result};
use crate::io::folder::{Existing, Folder, Kind, from_record, record_of};
use crate::io::write_atomic;
use crate::run::{self, RunOptions, Start};
use crate::stats::Stats;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One varied key and its values, each as a `--set` value (`fluid.viscosity=0.001,0.01`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Vary {
    pub key: String,
    pub values: Vec<String>,
}

impl Vary {
    /// Parse `KEY=V1,V2,...`; a comma inside brackets, braces or quotes belongs to its value
    /// (`system.box=[50.0,50.0],[100.0,100.0]`).
    pub fn parse(spec: &str) -> Result<Vary> {
        let bad = |why: &str| Error::config("--vary", crate::error::one_line(spec), why);
        let (key, list) = spec.split_once('=').ok_or_else(|| {
            bad("must have the form KEY=V1,V2,..., e.g. fluid.viscosity=0.001,0.01")
        })?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|p| p.is_empty()) {
            return Err(bad("the key must be dotted names like fluid.viscosity"));
        }
        if key == "seed" {
            return Err(bad(
                "the seeds are given by --seeds K (seed, seed + 1, ...)",
            ));
        }
        let (mut values, mut current, mut depth, mut quote) = (vec![], String::new(), 0i32, None);
        for c in list.chars() {
            match (quote, c) {
                (Some(q), c) if c == q => quote = None,
                (None, '"' | '\'') => quote = Some(c),
                (None, '[' | '{') => depth += 1,
                (None, ']' | '}') => depth -= 1,
                (None, ',') if depth == 0 => {
                    values.push(std::mem::take(&mut current).trim().to_string());
                    continue;
                }
                _ => {}
            }
            current.push(c);
        }
        values.push(current.trim().to_string());
        if quote.is_some() || depth != 0 {
            return Err(bad("unbalanced brackets or quotes"));
        }
        if values.iter().any(String::is_empty) {
            return Err(bad("every value must be non-empty (V1,V2,...)"));
        }
        for (k, v) in values.iter().enumerate() {
            if values[..k].contains(v) {
                return Err(bad(&format!("the value {v} is given twice")));
            }
        }
        Ok(Vary {
            key: key.to_string(),
            values,
        })
    }
}

/// What a sweep runs. Two sweeps with equal specs run the same runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spec {
    /// The base config's text (the embedded default's when no file is given).
    pub config: String,
    /// `--set` overrides of every run, applied before the varied keys.
    pub set: Vec<String>,
    pub vary: Vec<Vary>,
    /// Seeds per point.
    pub seeds: u64,
}

/// `lanes sweep`'s own fields of `sweep.json` (beside its status, its files and its runs'
/// folders): the spec and where the base config came from.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Manifest {
    /// The base config's file (for messages; the spec holds its text).
    source: String,
    spec: Spec,
}

/// What writes a sweep folder: `lanes sweep`, its manifest `sweep.json`.
pub const KIND: Kind = Kind {
    program: "lanes sweep",
    manifest: "sweep.json",
    version: 2,
    hint: "",
};

/// One run of a sweep.
#[derive(Debug, Clone)]
pub struct SweepRun {
    /// Its folder's name under `runs/`.
    pub name: String,
    /// The point: index of each varied key's value.
    pub point: usize,
    /// The varied keys' values, as given.
    pub values: Vec<String>,
    pub seed: u64,
    pub config: Config,
}

/// A folder-name part: characters other than letters, digits and `.+-` written as `_`.
fn name_part(s: &str) -> String {
    s.chars()
        .map(|c| match c.is_ascii_alphanumeric() || ".+-".contains(c) {
            true => c,
            false => '_',
        })
        .collect()
}

impl Spec {
    /// The runs, points in the order of the cartesian product (the first `--vary` outermost),
    /// the seeds of a point together; every config resolved and checked (values, time steps)
    /// before anything runs.
    pub fn runs(&self, source: &str) -> Result<Vec<SweepRun>> {
        if self.seeds == 0 {
            return Err(Error::config("--seeds", 0, "must be at least 1"));
        }
        for (k, v) in self.vary.iter().enumerate() {
            if self.vary[..k].iter().any(|w| w.key == v.key) {
                return Err(Error::config(
                    "--vary",
                    &v.key,
                    "each key may be varied once (give all its values in one --vary)",
                ));
            }
        }
        let base = Config::from_toml_str(&self.config, source, &self.set)?;
        let points: usize = self.vary.iter().map(|v| v.values.len()).product();
        let mut runs = vec![];
        for point in 0..points {
            let mut rest = point;
            let mut index = vec![0; self.vary.len()];
            for (k, v) in self.vary.iter().enumerate().rev() {
                index[k] = rest % v.values.len();
                rest /= v.values.len();
            }
            let values: Vec<String> = (self.vary.iter().zip(&index))
                .map(|(v, &i)| v.values[i].clone())
                .collect();
            for s in 0..self.seeds {
                let seed = base.seed.checked_add(s).ok_or_else(|| {
                    Error::config("seed", base.seed, "seed + seeds - 1 must fit in 64 bits")
                })?;
                let mut overrides = self.set.clone();
                let mut name = vec![];
                for (v, value) in self.vary.iter().zip(&values) {
                    overrides.push(format!("{}={value}", v.key));
                    name.push(format!("{}={}", name_part(&v.key), name_part(value)));
                }
                overrides.push(format!("seed={seed}"));
                name.push(format!("seed={seed}"));
                let config = Config::from_toml_str(&self.config, source, &overrides)?;
                crate::recipe::check_config_time_steps(&config)?;
                runs.push(SweepRun {
                    name: name.join(","),
                    point,
                    values: values.clone(),
                    seed,
                    config,
                });
            }
        }
        for (k, r) in runs.iter().enumerate() {
            if r.name.len() > 240 {
                return Err(Error::config(
                    "--vary",
                    &r.name[..40],
                    "the run's folder name would exceed 240 characters: vary fewer keys or shorter values",
                ));
            }
            if let Some(other) = runs[..k].iter().find(|o| o.name == r.name) {
                return Err(Error::config(
                    "--vary",
                    format!("{} / {}", other.values.join(","), r.values.join(",")),
                    "these values give the same folder name: give values that differ in letters, digits or .+-",
                ));
            }
        }
        Ok(runs)
    }
}

/// What `lanes sweep` does with a folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Run what is missing, then write the tables.
    Run,
    /// Write `plan.txt`: a `lanes run` command per pending run.
    Plan,
    /// Write the tables from the finished runs' folders.
    Collect,
}

/// Options of a sweep.
#[derive(Debug, Clone)]
pub struct Options {
    /// Runs at a time (default: the cores).
    pub jobs: usize,
    pub progress: bool,
    /// Replace another sweep's outputs in the folder (`--force`).
    pub replace: bool,
    pub mode: Mode,
}

/// A row of `sweep.csv`.
#[derive(Debug, Clone)]
pub struct Row {
    pub name: String,
    pub point: usize,
    pub values: Vec<String>,
    pub seed: u64,
    pub zeta: f64,
    pub zeta_paper: f64,
    pub delta_initial: f64,
    pub delta_final: f64,
    /// Mean delta over the last fifth of the run (by steps).
    pub delta_inf: f64,
    pub wall_seconds: f64,
}

/// A point of `summary.csv`: its rows' statistics.
#[derive(Debug, Clone)]
pub struct Point {
    pub values: Vec<String>,
    pub zeta: f64,
    pub zeta_paper: f64,
    pub delta_initial: Stats,
    pub delta_final: Stats,
    pub delta_inf: Stats,
}

/// The outcome of a sweep.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub runs: usize,
    /// Runs run (or continued) by this call.
    pub ran: usize,
    /// The tables (none for a plan).
    pub rows: Vec<Row>,
    pub points: Vec<Point>,
    /// The plan's commands (a plan only).
    pub plan: Vec<String>,
    /// The tables were written by this call (false: the sweep was complete and its tables
    /// left as they were).
    pub written: bool,
}

/// A run folder's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    Complete,
    /// Started (run.json written): continued from its checkpoint.
    Started,
    Fresh,
}

fn status(dir: &Path, run: &SweepRun) -> Result<Status> {
    let path = dir.join("config.toml");
    // No manifest, or killed before it wrote its config: started afresh.
    if !dir.join(run::KIND.manifest).exists() || !path.exists() {
        return Ok(Status::Fresh);
    }
    let text = crate::io::text::read_text(&path)?;
    if text != run.config.to_toml() {
        return Err(Error::io(
            &path,
            "is not the config of this sweep's run: the folder holds another run (--force replaces the sweep)",
        ));
    }
    Ok(match dir.join("summary.json").exists() {
        true => Status::Complete,
        false => Status::Started,
    })
}

/// A sweep to run: what, the base config's source (for messages), and its folder.
#[derive(Debug, Clone)]
pub struct Job<'a> {
    pub spec: &'a Spec,
    pub source: &'a str,
    pub dir: PathBuf,
}

/// Run the sweep `spec` (the base config read from `source`, for messages) into `dir`.
pub fn sweep(spec: &Spec, source: &str, dir: &Path, o: &Options) -> Result<Outcome> {
    let job = Job {
        spec,
        source,
        dir: dir.to_path_buf(),
    };
    Ok(sweep_all(&[job], o)?.remove(0))
}

/// The refusal of `--collect` on a sweep whose runs `todo` are not finished.
fn unfinished(job: &Job, runs: &[SweepRun], todo: &[usize]) -> Error {
    let first: Vec<&str> = (todo.iter().take(3))
        .map(|&i| runs[i].name.as_str())
        .collect();
    Error::io(
        job.dir.join("runs"),
        format!(
            "{} of {} runs are not finished (no summary.json: {}{}); run them, or lanes sweep with the same arguments without --collect",
            todo.len(),
            runs.len(),
            first.join(" "),
            if todo.len() > 3 { " ..." } else { "" }
        ),
    )
}

/// Run several sweeps as one: their pending runs in one queue on the cores (the longest
/// first), then each sweep's tables.
pub fn sweep_all(sweeps: &[Job], o: &Options) -> Result<Vec<Outcome>> {
    let mut all = vec![];
    let mut held = vec![];
    for job in sweeps {
        let runs = job.spec.runs(job.source)?;
        let folder = claim(job.spec, job.source, &job.dir, o)?;
        let folders: Vec<PathBuf> = (runs.iter())
            .map(|r| folder.child(&format!("runs/{}", r.name), run::KIND.manifest))
            .collect::<Result<_>>()?;
        held.push(folder);
        let states: Vec<Status> = (runs.iter().zip(&folders))
            .map(|(r, f)| status(f, r))
            .collect::<Result<_>>()?;
        all.push((runs, folders, states));
    }
    let mut outcomes = vec![];
    let mut queue: Vec<Task> = vec![];
    let mut done = 0;
    for (k, job) in sweeps.iter().enumerate() {
        let (runs, folders, states) = &all[k];
        let todo: Vec<usize> = (0..runs.len())
            .filter(|&i| states[i] != Status::Complete)
            .collect();
        let mut outcome = Outcome {
            runs: runs.len(),
            ran: 0,
            rows: vec![],
            points: vec![],
            plan: vec![],
            written: false,
        };
        match o.mode {
            Mode::Plan => {
                outcome.plan = held[k].finish(plan(runs, states, &todo, &held[k]))?;
            }
            Mode::Collect if !todo.is_empty() => return Err(unfinished(job, runs, &todo)),
            Mode::Collect => {}
            Mode::Run => {
                outcome.ran = todo.len();
                done += runs.len() - todo.len();
                queue.extend(todo.iter().map(|&i| Task {
                    config: &runs[i].config,
                    folder: &folders[i],
                    started: states[i] == Status::Started,
                }));
            }
        }
        outcomes.push(outcome);
    }
    if o.mode == Mode::Plan {
        return Ok(outcomes);
    }
    // The longest runs first, so that the last ones running together are short.
    queue.sort_by_key(|t| std::cmp::Reverse(t.work()));
    if let Err(e) = execute(&queue, done, o) {
        let status = match e {
            Error::Stopped { .. } => crate::io::folder::Status::Stopped,
            _ => crate::io::folder::Status::Failed,
        };
        // (The run's error is the one to report.)
        held.iter().for_each(|f| drop(f.set_status(status)));
        return Err(e);
    }
    for (k, job) in sweeps.iter().enumerate() {
        let (runs, folders, _) = &all[k];
        let outcome = &mut outcomes[k];
        let result = tables(
            job.spec,
            runs,
            folders,
            &held[k],
            o.mode == Mode::Run && outcome.ran == 0,
        );
        let (rows, points, written) = held[k].finish(result)?;
        (outcome.rows, outcome.points, outcome.written) = (rows, points, written);
    }
    Ok(outcomes)
}

/// The rows and points of a sweep's finished runs, and its tables `sweep.csv` and
/// `summary.csv` written (unless `keep` and both are there: a complete sweep run again).
fn tables(
    spec: &Spec,
    runs: &[SweepRun],
    folders: &[PathBuf],
    folder: &Folder,
    keep: bool,
) -> Result<(Vec<Row>, Vec<Point>, bool)> {
    let (rows, points) = tables_of(runs, folders)?;
    let paths = [folder.file("sweep.csv")?, folder.file("summary.csv")?];
    if keep && paths.iter().all(|t| t.exists()) {
        return Ok((rows, points, false));
    }
    write_atomic(&paths[0], sweep_csv(spec, &rows).as_bytes())?;
    write_atomic(&paths[1], summary_csv(spec, &points).as_bytes())?;
    Ok((rows, points, true))
}

/// A run in the queue of [`sweep_all`].
struct Task<'a> {
    config: &'a Config,
    folder: &'a Path,
    /// Started before (run.json written): continued.
    started: bool,
}

impl Task<'_> {
    /// The run's work, disk-steps.
    fn work(&self) -> u128 {
        let n: usize = self.config.species_counts().iter().sum();
        self.config.production_steps() as u128 * n as u128
    }
}

/// The folder for this spec, locked: new (`sweep.json` written), or a sweep of the same
/// arguments (continued), or another sweep's (refused unless `o.replace`, which removes what
/// that sweep's manifest lists).
fn claim(spec: &Spec, source: &str, dir: &Path, o: &Options) -> Result<Folder> {
    let locked = Folder::lock(dir, &KIND)?;
    let path = dir.join(KIND.manifest);
    let replace = o.replace && o.mode != Mode::Collect;
    match locked.existing() {
        Existing::Current(record, _) => {
            let old: Manifest = from_record(record)
                .map_err(|e| Error::io(&path, format!("not a lanes sweep manifest: {e}")))?;
            if old.spec == *spec {
                return locked.resume();
            }
            if !replace {
                return Err(Error::io(
                    dir,
                    format!(
                        "holds a sweep of other arguments ({}); give the same arguments to continue it, another output folder{}",
                        difference(&old.spec, spec),
                        match o.mode {
                            Mode::Collect => String::new(),
                            _ => format!(
                                ", or --force to remove exactly what that sweep wrote ({})",
                                locked.removal()?
                            ),
                        }
                    ),
                ));
            }
        }
        Existing::None if o.mode == Mode::Collect => {
            return Err(Error::io(
                &path,
                "not found: the folder holds no sweep to collect (lanes sweep --plan writes it)",
            ));
        }
        Existing::None => {}
        Existing::Unusable(why) => {
            return Err(Error::io(
                &path,
                format!(
                    "{why}; not a lanes sweep manifest this lanes can use: lanes cannot tell which files of {} are its own, so it removes none; remove them by hand or give another output folder",
                    dir.display()
                ),
            ));
        }
    }
    let record = record_of(&Manifest {
        source: source.into(),
        spec: spec.clone(),
    })?;
    locked.fresh(replace, record)
}

/// What differs between two specs, for the refusal.
fn difference(old: &Spec, new: &Spec) -> String {
    let show = |v: &[Vary]| {
        v.iter()
            .map(|v| format!("--vary {}={}", v.key, v.values.join(",")))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let text = if old.config != new.config {
        "the base config differs".to_string()
    } else if old.set != new.set {
        format!("it was made with --set {}", old.set.join(" --set "))
    } else if old.vary != new.vary {
        format!("it was made with {}", show(&old.vary))
    } else {
        format!("it was made with --seeds {}", old.seeds)
    };
    crate::error::one_line(&text)
}

/// Run the tasks, `o.jobs` at a time, each on its own one-thread pool (all the cores for one
/// run left alone). A failed run does not stop the others; the first failure is reported after
/// all have ended. `done`: the sweeps' runs complete before (for the progress bar).
fn execute(queue: &[Task], done: usize, o: &Options) -> Result<()> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    if queue.is_empty() {
        return Ok(());
    }
    let bar = progress_bar(o.progress, (done + queue.len()) as u64, done as u64);
    let jobs = o.jobs.max(1).min(queue.len());
    let threads = (o.jobs.max(1) / jobs).max(1);
    let next = AtomicUsize::new(0);
    let failures: Mutex<Vec<(usize, Error)>> = Mutex::new(vec![]);
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| {
                loop {
                    if crate::stop::requested().is_some() {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(t) = queue.get(k) else { break };
                    let result = crate::parallel::with_threads(threads, || match t.started {
                        true => run::resume(t.folder, false).map(|_| ()),
                        false => run::execute(
                            t.config,
                            Start::Prepare,
                            &RunOptions {
                                out_dir: t.folder.to_path_buf(),
                                progress: false,
                                replace: true,
                            },
                        )
                        .map(|_| ()),
                    });
                    if let Err(e) = result {
                        failures.lock().expect("no panic holds it").push((k, e));
                    }
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish_and_clear();
    let mut failures = failures.into_inner().expect("no panic holds it");
    failures.sort_by_key(|f| f.0);
    if let Some(signal) = crate::stop::requested() {
        let stopped = (failures.iter())
            .filter(|f| matches!(f.1, Error::Stopped { .. }))
            .count();
        let started = next.load(Ordering::Relaxed).min(queue.len());
        return Err(Error::Stopped {
            signal,
            message: format!(
                "stopped by {}: {} of {} runs complete, {stopped} stopped at a checkpoint, {} not started; `{}` continues",
                crate::stop::name(signal),
                done + started - failures.len(),
                done + queue.len(),
                queue.len() - started,
                this_command()
            ),
        });
    }
    match failures.first() {
        None => Ok(()),
        Some((k, e)) => Err(Error::Verification(format!(
            "{} of {} runs failed (the others are complete; running the sweep again continues); first, {}: {e}",
            failures.len(),
            queue.len(),
            queue[*k].folder.display()
        ))),
    }
}

/// The command line of this process, as a shell command (running it again continues a sweep
/// or a reproduction).
pub fn this_command() -> String {
    let mut words: Vec<String> = std::env::args()
        .map(|a| run::shell_word(Path::new(&a)))
        .collect();
    if let Some(first) = words.first_mut()
        && Path::new(&*first).file_name().is_some_and(|n| n == "lanes")
    {
        *first = "lanes".into();
    }
    words.join(" ")
}

fn progress_bar(enabled: bool, runs: u64, done: u64) -> indicatif::ProgressBar {
    let bar = crate::observe::progress_bar(
        enabled,
        runs,
        "{bar:30} {pos}/{len} runs  {elapsed} elapsed  ETA {eta}",
    );
    bar.set_position(done);
    bar.reset_eta();
    bar
}

/// `plan.txt` and `configs/`: one command per pending run (a fresh run with its config file, a
/// started one continued with --resume), the paths absolute, the program this one.
fn plan(
    runs: &[SweepRun],
    states: &[Status],
    pending: &[usize],
    folder: &Folder,
) -> Result<Vec<String>> {
    let dir = folder.dir();
    let abs = |p: &Path| std::path::absolute(p).map_err(|e| Error::io(p, e));
    let exe = std::env::current_exe()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|_| "lanes".into());
    let mut lines = vec![];
    for &i in pending {
        let run_dir = abs(&run_folder(dir, &runs[i].name))?;
        let quote = |p: &Path| run::shell_word(p);
        lines.push(match states[i] {
            Status::Started => format!(
                "{} run --resume {} --quiet",
                quote(Path::new(&exe)),
                quote(&run_dir)
            ),
            _ => {
                let file = folder.file(&format!("configs/{}.toml", runs[i].name))?;
                write_atomic(&file, runs[i].config.to_toml().as_bytes())?;
                format!(
                    "{} run {} -o {} --quiet --force",
                    quote(Path::new(&exe)),
                    quote(&abs(&file)?),
                    quote(&run_dir)
                )
            }
        });
    }
    let mut text = lines.join("\n");
    if !text.is_empty() {
        text.push('\n');
    }
    write_atomic(&folder.file("plan.txt")?, text.as_bytes())?;
    Ok(lines)
}

/// The rows (from each run's summary.json and timeseries.csv) and the points' statistics.
fn tables_of(runs: &[SweepRun], folders: &[PathBuf]) -> Result<(Vec<Row>, Vec<Point>)> {
    let mut rows = vec![];
    for (r, f) in runs.iter().zip(folders) {
        let summary = RunSummary::read(f)?;
        let field = |k: &str| summary.number(k);
        // summary.json writes a zeta that is not finite as null (JSON has no infinity): a run
        // without fluid (eta = 0) under shear has zeta infinite.
        let zeta = |k: &str| match summary.is_null(k) {
            true if r.config.fluid.viscosity == 0.0 && r.config.fluid.shear_rate > 0.0 => {
                Ok(f64::INFINITY)
            }
            true => Ok(f64::NAN),
            false => field(k),
        };
        rows.push(Row {
            name: r.name.clone(),
            point: r.point,
            values: r.values.clone(),
            seed: r.seed,
            zeta: zeta("zeta")?,
            zeta_paper: zeta("zeta_paper")?,
            delta_initial: field("delta_initial")?,
            delta_final: field("delta_final")?,
            delta_inf: last_fifth_delta(&f.join("timeseries.csv"))?,
            wall_seconds: field("wall_seconds")?,
        });
    }
    let mut points: Vec<Point> = vec![];
    for point in 0..rows.last().map_or(0, |r| r.point + 1) {
        let of = |q: fn(&Row) -> f64| {
            Stats::of(
                &rows
                    .iter()
                    .filter(|r| r.point == point)
                    .map(q)
                    .collect::<Vec<_>>(),
            )
        };
        let first = rows
            .iter()
            .find(|r| r.point == point)
            .expect("a point has runs");
        points.push(Point {
            values: first.values.clone(),
            zeta: of(|r| r.zeta).mean,
            zeta_paper: of(|r| r.zeta_paper).mean,
            delta_initial: of(|r| r.delta_initial),
            delta_final: of(|r| r.delta_final),
            delta_inf: of(|r| r.delta_inf),
        });
    }
    Ok((rows, points))
}

/// The folder of the run `name` in the sweep folder `dir`.
pub fn run_folder(dir: &Path, name: &str) -> PathBuf {
    dir.join("runs").join(name)
}

/// A finished run's `summary.json`, read once, for its numbers.
pub struct RunSummary {
    path: PathBuf,
    value: serde_json::Value,
}

impl RunSummary {
    /// The summary of the run in folder `run`.
    pub fn read(run: &Path) -> Result<RunSummary> {
        let path = run.join("summary.json");
        let text = crate::io::text::read_file(&path, crate::io::text::MAX_JSON)?;
        let value = serde_json::from_str(&text)
            .map_err(|e| Error::io(&path, format!("not a run summary: {e}")))?;
        Ok(RunSummary { path, value })
    }

    /// Whether `key` holds null (a number that was not finite).
    pub fn is_null(&self, key: &str) -> bool {
        self.value.get(key).is_some_and(serde_json::Value::is_null)
    }

    /// The number under `key` (a missing key or another type is an error naming the file).
    pub fn number(&self, key: &str) -> Result<f64> {
        (self.value.get(key).and_then(serde_json::Value::as_f64))
            .ok_or_else(|| Error::io(&self.path, format!("has no number `{key}`")))
    }
}

/// The mean delta over the samples of the last fifth of a run's steps (timeseries.csv).
pub fn last_fifth_delta(path: &Path) -> Result<f64> {
    let series = crate::io::read_columns(path, &["step", "delta"])?;
    let (first, last) = match (series.first(), series.last()) {
        (Some(a), Some(b)) => (a[0], b[0]),
        _ => return Err(Error::io(path, "has no samples")),
    };
    let from = last - 0.2 * (last - first);
    let window: Vec<f64> = (series.iter())
        .filter(|r| r[0] >= from)
        .map(|r| r[1])
        .collect();
    Ok(window.iter().sum::<f64>() / window.len() as f64)
}

/// A CSV field: quoted when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    match s.contains([',', '"', '\n', '\r']) {
        true => format!("\"{}\"", s.replace('"', "\"\"")),
        false => s.to_string(),
    }
}

fn header(spec: &Spec) -> String {
    (spec.vary.iter())
        .map(|v| csv_field(&v.key) + ",")
        .collect()
}

fn values(v: &[String]) -> String {
    v.iter().map(|v| csv_field(v) + ",").collect()
}

/// `sweep.csv`: a row per run, the wall time last.
fn sweep_csv(spec: &Spec, rows: &[Row]) -> String {
    let mut s = format!(
        "run,{}seed,zeta,zeta_paper,delta_initial,delta_final,delta_inf,wall_seconds\n",
        header(spec)
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{}{},{},{},{},{},{},{}",
            csv_field(&r.name),
            values(&r.values),
            r.seed,
            r.zeta,
            r.zeta_paper,
            r.delta_initial,
            r.delta_final,
            r.delta_inf,
            r.wall_seconds
        );
    }
    s
}

/// `summary.csv`: a row per point, mean, standard deviation and standard error of each delta.
fn summary_csv(spec: &Spec, points: &[Point]) -> String {
    let mut s = format!("{}seeds,zeta,zeta_paper", header(spec));
    for q in ["delta_initial", "delta_final", "delta_inf"] {
        let _ = write!(s, ",{q}_mean,{q}_std,{q}_se");
    }
    s.push('\n');
    for p in points {
        let _ = write!(
            s,
            "{}{},{},{}",
            values(&p.values),
            p.delta_inf.n,
            p.zeta,
            p.zeta_paper
        );
        for q in [&p.delta_initial, &p.delta_final, &p.delta_inf] {
            let _ = write!(s, ",{},{},{}", q.mean, q.std, q.se);
        }
        s.push('\n');
    }
    s
}

/// The points as a text table for the terminal: the varied values, the seeds, zeta (paper's
/// convention) and delta_inf's mean and standard error.
pub fn points_table(spec: &Spec, points: &[Point]) -> String {
    let mut s = String::new();
    for v in &spec.vary {
        let _ = write!(s, "{:>14} ", v.key.rsplit('.').next().unwrap_or(&v.key));
    }
    s.push_str(" seeds  zeta_paper  delta_inf (mean +- se)\n");
    for p in points {
        for v in &p.values {
            let _ = write!(s, "{v:>14} ");
        }
        let _ = writeln!(
            s,
            "{:>6}  {:>10.4}  {:.4} +- {:.4}",
            p.delta_inf.n, p.zeta_paper, p.delta_inf.mean, p.delta_inf.se
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vary_parses_lists_arrays_and_refuses_bad_forms() {
        let v = Vary::parse("fluid.viscosity=0.001, 0.01,0.03").unwrap();
        assert_eq!(v.key, "fluid.viscosity");
        assert_eq!(v.values, ["0.001", "0.01", "0.03"]);
        let b = Vary::parse("system.box=[50.0,50.0],[100.0, 100.0]").unwrap();
        assert_eq!(b.values, ["[50.0,50.0]", "[100.0, 100.0]"]);
        let s = Vary::parse("fluid.flow=\"shear\",'a,b'").unwrap();
        assert_eq!(s.values, ["\"shear\"", "'a,b'"]);
        for bad in [
            "fluid.viscosity",
            "=1,2",
            "a..b=1",
            "x=1,,2",
            "x=[1,2",
            "seed=1,2",
            "x=1,1",
        ] {
            let e = Vary::parse(bad).unwrap_err().to_string();
            assert!(e.starts_with("argument `--vary`"), "{bad}: {e}");
        }
    }

    fn spec(vary: &[&str], seeds: u64) -> Spec {
        Spec {
            config: crate::config::DEFAULT_TOML.into(),
            set: vec!["system.box=[20.0,20.0]".into()],
            vary: vary.iter().map(|v| Vary::parse(v).unwrap()).collect(),
            seeds,
        }
    }

    #[test]
    fn runs_are_the_product_with_seeds_and_named_by_their_values() {
        let runs = spec(
            &[
                "fluid.viscosity=0.001,0.01",
                "contact.restitution=0.5,0.8,0.9",
            ],
            2,
        )
        .runs("test")
        .unwrap();
        assert_eq!(runs.len(), 12);
        assert_eq!(
            runs[0].name,
            "fluid.viscosity=0.001,contact.restitution=0.5,seed=1"
        );
        assert_eq!(
            runs[1].name,
            "fluid.viscosity=0.001,contact.restitution=0.5,seed=2"
        );
        assert_eq!(runs[2].values, ["0.001", "0.8"]);
        assert_eq!(runs[11].point, 5);
        assert_eq!(
            (runs[11].config.fluid.viscosity, runs[11].config.seed),
            (0.01, 2)
        );
        assert_eq!(runs[11].config.contact.restitution, 0.9);
        // No --vary: one point of seeds.
        let one = spec(&[], 3).runs("test").unwrap();
        let names: Vec<_> = one.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["seed=1", "seed=2", "seed=3"]);
    }

    #[test]
    fn runs_refuse_bad_values_before_anything_runs() {
        let e = spec(&["fluid.viscosity=0.01,-1"], 1)
            .runs("test")
            .unwrap_err()
            .to_string();
        assert!(e.contains("fluid.viscosity") && e.contains("-1"), "{e}");
        let e = spec(&["integrator.dt=0.15,5"], 1)
            .runs("test")
            .unwrap_err()
            .to_string();
        assert!(e.contains("integrator.dt"), "{e}");
        let e = spec(&["fluid.flow=a/b,a_b"], 1)
            .runs("test")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("same folder name") || e.contains("fluid.flow"),
            "{e}"
        );
        let mut twice = spec(&["fluid.viscosity=0.01"], 1);
        twice.vary.push(twice.vary[0].clone());
        assert!(
            twice
                .runs("test")
                .unwrap_err()
                .to_string()
                .contains("varied once")
        );
        assert!(
            spec(&[], 0)
                .runs("test")
                .unwrap_err()
                .to_string()
                .contains("--seeds")
        );
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("0.01"), "0.01");
        assert_eq!(csv_field("[50.0,50.0]"), "\"[50.0,50.0]\"");
        assert_eq!(csv_field("a\"b"), "\"a\"\"b\"");
        let q = |s: &str| run::shell_word(Path::new(s));
        assert_eq!(q("/tmp/x/runs/a=1,seed=2"), "/tmp/x/runs/a=1,seed=2");
        assert_eq!(q("/tmp/it's"), "'/tmp/it'\\''s'");
    }
}
