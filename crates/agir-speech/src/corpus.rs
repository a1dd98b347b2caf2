//! A TIMIT-layout corpus: `TRAIN|TEST/DRk/SPEAKER/{SA1,SA2,SX*,SI*}.{WAV,TXT,WRD,PHN}`, read
//! from LDC's TIMIT or from agir's synthetic corpus alike. Names are matched whatever their
//! case (`timit/train/dr1/fcjf0/sa1.wav`), a `.WAV.wav` double extension is accepted, and the
//! audio format is found by its magic bytes.
//!
//! ISR (thesis 5.6.1) uses two kinds of utterance per speaker: the two sentences every speaker
//! reads (SA1, SA2), cut into the 20 words of the game by the `.WRD` boundaries (the article
//! "an" dropped), and the others (5 SX, 3 SI in TIMIT) whose embeddings average into the
//! speaker's voice print.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Result, SpeechError};

/// The 20 words the enquirer can ask for: SA1 ("she had your dark suit in greasy wash water
/// all year") then SA2 ("don't ask me to carry an oily rag like that") without "an".
pub const VOCABULARY: [&str; 20] = [
    "she", "had", "your", "dark", "suit", "in", "greasy", "wash", "water", "all", "year", "don't",
    "ask", "me", "to", "carry", "oily", "rag", "like", "that",
];

/// The word of SA2 that the game leaves out (thesis 5.6.1: "the article dropped").
pub const DROPPED_WORD: &str = "an";

/// TIMIT's two halves; the game draws guests from one of them.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// `TRAIN/` (462 speakers in TIMIT).
    Train,
    /// `TEST/` (168 speakers in TIMIT).
    Test,
}

/// One word of an utterance, by its `.WRD` line: samples `[begin, end)` at the file's rate.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WordSpan {
    /// First sample.
    pub begin: usize,
    /// One past the last sample.
    pub end: usize,
    /// The label, lower-cased.
    pub word: String,
}

/// One utterance's files.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Utterance {
    /// TIMIT's name: `SA1`, `SX213`, `SI1027`, upper-cased.
    pub name: String,
    /// The waveform (SPHERE or RIFF).
    pub audio: PathBuf,
    /// The word boundaries, if the `.WRD` file is there.
    pub words: Option<PathBuf>,
}

/// One speaker: a directory of utterances.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Speaker {
    /// TIMIT's id: sex, initials and a digit (`FCJF0`), upper-cased.
    pub id: String,
    /// Dialect region 1-8 (`DRk`).
    pub region: u8,
    /// `TRAIN` or `TEST`.
    pub split: Split,
    /// The speaker's directory.
    pub dir: PathBuf,
    /// Utterances by name, SA1 and SA2 always among them.
    pub utterances: BTreeMap<String, Utterance>,
}

impl Speaker {
    /// The utterance `name` (`SA1`, ...).
    pub fn utterance(&self, name: &str) -> Option<&Utterance> {
        self.utterances.get(&name.to_ascii_uppercase())
    }

    /// The utterances of the voice print: every one but SA1 and SA2 (TIMIT: 5 SX and 3 SI).
    pub fn voice_print_utterances(&self) -> impl Iterator<Item = &Utterance> {
        self.utterances
            .values()
            .filter(|u| u.name != "SA1" && u.name != "SA2")
    }
}

/// A corpus: its speakers in a fixed order (split, region, id).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Corpus {
    /// The directory holding `TRAIN/` and `TEST/`.
    pub root: PathBuf,
    /// Every speaker, sorted by split, region and id.
    pub speakers: Vec<Speaker>,
}

fn read_dir_sorted(dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let mut entries = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| SpeechError::io(dir, e))? {
        let e = e.map_err(|e| SpeechError::io(dir, e))?;
        entries.push((e.file_name().to_string_lossy().into_owned(), e.path()));
    }
    entries.sort();
    Ok(entries)
}

fn find_child(dir: &Path, name: &str) -> Result<Option<PathBuf>> {
    Ok(read_dir_sorted(dir)?
        .into_iter()
        .find(|(n, p)| n.eq_ignore_ascii_case(name) && p.is_dir())
        .map(|(_, p)| p))
}

impl Corpus {
    /// Opens the corpus at `root` (the directory with `TRAIN/` and `TEST/`, or one above it
    /// such as LDC's `TIMIT/`), checking that every speaker has SA1 and SA2 with their `.WRD`
    /// files and at least one other utterance for the voice print.
    pub fn open(root: &Path) -> Result<Corpus> {
        if !root.is_dir() {
            return Err(SpeechError::format(
                root,
                "no such corpus directory: give the folder holding TRAIN/ and TEST/ (TIMIT's \
                 layout), or make one with `agir speech corpus --out DIR`",
            ));
        }
        let mut base = root.to_path_buf();
        if find_child(&base, "TRAIN")?.is_none() && find_child(&base, "TEST")?.is_none() {
            if let Some(inner) = find_child(&base, "TIMIT")? {
                base = inner;
            }
        }
        let mut speakers = Vec::new();
        for (split_name, split) in [("TRAIN", Split::Train), ("TEST", Split::Test)] {
            let Some(split_dir) = find_child(&base, split_name)? else {
                continue;
            };
            for (region_name, region_dir) in read_dir_sorted(&split_dir)? {
                let upper = region_name.to_ascii_uppercase();
                let Some(region) = upper
                    .strip_prefix("DR")
                    .and_then(|d| d.parse::<u8>().ok())
                    .filter(|_| region_dir.is_dir())
                else {
                    continue;
                };
                for (speaker_name, speaker_dir) in read_dir_sorted(&region_dir)? {
                    if !speaker_dir.is_dir() || speaker_name.starts_with('.') {
                        continue;
                    }
                    speakers.push(Self::speaker(
                        speaker_name.to_ascii_uppercase(),
                        region,
                        split,
                        speaker_dir,
                    )?);
                }
            }
        }
        if speakers.is_empty() {
            return Err(SpeechError::format(
                root,
                "no speakers found: expected TRAIN/DRk/SPEAKER/ or TEST/DRk/SPEAKER/ folders \
                 (TIMIT's layout)",
            ));
        }
        speakers.sort_by(|a, b| (a.split, a.region, &a.id).cmp(&(b.split, b.region, &b.id)));
        Ok(Corpus {
            root: base,
            speakers,
        })
    }

    fn speaker(id: String, region: u8, split: Split, dir: PathBuf) -> Result<Speaker> {
        let mut audio: BTreeMap<String, PathBuf> = BTreeMap::new();
        let mut words: BTreeMap<String, PathBuf> = BTreeMap::new();
        for (name, path) in read_dir_sorted(&dir)? {
            let upper = name.to_ascii_uppercase();
            // `SA1.WAV`, or `SA1.WAV.wav` as some redistributions name their RIFF copies.
            let wav = upper
                .strip_suffix(".WAV")
                .map(|s| s.strip_suffix(".WAV").unwrap_or(s));
            if let Some(stem) = wav {
                audio.insert(stem.to_string(), path);
            } else if let Some(stem) = upper.strip_suffix(".WRD") {
                words.insert(stem.to_string(), path);
            }
        }
        let utterances: BTreeMap<String, Utterance> = audio
            .into_iter()
            .map(|(name, path)| {
                let u = Utterance {
                    words: words.get(&name).cloned(),
                    name: name.clone(),
                    audio: path,
                };
                (name, u)
            })
            .collect();
        for needed in ["SA1", "SA2"] {
            match utterances.get(needed) {
                None => {
                    return Err(SpeechError::format(
                        &dir,
                        format!(
                            "speaker {id} has no {needed}.WAV: every speaker must read SA1 and \
                             SA2, whose words the game asks for; remove the speaker's folder or \
                             add the file"
                        ),
                    ))
                }
                Some(u) if u.words.is_none() => {
                    return Err(SpeechError::format(
                        &dir,
                        format!(
                            "speaker {id} has no {needed}.WRD: the word boundaries of {needed} \
                             are needed to cut its words"
                        ),
                    ))
                }
                Some(_) => {}
            }
        }
        let speaker = Speaker {
            id: id.clone(),
            region,
            split,
            dir: dir.clone(),
            utterances,
        };
        if speaker.voice_print_utterances().next().is_none() {
            return Err(SpeechError::format(
                &dir,
                format!(
                    "speaker {id} has only SA1 and SA2: the voice print needs other sentences \
                     (TIMIT's SX and SI)"
                ),
            ));
        }
        Ok(speaker)
    }

    /// The speakers of one split.
    pub fn split(&self, split: Split) -> impl Iterator<Item = &Speaker> {
        self.speakers.iter().filter(move |s| s.split == split)
    }
}

/// Reads a `.WRD` file: one `begin end word` line per word.
pub fn read_words(path: &Path) -> Result<Vec<WordSpan>> {
    let text = std::fs::read_to_string(path).map_err(|e| SpeechError::io(path, e))?;
    let mut spans = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let mut parts = line.split_whitespace();
        let parsed = (|| {
            let begin = parts.next()?.parse::<usize>().ok()?;
            let end = parts.next()?.parse::<usize>().ok()?;
            let word = parts.next()?.to_lowercase();
            (begin < end && parts.next().is_none()).then_some(WordSpan { begin, end, word })
        })();
        match parsed {
            Some(s) => spans.push(s),
            None => {
                return Err(SpeechError::format(
                    path,
                    format!(
                        "line {}: {line:?} is not `BEGIN END WORD` with BEGIN < END (samples)",
                        i + 1
                    ),
                ))
            }
        }
    }
    Ok(spans)
}

/// The spans of the game's words in SA1 and SA2's `.WRD` files, in [`VOCABULARY`] order, as
/// `(utterance, span)`: every word of the vocabulary must be there ("an" is skipped).
pub fn vocabulary_spans(speaker: &Speaker) -> Result<Vec<(&'static str, WordSpan)>> {
    let mut found: Vec<Option<(&'static str, WordSpan)>> = vec![None; VOCABULARY.len()];
    for sentence in ["SA1", "SA2"] {
        let u = speaker
            .utterance(sentence)
            .expect("Corpus::open checked SA1 and SA2");
        let path = u
            .words
            .as_ref()
            .expect("Corpus::open checked the .WRD files");
        for span in read_words(path)? {
            if span.word == DROPPED_WORD {
                continue;
            }
            if let Some(i) = VOCABULARY.iter().position(|w| *w == span.word) {
                if found[i].is_none() {
                    found[i] = Some((if sentence == "SA1" { "SA1" } else { "SA2" }, span));
                }
            }
        }
    }
    let missing: Vec<&str> = VOCABULARY
        .iter()
        .zip(&found)
        .filter(|(_, f)| f.is_none())
        .map(|(w, _)| *w)
        .collect();
    if !missing.is_empty() {
        return Err(SpeechError::format(
            &speaker.dir,
            format!(
                "speaker {}: SA1.WRD and SA2.WRD lack the words {missing:?} of the game",
                speaker.id
            ),
        ));
    }
    Ok(found.into_iter().map(Option::unwrap).collect())
}

/// The frames of an utterance's features that belong to the word `[begin, end)` (samples at
/// `rate`): those whose centre falls inside it, for frames of `frame_len` samples every
/// `frame_step` at `feature_rate`; the frame nearest the word's middle when none does (a word
/// shorter than a frame step). Clipped to the `frames` the utterance has.
pub fn word_frames(
    span: &WordSpan,
    rate: u32,
    feature_rate: u32,
    (frame_len, frame_step): (usize, usize),
    frames: usize,
) -> std::ops::Range<usize> {
    let scale = f64::from(feature_rate) / f64::from(rate);
    let (begin, end) = (span.begin as f64 * scale, span.end as f64 * scale);
    let half = frame_len as f64 / 2.0;
    let step = frame_step as f64;
    // Frame t's centre is t * step + half.
    let first = ((begin - half) / step).ceil().max(0.0) as usize;
    let last = ((end - half) / step).ceil().max(0.0) as usize; // exclusive
    let (first, last) = (first.min(frames), last.min(frames));
    if first < last {
        first..last
    } else {
        let middle = ((begin + end) / 2.0 - half) / step;
        let t = (middle.round().max(0.0) as usize).min(frames.saturating_sub(1));
        t..t + 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn word_frames_take_the_frames_centred_inside() {
        // 8 kHz features of 200-sample frames every 80, a word at 16 kHz.
        let span = WordSpan {
            begin: 3200,
            end: 6400,
            word: "she".into(),
        };
        // At 8 kHz: [1600, 3200); centres t*80+100 in it: t = 19 (1620) .. 38 (3140).
        assert_eq!(word_frames(&span, 16000, 8000, (200, 80), 1000), 19..39);
        // Clipped to the utterance.
        assert_eq!(word_frames(&span, 16000, 8000, (200, 80), 30), 19..30);
        // A 5 ms word between two centres takes the nearest frame.
        let tiny = WordSpan {
            begin: 3300,
            end: 3380,
            word: "in".into(),
        };
        assert_eq!(word_frames(&tiny, 16000, 8000, (200, 80), 1000).len(), 1);
    }

    #[test]
    fn vocabulary_has_twenty_words_without_the_article() {
        assert_eq!(VOCABULARY.len(), 20);
        assert!(!VOCABULARY.contains(&DROPPED_WORD));
    }
}
