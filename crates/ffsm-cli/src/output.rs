//! Output helpers: standard output that reports a closed reader instead of panicking, atomic file writes (temporary file, then rename), JSON conversion of nalgebra values, aligned text tables.

use crate::error::CliError;
use nalgebra::{Dim, Matrix, RawStorage};
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `text` to standard output and flushes it. A reader that closed the pipe (`EPIPE`,
/// e.g. `ffsm inspect ... | head -c 200`) gives [`CliError::StdoutClosed`], which `main` turns
/// into a quiet exit; any other failure (e.g. a full disk behind a redirection) is
/// [`CliError::Write`]. Every command prints through this (or [`outln!`]), never `println!`,
/// which panics on a closed pipe.
pub fn print_stdout(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|source| {
            if source.kind() == std::io::ErrorKind::BrokenPipe {
                CliError::StdoutClosed
            } else {
                CliError::Write {
                    path: PathBuf::from("standard output"),
                    source,
                }
            }
        })
}

/// `println!` through [`print_stdout`]: formats a line and returns `Result<(), CliError>`
/// instead of panicking when standard output is closed.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::output::print_stdout(&format!("{}\n", format_args!($($arg)*)))
    };
}
pub(crate) use outln;

/// Writes a file atomically: the content goes to a temporary file beside `path`, which is flushed,
/// synced and renamed onto `path`, so a reader never sees a half-written file. `fill` writes the
/// content; on any error the temporary file is removed and `path` is left untouched.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<(), CliError>,
) -> Result<(), CliError> {
    let werr = |source| CliError::Write {
        path: path.to_path_buf(),
        source,
    };
    let file_name = path.file_name().ok_or_else(|| {
        werr(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a file name",
        ))
    })?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".tmp{}", std::process::id()));
    let tmp: PathBuf = path.with_file_name(tmp_name);
    let result = (|| {
        let file = std::fs::File::create(&tmp).map_err(werr)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| werr(e.into_error()))?;
        file.sync_all().map_err(werr)?;
        std::fs::rename(&tmp, path).map_err(werr)
    })();
    if result.is_err() {
        // Best effort: the temporary file may not even exist.
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A matrix as row-major nested JSON arrays `[[row 0], [row 1], ...]`.
pub fn json_matrix<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| Value::Array((0..m.ncols()).map(|j| json_f64(m[(i, j)])).collect()))
            .collect(),
    )
}

/// A vector (any nalgebra column or row) as a flat JSON array.
pub fn json_vector<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(v: &Matrix<f64, R, C, S>) -> Value {
    Value::Array(v.iter().map(|&x| json_f64(x)).collect())
}

/// A finite number as JSON (non-finite values never reach here: callers check finiteness first,
/// and serde_json would write them as `null`).
pub fn json_f64(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

/// Formats a matrix as an aligned block of text, one row a line, each entry `{:>width$.prec e}`.
pub fn text_matrix<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    m: &Matrix<f64, R, C, S>,
    indent: &str,
) -> String {
    let mut s = String::new();
    for i in 0..m.nrows() {
        s.push_str(indent);
        for j in 0..m.ncols() {
            s.push_str(&format!("{:>12.4e}", m[(i, j)]));
        }
        s.push('\n');
    }
    s
}

/// Formats a matrix as an aligned table: a header line of the column labels, then one line per
/// row led by its label, each entry `{:>width$.4e}` (width 12, or one more than the longest
/// column label). Labels are counted in characters, so `δθ_x` or `ω_z` align like ASCII.
pub fn text_matrix_labelled<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    m: &Matrix<f64, R, C, S>,
    rows: &[String],
    cols: &[String],
    indent: &str,
) -> String {
    let w = cols
        .iter()
        .map(|c| c.chars().count() + 1)
        .fold(12, usize::max);
    let lw = rows.iter().map(|r| r.chars().count()).fold(0, usize::max);
    let mut s = format!("{indent}{:lw$}", "");
    for c in cols {
        s.push_str(&format!("{c:>w$}"));
    }
    s.push('\n');
    for i in 0..m.nrows() {
        let label = rows.get(i).map_or("", String::as_str);
        s.push_str(&format!("{indent}{label:<lw$}"));
        for j in 0..m.ncols() {
            s.push_str(&format!("{:>w$.4e}", m[(i, j)]));
        }
        s.push('\n');
    }
    s
}

/// Formats a vector as one aligned line.
pub fn text_vector(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:>12.4e}")).collect::<String>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2x3, Vector3};

    #[test]
    fn matrix_json_is_row_major() {
        let m = Matrix2x3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert_eq!(json_matrix(&m).to_string(), "[[1.0,2.0,3.0],[4.0,5.0,6.0]]");
        assert_eq!(
            json_vector(&Vector3::new(1.0, -2.0, 0.5)).to_string(),
            "[1.0,-2.0,0.5]"
        );
    }

    #[test]
    fn labelled_matrix_aligns_labels_and_entries() {
        let m = Matrix2x3::new(1.0, -2.0, 3.0, 4.0, 5.0, 6.0);
        let rows = ["F_x".to_string(), "elbow".to_string()];
        let cols = [
            "δθ_x".to_string(),
            "v_x".to_string(),
            "a_long_joint_name".to_string(),
        ];
        let t = text_matrix_labelled(&m, &rows, &cols, "  ");
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 3);
        // Every line has the same width in characters: 2 indent + 5 label + 3 × 18.
        for l in &lines {
            assert_eq!(l.chars().count(), 2 + 5 + 3 * 18, "{l:?}");
        }
        assert!(lines[0].ends_with(" a_long_joint_name"));
        assert!(lines[1].starts_with("  F_x  "));
        assert!(lines[1].contains("-2.0000e0"));
        assert!(lines[2].starts_with("  elbow"));
    }

    #[test]
    fn atomic_write_leaves_no_partial_file() {
        let dir = std::env::temp_dir().join(format!("ffsm-cli-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.csv");
        write_atomic(&path, |w| {
            w.write_all(b"a,b\n").map_err(|source| CliError::Write {
                path: path.clone(),
                source,
            })
        })
        .unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n");
        // A failing writer leaves the old content and no temporary file behind.
        let e = write_atomic(&path, |w| {
            let _ = w.write_all(b"partial");
            Err(CliError::Numeric {
                context: String::new(),
                message: "boom".into(),
            })
        });
        assert!(e.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
