//! Loading the game JSON that `tw-make` writes: entities (`infos`), the initial facts (`world`),
//! the quest, the objective and walkthrough, and the rules of `KB.logic`.

use std::path::Path;

use serde::Deserialize;

use crate::error::GameError;
use crate::logic::{game_rules, EntityId, Fact, Pred, Rule, TemplatePart, Ty, NONE};
use crate::state::{for_each_match, ActionInst, World, MAX_PARAMS};
use crate::text::{inform_quotes, parse_text, Node};

#[derive(Deserialize)]
struct RawVar {
    name: String,
    #[serde(rename = "type")]
    ty: String,
}

#[derive(Deserialize)]
struct RawFact {
    name: String,
    arguments: Vec<RawVar>,
}

#[derive(Deserialize)]
struct RawInfo {
    #[serde(rename = "type")]
    ty: String,
    name: Option<String>,
    desc: Option<String>,
    #[serde(default)]
    indefinite: Option<String>,
    /// More words Inform understands as the thing (`recipe` for the cookbook).
    #[serde(default)]
    synonyms: Option<Vec<String>>,
}

#[derive(Deserialize)]
struct RawAction {
    name: String,
    preconditions: Vec<RawFact>,
}

#[derive(Deserialize)]
struct RawEvent {
    actions: Vec<RawAction>,
    condition: RawAction,
}

#[derive(Deserialize)]
struct RawQuest {
    #[serde(default = "one")]
    reward: i64,
    win_events: Vec<RawEvent>,
    #[serde(default)]
    fail_events: Vec<RawEvent>,
}

fn one() -> i64 {
    1
}

#[derive(Deserialize)]
struct RawKb {
    logic: String,
}

#[derive(Deserialize, Default)]
struct RawMeta {
    #[serde(default)]
    walkthrough: Vec<String>,
}

#[derive(Deserialize)]
#[allow(non_snake_case)]
struct RawGame {
    world: Vec<RawFact>,
    quests: Vec<RawQuest>,
    infos: Vec<(String, RawInfo)>,
    KB: Option<RawKb>,
    #[serde(default)]
    metadata: RawMeta,
    #[serde(default)]
    objective: String,
}

/// One entity of a game.
#[derive(Clone, Debug)]
pub struct Entity {
    /// TextWorld id (`c_0`, `r_1`, `P`, `I`).
    pub id: String,
    /// Its type.
    pub ty: Ty,
    /// The name used in commands and text (`None` for `P` and `I`).
    pub name: Option<String>,
    indefinite: String,
    /// Whether the game gives the article (`some milk`); otherwise Inform picks `a` or `an`
    /// from the first letter printed.
    explicit_article: bool,
    desc: Option<Vec<Node>>,
    /// Dictionary words of the name (ids into the game's vocabulary), for the parser.
    pub(crate) words: Vec<u16>,
}

/// The quest: its win condition and the actions of its walkthrough.
#[derive(Clone, Debug)]
pub struct Quest {
    /// Whether the quest can be completed (it has a win event; a quest with only losing
    /// conditions, as tw-simple writes, cannot, and winning the game does not wait for it).
    pub completable: bool,
    /// Facts that must all hold to complete it (empty when it is not completable).
    pub win: Vec<Fact>,
    /// The quest's actions, in order.
    pub actions: Vec<ActionInst>,
    /// Points for completing it.
    pub reward: i64,
    /// Its losing conditions (TextWorld's fail events): the game is lost when one holds.
    pub fail: Vec<Event>,
}

/// A losing condition of a quest and the actions that bring it about.
#[derive(Clone, Debug)]
pub struct Event {
    /// Facts that must all hold for it to trigger.
    pub conditions: Vec<Fact>,
    /// Actions that trigger it, in order (may be empty).
    pub actions: Vec<ActionInst>,
}

/// Indices of the rules the engine's Inform side produces, by role.
#[derive(Clone, Debug, Default)]
pub(crate) struct RuleIds {
    pub take: Option<usize>,
    pub drop: Option<usize>,
    pub take_c: Option<usize>,
    pub take_s: Option<usize>,
    pub insert: Option<usize>,
    pub put: Option<usize>,
    pub open_c: Option<usize>,
    pub close_c: Option<usize>,
    pub lock_c: Option<usize>,
    pub unlock_c: Option<usize>,
    pub open_d: Option<usize>,
    pub close_d: Option<usize>,
    pub lock_d: Option<usize>,
    pub unlock_d: Option<usize>,
    pub eat: Option<usize>,
    pub look: Option<usize>,
    pub inventory: Option<usize>,
    pub examine_t: Option<usize>,
    pub examine_i: Option<usize>,
    pub examine_s: Option<usize>,
    pub examine_c: Option<usize>,
    pub examine_d: Option<usize>,
    pub drink: Option<usize>,
    /// slice, dice, chop.
    pub cut: [Option<usize>; 3],
    /// `cook/{oven,toaster,stove}/{burned,cooked/raw,cooked/needs_cooking}`.
    pub cook: [[Option<usize>; 3]; 3],
    /// `make/recipe/1` to `make/recipe/5`.
    pub make: [Option<usize>; 5],
    /// north, south, east, west.
    pub go: [Option<usize>; 4],
}

/// An immutable, loaded game.
#[derive(Clone, Debug)]
pub struct Game {
    pub(crate) entities: Vec<Entity>,
    pub(crate) types: Vec<Ty>,
    pub(crate) player: EntityId,
    pub(crate) inventory: EntityId,
    pub(crate) rules: Vec<Rule>,
    pub(crate) ids: RuleIds,
    pub(crate) initial: World,
    pub(crate) quests: Vec<Quest>,
    pub(crate) vocab: Vec<String>,
    objective: String,
    walkthrough: Vec<String>,
    /// Placeholder slot of each role name per rule: `slots[rule][role]`.
    pub(crate) slots: Vec<[u8; ROLES.len()]>,
    /// A cooking game (tw-cooking): its logic has the cooking rules, and Inform the verbs
    /// `cook`, `slice`, `dice`, `chop`, `cut`, `drink` and `prepare meal`.
    pub(crate) cooking: bool,
    /// The player's carrying capacity where it is limited (tw-cooking's `--drop`: one slot
    /// entity per place in the hands), else 0.
    pub(crate) slots_count: usize,
}

/// Placeholder names the engine binds by role.
pub(crate) const ROLES: [&str; 16] = [
    "P", "I", "r", "r'", "o", "c", "s", "d", "k", "f", "t", "oven", "toaster", "stove", "meal",
    "RECIPE",
];

/// Index of a role name in [`ROLES`].
pub(crate) fn role(name: &str) -> usize {
    ROLES.iter().position(|r| *r == name).expect("known role")
}

/// The largest sum of the quests' rewards (in absolute value) a game may have.
pub const MAX_TOTAL_REWARD: i64 = i32::MAX as i64;

/// Inform 7 (6M62) compiles to a Z-machine whose dictionary words keep 9 characters.
pub(crate) const DICT_LEN: usize = 9;

/// A word as the Z-machine dictionary stores it: lower case, at most 9 characters.
pub(crate) fn dict_word(w: &str) -> String {
    w.to_lowercase().chars().take(DICT_LEN).collect()
}

impl Game {
    /// Loads a game JSON file.
    pub fn load(path: impl AsRef<Path>) -> Result<Game, GameError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| GameError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Game::from_json_str(&text)
    }

    /// Parses a game from the JSON text `tw-make` writes.
    pub fn from_json_str(text: &str) -> Result<Game, GameError> {
        let raw: RawGame = serde_json::from_str(text)?;
        if raw.infos.len() >= NONE as usize {
            return Err(GameError::Unsupported(format!(
                "{} entities (at most {} are supported)",
                raw.infos.len(),
                NONE - 1
            )));
        }
        // Entities.
        let mut entities = Vec::new();
        for (id, info) in &raw.infos {
            let ty = Ty::parse(&info.ty).ok_or_else(|| GameError::UnknownType {
                id: id.clone(),
                ty: info.ty.clone(),
            })?;
            // The cooking games' recipe and ingredients have an empty name: TextWorld lists
            // them among no names (they are never in play).
            let name = info.name.clone().filter(|n| !n.is_empty());
            let indefinite = match &info.indefinite {
                Some(a) => a.clone(),
                None => {
                    let vowel = name
                        .as_deref()
                        .and_then(|n| n.chars().next())
                        .map(|c| "aeiouAEIOU".contains(c))
                        .unwrap_or(false);
                    if vowel { "an" } else { "a" }.to_string()
                }
            };
            entities.push(Entity {
                id: id.clone(),
                ty,
                name,
                indefinite,
                explicit_article: info.indefinite.is_some(),
                desc: None,
                words: Vec::new(),
            });
        }
        let id_list: Vec<String> = entities.iter().map(|e| e.id.clone()).collect();
        let id_of = |s: &str| -> Option<EntityId> {
            id_list.iter().position(|e| e == s).map(|i| i as EntityId)
        };
        let player = id_of("P").ok_or_else(|| GameError::UnknownEntity {
            place: "the game".into(),
            id: "P (the player)".into(),
        })?;
        let inventory = id_of("I").ok_or_else(|| GameError::UnknownEntity {
            place: "the game".into(),
            id: "I (the inventory)".into(),
        })?;
        let mut descs = Vec::new();
        for (i, (id, info)) in raw.infos.iter().enumerate() {
            descs.push(match &info.desc {
                Some(d) => Some(parse_text(&inform_quotes(d), id, i as EntityId, &id_of)?),
                None => None,
            });
        }
        // Vocabulary.
        let mut vocab: Vec<String> = Vec::new();
        for ((e, d), (_, info)) in entities.iter_mut().zip(descs).zip(&raw.infos) {
            e.desc = d;
            if let Some(n) = &e.name {
                let synonyms = info.synonyms.iter().flatten();
                for w in n
                    .split_whitespace()
                    .chain(synonyms.flat_map(|s| s.split_whitespace()))
                {
                    let w = dict_word(w);
                    let i = match vocab.iter().position(|v| *v == w) {
                        Some(i) => i,
                        None => {
                            vocab.push(w);
                            vocab.len() - 1
                        }
                    };
                    if !e.words.contains(&(i as u16)) {
                        e.words.push(i as u16);
                    }
                }
            }
        }
        let types: Vec<Ty> = entities.iter().map(|e| e.ty).collect();
        let fact = |f: &RawFact, place: &str| -> Result<Fact, GameError> {
            let n = f.arguments.len();
            let p = match Pred::parse(&f.name, n) {
                Some(p) => p,
                None => {
                    return Err(match (1..=3).find_map(|k| Pred::parse(&f.name, k)) {
                        Some(other) => GameError::Unsupported(format!(
                            "{place}: `{}` with {n} arguments (it takes {})",
                            f.name,
                            other.arity()
                        )),
                        None => GameError::UnknownPredicate {
                            place: place.to_string(),
                            name: f.name.clone(),
                        },
                    })
                }
            };
            let mut a = [NONE; 3];
            for (i, v) in f.arguments.iter().enumerate() {
                a[i] = id_of(&v.name).ok_or_else(|| GameError::UnknownEntity {
                    place: place.to_string(),
                    id: v.name.clone(),
                })?;
                let _ = &v.ty;
            }
            Ok(Fact::new(p, a))
        };
        let world = raw
            .world
            .iter()
            .map(|f| fact(f, "`world`"))
            .collect::<Result<Vec<_>, _>>()?;
        check_player_room(&world, player, &entities)?;
        // Rules.
        let rules = game_rules(raw.KB.as_ref().map(|kb| kb.logic.as_str()))?;
        let find = |n: &str| rules.iter().position(|r| r.name == n);
        let cooking = rules.iter().any(|r| r.name.starts_with("make/recipe/"));
        let ids = RuleIds {
            take: find("take"),
            drop: find("drop"),
            take_c: find("take/c"),
            take_s: find("take/s"),
            insert: find("insert"),
            put: find("put"),
            open_c: find("open/c"),
            close_c: find("close/c"),
            lock_c: find("lock/c"),
            unlock_c: find("unlock/c"),
            open_d: find("open/d"),
            close_d: find("close/d"),
            lock_d: find("lock/d"),
            unlock_d: find("unlock/d"),
            eat: find("eat"),
            look: find("look"),
            inventory: find("inventory"),
            examine_t: find("examine/t"),
            examine_i: find("examine/I"),
            examine_s: find("examine/s"),
            examine_c: find("examine/c"),
            examine_d: find("examine/d"),
            drink: find("drink"),
            cut: [find("slice"), find("dice"), find("chop")],
            cook: ["oven", "toaster", "stove"].map(|h| {
                ["burned", "cooked/raw", "cooked/needs_cooking"]
                    .map(|k| find(&format!("cook/{h}/{k}")))
            }),
            make: [1, 2, 3, 4, 5].map(|n| find(&format!("make/recipe/{n}"))),
            go: [
                find("go/north"),
                find("go/south"),
                find("go/east"),
                find("go/west"),
            ],
        };
        let slots = rules
            .iter()
            .map(|r| {
                let mut s = [NONE; ROLES.len()];
                for (i, p) in r.params.iter().enumerate() {
                    if let Some(k) = ROLES.iter().position(|x| *x == p.0) {
                        s[k] = i as u8;
                    }
                }
                s
            })
            .collect();
        // Quests: tw-make may split a quest into sub-quests, each with its own reward.
        if raw.quests.is_empty() {
            return Err(GameError::Unsupported("a game without quests".into()));
        }
        let mut quests = Vec::new();
        for (qi, q) in raw.quests.iter().enumerate() {
            if q.win_events.len() > 1 {
                return Err(GameError::Unsupported(format!(
                    "quest {qi} has {} win events (one at most is supported)",
                    q.win_events.len()
                )));
            }
            if q.win_events.is_empty() && q.fail_events.is_empty() {
                return Err(GameError::Unsupported(format!(
                    "quest {qi} has neither a win event nor a fail event"
                )));
            }
            let event = |ev: &RawEvent, what: &str| -> Result<Event, GameError> {
                let conditions = ev
                    .condition
                    .preconditions
                    .iter()
                    .map(|f| fact(f, what))
                    .collect::<Result<Vec<_>, _>>()?;
                let mut actions = Vec::new();
                for a in &ev.actions {
                    actions.push(ground_action(a, &rules, &types, &fact)?);
                }
                Ok(Event {
                    conditions,
                    actions,
                })
            };
            let win = match q.win_events.first() {
                Some(ev) => Some(event(ev, "a quest's win condition")?),
                None => None,
            };
            let fail = q
                .fail_events
                .iter()
                .map(|ev| event(ev, "a quest's losing condition"))
                .collect::<Result<Vec<_>, _>>()?;
            let (win, actions) = match win {
                Some(e) => (e.conditions, e.actions),
                None => (Vec::new(), Vec::new()),
            };
            quests.push(Quest {
                completable: !q.win_events.is_empty(),
                win,
                actions,
                reward: q.reward,
                fail,
            });
        }
        // Scores are sums of rewards: bounding the rewards keeps every score, and the change
        // between any two scores, far from overflowing.
        let total = raw
            .quests
            .iter()
            .try_fold(0u64, |sum, q| sum.checked_add(q.reward.unsigned_abs()))
            .filter(|t| *t <= MAX_TOTAL_REWARD as u64);
        if total.is_none() {
            return Err(GameError::Unsupported(format!(
                "quest rewards that add up to more than {MAX_TOTAL_REWARD} in absolute value \
                 (tw-make gives 1 per quest; give each quest a small `reward`)"
            )));
        }
        let n = entities.len();
        let slots_count = types.iter().filter(|t| **t == Ty::Slot).count();
        Ok(Game {
            entities,
            types,
            player,
            inventory,
            rules,
            ids,
            initial: World::new(world, n),
            quests,
            vocab,
            objective: inform_quotes(&raw.objective).into_owned(),
            walkthrough: raw.metadata.walkthrough,
            slots,
            cooking,
            slots_count,
        })
    }

    /// All entities, in `infos` order (their [`EntityId`] is the index).
    pub fn entities(&self) -> &[Entity] {
        &self.entities
    }

    /// The entity with TextWorld id `id`.
    pub fn entity_id(&self, id: &str) -> Option<EntityId> {
        self.entities
            .iter()
            .position(|e| e.id == id)
            .map(|i| i as EntityId)
    }

    /// Name of an entity (its id for `P` and `I`).
    pub fn name(&self, e: EntityId) -> &str {
        let ent = &self.entities[e as usize];
        ent.name.as_deref().unwrap_or(&ent.id)
    }

    /// Whether Inform prints the entity without an article: TextWorld declares doors with a
    /// proper name (`a door called d_0`), so `[the noun]` prints `passageway`, not `the
    /// passageway` (its own messages that write `the [door]` keep the article).
    pub fn proper_named(&self, e: EntityId) -> bool {
        self.ty(e) == Ty::D
    }

    /// Inform's `[the noun]` (and `[The noun]`: the names are lower case either way, and a
    /// proper name is printed as it is): `the chest`, or `passageway` for a door.
    pub fn the(&self, e: EntityId) -> String {
        if self.proper_named(e) {
            self.name(e).to_string()
        } else {
            format!("the {}", self.name(e))
        }
    }

    /// Inform's `[The noun]` at the start of a sentence: `The chest`, or `passageway`.
    pub fn cap_the(&self, e: EntityId) -> String {
        if self.proper_named(e) {
            self.name(e).to_string()
        } else {
            format!("The {}", self.name(e))
        }
    }

    /// Type of an entity.
    pub fn ty(&self, e: EntityId) -> Ty {
        self.types[e as usize]
    }

    pub(crate) fn indefinite(&self, e: EntityId) -> &str {
        &self.entities[e as usize].indefinite
    }

    /// Whether the game gives the entity's indefinite article itself.
    pub(crate) fn explicit_article(&self, e: EntityId) -> bool {
        self.entities[e as usize].explicit_article
    }

    pub(crate) fn desc(&self, e: EntityId) -> Option<&[Node]> {
        self.entities[e as usize].desc.as_deref()
    }

    /// The inventory entity `I`.
    pub fn inventory_entity(&self) -> EntityId {
        self.inventory
    }

    /// The player entity `P`.
    pub fn player_entity(&self) -> EntityId {
        self.player
    }

    /// The rules, in the engine's fixed order.
    pub fn rules(&self) -> &[Rule] {
        &self.rules
    }

    /// The quests (tw-make may split one into sub-quests; all must be completed to win).
    pub fn quests(&self) -> &[Quest] {
        &self.quests
    }

    /// The objective text (printed on reset).
    pub fn objective(&self) -> &str {
        &self.objective
    }

    /// The walkthrough commands.
    pub fn walkthrough(&self) -> &[String] {
        &self.walkthrough
    }

    /// The highest score (the sum of the quests' rewards).
    pub fn max_score(&self) -> i64 {
        self.quests.iter().map(|q| q.reward).sum()
    }

    /// Named non-room entities in `infos` order (TextWorld's `objects_names`).
    pub fn objects_names(&self) -> Vec<&str> {
        self.object_ids().map(|e| self.name(e)).collect()
    }

    /// Ids of the named non-room entities in `infos` order.
    pub fn object_ids(&self) -> impl Iterator<Item = EntityId> + '_ {
        self.entities
            .iter()
            .enumerate()
            .filter(|(_, e)| e.name.is_some() && e.ty != Ty::R && e.ty != Ty::P && e.ty != Ty::I)
            .map(|(i, _)| i as EntityId)
    }

    /// TextWorld's `verbs`: the first word of every command template, sorted.
    pub fn verbs(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .command_templates()
            .iter()
            .filter_map(|t| t.split_whitespace().next().map(str::to_string))
            .collect();
        v.sort();
        v.dedup();
        v
    }

    /// TextWorld's `command_templates` (`take {o} from {c}`, ...), sorted and deduplicated.
    pub fn command_templates(&self) -> Vec<String> {
        let mut v: Vec<String> = self.rules.iter().map(Rule::template_text).collect();
        v.sort();
        v.dedup();
        v
    }

    /// Every instantiation of every template with entities of the right types, distinct
    /// placeholders taking distinct entities (TextWorld's `possible_admissible_commands`),
    /// sorted and deduplicated.
    pub fn possible_admissible_commands(&self) -> Vec<String> {
        let mut out = Vec::new();
        for r in &self.rules {
            let params: Vec<u8> = r
                .template
                .iter()
                .filter_map(|p| match p {
                    TemplatePart::Param(i) => Some(*i),
                    _ => None,
                })
                .collect();
            let mut bind = [NONE; MAX_PARAMS];
            self.instantiate(r, &params, 0, &mut bind, &mut out);
        }
        out.sort();
        out.dedup();
        out
    }

    fn instantiate(
        &self,
        r: &Rule,
        params: &[u8],
        k: usize,
        bind: &mut [EntityId; MAX_PARAMS],
        out: &mut Vec<String>,
    ) {
        if k == params.len() {
            out.push(r.format_command(bind, |e| self.name(e).to_string()));
            return;
        }
        let slot = params[k] as usize;
        if bind[slot] != NONE {
            return self.instantiate(r, params, k + 1, bind, out);
        }
        for e in self.object_ids() {
            if self.ty(e).is_a(r.params[slot].1) && !bind.contains(&e) {
                bind[slot] = e;
                self.instantiate(r, params, k + 1, bind, out);
                bind[slot] = NONE;
            }
        }
    }

    /// A rule instance written as TextWorld does: `take/c(P, r_2, c_0, o_0, I)`.
    pub fn action_string(&self, a: &ActionInst) -> String {
        let r = &self.rules[a.rule as usize];
        let args: Vec<&str> = (0..r.params.len())
            .map(|i| self.entities[a.args[i] as usize].id.as_str())
            .collect();
        format!("{}({})", r.name, args.join(", "))
    }

    /// The command of a rule instance (`take fly larva from locker`).
    pub fn action_command(&self, a: &ActionInst) -> String {
        self.rules[a.rule as usize].format_command(&a.args, |e| self.name(e).to_string())
    }

    /// A fact written as TextWorld does: `at(P, r_1)`.
    pub fn fact_string(&self, f: Fact) -> String {
        let mut s = String::from(f.pred().name());
        s.push('(');
        for i in 0..f.pred().arity() {
            if i > 0 {
                s.push_str(", ");
            }
            s.push_str(&self.entities[f.arg(i) as usize].id);
        }
        s.push(')');
        s
    }
}

/// Checks that `world` puts the player in exactly one room: every text the session prints
/// starts from the player's room, and a game without one cannot be played.
fn check_player_room(
    world: &[Fact],
    player: EntityId,
    entities: &[Entity],
) -> Result<(), GameError> {
    let mut player_at: Vec<Fact> = world
        .iter()
        .copied()
        .filter(|f| f.pred() == Pred::At && f.arg(0) == player)
        .collect();
    player_at.sort_unstable();
    player_at.dedup();
    let show = |f: &Fact| format!("at(P, {})", entities[f.arg(1) as usize].id);
    match player_at.as_slice() {
        [f] if entities[f.arg(1) as usize].ty == Ty::R => Ok(()),
        [] | [_] => Err(GameError::NoPlayerRoom {
            found: player_at.iter().map(show).collect(),
        }),
        _ => Err(GameError::PlayerInSeveralPlaces {
            facts: player_at.iter().map(show).collect(),
        }),
    }
}

/// Grounds a quest action: the instance of its rule whose preconditions are the action's.
fn ground_action(
    a: &RawAction,
    rules: &[Rule],
    types: &[Ty],
    fact: &dyn Fn(&RawFact, &str) -> Result<Fact, GameError>,
) -> Result<ActionInst, GameError> {
    let place = format!("quest action `{}`", a.name);
    let mut pre = a
        .preconditions
        .iter()
        .map(|f| fact(f, &place))
        .collect::<Result<Vec<_>, _>>()?;
    // TWL's aliases: `south_of(r, r')` is `north_of(r', r)`, `east_of(r, r')` is
    // `west_of(r', r)`; quest actions are written with the canonical forms.
    let canonical = |f: Fact| match f.pred() {
        Pred::SouthOf => Fact::new(Pred::NorthOf, [f.arg(1), f.arg(0), NONE]),
        Pred::EastOf => Fact::new(Pred::WestOf, [f.arg(1), f.arg(0), NONE]),
        _ => f,
    };
    let mut wanted: Vec<Fact> = pre.iter().map(|f| canonical(*f)).collect();
    wanted.sort_unstable();
    wanted.dedup();
    for f in pre.clone() {
        match f.pred() {
            Pred::NorthOf => pre.push(Fact::new(Pred::SouthOf, [f.arg(1), f.arg(0), NONE])),
            Pred::WestOf => pre.push(Fact::new(Pred::EastOf, [f.arg(1), f.arg(0), NONE])),
            _ => {}
        }
    }
    pre.sort_unstable();
    pre.dedup();
    let ri =
        rules
            .iter()
            .position(|r| r.name == a.name)
            .ok_or_else(|| GameError::BadQuestAction {
                action: a.name.clone(),
                rule: a.name.clone(),
                why: "the game has no such rule".into(),
            })?;
    let rule = &rules[ri];
    let mut found = None;
    for_each_match(rule, &pre, types, [NONE; MAX_PARAMS], &mut |b| {
        let mut g: Vec<Fact> = rule
            .pre
            .iter()
            .map(|at| canonical(crate::state::ground(at, b)))
            .collect();
        g.sort_unstable();
        g.dedup();
        if g == wanted {
            found = Some(*b);
            false
        } else {
            true
        }
    });
    let args = found.ok_or_else(|| GameError::BadQuestAction {
        action: a.name.clone(),
        rule: rule.name.clone(),
        why: "its preconditions are not an instance of the rule".into(),
    })?;
    Ok(ActionInst {
        rule: ri as u8,
        args,
    })
}
