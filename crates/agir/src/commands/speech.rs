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
}

/// Runs an `agir speech` subcommand.
pub fn run(what: SpeechWhat) -> Result<ExitCode> {
    match what {
        SpeechWhat::Mfcc { wav, cmn, json } => mfcc(&wav, cmn, json),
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
