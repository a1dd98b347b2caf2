//! # agir-speech: the data side of interactive speaker recognition (thesis ch. 5)
//!
//! Everything ISR needs before any learning: waveforms, the front end and the corpus. No
//! learning-algorithm code lives here; the game, the guesser and the enquirer are agents in
//! agir-learn.
//!
//! - [`audio`]: NIST SPHERE and RIFF WAV, read by magic bytes and written atomically;
//! - [`resample`]: rational resampling as scipy's `resample_poly` (16 kHz to 8 kHz);
//! - [`mfcc`]: 20 MFCC exactly as python_speech_features computes them;
//! - [`cmn`]: Kaldi's sliding-window cepstral mean normalisation;
//! - [`corpus`]: TIMIT-layout corpora, the 20 words of the game and their frames;
//! - [`front_end`]: the three in one call, as the thesis applies them;
//! - [`features`]: the frame-by-coefficient matrix they produce;
//! - [`lda`]: Fisher's linear discriminant analysis, deterministic;
//! - [`mel`]: the 16 kHz linear mel spectrogram of the GE2E encoder (librosa's);
//! - [`ge2e`]: the pretrained GE2E d-vector (Resemblyzer's weights, fetched by a script);
//! - [`encoder`]: speaker encoders, a corpus to word embeddings and voice prints (cached);
//! - [`scoring`]: cosine scoring of random-word games, the corpus' calibration check;
//! - [`synth`]: the synthetic TIMIT-layout corpus, spoken by espeak-ng (opened at run time).
#![deny(missing_docs)]

pub mod audio;
pub mod cmn;
pub mod corpus;
pub mod encoder;
pub mod error;
pub mod features;
pub mod front_end;
pub mod ge2e;
pub mod lda;
pub mod mel;
pub mod mfcc;
pub mod resample;
pub mod scoring;
pub mod synth;
pub mod tones;

pub use audio::{read_audio, Audio, AudioFormat};
pub use cmn::{sliding_cmn, CmnConfig};
pub use corpus::{Corpus, Speaker, Split, VOCABULARY};
pub use encoder::{
    cache_key, embed_corpus, embed_corpus_cached, EmbeddedCorpus, EncoderConfig, SpeakerEmbedding,
};
pub use error::{Result, SpeechError};
pub use features::Features;
pub use front_end::FrontEnd;
pub use mfcc::{Mfcc, MfccConfig};
pub use resample::Resampler;
