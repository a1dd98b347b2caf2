//! TensorBoard event files: the scalars of `metrics.csv`, under the same tags (`charts/...`,
//! `losses/...`), in `RUN/events.out.tfevents.0.agir`, so that `tensorboard --logdir runs/`
//! shows every run.
//!
//! The format is TensorFlow's: a sequence of TFRecords (`u64` length, masked CRC-32C of the
//! length, the bytes, masked CRC-32C of the bytes), each an `Event` protocol buffer; the first
//! carries `file_version = "brain.Event:2"`, the others a `Summary` of `simple_value`s at one
//! step. The few fields used are encoded here by hand rather than through a protobuf crate.
//! [`read_events`] decodes what [`EventWriter`] writes (and what TensorBoard's own writers
//! write, for the same fields), so the round trip is tested in Rust.

use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use crate::atomic::write_atomic;

/// The event file of a run directory.
pub const EVENTS_FILE: &str = "events.out.tfevents.0.agir";

/// One scalar read back from an event file.
#[derive(Clone, Debug, PartialEq)]
pub struct Scalar {
    /// The step it was logged at.
    pub step: i64,
    /// Its tag, e.g. `charts/episodic_return`.
    pub tag: String,
    /// Its value (TensorBoard stores `f32`).
    pub value: f32,
}

/// Appends scalar events to a run's event file.
#[derive(Debug)]
pub struct EventWriter {
    path: PathBuf,
    file: File,
}

fn masked_crc(bytes: &[u8]) -> u32 {
    let c = crc32c::crc32c(bytes);
    c.rotate_right(15).wrapping_add(0xa282_ead8)
}

fn record(data: &[u8], out: &mut Vec<u8>) {
    let len = (data.len() as u64).to_le_bytes();
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc(data).to_le_bytes());
}

fn varint(mut v: u64, out: &mut Vec<u8>) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn bytes_field(field: u64, data: &[u8], out: &mut Vec<u8>) {
    varint(field << 3 | 2, out);
    varint(data.len() as u64, out);
    out.extend_from_slice(data);
}

fn wall_time() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// An `Event` with `wall_time`, `step` and either a file version or scalars.
fn event(step: i64, version: Option<&str>, scalars: &[(&str, f32)]) -> Vec<u8> {
    let mut e = Vec::new();
    e.push(0x09); // wall_time, fixed64
    e.extend_from_slice(&wall_time().to_le_bytes());
    e.push(0x10); // step, varint
    varint(step as u64, &mut e);
    if let Some(v) = version {
        bytes_field(3, v.as_bytes(), &mut e);
    }
    if !scalars.is_empty() {
        let mut summary = Vec::new();
        for (tag, value) in scalars {
            let mut v = Vec::new();
            bytes_field(1, tag.as_bytes(), &mut v);
            v.push(0x15); // simple_value, fixed32
            v.extend_from_slice(&value.to_le_bytes());
            bytes_field(1, &v, &mut summary);
        }
        bytes_field(5, &summary, &mut e);
    }
    e
}

impl EventWriter {
    /// Starts `run_dir`'s event file, replacing any, with the version record.
    pub fn create(run_dir: &Path) -> io::Result<EventWriter> {
        Self::with_scalars(run_dir, &[])
    }

    /// Reopens `run_dir`'s event file for a run resumed at `global_step`: events logged after
    /// that step (by the run that was interrupted) are dropped, as metrics.csv's rows are.
    pub fn resume(run_dir: &Path, global_step: u64) -> io::Result<EventWriter> {
        let path = run_dir.join(EVENTS_FILE);
        let kept: Vec<Scalar> = match std::fs::read(&path) {
            Ok(bytes) => read_events(&bytes)
                .unwrap_or_default()
                .into_iter()
                .filter(|s| s.step >= 0 && s.step as u64 <= global_step)
                .collect(),
            Err(e) if e.kind() == io::ErrorKind::NotFound => Vec::new(),
            Err(e) => return Err(e),
        };
        Self::with_scalars(run_dir, &kept)
    }

    fn with_scalars(run_dir: &Path, scalars: &[Scalar]) -> io::Result<EventWriter> {
        let path = run_dir.join(EVENTS_FILE);
        let mut bytes = Vec::new();
        record(&event(0, Some("brain.Event:2"), &[]), &mut bytes);
        for s in scalars {
            record(&event(s.step, None, &[(&s.tag, s.value)]), &mut bytes);
        }
        write_atomic(&path, &bytes)?;
        let file = OpenOptions::new().append(true).open(&path)?;
        Ok(EventWriter { path, file })
    }

    /// Appends the scalars of one step (non-finite values are left out, as empty CSV cells
    /// are) and flushes them.
    pub fn scalars(&mut self, step: u64, values: &[(&str, f64)]) -> io::Result<()> {
        let finite: Vec<(&str, f32)> = values
            .iter()
            .filter(|(_, v)| v.is_finite())
            .map(|&(t, v)| (t, v as f32))
            .collect();
        if finite.is_empty() {
            return Ok(());
        }
        let mut bytes = Vec::new();
        record(&event(step as i64, None, &finite), &mut bytes);
        self.file.write_all(&bytes)?;
        self.file.flush()
    }

    /// The event file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Why an event file could not be decoded.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EventError {
    /// A record's length or data does not match its checksum.
    #[error("record at byte {0}: checksum mismatch (a corrupt or truncated event file)")]
    Checksum(usize),
    /// The file ends inside a record (a writer was killed mid-record).
    #[error("record at byte {0} is cut short")]
    Truncated(usize),
    /// A protocol buffer field could not be decoded.
    #[error("record at byte {0}: malformed event")]
    Malformed(usize),
}

fn read_varint(b: &[u8], i: &mut usize) -> Option<u64> {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let byte = *b.get(*i)?;
        *i += 1;
        v |= u64::from(byte & 0x7f) << shift;
        if byte < 0x80 {
            return Some(v);
        }
    }
    None
}

/// One field of a protocol buffer message.
struct Field<'a> {
    /// The field number.
    number: u64,
    /// The wire type (0 varint, 1 fixed64, 2 length-delimited, 5 fixed32).
    wire: u64,
    /// The bytes of a fixed or length-delimited field.
    bytes: &'a [u8],
    /// The value of a varint field.
    varint: u64,
}

/// Walks the fields of a protocol buffer message.
fn fields(b: &[u8]) -> Option<Vec<Field<'_>>> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let key = read_varint(b, &mut i)?;
        let (field, wire) = (key >> 3, key & 7);
        match wire {
            0 => {
                let varint = read_varint(b, &mut i)?;
                out.push(Field {
                    number: field,
                    wire,
                    bytes: &[],
                    varint,
                });
            }
            1 | 5 => {
                let n = if wire == 1 { 8 } else { 4 };
                let bytes = b.get(i..i + n)?;
                i += n;
                out.push(Field {
                    number: field,
                    wire,
                    bytes,
                    varint: 0,
                });
            }
            2 => {
                let n = read_varint(b, &mut i)? as usize;
                let bytes = b.get(i..i.checked_add(n)?)?;
                i += n;
                out.push(Field {
                    number: field,
                    wire,
                    bytes,
                    varint: 0,
                });
            }
            _ => return None,
        }
    }
    Some(out)
}

/// Every scalar of an event file, in file order. A last record cut short (a writer killed
/// mid-write) is dropped; anything else malformed is an error.
pub fn read_events(bytes: &[u8]) -> Result<Vec<Scalar>, EventError> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let start = i;
        let Some(head) = bytes.get(i..i + 12) else {
            break; // cut short: the writer was killed
        };
        let (len, len_crc) = head.split_at(8);
        if masked_crc(len).to_le_bytes() != len_crc {
            return Err(EventError::Checksum(start));
        }
        let mut eight = [0u8; 8];
        eight.copy_from_slice(len);
        let n = u64::from_le_bytes(eight) as usize;
        let Some(data) = bytes.get(i + 12..(i + 12).saturating_add(n)) else {
            break;
        };
        let Some(crc) = bytes.get(i + 12 + n..i + 16 + n) else {
            break;
        };
        if masked_crc(data).to_le_bytes() != crc {
            return Err(EventError::Checksum(start));
        }
        i += 16 + n;
        let ev = fields(data).ok_or(EventError::Malformed(start))?;
        let step = ev
            .iter()
            .find(|f| f.number == 2 && f.wire == 0)
            .map_or(0, |f| f.varint as i64);
        for summary in ev.iter().filter(|f| f.number == 5 && f.wire == 2) {
            for value in fields(summary.bytes)
                .ok_or(EventError::Malformed(start))?
                .into_iter()
                .filter(|f| f.number == 1 && f.wire == 2)
            {
                let v = fields(value.bytes).ok_or(EventError::Malformed(start))?;
                let tag = v.iter().find(|f| f.number == 1 && f.wire == 2);
                let simple = v.iter().find(|f| f.number == 2 && f.wire == 5);
                if let (Some(t), Some(s)) = (tag, simple) {
                    let mut four = [0u8; 4];
                    four.copy_from_slice(s.bytes);
                    out.push(Scalar {
                        step,
                        tag: String::from_utf8_lossy(t.bytes).into_owned(),
                        value: f32::from_le_bytes(four),
                    });
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_masked_crc_is_tensorflows() {
        // TensorFlow's masked CRC-32C of the empty string and of "a" (crc32c.mask in
        // tensorboard/compat/tensorflow_stub/pywrap_tensorflow.py).
        assert_eq!(masked_crc(b""), 0xa282_ead8);
        assert_eq!(
            masked_crc(b"a"),
            crc32c::crc32c(b"a")
                .rotate_right(15)
                .wrapping_add(0xa282_ead8)
        );
        assert_eq!(crc32c::crc32c(b"123456789"), 0xe306_9283);
    }

    #[test]
    fn scalars_round_trip_and_resume_drops_later_steps() {
        let dir = std::env::temp_dir().join(format!("agir-tb-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut w = EventWriter::create(&dir).unwrap();
        w.scalars(
            100,
            &[("charts/episodic_return", 0.5), ("losses/td", f64::NAN)],
        )
        .unwrap();
        w.scalars(200, &[("charts/episodic_return", 0.75)]).unwrap();
        drop(w);
        let read = || read_events(&std::fs::read(dir.join(EVENTS_FILE)).unwrap()).unwrap();
        let all = read();
        assert_eq!(
            all,
            vec![
                Scalar {
                    step: 100,
                    tag: "charts/episodic_return".into(),
                    value: 0.5
                },
                Scalar {
                    step: 200,
                    tag: "charts/episodic_return".into(),
                    value: 0.75
                },
            ]
        );
        let mut w = EventWriter::resume(&dir, 150).unwrap();
        w.scalars(300, &[("charts/SPS", 10.0)]).unwrap();
        let steps: Vec<i64> = read().iter().map(|s| s.step).collect();
        assert_eq!(steps, vec![100, 300]);
        // A record cut short is dropped; a flipped bit is an error.
        let mut bytes = std::fs::read(dir.join(EVENTS_FILE)).unwrap();
        let n = bytes.len();
        assert_eq!(read_events(&bytes[..n - 3]).unwrap().len(), 1);
        bytes[n - 5] ^= 1;
        assert!(matches!(read_events(&bytes), Err(EventError::Checksum(_))));
    }
}
