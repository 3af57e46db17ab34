//! Where the force loop's time goes: `force_split STATE [MARGIN]` builds the list of a warmed
//! state (a checkpoint, as `profile_steps state=FILE` writes it) and times the contact forces
//! of the whole list, of its head alone (the pairs touching at the build) and of the head with
//! the tail's pairs within MARGIN of touching (default 0.3), and prints how the tail's gaps
//! (|d| - r_i - r_j, in skins) are spread. The two shorter lists give the forces of the whole
//! one only at the build, where no pair of the tail touches: they time the loop, nothing else.
use lanes::model::ContactModel;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: force_split STATE [MARGIN]");
        std::process::exit(2);
    };
    let margin: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(0.3);
    let cfg = lanes::bench::config_for(None);
    let tuning = lanes::params::Tuning::default();
    let mut state =
        lanes::initial::read_checkpoint(std::path::Path::new(path), cfg.system.boundary).unwrap();
    let order = state.spatial_order(&tuning);
    state.reorder(&order, &tuning);
    state.wrap_all(&tuning);
    let mut whole = lanes::neighbor::VerletList::new(cfg.integrator.skin, tuning);
    whole.build(&state);
    if whole.contacts.len() != 1 {
        eprintln!(
            "force_split: the list must be one chunk (at most {} pairs)",
            tuning.pair_chunk
        );
        std::process::exit(2);
    }
    let shifts = lanes::neighbor::ImageShifts::new(&state.cell);
    let head = whole.contacts[0] as usize;
    // Each tail pair's gap |d| - r_i - r_j, in skins.
    let gaps: Vec<f64> = (head..whole.pairs.len())
        .map(|k| {
            let [i, j] = whole.pairs[k].map(|i| i as usize);
            let d = state.pos[i] - state.pos[j] - shifts.get(whole.codes[k]).0;
            (d.norm() - state.radius[i] - state.radius[j]) / whole.skin
        })
        .collect();
    // The head, and of the tail the pairs with a gap below `within` skins, in order.
    let cut = |within: f64| {
        let kept: Vec<usize> = (0..whole.pairs.len())
            .filter(|&k| k < head || gaps[k - head] < within)
            .collect();
        let mut list = whole.clone();
        list.pairs = kept.iter().map(|&k| whole.pairs[k]).collect();
        list.codes = kept.iter().map(|&k| whole.codes[k]).collect();
        list
    };
    let (heads, near) = (cut(f64::NEG_INFINITY), cut(margin));
    println!(
        "{} disks, skin {}: {} pairs, {head} in the head, {} in the tail, {} of them within {margin} skins",
        state.len(),
        whole.skin,
        whole.pairs.len(),
        gaps.len(),
        near.pairs.len() - head
    );
    for q in 1..=8 {
        let t = q as f64 / 8.0;
        let below = gaps.iter().filter(|&&g| g < t).count();
        println!(
            "  tail gaps below {t:.3} skins: {:.3}",
            below as f64 / gaps.len().max(1) as f64
        );
    }
    let mut contacts = lanes::model::Contacts::new(
        lanes::model::contact::linear::LinearDamped::paper(cfg.contact.restitution),
        &state.species,
    );
    let mut scratch = lanes::model::pairs::Scratch::default();
    for round in 0..5 {
        for (name, list) in [
            ("whole list", &whole),
            ("head", &heads),
            ("head and near", &near),
        ] {
            let mut sys = state.clone();
            let reps = 4000;
            let t = std::time::Instant::now();
            for _ in 0..reps {
                sys.clear_forces(&tuning);
                contacts.add_forces(false, list, &mut scratch, false, &tuning, &mut sys);
            }
            let per = t.elapsed().as_secs_f64() / reps as f64;
            println!("  round {round}, {name}: {:.2} us", per * 1e6);
        }
    }
}
