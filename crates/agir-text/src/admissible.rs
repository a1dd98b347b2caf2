//! Admissible commands exactly as TextWorld computes them: every applicable instance of every
//! rule (injective, type-compatible bindings), formatted with entity names, deduplicated and
//! sorted byte-wise.

use crate::game::Game;
use crate::logic::NONE;
use crate::state::{for_each_match, ActionInst, World, MAX_PARAMS};

/// Every applicable rule instance in `world`, in rule order then binding order.
pub fn applicable_actions(game: &Game, world: &World, out: &mut Vec<ActionInst>) {
    out.clear();
    for (i, r) in game.rules.iter().enumerate() {
        for_each_match(
            r,
            world.facts(),
            &game.types,
            [NONE; MAX_PARAMS],
            &mut |b| {
                out.push(ActionInst {
                    rule: i as u8,
                    args: *b,
                });
                true
            },
        );
    }
}

/// The admissible commands of `world`.
pub fn admissible_commands(game: &Game, world: &World) -> Vec<String> {
    let mut acts = Vec::new();
    applicable_actions(game, world, &mut acts);
    let mut cmds: Vec<String> = acts.iter().map(|a| game.action_command(a)).collect();
    cmds.sort_unstable();
    cmds.dedup();
    cmds
}
