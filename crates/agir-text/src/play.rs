//! Playing a game: [`Session`] holds one episode's state and steps commands with TextWorld's
//! turn semantics (§5.1): parser errors take no turn; anything that reaches the action stage
//! takes one, even when it fails; the quest is checked only after a turn; `moves` counts the
//! logic actions that fired.
//!
//! The out-of-world commands of Inform's final question work as their names say, at any time:
//! `restart`, `restore` (the state `save` kept, if any), `quit` and `undo` (the last
//! turn-taking command, one level, as Inform keeps one undo state). They take no turn. Inform
//! asks "Are you sure?" before a `restart` or `quit` in mid-game; the session does not.

use std::sync::Arc;

use crate::admissible::{admissible_commands, applicable_actions};
use crate::game::{role, Game};
use crate::logic::{EntityId, Pred, Ty, NONE};
use crate::parser::{resolve, Dir, ParsedCommand, Resolved, Verb};
use crate::policy::{self, PolicyStep, QuestTracker};
use crate::state::{first_match, ActionInst, World, MAX_PARAMS};
use crate::text;

/// How an action's report ends, and whether Inform carried the action out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Said {
    /// A check or before rule refused it (no action event).
    Refused,
    /// Done, reported as most actions are.
    Plain,
    /// Done, with a report that ends in one more line break (see [`Session::act`]).
    Extra,
}

/// What one step gave.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// The game's answer, as TextWorld's clean feedback (framing and prompt removed).
    pub feedback: String,
    /// The score after the step.
    pub score: i64,
    /// Score change of this step.
    pub reward: i64,
    /// sign(len(previous winning policy) - len(current one)); 1 on the winning step.
    pub intermediate_reward: i32,
    /// Won or lost.
    pub done: bool,
    /// The quest is complete.
    pub won: bool,
    /// The game is lost (never, for tw-make custom games).
    pub lost: bool,
    /// The command reached Inform's action stage (it took a turn).
    pub turn_taken: bool,
    /// The logic action that fired (the game executed it and the state changed), if any.
    pub logic_action: Option<ActionInst>,
}

/// An out-of-world command: one of the answers to Inform's final question (`restart`,
/// `restore`, `quit`, `undo`), or `save`. Typed alone, in any case.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MetaCommand {
    /// `save`: keep the current state for a later `restore` (one slot).
    Save,
    /// `restore`: go back to the state `save` kept.
    Restore,
    /// `restart`: start the game from the beginning.
    Restart,
    /// `quit`: end the session.
    Quit,
    /// `undo`: take back the last turn-taking command.
    Undo,
}

impl MetaCommand {
    /// The meta-command a parsed command is, if it is one: the word alone (`undo`, not
    /// `undo that`), as Inform's final question matches its answers.
    pub fn of(cmd: &ParsedCommand) -> Option<MetaCommand> {
        if cmd.verb != Verb::Unknown || !cmd.words.is_empty() {
            return None;
        }
        Some(match cmd.verb_word.as_str() {
            "save" => MetaCommand::Save,
            "restore" => MetaCommand::Restore,
            "restart" => MetaCommand::Restart,
            "quit" => MetaCommand::Quit,
            "undo" => MetaCommand::Undo,
            _ => return None,
        })
    }
}

/// What a turn changes: everything `undo` and `restore` put back.
#[derive(Clone, Debug)]
struct Progress {
    world: World,
    score: i64,
    moves: u32,
    turns: u32,
    won: bool,
    lost: bool,
    last_action: Option<ActionInst>,
    tracker: QuestTracker,
    policy: Option<Vec<Arc<PolicyStep>>>,
    completed: Vec<bool>,
}

impl Progress {
    fn of(s: &Session) -> Progress {
        Progress {
            world: s.world.clone(),
            score: s.score,
            moves: s.moves,
            turns: s.turns,
            won: s.won,
            lost: s.lost,
            last_action: s.last_action,
            tracker: s.tracker.clone(),
            policy: s.policy.clone(),
            completed: s.completed.clone(),
        }
    }

    /// Copies `s`'s progress in, reusing the vectors (no allocation once they have grown).
    fn copy_from(&mut self, s: &Session) {
        self.world.clone_from(&s.world);
        self.score = s.score;
        self.moves = s.moves;
        self.turns = s.turns;
        self.won = s.won;
        self.lost = s.lost;
        self.last_action = s.last_action;
        self.tracker.clone_from(&s.tracker);
        self.policy.clone_from(&s.policy);
        self.completed.clone_from(&s.completed);
    }

    fn put_back(&self, s: &mut Session) {
        s.world.clone_from(&self.world);
        s.score = self.score;
        s.moves = self.moves;
        s.turns = self.turns;
        s.won = self.won;
        s.lost = self.lost;
        s.last_action = self.last_action;
        s.tracker.clone_from(&self.tracker);
        s.policy.clone_from(&self.policy);
        s.completed.clone_from(&self.completed);
    }
}

/// What a step answers once the session has quit.
const QUIT_TEXT: &str = "The session is over: you quit. Start a new session to play again.";

/// `undo` with no turn taken since the start (or a restart): Inform's words.
const NOTHING_TO_UNDO: &str = "You can't \"undo\" what hasn't been done.";

/// `undo` right after an undo: one level is kept, as in Inform.
const UNDO_TWICE: &str = "You can't \"undo\" twice in succession. Sorry!";

/// `undo` right after a restore: the turn before it belongs to another game.
const UNDO_PAST_RESTORE: &str = "You can't \"undo\" past a restore: take a turn first.";

/// One episode of a game. `Clone` is cheap (a few small vectors), to probe a command from a
/// state and throw the copy away.
#[derive(Clone, Debug)]
pub struct Session {
    game: Arc<Game>,
    world: World,
    score: i64,
    moves: u32,
    turns: u32,
    won: bool,
    lost: bool,
    last_action: Option<ActionInst>,
    tracker: QuestTracker,
    /// The current winning policy (`None` once the game is over or cannot be won).
    policy: Option<Vec<Arc<PolicyStep>>>,
    completed: Vec<bool>,
    scratch: Vec<EntityId>,
    /// The progress before the last turn-taking command (kept allocated between turns).
    before_turn: Option<Box<Progress>>,
    /// `None` when `undo` can take `before_turn` back; otherwise why it cannot.
    no_undo: Option<&'static str>,
    /// What `save` kept.
    saved: Option<Box<Progress>>,
    quit: bool,
}

/// The player's room in `world`.
fn room_of(game: &Game, world: &World) -> EntityId {
    world
        .with_pred(Pred::At)
        .iter()
        .find(|f| f.arg(0) == game.player_entity())
        .map(|f| f.arg(1))
        .unwrap_or(NONE)
}

/// Why a thing cannot be held for an action (Inform's implicit take, which TextWorld's rules
/// turn into a refusal).
fn implicit_take(game: &Game, world: &World, e: EntityId) -> Option<String> {
    if world.holds(Pred::In, e, game.inventory_entity()) {
        None
    } else if !game.ty(e).is_portable() {
        Some(format!("The {} is fixed in place.", game.name(e)))
    } else {
        Some(format!("You need to take the {} first.", game.name(e)))
    }
}

impl Session {
    /// A new episode (call [`Session::reset`] for the opening text).
    pub fn new(game: Arc<Game>) -> Session {
        let world = game.initial.clone();
        let mut tracker = QuestTracker::new(&game, &world);
        let mut steps = Vec::new();
        let policy = tracker.winning_policy(&game, &mut steps).then_some(steps);
        let completed = vec![false; game.quests.len()];
        Session {
            game,
            world,
            score: 0,
            moves: 0,
            turns: 1,
            won: false,
            lost: false,
            last_action: None,
            tracker,
            policy,
            completed,
            scratch: Vec::with_capacity(16),
            before_turn: None,
            no_undo: Some(NOTHING_TO_UNDO),
            saved: None,
            quit: false,
        }
    }

    /// Starts over (what `restart` does); returns the opening text: banner, objective, room
    /// description. A state kept by [`Session::save`] survives, as a save file outlives a
    /// restart; there is nothing to undo.
    pub fn reset(&mut self) -> String {
        let saved = self.saved.take();
        *self = Session::new(self.game.clone());
        self.saved = saved;
        let mut s = String::from(text::BANNER);
        s.push_str("\n\n");
        s.push_str(self.game.objective());
        s.push_str("\n\n");
        text::room_description(&self.game, &self.world, self.room(), &mut s);
        s.trim().to_string()
    }

    /// The game.
    pub fn game(&self) -> &Arc<Game> {
        &self.game
    }

    /// The logic state.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The room the player is in.
    pub fn room(&self) -> EntityId {
        room_of(&self.game, &self.world)
    }

    /// The score.
    pub fn score(&self) -> i64 {
        self.score
    }

    /// Logic actions executed so far (TextWorld's `moves`).
    pub fn moves(&self) -> u32 {
        self.moves
    }

    /// Inform's turn counter (1 at the start, +1 per turn-taking command).
    pub fn turns(&self) -> u32 {
        self.turns
    }

    /// Whether the quest is complete.
    pub fn won(&self) -> bool {
        self.won
    }

    /// Whether the game is lost (a quest's losing condition held: tw-simple's and
    /// tw-treasure_hunter's games have them).
    pub fn lost(&self) -> bool {
        self.lost
    }

    /// The last logic action that fired (kept when a step fires none, as TextWorld does).
    pub fn last_action(&self) -> Option<ActionInst> {
        self.last_action
    }

    /// The facts as TextWorld lists them: `at(P, r_1)`, sorted.
    pub fn facts(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .world
            .facts()
            .iter()
            .map(|f| self.game.fact_string(*f))
            .collect();
        v.sort_unstable();
        v
    }

    /// The admissible commands, sorted.
    pub fn admissible_commands(&self) -> Vec<String> {
        admissible_commands(&self.game, &self.world)
    }

    /// The applicable rule instances into `out` (cleared first; no allocation once `out` has
    /// grown).
    pub fn admissible_actions_into(&self, out: &mut Vec<ActionInst>) {
        applicable_actions(&self.game, &self.world, out);
    }

    /// The applicable rule instances (what the admissible commands are made of).
    pub fn admissible_actions(&self) -> Vec<ActionInst> {
        let mut v = Vec::new();
        applicable_actions(&self.game, &self.world, &mut v);
        v
    }

    /// What `look` would print now (TextWorld's `description`).
    pub fn description(&self) -> String {
        let mut s = String::new();
        self.description_into(&mut s);
        s.trim().to_string()
    }

    /// [`Session::description`] into `out` (cleared first), untrimmed; no allocation once `out`
    /// has grown.
    pub fn description_into(&self, out: &mut String) {
        out.clear();
        let w = self.infos_world();
        text::room_description(&self.game, w, room_of(&self.game, w), out);
    }

    /// The world the description and inventory infos show: once the game is lost, the one
    /// before the losing turn (Inform ends the story in an every-turn rule, before the rule
    /// that prints TextWorld's extra infos, so TextWorld keeps the previous step's).
    fn infos_world(&self) -> &World {
        match (&self.before_turn, self.lost) {
            (Some(p), true) => &p.world,
            _ => &self.world,
        }
    }

    /// What `inventory` would print now.
    pub fn inventory(&self) -> String {
        let mut s = String::new();
        self.inventory_into(&mut s);
        s
    }

    /// [`Session::inventory`] into `out` (cleared first); no allocation once `out` has grown.
    pub fn inventory_into(&self, out: &mut String) {
        out.clear();
        text::inventory(&self.game, self.infos_world(), out);
    }

    /// The remaining winning policy as commands (TextWorld's `policy_commands`): the open
    /// quests' dependency trees merged and flattened; empty once the game is over or cannot be
    /// won.
    pub fn policy_commands(&self) -> Vec<String> {
        match &self.policy {
            Some(p) => policy::commands(&self.game, p),
            None => Vec::new(),
        }
    }

    /// What the player can see (§5.2), into `out`: things in the room, on supporters here, in
    /// open containers here, carried; doors of the room.
    pub fn scope(&self, out: &mut Vec<EntityId>) {
        out.clear();
        let room = self.room();
        let inv = self.game.inventory_entity();
        for f in self.world.with_pred(Pred::At) {
            if f.arg(1) == room && f.arg(0) != self.game.player_entity() {
                out.push(f.arg(0));
            }
        }
        for f in self.world.with_pred(Pred::Link) {
            if f.arg(0) == room && !out.contains(&f.arg(1)) {
                out.push(f.arg(1));
            }
        }
        for f in self.world.with_pred(Pred::In) {
            if f.arg(1) == inv {
                out.push(f.arg(0));
            }
        }
        let n = out.len();
        for i in 0..n {
            let h = out[i];
            match self.game.ty(h).kind() {
                Ty::S => {
                    for f in self.world.with_pred(Pred::On) {
                        if f.arg(1) == h {
                            out.push(f.arg(0));
                        }
                    }
                }
                Ty::C if self.world.holds(Pred::Open, h, NONE) => {
                    for f in self.world.with_pred(Pred::In) {
                        if f.arg(1) == h {
                            out.push(f.arg(0));
                        }
                    }
                }
                _ => {}
            }
        }
        out.sort_unstable();
    }

    /// Parses and steps a command.
    pub fn step(&mut self, command: &str) -> Outcome {
        let c = self.game.parse(command);
        self.step_parsed(&c)
    }

    /// Keeps the current state for [`Session::restore`] (one slot: a second save replaces the
    /// first).
    pub fn save(&mut self) {
        let slot = self.saved.take();
        self.saved = Some(self.snapshot(slot));
    }

    /// The progress now, copied into `into` if there is one (no allocation then).
    fn snapshot(&self, into: Option<Box<Progress>>) -> Box<Progress> {
        match into {
            Some(mut p) => {
                p.copy_from(self);
                p
            }
            None => Box::new(Progress::of(self)),
        }
    }

    /// Whether [`Session::save`] has kept a state.
    pub fn has_saved(&self) -> bool {
        self.saved.is_some()
    }

    /// Goes back to the state [`Session::save`] kept; `false` (and nothing changes) if none
    /// was. There is nothing to undo afterwards.
    pub fn restore(&mut self) -> bool {
        let Some(saved) = self.saved.take() else {
            return false;
        };
        saved.put_back(self);
        self.saved = Some(saved);
        self.no_undo = Some(UNDO_PAST_RESTORE);
        true
    }

    /// Whether [`Session::undo`] would take a turn back.
    pub fn can_undo(&self) -> bool {
        self.no_undo.is_none()
    }

    /// Takes back the last turn-taking command (parser errors and meta-commands take no turn),
    /// won game included; one level, as Inform's undo: `false` (and nothing changes) at the
    /// start, after a restart or restore, and right after an undo.
    pub fn undo(&mut self) -> bool {
        if self.no_undo.is_some() {
            return false;
        }
        let Some(before) = self.before_turn.take() else {
            return false;
        };
        before.put_back(self);
        // The box stays for the next turn's copy, so that stepping does not allocate.
        self.before_turn = Some(before);
        self.no_undo = Some(UNDO_TWICE);
        true
    }

    /// Ends the session: every later step answers that it is over (and changes nothing) until
    /// [`Session::reset`].
    pub fn quit(&mut self) {
        self.quit = true;
    }

    /// Whether the player quit ([`Session::quit`] or the `quit` command).
    pub fn has_quit(&self) -> bool {
        self.quit
    }

    /// Runs a meta-command; `None` when it is not an answer now (`save` once the game is over
    /// gets Inform's "Please give one of the answers above.").
    fn meta(&mut self, m: MetaCommand) -> Option<Outcome> {
        let over = self.won || self.lost;
        let score_before = self.score;
        // Once the game is over, a refusal asks the final question again, as Inform does.
        let refuse = |why: &str| {
            if over {
                format!("{why}\n\n\n{}", text::END_QUESTION)
            } else {
                why.to_string()
            }
        };
        let feedback = match m {
            MetaCommand::Save if over => return None,
            MetaCommand::Save => {
                self.save();
                "Ok.".to_string()
            }
            MetaCommand::Restore => {
                if self.restore() {
                    let mut s = String::from("Ok.\n\n");
                    text::room_description(&self.game, &self.world, self.room(), &mut s);
                    s.trim_end().to_string()
                } else {
                    refuse("There is no saved game to restore: SAVE keeps one to come back to.")
                }
            }
            MetaCommand::Restart => self.reset(),
            MetaCommand::Quit => {
                self.quit = true;
                String::new()
            }
            MetaCommand::Undo => {
                let why = self.no_undo;
                if self.undo() {
                    "[Previous turn undone.]".to_string()
                } else {
                    refuse(why.unwrap_or(NOTHING_TO_UNDO))
                }
            }
        };
        Some(Outcome {
            feedback,
            score: self.score,
            reward: self.score - score_before,
            intermediate_reward: 0,
            done: self.won || self.lost || self.quit,
            won: self.won,
            lost: self.lost,
            turn_taken: false,
            logic_action: None,
        })
    }

    /// Steps a command parsed beforehand with [`Game::parse`]: a [`MetaCommand`] acts on the
    /// session (no turn taken); after the game is won, anything else gets Inform's "Please give
    /// one of the answers above."; after a quit, everything gets that the session is over.
    pub fn step_parsed(&mut self, cmd: &ParsedCommand) -> Outcome {
        if self.quit {
            return Outcome {
                feedback: QUIT_TEXT.to_string(),
                score: self.score,
                reward: 0,
                intermediate_reward: 0,
                done: true,
                won: self.won,
                lost: self.lost,
                turn_taken: false,
                logic_action: None,
            };
        }
        if let Some(m) = MetaCommand::of(cmd) {
            if let Some(out) = self.meta(m) {
                return out;
            }
        }
        let mut out = Outcome {
            feedback: String::new(),
            score: self.score,
            reward: 0,
            intermediate_reward: 0,
            done: self.won || self.lost,
            won: self.won,
            lost: self.lost,
            turn_taken: false,
            logic_action: None,
        };
        if self.won || self.lost {
            // Inform asks its final question again (recorded after a lost game).
            out.feedback = format!(
                "Please give one of the answers above.\n\n{}",
                text::END_QUESTION
            );
            return out;
        }
        let mut scope = std::mem::take(&mut self.scratch);
        self.scope(&mut scope);
        let r = resolve(&self.game, cmd, &self.world, &scope);
        self.scratch = scope;
        let r = match r {
            Ok(r) => r,
            Err(e) => {
                out.feedback = e.message(&self.game);
                return out;
            }
        };
        out.turn_taken = true;
        let slot = self.before_turn.take();
        self.before_turn = Some(self.snapshot(slot));
        self.no_undo = None;
        self.turns += 1;
        let (report, action, said) = self.act(&r);
        let custom = said == Said::Extra;
        if action.is_none() && said != Said::Refused {
            // Inform acted and printed its event, which TextWorld matched to no logic action:
            // its last action is then none.
            self.last_action = None;
        }
        let mut feedback = match &r.inferred {
            Some(what) => format!("({what})\n{report}"),
            None => report,
        };
        if let Some(a) = action {
            let game = self.game.clone();
            let rule = &game.rules[a.rule as usize];
            self.world.apply(rule, &a.args);
            self.moves += 1;
            self.last_action = Some(a);
            out.logic_action = Some(a);
            let prev = self.policy.as_ref().map(Vec::len);
            self.tracker.update(&game, &a, &self.world);
            let mut steps = self.policy.take().unwrap_or_default();
            self.policy = self
                .tracker
                .winning_policy(&game, &mut steps)
                .then_some(steps);
            // TextWorld's sign of the change in length (it has no value for a policy that has
            // just become unwinnable without the game being lost: 0 here).
            if let (Some(prev), Some(now)) = (prev, self.policy.as_ref().map(Vec::len)) {
                out.intermediate_reward = (prev as i64 - now as i64).signum() as i32;
            }
        }
        // Inform's every-turn rules, one per quest: a quest not yet completed ends the story
        // when one of its losing conditions holds, else adds its reward when it is completed.
        let mut gained = 0;
        let mut lost = false;
        for (q, quest) in self.game.quests.iter().enumerate() {
            let holds = |fs: &[crate::logic::Fact]| fs.iter().all(|f| self.world.has(*f));
            if self.completed[q] {
                continue;
            }
            if quest.fail.iter().any(|e| holds(&e.conditions)) {
                lost = true;
            } else if quest.completable && holds(&quest.win) {
                self.completed[q] = true;
                gained += quest.reward;
            }
        }
        if gained != 0 {
            self.score += gained;
            out.reward = gained;
            out.score = self.score;
        }
        if gained != 0 && !lost {
            // "take X from Y" reports through Inform's removing action, which ends with one more
            // line break.
            feedback.push_str(if custom { "\n\n\n\n" } else { "\n\n\n" });
            text::score_notice(gained, &mut feedback);
            let all = self.game.quests.iter().zip(&self.completed);
            if !lost && all.filter(|(q, _)| q.completable).all(|(_, c)| *c) {
                self.won = true;
                out.won = true;
                out.done = true;
                out.intermediate_reward = 1;
                text::won_text(self.score, self.game.max_score(), self.turns, &mut feedback);
            }
        }
        if lost {
            // The story ends in the every-turn rules: the turn sequence stops there, before
            // time advances (the turn is not counted) and before the score notification.
            self.lost = true;
            self.turns -= 1;
            out.lost = true;
            out.done = true;
            out.intermediate_reward = -1;
            // The reports that end with one more line break keep it before the obituary too
            // (recorded after cooking an ingredient the wrong way).
            feedback.push_str(if custom { "\n\n\n\n" } else { "\n\n\n" });
            text::lost_text(self.score, self.game.max_score(), self.turns, &mut feedback);
        }
        // TextWorld's clean feedback is stripped: a description that ends in blank lines (a
        // room with no exit) ends where its text does.
        let end = feedback.trim_end().len();
        feedback.truncate(end);
        out.feedback = feedback;
        out
    }

    fn bind(&self, rule: Option<usize>, roles: &[(&str, EntityId)]) -> Option<ActionInst> {
        let ri = rule?;
        let mut b = [NONE; MAX_PARAMS];
        for (name, e) in roles {
            let s = self.game.slots[ri][role(name)];
            if s != NONE {
                b[s as usize] = *e;
            }
        }
        first_match(
            ri,
            &self.game.rules[ri],
            self.world.facts(),
            &self.game.types,
            b,
        )
    }

    /// The Inform side of an action: its report and the logic action it fires, if it succeeds;
    /// `custom` marks the reports that end with one more line break: Inform's removing action
    /// (TextWorld reads every `take` as "removing it from") and the cooking games' cutting,
    /// cooking and preparing, which print from their carry-out rules.
    fn act(&self, r: &Resolved) -> (String, Option<ActionInst>, Said) {
        let g = &*self.game;
        let w = &self.world;
        let room = self.room();
        let inv = g.inventory_entity();
        let ids = &g.ids;
        let carried = |e: EntityId| w.holds(Pred::In, e, inv);
        let name = |e: EntityId| g.name(e).to_string();
        let fail = |s: String| (s, None, Said::Refused);
        match r.verb {
            Verb::Go(d) => {
                let p = [Pred::NorthOf, Pred::SouthOf, Pred::EastOf, Pred::WestOf][d.index()];
                let Some(dest) = w
                    .with_pred(p)
                    .iter()
                    .find(|f| f.arg(1) == room)
                    .map(|f| f.arg(0))
                else {
                    return fail("You can't go that way.".into());
                };
                match self.bind(ids.go[d.index()], &[("r", room), ("r'", dest)]) {
                    Some(a) => {
                        let mut next = w.clone();
                        next.apply(&g.rules[a.rule as usize], &a.args);
                        let mut s = String::new();
                        let floor = text::room_description(g, &next, dest, &mut s);
                        // A room description that ends with the room's own text (not with
                        // the things on the floor) ends with one more line break before a
                        // score notice, as the report of `take X from Y` does.
                        (s, Some(a), if floor { Said::Plain } else { Said::Extra })
                    }
                    None => {
                        let door = w
                            .with_pred(Pred::Link)
                            .iter()
                            .find(|f| f.arg(0) == room && f.arg(2) == dest)
                            .map(|f| f.arg(1));
                        match door {
                            Some(d) => fail(format!("You have to open the {} first.", name(d))),
                            None => fail("You can't go that way.".into()),
                        }
                    }
                }
            }
            Verb::Look => {
                let mut s = String::new();
                text::room_description(g, w, room, &mut s);
                (s, self.bind(ids.look, &[("r", room)]), Said::Plain)
            }
            Verb::Inventory => {
                let mut s = String::new();
                text::inventory(g, w, &mut s);
                (s, self.bind(ids.inventory, &[("r", room)]), Said::Plain)
            }
            Verb::Wait => fail("Time passes.".into()),
            Verb::Examine => {
                if r.direction.is_some() {
                    return fail("You see nothing unexpected in that direction.".into());
                }
                let x = r.noun.unwrap_or(NONE);
                let mut s = String::new();
                text::examine(g, w, x, &mut s);
                // TextWorld detects the action from Inform's event text, which names the thing
                // as examining does: a food named with its state (`examining the raw
                // potato`) matches no action.
                let a = if text::has_food_state(g, w, x) {
                    None
                } else if g.ty(x) == Ty::D {
                    self.bind(ids.examine_d, &[("r", room), ("d", x)])
                } else {
                    self.bind(ids.examine_c, &[("o", x)])
                        .or_else(|| self.bind(ids.examine_s, &[("o", x)]))
                        .or_else(|| self.bind(ids.examine_t, &[("t", x)]))
                        .or_else(|| self.bind(ids.examine_i, &[("o", x)]))
                };
                (s, a, Said::Plain)
            }
            Verb::Take => {
                let x = r.noun.unwrap_or(NONE);
                if r.second.is_none() {
                    if carried(x) {
                        return fail("You already have that.".into());
                    }
                    if !g.ty(x).is_portable() {
                        return fail("That's fixed in place.".into());
                    }
                }
                // tw-cooking's `--drop`: the player's carrying capacity is the number of slots.
                if g.slots_count > 0
                    && !carried(x)
                    && w.with_pred(Pred::In)
                        .iter()
                        .filter(|f| f.arg(1) == inv)
                        .count()
                        >= g.slots_count
                {
                    return fail("You're carrying too many things already.".into());
                }
                match w.location(x) {
                    Some((Pred::At, _)) => (
                        format!("You pick up the {} from the ground.", name(x)),
                        self.bind(ids.take, &[("o", x), ("r", room)]),
                        Said::Extra,
                    ),
                    Some((Pred::In, c)) if c != inv => (
                        format!("You take the {} from the {}.", name(x), name(c)),
                        self.bind(ids.take_c, &[("o", x), ("c", c)]),
                        Said::Extra,
                    ),
                    Some((Pred::On, s)) => (
                        format!("You take the {} from the {}.", name(x), name(s)),
                        self.bind(ids.take_s, &[("o", x), ("s", s)]),
                        Said::Extra,
                    ),
                    _ => fail("You already have that.".into()),
                }
            }
            Verb::Drop => {
                let x = r.noun.unwrap_or(NONE);
                if carried(x) {
                    return (
                        format!("You drop the {} on the ground.", name(x)),
                        self.bind(ids.drop, &[("o", x), ("r", room)]),
                        Said::Plain,
                    );
                }
                match w.location(x) {
                    Some((Pred::At, _)) => fail(format!("{} is already here.", g.cap_the(x))),
                    _ if g.ty(x) == Ty::D => fail(format!("{} is already here.", g.cap_the(x))),
                    _ => fail("You haven't got that.".into()),
                }
            }
            Verb::Open => {
                let x = r.noun.unwrap_or(NONE);
                let ty = g.ty(x).kind();
                if ty != Ty::C && ty != Ty::D {
                    return fail("It isn't something you can open.".into());
                }
                if w.holds(Pred::Locked, x, NONE) {
                    let key = w
                        .with_pred(Pred::Match)
                        .iter()
                        .find(|f| f.arg(1) == x)
                        .map(|f| f.arg(0));
                    return fail(match key {
                        Some(k) => format!(
                            "You have to unlock the {} with the {} first.",
                            name(x),
                            name(k)
                        ),
                        None => format!("The {} is welded shut.", name(x)),
                    });
                }
                if w.holds(Pred::Open, x, NONE) {
                    return fail("That's already open.".into());
                }
                let a = if ty == Ty::C {
                    self.bind(ids.open_c, &[("c", x)])
                } else {
                    self.bind(ids.open_d, &[("d", x), ("r", room)])
                };
                let mut s = format!("You open {}", g.the(x));
                if ty == Ty::C {
                    let mut things = Vec::new();
                    w.contents(Pred::In, x, &mut things);
                    if !things.is_empty() {
                        s.push_str(", revealing ");
                        text::list(g, w, &things, &mut s);
                    }
                }
                s.push('.');
                (s, a, Said::Plain)
            }
            Verb::Close => {
                let x = r.noun.unwrap_or(NONE);
                let ty = g.ty(x).kind();
                if ty != Ty::C && ty != Ty::D {
                    return fail("It isn't something you can close.".into());
                }
                if !w.holds(Pred::Open, x, NONE) {
                    return fail("That's already closed.".into());
                }
                let a = if ty == Ty::C {
                    self.bind(ids.close_c, &[("c", x)])
                } else {
                    self.bind(ids.close_d, &[("d", x), ("r", room)])
                };
                (format!("You close {}.", g.the(x)), a, Said::Plain)
            }
            Verb::Lock | Verb::Unlock => {
                let lock = r.verb == Verb::Lock;
                let x = r.noun.unwrap_or(NONE);
                let k = r.second.unwrap_or(NONE);
                if let Some(m) = implicit_take(g, w, k) {
                    return fail(m);
                }
                let ty = g.ty(x).kind();
                if ty != Ty::C && ty != Ty::D {
                    return fail(format!(
                        "That doesn't seem to be something you can {}.",
                        if lock { "lock" } else { "unlock" }
                    ));
                }
                let locked = w.holds(Pred::Locked, x, NONE);
                if lock {
                    if locked {
                        return fail("That's locked at the moment.".into());
                    }
                    if w.holds(Pred::Open, x, NONE) {
                        return fail(format!("First you would have to close {}.", g.the(x)));
                    }
                } else if !locked {
                    return fail("That's unlocked at the moment.".into());
                }
                if !w.holds(Pred::Match, k, x) {
                    return fail("That doesn't seem to fit the lock.".into());
                }
                let rule = match (lock, ty) {
                    (true, Ty::C) => ids.lock_c,
                    (false, Ty::C) => ids.unlock_c,
                    (true, _) => ids.lock_d,
                    (false, _) => ids.unlock_d,
                };
                let role = if ty == Ty::C { "c" } else { "d" };
                let a = self.bind(rule, &[(role, x), ("k", k), ("r", room)]);
                (
                    format!("You {} {}.", if lock { "lock" } else { "unlock" }, g.the(x)),
                    a,
                    Said::Plain,
                )
            }
            Verb::Put | Verb::Insert => {
                let put = r.verb == Verb::Put;
                let x = r.noun.unwrap_or(NONE);
                let y = r.second.unwrap_or(NONE);
                if let Some(m) = implicit_take(g, w, x) {
                    return fail(m);
                }
                if x == y {
                    return fail(if put {
                        "You can't put something on top of itself.".into()
                    } else {
                        "You can't put something inside itself.".into()
                    });
                }
                if put {
                    if g.ty(y).kind() != Ty::S {
                        return fail(format!(
                            "Putting things on {} would achieve nothing.",
                            g.the(y)
                        ));
                    }
                    (
                        format!("You put the {} on the {}.", name(x), name(y)),
                        self.bind(ids.put, &[("o", x), ("s", y), ("r", room)]),
                        Said::Plain,
                    )
                } else {
                    if g.ty(y).kind() != Ty::C {
                        return fail("That can't contain things.".into());
                    }
                    if !w.holds(Pred::Open, y, NONE) {
                        return fail(format!("The {} is closed.", name(y)));
                    }
                    (
                        format!("You put the {} into the {}.", name(x), name(y)),
                        self.bind(ids.insert, &[("o", x), ("c", y), ("r", room)]),
                        Said::Plain,
                    )
                }
            }
            Verb::Eat => {
                let x = r.noun.unwrap_or(NONE);
                let food = g.ty(x).kind() == Ty::F;
                let has = |p: Pred| w.holds(p, x, NONE);
                // The cooking games' "check eating inedible food" rule comes first.
                if food && has(Pred::Inedible) && has(Pred::NeedsCooking) {
                    return fail(format!("You should cook {} first.", g.the(x)));
                }
                if !food || has(Pred::Inedible) {
                    return fail("That's plainly inedible.".into());
                }
                if !carried(x) {
                    return fail(format!("You need to take the {} first.", name(x)));
                }
                (
                    format!("You eat the {}. Not bad.", name(x)),
                    self.bind(ids.eat, &[("f", x)]),
                    Said::Plain,
                )
            }
            Verb::Drink => {
                let x = r.noun.unwrap_or(NONE);
                if let Some(m) = implicit_take(g, w, x) {
                    return fail(m);
                }
                if !w.holds(Pred::Drinkable, x, NONE) {
                    return fail(format!("You cannot drink {}.", g.the(x)));
                }
                (
                    format!("You drink {}. Not bad.", g.the(x)),
                    self.bind(ids.drink, &[("f", x)]),
                    Said::Plain,
                )
            }
            Verb::Cut => fail(format!(
                "You need to specify how you want to cut {}. Either slice, dice, or chop it.",
                g.the(r.noun.unwrap_or(NONE))
            )),
            Verb::Slice | Verb::Dice | Verb::Chop => self.cut(r),
            Verb::Cook => self.cook(r),
            Verb::Prepare => self.prepare(),
            Verb::Empty | Verb::Unknown => fail(String::new()),
        }
    }

    /// `slice`/`dice`/`chop X with K`: the cooking games' "before a cutting activity" rules
    /// (in their order), then Inform's carrying requirements for both nouns, then the cut.
    fn cut(&self, r: &Resolved) -> (String, Option<ActionInst>, Said) {
        let g = &*self.game;
        let w = &self.world;
        let fail = |s: String| (s, None, Said::Refused);
        let (x, k) = (r.noun.unwrap_or(NONE), r.second.unwrap_or(NONE));
        let (i, verb) = match r.verb {
            Verb::Slice => (0, "slice"),
            Verb::Dice => (1, "dice"),
            _ => (2, "chop"),
        };
        if g.ty(x).kind() != Ty::F {
            return fail("Can only cut cuttable food.".into());
        }
        if let Some(c) = text::cutting_of(w, x) {
            return fail(format!("{} is already {c}.", g.cap_the(x)));
        }
        if !w.holds(Pred::Sharp, k, NONE) {
            return fail("Cutting something requires a knife.".into());
        }
        for e in [x, k] {
            if let Some(m) = implicit_take(g, w, e) {
                return fail(m);
            }
        }
        (
            format!("You {verb} the {}.", g.name(x)),
            self.bind(g.ids.cut[i], &[("f", x), ("o", k)]),
            Said::Extra,
        )
    }

    /// `cook X with H`: Inform's carrying requirement for the food, the checks (only food,
    /// only on a source of heat), then cooking: a cooked food burns; otherwise the heat says
    /// how (stove: fried, oven: roasted, toaster: grilled).
    fn cook(&self, r: &Resolved) -> (String, Option<ActionInst>, Said) {
        let g = &*self.game;
        let w = &self.world;
        let fail = |s: String| (s, None, Said::Refused);
        let (x, h) = (r.noun.unwrap_or(NONE), r.second.unwrap_or(NONE));
        if let Some(m) = implicit_take(g, w, x) {
            return fail(m);
        }
        if g.ty(x).kind() != Ty::F {
            return fail("Can only cook food.".into());
        }
        let (heat, role, done) = match g.ty(h) {
            Ty::Oven => (0, "oven", "roasted"),
            Ty::Toaster => (1, "toaster", "grilled"),
            Ty::Stove => (2, "stove", "fried"),
            _ => return fail("Cooking requires a source of heat.".into()),
        };
        let roles = [("f", x), (role, h), ("r", self.room())];
        let rules = &g.ids.cook[heat];
        // Inform keeps a burned food cooked (the logic's burning rule takes `cooked` away).
        if w.holds(Pred::Cooked, x, NONE) || w.holds(Pred::Burned, x, NONE) {
            return (
                format!("You burned the {}!", g.name(x)),
                self.bind(rules[0], &roles),
                Said::Extra,
            );
        }
        let a = self
            .bind(rules[1], &roles)
            .or_else(|| self.bind(rules[2], &roles));
        (format!("You {done} the {}.", g.name(x)), a, Said::Extra)
    }

    /// `prepare meal`: the recipe's "before preparing meal" rule (the cooking location, then
    /// each ingredient in the recipe's order: carried, cooked and cut as it says), then the
    /// meal. TextWorld detects the `make/recipe/N` instance with the most preconditions.
    fn prepare(&self) -> (String, Option<ActionInst>, Said) {
        let g = &*self.game;
        let w = &self.world;
        let fail = |s: String| (s, None, Said::Refused);
        let Some(recipe) = (0..g.entities.len() as EntityId).find(|&e| g.ty(e) == Ty::Recipe)
        else {
            return fail("You still miss something.".into());
        };
        let place = w
            .with_pred(Pred::CookingLocation)
            .iter()
            .find(|f| f.arg(1) == recipe)
            .map(|f| f.arg(0));
        if let Some(place) = place {
            if place != self.room() {
                let mut title = String::new();
                text::room_title(g.name(place), &mut title);
                return fail(format!("Can only prepare meal in the {title}."));
            }
        }
        let inv = g.inventory_entity();
        for f in w.with_pred(Pred::In) {
            let (ingredient, r) = (f.arg(0), f.arg(1));
            if r != recipe || g.ty(ingredient) != Ty::Ingredient {
                continue;
            }
            let base = w
                .with_pred(Pred::Base)
                .iter()
                .find(|b| b.arg(1) == ingredient)
                .map(|b| b.arg(0));
            let Some(food) = base.filter(|&b| w.holds(Pred::In, b, inv)) else {
                return fail("You still miss something.".into());
            };
            if text::cooking_of(w, food) != text::cooking_of(w, ingredient) {
                return fail("Something still needs to be cooked.".into());
            }
            if text::cutting_of(w, food) != text::cutting_of(w, ingredient) {
                return fail("Something still needs to be cut.".into());
            }
        }
        let a = g.ids.make.iter().rev().find_map(|&m| self.bind(m, &[]));
        ("Adding the meal to your inventory.".into(), a, Said::Extra)
    }
}

#[allow(dead_code)]
fn _dir_is_used(_: Dir) {}
