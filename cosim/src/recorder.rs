//! Streaming CSV results.
//!
//! The header (`time,` then the column names; a name is quoted only if it contains a comma,
//! a double quote or a line break) is written and flushed when the file is created. Rows are
//! formatted into a reusable byte buffer — each number as the shortest text that reads back
//! to the same number (Ryū; exponent notation for very small or large magnitudes), exact
//! and deterministic — and the buffer is written to the file, whole rows at a time,
//! whenever it holds 64 KiB or half a second has passed since the last write, and at the
//! end. The file is never left with a partial row by the orchestrator itself: a kill at
//! any moment leaves the header and complete rows (at most the last batch is lost), and a
//! write that fails part-way (a full disk) is cut back to the last complete row. Memory
//! stays constant however long the run is.

use std::fs::File;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

use crate::observer::Observer;

const BATCH_BYTES: usize = 64 * 1024;
const BATCH_TIME: Duration = Duration::from_millis(500);

/// Writes `v` as the shortest decimal that reads back exactly (Ryū: `0.3`, `100.0`,
/// `1.25e-7`), about three times faster than `{}`, which matters when a run records tens
/// of millions of values. NaN and infinities print as `NaN`, `inf`, `-inf`.
#[inline]
fn write_f64(buf: &mut Vec<u8>, v: f64) {
    if v.is_finite() {
        buf.extend_from_slice(ryu::Buffer::new().format_finite(v).as_bytes());
    } else if v.is_nan() {
        buf.extend_from_slice(b"NaN");
    } else if v > 0.0 {
        buf.extend_from_slice(b"inf");
    } else {
        buf.extend_from_slice(b"-inf");
    }
}

/// Appends `time,<values>\n` (the `projection`'s columns of `row`, or all) to `buf`.
fn format_row(buf: &mut Vec<u8>, projection: Option<&[usize]>, t: f64, row: &[f64]) {
    write_f64(buf, t);
    match projection {
        None => {
            for &v in row {
                buf.push(b',');
                write_f64(buf, v);
            }
        }
        Some(p) => {
            for &i in p {
                buf.push(b',');
                write_f64(buf, row[i]);
            }
        }
    }
    buf.push(b'\n');
}

/// A CSV results file being written.
pub struct CsvRecorder {
    file: File,
    path: PathBuf,
    buf: Vec<u8>,
    /// Row indices of the columns written (None: the whole row).
    projection: Option<Vec<usize>>,
    /// A row formatted ahead of its step's success ([`Observer::prepare`]), and its step.
    pending: Vec<u8>,
    pending_k: Option<u64>,
    rows: u64,
    last_write: Instant,
    /// Bytes of the file that hold the header and complete rows.
    committed: u64,
}

/// Quotes a CSV field if it needs it.
fn csv_field(name: &str) -> String {
    if name.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_owned()
    }
}

impl CsvRecorder {
    /// Creates `path` and writes the header `time,<names>` (`names` of the written columns).
    pub(crate) fn create(path: &Path, names: &[&str], projection: Option<Vec<usize>>) -> Result<Self> {
        let mut file = File::create(path).map_err(|e| {
            crate::error::input(format!(
                "cannot create the results file {}: {e}; choose another output folder with \
                 --out or [output] dir",
                path.display()
            ))
        })?;
        let mut header = String::from("time");
        for n in names {
            header.push(',');
            header.push_str(&csv_field(n));
        }
        header.push('\n');
        file.write_all(header.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(CsvRecorder {
            file,
            path: path.to_owned(),
            buf: Vec::with_capacity(BATCH_BYTES * 2),
            projection,
            pending: Vec::new(),
            pending_k: None,
            rows: 0,
            last_write: Instant::now(),
            committed: header.len() as u64,
        })
    }

    /// Appends the row of time `t`.
    pub(crate) fn write_row(&mut self, t: f64, row: &[f64]) -> Result<()> {
        format_row(&mut self.buf, self.projection.as_deref(), t, row);
        self.commit_row()
    }

    /// Counts the row just appended to the buffer and writes the buffer when a batch is due.
    fn commit_row(&mut self) -> Result<()> {
        self.rows += 1;
        if self.buf.len() >= BATCH_BYTES || self.last_write.elapsed() >= BATCH_TIME {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes the buffered rows to the file. If the write fails part-way (a full disk, a
    /// file-size limit), the file is cut back to its last complete row and the buffered
    /// rows are dropped, so that the file never ends inside a row.
    pub(crate) fn flush(&mut self) -> Result<()> {
        if !self.buf.is_empty() {
            if let Err(e) = self.file.write_all(&self.buf) {
                self.buf.clear();
                let _ = self.file.set_len(self.committed);
                let _ = self.file.seek(SeekFrom::Start(self.committed));
                return Err(e).with_context(|| {
                    format!(
                        "writing {} (it keeps the rows written before this error)",
                        self.path.display()
                    )
                });
            }
            self.committed += self.buf.len() as u64;
            self.buf.clear();
        }
        self.last_write = Instant::now();
        Ok(())
    }

    /// Rows written so far.
    pub(crate) fn rows(&self) -> u64 {
        self.rows
    }

    /// Flushes and syncs.
    pub(crate) fn finish(mut self) -> Result<u64> {
        self.flush()?;
        self.file
            .sync_data()
            .with_context(|| format!("syncing {}", self.path.display()))?;
        Ok(self.rows)
    }
}

impl Drop for CsvRecorder {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// The recorder formats a recorded row beside its step, and writes it once the step from
/// its time succeeded; the final row is formatted and written at once.
impl Observer for CsvRecorder {
    fn prepare(&mut self, k: u64, t: f64, row: &[f64], recorded: bool) {
        if recorded {
            self.pending.clear();
            format_row(&mut self.pending, self.projection.as_deref(), t, row);
            self.pending_k = Some(k);
        }
    }

    fn step_complete(&mut self, k: u64, t: f64, row: &[f64], recorded: bool, _last: bool) -> Result<()> {
        if !recorded {
            return Ok(());
        }
        // The row observed beside the step is the row of t_k (the master changes it only in
        // the next step), so the text prepared then is the text of `row`.
        if self.pending_k.take() == Some(k) {
            self.buf.extend_from_slice(&self.pending);
            self.commit_row()
        } else {
            self.write_row(t, row)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for v in [
            0.0,
            -0.0,
            1.0,
            0.1 + 0.2,
            1.3296e-20,
            -2.5e300,
            1e16,
            9.99e15,
            1e-5,
            123.456,
            f64::MIN_POSITIVE,
        ] {
            let mut b = Vec::new();
            write_f64(&mut b, v);
            let s = String::from_utf8(b).unwrap();
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
        }
    }

    #[test]
    fn header_quoting_and_round_trip() {
        assert_eq!(csv_field("a.b"), "a.b");
        assert_eq!(csv_field("x[1,2]"), "\"x[1,2]\"");
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.csv");
        let mut r = CsvRecorder::create(&p, &["a", "b"], Some(vec![1, 0])).unwrap();
        let x = 0.1 + 0.2;
        r.write_row(0.001, &[x, 1.0]).unwrap();
        assert_eq!(r.finish().unwrap(), 1);
        let text = std::fs::read_to_string(&p).unwrap();
        assert_eq!(text, format!("time,a,b\n0.001,1.0,{x}\n"));
        let back: f64 = text
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(2)
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(back.to_bits(), x.to_bits());
    }
}
