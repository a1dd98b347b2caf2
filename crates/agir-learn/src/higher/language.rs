//! The language metrics of HIGhER's instruction generator (thesis 4.6.5-4.6.6), as pure
//! functions over words. Each takes the generated sentence and what it should describe; the
//! beginning clause (`go fetch a`, ...) is ignored, as in the thesis: only the words after the
//! first `a` count.
//!
//! - [`attribute_fidelity`]: how many of the target's four attributes (colour, shade, size,
//!   type) the sentence names ("fetch a large key" for a large dark blue key: 2).
//! - [`irrelevant_words`]: attribute words that do not describe the target (language
//!   precision: falls as the generator learns).
//! - [`repeated_attributes`]: attribute words said more than once (the early stutter
//!   "grey giant neutral giant neutral grey": 3).
//! - [`ngram_score`]: the share of the ground truth's n-grams found in the sentence (BLEU-like,
//!   for growing n), with its two bounds: [`randomized_truth`] (the same attributes in a new
//!   order after a new clause: the best a sentence can do against a truth whose order is random)
//!   and random attributes (the caller draws them).

/// The words after the clause: everything after the first `a` (the whole sentence if it has
/// none).
pub fn description<'a>(sentence: &[&'a str]) -> Vec<&'a str> {
    match sentence.iter().position(|w| *w == "a") {
        Some(i) => sentence[i + 1..].to_vec(),
        None => sentence.to_vec(),
    }
}

/// The number of the target's attribute words (`target`: colour, shade, size and type, each a
/// word) that the sentence's description contains.
pub fn attribute_fidelity(sentence: &[&str], target: &[&str]) -> usize {
    let d = description(sentence);
    target.iter().filter(|t| d.contains(t)).count()
}

/// The description's attribute words (those in `vocabulary`, every colour, shade, size and
/// type word) that are not among the target's.
pub fn irrelevant_words(sentence: &[&str], target: &[&str], vocabulary: &[&str]) -> usize {
    description(sentence)
        .iter()
        .filter(|w| vocabulary.contains(w) && !target.contains(w))
        .count()
}

/// Attribute words said more than once in the description: each repetition beyond the first
/// counts once.
pub fn repeated_attributes(sentence: &[&str], vocabulary: &[&str]) -> usize {
    let d = description(sentence);
    let mut repeats = 0;
    for (i, w) in d.iter().enumerate() {
        if vocabulary.contains(w) && d[..i].contains(w) {
            repeats += 1;
        }
    }
    repeats
}

/// The share of the truth's `n`-grams (over whole sentences, clause included, as the thesis'
/// Fig. 4.7 compares full sentences) that occur in the generated sentence, each matched at most
/// as often as it occurs there (BLEU's clipped counts, recall-oriented). `None` when the truth
/// has no `n`-gram or `n` is 0.
pub fn ngram_score(sentence: &[&str], truth: &[&str], n: usize) -> Option<f64> {
    if n == 0 || truth.len() < n {
        return None;
    }
    let grams = |s: &[&str]| -> Vec<Vec<String>> {
        s.windows(n)
            .map(|w| w.iter().map(|x| x.to_string()).collect())
            .collect()
    };
    let mut available = grams(sentence);
    let wanted = grams(truth);
    let mut hits = 0;
    for g in &wanted {
        if let Some(i) = available.iter().position(|a| a == g) {
            available.swap_remove(i);
            hits += 1;
        }
    }
    Some(hits as f64 / wanted.len() as f64)
}

/// The upper bound of [`ngram_score`]: the truth's description words permuted by `order` (an
/// index permutation of the adjectives before the noun; the noun stays last) after the clause
/// `clause` (its words, `a` included).
pub fn randomized_truth<'a>(
    truth: &[&'a str],
    clause: &[&'a str],
    order: &[usize],
) -> Vec<&'a str> {
    let d = description(truth);
    let (adjectives, noun) = match d.split_last() {
        Some((noun, adjectives)) => (adjectives, Some(*noun)),
        None => (&d[..], None),
    };
    let mut out = clause.to_vec();
    out.extend(order.iter().filter_map(|&i| adjectives.get(i).copied()));
    out.extend(noun);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const VOCAB: [&str; 18] = [
        "red",
        "green",
        "blue",
        "purple",
        "yellow",
        "grey",
        "very_light",
        "light",
        "neutral",
        "dark",
        "very_dark",
        "tiny",
        "small",
        "medium",
        "large",
        "giant",
        "key",
        "ball",
    ];

    fn words(s: &str) -> Vec<&str> {
        s.split(' ').collect()
    }

    #[test]
    fn the_thesis_examples() {
        // "Fetch me a large key" for a large dark blue key: 2 attributes.
        let target = ["blue", "dark", "large", "key"];
        assert_eq!(
            attribute_fidelity(&words("fetch me a large key"), &target),
            2
        );
        // Table 4.2 after 200 samples: the stutter repeats three attribute words.
        let stutter = words("go get a grey giant neutral giant neutral grey");
        assert_eq!(repeated_attributes(&stutter, &VOCAB), 3);
        let target = ["grey", "dark", "giant", "ball"];
        assert_eq!(attribute_fidelity(&stutter, &target), 2);
        // neutral, twice, describes nothing of a dark grey giant ball.
        assert_eq!(irrelevant_words(&stutter, &target, &VOCAB), 2);
        // After 10,000 samples: every attribute, nothing irrelevant, no repetition.
        let good = words("go fetch a grey dark giant ball");
        assert_eq!(attribute_fidelity(&good, &target), 4);
        assert_eq!(irrelevant_words(&good, &target, &VOCAB), 0);
        assert_eq!(repeated_attributes(&good, &VOCAB), 0);
    }

    #[test]
    fn the_clause_is_not_the_description() {
        // "get" is no attribute and the clause's words never count.
        assert_eq!(
            description(&words("you must fetch a small key")),
            ["small", "key"]
        );
        assert_eq!(
            attribute_fidelity(&words("get a"), &["red", "dark", "tiny", "ball"]),
            0
        );
    }

    #[test]
    fn ngram_scores_count_clipped_matches_of_the_truth() {
        let truth = words("go fetch a dark grey giant ball");
        assert_eq!(ngram_score(&truth, &truth, 2), Some(1.0));
        let other = words("get a grey dark giant ball");
        // Unigrams: a, dark, grey, giant, ball of 7 truth words.
        assert!((ngram_score(&other, &truth, 1).unwrap() - 5.0 / 7.0).abs() < 1e-12);
        // Bigrams of the truth: go-fetch, fetch-a, a-dark, dark-grey, grey-giant, giant-ball;
        // the other sentence has grey-giant? no (dark-giant), giant-ball yes: 1 of 6.
        assert!((ngram_score(&other, &truth, 2).unwrap() - 1.0 / 6.0).abs() < 1e-12);
        // A repeated word matches once per occurrence in the sentence.
        assert_eq!(ngram_score(&words("a a"), &words("a a a b"), 1), Some(0.5));
        assert_eq!(ngram_score(&other, &truth, 8), None);
        assert_eq!(ngram_score(&other, &truth, 0), None);
    }

    #[test]
    fn the_randomized_truth_keeps_the_attributes_and_the_noun_last() {
        let truth = words("go fetch a dark grey giant ball");
        let r = randomized_truth(&truth, &words("get a"), &[2, 0, 1]);
        assert_eq!(r, words("get a giant dark grey ball"));
        let target = ["grey", "dark", "giant", "ball"];
        assert_eq!(attribute_fidelity(&r, &target), 4);
        // It cannot reach 1 against a truth in another order.
        assert!(ngram_score(&r, &truth, 2).unwrap() < 1.0);
    }
}
