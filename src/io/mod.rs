//! Files: LAMMPS dumps (written here with 17 significant digits and LAMMPS's triclinic bounds;
//! read here or through chemfiles), LAMMPS data files (atom_style sphere), checkpoints, and the
//! atomic writes that keep a failed run from leaving half-written files.

pub mod data;
pub mod dump;
pub mod initial;

pub use initial::initial_state;

use crate::error::{Error, Result};
use std::path::Path;

/// `printf("%.17g")` for f64: 17 significant digits, trailing zeros removed, exponent form
/// when the exponent is < -4 or >= 17, as C prints it. A subnormal number (below 2.2e-308 in
/// magnitude) is written as a zero of its sign: C's `strtod` reports it as out of range, and
/// chemfiles then refuses the whole file.
pub fn g17(x: f64) -> String {
    if x == 0.0 || x.is_subnormal() {
        return if x.is_sign_negative() {
            "-0".into()
        } else {
            "0".into()
        };
    }
    if !x.is_finite() {
        return if x.is_nan() {
            "nan".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    let sci = format!("{:.16e}", x);
    let (mant, exp) = sci.split_once('e').expect("exponent");
    let exp: i32 = exp.parse().expect("integer exponent");
    if !(-4..17).contains(&exp) {
        let mant = strip_zeros(mant);
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{mant}e{sign}{:02}", exp.abs())
    } else {
        let decimals = (16 - exp).max(0) as usize;
        strip_zeros(&format!("{:.*}", decimals, x)).to_string()
    }
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// A file written under a temporary name in its folder ([`temp_name`]) and renamed to its own
/// when complete, so that an interrupted or failed run never leaves a half-written file under a
/// final name.
pub struct AtomicFile {
    path: std::path::PathBuf,
    tmp: std::path::PathBuf,
    out: Option<std::io::BufWriter<std::fs::File>>,
    sink: std::io::Sink,
}

impl AtomicFile {
    /// Start writing `path`.
    pub fn create(path: impl Into<std::path::PathBuf>) -> Result<AtomicFile> {
        let path = path.into();
        let tmp = temp_name(&path);
        let f = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        Ok(AtomicFile {
            path,
            tmp,
            out: Some(std::io::BufWriter::new(f)),
            sink: std::io::sink(),
        })
    }

    /// The writer (until [`finish`](Self::finish); after it, a sink that discards).
    pub fn writer(&mut self) -> &mut dyn std::io::Write {
        match self.out.as_mut() {
            Some(w) => w,
            None => &mut self.sink,
        }
    }

    /// An error writing the file, naming its temporary path.
    pub fn err(&self, e: std::io::Error) -> Error {
        Error::io(&self.tmp, e)
    }

    /// Flush and give the file its name (once; later calls do nothing).
    pub fn finish(&mut self) -> Result<()> {
        use std::io::Write;
        let Some(mut out) = self.out.take() else {
            return Ok(());
        };
        out.flush().map_err(|e| Error::io(&self.tmp, e))?;
        drop(out);
        std::fs::rename(&self.tmp, &self.path).map_err(|e| Error::io(&self.path, e))
    }
}

/// Save a state as a JSON checkpoint (exact) and a LAMMPS data file beside it (`.data`).
pub fn write_state(sys: &crate::system::System, json: &Path) -> Result<()> {
    let sys = &*sys.by_id();
    let text = serde_json::to_string(sys).map_err(|e| Error::io(json, e))?;
    write_atomic(json, text.as_bytes())?;
    write_atomic(
        &json.with_extension("data"),
        data::to_data_string(sys).as_bytes(),
    )
}

/// Write `contents` to `path` atomically: a temporary file in the same folder, then a rename.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let tmp = temp_name(path);
    std::fs::write(&tmp, contents).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// The temporary name used while `path` is being written.
pub fn temp_name(path: &Path) -> std::path::PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.partial"))
}

#[cfg(test)]
mod tests {
    use super::g17;

    #[test]
    fn matches_c_printf() {
        // Reference strings as printed by C's printf("%.17g").
        let cases = [
            (0.1, "0.10000000000000001"),
            (100.0, "100"),
            (0.5, "0.5"),
            (-4.8, "-4.7999999999999998"),
            (1e-5, "1.0000000000000001e-05"),
            (123456789012345678.0, "1.2345678901234568e+17"),
            (3.5, "3.5"),
            (0.0001, "0.0001"),
        ];
        for (x, s) in cases {
            assert_eq!(g17(x), s, "{x}");
            assert_eq!(g17(x).parse::<f64>().unwrap(), x);
        }
    }

    /// Subnormals become zeros of their sign; the smallest normal numbers are kept.
    #[test]
    fn subnormals_are_written_as_signed_zeros() {
        assert_eq!(g17(-7.4e-323), "-0");
        assert_eq!(g17(f64::from_bits(1)), "0");
        assert_eq!(g17(f64::MIN_POSITIVE), "2.2250738585072014e-308");
        assert_eq!(g17(-f64::MIN_POSITIVE), "-2.2250738585072014e-308");
    }
}
