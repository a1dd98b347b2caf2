//! `agir play text GAME.json`: a text game in the terminal, for a human.

use std::io::{BufRead, Write};
use std::path::Path;
use std::process::ExitCode;
use std::sync::Arc;

use agir_text::{Game, Session};
use anyhow::{Context, Result};

const HELP: &str = "Type commands as in TextWorld (`go north`, `open chest`, `take key from \
box`); `save`, `restore`, `undo`, `restart` and `quit` do what they say. `:admissible` lists \
the admissible commands, `:walkthrough` shows the solution, `:quit` (or end of input) leaves.";

/// Plays `path` on standard input and output.
pub fn run(path: &Path) -> Result<ExitCode> {
    let game = Game::load(path)
        .map_err(|e| anyhow::anyhow!("{e}"))
        .with_context(|| format!("cannot play {}", path.display()))?;
    let game = Arc::new(game);
    let mut play = Session::new(game.clone());
    let stdin = std::io::stdin();
    let mut out = std::io::stdout();
    writeln!(out, "{}\n\n({HELP})", play.reset())?;
    loop {
        write!(out, "\n> ")?;
        out.flush()?;
        let mut line = String::new();
        if stdin.lock().read_line(&mut line)? == 0 {
            writeln!(out)?;
            break;
        }
        match line.trim() {
            ":quit" | ":q" => break,
            ":admissible" => writeln!(out, "{}", play.admissible_commands().join("\n"))?,
            ":walkthrough" => writeln!(out, "{}", game.walkthrough().join("\n"))?,
            command => {
                let o = play.step(command);
                writeln!(out, "{}", o.feedback)?;
                if o.reward != 0 || o.intermediate_reward != 0 {
                    writeln!(
                        out,
                        "[score {}/{}, intermediate reward {:+}]",
                        o.score,
                        game.max_score(),
                        o.intermediate_reward
                    )?;
                }
                if o.won {
                    writeln!(out, "[won in {} moves]", play.moves())?;
                }
                if play.has_quit() {
                    break;
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
