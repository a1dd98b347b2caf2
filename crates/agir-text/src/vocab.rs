//! The vocabulary of text observations: words to token ids, built from a game (its entity
//! names and descriptions, its objective) and the engine's fixed messages, shareable across
//! games by merging and saving.

use std::collections::HashMap;
use std::path::Path;

/// Every word the engine's own messages use (parser errors, action reports, the end text), so
/// that feedback texts never tokenize to unknown words.
const MESSAGE_WORDS: &str = "a above achieve already and answers any appears are as at be \
    because by can can't carrying close closed command contain description direction doesn't \
    drop east eat else end examine exit exits far first fit fixed floor from game give go gone \
    got ground has have haven't here i in inedible insert inside into inventory is isn't it \
    itself just last like lock locked look matched moment more need north not nothing of on \
    one only open or out passes pick place plainly please point possible put putting quit \
    recognise restart restore revealing room saved score scored see seem sentence something \
    south specific such take that that's the there thing things time to top turns undo \
    unexpected unlock unlocked up verb wanting way welded shut west with would you your \
    pardon beg sorry textworld";

/// The words the cooking games' messages and food names add (`You fried the ...`, `a sliced
/// roasted ...`, `Something still needs to be cut.`), with four of the standard texts' that
/// [`MESSAGE_WORDS`] lacks (`Not bad.`, `*** You lost! ***`, `You see nothing special about`,
/// the article `some`): added after a cooking game's own words, so that the vocabularies of
/// other games keep their ids.
const COOKING_WORDS: &str = "adding bad burned can cannot carrying chop chopped cook cooked \
    cooking cut cuttable cutting dice diced drink either food fried grilled how knife lost many \
    meal miss needs prepare raw requires roasted should slice sliced some source specify still \
    too want heat about special";

/// Words to token ids. Id 0 is padding, id 1 an unknown word.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Vocabulary {
    words: Vec<String>,
    index: HashMap<String, u16>,
}

/// Errors of a vocabulary.
#[derive(Debug, thiserror::Error)]
pub enum VocabularyError {
    /// More distinct words than token ids.
    #[error("the vocabulary is full ({0} words): token ids are 16-bit")]
    Full(usize),
    /// A vocabulary file could not be read or written.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

impl Default for Vocabulary {
    fn default() -> Self {
        Vocabulary::new()
    }
}

/// The longest word kept as itself; longer words are unknown (ASCII art, hashes).
const MAX_WORD: usize = 32;

/// Splits `text` into lowercase words (letters, digits and apostrophes), calling `f` on each;
/// words longer than [`MAX_WORD`] come as `None`. Allocates nothing.
fn for_each_word(text: &str, mut f: impl FnMut(Option<&str>)) {
    let mut buf = [0u8; MAX_WORD];
    let mut len = 0usize;
    let mut overflow = false;
    let mut flush = |len: &mut usize, overflow: &mut bool, buf: &[u8; MAX_WORD]| {
        if *overflow {
            f(None);
        } else if *len > 0 {
            // Only ASCII bytes are ever written into the buffer.
            f(std::str::from_utf8(&buf[..*len]).ok());
        }
        *len = 0;
        *overflow = false;
    };
    for &byte in text.as_bytes() {
        if byte.is_ascii_alphanumeric() || byte == b'\'' {
            if len < MAX_WORD {
                buf[len] = byte.to_ascii_lowercase();
                len += 1;
            } else {
                overflow = true;
            }
        } else {
            flush(&mut len, &mut overflow, &buf);
        }
    }
    flush(&mut len, &mut overflow, &buf);
}

/// `text` without its Inform substitutions (`[if c_0 is open]`, `[end if]`).
fn strip_substitutions(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut depth = 0usize;
    for ch in text.chars() {
        match ch {
            '[' => depth += 1,
            ']' => {
                depth = depth.saturating_sub(1);
                out.push(' ');
            }
            _ if depth == 0 => out.push(ch),
            _ => {}
        }
    }
    out
}

impl Vocabulary {
    /// Id of padding.
    pub const PAD: u16 = 0;
    /// Id of an unknown word.
    pub const UNK: u16 = 1;

    /// The engine's message words and the numbers 0 to 100 (turn counts of the end text).
    pub fn new() -> Vocabulary {
        let mut v = Vocabulary {
            words: vec!["<pad>".into(), "<unk>".into()],
            index: HashMap::new(),
        };
        v.rebuild_index();
        // The base words are far below the 16-bit limit.
        let _ = v.add_text(MESSAGE_WORDS);
        for n in 0..=100 {
            let _ = v.add_word(&n.to_string());
        }
        v
    }

    fn rebuild_index(&mut self) {
        self.index = self
            .words
            .iter()
            .enumerate()
            .map(|(i, w)| (w.clone(), i as u16))
            .collect();
    }

    fn add_word(&mut self, word: &str) -> Result<u16, VocabularyError> {
        if let Some(&id) = self.index.get(word) {
            return Ok(id);
        }
        if self.words.len() >= usize::from(u16::MAX) {
            return Err(VocabularyError::Full(self.words.len()));
        }
        let id = self.words.len() as u16;
        self.words.push(word.to_string());
        self.index.insert(word.to_string(), id);
        Ok(id)
    }

    /// Adds every word of `text` (in order of first appearance, so ids are deterministic).
    pub fn add_text(&mut self, text: &str) -> Result<(), VocabularyError> {
        let mut result = Ok(());
        for_each_word(text, |w| {
            if let (Some(w), Ok(())) = (w, &result) {
                if let Err(e) = self.add_word(w) {
                    result = Err(e);
                }
            }
        });
        result
    }

    /// The base vocabulary plus every word a game's JSON (as `tw-make` writes it) can print: its
    /// entities' names, nouns, adjectives and descriptions (Inform substitutions left out), its
    /// objective, and for a cooking game (tw-cooking) the cooking messages' words.
    pub fn for_game_json(json: &str) -> Result<Vocabulary, VocabularyError> {
        let value: serde_json::Value =
            serde_json::from_str(json).map_err(|e| VocabularyError::File {
                path: "game JSON".into(),
                message: e.to_string(),
            })?;
        let mut v = Vocabulary::new();
        if let Some(infos) = value["infos"].as_array() {
            for info in infos {
                let info = &info[1];
                for key in ["name", "noun", "adj", "desc"] {
                    if let Some(text) = info[key].as_str() {
                        v.add_text(&strip_substitutions(text))?;
                    }
                }
            }
        }
        if let Some(text) = value["objective"].as_str() {
            v.add_text(text)?;
        }
        let cooking = value["KB"]["logic"]
            .as_str()
            .is_some_and(|l| l.contains("make/recipe/"));
        if cooking {
            v.add_text(COOKING_WORDS)?;
        }
        Ok(v)
    }

    /// Adds the words of `other` that this vocabulary lacks (ids of existing words are kept).
    pub fn merge(&mut self, other: &Vocabulary) -> Result<(), VocabularyError> {
        for w in &other.words[2..] {
            self.add_word(w)?;
        }
        Ok(())
    }

    /// Number of ids, padding and unknown included.
    pub fn len(&self) -> usize {
        self.words.len()
    }

    /// Whether only padding and unknown are there (never, for [`Vocabulary::new`]).
    pub fn is_empty(&self) -> bool {
        self.words.len() <= 2
    }

    /// The id of a word (lowercase), [`Vocabulary::UNK`] if it is not known.
    pub fn id(&self, word: &str) -> u16 {
        self.index.get(word).copied().unwrap_or(Self::UNK)
    }

    /// The word of an id.
    pub fn word(&self, id: u16) -> Option<&str> {
        self.words.get(usize::from(id)).map(String::as_str)
    }

    /// Tokenizes `text` into `out` (`u16` ids, or any wider integer): its first `out.len()`
    /// words' ids, then padding. Returns the number of words the text had (more than
    /// `out.len()` when it was cut). Allocates nothing.
    pub fn encode_into<T: From<u16>>(&self, text: &str, out: &mut [T]) -> usize {
        let mut n = 0usize;
        for_each_word(text, |w| {
            if n < out.len() {
                out[n] = T::from(w.map_or(Self::UNK, |w| self.id(w)));
            }
            n += 1;
        });
        for slot in out.iter_mut().skip(n) {
            *slot = T::from(Self::PAD);
        }
        n
    }

    /// Writes the vocabulary as JSON (atomically: a temporary file renamed into place).
    pub fn save(&self, path: &Path) -> Result<(), VocabularyError> {
        let err = |message: String| VocabularyError::File {
            path: path.display().to_string(),
            message,
        };
        let json = serde_json::to_string(&self.words).map_err(|e| err(e.to_string()))?;
        let tmp = path.with_extension("tmp");
        std::fs::write(&tmp, json).map_err(|e| err(e.to_string()))?;
        std::fs::rename(&tmp, path).map_err(|e| err(e.to_string()))
    }

    /// Reads a vocabulary written by [`Vocabulary::save`].
    pub fn load(path: &Path) -> Result<Vocabulary, VocabularyError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| VocabularyError::File {
            path: name.clone(),
            message: e.to_string(),
        })?;
        Vocabulary::parse(&text, &name)
    }

    /// Parses the JSON text [`Vocabulary::save`] writes (a list of words, `<pad>` and `<unk>`
    /// first).
    pub fn from_json_str(text: &str) -> Result<Vocabulary, VocabularyError> {
        Vocabulary::parse(text, "vocabulary JSON")
    }

    /// [`Vocabulary::from_json_str`], naming the file `path` in errors.
    fn parse(text: &str, path: &str) -> Result<Vocabulary, VocabularyError> {
        let err = |message: String| VocabularyError::File {
            path: path.to_string(),
            message,
        };
        let words: Vec<String> = serde_json::from_str(text)
            .map_err(|e| err(format!("not a vocabulary (a JSON list of words): {e}")))?;
        if words.len() < 2 || words[0] != "<pad>" || words[1] != "<unk>" {
            return Err(err("a vocabulary starts with \"<pad>\", \"<unk>\"".into()));
        }
        if words.len() > usize::from(u16::MAX) {
            return Err(VocabularyError::Full(words.len()));
        }
        let mut v = Vocabulary {
            words,
            index: HashMap::new(),
        };
        v.rebuild_index();
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_are_lowercased_split_and_padded() {
        let mut v = Vocabulary::new();
        v.add_text("the fly larva").unwrap();
        let mut out = [9u16; 8];
        let n = v.encode_into("You take the Fly larva from the locker.", &mut out);
        assert_eq!(n, 8);
        assert_eq!(out[0], v.id("you"));
        assert_eq!(out[3], v.id("fly"));
        assert_eq!(out[7], Vocabulary::UNK, "locker is unknown");
        let n = v.encode_into("That's already open.", &mut out);
        assert_eq!(n, 3);
        assert_eq!(out[0], v.id("that's"));
        assert_eq!(&out[3..], &[Vocabulary::PAD; 5]);
    }

    #[test]
    fn long_texts_are_cut_and_say_so() {
        let v = Vocabulary::new();
        let mut out = [0u16; 2];
        assert_eq!(v.encode_into("you can go north", &mut out), 4);
        assert_eq!(out, [v.id("you"), v.id("can")]);
        let art = "$".repeat(3) + &"x".repeat(40);
        assert_eq!(v.encode_into(&art, &mut out), 1);
        assert_eq!(out[0], Vocabulary::UNK);
    }

    #[test]
    fn merging_keeps_ids_and_saving_round_trips() {
        let mut a = Vocabulary::new();
        a.add_text("locker chest").unwrap();
        let mut b = Vocabulary::new();
        b.add_text("chest safe").unwrap();
        let locker = a.id("locker");
        a.merge(&b).unwrap();
        assert_eq!(a.id("locker"), locker);
        assert_ne!(a.id("safe"), Vocabulary::UNK);
        let dir = std::env::temp_dir().join(format!("agir-vocab-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("vocab.json");
        a.save(&path).unwrap();
        assert_eq!(Vocabulary::load(&path).unwrap(), a);
        std::fs::write(&path, "{}").unwrap();
        assert!(Vocabulary::load(&path)
            .unwrap_err()
            .to_string()
            .contains("not a vocabulary"));
        let _ = std::fs::remove_dir_all(dir);
    }
}
