//! The 17 significant decimal digits of a double, correctly rounded (ties to even): the digits
//! and exponent of `format!("{x:.16e}")`, and of C's `printf("%.16e")`, computed exactly in
//! 128-bit integers for the magnitudes lanes' files hold.
//!
//! A positive normal double is x = m 2^e with m < 2^53. Its digits at the decimal exponent k
//! (10^k <= x < 10^(k+1)) are N = x 10^(16 - k) rounded to an integer, 10^16 <= N < 10^17:
//! - for k <= 16 (p = 16 - k >= 0) N = m 5^p 2^(e + p), an integer m 5^p (< 2^128 for p <= 32)
//!   shifted by e + p, the bits shifted out the exact fraction;
//! - for k > 16 N = (m 2^e) / 10^(k - 16), an integer division of m 2^e (< 2^128 for e <= 74)
//!   with its exact remainder.
//!
//! So every x from 10^-16 to 2^127 (about 1.7 10^38) gets its digits from a few integer
//! operations, where the formatter of the standard library takes about 2 400 instructions a
//! number (its exact mode falls back on big integers for many doubles); [`seventeen`] says None
//! outside that range and the caller formats the number the slow way. k is estimated from the
//! binary exponent, floor(log10 2^(e + 52)), and is that or one more.

/// base^j for j = 0..N.
const fn powers<const N: usize>(base: u128) -> [u128; N] {
    let mut t = [1u128; N];
    let mut i = 1;
    while i < N {
        t[i] = t[i - 1] * base;
        i += 1;
    }
    t
}

/// 5^p for p = 0..=32 (5^32 < 2^75, so m 5^p < 2^128 for every m < 2^53).
const POW5: [u128; 33] = powers(5);

/// 10^j for j = 0..=22 (the divisors of the k > 16 case up to x < 2^127, 10^38).
const POW10: [u128; 23] = powers(10);

/// The digits' bounds: 10^16 <= N < 10^17.
const LOW: u128 = 10_000_000_000_000_000;
const HIGH: u128 = 100_000_000_000_000_000;

/// x 10^(16 - k) for x = m 2^e: its integer part and how its fraction compares with 1/2.
fn scaled(m: u64, e: i32, k: i32) -> Option<(u128, std::cmp::Ordering)> {
    use std::cmp::Ordering::*;
    let p = 16 - k;
    if p >= 0 {
        let a = u128::from(m) * *POW5.get(p as usize)?;
        let t = e + p;
        if t >= 0 {
            // An integer: no fraction (Less than a half, so not rounded up).
            let q = a.checked_shl(t as u32).filter(|q| q >> t == a)?;
            return Some((q, Less));
        }
        let s = (-t) as u32;
        if s >= 128 {
            return None;
        }
        let (q, r, half) = (a >> s, a & ((1u128 << s) - 1), 1u128 << (s - 1));
        return Some((q, r.cmp(&half)));
    }
    if e > 74 {
        return None;
    }
    let b = u128::from(m) << e;
    let d = *POW10.get((-p) as usize)?;
    let (q, r) = (b / d, b % d);
    Some((q, (2 * r).cmp(&d)))
}

/// The 17 significant digits (ASCII) and the decimal exponent of a positive normal `x`, as
/// `format!("{x:.16e}")` gives them, when 10^-16 <= x < 2^127; None otherwise (and for zero,
/// subnormals, infinities, NaN and negative numbers).
pub fn seventeen(x: f64) -> Option<([u8; 17], i32)> {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    if bits >> 63 != 0 || biased == 0 || biased == 0x7ff {
        return None;
    }
    let m = (bits & ((1u64 << 52) - 1)) | (1u64 << 52);
    let e = biased - 1075;
    // floor(e2 log10 2) for the binary exponent e2 (exact for |e2| < 1650); k is it or one more.
    let e2 = i64::from(e + 52);
    // (At the lower end of the range 10^-(16 + 1) overflows: then k is the one more.)
    let mut k = ((e2 * 78_913) >> 18) as i32;
    let (mut q, frac) = match scaled(m, e, k) {
        Some(found) if found.0 < HIGH => found,
        _ => {
            k += 1;
            scaled(m, e, k)?
        }
    };
    if !(LOW..HIGH).contains(&q) {
        return None;
    }
    if frac == std::cmp::Ordering::Greater || (frac == std::cmp::Ordering::Equal && q % 2 == 1) {
        q += 1;
        if q == HIGH {
            (q, k) = (LOW, k + 1);
        }
    }
    let mut digits = [b'0'; 17];
    let q = q as u64;
    let (high, low) = ((q / 100_000_000) as u32, (q % 100_000_000) as u32);
    write_digits(&mut digits[..9], high);
    write_digits(&mut digits[9..], low);
    Some((digits, k))
}

/// "00" to "99".
const PAIRS: [u8; 200] = {
    let mut t = [0u8; 200];
    let mut i = 0;
    while i < 100 {
        t[2 * i] = b'0' + (i / 10) as u8;
        t[2 * i + 1] = b'0' + (i % 10) as u8;
        i += 1;
    }
    t
};

/// The decimal digits of `n` filling `out` (leading zeros; `n` < 10^out.len()), two at a time.
fn write_digits(out: &mut [u8], mut n: u32) {
    let mut end = out.len();
    while end >= 2 {
        let pair = (n % 100) as usize;
        n /= 100;
        out[end - 2..end].copy_from_slice(&PAIRS[2 * pair..2 * pair + 2]);
        end -= 2;
    }
    if end == 1 {
        out[0] = b'0' + (n % 10) as u8;
    }
}

#[cfg(test)]
mod tests {
    use super::seventeen;
    use rand::{RngExt, SeedableRng};

    /// The digits and exponent of the standard library's exact formatting.
    fn by_fmt(x: f64) -> ([u8; 17], i32) {
        let s = format!("{x:.16e}");
        let (mantissa, exp) = s.split_once('e').unwrap();
        let mut d = [0u8; 17];
        for (d, c) in d.iter_mut().zip(mantissa.bytes().filter(|c| *c != b'.')) {
            *d = c;
        }
        (d, exp.parse().unwrap())
    }

    /// Within the range every number is checked against the formatter; outside it None.
    fn check(x: f64) -> bool {
        match seventeen(x) {
            Some(got) => {
                assert_eq!(got, by_fmt(x), "{x:e} ({:#x})", x.to_bits());
                true
            }
            None => {
                let inside = x > 1e-16 && x < 1.7e38;
                assert!(!inside, "{x:e} inside the range without digits");
                false
            }
        }
    }

    /// Numbers of every magnitude in the range, log-uniform, and random bit patterns.
    #[test]
    fn random_numbers_have_the_formatters_digits() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(1017);
        let mut inside = 0;
        for _ in 0..300_000 {
            let x = 10f64.powf(rng.random_range(-16.5..38.5));
            inside += usize::from(check(x));
            check(f64::from_bits(rng.random::<u64>() >> 1));
        }
        assert!(inside > 250_000, "{inside}");
    }

    /// Exact ties (j 2^-n has an exact decimal expansion; where its 18th digit is a final 5 the
    /// digits round to even), the neighbours of every power of ten and of the range's ends, and
    /// roundings that carry into the next power of ten.
    #[test]
    fn ties_powers_of_ten_and_edges_have_the_formatters_digits() {
        let mut ties = 0;
        for j in (1u64..4000).step_by(2) {
            for n in 1..70 {
                let x = j as f64 * 2f64.powi(-n);
                check(x);
                // A tie: the exact expansion ends in a 5 at the 18th digit.
                let s = format!("{x:.40e}");
                let d: Vec<u8> = s
                    .split_once('e')
                    .unwrap()
                    .0
                    .bytes()
                    .filter(|c| *c != b'.')
                    .collect();
                ties += usize::from(d[17] == b'5' && d[18..].iter().all(|&c| c == b'0'));
            }
        }
        assert!(ties > 100, "{ties}");
        assert_eq!(&seventeen(2f64.powi(-25)).unwrap().0, b"29802322387695312");
        for k in -17..40 {
            let p = 10f64.powi(k);
            for d in -300i64..300 {
                check(f64::from_bits((p.to_bits() as i64 + d) as u64));
                check(9.999_999_999_999_999_5 * p / 10.0);
            }
        }
        for x in [
            f64::MIN_POSITIVE,
            f64::MAX,
            2f64.powi(127),
            2f64.powi(53),
            1e-16,
            1e16,
        ] {
            check(x);
            check(f64::from_bits(x.to_bits() - 1));
        }
        assert_eq!(seventeen(-1.0), None);
        assert_eq!(seventeen(0.0), None);
        assert_eq!(seventeen(f64::NAN), None);
        assert_eq!(seventeen(f64::INFINITY), None);
        assert_eq!(seventeen(f64::from_bits(1)), None);
    }
}
