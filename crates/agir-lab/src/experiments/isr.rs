//! `agir repro isr`: interactive speaker recognition end to end (thesis 5.7-5.8). The corpus
//! (a TIMIT-layout directory, or the synthetic corpus generated into `OUT/corpus`), its
//! embeddings (cached in `OUT/embeddings`), then per seed: the guesser trained on random-word
//! games among the training speakers (20 % held out for early stopping), the enquirer trained
//! with PPO against it, and every method evaluated on games among the test speakers:
//! `random`, `heuristic` (3 of the 10 best words), `fixed_best` (the 3 best words) and `rl`
//! (the enquirer, greedy, no repeats), with the Jaccard diversity of the words each asks.
//! Figures: `fig-5.4.png` (the guesser against the number of words and of guests; the
//! enquirer against the heuristic for T = 1..4) and `fig-5.5.png` (the enquirer's training
//! curve with the baselines).
//!
//! Each seed's result is written to `OUT/seeds/<seed>.json` when it finishes; the same command
//! run again (after a stop, or with more `--seeds`) reuses the finished seeds of the same
//! embeddings and scale and runs only the others.

use std::path::PathBuf;

use agir_learn::isr::baselines::{
    best_words, jaccard_diversity, policy_accuracy, word_scores, WordPolicy,
};
use agir_learn::isr::enquirer::play_greedy;
use agir_learn::isr::guesser::accuracy;
use agir_learn::isr::{
    train_enquirer, train_guesser, EnquirerConfig, EnquirerTraining, GameSampler, GuesserConfig,
    GuesserTraining, Speakers,
};
use agir_speech::{EmbeddedCorpus, EncoderConfig, Split};
use rand::SeedableRng;
use rayon::prelude::*;

use crate::error::LabError;
use crate::plot::{self, Colour, Panel, Series};
use crate::summary::{mean_std, Summary};

/// The budgets of a scale.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IsrScale {
    /// Minutes: a small synthetic corpus (80 speakers), LDA to 32, short trainings.
    Smoke,
    /// The thesis' budgets: 630 speakers, LDA to 128, 80,000 enquirer games, 20,000 test games.
    Paper,
}

impl IsrScale {
    /// The scale's name.
    pub fn name(self) -> &'static str {
        match self {
            IsrScale::Smoke => "smoke",
            IsrScale::Paper => "paper",
        }
    }

    fn speakers(self) -> Option<usize> {
        match self {
            IsrScale::Smoke => Some(80),
            IsrScale::Paper => None,
        }
    }

    /// `encoder` at the scale's LDA dimension (smoke: 32, for 64 training speakers).
    fn encoder(self, encoder: &EncoderConfig) -> EncoderConfig {
        match self {
            IsrScale::Smoke => encoder.clone().with_dim(32),
            IsrScale::Paper => encoder.clone(),
        }
    }

    fn guesser(self, seed: u64) -> GuesserTraining {
        match self {
            IsrScale::Smoke => GuesserTraining {
                batch: 256,
                max_steps: 400,
                eval_games: 1000,
                seed,
                ..GuesserTraining::default()
            },
            IsrScale::Paper => GuesserTraining {
                seed,
                ..GuesserTraining::default()
            },
        }
    }

    fn enquirer(self, words: usize, seed: u64) -> EnquirerTraining {
        let base = EnquirerTraining {
            games: GameSampler { guests: 5, words },
            games_per_update: 1023 / words,
            seed,
            ..EnquirerTraining::default()
        };
        match self {
            IsrScale::Smoke => EnquirerTraining {
                total_games: 6000,
                ..base
            },
            IsrScale::Paper => base,
        }
    }

    fn test_games(self) -> usize {
        match self {
            IsrScale::Smoke => 2000,
            IsrScale::Paper => 20_000,
        }
    }
}

/// The experiment, as asked on the command line.
#[derive(Clone, Debug)]
pub struct Isr {
    /// A TIMIT-layout corpus; `None`: the synthetic corpus, generated into `OUT/corpus`.
    pub corpus: Option<PathBuf>,
    /// The scale.
    pub scale: IsrScale,
    /// The speaker encoder (its LDA dimension is the scale's).
    pub encoder: EncoderConfig,
    /// Seeds `0..seeds`.
    pub seeds: u64,
    /// The output directory.
    pub out: PathBuf,
    /// The command line, for the summary.
    pub command: String,
}

/// A finished seed, as `OUT/seeds/<seed>.json` holds it.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct SeedFile {
    /// The embeddings' cache key (the corpus' files and the encoder's settings).
    embeddings: String,
    /// The scale's name.
    scale: String,
    seed: u64,
    result: SeedResult,
}

/// The game's view of the speakers `ids` of an embedded corpus.
pub fn speakers_of(e: &EmbeddedCorpus, ids: &[usize]) -> Speakers {
    let mut s = Speakers {
        dim: e.dim,
        vocabulary: agir_speech::VOCABULARY.len(),
        voice_prints: Vec::new(),
        words: Vec::new(),
    };
    for &i in ids {
        s.voice_prints.extend_from_slice(&e.speakers[i].voice_print);
        for w in &e.speakers[i].words {
            s.words.extend_from_slice(w);
        }
    }
    s
}

/// What one seed measured.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SeedResult {
    /// Test accuracy of `random`, `heuristic`, `fixed_best`, `rl` at T = 3, 5 guests.
    pub accuracy: [f64; 4],
    /// Jaccard diversity of the same four.
    pub jaccard: [f64; 4],
    /// Guesser with random words, 5 guests, T = 1..=20.
    pub by_words: Vec<f64>,
    /// Guesser with random words, T = 3, guests 2..=max.
    pub by_guests: Vec<(usize, f64)>,
    /// (T, enquirer, heuristic) for T = 1..=4.
    pub by_turns: Vec<(usize, f64, f64)>,
    /// The T = 3 enquirer's training curve: (games, mean reward).
    pub curve: Vec<(usize, f64)>,
}

/// The method keys of the summary, in order.
pub const METHODS: [&str; 4] = ["random", "heuristic", "fixed_best", "rl"];

/// Indices into `EmbeddedCorpus::speakers`: training, validation and test speakers.
pub type SpeakerSplit = (Vec<usize>, Vec<usize>, Vec<usize>);

/// ISR's speakers: the TRAIN speakers shuffled by `rng` with 20 % held out for validation, and
/// the TEST speakers.
pub fn split_speakers(
    embedded: &EmbeddedCorpus,
    rng: &mut impl rand::Rng,
) -> Result<SpeakerSplit, LabError> {
    let ids = |split| -> Vec<usize> {
        (0..embedded.speakers.len())
            .filter(|&i| embedded.speakers[i].split == split)
            .collect()
    };
    let mut train = ids(Split::Train);
    let test = ids(Split::Test);
    rand::seq::SliceRandom::shuffle(train.as_mut_slice(), rng);
    let held = (train.len() / 5).max(5);
    if train.len() < held + 5 || test.len() < 5 {
        return Err(LabError::Config(format!(
            "ISR needs at least 10 training and 5 test speakers, the corpus has {} and {}",
            train.len(),
            test.len()
        )));
    }
    let validation = train.split_off(train.len() - held);
    Ok((train, validation, test))
}

/// The guesser's accuracy with random words at the calibration cells, (guests, words).
pub const CALIBRATION_CELLS: [(usize, usize); 4] = [(5, 1), (5, 3), (5, 20), (50, 3)];

/// A trained guesser's calibration of a corpus.
#[derive(Clone, Debug)]
pub struct GuesserCalibration {
    /// Training and validation speakers.
    pub speakers: (usize, usize),
    /// Best validation accuracy and its step.
    pub best: (f64, usize),
    /// (guests, words, test accuracy) for the [`CALIBRATION_CELLS`] the test speakers allow.
    pub cells: Vec<(usize, usize, f64)>,
}

/// Trains the guesser at the thesis' budgets on `embedded`'s training speakers and scores
/// random-word games among its test speakers (`agir speech score --guesser`).
pub fn guesser_calibration(
    embedded: &EmbeddedCorpus,
    games: usize,
    seed: u64,
) -> Result<GuesserCalibration, LabError> {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let (train, validation, test) = split_speakers(embedded, &mut rng)?;
    let trained = train_guesser(
        &GuesserConfig::thesis(embedded.dim),
        &speakers_of(embedded, &train),
        &speakers_of(embedded, &validation),
        &IsrScale::Paper.guesser(seed),
    )?;
    let test_s = speakers_of(embedded, &test);
    let cells = CALIBRATION_CELLS
        .iter()
        .filter(|(guests, _)| *guests <= test.len())
        .map(|&(guests, words)| {
            let sampler = GameSampler { guests, words };
            let a = policy_accuracy(
                &trained.guesser,
                &test_s,
                sampler,
                &WordPolicy::Random,
                games,
                &mut rng,
            );
            (guests, words, a)
        })
        .collect();
    Ok(GuesserCalibration {
        speakers: (train.len(), validation.len()),
        best: (
            trained.curve.iter().map(|c| c.1).fold(0.0, f64::max),
            trained.best_step,
        ),
        cells,
    })
}

/// Trains and evaluates one seed on `embedded`; `scale` sets the budgets. The guesser trains
/// on the training speakers (early-stopped on the validation ones); the heuristic's word values
/// use the validation speakers, which the guesser has not trained on; the enquirer trains on
/// both (on the guesser's own training speakers alone its reward is nearly always 1; on the
/// validation speakers alone, 11 at smoke scale, it overfits them: docs/isr.md); everything is
/// measured on the test speakers.
pub fn run_seed(
    embedded: &EmbeddedCorpus,
    scale: IsrScale,
    seed: u64,
) -> Result<SeedResult, LabError> {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ 0x0069_7372);
    let (train, validation, test) = split_speakers(embedded, &mut rng)?;
    let (train_s, val_s, test_s) = (
        speakers_of(embedded, &train),
        speakers_of(embedded, &validation),
        speakers_of(embedded, &test),
    );
    let all_train: Vec<usize> = train.iter().chain(&validation).copied().collect();
    let enquirer_s = speakers_of(embedded, &all_train);
    let guesser = train_guesser(
        &GuesserConfig::thesis(embedded.dim),
        &train_s,
        &val_s,
        &scale.guesser(seed),
    )?;
    eprintln!(
        "[isr] seed {seed}: guesser trained, best validation accuracy {:.3} at step {}",
        guesser.curve.iter().map(|c| c.1).fold(0.0, f64::max),
        guesser.best_step
    );
    let guesser = guesser.guesser;
    let games = scale.test_games();
    let three = GameSampler {
        guests: 5,
        words: 3,
    };
    // The heuristic's word values, on validation speakers (as the community code does).
    let scores = word_scores(&guesser, &val_s, three, games * 5, &mut rng);
    let heuristic = WordPolicy::AmongBest(best_words(&scores, 10));
    let fixed = WordPolicy::Fixed(best_words(&scores, 3));
    let enquirer_cfg = EnquirerConfig::thesis(embedded.dim);
    let mut out = SeedResult::default();
    // The four enquirers are independent (each its own seeded parameters and stream): trained
    // side by side on the machine's cores, then evaluated in order, so the result does not
    // depend on the number of threads.
    let enquirers: Vec<_> = (1..=4usize)
        .into_par_iter()
        .map(|turns| {
            let t = scale.enquirer(turns, seed);
            let trained = train_enquirer(&enquirer_cfg, &guesser, &enquirer_s, &t)?;
            eprintln!(
                "[isr] seed {seed}: enquirer for T = {turns} trained on {} games, last rollout reward {:.3}",
                t.total_games,
                trained.curve.last().map_or(0.0, |c| c.1)
            );
            Ok(trained)
        })
        .collect::<Result<_, agir_learn::TrainError>>()?;
    for (trained, turns) in enquirers.into_iter().zip(1..=4) {
        let sampler = GameSampler {
            guests: 5,
            words: turns,
        };
        let rl_games = play_greedy(&trained.policy, &test_s, sampler, games, &mut rng);
        let rl = accuracy(&guesser, &test_s, &rl_games);
        let heur = WordPolicy::AmongBest(best_words(&scores, 10.max(turns)));
        let h = policy_accuracy(&guesser, &test_s, sampler, &heur, games, &mut rng);
        out.by_turns.push((turns, rl, h));
        if turns == 3 {
            out.curve = trained.curve.clone();
            out.accuracy[3] = rl;
            // One game per test speaker for the diversity (thesis 5.8).
            let per_speaker = play_greedy(&trained.policy, &test_s, sampler, test.len(), &mut rng);
            out.jaccard[3] = jaccard_diversity(
                &per_speaker
                    .iter()
                    .map(|g| g.words.clone())
                    .collect::<Vec<_>>(),
            );
        }
    }
    for (m, policy) in [(0, WordPolicy::Random), (1, heuristic), (2, fixed)] {
        out.accuracy[m] = policy_accuracy(&guesser, &test_s, three, &policy, games, &mut rng);
        let asked: Vec<Vec<usize>> = (0..test.len())
            .map(|_| policy.choose(&mut rng, 3, test_s.vocabulary))
            .collect();
        out.jaccard[m] = jaccard_diversity(&asked);
    }
    for words in 1..=test_s.vocabulary {
        let sampler = GameSampler { guests: 5, words };
        out.by_words.push(policy_accuracy(
            &guesser,
            &test_s,
            sampler,
            &WordPolicy::Random,
            games,
            &mut rng,
        ));
    }
    for guests in [2, 5, 10, 20, 30, 40, 50] {
        if guests > test.len() {
            break;
        }
        let sampler = GameSampler { guests, words: 3 };
        out.by_guests.push((
            guests,
            policy_accuracy(
                &guesser,
                &test_s,
                sampler,
                &WordPolicy::Random,
                games,
                &mut rng,
            ),
        ));
    }
    Ok(out)
}

impl Isr {
    /// Checks the options.
    pub fn validate(&self) -> Result<(), LabError> {
        super::seeds(self.seeds)?;
        if let Some(c) = &self.corpus {
            if !c.is_dir() {
                return Err(LabError::Config(format!(
                    "--corpus {}: no such directory (a TIMIT-layout corpus, or leave --corpus \
                     out to generate the synthetic one)",
                    c.display()
                )));
            }
        }
        Ok(())
    }

    /// The corpus directory, generated first when none was given and none is there yet.
    fn corpus_dir(&self) -> Result<PathBuf, LabError> {
        if let Some(c) = &self.corpus {
            return Ok(c.clone());
        }
        let dir = self.out.join("corpus");
        if !dir.join(agir_speech::synth::MANIFEST).exists() {
            let _ = std::fs::remove_dir_all(&dir);
            let spec = agir_speech::synth::CorpusSpec {
                speakers: self.scale.speakers(),
                ..agir_speech::synth::CorpusSpec::default()
            };
            eprintln!(
                "[isr] generating the synthetic corpus into {}",
                dir.display()
            );
            let start = std::time::Instant::now();
            let mut last = start;
            let progress = |done: usize, total: usize| {
                if last.elapsed().as_secs_f64() > 10.0 || done == total {
                    last = std::time::Instant::now();
                    eprintln!(
                        "[isr] corpus: speakers {done}/{total} | elapsed {:.0}s",
                        start.elapsed().as_secs_f64()
                    );
                }
            };
            agir_speech::synth::generate_corpus(&dir, &spec, progress).map_err(|e| {
                LabError::Run(format!(
                    "{e} (give --corpus DIR to use an existing TIMIT-layout corpus instead)"
                ))
            })?;
        }
        Ok(dir)
    }

    /// Runs the experiment; returns the lines to print.
    pub fn run(&self) -> Result<Vec<String>, LabError> {
        self.validate()?;
        std::fs::create_dir_all(&self.out).map_err(|e| LabError::io(&self.out, e))?;
        let _lock = crate::run_dir::DirLock::acquire(&self.out)?;
        let corpus_dir = self.corpus_dir()?;
        let corpus =
            agir_speech::Corpus::open(&corpus_dir).map_err(|e| LabError::Run(e.to_string()))?;
        eprintln!(
            "[isr] embedding {} speakers with {} (cached in {} after the first time)",
            corpus.speakers.len(),
            self.encoder.name(),
            self.out.join("embeddings").display()
        );
        let (embedded, cached) = agir_speech::embed_corpus_cached(
            &corpus,
            &self.scale.encoder(&self.encoder),
            &self.out.join("embeddings"),
        )
        .map_err(|e| LabError::Run(e.to_string()))?;
        eprintln!(
            "[isr] {} speakers embedded ({})",
            embedded.speakers.len(),
            if cached { "cached" } else { "computed" }
        );
        let key = agir_speech::cache_key(&corpus, &self.scale.encoder(&self.encoder))
            .map_err(|e| LabError::Run(e.to_string()))?;
        let seeds = super::seeds(self.seeds)?;
        let mut results = Vec::new();
        for &seed in &seeds {
            let r = match self.finished_seed(seed, &key)? {
                Some(r) => {
                    eprintln!("[isr] seed {seed}: finished before, reused");
                    r
                }
                None => {
                    let r = run_seed(&embedded, self.scale, seed)?;
                    self.save_seed(seed, &key, &r)?;
                    r
                }
            };
            eprintln!(
                "[isr] seed {seed}: random {:.3}, heuristic {:.3}, fixed best {:.3}, rl {:.3}",
                r.accuracy[0], r.accuracy[1], r.accuracy[2], r.accuracy[3]
            );
            results.push(r);
        }
        self.report(&seeds, &results)
    }

    fn seed_path(&self, seed: u64) -> PathBuf {
        self.out.join("seeds").join(format!("{seed}.json"))
    }

    /// The result of `seed` if an earlier run of this experiment finished it; an error if the
    /// file holds another experiment's seed (other embeddings or scale) or cannot be read.
    fn finished_seed(&self, seed: u64, key: &str) -> Result<Option<SeedResult>, LabError> {
        let path = self.seed_path(seed);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(LabError::io(&path, e)),
        };
        let file: SeedFile = serde_json::from_str(&text).map_err(|e| {
            LabError::RunDir(format!(
                "{}: not a finished ISR seed ({e}); delete it to run the seed again",
                path.display()
            ))
        })?;
        if file.embeddings != key || file.scale != self.scale.name() || file.seed != seed {
            return Err(LabError::RunDir(format!(
                "{} holds seed {} of another ISR experiment (embeddings {}, scale {}; this one: \
                 {key}, {}): give another --out, or delete the directory's seeds/ to start over",
                self.out.display(),
                file.seed,
                file.embeddings,
                file.scale,
                self.scale.name()
            )));
        }
        Ok(Some(file.result))
    }

    fn save_seed(&self, seed: u64, key: &str, result: &SeedResult) -> Result<(), LabError> {
        let path = self.seed_path(seed);
        let dir = self.out.join("seeds");
        std::fs::create_dir_all(&dir).map_err(|e| LabError::io(&dir, e))?;
        let file = SeedFile {
            embeddings: key.to_string(),
            scale: self.scale.name().to_string(),
            seed,
            result: result.clone(),
        };
        let value = serde_json::to_value(&file).map_err(|e| LabError::Run(e.to_string()))?;
        crate::run_dir::write_json(&path, &value)
    }

    fn report(&self, seeds: &[u64], results: &[SeedResult]) -> Result<Vec<String>, LabError> {
        let mut summary = Summary::new(
            "isr",
            self.scale.name(),
            seeds.to_vec(),
            0,
            self.command.clone(),
        );
        for (m, method) in METHODS.iter().enumerate() {
            let acc: Vec<f64> = results.iter().map(|r| r.accuracy[m]).collect();
            let jac: Vec<f64> = results.iter().map(|r| r.jaccard[m]).collect();
            summary.insert_per_seed(method, "accuracy", &acc)?;
            summary.insert_per_seed(method, "jaccard", &jac)?;
        }
        let path = summary.write(self.out.join("summary.json"))?;
        let mean_of = |f: &dyn Fn(&SeedResult) -> Vec<f64>| -> (Vec<f64>, Vec<f64>) {
            let per: Vec<Vec<f64>> = results.iter().map(f).collect();
            (0..per[0].len())
                .map(|i| mean_std(&per.iter().map(|p| p[i]).collect::<Vec<_>>()))
                .unzip()
        };
        let words_x: Vec<f64> = (1..=results[0].by_words.len()).map(|w| w as f64).collect();
        let (m, s) = mean_of(&|r| r.by_words.clone());
        let by_words = Panel::curves(
            "guesser, random words, 5 guests",
            "words",
            "accuracy",
            vec![Series::new("guesser", words_x, m, s, Colour::palette(0))],
        )
        .with_y_range(0.0, 1.0);
        let guests_x: Vec<f64> = results[0].by_guests.iter().map(|g| g.0 as f64).collect();
        let (m, s) = mean_of(&|r| r.by_guests.iter().map(|g| g.1).collect());
        let by_guests = Panel::curves(
            "guesser, 3 random words",
            "guests",
            "accuracy",
            vec![Series::new("guesser", guests_x, m, s, Colour::palette(0))],
        )
        .with_y_range(0.0, 1.0);
        let turns_x: Vec<f64> = results[0].by_turns.iter().map(|t| t.0 as f64).collect();
        let (rl_m, rl_s) = mean_of(&|r| r.by_turns.iter().map(|t| t.1).collect());
        let (h_m, h_s) = mean_of(&|r| r.by_turns.iter().map(|t| t.2).collect());
        let by_turns = Panel::curves(
            "enquirer against the heuristic, 5 guests",
            "words asked (T)",
            "accuracy",
            vec![
                Series::new(
                    "enquirer (rl)",
                    turns_x.clone(),
                    rl_m,
                    rl_s,
                    Colour::palette(0),
                ),
                Series::new("heuristic", turns_x, h_m, h_s, Colour::palette(1)),
            ],
        )
        .with_y_range(0.0, 1.0);
        let fig54 = self.out.join("fig-5.4.png");
        plot::panels(&fig54, &[by_words, by_guests, by_turns])?;
        let curve_x: Vec<f64> = results[0].curve.iter().map(|c| c.0 as f64).collect();
        let (c_m, c_s) = mean_of(&|r| r.curve.iter().map(|c| c.1).collect());
        let mut series = vec![Series::new(
            "enquirer (training games)",
            curve_x.clone(),
            c_m,
            c_s,
            Colour::palette(0),
        )];
        for (m, label) in [(0, "random"), (1, "heuristic"), (2, "fixed best")] {
            let (v, _) = mean_std(&results.iter().map(|r| r.accuracy[m]).collect::<Vec<_>>());
            series.push(Series::line(
                format!("{label} (test)"),
                vec![curve_x[0], curve_x[curve_x.len() - 1]],
                vec![v, v],
                Colour::palette(m + 1),
            ));
        }
        let fig55 = self.out.join("fig-5.5.png");
        plot::panels(
            &fig55,
            &[Panel::curves(
                "enquirer training (T = 3, 5 guests)",
                "games",
                "reward",
                series,
            )
            .with_y_range(0.0, 1.0)],
        )?;
        let mut lines = vec![format!(
            "wrote {}, {} and {}",
            path.display(),
            fig54.display(),
            fig55.display()
        )];
        for (m, method) in METHODS.iter().enumerate() {
            let (a, sd) = mean_std(&results.iter().map(|r| r.accuracy[m]).collect::<Vec<_>>());
            let (j, _) = mean_std(&results.iter().map(|r| r.jaccard[m]).collect::<Vec<_>>());
            lines.push(format!(
                "{method:>10}: accuracy {a:.3} ± {sd:.3}, jaccard {j:.2}"
            ));
        }
        Ok(lines)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn experiment(name: &str) -> Isr {
        let out =
            std::env::temp_dir().join(format!("agir-isr-seeds-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        Isr {
            corpus: None,
            scale: IsrScale::Smoke,
            encoder: EncoderConfig::default(),
            seeds: 2,
            out,
            command: String::new(),
        }
    }

    fn result() -> SeedResult {
        SeedResult {
            accuracy: [0.1, 0.2, 0.3, 1.0 / 3.0],
            jaccard: [0.5, 0.25, 1.0, 0.7],
            by_words: vec![0.4, 0.6],
            by_guests: vec![(2, 0.9), (5, 0.7)],
            by_turns: vec![(1, 0.5, 0.45)],
            curve: vec![(341, 0.6), (682, 0.65)],
        }
    }

    #[test]
    fn a_finished_seed_is_reused_exactly_and_only_by_the_same_experiment() {
        let isr = experiment("reuse");
        assert_eq!(isr.finished_seed(0, "mfcc-lda-1").unwrap(), None);
        isr.save_seed(0, "mfcc-lda-1", &result()).unwrap();
        assert_eq!(isr.finished_seed(0, "mfcc-lda-1").unwrap(), Some(result()));
        assert_eq!(isr.finished_seed(1, "mfcc-lda-1").unwrap(), None);
        // Other embeddings (another corpus or encoder) or another scale: refused, not mixed in.
        let err = isr.finished_seed(0, "ge2e-2").unwrap_err().to_string();
        assert!(
            err.contains("another ISR experiment") && err.contains("--out"),
            "{err}"
        );
        let paper = Isr {
            scale: IsrScale::Paper,
            ..isr.clone()
        };
        let err = paper
            .finished_seed(0, "mfcc-lda-1")
            .unwrap_err()
            .to_string();
        assert!(err.contains("scale smoke"), "{err}");
        // A damaged file says how to recover.
        std::fs::write(isr.seed_path(0), "{\"embeddings\": ").unwrap();
        let err = isr.finished_seed(0, "mfcc-lda-1").unwrap_err().to_string();
        assert!(err.contains("0.json") && err.contains("delete it"), "{err}");
        std::fs::remove_dir_all(&isr.out).unwrap();
    }
}
