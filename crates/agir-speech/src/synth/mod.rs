//! The synthetic TIMIT-layout corpus (decisions: "ISR without TIMIT"): speakers made with
//! espeak-ng, written exactly as LDC's TIMIT lays out its files, so one loader
//! ([`crate::corpus::Corpus`]) reads both.
//!
//! Each speaker is an accent (its dialect region, [`voice::REGION_VOICES`]) and a generated
//! voice ([`voice::VoiceDesign`]); each of its 10 utterances (SA1, SA2, 5 SX, 3 SI) is
//! synthesised whole (natural coarticulation and prosody) with the voice jittered, the word
//! boundaries taken from espeak's WORD events and the next pause, resampled from espeak's
//! 22,050 Hz to TIMIT's 16 kHz, padded with 80-250 ms of near-silence, peak-normalised and
//! mixed with white noise at a random SNR. Everything is drawn from the seed: the same seed
//! writes the same bytes.

pub mod espeak;
pub mod sentences;
pub mod voice;

use std::path::{Path, PathBuf};

use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::audio::{write_audio, Audio, AudioFormat};
use crate::error::{Result, SpeechError};
use crate::resample::Resampler;
use espeak::{Espeak, Event};
use voice::{normal, VoiceDesign, REGION_VOICES};

/// TIMIT's speakers per dialect region, (train, test): 462 and 168.
pub const TIMIT_SPEAKERS: [(usize, usize); 8] = [
    (38, 11),
    (76, 26),
    (76, 26),
    (68, 32),
    (70, 28),
    (35, 11),
    (77, 23),
    (22, 11),
];

/// TIMIT's share of male speakers (438 of 630).
pub const MALE_SHARE: f64 = 438.0 / 630.0;

/// The corpus' sample rate (TIMIT's).
pub const CORPUS_RATE: u32 = 16000;

/// What to generate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CorpusSpec {
    /// Speakers in all (`None`: TIMIT's 630, split 462 / 168 by region as TIMIT is).
    pub speakers: Option<usize>,
    /// The seed of every draw.
    pub seed: u64,
    /// Per-utterance jitter of the voice (0: each speaker says everything the same way; 6 by
    /// default, calibrated with -5 to 5 dB of noise so that the trained guesser with the
    /// default encoder gets the thesis' 74 % at 5 guests and 3 random words: docs/isr.md).
    pub jitter: f64,
    /// The SNR range of the additive white noise, dB (`None`: clean; -5 to 5 by default).
    pub snr_db: Option<(f64, f64)>,
    /// SPHERE (TIMIT's) or RIFF.
    pub format: AudioFormat,
}

impl Default for CorpusSpec {
    fn default() -> Self {
        CorpusSpec {
            speakers: None,
            seed: 0,
            jitter: 6.0,
            snr_db: Some((-5.0, 5.0)),
            format: AudioFormat::Sphere,
        }
    }
}

/// What a generation wrote.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CorpusSummary {
    /// The settings.
    pub spec: CorpusSpec,
    /// Training speakers.
    pub train_speakers: usize,
    /// Test speakers.
    pub test_speakers: usize,
    /// Utterances written.
    pub utterances: usize,
    /// Audio in all, seconds.
    pub seconds: f64,
}

/// The file beside `TRAIN/` and `TEST/` recording how the corpus was made (the cache key of
/// the embeddings computed from it).
pub const MANIFEST: &str = "corpus.json";

/// Speakers per region and split for `n` speakers in all: TIMIT's proportions, by largest
/// remainder, with at least one test speaker when `n >= 2`.
pub fn speaker_counts(n: Option<usize>) -> [(usize, usize); 8] {
    let Some(n) = n else {
        return TIMIT_SPEAKERS;
    };
    let cells: Vec<usize> = TIMIT_SPEAKERS.iter().flat_map(|&(a, b)| [a, b]).collect();
    let total: usize = cells.iter().sum();
    let mut counts: Vec<usize> = cells.iter().map(|c| c * n / total).collect();
    let mut order: Vec<usize> = (0..cells.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse((cells[i] * n % total, cells[i])));
    let short = n - counts.iter().sum::<usize>();
    for &i in order.iter().take(short) {
        counts[i] += 1;
    }
    let tests = |c: &[usize]| c.iter().skip(1).step_by(2).sum::<usize>();
    if n >= 2 && tests(&counts) == 0 {
        // Move one speaker of the largest training cell to its region's test half.
        let i = (0..8).max_by_key(|&r| counts[2 * r]).unwrap_or(0);
        counts[2 * i] -= 1;
        counts[2 * i + 1] += 1;
    }
    let mut out = [(0, 0); 8];
    for (r, o) in out.iter_mut().enumerate() {
        *o = (counts[2 * r], counts[2 * r + 1]);
    }
    out
}

/// A labelled stretch of samples `[begin, end)`: a `.WRD` or `.PHN` line.
type Span = (usize, usize, String);

/// One utterance as synthesised, before it is written.
struct Synthesised {
    samples: Vec<i16>,
    words: Vec<Span>,
    phones: Vec<Span>,
}

fn is_pause(name: &str) -> bool {
    name.starts_with('_')
}

/// Word and phone boundaries (at the synthesiser's rate) from espeak's events.
fn boundaries(text: &str, events: &[Event], total: usize) -> (Vec<Span>, Vec<Span>) {
    let tokens = sentences::tokens(text);
    // Text positions are 1-based character offsets; tokens are byte ranges of ASCII text.
    let label_at = |pos: usize| -> Option<String> {
        let at = pos.saturating_sub(1);
        tokens
            .iter()
            .find(|(r, _)| r.start <= at && at < r.end)
            .map(|(_, w)| w.clone())
    };
    let starts: Vec<(usize, String)> = events
        .iter()
        .filter_map(|e| match e {
            Event::Word {
                sample,
                text_position,
            } => label_at(*text_position).map(|w| (*sample, w)),
            Event::Phoneme { .. } => None,
        })
        .collect();
    let pauses: Vec<usize> = events
        .iter()
        .filter_map(|e| match e {
            Event::Phoneme { sample, name } if is_pause(name) => Some(*sample),
            _ => None,
        })
        .collect();
    let mut words = Vec::new();
    for (i, (start, w)) in starts.iter().enumerate() {
        let next = starts.get(i + 1).map_or(total, |s| s.0);
        let pause = pauses
            .iter()
            .copied()
            .find(|&p| p > *start && p < next)
            .unwrap_or(next);
        let end = pause.min(total);
        if end > *start {
            words.push((*start, end, w.clone()));
        }
    }
    let phon: Vec<(usize, String)> = events
        .iter()
        .filter_map(|e| match e {
            Event::Phoneme { sample, name } => Some((*sample, name.clone())),
            Event::Word { .. } => None,
        })
        .collect();
    let mut phones = Vec::new();
    for (i, (start, name)) in phon.iter().enumerate() {
        let end = phon.get(i + 1).map_or(total, |p| p.0).min(total);
        if end > *start {
            let label = if is_pause(name) {
                "pau".to_string()
            } else {
                name.clone()
            };
            phones.push((*start, end, label));
        }
    }
    (words, phones)
}

struct Generator<'a> {
    espeak: Espeak,
    resampler: Resampler,
    spec: &'a CorpusSpec,
    variant_counter: usize,
}

impl Generator<'_> {
    fn utterance(
        &mut self,
        voice: &VoiceDesign,
        region: usize,
        text: &str,
        rng: &mut impl Rng,
    ) -> Result<Synthesised> {
        let v = voice.jittered(rng, self.spec.jitter);
        self.variant_counter += 1;
        let name = format!("agir{}", self.variant_counter);
        self.espeak.write_variant(&name, &v.variant_file(&name))?;
        let (raw, events) = self.espeak.synthesise(
            text,
            &format!("{}+{name}", REGION_VOICES[region]),
            v.rate.round() as u32,
        )?;
        if raw.is_empty() {
            return Err(SpeechError::Espeak(format!(
                "no audio for {text:?} with voice {}",
                REGION_VOICES[region]
            )));
        }
        let (words, phones) = boundaries(text, &events, raw.len());
        let from = self.espeak.sample_rate();
        let x: Vec<f64> = raw.iter().map(|&s| f64::from(s)).collect();
        let mut y = self.resampler.process(&x);
        let len = y.len();
        let scale = |s: usize| -> usize {
            ((s as f64 * f64::from(CORPUS_RATE) / f64::from(from)).round() as usize).min(len)
        };
        // Peak normalisation to a random level, then noise at a random SNR over the speech.
        let peak = y.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1.0);
        let gain = rng.random_range(6000.0..20000.0) / peak;
        y.iter_mut().for_each(|v| *v *= gain);
        let lead = (rng.random_range(0.08..0.25) * f64::from(CORPUS_RATE)) as usize;
        let trail = (rng.random_range(0.08..0.25) * f64::from(CORPUS_RATE)) as usize;
        let floor = 32768.0 * 10f64.powf(-80.0 / 20.0);
        let speech_power = y.iter().map(|v| v * v).sum::<f64>() / y.len().max(1) as f64;
        let noise_std = match self.spec.snr_db {
            Some((lo, hi)) => {
                let snr = if hi > lo {
                    rng.random_range(lo..hi)
                } else {
                    lo
                };
                (speech_power / 10f64.powf(snr / 10.0)).sqrt()
            }
            None => 0.0,
        };
        let mut out = Vec::with_capacity(lead + y.len() + trail);
        for i in 0..lead + y.len() + trail {
            let speech = if i >= lead && i < lead + y.len() {
                y[i - lead]
            } else {
                0.0
            };
            let noise = normal(rng, 0.0, floor.max(noise_std));
            out.push((speech + noise).round().clamp(-32768.0, 32767.0) as i16);
        }
        let shift = |(b, e, w): Span| (scale(b) + lead, scale(e) + lead, w);
        let words: Vec<_> = words.into_iter().map(shift).collect();
        let mut phone_list = vec![(0, lead, "h#".to_string())];
        phone_list.extend(phones.into_iter().map(shift));
        phone_list.push((lead + y.len(), out.len(), "h#".to_string()));
        phone_list.retain(|(b, e, _)| e > b);
        Ok(Synthesised {
            samples: out,
            words,
            phones: phone_list,
        })
    }
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    agir_core::atomic::write_atomic(path, text.as_bytes()).map_err(|e| SpeechError::io(path, e))
}

fn spans_text(spans: &[Span]) -> String {
    spans
        .iter()
        .map(|(b, e, w)| format!("{b} {e} {w}\n"))
        .collect()
}

fn speaker_id(
    rng: &mut impl Rng,
    male: bool,
    taken: &mut std::collections::HashSet<String>,
) -> String {
    loop {
        let initials: String = (0..3)
            .map(|_| char::from(b'A' + rng.random_range(0..26u8)))
            .collect();
        let id = format!("{}{initials}0", if male { 'M' } else { 'F' });
        if taken.insert(id.clone()) {
            return id;
        }
    }
}

/// Writes a synthetic corpus of `spec` into `out` (which must be absent or empty), calling
/// `progress(done, total)` after each speaker.
pub fn generate_corpus(
    out: &Path,
    spec: &CorpusSpec,
    mut progress: impl FnMut(usize, usize),
) -> Result<CorpusSummary> {
    if spec.speakers == Some(0) {
        return Err(SpeechError::Invalid("--speakers must be at least 1".into()));
    }
    if !(spec.jitter.is_finite() && spec.jitter >= 0.0) {
        return Err(SpeechError::Invalid(format!(
            "--jitter {} must be a number >= 0",
            spec.jitter
        )));
    }
    if let Some((lo, hi)) = spec.snr_db {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(SpeechError::Invalid(format!(
                "--snr {lo}:{hi}: give LOW:HIGH in dB with LOW <= HIGH, or `clean`"
            )));
        }
    }
    if out.exists() {
        let mut entries = std::fs::read_dir(out).map_err(|e| SpeechError::io(out, e))?;
        if entries.next().is_some() {
            return Err(SpeechError::format(
                out,
                "already holds files: choose a new --out, or remove it to generate again",
            ));
        }
    }
    std::fs::create_dir_all(out).map_err(|e| SpeechError::io(out, e))?;
    let work = std::env::temp_dir().join(format!("agir-espeak-{}", std::process::id()));
    let result = generate_into(out, spec, &work, &mut progress);
    let _ = std::fs::remove_dir_all(&work);
    result
}

fn generate_into(
    out: &Path,
    spec: &CorpusSpec,
    work: &Path,
    progress: &mut impl FnMut(usize, usize),
) -> Result<CorpusSummary> {
    let espeak = Espeak::open(work)?;
    let resampler = Resampler::new(espeak.sample_rate(), CORPUS_RATE)?;
    let mut generator = Generator {
        espeak,
        resampler,
        spec,
        variant_counter: 0,
    };
    let counts = speaker_counts(spec.speakers);
    let total: usize = counts.iter().map(|(a, b)| a + b).sum();
    let mut taken = std::collections::HashSet::new();
    let mut summary = CorpusSummary {
        spec: spec.clone(),
        train_speakers: counts.iter().map(|c| c.0).sum(),
        test_speakers: counts.iter().map(|c| c.1).sum(),
        utterances: 0,
        seconds: 0.0,
    };
    let mut index = 0u64;
    for (split, split_name) in [(0, "TRAIN"), (1, "TEST")] {
        for (region, &(train, test)) in counts.iter().enumerate() {
            let n = if split == 0 { train } else { test };
            for _ in 0..n {
                let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(agir_core::seed::episode_seed(
                    spec.seed, 0, index,
                ));
                index += 1;
                let male = rng.random_bool(MALE_SHARE);
                let id = speaker_id(&mut rng, male, &mut taken);
                let voice = VoiceDesign::draw(&mut rng, male);
                let dir: PathBuf = out
                    .join(split_name)
                    .join(format!("DR{}", region + 1))
                    .join(&id);
                std::fs::create_dir_all(&dir).map_err(|e| SpeechError::io(&dir, e))?;
                let mut prompts: Vec<(String, &str)> = vec![
                    ("SA1".into(), sentences::SA1),
                    ("SA2".into(), sentences::SA2),
                ];
                for i in sample(
                    &mut rng,
                    sentences::SX_POOL.len(),
                    sentences::SX_PER_SPEAKER,
                ) {
                    prompts.push((format!("SX{}", i + 1), sentences::SX_POOL[i]));
                }
                for i in sample(
                    &mut rng,
                    sentences::SI_POOL.len(),
                    sentences::SI_PER_SPEAKER,
                ) {
                    prompts.push((format!("SI{}", i + 1), sentences::SI_POOL[i]));
                }
                for (name, text) in prompts {
                    let u = generator.utterance(&voice, region, text, &mut rng)?;
                    let audio = Audio {
                        sample_rate: CORPUS_RATE,
                        samples: u.samples,
                    };
                    let base = dir.join(&name);
                    write_audio(
                        &base.with_extension("WAV"),
                        &audio,
                        spec.format,
                        &name.to_lowercase(),
                    )?;
                    write_text(
                        &base.with_extension("TXT"),
                        &format!("0 {} {text}\n", audio.samples.len()),
                    )?;
                    write_text(&base.with_extension("WRD"), &spans_text(&u.words))?;
                    write_text(&base.with_extension("PHN"), &spans_text(&u.phones))?;
                    summary.utterances += 1;
                    summary.seconds += audio.seconds();
                }
                progress(index as usize, total);
            }
        }
    }
    let manifest = out.join(MANIFEST);
    let text = serde_json::to_string_pretty(&summary)
        .map_err(|e| SpeechError::Invalid(format!("corpus manifest: {e}")))?;
    write_text(&manifest, &text)?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_default_to_timit_and_scale_down_by_region() {
        let t = speaker_counts(None);
        assert_eq!(t.iter().map(|c| c.0).sum::<usize>(), 462);
        assert_eq!(t.iter().map(|c| c.1).sum::<usize>(), 168);
        for n in [1, 2, 5, 13, 100, 630, 1000] {
            let c = speaker_counts(Some(n));
            assert_eq!(c.iter().map(|c| c.0 + c.1).sum::<usize>(), n, "{n}");
            if n >= 2 {
                assert!(c.iter().map(|c| c.1).sum::<usize>() >= 1, "{n}");
            }
        }
        assert_eq!(speaker_counts(Some(630)), TIMIT_SPEAKERS);
    }

    #[test]
    fn word_ends_at_the_next_pause_or_word() {
        let text = "She had.";
        let ev = vec![
            Event::Word {
                sample: 100,
                text_position: 1,
            },
            Event::Phoneme {
                sample: 100,
                name: "S".into(),
            },
            Event::Word {
                sample: 300,
                text_position: 5,
            },
            Event::Phoneme {
                sample: 500,
                name: "_:".into(),
            },
        ];
        let (words, phones) = boundaries(text, &ev, 700);
        assert_eq!(
            words,
            vec![(100, 300, "she".into()), (300, 500, "had".into())]
        );
        assert_eq!(phones.last().unwrap(), &(500, 700, "pau".to_string()));
    }
}
