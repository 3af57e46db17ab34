//! Seed corpora for the fuzz targets: `cargo run --release --example fuzz_seeds -- DIR`
//! (scripts/fuzz calls it with fuzz/corpus).
fn main() {
    let dir = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "fuzz/corpus".into());
    if let Err(e) = lanes::fuzzing::write_seeds(dir.as_ref(), "configs".as_ref()) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
