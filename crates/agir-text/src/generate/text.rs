//! Descriptions and the objective, in tw-make's house style, using only the Inform text
//! substitutions the engine renders ([`crate::text`]): `[if X is open and there is something in
//! the X]`, `[if X is open and the X contains nothing]`, `[if there is something/nothing on the
//! S]`, `[a list of things in/on the X]`, `[if X is locked]...[else if X is open]...[otherwise]`
//! and the bare `[if locked]`/`[else if open]` forms in a thing's own desc.

use rand::Rng;
use rand_pcg::Pcg64Mcg;

use super::world::Layout;
use crate::logic::Ty;

fn one<'a>(rng: &mut Pcg64Mcg, options: &[&'a str]) -> &'a str {
    options[rng.random_range(0..options.len())]
}

/// `a` or `an`, as the engine chooses it.
pub(crate) fn article(name: &str) -> &'static str {
    if name.starts_with(['a', 'e', 'i', 'o', 'u', 'A', 'E', 'I', 'O', 'U']) {
        "an"
    } else {
        "a"
    }
}

fn fill(template: &str, name: &str) -> String {
    template.replace("{a}", article(name)).replace("{n}", name)
}

/// A room's desc: intro, furniture sentences, exits sentence (`"{intro}\n\n{furniture}\n\n
/// {exits}"`, as tw-make writes them; an empty part leaves its blank lines).
pub(crate) fn room_desc(rng: &mut Pcg64Mcg, layout: &Layout, r: usize) -> String {
    let room = &layout.rooms[r];
    let intro = one(
        rng,
        &[
            "You are in {a} {n}. A standard one.",
            "You find yourself in {a} {n}. A typical kind of place.",
            "Well, here we are in the {n}.",
            "You have entered {a} {n}. Nothing special about it.",
            "You arrive in {a} {n}. You start to take note of what's in the room.",
            "This is {a} {n}. An ordinary one, by the look of it.",
        ],
    );
    let mut s = fill(intro, room.name);
    s.push_str("\n\n");
    for t in layout.things.iter() {
        if t.holder != super::world::Holder::Room(r) {
            continue;
        }
        let (id, n) = (&t.id, t.name);
        match t.ty {
            Ty::C => {
                let see = one(
                    rng,
                    &[
                        " You see {a} {n}.",
                        " You can make out {a} {n}.",
                        " There is {a} {n} in a corner.",
                        " You see [if {id} is locked]a locked[else if {id} is open]an opened[otherwise]a closed[end if] {n}.",
                    ],
                );
                s.push_str(&fill(see, n).replace("{id}", id));
                s.push_str(&format!(
                    "[if {id} is open and there is something in the {id}] The {n} contains [a list of things in the {id}].[end if]"
                ));
                let empty = one(
                    rng,
                    &[
                        " The {n} is empty.",
                        " The {n} is empty! What a letdown!",
                        " Empty! Nothing in the {n}.",
                    ],
                );
                s.push_str(&format!(
                    "[if {id} is open and the {id} contains nothing]{}[end if]",
                    fill(empty, n)
                ));
            }
            Ty::S => {
                let see = one(
                    rng,
                    &[
                        " You see {a} {n}.",
                        " You can make out {a} {n}. The {n} is ordinary.",
                        " Look over there! It's {a} {n}.",
                    ],
                );
                s.push_str(&fill(see, n));
                s.push_str(&format!(
                    "[if there is something on the {id}] On the {n} you can see [a list of things on the {id}].[end if]"
                ));
                let empty = one(
                    rng,
                    &[
                        " But the {n} has nothing on it.",
                        " However, there is nothing on the {n}.",
                        " Looks like someone's already taken everything off the {n}.",
                    ],
                );
                s.push_str(&format!(
                    "[if there is nothing on the {id}]{}[end if]",
                    fill(empty, n)
                ));
            }
            _ => {}
        }
    }
    s.push_str("\n\n");
    let exits: Vec<String> = room
        .exits
        .iter()
        .map(|(d, _, door)| match door {
            None => one(
                rng,
                &[
                    "There is an unblocked exit to the {d}.",
                    "You need an unblocked exit? You should try going {d}.",
                    "There is an exit to the {d}. Don't worry, it is unguarded.",
                    "You don't like doors? Why not try going {d}, that entranceway is unblocked.",
                ],
            )
            .replace("{d}", d.word()),
            Some(k) => {
                let t = &layout.things[*k];
                let state = format!(
                    "[if {id} is locked]a locked[else if {id} is open]an open[otherwise]a closed[end if]",
                    id = t.id
                );
                one(
                    rng,
                    &[
                        "There is {s} {n} leading {d}.",
                        "You need an exit? There is {s} {n} to the {d}.",
                    ],
                )
                .replace("{s}", &state)
                .replace("{n}", t.name)
                .replace("{d}", d.word())
            }
        })
        .collect();
    s.push_str(&exits.join(" "));
    s
}

/// A thing's own desc.
pub(crate) fn thing_desc(rng: &mut Pcg64Mcg, layout: &Layout, i: usize) -> String {
    let t = &layout.things[i];
    let n = t.name;
    let s = match t.ty {
        Ty::C => {
            let a = one(
                rng,
                &[
                    "The {n} looks strong, and impossible to break.",
                    "The {n} is sturdy.",
                    "The {n} looks well made.",
                ],
            );
            let b = one(
                rng,
                &[
                    "[if locked]It is locked.[else if open]It is open.[otherwise]It is closed.[end if]",
                    "[if open]You can see inside it.[else if locked]There is a lock on it.[otherwise]You can't see inside it because the lid's in your way.[end if]",
                ],
            );
            format!("{} {}", fill(a, n), b)
        }
        Ty::S => fill(
            one(
                rng,
                &[
                    "The {n} is stable.",
                    "The {n} is reliable.",
                    "The {n} is wobbly.",
                ],
            ),
            n,
        ),
        Ty::K => fill(
            one(
                rng,
                &[
                    "The {n} looks useful.",
                    "The {n} is surprisingly heavy.",
                    "The metal of the {n} is satin.",
                ],
            ),
            n,
        ),
        Ty::F => fill(
            one(
                rng,
                &[
                    "That {n} looks delicious.",
                    "You couldn't pay me to eat that {n}.",
                    "The {n} smells fresh.",
                ],
            ),
            n,
        ),
        _ => fill(
            one(
                rng,
                &[
                    "The {n} seems out of place here.",
                    "The {n} appears to fit in here.",
                    "The {n} is clean.",
                    "The {n} looks well matched to everything else here.",
                ],
            ),
            n,
        ),
    };
    s
}

/// One step of the objective, from the rule name and the names of its entities by role.
pub(crate) fn step_phrase(rng: &mut Pcg64Mcg, rule: &str, role: &dyn Fn(&str) -> String) -> String {
    let opts: &[&str] = match rule {
        "go/north" | "go/south" | "go/east" | "go/west" => &[
            "go {dir}",
            "head {dir}",
            "travel {dir}",
            "make an effort to venture {dir}",
            "attempt to take a trip {dir}",
        ],
        "open/c" => &[
            "open the {c}",
            "ensure that the {c} is open",
            "make sure that the {c} in the {r} is opened",
        ],
        "close/c" => &["close the {c}", "make sure that the {c} is closed"],
        "unlock/c" => &[
            "unlock the {c} with the {k}",
            "make absolutely sure that the {c} is unlocked with the {k}",
        ],
        "lock/c" => &["lock the {c} with the {k}", "make sure the {c} is locked"],
        "open/d" => &["open the {d}", "make sure that the {d} is open"],
        "close/d" => &["close the {d}", "shut the {d}"],
        "unlock/d" => &[
            "unlock the {d} with the {k}",
            "use the {k} to unlock the {d}",
        ],
        "lock/d" => &["lock the {d} with the {k}"],
        "take" => &[
            "pick up the {o}",
            "take the {o} from the floor of the {r}",
            "grab the {o}",
        ],
        "take/c" => &[
            "take the {o} from the {c}",
            "retrieve the {o} from the {c}",
            "recover the {o} from the {c} in the {r}",
        ],
        "take/s" => &[
            "take the {o} from the {s}",
            "recover the {o} from the {s}",
            "pick up the {o} from the {s}",
        ],
        "drop" => &["drop the {o}", "put the {o} on the floor of the {r}"],
        "insert" => &[
            "insert the {o} into the {c}",
            "put the {o} into the {c} in the {r}",
        ],
        "put" => &["put the {o} on the {s}", "place the {o} on the {s}"],
        "eat" => &["eat the {f}", "make a meal of the {f}"],
        _ => &["do what needs doing"],
    };
    let mut s = one(rng, opts).to_string();
    for r in ["dir", "c", "d", "k", "o", "s", "f", "r"] {
        let key = format!("{{{r}}}");
        if s.contains(&key) {
            s = s.replace(&key, &role(r));
        }
    }
    s
}

/// The objective text: `intro first ... Then, ... And then, ... end`.
pub(crate) fn objective(rng: &mut Pcg64Mcg, steps: &[String]) -> String {
    let intro = one(
        rng,
        &[
            "Hey, thanks for coming over to the TextWorld today, there is something I need you to do for me.",
            "Welcome to TextWorld! Here is your task for today.",
            "Get ready to pick stuff up and put it in places, because you've just entered TextWorld!",
            "I hope you're ready to go into rooms and interact with objects, because you've just entered TextWorld!",
        ],
    );
    let mut s = intro.to_string();
    if steps.len() == 1 {
        s.push_str(" Your only objective is to ");
        s.push_str(&steps[0]);
        s.push('.');
    } else {
        let first = one(
            rng,
            &[
                " Your first objective is to ",
                " First off, I need you to ",
                " First thing I need you to do is to ",
            ],
        );
        s.push_str(first);
        s.push_str(&steps[0]);
        s.push('.');
        for (i, st) in steps.iter().enumerate().skip(1) {
            let link = if i + 1 == steps.len() {
                one(rng, &[" And then, ", " Finally, ", " Once that's done, "])
            } else {
                one(
                    rng,
                    &[
                        " Then, ",
                        " After that, ",
                        " And then, ",
                        " With that done, ",
                    ],
                )
            };
            s.push_str(link);
            s.push_str(st);
            s.push('.');
        }
    }
    s.push_str(one(
        rng,
        &[
            " That's it!",
            " Got that? Good!",
            " Once that's all handled, you can stop!",
        ],
    ));
    s
}
