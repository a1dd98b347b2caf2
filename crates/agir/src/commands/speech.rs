//! `agir speech`: ISR's data side from the command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use agir_speech::{read_audio, FrontEnd};
use anyhow::{Context, Result};
use clap::Subcommand;

/// The `agir speech` subcommands.
#[derive(Subcommand)]
pub enum SpeechWhat {
    /// The thesis' front end on one file: resampled to 8 kHz unless it is at 8 kHz already,
    /// 20 MFCC as python_speech_features computes them (25 ms frames every 10 ms), and with
    /// --cmn Kaldi's sliding CMN over 300 frames. --json prints `{"frames": [[...20], ...]}`.
    Mfcc {
        /// A SPHERE or RIFF WAV file, mono 16-bit.
        wav: PathBuf,
        /// Subtract the sliding 3-second mean (apply-cmvn-sliding --center --cmn-window=300).
        #[arg(long)]
        cmn: bool,
        /// Print the coefficients as JSON, one row per frame.
        #[arg(long)]
        json: bool,
    },
    /// Write a synthetic TIMIT-layout corpus spoken by espeak-ng (loaded at run time; install
    /// it with `apt-get install espeak-ng`): TRAIN|TEST/DRk/SPEAKER/{SA1,SA2,SX*,SI*}.
    /// {WAV,TXT,WRD,PHN}, TIMIT's 630 speakers (462 / 168) by default, byte-reproducible for
    /// a seed.
    Corpus {
        /// The new corpus' directory (absent or empty).
        #[arg(long)]
        out: PathBuf,
        /// Speakers in all (TIMIT's regional and train / test proportions); default 630.
        #[arg(long)]
        speakers: Option<usize>,
        /// Seed of every draw (voices, sentences, jitter, noise).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Per-utterance jitter of each voice (formants, pitch, rate); 0 for none. The default
        /// with the default noise is calibrated to the thesis' headline game (docs/isr.md).
        #[arg(long, default_value_t = 6.0)]
        jitter: f64,
        /// Additive white noise at an SNR drawn per utterance, LOW:HIGH dB, or `clean`.
        #[arg(long, default_value = "-5:5", allow_hyphen_values = true)]
        snr: String,
        /// Write RIFF WAV instead of TIMIT's NIST SPHERE.
        #[arg(long)]
        riff: bool,
    },
    /// How discriminable a corpus is through an encoder, before any learning: random-word
    /// games among the TEST speakers scored by cosine similarity (the mean of the words'
    /// embeddings against each voice print), one JSON line per (guests, words).
    Score {
        /// A TIMIT-layout corpus (real TIMIT or `agir speech corpus`).
        #[arg(long)]
        corpus: PathBuf,
        /// The speaker encoder: mfcc-lda or ge2e (see `agir repro isr --help`).
        #[arg(long, default_value = "mfcc-lda")]
        encoder: String,
        /// Where embeddings are cached (one file per corpus and encoder settings).
        #[arg(long, default_value = "runs/isr/embeddings")]
        cache: PathBuf,
        /// Games per cell.
        #[arg(long, default_value_t = 4000)]
        games: usize,
        /// Seed of the games.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Also train the thesis' guesser on random-word games among the TRAIN speakers (20 %
        /// held out for early stopping) and score the same cells with it.
        #[arg(long)]
        guesser: bool,
    },
}

/// Runs an `agir speech` subcommand.
pub fn run(what: SpeechWhat) -> Result<ExitCode> {
    match what {
        SpeechWhat::Mfcc { wav, cmn, json } => mfcc(&wav, cmn, json),
        SpeechWhat::Corpus {
            out,
            speakers,
            seed,
            jitter,
            snr,
            riff,
        } => corpus(&out, speakers, seed, jitter, &snr, riff),
        SpeechWhat::Score {
            corpus,
            encoder,
            cache,
            games,
            seed,
            guesser,
        } => score(&corpus, &encoder, &cache, games, seed, guesser),
    }
}

fn mfcc(wav: &Path, cmn: bool, json: bool) -> Result<ExitCode> {
    let audio = read_audio(wav)?;
    let front = FrontEnd::thesis(cmn)?;
    let features = front
        .features(&audio)
        .with_context(|| format!("computing the MFCC of {}", wav.display()))?;
    if json {
        println!(
            "{}",
            serde_json::to_string(&serde_json::json!({ "frames": features.rows() }))?
        );
    } else {
        println!(
            "{}: {:.3} s at {} Hz -> {} frames of {} MFCC at 8000 Hz{}",
            wav.display(),
            audio.seconds(),
            audio.sample_rate,
            features.frames(),
            features.dim(),
            if cmn {
                ", sliding CMN over 300 frames"
            } else {
                ""
            }
        );
        for t in 0..features.frames().min(5) {
            let row: Vec<String> = features
                .frame(t)
                .iter()
                .map(|v| format!("{v:8.3}"))
                .collect();
            println!("{t:4} {}", row.join(" "));
        }
        if features.frames() > 5 {
            println!("   ... (--json prints every frame)");
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Parses `--snr`: `LOW:HIGH` dB, one value, or `clean`.
fn parse_snr(text: &str) -> Result<Option<(f64, f64)>> {
    if text.eq_ignore_ascii_case("clean") {
        return Ok(None);
    }
    let parse = |t: &str| -> Result<f64> {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .with_context(|| {
                format!("--snr {text:?}: give LOW:HIGH in dB (e.g. 5:20), one value, or `clean`")
            })
    };
    let (lo, hi) = match text.split_once(':') {
        Some((a, b)) => (parse(a)?, parse(b)?),
        None => {
            let v = parse(text)?;
            (v, v)
        }
    };
    anyhow::ensure!(lo <= hi, "--snr {text:?}: LOW must not exceed HIGH");
    Ok(Some((lo, hi)))
}

fn corpus(
    out: &Path,
    speakers: Option<usize>,
    seed: u64,
    jitter: f64,
    snr: &str,
    riff: bool,
) -> Result<ExitCode> {
    use agir_speech::synth::{generate_corpus, CorpusSpec};
    let spec = CorpusSpec {
        speakers,
        seed,
        jitter,
        snr_db: parse_snr(snr)?,
        format: if riff {
            agir_speech::AudioFormat::Riff
        } else {
            agir_speech::AudioFormat::Sphere
        },
    };
    let start = std::time::Instant::now();
    let mut last = std::time::Instant::now();
    let summary = generate_corpus(out, &spec, |done, total| {
        if last.elapsed().as_secs_f64() > 5.0 || done == total {
            last = std::time::Instant::now();
            eprintln!(
                "[speech corpus] speakers {done}/{total} | elapsed {:.0}s",
                start.elapsed().as_secs_f64()
            );
        }
    })?;
    println!(
        "{}: {} speakers ({} train, {} test), {} utterances, {:.1} minutes of audio in {:.1} s",
        out.display(),
        summary.train_speakers + summary.test_speakers,
        summary.train_speakers,
        summary.test_speakers,
        summary.utterances,
        summary.seconds / 60.0,
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// The encoder of `--encoder NAME`.
pub fn encoder_of(name: &str) -> Result<agir_speech::EncoderConfig> {
    let encoder = agir_speech::EncoderConfig::from_name(name)?;
    if let Some(path) = encoder.weights_path() {
        anyhow::ensure!(
            path.exists(),
            "--encoder {name}: no GE2E weights at {} (run `python3 scripts/speech/fetch_ge2e.py` \
             once: it downloads Resemblyzer 0.1.4 from PyPI and converts its weights there; \
             AGIR_GE2E_WEIGHTS names another file)",
            path.display()
        );
    }
    Ok(encoder)
}

fn score(
    corpus: &Path,
    encoder: &str,
    cache: &Path,
    games: usize,
    seed: u64,
    with_guesser: bool,
) -> Result<ExitCode> {
    use agir_speech::scoring::cosine_accuracy;
    anyhow::ensure!(games > 0, "--games must be at least 1");
    let encoder = encoder_of(encoder)?;
    let c = agir_speech::Corpus::open(corpus)?;
    let start = std::time::Instant::now();
    let (embedded, cached) = agir_speech::embed_corpus_cached(&c, &encoder, cache)?;
    eprintln!(
        "[speech score] {} speakers through {} ({}) in {:.1} s",
        embedded.speakers.len(),
        encoder.name(),
        if cached { "cached" } else { "computed" },
        start.elapsed().as_secs_f64()
    );
    let tests = c.split(agir_speech::Split::Test).count();
    for (guests, words) in agir_lab::experiments::isr::CALIBRATION_CELLS {
        if guests > tests {
            eprintln!(
                "[speech score] {guests} guests skipped: the corpus has {tests} test speakers"
            );
            continue;
        }
        let a = cosine_accuracy(
            &embedded,
            agir_speech::Split::Test,
            guests,
            words,
            games,
            seed,
        )?;
        let mut v = serde_json::to_value(&a)?;
        v["scorer"] = "cosine".into();
        println!("{}", serde_json::to_string(&v)?);
    }
    if with_guesser {
        guesser_scores(&embedded, games, seed)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Trains the thesis' guesser on the TRAIN speakers (20 % held out for early stopping) and
/// prints its accuracy on random-word games among the TEST speakers.
fn guesser_scores(embedded: &agir_speech::EmbeddedCorpus, games: usize, seed: u64) -> Result<()> {
    let start = std::time::Instant::now();
    let c = agir_lab::experiments::isr::guesser_calibration(embedded, games, seed)?;
    eprintln!(
        "[speech score] guesser: {} training, {} validation speakers; best validation {:.3} at step {}, {:.0} s",
        c.speakers.0,
        c.speakers.1,
        c.best.0,
        c.best.1,
        start.elapsed().as_secs_f64()
    );
    for (guests, words, a) in c.cells {
        println!(
            "{}",
            serde_json::json!({"guests": guests, "words": words, "games": games,
                "accuracy": a, "chance": 1.0 / guests as f64, "scorer": "guesser"})
        );
    }
    Ok(())
}
