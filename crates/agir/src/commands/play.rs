//! `agir play`: a level in the terminal, for humans debugging it.

use std::io::{IsTerminal, Write};
use std::process::ExitCode;

use agir_grid::world::GridAction;
use anyhow::{bail, Result};
use crossterm::event::{self, Event, KeyCode, KeyEventKind};
use crossterm::{cursor, execute, terminal};

use super::make_env;

const HELP: &str =
    "arrows: left/right turn, up forward | p/space pickup | d drop | t/enter toggle | \
                    x done | r next level | q/esc quit";

/// Restores the terminal however the game ends.
struct RawMode;

impl RawMode {
    fn enter() -> Result<RawMode> {
        terminal::enable_raw_mode()?;
        execute!(
            std::io::stdout(),
            terminal::EnterAlternateScreen,
            cursor::Hide
        )?;
        Ok(RawMode)
    }
}

impl Drop for RawMode {
    fn drop(&mut self) {
        let _ = execute!(
            std::io::stdout(),
            cursor::Show,
            terminal::LeaveAlternateScreen
        );
        let _ = terminal::disable_raw_mode();
    }
}

fn key_action(code: KeyCode) -> Option<GridAction> {
    Some(match code {
        KeyCode::Left => GridAction::Left,
        KeyCode::Right => GridAction::Right,
        KeyCode::Up => GridAction::Forward,
        KeyCode::Char('p') | KeyCode::Char(' ') => GridAction::Pickup,
        KeyCode::Char('d') => GridAction::Drop,
        KeyCode::Char('t') | KeyCode::Enter => GridAction::Toggle,
        KeyCode::Char('x') => GridAction::Done,
        _ => return None,
    })
}

/// Plays `id` from `seed`; each finished episode or `r` moves to the next seed.
pub fn run(id: &str, seed: u64) -> Result<ExitCode> {
    let mut env = make_env(id)?;
    if !std::io::stdin().is_terminal() || !std::io::stdout().is_terminal() {
        bail!("`agir play` needs an interactive terminal (stdin and stdout must be a TTY)");
    }
    let mut obs = vec![0u8; 7 * 7 * 3];
    let mut seed = seed;
    env.generate(seed)?;
    let mut status = String::from("new level");
    let mut total = 0.0f64;
    let _raw = RawMode::enter()?;
    loop {
        draw(&env, id, seed, total, &status)?;
        let Event::Key(key) = event::read()? else {
            continue;
        };
        if key.kind != KeyEventKind::Press {
            continue;
        }
        match key.code {
            KeyCode::Char('q') | KeyCode::Esc => break,
            KeyCode::Char('r') => {
                seed += 1;
                env.generate(seed)?;
                total = 0.0;
                status = String::from("new level");
            }
            code => {
                let Some(action) = key_action(code) else {
                    status = format!("unknown key; {HELP}");
                    continue;
                };
                let st = env.step_action(action, &mut obs);
                total += st.reward;
                status = format!(
                    "{}: reward {:.3}{}{}{}",
                    action.name(),
                    st.reward,
                    if st.feedback.effective {
                        ", effective"
                    } else {
                        ", no effect"
                    },
                    if st.terminated { ", TERMINATED" } else { "" },
                    if st.truncated { ", TRUNCATED" } else { "" },
                );
                if st.done() {
                    draw(
                        &env,
                        id,
                        seed,
                        total,
                        &format!("{status} -- press any key for the next level"),
                    )?;
                    let _ = event::read()?;
                    seed += 1;
                    env.generate(seed)?;
                    total = 0.0;
                    status = String::from("new level");
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn draw(env: &agir_grid::GridEnv, id: &str, seed: u64, total: f64, status: &str) -> Result<()> {
    let w = env.world();
    let mut out = std::io::stdout().lock();
    execute!(
        out,
        cursor::MoveTo(0, 0),
        terminal::Clear(terminal::ClearType::All)
    )?;
    let mut lines = vec![
        format!(
            "{id}  seed {seed}  step {}/{}  return {total:.3}",
            w.step_count, w.max_steps
        ),
        format!("mission: {}", w.mission),
        format!(
            "carrying: {}",
            w.carrying
                .map(|c| format!("{} {}", c.color.name(), c.kind.name()))
                .unwrap_or_else(|| "nothing".into())
        ),
    ];
    lines.extend(agir_grid::render::terminal_lines_coloured(w));
    lines.push(status.to_string());
    lines.push(HELP.to_string());
    for line in lines {
        // Raw mode needs explicit carriage returns.
        write!(out, "{line}\r\n")?;
    }
    out.flush()?;
    Ok(())
}
