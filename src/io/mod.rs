//! Files: LAMMPS dumps (written here with 17 significant digits and LAMMPS's triclinic bounds;
//! read here or through chemfiles), LAMMPS data files (atom_style sphere), checkpoints, and the
//! atomic writes that keep a failed run from leaving half-written files.

pub mod data;
pub mod digits;
pub mod dump;
pub mod folder;
pub mod text;

pub use folder::Folder;

use crate::error::{Error, Result};
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

/// `printf("%.17g")` for f64: 17 significant digits, trailing zeros removed, exponent form
/// when the exponent is < -4 or >= 17, as C prints it. A subnormal number (below 2.2e-308 in
/// magnitude) is written as a zero of its sign: C's `strtod` reports it as out of range, and
/// chemfiles then refuses the whole file.
pub fn g17(x: f64) -> String {
    let mut out = String::with_capacity(24);
    push_g17(&mut out, x);
    out
}

/// An integer's decimal text appended to `out` (as `{}` writes it).
pub fn push_int(out: &mut String, i: impl itoa::Integer) {
    out.push_str(itoa::Buffer::new().format(i));
}

/// [`g17`] appended to `out`.
pub fn push_g17(out: &mut String, x: f64) {
    if x == 0.0 || x.is_subnormal() {
        out.push_str(if x.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    if !x.is_finite() {
        out.push_str(match (x.is_nan(), x > 0.0) {
            (true, _) => "nan",
            (false, true) => "inf",
            (false, false) => "-inf",
        });
        return;
    }
    // The 17 significant digits, correctly rounded, once; the fixed form is made from the same
    // digits (rounding at the same decimal place gives the same ones), not formatted again.
    // The text is made in one buffer of bytes: the sign, the digits up to the last that is not
    // a zero (C's %g drops trailing zeros, and the point when none follow it), the exponent.
    let (digits, exp) = digits::seventeen(x.abs()).unwrap_or_else(|| formatted_digits(x.abs()));
    let last = digits.iter().rposition(|&d| d != b'0').unwrap_or(0);
    let mut buf = [0u8; 32];
    let mut n = 0;
    let mut put = |bytes: &[u8]| {
        buf[n..n + bytes.len()].copy_from_slice(bytes);
        n += bytes.len();
    };
    if x < 0.0 {
        put(b"-");
    }
    if !(-4..17).contains(&exp) {
        put(&digits[..1]);
        if last > 0 {
            put(b".");
            put(&digits[1..=last]);
        }
        put(if exp < 0 { b"e-" } else { b"e+" });
        let e = exp.unsigned_abs();
        match e {
            100.. => put(&[
                b'0' + (e / 100) as u8,
                b'0' + (e / 10 % 10) as u8,
                b'0' + (e % 10) as u8,
            ]),
            _ => put(&[b'0' + (e / 10) as u8, b'0' + (e % 10) as u8]),
        }
    } else if exp < 0 {
        put(b"0.");
        put(&b"000"[..(-exp - 1) as usize]);
        put(&digits[..=last]);
    } else {
        let point = exp as usize + 1;
        put(&digits[..point]);
        if last >= point {
            put(b".");
            put(&digits[point..=last]);
        }
    }
    out.push_str(std::str::from_utf8(&buf[..n]).expect("ASCII digits"));
}

/// The 17 digits and the exponent of `format!("{x:.16e}")` for a positive `x`, from the
/// formatter: the numbers outside [`digits::seventeen`]'s range.
fn formatted_digits(x: f64) -> ([u8; 17], i32) {
    let s = format!("{x:.16e}");
    let (mantissa, exp) = s.split_once('e').expect("exponent");
    let mut digits = [b'0'; 17];
    for (d, c) in digits
        .iter_mut()
        .zip(mantissa.bytes().filter(|c| *c != b'.'))
    {
        *d = c;
    }
    (digits, exp.parse().expect("integer exponent"))
}

/// A file written under a temporary name in its folder ([`temp_name`]) and renamed to its own
/// when complete, so that an interrupted or failed run never leaves a half-written file under a
/// final name. It keeps the length and CRC-32 of what it has written, so that a checkpoint can
/// record them ([`mark`](Self::mark)) and a resumed run continue the file from exactly there
/// ([`resume`](Self::resume)).
pub struct AtomicFile {
    path: std::path::PathBuf,
    tmp: std::path::PathBuf,
    state: FileState,
    sink: std::io::Sink,
}

enum FileState {
    /// Not opened yet ([`AtomicFile::new`]).
    Closed,
    Open(Tracked),
    /// Renamed to its name; later writes are discarded.
    Finished,
}

/// The open file with the length and CRC-32 of everything written to it.
struct Tracked {
    out: std::io::BufWriter<std::fs::File>,
    crc: crc32fast::Hasher,
    bytes: u64,
}

impl std::io::Write for Tracked {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.out.write(buf)?;
        self.crc.update(&buf[..n]);
        self.bytes += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// How much of a file a checkpoint holds: its name in the run folder, its length and the
/// CRC-32 of those bytes.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FileMark {
    pub file: String,
    pub bytes: u64,
    pub crc32: u32,
}

impl AtomicFile {
    /// A file to be written at `path`, opened by [`start`](Self::start) or
    /// [`resume`](Self::resume).
    pub fn new(path: impl Into<std::path::PathBuf>) -> AtomicFile {
        let path = path.into();
        AtomicFile {
            tmp: temp_name(&path),
            path,
            state: FileState::Closed,
            sink: std::io::sink(),
        }
    }

    /// Start writing `path` (from empty).
    pub fn create(path: impl Into<std::path::PathBuf>) -> Result<AtomicFile> {
        let mut f = AtomicFile::new(path);
        f.start()?;
        Ok(f)
    }

    /// Open the temporary file empty.
    pub fn start(&mut self) -> Result<()> {
        let f = create_temp(&self.tmp)?;
        self.state = FileState::Open(Tracked {
            out: std::io::BufWriter::new(f),
            crc: crc32fast::Hasher::new(),
            bytes: 0,
        });
        Ok(())
    }

    /// Continue the file from a checkpoint's `mark`: the temporary file (or, when the run had
    /// already given the file its name, the named one, taken back) must begin with the marked
    /// bytes; what follows them (written after the checkpoint) is cut off.
    pub fn resume(&mut self, mark: &FileMark) -> Result<()> {
        use std::io::{Read, Seek};
        if std::fs::symlink_metadata(&self.tmp).is_err() && self.path.exists() {
            std::fs::rename(&self.path, &self.tmp).map_err(|e| {
                Error::io(
                    &self.path,
                    format!("cannot take it back to continue it: {e}"),
                )
            })?;
        }
        let tmp = &self.tmp;
        let mut f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(libc::O_NOFOLLOW)
            .open(tmp)
            .map_err(|e| Error::io(tmp, format!("cannot open it to continue it: {e}")))?;
        let len = (f.metadata())
            .map_err(|e| Error::io(tmp, format!("cannot read it: {e}")))?
            .len();
        if len < mark.bytes {
            return Err(Error::io(
                tmp,
                format!(
                    "holds {len} bytes, fewer than the {} the checkpoint recorded",
                    mark.bytes
                ),
            ));
        }
        let mut crc = crc32fast::Hasher::new();
        let mut rest = mark.bytes;
        let mut buf = vec![0u8; 1 << 20];
        while rest > 0 {
            let n = rest.min(buf.len() as u64) as usize;
            f.read_exact(&mut buf[..n])
                .map_err(|e| Error::io(tmp, format!("cannot read it: {e}")))?;
            crc.update(&buf[..n]);
            rest -= n as u64;
        }
        if crc.clone().finalize() != mark.crc32 {
            return Err(Error::io(
                tmp,
                format!(
                    "its first {} bytes differ from those the checkpoint recorded (CRC-32)",
                    mark.bytes
                ),
            ));
        }
        f.set_len(mark.bytes)
            .map_err(|e| Error::io(tmp, format!("cannot cut it back to the checkpoint: {e}")))?;
        f.seek(std::io::SeekFrom::Start(mark.bytes))
            .map_err(|e| Error::io(tmp, format!("cannot read it: {e}")))?;
        self.state = FileState::Open(Tracked {
            out: std::io::BufWriter::new(f),
            crc,
            bytes: mark.bytes,
        });
        Ok(())
    }

    /// Flush the file to the disk and return its mark (for a checkpoint).
    pub fn mark(&mut self) -> Result<FileMark> {
        use std::io::Write;
        let file = (self.path.file_name())
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let FileState::Open(t) = &mut self.state else {
            return Err(Error::io(&self.path, "marked while not open"));
        };
        t.out
            .flush()
            .map_err(|e| Error::io(&self.tmp, format!("cannot write it: {e}")))?;
        t.out
            .get_ref()
            .sync_data()
            .map_err(|e| Error::io(&self.tmp, format!("cannot flush it to the disk: {e}")))?;
        Ok(FileMark {
            file,
            bytes: t.bytes,
            crc32: t.crc.clone().finalize(),
        })
    }

    /// The writer (a sink that discards before the file is opened and after
    /// [`finish`](Self::finish)).
    pub fn writer(&mut self) -> &mut dyn std::io::Write {
        match &mut self.state {
            FileState::Open(t) => t,
            _ => &mut self.sink,
        }
    }

    /// An error writing the file, naming its temporary path.
    pub fn err(&self, e: std::io::Error) -> Error {
        Error::io(&self.tmp, format!("cannot write it: {e}"))
    }

    /// Flush and give the file its name (once; later calls do nothing).
    pub fn finish(&mut self) -> Result<()> {
        use std::io::Write;
        let FileState::Open(mut t) = std::mem::replace(&mut self.state, FileState::Finished) else {
            return Ok(());
        };
        t.out
            .flush()
            .map_err(|e| Error::io(&self.tmp, format!("cannot write it: {e}")))?;
        drop(t);
        rename(&self.tmp, &self.path)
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
    use std::io::Write;
    let tmp = temp_name(path);
    let mut f = create_temp(&tmp)?;
    f.write_all(contents)
        .map_err(|e| Error::io(&tmp, format!("cannot write it: {e}")))?;
    drop(f);
    rename(&tmp, path)
}

/// Create the temporary file `tmp` (see [`temp_name`]) empty, with `O_EXCL` and `O_NOFOLLOW`:
/// never through a symbolic link. A temporary left by a killed writer (or a link put at its
/// name) is removed first; the link's target is never touched.
pub fn create_temp(tmp: &Path) -> Result<std::fs::File> {
    folder::remove_if_there(tmp)?;
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .custom_flags(libc::O_NOFOLLOW)
        .mode(0o644)
        .open(tmp)
        .map_err(|e| Error::io(tmp, format!("cannot create it (a temporary file): {e}")))
}

/// Give the temporary file `tmp` its name `path`.
fn rename(tmp: &Path, path: &Path) -> Result<()> {
    std::fs::rename(tmp, path).map_err(|e| {
        Error::io(
            path,
            format!("cannot give {} this name: {e}", tmp.display()),
        )
    })
}

/// The named numeric columns of a CSV table lanes wrote (a header line, then rows of numbers),
/// row by row; a missing column or a field that is not a number is an error naming the file
/// and line.
pub fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let text = text::read_text(path)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let index: Vec<usize> = names
        .iter()
        .map(|n| {
            (header.iter().position(|h| h == n))
                .ok_or_else(|| Error::io(path, format!("has no column `{n}`")))
        })
        .collect::<Result<_>>()?;
    let mut rows = vec![];
    for (k, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        let row = (index.iter())
            .map(|&i| fields.get(i).and_then(|f| f.trim().parse::<f64>().ok()))
            .collect::<Option<Vec<f64>>>()
            .ok_or_else(|| Error::Parse {
                path: path.to_path_buf(),
                line: k + 2,
                message: format!("expected numbers in the columns {}", names.join(", ")),
            })?;
        rows.push(row);
    }
    Ok(rows)
}

/// [`write_atomic`], the contents flushed to the disk before the rename (a checkpoint's files:
/// after a crash of the machine the name holds the old contents or the new, whole).
pub fn write_durable(path: &Path, contents: &[u8]) -> Result<()> {
    use std::io::Write;
    let tmp = temp_name(path);
    let mut f = create_temp(&tmp)?;
    f.write_all(contents)
        .map_err(|e| Error::io(&tmp, format!("cannot write it: {e}")))?;
    f.sync_data()
        .map_err(|e| Error::io(&tmp, format!("cannot flush it to the disk: {e}")))?;
    drop(f);
    rename(&tmp, path)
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

    /// C's %g's trailing zeros dropped (and the point when none follow it).
    fn strip_zeros(s: &str) -> &str {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.')
        } else {
            s
        }
    }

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

    /// The fixed form made from the 17 digits of the exponent form is the fixed form formatted
    /// again at its own decimal place, for numbers of every magnitude that takes it (10^-5 to
    /// 10^17) and at the roundings that carry into the next power of ten.
    #[test]
    fn fixed_form_from_the_digits_is_the_formatted_one() {
        use rand::{RngExt, SeedableRng};
        let again = |x: f64| -> String {
            let sci = format!("{x:.16e}");
            let exp: i32 = sci.split_once('e').unwrap().1.parse().unwrap();
            if !(-4..17).contains(&exp) {
                return g17(x);
            }
            let fixed = format!("{:.*}", (16 - exp).max(0) as usize, x);
            strip_zeros(&fixed).to_string()
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(17);
        let mut checked = 0;
        for _ in 0..200_000 {
            let e: i32 = rng.random_range(-6..19);
            let x = rng.random_range(1.0..10.0) * 10f64.powi(e);
            let x = if rng.random_bool(0.5) { -x } else { x };
            assert_eq!(g17(x), again(x), "{x:e}");
            checked += 1;
        }
        for k in -6..19 {
            let p = 10f64.powi(k);
            for x in [
                p,
                p * (1.0 - f64::EPSILON),
                p * (1.0 + f64::EPSILON),
                9.999_999_999_999_999 * p / 10.0,
            ] {
                for y in [
                    x,
                    -x,
                    f64::from_bits(x.to_bits() + 1),
                    f64::from_bits(x.to_bits() - 1),
                ] {
                    assert_eq!(g17(y), again(y), "{y:e}");
                    assert_eq!(g17(y).parse::<f64>().unwrap(), y);
                    checked += 1;
                }
            }
        }
        assert!(checked > 200_000);
    }

    /// g17 is C's own `snprintf("%.17g")` (glibc's, called here) for random doubles of every
    /// normal magnitude and sign, log-uniform ones of the magnitudes lanes writes, exact ties
    /// (j 2^-n) and the neighbours of powers of ten.
    #[test]
    fn is_c_snprintf_of_every_magnitude() {
        use rand::{RngExt, SeedableRng};
        unsafe extern "C" {
            fn snprintf(
                s: *mut std::ffi::c_char,
                n: usize,
                format: *const std::ffi::c_char,
                ...
            ) -> i32;
        }
        let c = |x: f64| -> String {
            let mut buf = [0u8; 64];
            // SAFETY: the buffer holds any %.17g of a double (at most 24 bytes and the NUL).
            let n = unsafe { snprintf(buf.as_mut_ptr().cast(), buf.len(), c"%.17g".as_ptr(), x) };
            String::from_utf8(buf[..n as usize].to_vec()).unwrap()
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(2017);
        let mut xs: Vec<f64> = vec![];
        for _ in 0..100_000 {
            xs.push(f64::from_bits(rng.random::<u64>()));
            xs.push(
                10f64.powf(rng.random_range(-20.0..40.0))
                    * if rng.random_bool(0.5) { -1.0 } else { 1.0 },
            );
        }
        for j in (1u64..2000).step_by(2) {
            xs.extend((1..64).map(|n| j as f64 * 2f64.powi(-n)));
        }
        for k in -20..40 {
            let p = 10f64.powi(k).to_bits() as i64;
            xs.extend((-50..50).map(|d| f64::from_bits((p + d) as u64)));
        }
        let mut checked = 0;
        for x in xs.into_iter().filter(|x| x.is_normal()) {
            assert_eq!(g17(x), c(x), "{x:e}");
            checked += 1;
        }
        assert!(checked > 150_000, "{checked}");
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
