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
    if agir_envs::lookup(id).is_ok_and(|e| e.family == agir_envs::Family::FetchAttr) {
        return fetch_attr(id, seed);
    }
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

const FETCH_HELP: &str =
    "arrows: left/right turn, up forward | p/space pickup | r next room | q/esc quit";

/// [`run`] for a FetchAttr room: its 4 actions; the object ahead described in full (the
/// grid shows colour and type; shade and size are words).
fn fetch_attr(id: &str, seed: u64) -> Result<ExitCode> {
    use agir_core::Env;
    use agir_grid::envs::fetch_attr::action;
    let entry = agir_envs::lookup(id)?;
    let mut env = agir_envs::registry::fetch_attr(entry.id, &Default::default())?;
    if !std::io::stdin().is_terminal() || !std::io::stdout().is_terminal() {
        bail!("`agir play` needs an interactive terminal (stdin and stdout must be a TTY)");
    }
    let mut obs = vec![0u8; env.observation_space().len()];
    let mut seed = seed;
    env.reset(seed, &mut obs);
    let mut status = String::from("new room");
    let _raw = RawMode::enter()?;
    loop {
        draw_fetch(&env, id, seed, &status)?;
        let Event::Key(key) = event::read()? else {
            continue;
        };
        if key.kind != KeyEventKind::Press {
            continue;
        }
        let a = match key.code {
            KeyCode::Char('q') | KeyCode::Esc => break,
            KeyCode::Char('r') => {
                seed += 1;
                env.reset(seed, &mut obs);
                status = String::from("new room");
                continue;
            }
            KeyCode::Left => action::LEFT,
            KeyCode::Right => action::RIGHT,
            KeyCode::Up => action::FORWARD,
            KeyCode::Char('p') | KeyCode::Char(' ') => action::PICKUP,
            _ => {
                status = format!("unknown key; {FETCH_HELP}");
                continue;
            }
        };
        let st = env.step(&a, &mut obs)?;
        status = format!(
            "reward {:.0}{}{}{}",
            st.reward,
            if st.feedback.effective {
                ""
            } else {
                ", no effect"
            },
            if st.terminated { ", TERMINATED" } else { "" },
            if st.truncated { ", TRUNCATED" } else { "" },
        );
        if let Some(h) = env.hindsight_mission() {
            status.push_str(&format!(" | hindsight: {}", h.text));
        }
        if st.done() {
            draw_fetch(
                &env,
                id,
                seed,
                &format!("{status} -- press any key for the next room"),
            )?;
            let _ = event::read()?;
            seed += 1;
            env.reset(seed, &mut obs);
            status = String::from("new room");
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// A FetchAttr object in words: `shade colour size type`.
fn describe(o: agir_grid::envs::FetchObject) -> String {
    use agir_grid::envs::fetch_attr::{COLOURS, SHADES, SIZES};
    format!(
        "{} {} {} {}",
        SHADES[o.shade as usize],
        COLOURS[o.colour as usize],
        SIZES[o.size as usize],
        o.kind.word()
    )
}

fn draw_fetch(env: &agir_grid::envs::FetchAttr, id: &str, seed: u64, status: &str) -> Result<()> {
    use crossterm::style::{Color, Stylize};
    let size = env.config().size as i32;
    let (agent, dir) = env.agent();
    let objects: Vec<_> = env.objects().collect();
    let colour = |c: u8| match c {
        0 => Color::Red,
        1 => Color::Green,
        2 => Color::Blue,
        3 => Color::Magenta,
        4 => Color::Yellow,
        _ => Color::Grey,
    };
    let mut out = std::io::stdout().lock();
    execute!(
        out,
        cursor::MoveTo(0, 0),
        terminal::Clear(terminal::ClearType::All)
    )?;
    write!(
        out,
        "{id}  seed {seed}  step {}/{}\r\nmission: {}\r\n",
        env.steps(),
        env.config().max_steps,
        env.mission().text
    )?;
    for y in 0..size {
        for x in 0..size {
            let cell = if x == 0 || y == 0 || x == size - 1 || y == size - 1 {
                "#".dark_grey().to_string()
            } else if (x, y) == (agent.x, agent.y) {
                [">", "v", "<", "^"][dir as usize & 3].bold().to_string()
            } else if let Some((_, o)) = objects.iter().find(|(p, _)| (p.x, p.y) == (x, y)) {
                let glyph = if o.kind == agir_grid::envs::fetch_attr::FetchKind::Key {
                    "k"
                } else {
                    "b"
                };
                glyph.with(colour(o.colour)).to_string()
            } else {
                ".".to_string()
            };
            write!(out, "{cell} ")?;
        }
        write!(out, "\r\n")?;
    }
    let (dx, dy) = [(1, 0), (0, 1), (-1, 0), (0, -1)][dir as usize & 3];
    let ahead = objects
        .iter()
        .find(|(p, _)| (p.x, p.y) == (agent.x + dx, agent.y + dy))
        .map_or_else(|| "nothing".to_string(), |(_, o)| describe(*o));
    write!(
        out,
        "ahead: {ahead}\r\ntarget: {}\r\n{status}\r\n{FETCH_HELP}\r\n",
        describe(env.target())
    )?;
    out.flush()?;
    Ok(())
}
