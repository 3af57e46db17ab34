//! Per-disk vectors two disks at a time: the Vec2 values of disks i and i + 1 as the lanes of
//! one f64x4, (x_i, y_i, x_i+1, y_i+1), and a per-disk scalar spread over its disk's two lanes.
//! A pass written on these does each lane's arithmetic as the scalar formula does it (so the
//! same bits) with one vector load and store per two disks. Gear's pass (`integrate::gear`) is
//! written so: the compiler's own vectors of its loop over Vec2 values spent about as many
//! instructions splitting and merging the x and y parts as computing, and the lanes made the
//! Gear step 1.12x faster (docs/performance.md). Passes bound by memory rather than by
//! arithmetic gain nothing from it (Verlet's kick-drift and the drag pass were measured so).

use crate::boundary::Vec2;
use wide::f64x4;

/// The coordinates of a run of Vec2 values, x and y of each in turn.
#[inline(always)]
pub fn flat(v: &[Vec2]) -> &[f64] {
    bytemuck::cast_slice(v)
}

/// [`flat`], to write.
#[inline(always)]
pub fn flat_mut(v: &mut [Vec2]) -> &mut [f64] {
    bytemuck::cast_slice_mut(v)
}

/// Two disks' vectors from four coordinates of a [`flat`] run.
#[inline(always)]
pub fn load(s: &[f64]) -> f64x4 {
    f64x4::new([s[0], s[1], s[2], s[3]])
}

/// Store two disks' vectors into four coordinates of a [`flat_mut`] run.
#[inline(always)]
pub fn store(s: &mut [f64], v: f64x4) {
    s.copy_from_slice(&v.to_array());
}

/// Two disks' scalars, each in its disk's two lanes.
#[inline(always)]
pub fn spread(s: &[f64]) -> f64x4 {
    f64x4::new([s[0], s[0], s[1], s[1]])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lanes are the disks' coordinates in order, and a store puts them back.
    #[test]
    fn lanes_hold_two_disks_in_order() {
        let mut v = vec![
            Vec2::new(1.0, 2.0),
            Vec2::new(3.0, 4.0),
            Vec2::new(5.0, 6.0),
        ];
        assert_eq!(flat(&v), &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let two = load(&flat(&v)[2..6]);
        assert_eq!(two.to_array(), [3.0, 4.0, 5.0, 6.0]);
        store(&mut flat_mut(&mut v)[0..4], two * f64x4::splat(2.0));
        assert_eq!(v[0], Vec2::new(6.0, 8.0));
        assert_eq!(v[1], Vec2::new(10.0, 12.0));
        assert_eq!(spread(&[7.0, 9.0]).to_array(), [7.0, 7.0, 9.0, 9.0]);
    }
}
