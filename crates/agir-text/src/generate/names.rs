//! Word lists of the house theme: names for rooms (with their TextWorld `room_type`) and for
//! each kind of thing. Every word of every name is distinct from every word of every other name
//! (also in its first 9 letters, which is all the Inform dictionary keeps), so no two things a
//! game names can share a word and set off Inform's partial-match parser behaviour. Names start
//! with a consonant sound or a plain vowel, so `a`/`an` follows from the first letter.

/// Rooms: `(name, room_type)`.
pub(crate) const ROOMS: &[(&str, &str)] = &[
    ("kitchen", "cook"),
    ("pantry", "cook"),
    ("scullery", "cook"),
    ("larder", "cook"),
    ("bedroom", "rest"),
    ("nursery", "rest"),
    ("lounge", "rest"),
    ("parlor", "rest"),
    ("boudoir", "rest"),
    ("study", "work"),
    ("office", "work"),
    ("workshop", "work"),
    ("studio", "work"),
    ("library", "work"),
    ("attic", "storage"),
    ("cellar", "storage"),
    ("garage", "storage"),
    ("basement", "storage"),
    ("bathroom", "clean"),
    ("washroom", "clean"),
    ("laundry", "clean"),
    ("hallway", "rest"),
    ("foyer", "rest"),
    ("gallery", "work"),
    ("sunroom", "rest"),
    ("playroom", "rest"),
    ("vestibule", "rest"),
    ("chapel", "rest"),
];

/// Doors.
pub(crate) const DOORS: &[&str] = &[
    "door", "gate", "hatch", "portal", "trapdoor", "grate", "shutter", "wicket", "doorway",
];

/// Containers.
pub(crate) const CONTAINERS: &[&str] = &[
    "chest",
    "locker",
    "cabinet",
    "crate",
    "trunk",
    "toolbox",
    "cupboard",
    "wardrobe",
    "coffer",
    "safe",
    "hamper",
    "casket",
    "fridge",
    "freezer",
    "suitcase",
    "basket",
    "canister",
    "strongbox",
];

/// Supporters.
pub(crate) const SUPPORTERS: &[&str] = &[
    "table",
    "shelf",
    "counter",
    "rack",
    "stand",
    "workbench",
    "desk",
    "bench",
    "sideboard",
    "pedestal",
    "nightstand",
    "mantelpiece",
    "ledge",
    "platform",
    "worktop",
    "sofa",
    "armchair",
    "dresser",
];

/// Keys.
pub(crate) const KEYS: &[&str] = &[
    "key",
    "latchkey",
    "passkey",
    "keycard",
    "passcard",
    "smartcard",
    "keyfob",
    "gatekey",
];

/// Food.
pub(crate) const FOODS: &[&str] = &[
    "apple",
    "banana",
    "carrot",
    "garlic clove",
    "muffin",
    "cookie",
    "sandwich",
    "pear",
    "plum",
    "cheese",
    "pretzel",
    "doughnut",
    "tomato",
    "onion",
    "potato",
    "bagel",
    "cupcake",
    "radish",
    "peach",
    "walnut",
    "lemon",
];

/// Other portable objects.
pub(crate) const OBJECTS: &[&str] = &[
    "book",
    "pillow",
    "lamp",
    "candle",
    "vase",
    "clock",
    "teapot",
    "blanket",
    "umbrella",
    "hat",
    "scarf",
    "glove",
    "shoe",
    "sock",
    "towel",
    "mug",
    "spoon",
    "plate",
    "notebook",
    "pencil",
    "ruler",
    "stapler",
    "frisbee",
    "teddy bear",
    "broom",
    "bucket",
    "sponge",
    "jug",
    "kettle",
    "comb",
    "mirror",
    "radio",
    "camera",
    "wallet",
    "paintbrush",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_two_names_share_a_word() {
        let all: Vec<&str> = ROOMS
            .iter()
            .map(|r| r.0)
            .chain(DOORS.iter().copied())
            .chain(CONTAINERS.iter().copied())
            .chain(SUPPORTERS.iter().copied())
            .chain(KEYS.iter().copied())
            .chain(FOODS.iter().copied())
            .chain(OBJECTS.iter().copied())
            .collect();
        let mut words: Vec<String> = Vec::new();
        for n in &all {
            for w in n.split_whitespace() {
                let w9: String = w.to_lowercase().chars().take(9).collect();
                assert!(!words.contains(&w9), "`{w}` of `{n}` is used twice");
                assert!(
                    !["north", "south", "east", "west", "from", "with", "into", "on", "all", "it"]
                        .contains(&w),
                    "`{w}` is a parser word"
                );
                words.push(w9);
            }
        }
    }
}
