//! How long a cache line takes to pass between two threads: `pingpong [ROUND_TRIPS]` bounces
//! a counter between two atomics written by two threads (10^6 round trips by default) and
//! prints the mean round trip. On a VM the figure follows where the host puts the vCPUs (see
//! docs/performance.md, the team of two).
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let (ping, pong) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
    let (ping2, pong2) = (ping.clone(), pong.clone());
    let other = std::thread::spawn(move || {
        for k in 1..=n {
            while ping2.load(Ordering::Acquire) != k {
                std::hint::spin_loop();
            }
            pong2.store(k, Ordering::Release);
        }
    });
    let t = std::time::Instant::now();
    for k in 1..=n {
        ping.store(k, Ordering::Release);
        while pong.load(Ordering::Acquire) != k {
            std::hint::spin_loop();
        }
    }
    let ns = t.elapsed().as_nanos() as f64 / n as f64;
    other.join().expect("the other thread");
    println!("round trip {ns:.1} ns");
}
