//! What the synthetic speakers read: TIMIT's two dialect sentences (SA1, SA2), which hold the
//! game's 20 words, and pools of Harvard sentences (IEEE Recommended Practice for Speech
//! Quality Measurements, 1969; public domain) in place of TIMIT's SX and SI prompts.

/// TIMIT's SA1.
pub const SA1: &str = "She had your dark suit in greasy wash water all year.";
/// TIMIT's SA2.
pub const SA2: &str = "Don't ask me to carry an oily rag like that.";

/// The pool of the SX sentences (Harvard lists 1-4): each speaker reads 5 of them, as TIMIT's
/// speakers read 5 SX prompts.
pub const SX_POOL: [&str; 40] = [
    "The birch canoe slid on the smooth planks.",
    "Glue the sheet to the dark blue background.",
    "It's easy to tell the depth of a well.",
    "These days a chicken leg is a rare dish.",
    "Rice is often served in round bowls.",
    "The juice of lemons makes fine punch.",
    "The box was thrown beside the parked truck.",
    "The hogs were fed chopped corn and garbage.",
    "Four hours of steady work faced us.",
    "A large size in stockings is hard to sell.",
    "The boy was there when the sun rose.",
    "A rod is used to catch pink salmon.",
    "The source of the huge river is the clear spring.",
    "Kick the ball straight and follow through.",
    "Help the woman get back to her feet.",
    "A pot of tea helps to pass the evening.",
    "Smoky fires lack flame and heat.",
    "The soft cushion broke the man's fall.",
    "The salt breeze came across from the sea.",
    "The girl at the booth sold fifty bonds.",
    "The small pup gnawed a hole in the sock.",
    "The fish twisted and turned on the bent hook.",
    "Press the pants and sew a button on the vest.",
    "The swan dive was far short of perfect.",
    "The beauty of the view stunned the young boy.",
    "Two blue fish swam in the tank.",
    "Her purse was full of useless trash.",
    "The colt reared and threw the tall rider.",
    "It snowed, rained, and hailed the same morning.",
    "Read verse out loud for pleasure.",
    "Hoist the load to your left shoulder.",
    "Take the winding path to reach the lake.",
    "Note closely the size of the gas tank.",
    "Wipe the grease off his dirty face.",
    "Mend the coat before you go out.",
    "The wrist was badly strained and hung limp.",
    "The stray cat gave birth to kittens.",
    "The young girl gave no clear response.",
    "The meal was cooked before the bell rang.",
    "What joy there is in living.",
];

/// The pool of the SI sentences (Harvard lists 5-6): each speaker reads 3, as TIMIT's read 3
/// SI prompts.
pub const SI_POOL: [&str; 20] = [
    "A king ruled the state in the early days.",
    "The ship was torn apart on the sharp reef.",
    "Sickness kept him home the third week.",
    "The wide road shimmered in the hot sun.",
    "The lazy cow lay in the cool grass.",
    "Lift the square stone over the fence.",
    "The rope will bind the seven books at once.",
    "Hop over the fence and plunge in.",
    "The friendly gang left the drug store.",
    "Mesh wire keeps chicks inside.",
    "The frosty air passed through the coat.",
    "The crooked maze failed to fool the mouse.",
    "Adding fast leaves us short of time.",
    "This is a grand season for hikes on the road.",
    "The dune rose from the edge of the water.",
    "Those words were the cue for the actor to leave.",
    "A yacht slid around the point into the bay.",
    "The two met while playing on the sand.",
    "The ink stain dried on the finished page.",
    "The walled town was seized without a fight.",
];

/// The SX sentences each speaker reads.
pub const SX_PER_SPEAKER: usize = 5;
/// The SI sentences each speaker reads.
pub const SI_PER_SPEAKER: usize = 3;

/// A word's label as the `.WRD` file writes it: lower case, punctuation around it removed
/// (the apostrophe inside "don't" kept).
pub fn word_label(token: &str) -> String {
    token
        .trim_matches(|c: char| !c.is_alphanumeric() && c != '\'')
        .trim_matches('\'')
        .to_lowercase()
}

/// The words of `text` with their character ranges (whitespace-separated tokens).
pub fn tokens(text: &str) -> Vec<(std::ops::Range<usize>, String)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text
        .char_indices()
        .chain(std::iter::once((text.len(), ' ')))
    {
        match (c.is_whitespace(), start) {
            (false, None) => start = Some(i),
            (true, Some(s)) => {
                let label = word_label(&text[s..i]);
                if !label.is_empty() {
                    out.push((s..i, label));
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::corpus::{DROPPED_WORD, VOCABULARY};

    #[test]
    fn sa1_and_sa2_hold_the_twenty_words_and_the_article() {
        let words: Vec<String> = tokens(SA1)
            .into_iter()
            .chain(tokens(SA2))
            .map(|(_, w)| w)
            .filter(|w| w != DROPPED_WORD)
            .collect();
        assert_eq!(words, VOCABULARY.map(String::from).to_vec());
        assert_eq!(word_label("Don't"), "don't");
        assert_eq!(word_label("snowed,"), "snowed");
    }
}
