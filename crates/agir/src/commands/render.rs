//! `agir render`.

use std::path::Path;
use std::process::ExitCode;

use agir_core::Env;
use agir_grid::render::{render_world, write_gif, write_png};
use anyhow::{bail, Context, Result};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::make_env;

/// Draws the level of `seed` (after `steps` random steps) as a PNG, or a random episode of
/// `steps` steps as a GIF.
pub fn run(id: &str, seed: u64, steps: Option<u32>, out: &Path, tile: usize) -> Result<ExitCode> {
    if !(4..=128).contains(&tile) {
        bail!("--tile must be between 4 and 128 pixels, got {tile}");
    }
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let gif = match ext.as_deref() {
        Some("gif") => true,
        Some("png") => false,
        _ => bail!(
            "--out must end in .png (a picture) or .gif (an episode), got {}",
            out.display()
        ),
    };
    if agir_envs::lookup(id).is_ok_and(|e| e.family == agir_envs::Family::FetchAttr) {
        return fetch_attr(id, seed, steps, gif, out, tile);
    }
    let mut env = make_env(id)?;
    let mut obs = vec![0u8; env.observation_space().len()];
    env.reset(seed, &mut obs);
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let steps = steps.unwrap_or(if gif { 64 } else { 0 });
    if gif && steps > 1000 {
        eprintln!("rendering up to {steps} steps into {}...", out.display());
    }
    let mut frames = vec![render_world(env.world(), tile, true)];
    for _ in 0..steps {
        let a: u32 = rng.random_range(0..7);
        let st = env.step(&a, &mut obs)?;
        if gif {
            frames.push(render_world(env.world(), tile, true));
        }
        if st.done() {
            break;
        }
    }
    if gif {
        write_gif(&frames, 15, out).with_context(|| format!("writing {}", out.display()))?;
        println!("wrote {} ({} frames)", out.display(), frames.len());
    } else {
        let frame = render_world(env.world(), tile, true);
        write_png(&frame, out).with_context(|| format!("writing {}", out.display()))?;
        println!("wrote {} ({}x{})", out.display(), frame.width, frame.height);
    }
    Ok(ExitCode::SUCCESS)
}

/// [`run`] for a FetchAttr room: its 4 actions, and sizes and shades drawn.
fn fetch_attr(
    id: &str,
    seed: u64,
    steps: Option<u32>,
    gif: bool,
    out: &Path,
    tile: usize,
) -> Result<ExitCode> {
    use agir_grid::render::render_fetch_attr;
    let entry = agir_envs::lookup(id)?;
    let mut env = agir_envs::registry::fetch_attr(entry.id, &Default::default())?;
    let mut obs = vec![0u8; env.observation_space().len()];
    env.reset(seed, &mut obs);
    println!("mission: {}", env.mission().text);
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let steps = steps.unwrap_or(if gif { 40 } else { 0 });
    let mut frames = vec![render_fetch_attr(&env, tile)];
    for _ in 0..steps {
        let a: u32 = rng.random_range(0..4);
        let st = env.step(&a, &mut obs)?;
        if gif {
            frames.push(render_fetch_attr(&env, tile));
        }
        if st.done() {
            break;
        }
    }
    let frame = render_fetch_attr(&env, tile);
    if gif {
        write_gif(&frames, 15, out).with_context(|| format!("writing {}", out.display()))?;
        println!("wrote {} ({} frames)", out.display(), frames.len());
    } else {
        write_png(&frame, out).with_context(|| format!("writing {}", out.display()))?;
        println!("wrote {} ({}x{})", out.display(), frame.width, frame.height);
    }
    Ok(ExitCode::SUCCESS)
}
