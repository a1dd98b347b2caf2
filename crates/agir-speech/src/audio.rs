//! Waveforms on disk: TIMIT's NIST SPHERE and RIFF WAV, told apart by their magic bytes, both
//! mono 16-bit PCM (what TIMIT and the synthetic corpus hold).
//!
//! SPHERE (NIST_1A): an ASCII header `NIST_1A\n   1024\n`, then lines `name -type value`
//! (`-i` integer, `-r` real, `-sN` string of N characters) up to `end_head`, padded to the
//! header size; then the raw samples. TIMIT's own files are not shorten-compressed; a
//! compressed file is refused with the command that decompresses it.

use std::io::Cursor;
use std::path::Path;

use crate::error::{Result, SpeechError};

/// A mono waveform: 16-bit samples at `sample_rate` Hz.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Audio {
    /// Samples per second.
    pub sample_rate: u32,
    /// The samples, as stored (TIMIT's scale: -32768..=32767).
    pub samples: Vec<i16>,
}

/// The container a waveform file uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AudioFormat {
    /// NIST SPHERE, TIMIT's own format.
    Sphere,
    /// RIFF WAV.
    Riff,
}

impl Audio {
    /// The samples as `f64` in the stored scale (what `scipy.io.wavfile.read` gives
    /// python_speech_features).
    pub fn to_f64(&self) -> Vec<f64> {
        self.samples.iter().map(|&s| f64::from(s)).collect()
    }

    /// Duration in seconds.
    pub fn seconds(&self) -> f64 {
        self.samples.len() as f64 / f64::from(self.sample_rate)
    }
}

/// Reads a SPHERE or RIFF file (detected by its first bytes, whatever its name).
pub fn read_audio(path: &Path) -> Result<Audio> {
    let bytes = std::fs::read(path).map_err(|e| SpeechError::io(path, e))?;
    parse_audio(&bytes, path)
}

/// Parses the bytes of a SPHERE or RIFF file; `path` names it in errors.
pub fn parse_audio(bytes: &[u8], path: &Path) -> Result<Audio> {
    if bytes.starts_with(b"NIST_1A") {
        parse_sphere(bytes, path)
    } else if bytes.starts_with(b"RIFF") {
        parse_riff(bytes, path)
    } else {
        Err(SpeechError::format(
            path,
            "neither NIST SPHERE (starts with NIST_1A) nor RIFF WAV (starts with RIFF): \
             convert it to a 16-bit mono WAV, e.g. `sox IN -b 16 -c 1 OUT.wav`",
        ))
    }
}

fn parse_sphere(bytes: &[u8], path: &Path) -> Result<Audio> {
    let bad = |reason: String| SpeechError::format(path, reason);
    let second_line_end = bytes
        .iter()
        .skip(8)
        .position(|&b| b == b'\n')
        .map(|p| p + 8)
        .ok_or_else(|| bad("SPHERE header: no header size on the second line".into()))?;
    let size_text = std::str::from_utf8(&bytes[8..second_line_end])
        .map_err(|_| bad("SPHERE header: the header size is not text".into()))?;
    let header_size: usize = size_text
        .trim()
        .parse()
        .map_err(|_| bad(format!("SPHERE header: bad header size {size_text:?}")))?;
    if header_size > bytes.len() {
        return Err(bad(format!(
            "truncated: the SPHERE header says {header_size} bytes, the file has {}",
            bytes.len()
        )));
    }
    let header = String::from_utf8_lossy(&bytes[second_line_end + 1..header_size]);
    let mut fields = std::collections::HashMap::new();
    for line in header.lines() {
        let line = line.trim();
        if line == "end_head" {
            break;
        }
        let mut parts = line.splitn(3, ' ');
        if let (Some(name), Some(kind), Some(value)) = (parts.next(), parts.next(), parts.next()) {
            if kind.starts_with('-') {
                fields.insert(name.to_string(), value.trim().to_string());
            }
        }
    }
    let int = |name: &str| -> Result<Option<u64>> {
        fields
            .get(name)
            .map(|v| {
                v.parse::<u64>()
                    .map_err(|_| bad(format!("SPHERE header: {name} is {v:?}, not an integer")))
            })
            .transpose()
    };
    if let Some(coding) = fields.get("sample_coding") {
        if coding != "pcm" {
            return Err(bad(format!(
                "SPHERE sample_coding {coding:?}: only uncompressed pcm is read; decompress it \
                 first, e.g. `sph2pipe -f wav IN OUT.wav`"
            )));
        }
    }
    let channels = int("channel_count")?.unwrap_or(1);
    if channels != 1 {
        return Err(bad(format!(
            "{channels} channels: only mono is read (TIMIT is mono)"
        )));
    }
    let width = int("sample_n_bytes")?.unwrap_or(2);
    if width != 2 {
        return Err(bad(format!(
            "{width}-byte samples: only 16-bit PCM is read; convert it, e.g. `sox IN -b 16 OUT.wav`"
        )));
    }
    let sample_rate =
        int("sample_rate")?.ok_or_else(|| bad("SPHERE header: no sample_rate".into()))?;
    let sample_rate = u32::try_from(sample_rate)
        .ok()
        .filter(|&r| r > 0)
        .ok_or_else(|| bad(format!("SPHERE header: sample_rate {sample_rate}")))?;
    let big_endian = match fields.get("sample_byte_format").map(String::as_str) {
        None | Some("01") => false,
        Some("10") => true,
        Some(other) => {
            return Err(bad(format!(
            "SPHERE sample_byte_format {other:?}: expected 01 (little-endian) or 10 (big-endian)"
        )))
        }
    };
    let data = &bytes[header_size..];
    let available = data.len() / 2;
    let count = match int("sample_count")? {
        Some(n) => {
            let n = usize::try_from(n).unwrap_or(usize::MAX);
            if n > available {
                return Err(bad(format!(
                    "truncated: the SPHERE header says {n} samples, the file holds {available}"
                )));
            }
            n
        }
        None => available,
    };
    let samples = data[..count * 2]
        .chunks_exact(2)
        .map(|b| {
            if big_endian {
                i16::from_be_bytes([b[0], b[1]])
            } else {
                i16::from_le_bytes([b[0], b[1]])
            }
        })
        .collect();
    Ok(Audio {
        sample_rate,
        samples,
    })
}

fn parse_riff(bytes: &[u8], path: &Path) -> Result<Audio> {
    let bad = |reason: String| SpeechError::format(path, reason);
    let reader = hound::WavReader::new(Cursor::new(bytes))
        .map_err(|e| bad(format!("not a readable WAV file: {e}")))?;
    let spec = reader.spec();
    if spec.channels != 1 {
        return Err(bad(format!(
            "{} channels: only mono is read; mix it down, e.g. `sox IN -c 1 OUT.wav`",
            spec.channels
        )));
    }
    if spec.sample_format != hound::SampleFormat::Int || spec.bits_per_sample != 16 {
        return Err(bad(format!(
            "{}-bit {:?} samples: only 16-bit integer PCM is read; convert it, e.g. \
             `sox IN -b 16 -e signed-integer OUT.wav`",
            spec.bits_per_sample, spec.sample_format
        )));
    }
    let expected = reader.len() as usize;
    let samples: Vec<i16> = reader
        .into_samples::<i16>()
        .collect::<std::result::Result<_, _>>()
        .map_err(|e| bad(format!("truncated or damaged sample data: {e}")))?;
    if samples.len() != expected {
        return Err(bad(format!(
            "truncated: the header says {expected} samples, the file holds {}",
            samples.len()
        )));
    }
    Ok(Audio {
        sample_rate: spec.sample_rate,
        samples,
    })
}

/// The bytes of `audio` as a TIMIT-style NIST SPHERE file (a 1024-byte header, little-endian
/// 16-bit PCM). `utterance_id` goes into the header as TIMIT's does.
pub fn sphere_bytes(audio: &Audio, utterance_id: &str) -> Vec<u8> {
    let (min, max) = audio
        .samples
        .iter()
        .fold((0i16, 0i16), |(lo, hi), &s| (lo.min(s), hi.max(s)));
    let mut header = String::from("NIST_1A\n   1024\n");
    header.push_str("database_id -s5 AGIRS\n");
    header.push_str("database_version -s3 1.0\n");
    header.push_str(&format!(
        "utterance_id -s{} {utterance_id}\n",
        utterance_id.len()
    ));
    header.push_str("channel_count -i 1\n");
    header.push_str(&format!("sample_count -i {}\n", audio.samples.len()));
    header.push_str(&format!("sample_rate -i {}\n", audio.sample_rate));
    header.push_str(&format!("sample_min -i {min}\n"));
    header.push_str(&format!("sample_max -i {max}\n"));
    header.push_str("sample_n_bytes -i 2\n");
    header.push_str("sample_byte_format -s2 01\n");
    header.push_str("sample_sig_bits -i 16\n");
    header.push_str("end_head\n");
    let mut bytes = header.into_bytes();
    bytes.resize(1024, b' ');
    bytes.reserve(audio.samples.len() * 2);
    for s in &audio.samples {
        bytes.extend_from_slice(&s.to_le_bytes());
    }
    bytes
}

/// The bytes of `audio` as a RIFF WAV file (16-bit mono PCM).
pub fn riff_bytes(audio: &Audio) -> Vec<u8> {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: audio.sample_rate,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut cursor = Cursor::new(Vec::with_capacity(44 + audio.samples.len() * 2));
    {
        // Writing into memory cannot fail but for a length past 4 GiB, which a mono 16-bit
        // utterance never reaches.
        let mut writer = hound::WavWriter::new(&mut cursor, spec).expect("in-memory WAV header");
        for &s in &audio.samples {
            writer.write_sample(s).expect("in-memory WAV sample");
        }
        writer.finalize().expect("in-memory WAV");
    }
    cursor.into_inner()
}

/// Writes `audio` to `path` atomically, as SPHERE or RIFF.
pub fn write_audio(
    path: &Path,
    audio: &Audio,
    format: AudioFormat,
    utterance_id: &str,
) -> Result<()> {
    let bytes = match format {
        AudioFormat::Sphere => sphere_bytes(audio, utterance_id),
        AudioFormat::Riff => riff_bytes(audio),
    };
    agir_core::atomic::write_atomic(path, &bytes).map_err(|e| SpeechError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone() -> Audio {
        Audio {
            sample_rate: 16000,
            samples: (0..1000)
                .map(|i| ((i as f64 * 0.05).sin() * 12000.0) as i16)
                .collect(),
        }
    }

    #[test]
    fn sphere_and_riff_round_trip() {
        let a = tone();
        let p = Path::new("x.wav");
        assert_eq!(parse_audio(&sphere_bytes(&a, "sa1"), p).unwrap(), a);
        assert_eq!(parse_audio(&riff_bytes(&a), p).unwrap(), a);
    }

    #[test]
    fn big_endian_sphere_is_read() {
        let a = tone();
        let mut bytes = sphere_bytes(&a, "sa1");
        let text = String::from_utf8(bytes[..1024].to_vec())
            .unwrap()
            .replace("sample_byte_format -s2 01", "sample_byte_format -s2 10");
        bytes[..1024].copy_from_slice(text.as_bytes());
        for pair in bytes[1024..].chunks_exact_mut(2) {
            pair.swap(0, 1);
        }
        assert_eq!(parse_audio(&bytes, Path::new("x")).unwrap(), a);
    }

    #[test]
    fn truncated_files_say_so_and_name_the_file() {
        let a = tone();
        let p = Path::new("corpus/TRAIN/DR1/FAKS0/SA1.WAV");
        let sphere = sphere_bytes(&a, "sa1");
        let e = parse_audio(&sphere[..1024 + 100], p)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("FAKS0/SA1.WAV") && e.contains("truncated"),
            "{e}"
        );
        let riff = riff_bytes(&a);
        let e = parse_audio(&riff[..riff.len() - 10], p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("FAKS0/SA1.WAV"), "{e}");
        let e = parse_audio(b"OggS....", p).unwrap_err().to_string();
        assert!(e.contains("neither NIST SPHERE"), "{e}");
    }

    #[test]
    fn compressed_sphere_is_refused_with_the_fix() {
        let mut bytes = sphere_bytes(&tone(), "sa1");
        let text = String::from_utf8(bytes[..1024].to_vec()).unwrap().replace(
            "end_head",
            "sample_coding -s26 pcm,embedded-shorten-v2.00\nend_head",
        );
        bytes[..1024].copy_from_slice(&text.as_bytes()[..1024]);
        let e = parse_audio(&bytes, Path::new("x")).unwrap_err().to_string();
        assert!(e.contains("sph2pipe"), "{e}");
    }
}
