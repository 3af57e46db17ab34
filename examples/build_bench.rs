//! Neighbour build and contact-loop timing: `build_bench [PARTICLES]` (default: the standard
//! case), the build on 1 and 2 threads.
fn main() {
    let n = std::env::args().nth(1).and_then(|a| a.parse().ok());
    let cfg = lanes::bench::config_for(n);
    let mut state = lanes::bench::bench_state(&cfg).unwrap();
    state.wrap_all(&lanes::params::Tuning::default());
    let mut l = lanes::neighbor::VerletList::new(1.0, Default::default());
    for threads in [1, 2] {
        let reps = (2_000_000 / state.len()).clamp(3, 200);
        let per = lanes::parallel::with_threads(threads, || {
            l.build(&state);
            let t = std::time::Instant::now();
            for _ in 0..reps {
                l.build(&state);
            }
            t.elapsed().as_secs_f64() / reps as f64
        });
        println!(
            "{} disks, {threads} thread(s): build {:.1} us ({:.0} ns per disk), {} pairs",
            state.len(),
            per * 1e6,
            per * 1e9 / state.len() as f64,
            l.pairs.len()
        );
    }
    let mut sys = state.clone();
    let mut contacts = lanes::model::Contacts::new(
        lanes::model::contact::linear::LinearDamped::paper(0.8),
        &sys.species,
    );
    let tuning = lanes::params::Tuning::default();
    let mut scratch = lanes::model::pairs::Scratch::default();
    let reps = (3_000_000 / state.len()).clamp(3, 2000);
    let t = std::time::Instant::now();
    for _ in 0..reps {
        sys.clear_forces(&tuning);
        use lanes::model::ContactModel;
        contacts.add_forces(true, &l, &mut scratch, false, &tuning, &mut sys);
    }
    let per = t.elapsed().as_secs_f64() / reps as f64;
    println!(
        "listed contact forces: {:.1} us ({:.1} ns per pair)",
        per * 1e6,
        per * 1e9 / l.pairs.len() as f64
    );
}
