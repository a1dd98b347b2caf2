//! `agir repro EXPERIMENT`: runs one of `agir_lab`'s experiments and prints its report.

use std::process::ExitCode;

use agir_lab::experiments::{self, dowham::Dowham, dqn_f::DqnF};
use anyhow::Result;

/// An experiment with the number of runs trained at once.
pub enum Request {
    /// DQN vs DQN-F.
    DqnF(DqnF, usize),
    /// HIGhER's relabelling methods on FetchAttr.
    Higher(agir_lab::experiments::higher::Higher, usize),
    /// HIGhER's generator offline.
    HigherGenerator(agir_lab::experiments::higher_generator::HigherGenerator),
    /// ISR; `scale` and `encoder` are checked here.
    Isr {
        /// The experiment (its scale filled in from `scale`).
        exp: agir_lab::experiments::isr::Isr,
        /// `--scale`.
        scale: String,
        /// `--encoder`.
        encoder: String,
    },
    /// DoWhaM against its baselines; `methods` is the `--methods` list, checked here.
    Dowham {
        /// The experiment (its methods filled in from `methods`).
        exp: Dowham,
        /// `--methods`.
        methods: String,
        /// `--jobs`.
        jobs: usize,
        /// `--status`: report progress instead of training.
        status: bool,
        /// `--archive DIR`: copy the finished runs' records there instead of training.
        archive: Option<std::path::PathBuf>,
    },
}

/// Runs the experiment and prints its report.
pub fn run(req: Request) -> Result<ExitCode> {
    let lines = match req {
        Request::DqnF(exp, jobs) => experiments::run(&exp, jobs)?,
        Request::HigherGenerator(exp) => exp.run()?,
        Request::Isr {
            mut exp,
            scale,
            encoder,
        } => {
            use agir_lab::experiments::isr::IsrScale;
            exp.scale = match scale.as_str() {
                "smoke" => IsrScale::Smoke,
                "paper" => IsrScale::Paper,
                other => anyhow::bail!("--scale {other:?}: the scales of isr are smoke and paper"),
            };
            exp.encoder = crate::commands::speech::encoder_of(&encoder)?;
            exp.run()?
        }
        Request::Higher(exp, jobs) => experiments::run(&exp, jobs)?,
        Request::Dowham {
            mut exp,
            methods,
            jobs,
            status,
            archive,
        } => {
            exp.methods = experiments::dowham::parse_methods(&methods)?;
            if let Some(dest) = archive {
                exp.archive(&dest)?
            } else if status {
                exp.status()?
            } else {
                experiments::run(&exp, jobs)?
            }
        }
    };
    for l in lines {
        println!("{l}");
    }
    Ok(ExitCode::SUCCESS)
}
