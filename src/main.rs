use clap::{Parser, Subcommand};
use lanes::config::{Config, DEFAULT_TOML};
use lanes::error::{Error, Result};
use lanes::io::Folder;
use lanes::lammps::{deck, verify};
use std::path::PathBuf;
use std::process::ExitCode;

/// lanes: sheared suspensions of disks in 2D (Santra, Schwarzer, Herrmann), verified against LAMMPS.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Stop a LAMMPS run (lanes lammps, bench) after this many seconds (default 3600, or
    /// LANES_LMP_TIME_LIMIT).
    #[arg(long, global = true, value_name = "SECONDS", value_parser = positive_number)]
    lammps_time_limit: Option<f64>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a simulation (default: the paper's Fig. 4 case) and write its outputs.
    Run(RunArgs),
    /// Print the default config with a comment on every key (or the resolved config with --set).
    Config(ConfigArgs),
    /// LAMMPS: export an equivalent deck, or cross-verify the engine against LAMMPS.
    Lammps(LammpsArgs),
    /// Particle-steps per second of the engine (Verlet and Gear) and of LAMMPS on the standard case.
    Bench(BenchArgs),
    /// A parameter study: every combination of the --vary values, --seeds runs each, on all
    /// cores, each run in its own folder, with sweep.csv (a row per run) and summary.csv (mean,
    /// standard deviation and standard error per point). Run again with the same arguments, it
    /// continues what is missing.
    Sweep(SweepArgs),
    /// The paper's results with statistics (Figs. 3-7, several seeds per point, error bars,
    /// the collapse test) and report.md with a row per claim, on all cores; run again with the
    /// same options, it continues a killed reproduction.
    Reproduce(ReproduceArgs),
    /// delta(t) and profiles from any LAMMPS dump (ours or LAMMPS's).
    Analyze(AnalyzeArgs),
}

#[derive(clap::Args)]
struct RunArgs {
    /// Config file (TOML); the embedded default when absent.
    config: Option<PathBuf>,
    /// Output directory.
    #[arg(short, long, default_value = "lanes-out")]
    out: PathBuf,
    /// Override one key, e.g. --set fluid.viscosity=0.001 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Start from this state instead of the preparation: a LAMMPS data file (atom_style
    /// sphere, with Velocities), a LAMMPS dump (its last frame), or a state lanes wrote
    /// (checkpoint.json, final_state.json, last_good_state.json, continued with their time,
    /// step and Lees-Edwards offset). The run then goes on for run.strain (or run.steps)
    /// more.
    #[arg(long)]
    initial: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Replace the outputs of an earlier run in the output folder (only lanes' own files
    /// are removed); without it such a folder is refused.
    #[arg(long)]
    force: bool,
    /// Continue the killed run in this folder from its last checkpoint (its config and
    /// start are the folder's); the finished folder is the uninterrupted run's.
    #[arg(long, value_name = "DIR",
          conflicts_with_all = ["config", "out", "set", "initial", "force"])]
    resume: Option<PathBuf>,
}

#[derive(clap::Args)]
struct ConfigArgs {
    /// Override one key (repeatable); prints the resolved config.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

#[derive(clap::Args)]
struct LammpsArgs {
    #[command(subcommand)]
    command: LammpsCommand,
}

#[derive(clap::Args)]
struct BenchArgs {
    /// Scale the standard case to about this many disks (same area fraction).
    #[arg(long)]
    particles: Option<usize>,
    /// Steps timed per run (default 2000; with --scaling the fewest steps of a run, default
    /// 300).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    steps: Option<u64>,
    /// Untimed steps of the flow first (past the start-up transient of the fresh flow).
    #[arg(long, default_value_t = 500)]
    warmup: u64,
    /// Print one JSON object as the last line.
    #[arg(long)]
    json: bool,
    /// Skip LAMMPS even when it is installed.
    #[arg(long)]
    no_lammps: bool,
    /// Threads of the parallel engine run (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=4096))]
    threads: Option<u64>,
    /// Rounds of all the runs; each rate is the best of its rounds, each ratio the median of
    /// its rounds' (a shared machine's speed varies from run to run).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=100))]
    repeat: u64,
    /// Scaling instead: the standard case scaled to each of these disk counts (e.g.
    /// 1000,10000,100000,1000000), Verlet on one thread and on --threads, and LAMMPS up to
    /// 10^6 disks on one rank (best skin of 1-4) and on --threads ranks, the sizes back to
    /// back in every round.
    #[arg(long, value_delimiter = ',', value_name = "N,N,...",
          value_parser = clap::value_parser!(u64).range(100..=100_000_000))]
    scaling: Vec<u64>,
    /// Scaling: particle-steps per timed run (a run of N disks takes this / N steps, at
    /// least --steps).
    #[arg(long, default_value_t = 4.0e7, value_parser = positive_number)]
    particle_steps: f64,
    /// Scaling: keep the warmed-up states in this folder between runs (read when there,
    /// else written; preparing 10^6 disks takes minutes).
    #[arg(long, value_name = "DIR")]
    states: Option<PathBuf>,
    /// The solved fluid instead: a coupled step of the paper's Navier-Stokes channel against
    /// a particle-only step of the same disks, and the solver alone from 80 x 40 to
    /// 1024 x 512 cells (--steps per run, default 2000).
    #[arg(long, conflicts_with_all = ["scaling", "particles", "threads"])]
    fluid: bool,
}

#[derive(clap::Args)]
struct SweepArgs {
    /// Base config file (TOML); the embedded default when absent.
    config: Option<PathBuf>,
    /// A key and its values, e.g. --vary fluid.viscosity=0.001,0.01,0.03 (repeatable: the
    /// cartesian product).
    #[arg(long = "vary", value_name = "KEY=V1,V2,...")]
    vary: Vec<String>,
    /// Runs per point, with seeds seed, seed + 1, ... (only the random start differs).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    seeds: u64,
    /// Override one key in every run (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output directory (sweep.json, sweep.csv, summary.csv, runs/).
    #[arg(short, long, default_value = "lanes-sweep")]
    out: PathBuf,
    /// Runs at a time (default: the cores).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=4096))]
    jobs: Option<u64>,
    /// Write the pending runs as one lanes run command per line (plan.txt, configs/) for a
    /// cluster's scheduler instead of running them.
    #[arg(long, conflicts_with = "collect")]
    plan: bool,
    /// Build sweep.csv and summary.csv from the finished run folders (after a --plan).
    #[arg(long)]
    collect: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Replace another sweep's outputs in the output folder (only lanes' own files).
    #[arg(long)]
    force: bool,
}

#[derive(clap::Args)]
struct ReproduceArgs {
    /// Output directory.
    #[arg(short, long, default_value = "lanes-reproduce")]
    out: PathBuf,
    /// Boxes of 50 x 50 and 4 seeds per point (about a minute on 2 cores) instead of
    /// 100 x 100 and 10.
    #[arg(long)]
    quick: bool,
    /// Also delta_inf for c = 0.4, 0.5, 0.6, 0.7 against zeta and zeta / ell (Appendix B), more
    /// species, and the constant-gdot series in a solved Lees-Edwards fluid at three mass
    /// loadings and one Reynolds number.
    #[arg(long)]
    extended: bool,
    /// Seeds per point instead of 10 (quick: 4).
    #[arg(long, value_parser = clap::value_parser!(u64).range(2..=10_000))]
    seeds: Option<u64>,
    /// Runs at a time (default: the cores).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=4096))]
    jobs: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Replace an earlier reproduction of other options in the output folder (only its own
    /// files).
    #[arg(long)]
    force: bool,
}

#[derive(clap::Args)]
struct AnalyzeArgs {
    /// The dump file.
    trajectory: PathBuf,
    /// Output directory for delta.csv and profiles.csv (default: print delta(t) only).
    #[arg(short, long)]
    out: Option<PathBuf>,
    /// Write into a folder that holds files lanes analyze did not write (a run's); they are
    /// kept, and never replaced. Also replaces an earlier analysis there.
    #[arg(long, requires = "out")]
    force: bool,
}

#[derive(Subcommand)]
enum LammpsCommand {
    /// Write a LAMMPS data file and input deck equivalent to CONFIG (with the preparation stages
    /// unless --initial gives the starting state).
    Export(LammpsExportArgs),
    /// Run LAMMPS and the engine from identical states and compare; non-zero exit on failure.
    Verify(LammpsVerifyArgs),
    /// The paper's Gear integrator against LAMMPS's velocity Verlet at dt = 0.15 and smaller:
    /// differences and convergence order on cases 1 and 2.
    GearOrder(LammpsGearOrderArgs),
}

#[derive(clap::Args)]
struct LammpsExportArgs {
    /// Config file (TOML); the embedded default when absent.
    config: Option<PathBuf>,
    /// Output directory.
    #[arg(short, long, default_value = "lanes-lammps")]
    out: PathBuf,
    /// Start from this state (LAMMPS data file or dump) instead of the preparation.
    #[arg(long)]
    initial: Option<PathBuf>,
    /// Override one key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Replace an earlier export in the folder (only the files it wrote).
    #[arg(long)]
    force: bool,
}

#[derive(clap::Args)]
struct LammpsVerifyArgs {
    #[arg(default_value = "all", help = case_help())]
    case: String,
    /// Working directory for the LAMMPS runs.
    #[arg(short, long, default_value = "lanes-verify")]
    out: PathBuf,
    /// Replace an earlier verification's files in the folder (only its own files).
    #[arg(long)]
    force: bool,
    /// Verify this config instead of the built-in cases: LAMMPS (the exported deck) and the
    /// engine's LAMMPS-compatible Verlet from the same state, frames compared to 1e-8 over
    /// the first 200 steps, then delta, kinetic energy and contact stress over the run.
    #[arg(long, value_name = "FILE", conflicts_with = "case")]
    config: Option<PathBuf>,
    /// With --config: override one key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "config")]
    set: Vec<String>,
    /// With --config: start from this state (data file, dump, or a state lanes wrote)
    /// instead of the config's preparation.
    #[arg(long, requires = "config")]
    initial: Option<PathBuf>,
    /// With --config: steps of the run (default 2000).
    #[arg(long, requires = "config", value_parser = clap::value_parser!(u64).range(1..))]
    steps: Option<u64>,
    /// Print one JSON object as the last line (passed, frames_compared, the worst
    /// deviations, growth_rate, statistics).
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct LammpsGearOrderArgs {
    /// Working directory for the LAMMPS runs.
    #[arg(short, long, default_value = "lanes-verify")]
    out: PathBuf,
    /// Replace an earlier verification's files in the folder (only the files it wrote).
    #[arg(long)]
    force: bool,
}

/// The help of `lanes lammps verify CASE`: every case, the flows' own included.
fn case_help() -> String {
    format!("A case name or `all`: {}", verify::names().join(", "))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(s) = cli.lammps_time_limit {
        lanes::lammps::runner::set_time_limit(std::time::Duration::from_secs_f64(s.min(1e9)));
    }
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Error::Stopped { signal, message }) => {
            eprintln!("{message}");
            ExitCode::from(lanes::stop::exit_status(signal))
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn dispatch(cmd: Command) -> Result<()> {
    match cmd {
        // On a pool of the machine's cores (or RAYON_NUM_THREADS), so that a small system's run
        // is stepped by a team of two (`parallel::team`; a large one's parallel phases use the
        // pool as before).
        Command::Run(a) => {
            let cores = std::env::var("RAYON_NUM_THREADS")
                .ok()
                .and_then(|t| t.parse::<usize>().ok())
                .filter(|&t| t > 0)
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            lanes::parallel::with_threads(cores, || run_command(a))
        }
        Command::Config(a) => config_command(a),
        Command::Lammps(a) => lammps_command(a),
        Command::Reproduce(a) => reproduce_command(a),
        Command::Sweep(a) => sweep_command(a),
        Command::Bench(a) => bench_command(a),
        Command::Analyze(a) => analyze_command(a),
    }
}

fn run_command(a: RunArgs) -> Result<()> {
    let RunArgs {
        config,
        out,
        set,
        initial,
        quiet,
        force,
        resume,
    } = a;
    lanes::stop::install();
    let (s, out) = match resume {
        Some(dir) => match lanes::run::resume(&dir, !quiet)? {
            Some((s, at)) => {
                match at {
                    Some(k) => print!("resumed from the checkpoint after step {k}: "),
                    None => print!("no checkpoint yet, started again: "),
                }
                (s, dir)
            }
            None => {
                println!(
                    "the run in {} is complete: nothing to resume",
                    dir.display()
                );
                return Ok(());
            }
        },
        None => {
            let cfg = Config::load(config.as_deref(), &set)?;
            let start = match initial {
                None => lanes::run::Start::Prepare,
                Some(p) => lanes::run::Start::File(p),
            };
            let opts = lanes::run::RunOptions {
                out_dir: out.clone(),
                progress: !quiet,
                replace: force,
            };
            (lanes::run::execute(&cfg, start, &opts)?, out)
        }
    };
    println!(
        "{} disks, {} steps to strain {:.1}: delta {:.4} -> {:.4}, zeta = {:.3} (paper convention {:.3}), {}, {:.3e} particle-steps/s; outputs in {}",
        s.n_particles,
        s.steps,
        s.strain,
        s.delta_initial,
        s.delta_final,
        s.zeta,
        s.zeta_paper,
        seconds(s.wall_seconds),
        s.particle_steps_per_second,
        out.display()
    );
    Ok(())
}

fn config_command(a: ConfigArgs) -> Result<()> {
    let ConfigArgs { set } = a;

    if set.is_empty() {
        print!("{DEFAULT_TOML}");
    } else {
        print!("{}", Config::load(None, &set)?.to_commented_toml());
    }
    Ok(())
}

fn lammps_command(a: LammpsArgs) -> Result<()> {
    let LammpsArgs { command } = a;

    lammps(command)
}

fn reproduce_command(a: ReproduceArgs) -> Result<()> {
    let ReproduceArgs {
        out,
        quick,
        extended,
        seeds,
        jobs,
        quiet,
        force,
    } = a;
    lanes::stop::install();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let r = lanes::reproduce::reproduce(&lanes::reproduce::ReproduceOptions {
        out_dir: out.clone(),
        quick,
        extended,
        seeds,
        jobs: jobs.map_or(cores, |j| j as usize),
        progress: !quiet,
        replace: force,
    })?;
    print!("{}", r.report);
    println!("figures, report.md and runs in {}", out.display());
    Ok(())
}

fn sweep_command(a: SweepArgs) -> Result<()> {
    let SweepArgs {
        config,
        vary,
        seeds,
        set,
        out,
        jobs,
        plan,
        collect,
        quiet,
        force,
    } = a;
    lanes::stop::install();
    let (text, source) = match &config {
        None => (DEFAULT_TOML.to_string(), "default config".to_string()),
        Some(p) => (lanes::io::text::read_text(p)?, p.display().to_string()),
    };
    let spec = lanes::sweep::Spec {
        config: text,
        set,
        vary: (vary.iter().map(|v| lanes::sweep::Vary::parse(v))).collect::<Result<_>>()?,
        seeds,
    };
    let mode = match (plan, collect) {
        (true, _) => lanes::sweep::Mode::Plan,
        (_, true) => lanes::sweep::Mode::Collect,
        _ => lanes::sweep::Mode::Run,
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let o = lanes::sweep::Options {
        jobs: jobs.map_or(cores, |j| j as usize),
        progress: !quiet,
        replace: force,
        mode,
    };
    let r = lanes::sweep::sweep(&spec, &source, &out, &o)?;
    if mode == lanes::sweep::Mode::Plan {
        for line in &r.plan {
            println!("{line}");
        }
        eprintln!(
            "{} of {} runs pending, one command per line in {} (then lanes sweep ... --collect)",
            r.plan.len(),
            r.runs,
            out.join("plan.txt").display()
        );
        return Ok(());
    }
    print!("{}", lanes::sweep::points_table(&spec, &r.points));
    println!(
        "{} runs ({} run now{}); tables in {}",
        r.runs,
        r.ran,
        if r.written { "" } else { ", tables unchanged" },
        out.display()
    );
    Ok(())
}

fn bench_command(a: BenchArgs) -> Result<()> {
    let BenchArgs {
        particles,
        steps,
        warmup,
        json,
        no_lammps,
        threads,
        repeat,
        scaling,
        particle_steps,
        states,
        fluid,
    } = a;

    if fluid {
        let r = lanes::bench::fluid::run(
            steps.unwrap_or(2000),
            repeat as usize,
            lanes::bench::ENGINE_SPAN_SECONDS,
        )?;
        if json {
            return print_json_line(&r);
        }
        println!(
            "{} disks on a {} x {} grid, {} steps a run; times the best of {} rounds (each over runs spanning {} s), the ratio their median",
            r.disks,
            r.grid[0],
            r.grid[1],
            r.steps,
            r.repeat,
            lanes::bench::ENGINE_SPAN_SECONDS
        );
        let row = |name: &str, us: f64, cost: Option<f64>| {
            let cost = cost.map_or(String::new(), |c| format!("  ({c:.2}x)"));
            println!("  {name:<44} {us:>9.2} us{cost}");
        };
        row("particle-only step", r.particle_step_seconds * 1e6, None);
        row(
            "coupled step, uncorrected (default), 22 x 11",
            r.coupled_step_seconds * 1e6,
            Some(r.coupled_cost),
        );
        for c in &r.couplings {
            row(
                &format!("coupled step, {}", c.name),
                c.step_seconds * 1e6,
                Some(c.cost),
            );
        }
        println!(
            "  solver alone:   viscosity explicit (default)      | Crank-Nicolson\n                  \
             grid   us/step   ns/cell   ns/(cell log2 cells) | us/step   ns/cell   ns/(cell log2 cells)"
        );
        for g in &r.scaling {
            println!(
                "  {:>15} {:>9.1} {:>9.2} {:>9.3}              | {:>7.1} {:>9.2} {:>9.3}",
                format!("{} x {}", g.nx, g.ny),
                g.step_seconds * 1e6,
                g.ns_per_cell,
                g.ns_per_cell_log,
                g.crank_nicolson_step_seconds * 1e6,
                g.crank_nicolson_ns_per_cell,
                g.crank_nicolson_ns_per_cell_log
            );
        }
        println!("  Lees-Edwards fluid against the periodic fluid, no disks (100 x 100 box):");
        for g in &r.sheared {
            println!(
                "  {:>15} {:>9.1} us/step against {:>9.1}  ({:.2}x)",
                format!("{} x {}", g.nx, g.ny),
                g.sheared_step_seconds * 1e6,
                g.periodic_step_seconds * 1e6,
                g.cost
            );
        }
        if let Some(s) = r.stolen_seconds {
            println!("  {s:.1} s of CPU time taken by the host during the rounds");
        }
        return Ok(());
    }
    let threads = threads.map(|t| t as usize).unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if !scaling.is_empty() {
        let o = lanes::bench::ScalingOptions {
            sizes: scaling.into_iter().map(|n| n as usize).collect(),
            particle_steps,
            min_steps: steps.unwrap_or(300),
            warmup_steps: warmup,
            threads,
            repeat: repeat as usize,
            states,
            with_lammps: !no_lammps,
            lammps_max: 1_000_000,
        };
        return bench_scaling(&o, json);
    }
    let r = lanes::bench::run(&lanes::bench::BenchOptions {
        particles,
        steps: steps.unwrap_or(2000),
        warmup_steps: warmup,
        with_lammps: !no_lammps,
        threads,
        repeat: repeat as usize,
    })?;
    println!(
        "{} disks, {} steps after {} untimed, single thread; rates the best of {} rounds (an engine rate over runs spanning {} s), ratios their rounds' median",
        r.particles,
        r.steps,
        r.warmup_steps,
        r.repeat,
        lanes::bench::ENGINE_SPAN_SECONDS
    );
    println!(
        "  engine verlet  {:>12.3e} particle-steps/s  ({:.3} neighbour builds per step)",
        r.engine_verlet, r.builds_per_step
    );
    println!(
        "  engine gear    {:>12.3e} particle-steps/s  (gear costs {:.2}x verlet)",
        r.engine_gear, r.gear_cost
    );
    println!(
        "  engine verlet  {:>12.3e} particle-steps/s on {} threads ({:.2}x; a team of two from {} disks, all threads from {})",
        r.engine_verlet_parallel,
        r.threads,
        r.parallel_speedup,
        r.team_min_disks,
        r.parallel_min_disks
    );
    println!(
        "  lanes run      {:>12.3e} particle-steps/s  (verlet, one thread, its observers and outputs; {:.3} of the engine's rate)",
        r.lanes_run, r.run_over_engine
    );
    match (r.lammps, r.lammps_skin) {
        (Some(l), Some(s)) => println!(
            "  LAMMPS         {:>12.3e} particle-steps/s  (its default spatial sort on, best skin {s}); engine/LAMMPS: verlet {:.2}x, gear {:.2}x",
            l,
            r.ratio_verlet.unwrap_or(0.0),
            r.ratio_gear.unwrap_or(0.0)
        ),
        _ => println!("  LAMMPS         not run"),
    }
    if let Some(l) = r.lammps_parallel {
        println!(
            "  LAMMPS         {:>12.3e} particle-steps/s on {} MPI ranks; engine on {} threads / LAMMPS on {} ranks: {:.2}x",
            l,
            r.threads,
            r.threads,
            r.threads,
            r.ratio_verlet_parallel.unwrap_or(f64::NAN)
        );
    }
    if let Some(b) = r.peak_rss_bytes {
        println!(
            "  peak RSS {:.1} MiB ({:.0} bytes per disk)",
            b as f64 / 1048576.0,
            b as f64 / r.particles as f64
        );
    }
    print_stolen(r.stolen_seconds);
    if json {
        print_json_line(&r)?;
    }
    Ok(())
}

fn analyze_command(a: AnalyzeArgs) -> Result<()> {
    let AnalyzeArgs {
        trajectory,
        out,
        force,
    } = a;

    let report = lanes::analysis::analyze_dump(&trajectory)?;
    if report.frames.len() < 5 {
        eprintln!(
            "warning: {} has {} frames; the profiles average only the last {}",
            trajectory.display(),
            report.frames.len(),
            report.profile_frames
        );
    }
    match out {
        None => print!("{}", report.delta_csv()),
        Some(dir) => {
            let folder = claim_analysis(&dir, force)?;
            let written = (|| {
                lanes::io::write_atomic(&folder.file("delta.csv")?, report.delta_csv().as_bytes())?;
                lanes::io::write_atomic(
                    &folder.file("profiles.csv")?,
                    report.profiles_csv().as_bytes(),
                )?;
                analyze_pictures(&report, &folder)
            })();
            folder.finish(written)?;
            println!(
                "{} frames analysed (profiles over the last {}); delta.csv, profiles.csv, delta.png and profiles.png in {}",
                report.frames.len(),
                report.profile_frames,
                dir.display()
            );
        }
    }
    Ok(())
}

/// The folder of `lanes analyze -o DIR`: refused when it holds files lanes analyze did not
/// write (a run's) or an earlier analysis, unless `force` (which keeps those files and never
/// replaces them); its four outputs listed (and checked) before any is written.
fn claim_analysis(dir: &std::path::Path, force: bool) -> Result<Folder> {
    let locked = Folder::lock(dir, &lanes::analysis::KIND)?;
    let foreign = locked.foreign();
    if !foreign.is_empty() && !force {
        let shown: Vec<String> = (foreign.iter().take(3))
            .map(|p| p.strip_prefix(dir).unwrap_or(p).display().to_string())
            .collect();
        return Err(Error::io(
            dir,
            format!(
                "holds {} file(s) lanes analyze did not write ({}{}); give another output folder, or --force to write beside them (they are never replaced)",
                foreign.len(),
                shown.join(", "),
                if foreign.len() > 3 { ", ..." } else { "" }
            ),
        ));
    }
    let folder = locked.fresh(force, Default::default())?;
    for name in ["delta.csv", "profiles.csv", "delta.png", "profiles.png"] {
        if let Err(e) = folder.file(name) {
            return folder.finish(Err(e));
        }
    }
    Ok(folder)
}

/// `lanes analyze -o DIR`'s pictures: delta against the timestep, and the area-fraction
/// profiles of each type and in total.
fn analyze_pictures(r: &lanes::analysis::DumpReport, folder: &Folder) -> Result<()> {
    use lanes::plot::{Series, lines};
    let delta: Vec<(f64, f64)> = r.frames.iter().map(|&(t, d)| (t as f64, d)).collect();
    let one = [Series {
        label: String::new(),
        points: &delta,
    }];
    lines(
        &folder.file("delta.png")?,
        "segregation parameter",
        "timestep",
        "delta",
        &one,
    )?;
    let y = |k: usize| (k as f64 + 0.5) * r.strip_height;
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = (r.species.iter().zip(&r.profiles))
        .map(|(n, p)| {
            (
                format!("a_{n}"),
                p.iter().enumerate().map(|(k, &a)| (y(k), a)).collect(),
            )
        })
        .collect();
    let strips = r.profiles.first().map_or(0, |p| p.len());
    let total = (0..strips)
        .map(|k| (y(k), r.profiles.iter().map(|p| p[k]).sum()))
        .collect();
    curves.push(("c (all)".into(), total));
    let series: Vec<Series> = (curves.iter())
        .map(|(l, p)| Series {
            label: l.clone(),
            points: p,
        })
        .collect();
    lines(
        &folder.file("profiles.png")?,
        "area fraction profiles (last fifth of the frames)",
        "y",
        "area fraction",
        &series,
    )
}

/// One verification's result as `--json` prints it.
fn verification_json(r: &lanes::lammps::verify::CaseResult, steps: u64) -> serde_json::Value {
    serde_json::json!({
        "name": r.name,
        "passed": r.pass,
        "frames_compared": r.frames_compared,
        "max_position_deviation": r.worst.position,
        "max_velocity_deviation": r.worst.velocity,
        "growth_rate": r.growth_rate,
        "steps": steps,
        "tolerance": r.tolerance,
        "tolerance_steps": r.tolerance_steps,
        "statistics": r.statistics,
        "native_integrator": r.native_integrator,
        "native_statistics": r.native_statistics,
        "final_state": r.final_state,
        "mismatches": r.mismatches,
    })
}

/// A duration for people: 0.42 s, 8.3 s, 143 s.
fn seconds(s: f64) -> String {
    match s {
        s if s < 10.0 => format!("{s:.2} s"),
        s if s < 60.0 => format!("{s:.1} s"),
        s => format!("{s:.0} s"),
    }
}

/// A finite number above zero (for clap).
fn positive_number(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!("`{s}` is not a positive number")),
    }
}

/// `lanes bench --scaling N,N,...`: the table of rates per size and each round's spread.
fn bench_scaling(o: &lanes::bench::ScalingOptions, json: bool) -> Result<()> {
    let r = lanes::bench::scaling(o)?;
    println!(
        "scaling, Verlet, {} rounds (the sizes back to back in each); rates the best of the rounds, particle-steps/s",
        r.repeat
    );
    println!(
        "  {:>9}  {:>6}  {:>10}  {:>10}  {:>16}  {:>7}",
        "disks",
        "steps",
        "1 thread",
        format!("{} threads", r.threads),
        "speedup (median)",
        "builds"
    );
    for row in &r.rows {
        let best_parallel = lanes::bench::best(row.verlet_parallel.iter().copied());
        let (p, s) = match row.parallel_speedup {
            Some(s) => (format!("{best_parallel:.3e}"), format!("{s:.2}x")),
            None => ("-".into(), "-".into()),
        };
        let lammps = match (row.vs_lammps, row.lammps_skin) {
            (Some(v), Some(skin)) => {
                let mut t = format!(
                    "  LAMMPS {:.3e} (skin {skin}): {v:.1}x",
                    lanes::bench::best(row.lammps.iter().copied())
                );
                if let Some(vp) = row.vs_lammps_parallel {
                    t.push_str(&format!(
                        "; {} ranks {:.3e}: {vp:.1}x",
                        r.threads,
                        lanes::bench::best(row.lammps_parallel.iter().copied())
                    ));
                }
                t
            }
            _ => String::new(),
        };
        println!(
            "  {:>9}  {:>6}  {:>10.3e}  {p:>10}  {s:>16}  {:>7.3}{lammps}",
            row.particles, row.steps, row.verlet_best, row.builds_per_step
        );
    }
    let spreads: Vec<String> = r.cost_spread.iter().map(|s| format!("{s:.2}")).collect();
    println!(
        "  cost spread (slowest size's cost per particle-step over the fastest's) per round: {}; median {:.2}x",
        spreads.join(", "),
        r.cost_spread_median
    );
    print_stolen(r.stolen_seconds);
    if json {
        print_json_line(&r)?;
    }
    Ok(())
}

/// The CPU time the host took during a benchmark's rounds, when known.
fn print_stolen(seconds: Option<f64>) {
    if let Some(s) = seconds {
        println!("  CPU time taken by the host (steal) during the rounds: {s:.1} s");
    }
}

/// Print a bench result as one JSON line.
fn print_json_line(result: &impl serde::Serialize) -> Result<()> {
    let line = serde_json::to_string(result).map_err(|e| Error::Lammps(e.to_string()))?;
    println!("{line}");
    Ok(())
}

/// A start state from a file for `cfg`, its disks' speeds checked against the time step.
fn read_start(path: &std::path::Path, cfg: &Config) -> Result<lanes::system::System> {
    let sys = lanes::initial::initial_state(path, &lanes::recipe::fit(cfg))?;
    let flow = lanes::recipe::flow(cfg, &sys.cell)?;
    lanes::recipe::check_speeds(
        "integrator.dt",
        cfg.integrator.dt,
        &sys,
        Some(flow.as_ref()),
    )?;
    Ok(sys)
}

fn lammps(cmd: LammpsCommand) -> Result<()> {
    match cmd {
        LammpsCommand::Export(a) => lammps_export(a),
        LammpsCommand::GearOrder(a) => lammps_gear_order(a),
        LammpsCommand::Verify(a) => match a.config.clone() {
            Some(file) => verify_config(file, a),
            None => verify_cases(a),
        },
    }
}

fn lammps_export(a: LammpsExportArgs) -> Result<()> {
    let LammpsExportArgs {
        config,
        out,
        initial,
        set,
        force,
    } = a;

    let cfg = Config::load(config.as_deref(), &set)?;
    // The deck steps as LAMMPS does: its images across a sheared boundary lag by a tilt step.
    let mut stepped_as_lammps = cfg.clone();
    stepped_as_lammps.integrator.kind = lanes::config::IntegratorKind::LammpsVerlet;
    lanes::recipe::check_config_time_steps(&stepped_as_lammps)?;
    let (sys, prep) = match initial {
        Some(p) => (read_start(&p, &cfg)?, false),
        None => (lanes::recipe::random_state(&cfg), true),
    };
    let folder = Folder::claim(&out, &deck::EXPORT_KIND, force, Default::default())?;
    let opts = deck::DeckOptions {
        title: format!(
            "exported from {}",
            config
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or("the default config".into())
        ),
        data_file: "state.data".into(),
        dump_file: "trajectory.lammpstrj".into(),
        final_data: Some("final_state.data".into()),
        thermo_every: cfg.output.sample_every,
        check: cfg.integrator.rebuild_rule() != lanes::config::RebuildKind::EveryStep,
        skin: cfg.integrator.skin,
        sort: false,
    };
    let written = (|| {
        let text = deck::deck(&cfg, &sys, &deck::export_segments(&cfg, prep), &opts)?;
        let data = folder.file("state.data")?;
        lanes::io::write_atomic(&data, deck::data_file(&sys).as_bytes())?;
        lanes::io::write_atomic(&folder.file("in.lanes")?, text.as_bytes())
    })();
    folder.finish(written)?;
    println!(
        "wrote {0}/in.lanes and {0}/state.data; run with: cd {0} && lmp -in in.lanes",
        out.display()
    );
    Ok(())
}

fn lammps_gear_order(a: LammpsGearOrderArgs) -> Result<()> {
    let LammpsGearOrderArgs { out, force } = a;
    let folder = Folder::claim(&out, &verify::KIND, force, Default::default())?;
    let ran = gear_order_in(&folder);
    folder.finish(ran)
}

/// `lanes lammps gear-order` in its claimed folder.
fn gear_order_in(folder: &Folder) -> Result<()> {
    for name in ["collisions", "relaxation"] {
        let c = verify::case(name)?;
        let rows = verify::gear_vs_lammps(
            &c,
            &[0.15, 0.075, 0.0375, 0.01875],
            &folder.child(&format!("gear_{name}"), verify::CASE_KIND.manifest)?,
        )?;
        let ord = verify::orders(&rows);
        println!(
            "{name}: Gear vs LAMMPS velocity Verlet at t = {}",
            c.steps() as f64 * c.config.integrator.dt
        );
        for (k, r) in rows.iter().enumerate() {
            let o = if k > 0 {
                format!("  order {:.2}", ord[k - 1])
            } else {
                String::new()
            };
            println!(
                "  dt {:<8} max |dx| {:.3e}  max |dv| {:.3e}{o}",
                r.dt, r.position, r.velocity
            );
        }
    }
    Ok(())
}

fn verify_config(file: PathBuf, a: LammpsVerifyArgs) -> Result<()> {
    let LammpsVerifyArgs {
        set,
        initial,
        steps,
        json,
        out,
        force,
        ..
    } = a;

    let cfg = Config::load(Some(&file), &set)?;
    let state = match &initial {
        Some(p) => read_start(p, &cfg)?,
        None => lanes::recipe::prepare(&cfg)?,
    };
    let name = file
        .file_stem()
        .unwrap_or_default()
        .to_string_lossy()
        .to_string();
    let c = verify::config_case(&name, cfg, state, steps.unwrap_or(2000));
    let folder = Folder::claim(&out, &verify::KIND, force, Default::default())?;
    let r = folder.finish(
        folder
            .child(&name, verify::CASE_KIND.manifest)
            .and_then(|dir| verify::run_case(&c, &dir)),
    )?;
    println!("{}", r.line());
    if json {
        print_json_line(&verification_json(&r, c.steps()))?;
    }
    if r.pass {
        Ok(())
    } else {
        Err(Error::Verification(format!("{name}: tolerance exceeded")))
    }
}

fn verify_cases(a: LammpsVerifyArgs) -> Result<()> {
    let LammpsVerifyArgs {
        case,
        out,
        force,
        json,
        ..
    } = a;

    let names: Vec<&str> = if case == "all" {
        verify::names()
    } else {
        vec![case.as_str()]
    };
    for name in &names {
        verify::case(name)?;
    }
    let folder = Folder::claim(&out, &verify::KIND, force, Default::default())?;
    let (mut failed, mut cases) = (vec![], vec![]);
    let ran = (|| {
        for name in names {
            let c = verify::case(name)?;
            let r = verify::run_case(&c, &folder.child(name, verify::CASE_KIND.manifest)?)?;
            println!("{}", r.line());
            if !r.pass {
                failed.push(name);
            }
            cases.push(verification_json(&r, c.steps()));
        }
        Ok(())
    })();
    folder.finish(ran)?;
    if json {
        print_json_line(&serde_json::json!({ "passed": failed.is_empty(), "cases": cases }))?;
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Error::Verification(format!(
            "tolerance exceeded in: {}",
            failed.join(", ")
        )))
    }
}
