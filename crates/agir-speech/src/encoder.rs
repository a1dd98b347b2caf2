//! Speaker encoders: a segment of speech (a word, a sentence) to a fixed-size vector, and a
//! corpus to the game's inputs, every speaker's 20 word embeddings and its voice print (the
//! mean of its other sentences' embeddings; thesis 5.6.1), cached per corpus and encoder.
//!
//! [`EncoderConfig::MfccLda`]: the statistics of a segment's MFCC frames (their mean and the
//! upper triangle of their covariance: the Gaussian that describes a voice, 230 numbers),
//! projected by an [`Lda`] fitted on the training speakers' segments to 128 dimensions, then
//! length-normalised to norm `sqrt(dim)` as Kaldi's x-vector recipe does before scoring.
//! Deterministic and weight-free. (The thesis' Kaldi x-vector cannot be obtained; see
//! docs/isr.md.)
//!
//! [`EncoderConfig::Ge2e`]: the pretrained GE2E d-vector ([`crate::ge2e`], 256 numbers from
//! the 16 kHz mel spectrogram of [`crate::mel`]; a word over its own frames, a sentence by
//! partials), then the same LDA to 128 and length normalisation, as the thesis projects its
//! x-vectors.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::corpus::{vocabulary_spans, word_frames, Corpus, Speaker, Split};
use crate::error::{Result, SpeechError};
use crate::features::Features;
use crate::front_end::FrontEnd;
use crate::ge2e::{mean_direction, partials, Ge2e};
use crate::lda::Lda;
use crate::mel::{encoder_signal, MelSpectrogram, HOP, N_MELS, SAMPLE_RATE};
use crate::read_audio;

/// Which encoder, with its settings (part of the embeddings' cache key).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum EncoderConfig {
    /// MFCC mean and covariance, LDA, length normalisation.
    MfccLda {
        /// Output dimension (the thesis' 128).
        dim: usize,
        /// Shrinkage of the within-speaker scatter toward the identity.
        shrinkage: f64,
    },
    /// The pretrained GE2E d-vector, LDA, length normalisation.
    Ge2e {
        /// Output dimension of the LDA (the thesis' 128).
        dim: usize,
        /// Shrinkage of the within-speaker scatter toward the identity.
        shrinkage: f64,
        /// The converted weights (none: [`crate::ge2e::default_weights_path`]). Not part of
        /// the cache key: the key holds the file's size instead.
        #[serde(skip)]
        weights: Option<PathBuf>,
    },
}

impl Default for EncoderConfig {
    fn default() -> Self {
        EncoderConfig::MfccLda {
            dim: 128,
            shrinkage: 0.1,
        }
    }
}

impl EncoderConfig {
    /// The encoder's name on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            EncoderConfig::MfccLda { .. } => "mfcc-lda",
            EncoderConfig::Ge2e { .. } => "ge2e",
        }
    }

    /// The encoder named `name` on the command line with its default settings.
    pub fn from_name(name: &str) -> Result<EncoderConfig> {
        match name {
            "mfcc-lda" => Ok(EncoderConfig::default()),
            "ge2e" => Ok(EncoderConfig::Ge2e {
                dim: 128,
                shrinkage: 0.1,
                weights: None,
            }),
            other => Err(SpeechError::Invalid(format!(
                "unknown encoder `{other}`: mfcc-lda (MFCC statistics + LDA, no weights) or \
                 ge2e (the pretrained d-vector: python3 scripts/speech/fetch_ge2e.py)"
            ))),
        }
    }

    /// The GE2E weights' path (`None` for the other encoders).
    pub fn weights_path(&self) -> Option<PathBuf> {
        match self {
            EncoderConfig::Ge2e { weights, .. } => Some(
                weights
                    .clone()
                    .unwrap_or_else(crate::ge2e::default_weights_path),
            ),
            EncoderConfig::MfccLda { .. } => None,
        }
    }

    /// The same encoder with an LDA to `dim` dimensions.
    pub fn with_dim(mut self, to: usize) -> EncoderConfig {
        match &mut self {
            EncoderConfig::MfccLda { dim, .. } | EncoderConfig::Ge2e { dim, .. } => *dim = to,
        }
        self
    }

    /// The output dimension.
    pub fn dim(&self) -> usize {
        match self {
            EncoderConfig::MfccLda { dim, .. } | EncoderConfig::Ge2e { dim, .. } => *dim,
        }
    }
}

/// One speaker's inputs to the game.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeakerEmbedding {
    /// TIMIT's speaker id.
    pub id: String,
    /// Train or test.
    pub split: Split,
    /// Dialect region.
    pub region: u8,
    /// The mean embedding of the speaker's SX / SI sentences.
    pub voice_print: Vec<f32>,
    /// The embedding of each of the 20 words, in [`crate::VOCABULARY`] order.
    pub words: Vec<Vec<f32>>,
}

/// A corpus through an encoder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EmbeddedCorpus {
    /// The encoder and its settings.
    pub encoder: EncoderConfig,
    /// The embedding dimension.
    pub dim: usize,
    /// Every speaker, in the corpus' order.
    pub speakers: Vec<SpeakerEmbedding>,
}

/// The MFCC statistic of a segment: the mean of its frames, then the upper triangle
/// (diagonal included) of their covariance.
pub fn mfcc_statistics(frames: &Features) -> Vec<f64> {
    let (n, d) = (frames.frames(), frames.dim());
    let mut mean = vec![0.0; d];
    for t in 0..n {
        for (m, v) in mean.iter_mut().zip(frames.frame(t)) {
            *m += v / n.max(1) as f64;
        }
    }
    let mut out = mean.clone();
    out.reserve(d * (d + 1) / 2);
    for i in 0..d {
        for j in i..d {
            let c = (0..n)
                .map(|t| {
                    let f = frames.frame(t);
                    (f[i] - mean[i]) * (f[j] - mean[j])
                })
                .sum::<f64>()
                / n.max(1) as f64;
            out.push(c);
        }
    }
    out
}

/// A speaker's raw statistics: 20 words, then the voice-print sentences.
struct RawSpeaker {
    words: Vec<Vec<f64>>,
    sentences: Vec<Vec<f64>>,
}

/// The game's 20 words of `speaker`, each cut from its sentence's features: `features`
/// computes a sentence's once from its audio (with the audio's path for errors), returning the
/// audio's rate, its samples and the features; `cut` takes a word's part out of them.
fn cut_words<F, W>(
    speaker: &Speaker,
    features: impl Fn(&crate::Audio, &Path) -> Result<F>,
    cut: impl Fn(&F, &crate::corpus::WordSpan, u32) -> W,
) -> Result<Vec<W>> {
    let spans = vocabulary_spans(speaker)?;
    let mut per_sentence = std::collections::HashMap::new();
    let mut words = Vec::with_capacity(spans.len());
    for (sentence, span) in &spans {
        if !per_sentence.contains_key(sentence) {
            let u = speaker
                .utterance(sentence)
                .expect("checked by Corpus::open");
            let audio = read_audio(&u.audio)?;
            let f = features(&audio, &u.audio)?;
            per_sentence.insert(*sentence, (audio.sample_rate, audio.samples.len(), f));
        }
        let (rate, samples, f) = &per_sentence[sentence];
        check_span(speaker, sentence, span, *rate, *samples)?;
        words.push(cut(f, span, *rate));
    }
    Ok(words)
}

fn raw_speaker(front: &FrontEnd, speaker: &Speaker) -> Result<RawSpeaker> {
    let words = cut_words(
        speaker,
        |audio, _| front.features(audio),
        |features, span, rate| {
            let range = word_frames(
                span,
                rate,
                front.mfcc().config().sample_rate,
                front.mfcc().frame_geometry(),
                features.frames(),
            );
            mfcc_statistics(&features.slice(range))
        },
    )?;
    let mut sentences = Vec::new();
    for u in speaker.voice_print_utterances() {
        let audio = read_audio(&u.audio)?;
        sentences.push(mfcc_statistics(&front.features(&audio)?));
    }
    Ok(RawSpeaker { words, sentences })
}

/// Refuses a word of `sentence`'s .WRD that ends after its audio's `samples`.
fn check_span(
    speaker: &Speaker,
    sentence: &str,
    span: &crate::corpus::WordSpan,
    rate: u32,
    samples: usize,
) -> Result<()> {
    if span.end <= samples {
        return Ok(());
    }
    let u = speaker
        .utterance(sentence)
        .expect("checked by Corpus::open");
    Err(SpeechError::format(
        &u.audio,
        format!(
            "the word {:?} ends at sample {} of {sentence}.WRD but the audio has {samples} \
             samples at {rate} Hz: the .WRD offsets must count samples of this file (TIMIT's \
             are at 16 kHz; was the audio resampled or cut?)",
            span.word, span.end
        ),
    ))
}

/// A speaker's inputs to the GE2E encoder: each word's mel frames (cut from its sentence's
/// spectrogram), each voice-print sentence's partials.
struct SpeakerMels {
    words: Vec<Vec<[f32; N_MELS]>>,
    sentences: Vec<Vec<Vec<[f32; N_MELS]>>>,
}

fn ge2e_mels(front: &MelSpectrogram, speaker: &Speaker) -> Result<SpeakerMels> {
    let words = cut_words(
        speaker,
        |audio, path| Ok(front.compute(&encoder_signal(audio, path)?)),
        |mel: &Vec<[f32; N_MELS]>, span, rate| {
            mel[word_frames(span, rate, SAMPLE_RATE, (0, HOP), mel.len())].to_vec()
        },
    )?;
    let mut sentences = Vec::new();
    for u in speaker.voice_print_utterances() {
        let audio = read_audio(&u.audio)?;
        let signal = encoder_signal(&audio, &u.audio)?;
        sentences.push(partials(&front.compute(&signal), signal.len()));
    }
    Ok(SpeakerMels { words, sentences })
}

/// Every speaker's raw d-vectors, the whole corpus' sequences batched together.
fn ge2e_corpus(net: &Ge2e, corpus: &Corpus) -> Result<Vec<RawSpeaker>> {
    let front = MelSpectrogram::new();
    let mels: Vec<SpeakerMels> = corpus
        .speakers
        .par_iter()
        .map(|s| ge2e_mels(&front, s))
        .collect::<Result<_>>()?;
    let mut seqs: Vec<&[[f32; N_MELS]]> = Vec::new();
    for m in &mels {
        seqs.extend(m.words.iter().map(Vec::as_slice));
        seqs.extend(m.sentences.iter().flatten().map(Vec::as_slice));
    }
    let mut vectors = net.embed_many(&seqs).into_iter();
    let as_f64 = |v: Vec<f32>| v.into_iter().map(f64::from).collect::<Vec<f64>>();
    Ok(mels
        .iter()
        .map(|m| {
            let words = vectors.by_ref().take(m.words.len()).map(as_f64).collect();
            let sentences = m
                .sentences
                .iter()
                .map(|parts| {
                    let v: Vec<Vec<f32>> = vectors.by_ref().take(parts.len()).collect();
                    as_f64(mean_direction(&v))
                })
                .collect();
            RawSpeaker { words, sentences }
        })
        .collect())
}

fn length_normalised(x: Vec<f64>) -> Vec<f32> {
    let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-12);
    let target = (x.len() as f64).sqrt();
    x.into_iter().map(|v| (v / norm * target) as f32).collect()
}

/// Embeds every speaker of `corpus` (the LDA fitted on its training speakers' words and
/// sentences, one class per speaker).
pub fn embed_corpus(corpus: &Corpus, encoder: &EncoderConfig) -> Result<EmbeddedCorpus> {
    let (dim, shrinkage) = match encoder {
        EncoderConfig::MfccLda { dim, shrinkage } | EncoderConfig::Ge2e { dim, shrinkage, .. } => {
            (dim, shrinkage)
        }
    };
    // LDA to `dim` needs `dim + 1` classes (training speakers) and inputs of `dim` numbers:
    // checked before the (long) embedding.
    let train = corpus
        .speakers
        .iter()
        .filter(|s| s.split == Split::Train)
        .count();
    let inputs = match encoder {
        EncoderConfig::MfccLda { .. } => 20 + 20 * 21 / 2,
        EncoderConfig::Ge2e { .. } => crate::ge2e::HIDDEN,
    };
    if *dim == 0 || *dim > inputs.min(train.saturating_sub(1)) {
        return Err(SpeechError::format(
            &corpus.root,
            format!(
                "the {} encoder's LDA to {dim} dimensions needs between 1 and min({inputs} \
                 inputs, TRAIN speakers - 1 = {}): use a corpus with more training speakers \
                 or a smaller dimension (`agir repro isr --scale smoke` uses 32)",
                encoder.name(),
                train.saturating_sub(1)
            ),
        ));
    }
    let raw: Vec<RawSpeaker> = match encoder.weights_path() {
        None => {
            let front = FrontEnd::thesis(true)?;
            corpus
                .speakers
                .par_iter()
                .map(|s| raw_speaker(&front, s))
                .collect::<Result<_>>()?
        }
        Some(path) => ge2e_corpus(&Ge2e::load(&path)?, corpus)?,
    };
    let mut samples = Vec::new();
    let mut classes = Vec::new();
    for (i, (s, r)) in corpus.speakers.iter().zip(&raw).enumerate() {
        if s.split == Split::Train {
            for x in r.words.iter().chain(&r.sentences) {
                samples.push(x.clone());
                classes.push(i);
            }
        }
    }
    if samples.is_empty() {
        return Err(SpeechError::format(
            &corpus.root,
            "no TRAIN speakers: the encoder's LDA is fitted on them",
        ));
    }
    let lda = Lda::fit(&samples, &classes, *dim, *shrinkage).map_err(|e| {
        SpeechError::format(
            &corpus.root,
            format!("{e} (the corpus' training speakers are too few for LDA to {dim})"),
        )
    })?;
    let speakers = corpus
        .speakers
        .iter()
        .zip(raw)
        .map(|(s, r)| {
            let words = r
                .words
                .iter()
                .map(|w| length_normalised(lda.transform(w)))
                .collect();
            let sentences: Vec<Vec<f32>> = r
                .sentences
                .iter()
                .map(|x| length_normalised(lda.transform(x)))
                .collect();
            let mut voice_print = vec![0.0f32; *dim];
            for x in &sentences {
                for (v, a) in voice_print.iter_mut().zip(x) {
                    *v += a / sentences.len() as f32;
                }
            }
            SpeakerEmbedding {
                id: s.id.clone(),
                split: s.split,
                region: s.region,
                voice_print,
                words,
            }
        })
        .collect();
    Ok(EmbeddedCorpus {
        encoder: encoder.clone(),
        dim: *dim,
        speakers,
    })
}

/// FNV-1a, for cache keys (stable across runs and platforms, unlike `DefaultHasher`).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The cache key of a corpus through an encoder: the corpus' files (names, sizes and
/// modification times) and the encoder's settings.
pub fn cache_key(corpus: &Corpus, encoder: &EncoderConfig) -> Result<String> {
    let mut text =
        serde_json::to_string(encoder).map_err(|e| SpeechError::Invalid(e.to_string()))?;
    if let Some(w) = encoder.weights_path() {
        let m = std::fs::metadata(&w).map_err(|e| SpeechError::io(&w, e))?;
        text.push_str(&format!("\nweights {}", m.len()));
    }
    for s in &corpus.speakers {
        for u in s.utterances.values() {
            for p in std::iter::once(&u.audio).chain(u.words.iter()) {
                let m = std::fs::metadata(p).map_err(|e| SpeechError::io(p, e))?;
                let modified = m
                    .modified()
                    .ok()
                    .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                    .map_or(0, |d| d.as_nanos());
                text.push_str(&format!("\n{} {} {modified}", p.display(), m.len()));
            }
        }
    }
    Ok(format!(
        "{}-{:016x}",
        encoder.name(),
        fnv1a(text.as_bytes())
    ))
}

/// [`embed_corpus`] through a cache in `cache_dir` (`<key>.json.gz`, written atomically):
/// computed once per corpus and encoder configuration. Returns the embeddings and whether
/// they came from the cache.
pub fn embed_corpus_cached(
    corpus: &Corpus,
    encoder: &EncoderConfig,
    cache_dir: &Path,
) -> Result<(EmbeddedCorpus, bool)> {
    let path: PathBuf = cache_dir.join(format!("{}.json.gz", cache_key(corpus, encoder)?));
    if let Ok(file) = std::fs::File::open(&path) {
        let mut text = String::new();
        flate2::read::GzDecoder::new(file)
            .read_to_string(&mut text)
            .map_err(|e| SpeechError::io(&path, e))?;
        let e: EmbeddedCorpus = serde_json::from_str(&text).map_err(|e| {
            SpeechError::format(&path, format!("damaged embeddings cache ({e}): delete it"))
        })?;
        return Ok((e, true));
    }
    let e = embed_corpus(corpus, encoder)?;
    std::fs::create_dir_all(cache_dir).map_err(|err| SpeechError::io(cache_dir, err))?;
    let json = serde_json::to_vec(&e).map_err(|err| SpeechError::Invalid(err.to_string()))?;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(&json)
        .map_err(|err| SpeechError::io(&path, err))?;
    let bytes = gz.finish().map_err(|err| SpeechError::io(&path, err))?;
    agir_core::atomic::write_atomic(&path, &bytes).map_err(|err| SpeechError::io(&path, err))?;
    Ok((e, false))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoders_are_named_and_an_unknown_name_lists_them() {
        assert_eq!(
            EncoderConfig::from_name("mfcc-lda").unwrap().name(),
            "mfcc-lda"
        );
        let g = EncoderConfig::from_name("ge2e").unwrap();
        assert_eq!((g.name(), g.dim()), ("ge2e", 128));
        assert_eq!(g.clone().with_dim(32).dim(), 32);
        assert!(g.weights_path().is_some());
        let err = EncoderConfig::from_name("xvector").unwrap_err().to_string();
        assert!(err.contains("mfcc-lda") && err.contains("ge2e"), "{err}");
    }

    #[test]
    fn statistics_are_the_mean_and_the_covariance_triangle() {
        let f = Features::from_rows(2, &[vec![1.0, 2.0], vec![3.0, 6.0]]).unwrap();
        // mean (2, 4); cov: var0 = 1, cov01 = 2, var1 = 4
        assert_eq!(mfcc_statistics(&f), vec![2.0, 4.0, 1.0, 2.0, 4.0]);
        assert_eq!(mfcc_statistics(&Features::zeros(3, 20)).len(), 20 + 210);
    }
}
