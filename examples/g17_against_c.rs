//! `lanes::io::g17` against C's `snprintf("%.17g")` (glibc) for N random doubles (default
//! 10^8): random bit patterns and log-uniform magnitudes from 10^-20 to 10^40, both signs.
//! Prints the count checked and exits non-zero at the first difference.
//! Usage: cargo run --release --example g17_against_c [N] [SEED]
use rand::{RngExt, SeedableRng};

unsafe extern "C" {
    fn snprintf(s: *mut std::ffi::c_char, n: usize, format: *const std::ffi::c_char, ...) -> i32;
}

fn c(x: f64, buf: &mut [u8; 64]) -> &str {
    // SAFETY: the buffer holds any %.17g of a double (at most 24 bytes and the NUL).
    let n = unsafe { snprintf(buf.as_mut_ptr().cast(), buf.len(), c"%.17g".as_ptr(), x) };
    std::str::from_utf8(&buf[..n as usize]).expect("ASCII")
}

fn main() {
    let mut args = std::env::args().skip(1);
    let n: u64 = args
        .next()
        .map_or(100_000_000, |s| s.parse().expect("a count"));
    let seed: u64 = args.next().map_or(1, |s| s.parse().expect("a seed"));
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let (mut buf, mut out, mut checked) = ([0u8; 64], String::new(), 0u64);
    for i in 0..n {
        let x = match i % 2 {
            0 => f64::from_bits(rng.random::<u64>()),
            _ => {
                10f64.powf(rng.random_range(-20.0..40.0))
                    * if rng.random_bool(0.5) { -1.0 } else { 1.0 }
            }
        };
        if !x.is_normal() {
            continue;
        }
        out.clear();
        lanes::io::push_g17(&mut out, x);
        let want = c(x, &mut buf);
        if out != want {
            eprintln!("{x:e} ({:#x}): lanes {out}, C {want}", x.to_bits());
            std::process::exit(1);
        }
        checked += 1;
    }
    println!("{checked} doubles equal to C's %.17g (seed {seed})");
}
